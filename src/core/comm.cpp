// SPDX-License-Identifier: BSD-3-Clause
// World communicator wrapper; MPI calls only when compiled in and initialised.
#include "core/comm.hpp"

#include "core/compensated_sum.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <cstdlib>
#include <numeric>

#ifdef GRANFLOW_HAVE_MPI
#include <mpi.h>
#endif

namespace granflow {

Comm& Comm::world() {
  static Comm c;
  return c;
}

bool mpi_compiled() {
#ifdef GRANFLOW_HAVE_MPI
  return true;
#else
  return false;
#endif
}

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "MV2_COMM_WORLD_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

MpiSession::MpiSession(int& argc, char**& argv) {
#ifdef GRANFLOW_HAVE_MPI
  if (!launched_by_mpi()) return;
  int already = 0;
  MPI_Initialized(&already);
  if (!already) {
    MPI_Init(&argc, &argv);
    initialised_ = true;
  }
  Comm& c = Comm::world();
  MPI_Comm_rank(MPI_COMM_WORLD, &c.rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &c.size_);
  c.active_ = true;
#else
  (void)argc;
  (void)argv;
#endif
}

MpiSession::~MpiSession() {
#ifdef GRANFLOW_HAVE_MPI
  if (initialised_) {
    int done = 0;
    MPI_Finalized(&done);
    if (!done) MPI_Finalize();
  }
  Comm& c = Comm::world();
  c.active_ = false;
  c.rank_ = 0;
  c.size_ = 1;
#endif
}

#ifdef GRANFLOW_HAVE_MPI
#define GF_MPI_ACTIVE (active_ && size_ > 1)
#else
#define GF_MPI_ACTIVE false
#endif

double Comm::max(double v) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
#endif
  return v;
}

double Comm::min(double v) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
#endif
  return v;
}

long Comm::max(long v) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_LONG, MPI_MAX, MPI_COMM_WORLD);
#endif
  return v;
}

bool Comm::any(bool v) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) {
    int i = v ? 1 : 0;
    MPI_Allreduce(MPI_IN_PLACE, &i, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
    return i != 0;
  }
#endif
  return v;
}

std::vector<double> Comm::allgather(const std::vector<double>& v) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) {
    std::vector<double> all(v.size() * static_cast<std::size_t>(size_));
    MPI_Allgather(v.data(), static_cast<int>(v.size()), MPI_DOUBLE, all.data(), static_cast<int>(v.size()), MPI_DOUBLE,
                  MPI_COMM_WORLD);
    return all;
  }
#endif
  return v;
}

std::vector<double> Comm::allgatherv(const std::vector<double>& v) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) {
    int n = static_cast<int>(v.size());
    std::vector<int> counts(static_cast<std::size_t>(size_)), displs(static_cast<std::size_t>(size_), 0);
    MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
    for (int r = 1; r < size_; ++r) displs[r] = displs[r - 1] + counts[r - 1];
    std::vector<double> all(static_cast<std::size_t>(displs[size_ - 1] + counts[size_ - 1]));
    MPI_Allgatherv(v.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, MPI_COMM_WORLD);
    return all;
  }
#endif
  return v;
}

std::vector<double> Comm::sum_ordered(const std::vector<double>& v) const {
  if (!GF_MPI_ACTIVE) return v;
  const std::vector<double> all = allgather(v);
  // Compensated over the ranks too, so R partial sums add to the 1-rank value to ~one rounding.
  std::vector<CompensatedSum> acc(v.size());
  for (int r = 0; r < size_; ++r)
    for (std::size_t i = 0; i < v.size(); ++i) acc[i].add(all[static_cast<std::size_t>(r) * v.size() + i]);
  std::vector<double> s(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) s[i] = acc[i].value();
  return s;
}

double Comm::sum_ordered(double v) const { return sum_ordered(std::vector<double>{v})[0]; }

namespace {
#ifdef GRANFLOW_HAVE_MPI
template <class T>
std::vector<T> gatherv_impl(const std::vector<T>& v, int root, int rank, int size, MPI_Datatype type) {
  int n = static_cast<int>(v.size());
  std::vector<int> counts(rank == root ? size : 0), displs;
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, root, MPI_COMM_WORLD);
  std::vector<T> out;
  if (rank == root) {
    displs.assign(size, 0);
    for (int r = 1; r < size; ++r) displs[r] = displs[r - 1] + counts[r - 1];
    out.resize(static_cast<std::size_t>(displs[size - 1] + counts[size - 1]));
  }
  MPI_Gatherv(v.data(), n, type, out.data(), counts.data(), displs.data(), type, root, MPI_COMM_WORLD);
  return out;
}
#endif
}  // namespace

std::vector<double> Comm::gatherv(const std::vector<double>& v, int root) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) return gatherv_impl(v, root, rank_, size_, MPI_DOUBLE);
#endif
  (void)root;
  return v;
}

std::vector<int> Comm::gatherv(const std::vector<int>& v, int root) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) return gatherv_impl(v, root, rank_, size_, MPI_INT);
#endif
  (void)root;
  return v;
}

std::vector<double> Comm::scatterv(const std::vector<double>& all, const std::vector<int>& counts, int root) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) {
    std::vector<int> displs;
    if (rank_ == root) {
      if (static_cast<int>(counts.size()) != size_) throw Error("Comm::scatterv: one count per rank is needed");
      displs.assign(size_, 0);
      for (int r = 1; r < size_; ++r) displs[r] = displs[r - 1] + counts[r - 1];
      if (static_cast<std::size_t>(displs[size_ - 1] + counts[size_ - 1]) != all.size())
        throw Error("Comm::scatterv: counts do not add up to the data");
    }
    int n = 0;
    MPI_Scatter(counts.data(), 1, MPI_INT, &n, 1, MPI_INT, root, MPI_COMM_WORLD);
    std::vector<double> mine(static_cast<std::size_t>(n));
    MPI_Scatterv(all.data(), counts.data(), displs.data(), MPI_DOUBLE, mine.data(), n, MPI_DOUBLE, root,
                 MPI_COMM_WORLD);
    return mine;
  }
#endif
  (void)counts;
  (void)root;
  return all;
}

void Comm::bcast(std::vector<double>& v, int root) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) {
    int n = static_cast<int>(v.size());
    MPI_Bcast(&n, 1, MPI_INT, root, MPI_COMM_WORLD);
    v.resize(static_cast<std::size_t>(n));
    MPI_Bcast(v.data(), n, MPI_DOUBLE, root, MPI_COMM_WORLD);
  }
#endif
  (void)v;
  (void)root;
}

void Comm::bcast(std::vector<int>& v, int root) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) {
    int n = static_cast<int>(v.size());
    MPI_Bcast(&n, 1, MPI_INT, root, MPI_COMM_WORLD);
    v.resize(static_cast<std::size_t>(n));
    MPI_Bcast(v.data(), n, MPI_INT, root, MPI_COMM_WORLD);
  }
#endif
  (void)v;
  (void)root;
}

void Comm::bcast(std::string& s, int root) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) {
    int n = static_cast<int>(s.size());
    MPI_Bcast(&n, 1, MPI_INT, root, MPI_COMM_WORLD);
    s.resize(static_cast<std::size_t>(n));
    MPI_Bcast(&s[0], n, MPI_CHAR, root, MPI_COMM_WORLD);
  }
#endif
  (void)s;
  (void)root;
}

void Comm::bcast(int& v, int root) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) MPI_Bcast(&v, 1, MPI_INT, root, MPI_COMM_WORLD);
#endif
  (void)v;
  (void)root;
}

namespace {
constexpr std::size_t kPiece = std::size_t(1) << 30;
}

void Comm::send(const std::string& bytes, int dest) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) {
    unsigned long long n = bytes.size();
    MPI_Send(&n, 1, MPI_UNSIGNED_LONG_LONG, dest, 7, MPI_COMM_WORLD);
    for (std::size_t p = 0; p < bytes.size(); p += kPiece) {
      const int len = static_cast<int>(std::min(kPiece, bytes.size() - p));
      MPI_Send(bytes.data() + p, len, MPI_BYTE, dest, 8, MPI_COMM_WORLD);
    }
    return;
  }
#endif
  (void)bytes;
  (void)dest;
  throw Error("Comm::send: no other rank");
}

std::string Comm::recv(int source) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) {
    unsigned long long n = 0;
    MPI_Recv(&n, 1, MPI_UNSIGNED_LONG_LONG, source, 7, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    std::string bytes(static_cast<std::size_t>(n), '\0');
    for (std::size_t p = 0; p < bytes.size(); p += kPiece) {
      const int len = static_cast<int>(std::min(kPiece, bytes.size() - p));
      MPI_Recv(&bytes[p], len, MPI_BYTE, source, 8, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    }
    return bytes;
  }
#endif
  (void)source;
  throw Error("Comm::recv: no other rank");
}

void Comm::barrier() const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) MPI_Barrier(MPI_COMM_WORLD);
#endif
}

void Comm::abort(int code) const {
#ifdef GRANFLOW_HAVE_MPI
  if (GF_MPI_ACTIVE) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

}  // namespace granflow
