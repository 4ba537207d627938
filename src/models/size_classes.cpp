// SPDX-License-Identifier: BSD-3-Clause
// Size class list parsing.
#include "models/size_classes.hpp"

#include <set>

#include "core/names.hpp"

namespace granflow {

std::vector<SizeClass> read_size_classes(const CaseNode& root, std::size_t min_classes, bool labels_only) {
  std::vector<SizeClass> out;
  std::set<std::string> seen;
  const auto items = root.items("classes");
  if (items.size() < min_classes)
    root.fail("classes", "needs at least " + std::to_string(min_classes) + " size classes, got " +
                             std::to_string(items.size()));
  if (items.size() > 64) root.fail("classes", "at most 64 size classes are supported");
  for (const auto& it : items) {
    SizeClass c;
    c.name = it.string("name");
    if (c.name.empty()) it.fail("name", "must not be empty");
    if (labels_only ? !is_valid_label(c.name) : !is_valid_name(c.name))
      it.fail("name", std::string("is not a valid class name: use ") + (labels_only ? label_rule() : name_rule()));
    if (!seen.insert(c.name).second) it.fail("name", "class name '" + c.name + "' is used twice");
    c.diameter_m = it.number("diameter_m", Range{0.0, 1.0, true, false});
    out.push_back(c);
  }
  return out;
}

std::vector<std::string> class_names(const std::vector<SizeClass>& c) {
  std::vector<std::string> n;
  for (const auto& x : c) n.push_back(x.name);
  return n;
}

}  // namespace granflow
