// SPDX-License-Identifier: BSD-3-Clause
// Size classes of a population balance: class edges (coarse to fine, SI metres) and the
// representative diameter of each class. Class 0 is the coarsest; "lower triangular" breakage
// therefore means fragments only move to larger class indices.
#pragma once

#include <string>
#include <vector>

namespace granflow::breakage {

struct SizeClasses {
  std::vector<double> edges;      // n+1 edges, strictly decreasing, last may be 0 (open "dust" class)
  std::vector<double> diameters;  // n representative diameters, edges[i+1] <= d_i <= edges[i]

  int size() const { return static_cast<int>(diameters.size()); }
  double upper(int i) const { return edges[i]; }
  double lower(int i) const { return edges[i + 1]; }
};

// Representative diameters: geometric mean of the edges for closed classes; the finest class,
// when its lower edge is 0, takes `finest_diameter` (must lie in (0, edges[n-1]]).
// `where` names the case file and key for the InputError messages.
SizeClasses make_size_classes(const std::vector<double>& edges, double finest_diameter, const std::string& where);
// Same, with the representative diameters given (each must lie within its class's edges).
SizeClasses make_size_classes(const std::vector<double>& edges, const std::vector<double>& diameters,
                              const std::string& where);

}  // namespace granflow::breakage
