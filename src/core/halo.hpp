// SPDX-License-Identifier: BSD-3-Clause
// Halo exchange of cell fields between ranks: each rank sends the owned cells that are ghosts on
// a neighbour rank and receives its own ghost cells [n_owned, n_local). Both sides list a
// neighbour's cells in ascending global id, so no index lists travel at run time.
//
// One exchange: one Kokkos kernel packs every send cell's values (all classes / components) into
// a device buffer, MPI_Irecv/MPI_Isend per neighbour rank move the blocks, MPI_Waitall, and one
// kernel unpacks into the ghost cells. By default the buffers are staged through host mirrors
// (deep_copy; a no-op on host backends); with gpu_aware the device pointers go to MPI directly
// (needs a CUDA-aware MPI). Works for Views of rank 1 (cell), 2 (cell, class) and 3
// (cell, class, xyz) with the cell index first. With one rank, or no neighbours, it does nothing.
#pragma once

#include <utility>
#include <vector>

#include "core/partition.hpp"
#include "core/types.hpp"

namespace granflow {

class Halo {
 public:
  Halo() = default;
  // From the local mesh and its decomposition; no communication.
  Halo(const Mesh& local, const Decomposition& dec);

  template <class V>
  void exchange(const V& v) const;

  int neighbours() const { return static_cast<int>(ranks_.size()); }
  const std::vector<int>& neighbour_ranks() const { return ranks_; }
  Index send_cells() const { return send_off_.empty() ? 0 : send_off_.back(); }
  Index recv_cells() const { return recv_off_.empty() ? 0 : recv_off_.back(); }
  void set_gpu_aware(bool on) { gpu_aware_ = on; }
  long exchanges() const { return exchanges_; }

 private:
  using Buffer = Kokkos::View<Real*, Layout, MemSpace>;
  // Posts the receives and sends for `width` values per cell and waits for all of them.
  void communicate(const Real* send, Real* recv, Index width) const;
  void ensure_buffers(std::size_t n_send, std::size_t n_recv) const;

  std::vector<int> ranks_;                       // neighbour ranks, ascending
  std::vector<Index> send_off_{0}, recv_off_{0};  // per neighbour, in cells
  IndexView send_idx_, recv_idx_;                 // local cell ids
  bool gpu_aware_ = false;
  mutable Buffer send_buf_, recv_buf_;
  mutable Buffer::HostMirror send_host_, recv_host_;
  mutable long exchanges_ = 0;
};

namespace halo_detail {
template <class V>
KOKKOS_INLINE_FUNCTION Real& at(const V& v, Index c, Index j, Index n1) {
  if constexpr (static_cast<int>(V::rank) == 1) {
    (void)j;
    (void)n1;
    return v(c);
  } else if constexpr (static_cast<int>(V::rank) == 2) {
    (void)n1;
    return v(c, j);
  } else {
    return v(c, j % n1, j / n1);
  }
}
}  // namespace halo_detail

template <class V>
void Halo::exchange(const V& v) const {
  static_assert(static_cast<int>(V::rank) >= 1 && static_cast<int>(V::rank) <= 3, "Halo::exchange: rank 1, 2 or 3");
  if (ranks_.empty()) return;
  const Index n1 = static_cast<int>(V::rank) >= 2 ? static_cast<Index>(v.extent(1)) : 1;
  const Index n2 = static_cast<int>(V::rank) >= 3 ? static_cast<Index>(v.extent(2)) : 1;
  const Index width = n1 * n2;  // values per cell
  const Index ns = send_cells(), nr = recv_cells();
  ensure_buffers(static_cast<std::size_t>(ns) * width, static_cast<std::size_t>(nr) * width);
  auto sbuf = send_buf_;
  auto rbuf = recv_buf_;
  auto sidx = send_idx_;
  auto ridx = recv_idx_;
  Kokkos::parallel_for(
      GF_LABEL("halo_pack"), CellPolicy(0, ns * width), KOKKOS_LAMBDA(const Index i) {
        const Index s = i / width, j = i % width;
        sbuf(i) = halo_detail::at(v, sidx(s), j, n1);
      });
  if (gpu_aware_) {
    Kokkos::fence();
    communicate(sbuf.data(), rbuf.data(), width);
  } else {
    const auto sr = std::make_pair(std::size_t(0), static_cast<std::size_t>(ns) * width);
    const auto rr = std::make_pair(std::size_t(0), static_cast<std::size_t>(nr) * width);
    Kokkos::deep_copy(Kokkos::subview(send_host_, sr), Kokkos::subview(sbuf, sr));
    communicate(send_host_.data(), recv_host_.data(), width);
    Kokkos::deep_copy(Kokkos::subview(rbuf, rr), Kokkos::subview(recv_host_, rr));
  }
  Kokkos::parallel_for(
      GF_LABEL("halo_unpack"), CellPolicy(0, nr * width), KOKKOS_LAMBDA(const Index i) {
        const Index r = i / width, j = i % width;
        halo_detail::at(v, ridx(r), j, n1) = rbuf(i);
      });
  ++exchanges_;
}

}  // namespace granflow
