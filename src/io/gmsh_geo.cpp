// gmsh .geo -> MeshSource through the gmsh CLI in a private temporary folder.
#include "io/gmsh_geo.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/gmsh_reader.hpp"

extern char** environ;

namespace granflow {

namespace fs = std::filesystem;

namespace {

// A folder made by mkdtemp and removed (with everything in it) when this goes out of scope.
class TempDir {
 public:
  TempDir() {
    std::error_code ec;
    fs::path base = fs::temp_directory_path(ec);
    if (ec) base = "/tmp";
    // mkdtemp replaces the six trailing template characters with a unique suffix.
    std::string tmpl = (base / ("granflow-gmsh-" + std::string(6, 'X'))).string();
    if (!::mkdtemp(tmpl.data()))
      throw MeshError("cannot create a temporary folder under " + base.string() + " for gmsh: " + std::strerror(errno));
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string last_lines(const fs::path& log, std::size_t n) {
  std::ifstream in(log);
  std::deque<std::string> lines;
  for (std::string l; std::getline(in, l);) {
    if (l.empty()) continue;
    lines.push_back(l);
    if (lines.size() > n) lines.pop_front();
  }
  std::string out;
  for (const auto& l : lines) out += "\n    " + l;
  return out;
}

std::string number_text(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

}  // namespace

std::string find_executable(const std::string& name) {
  auto runnable = [](const fs::path& p) {
    std::error_code ec;
    return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
  };
  if (name.empty()) return "";
  if (name.find('/') != std::string::npos) return runnable(name) ? name : "";
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "/usr/local/bin:/usr/bin:/bin");
  for (std::string dir; std::getline(ss, dir, ':');) {
    if (dir.empty()) dir = ".";
    const fs::path p = fs::path(dir) / name;
    if (runnable(p)) return p.string();
  }
  return "";
}

MeshSource mesh_geo_with_gmsh(const GeoMeshRequest& req) {
  const std::string exe = find_executable(req.gmsh);
  if (exe.empty())
    throw MeshError("cannot mesh '" + req.geo_path + "': the gmsh program '" + req.gmsh +
                    "' was not found (install the Debian package gmsh, e.g. bash .ci/install-deps.sh, or give "
                    "mesh.gmsh_executable; or mesh the .geo yourself and give the .msh as mesh.file)");
  TempDir tmp;
  const fs::path msh = tmp.path() / "mesh.msh", log = tmp.path() / "gmsh.log";
  // A plain argument vector (no shell): file names and values are passed through unchanged.
  std::vector<std::string> args{exe, "-3", "-format", "msh41", "-string", "Mesh.Binary = 0;", "-nt", "1", req.geo_path,
                                "-o", msh.string()};
  for (const auto& [name, value] : req.numbers) {
    args.push_back("-setnumber");
    args.push_back(name);
    args.push_back(number_text(value));
  }
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw MeshError("cannot mesh '" + req.geo_path + "': starting " + exe + " failed: " + std::strerror(rc));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw MeshError("cannot mesh '" + req.geo_path + "': waiting for gmsh failed: " + std::strerror(errno));
  }
  std::error_code ec;
  const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  // gmsh 4.8 reports some script errors (Error(...), a failed transfinite volume) and still exits
  // with 0: its log's "Error" lines count as a failure too.
  std::string errors;
  {
    std::ifstream in(log);
    for (std::string l; std::getline(in, l);)
      if (l.rfind("Error", 0) == 0 && errors.size() < 2000) errors += "\n    " + l;
  }
  const bool logged_error = !errors.empty();
  if (!ok || logged_error || !fs::is_regular_file(msh, ec) || fs::file_size(msh, ec) == 0) {
    std::ostringstream os;
    os << "gmsh could not mesh '" << req.geo_path << "' (";
    if (WIFEXITED(status))
      os << "exit status " << WEXITSTATUS(status);
    else if (WIFSIGNALED(status))
      os << "killed by signal " << WTERMSIG(status);
    os << ")";
    if (logged_error) os << "; its errors:" << errors;
    os << "; last lines of its output:" << last_lines(log, 4);
    throw MeshError(os.str());
  }
  std::ifstream in(msh, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return parse_gmsh(text.str(), req.geo_path + " (meshed by gmsh)");
}

}  // namespace granflow
