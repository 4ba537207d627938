// SPDX-License-Identifier: BSD-3-Clause
// Halo send/receive lists and the non-blocking point-to-point part of the exchange.
#include "core/halo.hpp"

#include <algorithm>
#include <map>

#include "core/error.hpp"

#ifdef GRANFLOW_HAVE_MPI
#include <mpi.h>
#endif

namespace granflow {

namespace {
constexpr int kHaloTag = 7301;
}

Halo::Halo(const Mesh& local, const Decomposition& dec) {
  if (static_cast<Index>(dec.cell_rank.size()) != local.n_local || static_cast<Index>(dec.cell_gid.size()) != local.n_local)
    throw Error("Halo: the decomposition does not match the local mesh");
  const Index no = local.n_owned;
  // Receives: ghosts grouped by owner rank; ghosts are stored in ascending global id already.
  std::map<int, std::vector<Index>> recv, send;
  for (Index c = no; c < local.n_local; ++c) recv[dec.cell_rank[c]].push_back(c);
  // Sends: owned cells that share a face with a ghost of rank r are ghosts on r.
  auto fc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), local.face_cells);
  for (Index f = 0; f < local.n_interior_faces; ++f) {
    const Index a = fc(f, 0), b = fc(f, 1);
    if (a < no && b >= no) send[dec.cell_rank[b]].push_back(a);
    if (b < no && a >= no) send[dec.cell_rank[a]].push_back(b);
  }
  for (auto& [r, v] : send) {
    std::sort(v.begin(), v.end(), [&](Index x, Index y) { return dec.cell_gid[x] < dec.cell_gid[y]; });
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  for (const auto& [r, v] : recv) {
    (void)v;
    if (!send.count(r)) throw Error("Halo: rank " + std::to_string(r) + " owns ghosts here but gets nothing back");
  }
  std::vector<Index> sidx, ridx;
  for (const auto& [r, v] : send) {
    ranks_.push_back(r);
    sidx.insert(sidx.end(), v.begin(), v.end());
    send_off_.push_back(static_cast<Index>(sidx.size()));
    const auto it = recv.find(r);
    if (it != recv.end()) ridx.insert(ridx.end(), it->second.begin(), it->second.end());
    recv_off_.push_back(static_cast<Index>(ridx.size()));
  }
  send_idx_ = IndexView(GF_LABEL("halo_send_cells"), sidx.size());
  recv_idx_ = IndexView(GF_LABEL("halo_recv_cells"), ridx.size());
  auto hs = Kokkos::create_mirror_view(send_idx_);
  auto hr = Kokkos::create_mirror_view(recv_idx_);
  for (std::size_t i = 0; i < sidx.size(); ++i) hs(i) = sidx[i];
  for (std::size_t i = 0; i < ridx.size(); ++i) hr(i) = ridx[i];
  Kokkos::deep_copy(send_idx_, hs);
  Kokkos::deep_copy(recv_idx_, hr);
#ifndef GRANFLOW_HAVE_MPI
  if (!ranks_.empty()) throw Error("Halo: neighbour ranks in a build without MPI");
#endif
}

void Halo::ensure_buffers(std::size_t n_send, std::size_t n_recv) const {
  if (send_buf_.extent(0) < n_send) {
    send_buf_ = Buffer(Kokkos::view_alloc(GF_LABEL("halo_send_buffer"), Kokkos::WithoutInitializing), n_send);
    send_host_ = Kokkos::create_mirror_view(send_buf_);
  }
  if (recv_buf_.extent(0) < n_recv) {
    recv_buf_ = Buffer(Kokkos::view_alloc(GF_LABEL("halo_recv_buffer"), Kokkos::WithoutInitializing), n_recv);
    recv_host_ = Kokkos::create_mirror_view(recv_buf_);
  }
}

void Halo::communicate(const Real* send, Real* recv, Index width) const {
#ifdef GRANFLOW_HAVE_MPI
  const std::size_t n = ranks_.size();
  std::vector<MPI_Request> req(2 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Index b = recv_off_[i] * width, e = recv_off_[i + 1] * width;
    MPI_Irecv(recv + b, e - b, MPI_DOUBLE, ranks_[i], kHaloTag, MPI_COMM_WORLD, &req[i]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Index b = send_off_[i] * width, e = send_off_[i + 1] * width;
    MPI_Isend(send + b, e - b, MPI_DOUBLE, ranks_[i], kHaloTag, MPI_COMM_WORLD, &req[n + i]);
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
#else
  (void)send;
  (void)recv;
  (void)width;
#endif
}

}  // namespace granflow
