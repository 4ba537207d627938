// SPDX-License-Identifier: BSD-3-Clause
// The process group a run is split over: MPI_COMM_WORLD when the binary was started by an MPI
// launcher (mpirun/mpiexec/srun) in a build with GRANFLOW_ENABLE_MPI, otherwise one rank and
// every operation is the identity. No MPI header leaks from here: callers stay MPI-agnostic.
//
// Reductions that sum floating-point values go through sum_ordered: the per-rank partial sums are
// gathered and added in rank order on every rank, with compensation (core/compensated_sum.hpp), so
// the result is the same on all ranks and from run to run for a given rank count, and R partial
// sums add to within about one rounding of their exact total.
#pragma once

#include <string>
#include <vector>

namespace granflow {

class Comm {
 public:
  // The world group (one rank until MpiSession initialised MPI under a launcher).
  static Comm& world();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }
  bool parallel() const { return size_ > 1; }

  double max(double v) const;
  double min(double v) const;
  long max(long v) const;
  bool any(bool v) const;  // logical or over ranks
  // Elementwise sum of equal-length vectors, added in rank order (deterministic).
  std::vector<double> sum_ordered(const std::vector<double>& v) const;
  double sum_ordered(double v) const;
  // Every rank's equal-length vector, concatenated in rank order, on every rank.
  std::vector<double> allgather(const std::vector<double>& v) const;
  // Every rank's vector (lengths may differ), concatenated in rank order, on every rank.
  std::vector<double> allgatherv(const std::vector<double>& v) const;
  // Variable-length gathers to `root` (concatenated in rank order there; empty elsewhere).
  std::vector<double> gatherv(const std::vector<double>& v, int root = 0) const;
  std::vector<int> gatherv(const std::vector<int>& v, int root = 0) const;
  // The inverse of gatherv: `all` (read on `root` only) is every rank's piece concatenated in rank
  // order, `counts` (root only) their lengths; each rank gets its own piece.
  std::vector<double> scatterv(const std::vector<double>& all, const std::vector<int>& counts, int root = 0) const;
  void bcast(std::vector<int>& v, int root = 0) const;
  void bcast(std::vector<double>& v, int root = 0) const;
  void bcast(std::string& s, int root = 0) const;
  void bcast(int& v, int root = 0) const;
  // Point to point: a byte string of any length (sent in pieces of at most 1 GiB).
  void send(const std::string& bytes, int dest) const;
  std::string recv(int source) const;
  void barrier() const;
  // Ends every rank's process with `code` (for failures that only some ranks see).
  [[noreturn]] void abort(int code) const;

 private:
  friend class MpiSession;
  int rank_ = 0;
  int size_ = 1;
  bool active_ = false;
};

// True when this build has MPI support compiled in.
bool mpi_compiled();
// True when the environment says an MPI launcher started this process (Open MPI, MPICH/PMI, PMIx).
bool launched_by_mpi();

// Brackets main(): initialises MPI (before Kokkos) when compiled in and launched by an MPI
// launcher, finalises it on destruction (after Kokkos::finalize). Plain `granflow run` never
// touches MPI, so the single-rank binary behaves as before.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

 private:
  bool initialised_ = false;
};

}  // namespace granflow
