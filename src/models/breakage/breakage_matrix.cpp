// SPDX-License-Identifier: BSD-3-Clause
// Breakage matrix construction and validation, selection and fragment functions.
#include "models/breakage/breakage_matrix.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "core/error.hpp"

namespace granflow::breakage {

BreakageMatrix::BreakageMatrix(int n) : n_(n), a_(static_cast<std::size_t>(n) * n, 0.0) {
  for (int i = 0; i < n; ++i) at(i, i) = 1.0;
}

BreakageMatrix BreakageMatrix::from_selection(const std::vector<double>& s, const BreakageMatrix& b) {
  const int n = b.size();
  BreakageMatrix x(n);
  for (int j = 0; j < n; ++j)
    for (int i = j + 1; i < n; ++i) x.at(i, j) = s[j] * b(i, j);
  x.close_columns();
  return x;
}

BreakageMatrix BreakageMatrix::from_rows(const std::vector<std::vector<double>>& rows, const std::string& where,
                                         double sum_tol) {
  const int n = static_cast<int>(rows.size());
  BreakageMatrix x(n);
  for (int i = 0; i < n; ++i) {
    if (static_cast<int>(rows[i].size()) != n)
      throw InputError(where + ": row " + std::to_string(i) + " has " + std::to_string(rows[i].size()) +
                       " entries, the matrix must be " + std::to_string(n) + " x " + std::to_string(n));
    for (int j = 0; j < n; ++j) {
      const double v = rows[i][j];
      std::ostringstream os;
      if (!(v >= 0.0 && v <= 1.0)) {
        os << where << ": entry [" << i << "][" << j << "] = " << v << " is outside the allowed range [0, 1]";
        throw InputError(os.str());
      }
      if (j > i && v != 0.0) {
        os << where << ": entry [" << i << "][" << j << "] = " << v
           << " moves mass to a coarser class; the matrix must be lower triangular (allowed: 0)";
        throw InputError(os.str());
      }
      x.at(i, j) = v;
    }
  }
  for (int j = 0; j < n; ++j) {
    double s = 0;
    for (int i = 0; i < n; ++i) s += x(i, j);
    if (std::fabs(s - 1.0) > sum_tol) {
      std::ostringstream os;
      os << where << ": column " << j << " sums to " << std::setprecision(17) << s
         << "; mass fractions must sum to 1 (allowed error " << sum_tol << ")";
      throw InputError(os.str());
    }
  }
  x.close_columns();
  return x;
}

std::vector<double> BreakageMatrix::apply(const std::vector<double>& m) const {
  std::vector<double> out(n_, 0.0);
  for (int i = 0; i < n_; ++i)
    for (int j = 0; j <= i; ++j) out[i] += (*this)(i, j) * m[j];
  return out;
}

double BreakageMatrix::max_column_sum_error() const {
  double e = 0;
  for (int j = 0; j < n_; ++j) {
    double s = 0;
    for (int i = 0; i < n_; ++i) s += (*this)(i, j);
    e = std::max(e, std::fabs(s - 1.0));
  }
  return e;
}

double BreakageMatrix::max_upper_entry() const {
  double e = 0;
  for (int i = 0; i < n_; ++i)
    for (int j = i + 1; j < n_; ++j) e = std::max(e, std::fabs((*this)(i, j)));
  return e;
}

double BreakageMatrix::min_entry() const { return a_.empty() ? 0.0 : *std::min_element(a_.begin(), a_.end()); }

void BreakageMatrix::close_columns() {
  for (int j = 0; j < n_; ++j) {
    double f = 0;
    for (int i = j + 1; i < n_; ++i) f += (*this)(i, j);
    at(j, j) = 1.0 - f;
  }
}

void BreakageMatrix::check(const std::string& what, double tol) const {
  std::ostringstream os;
  os << std::setprecision(17);
  if (max_column_sum_error() > tol) {
    os << what << ": breakage matrix does not conserve mass (column sum error " << max_column_sum_error() << " > "
       << tol << ")";
    throw NumericalError(os.str());
  }
  if (max_upper_entry() != 0.0) {
    os << what << ": breakage matrix moves mass to a coarser class (upper entry " << max_upper_entry() << ")";
    throw NumericalError(os.str());
  }
  if (min_entry() < 0.0) {
    os << what << ": breakage matrix has a negative entry " << min_entry();
    throw NumericalError(os.str());
  }
}

double FragmentDistribution::cumulative(double y, double x) const {
  if (y <= 0.0) return 0.0;
  const double r = std::min(1.0, y / x);
  if (kind == Kind::VogelPeukert) return 0.5 * std::pow(r, q) * (1.0 + std::tanh((y - y_min) / y_min));
  return phi * std::pow(r, gamma) + (1.0 - phi) * std::pow(r, beta);
}

BreakageMatrix fragment_matrix(const SizeClasses& c, const FragmentDistribution& dist) {
  const int n = c.size();
  BreakageMatrix b(n);
  for (int j = 0; j < n - 1; ++j) {
    const double x = c.diameters[j];
    for (int i = j + 1; i < n; ++i) b.at(i, j) = dist.cumulative(c.upper(i), x) - dist.cumulative(c.lower(i), x);
  }
  b.close_columns();
  b.check("fragment distribution");
  return b;
}

BreakageMatrix vogel_peukert_matrix(const SizeClasses& c, const VogelPeukertSelection& sel, const BreakageMatrix& b,
                                    const std::vector<double>& v) {
  std::vector<double> s(c.size(), 0.0);
  for (int j = 0; j < c.size() - 1; ++j) s[j] = sel(c.diameters[j], v[j]);
  return BreakageMatrix::from_selection(s, b);
}

}  // namespace granflow::breakage
