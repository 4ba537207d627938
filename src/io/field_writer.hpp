// HDF5 cell fields + one XDMF file that ParaView opens as a time series on the unstructured
// mesh. The mesh goes once into mesh.h5; each output time is fields_NNNNNN.h5 holding every
// field, the simulated time and the resolved case. All files are written atomically.
#pragma once

#include <cstdint>
#include <functional>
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
void write_h5_file_atomic(const std::string& path, const std::function<void(std::int64_t)>& fill, bool sync);

class FieldWriter {
 public:
  FieldWriter() = default;
  FieldWriter(std::string dir, const Mesh& mesh, std::string resolved_case);
  // Writes fields_<index>.h5 and rewrites fields.xdmf (all outputs so far). Throws OutputError.
  void write(double time, const std::vector<HostField>& fields);
  int outputs() const { return static_cast<int>(times_.size()); }
  // Output history (restart: the numbering and fields.xdmf continue from a checkpoint's).
  const std::vector<double>& times() const { return times_; }
  const std::vector<std::vector<std::string>>& field_names() const { return names_; }
  // Replaces the history and rewrites fields.xdmf (dropping outputs written after the checkpoint).
  void restore_history(std::vector<double> times, std::vector<std::vector<std::string>> names);

 private:
  void write_xdmf() const;
  std::string dir_;
  std::string resolved_case_;
  Index n_cells_ = 0;
  Index n_points_ = 0;
  std::string topology_type_;
  Index topology_len_ = 0;
  std::vector<double> times_;
  std::vector<std::vector<std::string>> names_;
};

}  // namespace granflow
