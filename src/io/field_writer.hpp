// SPDX-License-Identifier: BSD-3-Clause
// HDF5 cell fields + one XDMF file that ParaView opens as a time series on the unstructured
// mesh. The mesh goes once into mesh.h5; each output time is fields_NNNNNN.h5 holding every
// field, the simulated time and the resolved case (or, for a decomposed run that asks for it,
// per-rank pieces of both: see FieldFiles). All files are written atomically.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/mesh.hpp"

namespace granflow {

class Comm;
struct Decomposition;

struct HostField {
  std::string name;
  std::vector<double> values;  // one per owned cell
};

// Copies a device field (owned cells) to a host vector; a CellField gives one HostField per class
// named "<name>_<class>" (or the given class names).
HostField to_host(const std::string& name, const ScalarField& f, Index n_owned);
std::vector<HostField> to_host(const std::string& name, const CellField& f, Index n_owned,
                               const std::vector<std::string>& class_names = {});

// Owned-cell fields of every rank gathered to rank 0 in global cell order: rank 0 gets fields over
// all cells of the global mesh, as a 1-rank run has them, the other ranks an empty list. With one
// rank the fields come back unchanged. Collective.
std::vector<HostField> gather_to_root(const std::vector<HostField>& local, const Decomposition& dec, const Comm& comm);

// Writes an HDF5 file atomically: `fill` builds it in memory (HDF5 core driver, no backing store,
// given the file id as an int64_t hid_t), then the image is written to "<path>.tmp.<pid>" with
// every write (and, with `sync`, the fsync) and close checked, and renamed onto `path`. HDF5 never
// writes to the disk itself, so a full disk is a plain failed write() naming `path` and errno, and
// no half-open HDF5 file is left behind (whose close at exit the library could not complete).
// On any failure the temporary is removed and OutputError thrown.
// A string attribute of the file's root group, stored fixed-length or (text over 60 KiB, e.g. a
// large resolved `case`) variable-length: both forms. Throws OutputError.
std::string read_string_attribute(const std::string& path, const std::string& name);

void write_h5_file_atomic(const std::string& path, const std::function<void(std::int64_t)>& fill, bool sync);

// How a decomposed run writes its cell fields. Gathered: every output's owned cells are gathered
// to rank 0 in global cell order and written there on the whole mesh (mesh.h5, fields_NNNNNN.h5),
// byte for byte the files of a 1-rank run. PerRank: every rank writes its own owned cells, with
// no gather, into mesh.r<k>of<R>.h5 (its cells, the points they use, and each cell's global id
// /cell_gid) and fields_NNNNNN.r<k>of<R>.h5; fields.xdmf joins the R pieces of each output into
// one spatial collection, which ParaView opens as one dataset (a multiblock of R blocks: "Merge
// Blocks" gives one unstructured grid). Rank 0's memory and write time then stay those of its own
// piece, whatever the global mesh.
enum class FieldFiles { Gathered, PerRank };

class FieldWriter {
 public:
  FieldWriter() = default;
  // A one-rank scene: the owned cells of `mesh`; mesh.h5 is written now.
  FieldWriter(std::string dir, const Mesh& mesh, std::string resolved_case);
  // A decomposed scene (collective; also on one rank without a launcher). `local` is this rank's
  // mesh (kept by reference), `global` the whole mesh where rank 0 holds it (Gathered needs it on
  // rank 0 of a multi-rank run, now only; null elsewhere). Gathered writes mesh.h5 now; PerRank
  // writes the piece meshes with the first output (a restart on the same rank count keeps those
  // of the earlier outputs, and refuses to replace them with another partition's). A failure to
  // write on any rank is every rank's SharedOutputError and leaves no piece of the failed file.
  FieldWriter(std::string dir, const Mesh& local, const Mesh* global, std::string resolved_case, const Comm& comm,
              const Decomposition& dec, FieldFiles files);
  // Writes the output of the owned-cell fields `fields` (one value per owned cell of this rank)
  // and rewrites fields.xdmf (all outputs so far). Collective for a decomposed writer. Throws
  // OutputError.
  void write(double time, const std::vector<HostField>& fields);
  int outputs() const { return static_cast<int>(times_.size()); }
  // Output history (restart: the numbering and fields.xdmf continue from a checkpoint's). Per
  // output, pieces() is 0 for one file on the whole mesh, R for R per-rank pieces.
  const std::vector<double>& times() const { return times_; }
  const std::vector<std::vector<std::string>>& field_names() const { return names_; }
  const std::vector<int>& pieces() const { return pieces_; }
  // Replaces the history, removes the field files of later outputs (written after the
  // checkpoint, of any piece count) and rewrites fields.xdmf. An earlier output written with
  // another piece count keeps its files: its mesh pieces are read back for the index, so a run
  // may continue on another rank count or in the other layout. Collective for a decomposed writer.
  void restore_history(std::vector<double> times, std::vector<std::vector<std::string>> names,
                       std::vector<int> pieces);

  // One grid of fields.xdmf: the XDMF cell type of its one shape (0: Mixed), cells, topology
  // length and points.
  struct Grid {
    int cell_type = 0;
    Index cells = 0;
    long long topology_len = 0;
    long long points = 0;
  };

 private:
  void write_xdmf();
  void load_grids(int pieces);
  void write_mesh_pieces();
  std::string dir_;
  std::string resolved_case_;
  const Comm* comm_ = nullptr;  // set for a decomposed writer
  const Decomposition* dec_ = nullptr;
  FieldFiles files_ = FieldFiles::Gathered;
  bool root_ = true;  // writes fields.xdmf (and, gathered, the files)
  const Mesh* local_ = nullptr;  // per-rank: this rank's mesh (its piece mesh is written with the first output)
  bool mesh_pending_ = false;
  std::map<int, std::vector<Grid>> grids_;  // by piece count (0: mesh.h5); rank 0 only
  std::vector<double> times_;
  std::vector<std::vector<std::string>> names_;
  std::vector<int> pieces_;
};

}  // namespace granflow
