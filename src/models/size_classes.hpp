// SPDX-License-Identifier: BSD-3-Clause
// Size classes of a mixture, as read from the case's `classes:` list.
#pragma once

#include <string>
#include <vector>

#include "io/case.hpp"

namespace granflow {

struct SizeClass {
  std::string name;
  double diameter_m = 0;  // representative (e.g. mean) particle diameter
};

// `classes: [{name: fine, diameter_m: 2.6e-3}, ...]`: names unique and valid (core/names.hpp:
// is_valid_name, or is_valid_label where `labels_only`: names that reach only summary.json and
// the report, as the pneumatic conveyor's), diameters in (0, 1] m, at least `min_classes` entries.
std::vector<SizeClass> read_size_classes(const CaseNode& root, std::size_t min_classes = 1, bool labels_only = false);
std::vector<std::string> class_names(const std::vector<SizeClass>& c);

}  // namespace granflow
