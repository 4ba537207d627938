// SPDX-License-Identifier: BSD-3-Clause
// A velocity-dependent breakage operator X(v) in a form a device kernel can evaluate: either
// tabulated matrices at velocity nodes (from impact-test regression or given directly),
// interpolated linearly in velocity, or the Vogel-Peukert selection function times a fixed
// fragment matrix. Column j of X is evaluated at the impact velocity of class j.
#pragma once

#include <string>
#include <vector>

#include <Kokkos_Core.hpp>

#include "core/types.hpp"
#include "models/breakage/breakage_matrix.hpp"

namespace granflow::breakage {

enum class OperatorKind : int { Tabulated = 0, VogelPeukert = 1 };

// Status of one column evaluation (0 = fine). Kept as ints: device code cannot throw.
enum ColumnStatus : int { kColumnOk = 0, kBelowTable = 1, kAboveTable = 2, kNegativeEntry = 3 };

// Host description, built from the case.
struct BreakageOperator {
  OperatorKind kind = OperatorKind::Tabulated;
  int n = 0;
  // Tabulated: strictly increasing velocities (m/s) and one matrix per velocity.
  std::vector<double> velocities;
  std::vector<BreakageMatrix> matrices;
  bool extrapolate = false;  // linear extrapolation beyond the last node (else an error status)
  // Vogel-Peukert.
  VogelPeukertSelection selection;
  std::vector<double> diameters;
  BreakageMatrix fragments;

  // Checks every node matrix (conservation 1e-13, lower triangular, non-negative) and the node
  // order. Throws NumericalError / InputError naming `where`.
  void validate(const std::string& where) const;
};

// View form for memory space M (device for kernels, host for tests and diagnostics).
template <class M>
struct BreakageOperatorViews {
  int kind = 0;
  int n = 0;
  int n_nodes = 0;
  int extrapolate = 0;
  Kokkos::View<const double*, M> velocity;   // (nodes)
  Kokkos::View<const double***, M> matrix;   // (nodes, n, n)
  Kokkos::View<const double*, M> diameter;   // (n)
  Kokkos::View<const double**, M> fragment;  // (n, n)
  VogelPeukertSelection selection;

  // Writes column j of X(v) into col[0..n) and returns a ColumnStatus. The diagonal is set as the
  // complement of the fragments, so the column sums to 1 to round-off. On an error status the
  // column is the identity column (nothing broken) and `col` must not be used as a result.
  KOKKOS_INLINE_FUNCTION int column(int j, double v, double* col) const {
    for (int i = 0; i < n; ++i) col[i] = 0.0;
    col[j] = 1.0;
    if (j == n - 1) return kColumnOk;  // the finest class cannot break further
    double frag = 0.0;
    if (kind == static_cast<int>(OperatorKind::VogelPeukert)) {
      const double s = selection(diameter(j), v);
      for (int i = j + 1; i < n; ++i) {
        col[i] = s * fragment(i, j);
        frag += col[i];
      }
      col[j] = 1.0 - frag;
      return kColumnOk;
    }
    if (v < velocity(0)) return kBelowTable;
    int k = 0;  // interval [k, k+1]
    if (n_nodes == 1) {
      if (v > velocity(0)) return kAboveTable;
      for (int i = j + 1; i < n; ++i) {
        col[i] = matrix(0, i, j);
        frag += col[i];
      }
      col[j] = 1.0 - frag;
      return kColumnOk;
    }
    if (v > velocity(n_nodes - 1)) {
      if (!extrapolate) return kAboveTable;
      k = n_nodes - 2;
    } else {
      while (k < n_nodes - 2 && v > velocity(k + 1)) ++k;
    }
    const double t = (v - velocity(k)) / (velocity(k + 1) - velocity(k));
    for (int i = j + 1; i < n; ++i) {
      col[i] = (1.0 - t) * matrix(k, i, j) + t * matrix(k + 1, i, j);
      frag += col[i];
    }
    col[j] = 1.0 - frag;
    for (int i = j; i < n; ++i)
      if (col[i] < 0.0) {
        for (int l = 0; l < n; ++l) col[l] = 0.0;
        col[j] = 1.0;
        return kNegativeEntry;
      }
    return kColumnOk;
  }
};

// Copies the operator into Views of memory space M (labelled allocations).
template <class M>
BreakageOperatorViews<M> make_operator_views(const BreakageOperator& op) {
  BreakageOperatorViews<M> out;
  out.kind = static_cast<int>(op.kind);
  out.n = op.n;
  out.extrapolate = op.extrapolate ? 1 : 0;
  out.selection = op.selection;
  const int nn = op.kind == OperatorKind::Tabulated ? static_cast<int>(op.velocities.size()) : 0;
  out.n_nodes = nn;
  Kokkos::View<double*, M> vel(GF_LABEL("breakage_velocity"), nn > 0 ? nn : 1);
  Kokkos::View<double***, M> mat(GF_LABEL("breakage_matrix"), nn > 0 ? nn : 1, op.n, op.n);
  Kokkos::View<double*, M> dia(GF_LABEL("breakage_diameter"), op.n);
  Kokkos::View<double**, M> frag(GF_LABEL("breakage_fragment"), op.n, op.n);
  auto hv = Kokkos::create_mirror_view(vel);
  auto hm = Kokkos::create_mirror_view(mat);
  auto hd = Kokkos::create_mirror_view(dia);
  auto hf = Kokkos::create_mirror_view(frag);
  Kokkos::deep_copy(hv, 0.0);
  Kokkos::deep_copy(hm, 0.0);
  Kokkos::deep_copy(hd, 0.0);
  Kokkos::deep_copy(hf, 0.0);
  for (int k = 0; k < nn; ++k) {
    hv(k) = op.velocities[k];
    for (int i = 0; i < op.n; ++i)
      for (int j = 0; j < op.n; ++j) hm(k, i, j) = op.matrices[k](i, j);
  }
  if (op.kind == OperatorKind::VogelPeukert) {
    for (int i = 0; i < op.n; ++i) {
      hd(i) = op.diameters[i];
      for (int j = 0; j < op.n; ++j) hf(i, j) = op.fragments(i, j);
    }
  }
  Kokkos::deep_copy(vel, hv);
  Kokkos::deep_copy(mat, hm);
  Kokkos::deep_copy(dia, hd);
  Kokkos::deep_copy(frag, hf);
  out.velocity = vel;
  out.matrix = mat;
  out.diameter = dia;
  out.fragment = frag;
  return out;
}

// Host evaluation of the full X for per-class velocities v (column j at v[j]); throws InputError
// naming `where` when a velocity lies outside the table and extrapolation is off.
BreakageMatrix evaluate(const BreakageOperatorViews<HostMemSpace>& op, const std::vector<double>& v,
                        const std::string& where);

}  // namespace granflow::breakage
