// SPDX-License-Identifier: BSD-3-Clause
// Impact-test tables (e.g. a rotating-disc degradation tester: impact velocity x feed class ->
// product mass by class) and the regression of one breakage matrix per tested velocity from them,
// which is how the paper (Christakis et al. §2.2) built its matrices.
#pragma once

#include <string>
#include <vector>

#include "models/breakage/breakage_matrix.hpp"

namespace granflow::breakage {

struct ImpactTest {
  double velocity = 0;          // impact (normal) velocity, m/s
  std::vector<double> feed;     // feed mass fractions by class, sum 1
  std::vector<double> product;  // product mass fractions by class, sum 1
  int line = 0;                 // line in the source file (for messages), 0 when not from a file
};

// CSV: '#' comment lines, then a header `velocity,feed_0..feed_{n-1},product_0..product_{n-1}`
// and one row per test. Checks the class count, fractions in [0, 1] summing to 1 within
// `sum_tol`, velocities >= 0. Throws InputError naming the file, line and column.
std::vector<ImpactTest> read_impact_tests(const std::string& path, int n_classes, double sum_tol = 1e-6);

struct FittedMatrix {
  double velocity = 0;
  BreakageMatrix matrix;
  int tests = 0;              // number of tests at this velocity
  double residual_rms = 0;    // RMS of (product - X feed) over all tests and classes
  double residual_max = 0;    // max |product - X feed|
};

// Least-squares regression, one matrix per distinct velocity. Unknowns are the strictly lower
// entries X_ij (i > j); the diagonal is the exact complement, so every fitted matrix conserves
// mass to round-off by construction. Solved by Householder QR. A class that is never fed at a
// velocity (or any other rank deficiency) is an InputError naming `where`; so is a fitted entry
// below -neg_tol (inconsistent data). Entries in [-neg_tol, 0) are set to 0 and the column
// re-closed; the count is returned in `zeroed`.
std::vector<FittedMatrix> regress_breakage_matrices(const std::vector<ImpactTest>& tests, int n_classes,
                                                    const std::string& where, int* zeroed = nullptr,
                                                    double neg_tol = 1e-10);

// True when, for every feed class, the cumulative mass below each class edge does not decrease
// from one fitted velocity to the next (breakage grows with impact velocity).
bool monotone_in_velocity(const std::vector<FittedMatrix>& fits, double tol = 1e-12);

}  // namespace granflow::breakage
