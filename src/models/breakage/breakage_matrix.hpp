// SPDX-License-Identifier: BSD-3-Clause
// Breakage matrices over a set of size classes: X maps feed mass by class to product mass by
// class, m_out = X m_in, X = B diag(S) + I - diag(S). Columns sum to 1 (mass conservation) and X is
// lower triangular (class 0 coarsest: fragments only move to finer classes). Also the
// Vogel-Peukert selection function and the Vogel-Peukert / Austin fragment distributions.
#pragma once

#include <string>
#include <vector>

#include <Kokkos_Core.hpp>

#include "core/types.hpp"
#include "models/breakage/size_classes.hpp"

namespace granflow::breakage {

// Dense n x n matrix, row-major, host memory.
class BreakageMatrix {
 public:
  BreakageMatrix() = default;
  explicit BreakageMatrix(int n);  // identity: breaks nothing
  static BreakageMatrix identity(int n) { return BreakageMatrix(n); }
  // X = B diag(S) + I - diag(S); the diagonal is set as the complement of the off-diagonal column
  // so that every column sums to 1 to round-off.
  static BreakageMatrix from_selection(const std::vector<double>& selection, const BreakageMatrix& fragments);
  // A matrix given by the user (rows). Checks shape, non-negative entries, zero upper triangle and
  // column sums within `sum_tol`; then closes each column exactly (diagonal = 1 - fragments), the
  // correction being at most sum_tol. Throws InputError naming `where`.
  static BreakageMatrix from_rows(const std::vector<std::vector<double>>& rows, const std::string& where,
                                  double sum_tol = 1e-9);

  int size() const { return n_; }
  double operator()(int i, int j) const { return a_[static_cast<std::size_t>(i) * n_ + j]; }
  double& at(int i, int j) { return a_[static_cast<std::size_t>(i) * n_ + j]; }
  const std::vector<double>& data() const { return a_; }

  std::vector<double> apply(const std::vector<double>& m) const;
  // Largest |sum_i X_ij - 1| over the columns.
  double max_column_sum_error() const;
  // Largest |X_ij| over i < j (mass moved to a coarser class).
  double max_upper_entry() const;
  double min_entry() const;
  // Sets X_jj = 1 - sum_{i>j} X_ij for every column (exact conservation to round-off).
  void close_columns();
  // Throws NumericalError when a column does not conserve mass to `tol`, an entry is negative, or
  // mass moves to a coarser class.
  void check(const std::string& what, double tol = 1e-13) const;

 private:
  int n_ = 0;
  std::vector<double> a_;
};

// Vogel & Peukert (2003), Powder Technol. 129:101-110, breakage probability of one impact series:
//   S = 1 - exp(-f_Mat x k (W_kin - W_min)),  W_kin = v^2/2 (mass-specific, J/kg),
// with the size-scaling of the threshold x W_min = const (ibid.), so W_min = x_w_min / x.
struct VogelPeukertSelection {
  double f_mat = 0;     // material strength parameter, kg/(J m)
  double x_w_min = 0;   // product of size and mass-specific threshold energy, J m/kg
  double impacts = 1;   // number of impacts k per event

  KOKKOS_INLINE_FUNCTION double operator()(double x, double v) const {
    const double w_kin = 0.5 * v * v;
    const double w_min = x_w_min / x;
    if (!(w_kin > w_min)) return 0.0;
    return 1.0 - math::exp(-f_mat * x * impacts * (w_kin - w_min));
  }
};

// Cumulative mass fraction of fragments below size y from a broken parent of size x.
struct FragmentDistribution {
  enum class Kind { VogelPeukert, Austin };
  Kind kind = Kind::VogelPeukert;
  // Vogel & Peukert (2003):  Q(y; x) = 1/2 (y/x)^q [1 + tanh((y - y_min)/y_min)]
  double q = 1.0;          // exponent, -
  double y_min = 1e-4;     // smallest fragment size, m
  // Austin & Luckie (1972) form:  B(y; x) = phi (y/x)^gamma + (1 - phi) (y/x)^beta
  double phi = 0.5;
  double gamma = 1.0;
  double beta = 4.0;

  double cumulative(double y, double x) const;
};

// Fragment matrix B for the classes: B_ij (i > j) = Q(upper_i; d_j) - Q(lower_i; d_j), the mass of
// a broken parent of class j (diameter d_j) that lands in class i; B_jj = 1 - sum_{i>j} B_ij keeps
// the fragments still inside class j. The finest class does not break (B_nn = 1).
BreakageMatrix fragment_matrix(const SizeClasses& classes, const FragmentDistribution& dist);

// X for given per-class impact velocities (column j uses v[j]).
BreakageMatrix vogel_peukert_matrix(const SizeClasses& classes, const VogelPeukertSelection& sel,
                                    const BreakageMatrix& fragments, const std::vector<double>& v);

}  // namespace granflow::breakage
