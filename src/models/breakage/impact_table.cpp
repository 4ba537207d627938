// SPDX-License-Identifier: BSD-3-Clause
// Reading impact-test tables and regressing breakage matrices from them.
#include "models/breakage/impact_table.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "core/input_file.hpp"

namespace granflow::breakage {

namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
  }
  return out;
}

// Householder QR least squares: minimises |A x - b| for A (m x n, column-major), m >= n.
// Returns false when a diagonal of R is below rank_tol * max |R_kk| (rank deficient).
bool least_squares_qr(std::vector<double> a, std::vector<double> b, int m, int n, std::vector<double>& x,
                      int& bad_column) {
  auto A = [&](int i, int j) -> double& { return a[static_cast<std::size_t>(j) * m + i]; };
  std::vector<double> rdiag(n, 0.0);
  for (int k = 0; k < n; ++k) {
    double norm = 0;
    for (int i = k; i < m; ++i) norm += A(i, k) * A(i, k);
    norm = std::sqrt(norm);
    if (norm == 0.0) {
      rdiag[k] = 0.0;
      continue;
    }
    const double alpha = A(k, k) > 0 ? -norm : norm;
    // v = a_k - alpha e_k, stored in place
    A(k, k) -= alpha;
    double vnorm2 = 0;
    for (int i = k; i < m; ++i) vnorm2 += A(i, k) * A(i, k);
    for (int j = k + 1; j < n; ++j) {
      double s = 0;
      for (int i = k; i < m; ++i) s += A(i, k) * A(i, j);
      const double f = 2.0 * s / vnorm2;
      for (int i = k; i < m; ++i) A(i, j) -= f * A(i, k);
    }
    double s = 0;
    for (int i = k; i < m; ++i) s += A(i, k) * b[i];
    const double f = 2.0 * s / vnorm2;
    for (int i = k; i < m; ++i) b[i] -= f * A(i, k);
    rdiag[k] = alpha;
  }
  double rmax = 0;
  for (double r : rdiag) rmax = std::max(rmax, std::fabs(r));
  for (int k = 0; k < n; ++k) {
    if (!(std::fabs(rdiag[k]) > 1e-12 * rmax)) {
      bad_column = k;
      return false;
    }
  }
  x.assign(n, 0.0);
  for (int k = n - 1; k >= 0; --k) {
    double s = b[k];
    for (int j = k + 1; j < n; ++j) s -= A(k, j) * x[j];
    x[k] = s / rdiag[k];
  }
  return true;
}

}  // namespace

std::vector<ImpactTest> read_impact_tests(const std::string& path, int n, double sum_tol) {
  // A regular file of at most input_size_limit(InputKind::ImpactTable) bytes (core/input_file.hpp).
  std::istringstream in(read_input_file(path, InputKind::ImpactTable));
  std::vector<ImpactTest> tests;
  std::string line;
  int lineno = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++lineno;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const auto cells = split_csv(line);
    if (!header) {
      std::vector<std::string> want{"velocity"};
      for (int i = 0; i < n; ++i) want.push_back("feed_" + std::to_string(i));
      for (int i = 0; i < n; ++i) want.push_back("product_" + std::to_string(i));
      if (cells != want) {
        std::string w;
        for (std::size_t i = 0; i < want.size(); ++i) w += (i ? "," : "") + want[i];
        throw InputError(path + ":" + std::to_string(lineno) + ": header must be '" + w + "' for the case's " +
                         std::to_string(n) + " size classes");
      }
      header = true;
      continue;
    }
    if (static_cast<int>(cells.size()) != 2 * n + 1)
      throw InputError(path + ":" + std::to_string(lineno) + ": row has " + std::to_string(cells.size()) +
                       " columns, expected " + std::to_string(2 * n + 1));
    std::vector<double> v(cells.size());
    for (std::size_t c = 0; c < cells.size(); ++c) {
      std::size_t used = 0;
      try {
        v[c] = std::stod(cells[c], &used);
      } catch (...) {
        used = 0;
      }
      if (used != cells[c].size() || cells[c].empty() || !std::isfinite(v[c]))
        throw InputError(path + ":" + std::to_string(lineno) + ": column " + std::to_string(c + 1) +
                         (cells[c].empty() ? " is empty" : " is not a number") + " (a finite number is needed)");
    }
    ImpactTest t;
    t.line = lineno;
    t.velocity = v[0];
    if (!(t.velocity >= 0.0)) {
      std::ostringstream os;
      os << path << ":" << lineno << ": velocity " << t.velocity << " m/s is outside the allowed range [0, inf)";
      throw InputError(os.str());
    }
    t.feed.assign(v.begin() + 1, v.begin() + 1 + n);
    t.product.assign(v.begin() + 1 + n, v.end());
    for (const auto* part : {&t.feed, &t.product}) {
      const char* name = part == &t.feed ? "feed" : "product";
      double s = 0;
      for (int i = 0; i < n; ++i) {
        const double f = (*part)[i];
        if (!(f >= 0.0 && f <= 1.0)) {
          std::ostringstream os;
          os << path << ":" << lineno << ": " << name << "_" << i << " = " << f
             << " is outside the allowed range [0, 1]";
          throw InputError(os.str());
        }
        s += f;
      }
      if (std::fabs(s - 1.0) > sum_tol) {
        std::ostringstream os;
        os << std::setprecision(12) << path << ":" << lineno << ": " << name << " fractions sum to " << s
           << ", they must sum to 1 (allowed error " << sum_tol << ")";
        throw InputError(os.str());
      }
    }
    tests.push_back(std::move(t));
  }
  if (!header) throw InputError(path + ": no header row found");
  if (tests.empty()) throw InputError(path + ": the table has no test rows");
  return tests;
}

std::vector<FittedMatrix> regress_breakage_matrices(const std::vector<ImpactTest>& tests, int n,
                                                    const std::string& where, int* zeroed, double neg_tol) {
  std::map<double, std::vector<const ImpactTest*>> by_v;
  for (const auto& t : tests) {
    if (static_cast<int>(t.feed.size()) != n || static_cast<int>(t.product.size()) != n)
      throw InputError(where + ": an impact test has the wrong number of classes (expected " + std::to_string(n) + ")");
    by_v[t.velocity].push_back(&t);
  }
  // Unknown u <-> (i, j), i > j, column by column.
  std::vector<std::pair<int, int>> unk;
  std::vector<std::vector<int>> index(n, std::vector<int>(n, -1));
  for (int j = 0; j < n; ++j)
    for (int i = j + 1; i < n; ++i) {
      index[i][j] = static_cast<int>(unk.size());
      unk.emplace_back(i, j);
    }
  const int nu = static_cast<int>(unk.size());
  int n_zeroed = 0;
  std::vector<FittedMatrix> fits;
  for (const auto& kv : by_v) {
    const double vel = kv.first;
    const auto& group = kv.second;
    std::ostringstream at;
    at << where << ": tests at " << vel << " m/s";
    // Every class that can break (all but the finest) must be fed in some test.
    for (int j = 0; j < n - 1; ++j) {
      double fed = 0;
      for (const auto* t : group) fed += t->feed[j];
      if (!(fed > 0.0))
        throw InputError(at.str() + ": class " + std::to_string(j) +
                         " is never fed, so its breakage column cannot be regressed; add a test with feed_" +
                         std::to_string(j) + " > 0 at this velocity");
    }
    // Residual equations per test e and class i:
    //   sum_{j<i} X_ij f_j - (sum_{k>i} X_ki) f_i = p_i - f_i
    const int m = static_cast<int>(group.size()) * n;
    if (m < nu)
      throw InputError(at.str() + ": " + std::to_string(group.size()) + " tests give " + std::to_string(m) +
                       " equations for " + std::to_string(nu) + " unknown matrix entries; add tests");
    std::vector<double> a(static_cast<std::size_t>(m) * nu, 0.0), b(m, 0.0);
    int row = 0;
    for (const auto* t : group) {
      for (int i = 0; i < n; ++i, ++row) {
        for (int j = 0; j < i; ++j) a[static_cast<std::size_t>(index[i][j]) * m + row] += t->feed[j];
        for (int k = i + 1; k < n; ++k) a[static_cast<std::size_t>(index[k][i]) * m + row] -= t->feed[i];
        b[row] = t->product[i] - t->feed[i];
      }
    }
    std::vector<double> x;
    int bad = -1;
    if (!least_squares_qr(a, b, m, nu, x, bad))
      throw InputError(at.str() + ": the tests do not determine entry X[" + std::to_string(unk[bad].first) + "][" +
                       std::to_string(unk[bad].second) + "] (rank-deficient regression); add tests with other feeds");
    FittedMatrix fm;
    fm.velocity = vel;
    fm.tests = static_cast<int>(group.size());
    fm.matrix = BreakageMatrix(n);
    for (int u = 0; u < nu; ++u) {
      double xv = x[u];
      if (xv < -neg_tol) {
        std::ostringstream os;
        os << at.str() << ": regression gives a negative entry X[" << unk[u].first << "][" << unk[u].second
           << "] = " << xv << " (inconsistent data: allowed >= " << -neg_tol << ")";
        throw InputError(os.str());
      }
      if (xv < 0.0) {
        xv = 0.0;
        ++n_zeroed;
      }
      fm.matrix.at(unk[u].first, unk[u].second) = xv;
    }
    fm.matrix.close_columns();
    for (int j = 0; j < n; ++j)
      if (fm.matrix(j, j) < 0.0) {
        std::ostringstream os;
        os << at.str() << ": regression sends more than all of class " << j << " to finer classes (X[" << j << "]["
           << j << "] = " << fm.matrix(j, j) << ", allowed [0, 1])";
        throw InputError(os.str());
      }
    double ss = 0, mx = 0;
    for (const auto* t : group) {
      const auto pr = fm.matrix.apply(t->feed);
      for (int i = 0; i < n; ++i) {
        const double r = t->product[i] - pr[i];
        ss += r * r;
        mx = std::max(mx, std::fabs(r));
      }
    }
    fm.residual_rms = std::sqrt(ss / m);
    fm.residual_max = mx;
    fits.push_back(std::move(fm));
  }
  if (zeroed) *zeroed = n_zeroed;
  return fits;
}

bool monotone_in_velocity(const std::vector<FittedMatrix>& fits, double tol) {
  for (std::size_t k = 1; k < fits.size(); ++k) {
    const auto& a = fits[k - 1].matrix;
    const auto& b = fits[k].matrix;
    const int n = a.size();
    for (int j = 0; j < n; ++j) {
      // cumulative mass in classes finer than i (i > j): sum_{l >= i} X_lj
      double ca = 0, cb = 0;
      for (int i = n - 1; i > j; --i) {
        ca += a(i, j);
        cb += b(i, j);
        if (cb < ca - tol) return false;
      }
    }
  }
  return true;
}

}  // namespace granflow::breakage
