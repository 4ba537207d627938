// SPDX-License-Identifier: BSD-3-Clause
// MPI worker for test_mpi_halo (started by mpiexec -n K): decomposes a box mesh, checks the local
// meshes against the global one (owned cells' faces in the global CSR order and orientation,
// geometry bit for bit, ghosts = face neighbours) and the halo exchange with a known pattern
// (every ghost value equals its owner's global id, for rank-1, rank-2 and rank-3 Views).
// Prints "halo ok rank R ..." per rank and exits 0 when every rank passed, 1 otherwise.
#include <Kokkos_Core.hpp>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/comm.hpp"
#include "core/generators.hpp"
#include "core/halo.hpp"
#include "core/partition.hpp"

using namespace granflow;

namespace {

int failures = 0;
void fail(const Comm& c, const std::string& what) {
  if (failures < 10) std::fprintf(stderr, "rank %d: %s\n", c.rank(), what.c_str());
  ++failures;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

void check_local_mesh(const Comm& comm, const Mesh& g, const Mesh& m, const Decomposition& dec) {
  auto goff = Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.cell_face_offsets);
  auto gcf = Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.cell_faces);
  auto gsg = Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.cell_face_sign);
  auto gfc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.face_cells);
  auto garea = Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.face_area);
  auto gn = Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.face_normal);
  auto loff = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_face_offsets);
  auto lcf = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_faces);
  auto lsg = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_face_sign);
  auto lfc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_cells);
  auto larea = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_area);
  auto ln = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_normal);
  for (Index c = 0; c < m.n_owned; ++c) {
    const Index gc = dec.cell_gid[c];
    if (dec.cell_rank[c] != comm.rank()) fail(comm, "owned cell with another rank");
    if (loff(c + 1) - loff(c) != goff(gc + 1) - goff(gc)) {
      fail(comm, "owned cell " + std::to_string(gc) + " has another face count");
      continue;
    }
    for (Index j = 0; j < loff(c + 1) - loff(c); ++j) {
      const Index lf = lcf(loff(c) + j), gf = gcf(goff(gc) + j);
      if (dec.face_gid[lf] != gf) fail(comm, "cell " + std::to_string(gc) + ": face order differs from the global CSR");
      if (lsg(loff(c) + j) != gsg(goff(gc) + j)) fail(comm, "cell " + std::to_string(gc) + ": face sign differs");
    }
    if (!same_bits(m.cell_volume_host(c), g.cell_volume_host(gc))) fail(comm, "cell volume bits differ");
    for (int d = 0; d < 3; ++d)
      if (!same_bits(m.cell_centroid_host(c, d), g.cell_centroid_host(gc, d))) fail(comm, "centroid bits differ");
  }
  for (Index f = 0; f < m.n_faces; ++f) {
    const Index gf = dec.face_gid[f];
    if (f > 0 && dec.face_gid[f - 1] >= gf) fail(comm, "local faces not in ascending global order");
    if (dec.cell_gid[lfc(f, 0)] != gfc(gf, 0)) fail(comm, "face owner differs from the global orientation");
    if ((lfc(f, 1) < 0) != (gfc(gf, 1) < 0) || (lfc(f, 1) >= 0 && dec.cell_gid[lfc(f, 1)] != gfc(gf, 1)))
      fail(comm, "face neighbour differs");
    if ((f < m.n_interior_faces) != (gf < g.n_interior_faces)) fail(comm, "interior/boundary split differs");
    if (!same_bits(larea(f), garea(gf))) fail(comm, "face area bits differ");
    for (int d = 0; d < 3; ++d)
      if (!same_bits(ln(f, d), gn(gf, d))) fail(comm, "face normal bits differ");
  }
  for (std::size_t p = 0; p < m.patches.size(); ++p)
    for (Index f = m.patches[p].face_begin; f < m.patches[p].face_end; ++f) {
      const Index gf = dec.face_gid[f];
      if (gf < g.patches[p].face_begin || gf >= g.patches[p].face_end) fail(comm, "patch range differs");
    }
  // Every ghost is a face neighbour of an owned cell and owned elsewhere.
  std::vector<char> touched(static_cast<std::size_t>(m.n_local), 0);
  for (Index f = 0; f < m.n_interior_faces; ++f) {
    if (lfc(f, 0) < m.n_owned) touched[lfc(f, 1)] = 1;
    if (lfc(f, 1) < m.n_owned) touched[lfc(f, 0)] = 1;
  }
  for (Index c = m.n_owned; c < m.n_local; ++c) {
    if (!touched[c]) fail(comm, "ghost " + std::to_string(dec.cell_gid[c]) + " touches no owned cell");
    if (dec.cell_rank[c] == comm.rank()) fail(comm, "ghost owned by this rank");
  }
  const double total = comm.sum_ordered(static_cast<double>(m.n_owned));
  if (total != g.n_owned) fail(comm, "owned cells do not add up to the global count");
}

void check_exchange(const Comm& comm, const Mesh& m, const Decomposition& dec, const Halo& halo) {
  const Index nl = m.n_local, no = m.n_owned;
  ScalarField s("s", nl);
  CellField q("q", nl, 5);
  GradField gr("g", nl, 3);
  auto hs = Kokkos::create_mirror_view(s);
  auto hq = Kokkos::create_mirror_view(q);
  auto hg = Kokkos::create_mirror_view(gr);
  for (Index c = 0; c < nl; ++c) {
    const double id = c < no ? dec.cell_gid[c] : -1.0;
    hs(c) = id;
    for (int k = 0; k < 5; ++k) hq(c, k) = c < no ? id * 10 + k : -1.0;
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) hg(c, k, d) = c < no ? id * 100 + k * 10 + d : -1.0;
  }
  Kokkos::deep_copy(s, hs);
  Kokkos::deep_copy(q, hq);
  Kokkos::deep_copy(gr, hg);
  halo.exchange(s);
  halo.exchange(q);
  halo.exchange(gr);
  halo.exchange(q);  // a second exchange of the same field changes nothing
  Kokkos::deep_copy(hs, s);
  Kokkos::deep_copy(hq, q);
  Kokkos::deep_copy(hg, gr);
  for (Index c = 0; c < nl; ++c) {
    const double id = dec.cell_gid[c];
    if (hs(c) != id) fail(comm, "scalar at local cell " + std::to_string(c) + " (global " + std::to_string(dec.cell_gid[c]) +
                                    ") = " + std::to_string(hs(c)));
    for (int k = 0; k < 5; ++k)
      if (hq(c, k) != id * 10 + k) fail(comm, "class field wrong at global cell " + std::to_string(dec.cell_gid[c]));
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d)
        if (hg(c, k, d) != id * 100 + k * 10 + d) fail(comm, "gradient field wrong at " + std::to_string(dec.cell_gid[c]));
  }
  if (comm.parallel() && halo.neighbours() == 0) fail(comm, "no neighbour rank");
}

}  // namespace

int main(int argc, char** argv) {
  MpiSession mpi(argc, argv);
  Kokkos::initialize(argc, argv);
  int rc = 0;
  {
    const Comm& comm = Comm::world();
    BoxSpec b;
    b.n = {9, 7, 3};
    b.hi = {0.9, 0.7, 0.3};
    const Mesh g = build_mesh(renumber_rcm(box_source(b)));
    Decomposition dec;
    const Mesh m = distribute_mesh(&g, comm, dec);  // only rank 0 reads g; the others check against it
    const Halo halo(m, dec);
    check_local_mesh(comm, g, m, dec);
    check_exchange(comm, m, dec, halo);
    std::printf("halo ok? rank %d: %d owned, %d ghosts, %d neighbours, %d failures\n", comm.rank(), m.n_owned,
                m.n_local - m.n_owned, halo.neighbours(), failures);
    std::fflush(stdout);
    if (failures == 0) std::printf("halo ok rank %d\n", comm.rank());
    std::fflush(stdout);
    rc = comm.any(failures > 0) ? 1 : 0;
  }
  Kokkos::finalize();
  return rc;
}
