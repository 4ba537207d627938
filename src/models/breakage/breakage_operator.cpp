// SPDX-License-Identifier: BSD-3-Clause
// Validation and host evaluation of velocity-dependent breakage operators.
#include "models/breakage/breakage_operator.hpp"

#include <sstream>

#include "core/error.hpp"

namespace granflow::breakage {

void BreakageOperator::validate(const std::string& where) const {
  if (n < 2) throw InputError(where + ": a breakage operator needs at least 2 classes");
  if (kind == OperatorKind::Tabulated) {
    if (velocities.empty() || velocities.size() != matrices.size())
      throw InputError(where + ": tabulated breakage needs one matrix per velocity node");
    for (std::size_t k = 0; k < velocities.size(); ++k) {
      if (k > 0 && !(velocities[k] > velocities[k - 1])) {
        std::ostringstream os;
        os << where << ": velocity nodes must increase strictly (" << velocities[k - 1] << " then " << velocities[k]
           << " m/s)";
        throw InputError(os.str());
      }
      if (matrices[k].size() != n) throw InputError(where + ": matrix size does not match the class count");
      std::ostringstream os;
      os << where << " at " << velocities[k] << " m/s";
      matrices[k].check(os.str());
    }
  } else {
    if (static_cast<int>(diameters.size()) != n || fragments.size() != n)
      throw InputError(where + ": Vogel-Peukert operator needs diameters and a fragment matrix for every class");
    fragments.check(where + " fragment matrix");
  }
}

BreakageMatrix evaluate(const BreakageOperatorViews<HostMemSpace>& op, const std::vector<double>& v,
                        const std::string& where) {
  BreakageMatrix x(op.n);
  std::vector<double> col(op.n);
  for (int j = 0; j < op.n; ++j) {
    const int st = op.column(j, v[j], col.data());
    if (st != kColumnOk) {
      std::ostringstream os;
      os << where << ": impact velocity " << v[j] << " m/s of class " << j;
      if (st == kBelowTable) os << " is below the impact-test table (lowest " << op.velocity(0) << " m/s)";
      if (st == kAboveTable)
        os << " is above the impact-test table (highest " << op.velocity(op.n_nodes - 1)
           << " m/s) and extrapolation is off";
      if (st == kNegativeEntry) os << " extrapolates the table to a negative mass fraction";
      throw InputError(os.str());
    }
    for (int i = 0; i < op.n; ++i) x.at(i, j) = col[i];
  }
  return x;
}

}  // namespace granflow::breakage
