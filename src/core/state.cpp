// SPDX-License-Identifier: BSD-3-Clause
// CheckpointState: named arrays, cell fields of a decomposed mesh, and their broadcast form.
#include "core/state.hpp"

#include <algorithm>
#include <cctype>

#include "core/byte_buffer.hpp"
#include "core/comm.hpp"
#include "core/partition.hpp"

namespace granflow {

// ---- state ------------------------------------------------------------------------------------

void CheckpointState::check_key(const std::string& key) {
  bool ok = !key.empty();
  for (char c : key) ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.');
  if (!ok) throw Error("checkpoint key '" + key + "': use letters, digits, '_' and '.'");
}

void CheckpointState::put(const std::string& key, double v) {
  check_key(key);
  Entry e;
  e.type = Type::F64;
  e.f64 = {v};
  entries_[key] = std::move(e);
}

void CheckpointState::put(const std::string& key, long v) {
  check_key(key);
  Entry e;
  e.type = Type::I64;
  e.i64 = {static_cast<std::int64_t>(v)};
  entries_[key] = std::move(e);
}

void CheckpointState::put(const std::string& key, const std::vector<double>& v) {
  check_key(key);
  Entry e;
  e.type = Type::F64;
  e.dims = {v.size()};
  e.f64 = v;
  entries_[key] = std::move(e);
}

void CheckpointState::put(const std::string& key, const std::vector<long>& v) {
  check_key(key);
  Entry e;
  e.type = Type::I64;
  e.dims = {v.size()};
  e.i64.assign(v.begin(), v.end());
  entries_[key] = std::move(e);
}

void CheckpointState::put(const std::string& key, const std::string& text) {
  check_key(key);
  Entry e;
  e.type = Type::Text;
  e.dims = {text.size()};
  e.text = text;
  entries_[key] = std::move(e);
}

void CheckpointState::put(const std::string& key, const std::vector<std::vector<double>>& rows, std::size_t width) {
  check_key(key);
  Entry e;
  e.type = Type::F64;
  e.dims = {rows.size(), width};
  for (const auto& r : rows) {
    if (r.size() != width) throw Error("checkpoint table '" + key + "': rows of unequal width");
    e.f64.insert(e.f64.end(), r.begin(), r.end());
  }
  entries_[key] = std::move(e);
}

const CheckpointState::Entry& CheckpointState::at(const std::string& key, Type type) const {
  const auto it = entries_.find(key);
  if (it == entries_.end()) throw Error("checkpoint has no entry '" + key + "'");
  if (it->second.type != type) throw Error("checkpoint entry '" + key + "' has another type");
  return it->second;
}

double CheckpointState::real(const std::string& key) const {
  const Entry& e = at(key, Type::F64);
  if (e.f64.size() != 1) throw Error("checkpoint entry '" + key + "' is not a scalar");
  return e.f64[0];
}

long CheckpointState::integer(const std::string& key) const {
  const Entry& e = at(key, Type::I64);
  if (e.i64.size() != 1) throw Error("checkpoint entry '" + key + "' is not a scalar");
  return static_cast<long>(e.i64[0]);
}

std::vector<double> CheckpointState::reals(const std::string& key) const { return at(key, Type::F64).f64; }

std::vector<long> CheckpointState::integers(const std::string& key) const {
  const Entry& e = at(key, Type::I64);
  return std::vector<long>(e.i64.begin(), e.i64.end());
}

std::string CheckpointState::text(const std::string& key) const { return at(key, Type::Text).text; }

std::vector<std::vector<double>> CheckpointState::table(const std::string& key) const {
  const Entry& e = at(key, Type::F64);
  if (e.dims.size() != 2) throw Error("checkpoint entry '" + key + "' is not a table");
  std::vector<std::vector<double>> rows(e.dims[0]);
  const std::size_t w = e.dims[1];
  for (std::size_t i = 0; i < rows.size(); ++i) rows[i].assign(e.f64.begin() + i * w, e.f64.begin() + (i + 1) * w);
  return rows;
}

// ---- cell fields of a decomposed mesh -----------------------------------------------------------

Index owned_cells(const Decomposition& dec) { return dec.n_owned(); }

namespace {
std::size_t row_width(const std::vector<std::uint64_t>& row_dims) {
  std::size_t w = 1;
  for (auto d : row_dims) w *= static_cast<std::size_t>(d);
  return w;
}
}  // namespace

void CheckpointState::put_cell_rows(const std::string& key, const std::vector<double>& owned_rows,
                                    const std::vector<std::uint64_t>& row_dims, const Decomposition& dec,
                                    const Comm& comm) {
  const std::size_t w = row_width(row_dims);
  Entry e;
  e.type = Type::F64;
  e.cells = true;
  e.dims = {static_cast<std::uint64_t>(dec.n_global_cells)};
  e.dims.insert(e.dims.end(), row_dims.begin(), row_dims.end());
  if (!comm.parallel()) {
    e.f64 = owned_rows;
    entries_[key] = std::move(e);
    return;
  }
  const Index no = dec.n_owned();
  const std::vector<int> gid = comm.gatherv(std::vector<int>(dec.cell_gid.begin(), dec.cell_gid.begin() + no));
  const std::vector<double> all = comm.gatherv(owned_rows);
  if (!comm.root()) return;
  e.f64.assign(static_cast<std::size_t>(dec.n_global_cells) * w, 0.0);
  for (std::size_t i = 0; i < gid.size(); ++i)
    std::copy(all.begin() + i * w, all.begin() + (i + 1) * w, e.f64.begin() + static_cast<std::size_t>(gid[i]) * w);
  entries_[key] = std::move(e);
}

std::vector<double> CheckpointState::get_cell_rows(const std::string& key, const std::vector<std::uint64_t>& row_dims,
                                                   const Decomposition& dec, const Comm& comm) const {
  const std::size_t w = row_width(row_dims);
  std::vector<std::uint64_t> want{static_cast<std::uint64_t>(dec.n_global_cells)};
  want.insert(want.end(), row_dims.begin(), row_dims.end());
  // Rank 0 holds the entry: it checks it and tells every rank, so all raise the same Error.
  std::string problem;
  const Entry* e = nullptr;
  if (comm.root()) {
    const auto it = entries_.find(key);
    if (it == entries_.end() || it->second.type != Type::F64)
      problem = "checkpoint has no cell field '" + key + "'";
    else if (it->second.dims != want)
      problem = "checkpoint entry '" + key + "' has another shape than the field it restores (mesh or classes changed?)";
    else
      e = &it->second;
  }
  comm.bcast(problem);
  if (!problem.empty()) throw Error(problem);
  const std::size_t nl = dec.cell_gid.size();
  if (!comm.parallel()) return e->f64;  // one rank: local cells are the global ones
  const std::vector<int> gid = comm.gatherv(dec.cell_gid);
  const std::vector<int> counts_cells = comm.gatherv(std::vector<int>{static_cast<int>(nl)});
  std::vector<double> send;
  std::vector<int> counts;
  if (comm.root()) {
    send.reserve(gid.size() * w);
    for (int g : gid) send.insert(send.end(), e->f64.begin() + static_cast<std::size_t>(g) * w,
                                  e->f64.begin() + static_cast<std::size_t>(g + 1) * w);
    for (int c : counts_cells) counts.push_back(static_cast<int>(static_cast<std::size_t>(c) * w));
  }
  return comm.scatterv(send, counts);
}

std::string CheckpointState::pack_global() const {
  ByteWriter w;
  for (const auto& [key, e] : entries_) {
    if (e.cells) continue;
    w.str(key);
    w.raw(static_cast<std::int32_t>(e.type));
    w.vec(e.dims);
    w.vec(e.f64);
    w.vec(e.i64);
    w.str(e.text);
  }
  return std::move(w.out);
}

void CheckpointState::unpack_global(const std::string& bytes) {
  ByteReader r{bytes, "checkpoint broadcast"};
  while (!r.done()) {
    const std::string key = r.str();
    Entry e;
    e.type = static_cast<Type>(r.raw<std::int32_t>());
    e.dims = r.vec<std::uint64_t>();
    e.f64 = r.vec<double>();
    e.i64 = r.vec<std::int64_t>();
    e.text = r.str();
    entries_[key] = std::move(e);
  }
}

}  // namespace granflow
