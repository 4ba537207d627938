// Atomic writes, the run folder guard, and the monitor table.
#include "io/output.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "core/error.hpp"

namespace granflow {

namespace fs = std::filesystem;

std::string temp_name(const std::string& path) { return path + ".tmp." + std::to_string(::getpid()); }

std::string join_path(const std::string& dir, const std::string& name) { return (fs::path(dir) / name).string(); }

void commit_temp_file(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    const std::string why = ec.message();  // before the clean-up's own code replaces it
    fs::remove(tmp, ec);
    throw OutputError(path + ": cannot move the finished file into place: " + why);
  }
}

void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& fill) {
  const std::string tmp = temp_name(path);
  auto discard = [&] {
    std::error_code ec;
    fs::remove(tmp, ec);
  };
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw OutputError(path + ": cannot create the file (is the folder writable?)");
    try {
      fill(out);
    } catch (...) {
      out.close();
      discard();
      throw;
    }
    // A write that fails for want of space (ENOSPC, EDQUOT, EFBIG) sets badbit at the write, the
    // flush or the close: all three are checked before the file may be renamed into place.
    out.flush();
    const bool flushed = static_cast<bool>(out);
    out.close();
    if (!flushed || out.fail()) {
      discard();
      throw OutputError(path + ": write failed (disk full or file size limit?)");
    }
  }
  commit_temp_file(tmp, path);
}

void write_text_atomic(const std::string& path, const std::string& text) {
  write_file_atomic(path, [&](std::ostream& os) { os << text; });
}

void write_json_atomic(const std::string& path, const Json& j) {
  write_file_atomic(path, [&](std::ostream& os) { os << j.dump(2) << "\n"; });
}

namespace {
// Temporary files (temp_name) an interrupted run left in the folder and its checkpoints/.
void remove_stale_temporaries(const std::string& dir) {
  std::error_code ec;
  for (const std::string& d : {dir, join_path(dir, "checkpoints")}) {
    if (!fs::is_directory(d, ec)) continue;
    for (const auto& e : fs::directory_iterator(d, ec))
      if (e.path().filename().string().find(".tmp.") != std::string::npos && e.is_regular_file(ec))
        fs::remove(e.path(), ec);
  }
}
}  // namespace

void prepare_output_dir(const std::string& dir, bool overwrite, bool restart) {
  std::error_code ec;
  if (restart && fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw OutputError(dir + ": exists and is not a folder");
    remove_stale_temporaries(dir);
    fs::remove(join_path(dir, "summary.json"), ec);  // present only once the continued run completes
  } else if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw OutputError(dir + ": exists and is not a folder");
    bool previous = false;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string n = e.path().filename().string();
      if (n == "summary.json" || n == "monitors.csv" || n == "fields.xdmf" || n.rfind("checkpoint_", 0) == 0 ||
          n == "checkpoints" || n == "case.resolved.yaml" || n.rfind("fields_", 0) == 0)
        previous = true;
    }
    if (previous && !overwrite)
      throw OutputError(dir + ": holds a previous run; choose another --out, pass --overwrite, or --restart to continue it");
    if (previous) {
      for (const auto& e : fs::directory_iterator(dir, ec)) fs::remove_all(e.path(), ec);
    }
  } else {
    fs::create_directories(dir, ec);
    if (ec) throw OutputError(dir + ": cannot create the output folder: " + ec.message());
  }
  // Probe writability now, before any work, so a read-only folder fails fast and clearly.
  const std::string probe = join_path(dir, ".granflow_write_probe");
  {
    std::ofstream p(probe);
    if (!p) throw OutputError(dir + ": the output folder is not writable");
  }
  fs::remove(probe, ec);
}

MonitorTable::MonitorTable(std::string path, std::vector<std::string> columns)
    : path_(std::move(path)), columns_(std::move(columns)) {}

void MonitorTable::add_row(const std::vector<double>& values) {
  if (values.size() != columns_.size())
    throw Error("monitor row has " + std::to_string(values.size()) + " values for " +
                std::to_string(columns_.size()) + " columns");
  rows_.push_back(values);
  flush();
}

void MonitorTable::restore_rows(std::vector<std::vector<double>> rows) {
  for (const auto& r : rows)
    if (r.size() != columns_.size()) throw Error("monitor rows to restore have the wrong width");
  rows_ = std::move(rows);
  flush();
}

void MonitorTable::flush() const {
  if (path_.empty()) return;
  write_file_atomic(path_, [&](std::ostream& os) {
    for (std::size_t i = 0; i < columns_.size(); ++i) os << (i ? "," : "") << columns_[i];
    os << "\n" << std::setprecision(12);
    for (const auto& r : rows_) {
      for (std::size_t i = 0; i < r.size(); ++i) os << (i ? "," : "") << r[i];
      os << "\n";
    }
  });
}

}  // namespace granflow
