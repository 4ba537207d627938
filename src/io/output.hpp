// Output folder handling and atomic file writes (temp file + rename): an interrupted run never
// leaves a half-written file under its final name. Also the CSV monitor table and summary.json.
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
void write_json_atomic(const std::string& path, const Json& j);

// Renames a finished temporary file (e.g. an HDF5 file written by the HDF5 library) into place.
void commit_temp_file(const std::string& tmp, const std::string& path);
std::string temp_name(const std::string& path);

// Prepares the run folder. A folder that already holds a previous run (summary.json, fields or
// checkpoints) is refused unless `overwrite`; then its previous outputs are removed first. With
// `restart` the previous run is kept (its checkpoints are what the run continues from); only
// temporary files an interrupted run left behind (*.tmp.*) are removed.
void prepare_output_dir(const std::string& dir, bool overwrite, bool restart = false);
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
