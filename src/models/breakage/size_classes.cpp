// SPDX-License-Identifier: BSD-3-Clause
// Size-class validation and representative diameters.
#include "models/breakage/size_classes.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace granflow::breakage {

namespace {
void check_edges(const std::vector<double>& edges, const std::string& where) {
  if (edges.size() < 3) throw InputError(where + ": needs at least 3 edges (2 classes), got " + std::to_string(edges.size()));
  for (std::size_t i = 0; i < edges.size(); ++i) {
    if (!(edges[i] >= 0.0) || !std::isfinite(edges[i])) {
      std::ostringstream os;
      os << where << ": edge " << i << " = " << edges[i] << " m is negative or not finite (allowed [0, inf))";
      throw InputError(os.str());
    }
    if (i > 0 && !(edges[i] < edges[i - 1])) {
      std::ostringstream os;
      os << where << ": edges must decrease strictly from coarse to fine; edge " << i << " = " << edges[i]
         << " m is not below edge " << i - 1 << " = " << edges[i - 1] << " m";
      throw InputError(os.str());
    }
  }
  if (!(edges.back() > 0.0 || edges.back() == 0.0)) throw InputError(where + ": last edge must be >= 0");
  if (edges[edges.size() - 2] <= 0.0) throw InputError(where + ": only the last edge may be 0");
}
}  // namespace

SizeClasses make_size_classes(const std::vector<double>& edges, double finest_diameter, const std::string& where) {
  check_edges(edges, where);
  SizeClasses sc;
  sc.edges = edges;
  const std::size_t n = edges.size() - 1;
  for (std::size_t i = 0; i < n; ++i) {
    if (edges[i + 1] > 0.0) {
      sc.diameters.push_back(std::sqrt(edges[i] * edges[i + 1]));
    } else {
      if (!(finest_diameter > 0.0 && finest_diameter <= edges[i])) {
        std::ostringstream os;
        os << where << ": the finest class [0, " << edges[i] << "] m needs a representative diameter in (0, "
           << edges[i] << "] m, got " << finest_diameter << " m";
        throw InputError(os.str());
      }
      sc.diameters.push_back(finest_diameter);
    }
  }
  return sc;
}

SizeClasses make_size_classes(const std::vector<double>& edges, const std::vector<double>& diameters,
                              const std::string& where) {
  check_edges(edges, where);
  if (diameters.size() + 1 != edges.size())
    throw InputError(where + ": " + std::to_string(diameters.size()) + " diameters for " +
                     std::to_string(edges.size() - 1) + " classes");
  for (std::size_t i = 0; i < diameters.size(); ++i) {
    if (!(diameters[i] > 0.0 && diameters[i] >= edges[i + 1] && diameters[i] <= edges[i])) {
      std::ostringstream os;
      os << where << ": class " << i << " diameter " << diameters[i] << " m is outside its edges [" << edges[i + 1]
         << ", " << edges[i] << "] m (and must be > 0)";
      throw InputError(os.str());
    }
  }
  SizeClasses sc;
  sc.edges = edges;
  sc.diameters = diameters;
  return sc;
}

}  // namespace granflow::breakage
