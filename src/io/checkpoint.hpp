// SPDX-License-Identifier: BSD-3-Clause
// Checkpoint/restart and SIGINT/SIGTERM handling for scenes with a time loop.
//
// A checkpoint is one HDF5 file <out>/checkpoints/checkpoint_<step>.h5 holding the scene name, a
// hash of the resolved case (without its `checkpoint:` section) and that case text, the step
// count, the time, and a CheckpointState: named arrays of exact doubles / 64-bit integers (state
// Views copied to the host, loop scalars, monitor rows, output history, text). Root attribute
// `checksum` is a 64-bit FNV-1a over everything that is restored (header and every entry's name,
// type, shape and raw bytes), recomputed after reading: a truncated file (HDF5 cannot open or
// read it) or flipped payload bytes (checksum mismatch) make that checkpoint unusable, and the
// restart falls back to the previous one with a warning. Why not HDF5's Fletcher32 filter: it
// needs chunked datasets, does not cover attributes or the header, and is 32 bits; our own sum
// covers exactly the decoded values we restore, independent of the file layout.
//
// Files are written atomically (temp file + fsync + rename) and only then are older ones pruned
// to the newest `keep`, so a failed write (full disk, unwritable folder: OutputError) never
// destroys the last good checkpoint.
//
// Using it in a scene's run() (about 30 lines; advect.cpp and bag_storage.cpp do exactly this):
//
//   Checkpointer ck(checkpoint_setup(ctx));
//   auto save = [&](CheckpointState& s) {            // everything the next step reads
//     s.put("t", t); s.put("next_out", next_out); s.put("worst", worst);   // loop scalars
//     s.put_view("q", q);                            // every state View (device or host)
//     model.save(s, "model.");                       // a model's own accumulators
//     save_monitors(s, mon); save_field_history(s, fw);
//   };
//   if (auto c = ck.restore()) {                     // ctx.restart and a valid checkpoint
//     step = c->step; t = c->time; next_out = c->state.real("next_out"); ...
//     c->state.get_view("q", q); model.restore(c->state, "model.");
//     restore_monitors(c->state, mon); restore_field_history(c->state, fw);
//   } else {
//     record(0.0);                                   // fresh start: initial output
//   }
//   while (...) { ...step...; outputs...; ck.end_of_step(step, t, save); }
//
// end_of_step writes when a step or wall-clock interval is due, and after SIGINT/SIGTERM
// (ctx.handle_signals) writes a final checkpoint and throws Interrupted (CLI exit code 5).
// Bitwise restart needs every variable that affects later steps or outputs in the state: the
// time, the next output time/index, accumulated boundary fluxes, balance references and maxima.
//
// Multi-rank runs (MPI): a checkpoint is the one a 1-rank run would write, so it restarts on any
// rank count. Cell fields go in with put_cells/get_cells (owned rows gathered to rank 0 in global
// cell order; on restart rank 0 scatters to every rank the rows of its owned and ghost cells);
// every other entry must hold the same value on every rank (loop scalars, reduced sums). Only
// rank 0 touches the files: it picks and verifies the checkpoint, then broadcasts the non-cell
// entries; a write failure or a checkpoint of another case is raised on every rank alike. Signal
// and wall-clock decisions are agreed across ranks, so all ranks stop or write at the same step.
// The save lambda and end_of_step/write/restore/write_diagnostic are collective.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "core/error.hpp"
#include "core/types.hpp"

namespace granflow {

class CaseNode;
class MonitorTable;
class FieldWriter;
class Comm;
struct Decomposition;

// `checkpoint:` section, accepted by every scene (read by make_scene).
struct CheckpointOptions {
  long interval_steps = 0;         // write every N steps; 0: off
  double interval_wall_s = 600.0;  // write when this much wall time passed since the last; 0: off
  int keep = 3;                    // newest checkpoints kept
};
CheckpointOptions read_checkpoint_options(const CaseNode& root);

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

struct Checkpoint {
  long step = 0;
  double time = 0;
  std::string path;
  CheckpointState state;
};

// 64-bit FNV-1a.
std::uint64_t fnv1a64(const void* data, std::size_t n, std::uint64_t h = 1469598103934665603ull);
// The resolved case without its `checkpoint:` section (the text a checkpoint's case hash is of).
std::string case_for_checkpoint(const std::string& resolved_yaml);

// Writes `s` atomically to `path` with the header and checksum. Throws OutputError.
void write_checkpoint_file(const std::string& path, const std::string& scene, const std::string& case_text, long step,
                           double time, const CheckpointState& s);
// Reads and verifies a checkpoint. Throws CheckpointCorrupt (unreadable, truncated, checksum).
struct CheckpointCorrupt : Error {
  using Error::Error;
};
Checkpoint read_checkpoint_file(const std::string& path, std::string* scene, std::string* case_text);

// Signal handling: the handler only records the signal number (async-signal-safe); the time loop
// polls interrupt_signal() at the end of a step. SA_RESETHAND: a second signal kills at once.
void install_interrupt_handlers();
void restore_interrupt_handlers();
int interrupt_signal();  // 0, or SIGINT/SIGTERM once received
void clear_interrupt_signal();

// What a Checkpointer needs from the run; scenes get it from Scene::checkpoint_setup(ctx).
struct CheckpointSetup {
  std::string out_dir;
  std::string resolved_case;
  std::string scene;
  bool restart = false;         // restore() looks for a checkpoint
  bool handle_signals = false;  // SIGINT/SIGTERM -> final checkpoint + Interrupted
  CheckpointOptions options;
};

class Checkpointer {
 public:
  explicit Checkpointer(const CheckpointSetup& setup);
  ~Checkpointer();
  Checkpointer(const Checkpointer&) = delete;
  Checkpointer& operator=(const Checkpointer&) = delete;

  // When the run is a restart: the newest checkpoint that reads back with a valid checksum
  // (corrupt ones get a warning and are renamed *.corrupt). nullopt: start from the beginning.
  // Throws InputError when that checkpoint is of another scene or case, naming what differs.
  std::optional<Checkpoint> restore();
  // Call at the end of every step, after that step's outputs were written.
  void end_of_step(long step, double time, const std::function<void(CheckpointState&)>& save);
  // After a numerical failure (NaN, negative fraction, overfull cell, failed solve): writes the
  // state the failing step produced, in the checkpoint format plus a `failure` text entry, to
  // <out>/diagnostic_step<N>.h5 (readable with h5py; not a restart point, it is not in
  // checkpoints/). Returns its path, or "" when it could not be written (a warning says why: the
  // numerical error stays the one reported).
  std::string write_diagnostic(long step, double time, const std::function<void(CheckpointState&)>& save,
                               const std::string& failure);
  // Writes a checkpoint now (and prunes to the newest `keep`). Returns its path.
  std::string write(long step, double time, const std::function<void(CheckpointState&)>& save);
  const std::string& dir() const { return dir_; }
  int written() const { return written_; }

 private:
  std::optional<Checkpoint> newest_valid();               // rank 0's search of the folder
  std::string write_file(long step, double time, const CheckpointState& s);  // rank 0: write + prune

  const Comm* comm_;
  std::string dir_, scene_, case_text_;
  CheckpointOptions opt_;
  bool restart_ = false, signals_ = false;
  double last_wall_ = 0;
  int written_ = 0;
};

// Owned cells of a decomposition (out of line: keeps partition.hpp out of this header).
Index owned_cells(const Decomposition& dec);

// Sorted (step, path) of the checkpoint_*.h5 files in a folder.
std::vector<std::pair<long, std::string>> list_checkpoints(const std::string& dir);

// Monitor rows and the field writer's output history (so fields.xdmf and the file numbering
// continue). The restore functions rewrite monitors.csv / fields.xdmf at once, dropping rows and
// entries written after the checkpoint by the interrupted run.
void save_monitors(CheckpointState& s, const MonitorTable& m, const std::string& key = "monitors");
void restore_monitors(const CheckpointState& s, MonitorTable& m, const std::string& key = "monitors");
void save_field_history(CheckpointState& s, const FieldWriter& fw, const std::string& key = "field_history");
void restore_field_history(const CheckpointState& s, FieldWriter& fw, const std::string& key = "field_history");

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
