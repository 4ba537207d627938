// SPDX-License-Identifier: BSD-3-Clause
// Output folder handling and atomic file writes (temp file + rename): an interrupted run never
// leaves a half-written file under its final name. Also the CSV monitor table and summary.json.
//
// The run folder is a boundary. A run writes only inside it, never through a symbolic link (the
// folder is refused if any entry below it is a link; temporaries are created with O_EXCL |
// O_NOFOLLOW and renamed, which replaces a link at the final name rather than writing through
// it). It keeps a manifest, .granflow_run.json, of every file and folder it wrote (relative
// paths), and deletes only what a manifest lists: --overwrite removes the previous run's files
// and leaves anything else, --restart continues only a folder that has a manifest, and a
// non-empty folder without one is never used.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace granflow {

using Json = nlohmann::ordered_json;

// Writes through `fill` into "<path>.tmp.<pid>", flushes, checks the stream, then renames onto
// `path`. Throws OutputError naming the path (unwritable folder, full disk).
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& fill);
void write_text_atomic(const std::string& path, const std::string& text);

// "[a, b, c]" with `precision` significant digits (17: the value read back exactly, also as YAML).
std::string format_list(const std::vector<double>& v, int precision);
void write_json_atomic(const std::string& path, const Json& j);

// Renames a finished temporary file (e.g. an HDF5 file written by the HDF5 library) into place.
void commit_temp_file(const std::string& tmp, const std::string& path);
// Writes `size` bytes to a fresh temporary (create_temp_file), checks every write, the fsync (with
// `sync`) and the close, and renames it onto `path`; the temporary is removed on failure. Does not
// record the file in the run manifest (commit_temp_file and write_file_atomic do).
void write_bytes_atomic(const std::string& path, const void* data, std::size_t size, bool sync);
std::string temp_name(const std::string& path);
// Creates `tmp` for writing (O_CREAT | O_EXCL | O_NOFOLLOW, mode 0644; a stale regular file of
// that name is replaced, anything else is refused) and returns the descriptor. Throws OutputError.
int create_temp_file(const std::string& tmp, const std::string& path);

// Prepares the run folder and makes it this process's active run (the manifest's owner). A new
// or empty folder is used as it is. A folder with a manifest holds a previous run: refused unless
// `overwrite` (the files and folders the manifest lists are removed, nothing else) or `restart`
// (kept; only the temporaries an interrupted run left and its summary.json are removed). A
// non-empty folder without a manifest, a folder that is (or contains) a symbolic link, or a path
// that is not a folder is refused. Throws OutputError naming the folder or entry.
void prepare_output_dir(const std::string& dir, bool overwrite, bool restart = false);
// The name prepare_output_dir uses for `dir`: absolute and lexically normal.
std::string output_folder_path(const std::string& dir);
// A folder inside the active run folder (a process-chain stage, checkpoints/): made if missing,
// every component a real folder (never a link), recorded in the manifest; with `clear`, the files
// the manifest lists below it are removed. Throws OutputError.
void prepare_output_subdir(const std::string& dir, bool clear = false);
// Records a file written inside the active run folder (commit_temp_file does this itself; the
// field writer records the pieces other ranks wrote). Paths outside it are ignored.
void record_output(const std::string& path);
// Removes `path` if the manifest lists it (a file this run or the previous one wrote): returns
// whether it was removed. Never follows a link.
bool remove_output(const std::string& path);
// The regular files below the active run folder (relative paths), and recording the ones that
// appeared since: for what an external program (the figure scripts) wrote there.
std::vector<std::string> output_tree_files();
void record_new_outputs(const std::vector<std::string>& before);
// Whether a path relative to a run folder is one granflow writes (README, Outputs): the fixed
// names (summary.json, monitors.csv, fields.xdmf, mesh.h5, *.resolved.yaml, the scenes' CSVs,
// report.html), fields_NNNNNN[.rKofR].h5, mesh.rKofR.h5, checkpoint_N.h5[.corrupt],
// diagnostic_stepN.h5 and figures/*.png, directly or in a folder bin/, conveyor/, bag/ (chain
// stages), checkpoints/ or figures/. Only such files are ever deleted, whatever a manifest lists:
// a new output file name must be added there.
bool is_output_name(const std::string& rel);
bool is_output_folder_name(const std::string& rel);
// Forgets the active run folder (the next prepare_output_dir starts another).
void end_output_run();
std::string join_path(const std::string& dir, const std::string& name);

// monitors.csv: one row per output time, rewritten atomically each time a row is added.
class MonitorTable {
 public:
  MonitorTable() = default;
  MonitorTable(std::string path, std::vector<std::string> columns);
  void add_row(const std::vector<double>& values);  // throws if the width is wrong
  const std::vector<std::vector<double>>& rows() const { return rows_; }
  const std::vector<std::string>& columns() const { return columns_; }
  // Replaces every row (restart from a checkpoint) and rewrites the file.
  void restore_rows(std::vector<std::vector<double>> rows);
  void flush() const;

 private:
  std::string path_;
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> rows_;
};

}  // namespace granflow
