// SPDX-License-Identifier: BSD-3-Clause
// A run's state as named arrays (CheckpointState), and the symmetric archive over it
// (StateArchive) through which scenes and models save and restore their state with one list:
// `void visit(StateArchive& a)` names every entry once, and the same code writes a checkpoint
// (a.saving()) or reads one back. The files, their checksum and the signal handling are in
// io/checkpoint.hpp; this layer knows nothing of HDF5.
//
// Multi-rank runs: cell fields go in with cells() (owned rows gathered to rank 0 in global cell
// order; on restore rank 0 scatters to every rank the rows of its owned and ghost cells), so a
// checkpoint is the one a 1-rank run writes; every other entry must hold the same value on every
// rank (loop scalars, reduced sums).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "core/types.hpp"

namespace granflow {

class Comm;
struct Decomposition;

// Named arrays of a checkpoint. Keys: letters, digits, '_' and '.'.
class CheckpointState {
 public:
  enum class Type : int { F64 = 1, I64 = 2, Text = 3 };
  struct Entry {
    Type type = Type::F64;
    std::vector<std::uint64_t> dims;  // row-major logical shape; {} for a scalar
    std::vector<double> f64;
    std::vector<std::int64_t> i64;
    std::string text;
    bool cells = false;  // rows are the global mesh's cells in global id order (put_cells)
  };

  void put(const std::string& key, double v);
  void put(const std::string& key, long v);
  void put(const std::string& key, int v) { put(key, static_cast<long>(v)); }
  void put(const std::string& key, const std::vector<double>& v);
  void put(const std::string& key, const std::vector<long>& v);
  void put(const std::string& key, const std::string& text);
  void put(const std::string& key, const char* text) { put(key, std::string(text)); }
  // Rank-2 table (rows of equal width), e.g. monitor rows or per-patch fluxes.
  void put(const std::string& key, const std::vector<std::vector<double>>& rows, std::size_t width);

  bool has(const std::string& key) const { return entries_.count(key) > 0; }
  double real(const std::string& key) const;
  long integer(const std::string& key) const;
  std::vector<double> reals(const std::string& key) const;
  std::vector<long> integers(const std::string& key) const;
  std::string text(const std::string& key) const;
  std::vector<std::vector<double>> table(const std::string& key) const;

  // Any View of rank 1-3 with floating or integer values, in any memory space and layout: copied
  // to the host and stored in logical (i, j, k) order, so a checkpoint is layout-independent.
  template <class V>
  void put_view(const std::string& key, const V& v);
  // Copies back into v; its extents must equal the stored shape (else Error naming the key).
  template <class V>
  void get_view(const std::string& key, const V& v) const;

  // A cell field (rank 1-3 floating View, cell index first) of a possibly decomposed mesh. One
  // rank: the same entry as put_view. Several ranks: collective; rows of the owned cells are
  // gathered to rank 0 in global cell order (the entry exists on rank 0 only).
  template <class V>
  void put_cells(const std::string& key, const V& v, const Decomposition& dec, const Comm& comm);
  // Collective inverse: every rank gets the rows of its local cells (owned and ghosts) from rank 0.
  // A missing entry or another shape is an Error on every rank.
  template <class V>
  void get_cells(const std::string& key, const V& v, const Decomposition& dec, const Comm& comm) const;

  // The entries without the cell fields as one byte string, and back (rank 0 -> other ranks).
  std::string pack_global() const;
  void unpack_global(const std::string& bytes);

  const std::map<std::string, Entry>& entries() const { return entries_; }
  Entry& raw(const std::string& key) { return entries_[key]; }
  const Entry& at(const std::string& key, Type type) const;  // Error naming the key if absent

 private:
  static void check_key(const std::string& key);
  void put_cell_rows(const std::string& key, const std::vector<double>& owned_rows,
                     const std::vector<std::uint64_t>& row_dims, const Decomposition& dec, const Comm& comm);
  std::vector<double> get_cell_rows(const std::string& key, const std::vector<std::uint64_t>& row_dims,
                                    const Decomposition& dec, const Comm& comm) const;
  std::map<std::string, Entry> entries_;
};

// Owned cells of a decomposition (out of line: keeps partition.hpp out of this header).
Index owned_cells(const Decomposition& dec);

// Saves into or restores from a CheckpointState with the same calls. Keys get the archive's
// prefix ("flow.", "transport.", …: nested() adds one), so a model's entries stay its own.
class StateArchive {
 public:
  static StateArchive saving_into(CheckpointState& s) { return StateArchive(&s, nullptr); }
  static StateArchive restoring_from(const CheckpointState& s, std::string source) {
    StateArchive a(nullptr, &s);
    a.source_ = std::move(source);
    return a;
  }
  bool saving() const { return out_ != nullptr; }
  // What the state is restored from (a checkpoint's path), for error messages; "" when saving.
  const std::string& source() const { return source_; }
  StateArchive nested(const std::string& prefix) const {
    StateArchive a = *this;
    a.prefix_ += prefix;
    return a;
  }
  bool has(const std::string& key) const { return saving() || in_->has(prefix_ + key); }
  // The state written into (saving) or read from (restoring), for helpers that handle whole
  // groups of entries (monitor rows, output history); null in the other direction.
  CheckpointState* target() const { return out_; }
  const CheckpointState* origin() const { return in_; }

  void operator()(const std::string& key, double& v) { scalar(key, v); }
  void operator()(const std::string& key, long& v) { scalar(key, v); }
  void operator()(const std::string& key, int& v) {
    long x = v;
    scalar(key, x);
    v = static_cast<int>(x);
  }
  void operator()(const std::string& key, std::size_t& v) {
    long x = static_cast<long>(v);
    scalar(key, x);
    v = static_cast<std::size_t>(x);
  }
  void operator()(const std::string& key, std::vector<double>& v) {
    if (saving()) out_->put(prefix_ + key, v);
    else v = in_->reals(prefix_ + key);
  }
  void operator()(const std::string& key, std::vector<long>& v) {
    if (saving()) out_->put(prefix_ + key, v);
    else v = in_->integers(prefix_ + key);
  }
  void operator()(const std::string& key, std::string& text) {
    if (saving()) out_->put(prefix_ + key, text);
    else text = in_->text(prefix_ + key);
  }
  // Rows of equal width.
  void table(const std::string& key, std::vector<std::vector<double>>& rows, std::size_t width) {
    if (saving()) out_->put(prefix_ + key, rows, width);
    else rows = in_->table(prefix_ + key);
  }
  // Any View of rank 1-3 with arithmetic values, in any memory space (shape checked on restore).
  template <class V>
  void view(const std::string& key, const V& v) {
    if (saving()) out_->put_view(prefix_ + key, v);
    else in_->get_view(prefix_ + key, v);
  }
  // A cell field of a possibly decomposed mesh (collective; dec and comm null: one rank, a View).
  template <class V>
  void cells(const std::string& key, const V& v, const Decomposition* dec, const Comm* comm) {
    if (!dec || !comm) return view(key, v);
    if (saving()) out_->put_cells(prefix_ + key, v, *dec, *comm);
    else in_->get_cells(prefix_ + key, v, *dec, *comm);
  }

 private:
  StateArchive(CheckpointState* out, const CheckpointState* in) : out_(out), in_(in) {}
  void scalar(const std::string& key, double& v) {
    if (saving()) out_->put(prefix_ + key, v);
    else v = in_->real(prefix_ + key);
  }
  void scalar(const std::string& key, long& v) {
    if (saving()) out_->put(prefix_ + key, v);
    else v = in_->integer(prefix_ + key);
  }
  CheckpointState* out_ = nullptr;
  const CheckpointState* in_ = nullptr;
  std::string prefix_, source_;
};

// ---------------------------------------------------------------------------------------------
template <class V>
void CheckpointState::put_view(const std::string& key, const V& v) {
  check_key(key);
  constexpr unsigned R = V::rank;  // an enum in Kokkos 3, an integral constant in 4
  static_assert(R >= 1 && R <= 3, "put_view: rank 1-3");
  using T = typename V::non_const_value_type;
  static_assert(std::is_arithmetic<T>::value, "put_view: arithmetic values");
  auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), v);
  Entry e;
  e.type = std::is_floating_point<T>::value ? Type::F64 : Type::I64;
  for (unsigned r = 0; r < R; ++r) e.dims.push_back(static_cast<std::uint64_t>(v.extent(r)));
  const std::size_t n0 = v.extent(0), n1 = R > 1 ? v.extent(1) : 1, n2 = R > 2 ? v.extent(2) : 1;
  auto push = [&](T x) {
    if (e.type == Type::F64)
      e.f64.push_back(static_cast<double>(x));
    else
      e.i64.push_back(static_cast<std::int64_t>(x));
  };
  for (std::size_t i = 0; i < n0; ++i)
    for (std::size_t j = 0; j < n1; ++j)
      for (std::size_t k = 0; k < n2; ++k) {
        if constexpr (R == 1) push(h(i));
        else if constexpr (R == 2) push(h(i, j));
        else push(h(i, j, k));
      }
  entries_[key] = std::move(e);
}

template <class V>
void CheckpointState::get_view(const std::string& key, const V& v) const {
  constexpr unsigned R = V::rank;
  static_assert(R >= 1 && R <= 3, "get_view: rank 1-3");
  using T = typename V::non_const_value_type;
  const Entry& e = at(key, std::is_floating_point<T>::value ? Type::F64 : Type::I64);
  bool same = e.dims.size() == R;
  for (unsigned r = 0; same && r < R; ++r) same = e.dims[r] == static_cast<std::uint64_t>(v.extent(r));
  if (!same) throw Error("checkpoint entry '" + key + "' has another shape than the field it restores (mesh changed?)");
  auto h = Kokkos::create_mirror_view(v);
  const std::size_t n0 = v.extent(0), n1 = R > 1 ? v.extent(1) : 1, n2 = R > 2 ? v.extent(2) : 1;
  std::size_t p = 0;
  for (std::size_t i = 0; i < n0; ++i)
    for (std::size_t j = 0; j < n1; ++j)
      for (std::size_t k = 0; k < n2; ++k, ++p) {
        const T x = e.type == Type::F64 ? static_cast<T>(e.f64[p]) : static_cast<T>(e.i64[p]);
        if constexpr (R == 1) h(i) = x;
        else if constexpr (R == 2) h(i, j) = x;
        else h(i, j, k) = x;
      }
  Kokkos::deep_copy(v, h);
}

template <class V>
void CheckpointState::put_cells(const std::string& key, const V& v, const Decomposition& dec, const Comm& comm) {
  check_key(key);
  constexpr unsigned R = V::rank;
  static_assert(R >= 1 && R <= 3, "put_cells: rank 1-3");
  static_assert(std::is_floating_point<typename V::non_const_value_type>::value, "put_cells: floating values");
  auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), v);
  const std::size_t n1 = R > 1 ? v.extent(1) : 1, n2 = R > 2 ? v.extent(2) : 1;
  const std::size_t no = static_cast<std::size_t>(owned_cells(dec));
  std::vector<std::uint64_t> row_dims;
  if (R > 1) row_dims.push_back(n1);
  if (R > 2) row_dims.push_back(n2);
  std::vector<double> rows;
  rows.reserve(no * n1 * n2);
  for (std::size_t i = 0; i < no; ++i)
    for (std::size_t j = 0; j < n1; ++j)
      for (std::size_t k = 0; k < n2; ++k) {
        if constexpr (R == 1) rows.push_back(static_cast<double>(h(i)));
        else if constexpr (R == 2) rows.push_back(static_cast<double>(h(i, j)));
        else rows.push_back(static_cast<double>(h(i, j, k)));
      }
  put_cell_rows(key, rows, row_dims, dec, comm);
}

template <class V>
void CheckpointState::get_cells(const std::string& key, const V& v, const Decomposition& dec, const Comm& comm) const {
  constexpr unsigned R = V::rank;
  static_assert(R >= 1 && R <= 3, "get_cells: rank 1-3");
  using T = typename V::non_const_value_type;
  static_assert(std::is_floating_point<T>::value, "get_cells: floating values");
  const std::size_t n1 = R > 1 ? v.extent(1) : 1, n2 = R > 2 ? v.extent(2) : 1;
  std::vector<std::uint64_t> row_dims;
  if (R > 1) row_dims.push_back(n1);
  if (R > 2) row_dims.push_back(n2);
  const std::vector<double> rows = get_cell_rows(key, row_dims, dec, comm);  // local cells
  const std::size_t nl = rows.size() / (n1 * n2);
  if (nl > v.extent(0)) throw Error("checkpoint entry '" + key + "': more local cells than the field holds");
  auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), v);
  std::size_t p = 0;
  for (std::size_t i = 0; i < nl; ++i)
    for (std::size_t j = 0; j < n1; ++j)
      for (std::size_t k = 0; k < n2; ++k, ++p) {
        if constexpr (R == 1) h(i) = static_cast<T>(rows[p]);
        else if constexpr (R == 2) h(i, j) = static_cast<T>(rows[p]);
        else h(i, j, k) = static_cast<T>(rows[p]);
      }
  Kokkos::deep_copy(v, h);
}

}  // namespace granflow
