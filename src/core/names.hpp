// SPDX-License-Identifier: BSD-3-Clause
// Names that become part of output files: size-class names (field names, HDF5 dataset paths,
// CSV column headers, XDMF attributes) and boundary patch / region names (case keys, Gmsh
// physical names). One documented rule (README, "Case files"), so no name can add a path
// component, a CSV column, a line or XML markup.
#pragma once

#include <cstddef>
#include <string_view>

namespace granflow {

constexpr std::size_t kMaxNameLength = 64;

inline bool name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
         c == '+' || c == '-';
}

// [A-Za-z0-9_][A-Za-z0-9_.+-]*, at most kMaxNameLength characters.
inline bool is_valid_name(std::string_view s) {
  if (s.empty() || s.size() > kMaxNameLength) return false;
  const char c0 = s.front();
  if (c0 == '.' || c0 == '+' || c0 == '-') return false;
  for (char c : s)
    if (!name_char(c)) return false;
  return true;
}

inline const char* name_rule() {
  return "1 to 64 characters from A-Z a-z 0-9 _ . + - (not starting with . + or -)";
}

// A label that only appears in summary.json and the report (the pneumatic conveyor's class
// names, e.g. "dust < 0.5 mm"): the name characters plus space, '<', '>' and '='; at most 64
// characters, not starting or ending with a space, starting with a letter, digit or '_'.
inline bool is_valid_label(std::string_view s) {
  if (s.empty() || s.size() > kMaxNameLength) return false;
  const char c0 = s.front();
  if (c0 == '.' || c0 == '+' || c0 == '-' || c0 == ' ' || s.back() == ' ') return false;
  for (char c : s)
    if (!name_char(c) && c != ' ' && c != '<' && c != '>' && c != '=') return false;
  return true;
}

inline const char* label_rule() {
  return "1 to 64 characters from A-Z a-z 0-9 _ . + - < > = and space (starting with a letter, digit or _, "
         "not ending with a space)";
}

}  // namespace granflow
