// SPDX-License-Identifier: BSD-3-Clause
// gmsh .geo -> MeshSource through the gmsh CLI in a private temporary folder.
#include "io/gmsh_geo.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "core/gmsh_reader.hpp"
#include "core/input_file.hpp"
#include "io/process.hpp"

namespace granflow {

namespace fs = std::filesystem;

namespace {

// A line of gmsh's log fit for a message: at most 300 characters, and without the token gmsh
// quotes at a syntax error (a message names files; it does not print what is in them).
// Parser messages ("'FILE', line N: Unknown variable 'x'", "syntax error (tok)") keep the file,
// the line and the kind of error; what they quote from the file ('...' or (...)) is left out.
std::string log_line(const std::string& l) {
  const std::size_t k = l.find("', line ");
  if (k == std::string::npos) return l.substr(0, 300);
  const std::size_t colon = l.find(':', k + 8);
  if (colon == std::string::npos) return l.substr(0, 300);
  std::string out = l.substr(0, colon + 1);
  char close = 0;
  for (std::size_t i = colon + 1; i < l.size() && out.size() < 300; ++i) {
    const char c = l[i];
    if (close) {
      if (c == close) {
        out += close == '\'' ? "...'" : "...)";
        close = 0;
      }
    } else if (c == '\'' || c == '(') {
      out += c;
      close = c == '(' ? ')' : '\'';
    } else {
      out += c;
    }
  }
  return out;
}

std::string last_lines(const std::string& log, std::size_t n) {
  std::istringstream in(log);
  std::deque<std::string> lines;
  for (std::string l; std::getline(in, l);) {
    if (l.empty()) continue;
    lines.push_back(l);
    if (lines.size() > n) lines.pop_front();
  }
  std::string out;
  for (const auto& l : lines) out += "\n    " + log_line(l);
  return out;
}

std::string number_text(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

std::string check_geo_script(const std::string& text) {
  // Commands (compared without case, so no spelling slips through) and what each would do.
  static const std::vector<std::pair<std::string, std::string>> kCommands{
      {"systemcall", "runs a program"},         {"nonblockingsystemcall", "runs a program"},
      {"onelabrun", "runs a program"},          {"sendtoserver", "talks to another program"},
      {"include", "reads another file"},        {"merge", "reads another file"},
      {"mergewithboundingbox", "reads another file"}, {"shapefromfile", "reads another file"},
      {"save", "writes a file"},                {"print", "writes a file"},
      {"createdir", "creates a folder"},        {"plugin", "runs a plugin (plugins can write files)"},
      {"sleep", "stalls gmsh"}};
  static const std::set<std::string> kRefusedCategories{"General", "Print", "Solver", "PostProcessing", "View"};
  static const std::set<std::string> kGeneralAllowed{"Terminal", "Verbosity", "NumThreads", "ExpertMode"};
  struct Tok {
    std::string text;  // identifier, or one punctuation character
    int line;
    bool ident;
  };
  std::vector<Tok> toks;
  int line = 1;
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n;) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (c == '/' && i + 1 < n && text[i + 1] == '/') {
      while (i < n && text[i] != '\n') ++i;
    } else if (c == '/' && i + 1 < n && text[i + 1] == '*') {
      i += 2;
      while (i + 1 < n && !(text[i] == '*' && text[i + 1] == '/')) line += text[i++] == '\n';
      i += 2;
    } else if (c == '"') {
      toks.push_back({"\"", line, false});
      for (++i; i < n && text[i] != '"'; ++i) {
        if (text[i] == '\\' && i + 1 < n) ++i;
        line += text[i] == '\n';
      }
      ++i;
    } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      std::size_t j = i;
      while (j < n && (std::isalnum(static_cast<unsigned char>(text[j])) || text[j] == '_')) ++j;
      toks.push_back({text.substr(i, j - i), line, true});
      i = j;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else {
      toks.push_back({std::string(1, c), line, false});
      ++i;
    }
  }
  auto at = [&](std::size_t k) -> const Tok* { return k < toks.size() ? &toks[k] : nullptr; };
  auto where = [](const Tok& t) { return "line " + std::to_string(t.line) + ": "; };
  for (std::size_t k = 0; k < toks.size(); ++k) {
    const Tok& t = toks[k];
    if (!t.ident) continue;
    const bool field = k > 0 && toks[k - 1].text == ".";  // an option's name after "Category."
    if (field) continue;
    const std::string lt = lower(t.text);
    for (const auto& [cmd, what] : kCommands)
      if (lt == cmd) return where(t) + "'" + t.text + "' " + what;
    const Tok* next = at(k + 1);
    if (kRefusedCategories.count(t.text) && next && (next->text == "." || next->text == "[")) {
      const Tok* name = at(k + 2);
      if (t.text == "General" && next->text == "." && name && name->ident && kGeneralAllowed.count(name->text)) continue;
      return where(t) + "sets the option " + t.text + (next->text == "." && name && name->ident ? "." + name->text : "") +
             " (only Mesh.*, Geometry.* and General.Terminal/Verbosity/NumThreads/ExpertMode may be set)";
    }
    if (lt == "printf" && next && next->text == "(") {
      int depth = 0;
      std::size_t m = k + 1;
      for (; m < toks.size(); ++m) {
        if (toks[m].text == "(") ++depth;
        if (toks[m].text == ")" && --depth == 0) break;
      }
      const Tok* after = at(m + 1);
      if (after && after->text == ">") return where(t) + "'Printf(...) >' writes a file";
    }
  }
  return "";
}

MeshSource mesh_geo_with_gmsh(const GeoMeshRequest& req) {
  std::error_code ec;
  // Absolute, so a file name starting with '-' is never read as an option of gmsh.
  const std::string geo = fs::absolute(req.geo_path, ec).lexically_normal().string();
  if (!req.trusted) {
    const std::string refused = check_geo_script(read_input_file(geo, InputKind::Mesh));
    if (!refused.empty())
      throw MeshError("'" + req.geo_path + "' " + refused +
                      "; granflow refuses .geo scripts that run programs, read or write other files or set options "
                      "outside Mesh and Geometry, unless the case sets mesh.geo_trusted: true (cases/README.md, Gmsh .geo "
                      "scripts)");
  }
  const std::string exe = find_executable(req.gmsh);
  if (exe.empty())
    throw MeshError("cannot mesh '" + req.geo_path + "': the gmsh program '" + req.gmsh +
                    "' was not found (install the Debian package gmsh, e.g. bash .ci/install-deps.sh, or give "
                    "mesh.gmsh_executable; or mesh the .geo yourself and give the .msh as mesh.file)");
  // A case names a program to start: only a gmsh found in PATH, unless the case is trusted.
  const std::string base = fs::path(req.gmsh).filename().string();
  if (!req.trusted && (req.gmsh.find('/') != std::string::npos || base.rfind("gmsh", 0) != 0))
    throw MeshError("cannot mesh '" + req.geo_path + "': mesh.gmsh_executable '" + req.gmsh +
                    "' is a path or not a gmsh; a case may start only a program named gmsh* found in PATH unless it "
                    "sets mesh.geo_trusted: true");
  std::unique_ptr<TempDir> tmp;
  try {
    tmp = std::make_unique<TempDir>("granflow-gmsh-");
  } catch (const Error& e) {
    throw MeshError("cannot mesh '" + req.geo_path + "': " + e.what());
  }
  const fs::path msh = fs::path(tmp->path()) / "mesh.msh";
  // A plain argument vector (no shell): file names and values are passed through unchanged.
  std::vector<std::string> args{"-3", "-format", "msh41", "-string", "Mesh.Binary = 0;", "-nt", "1", geo,
                                "-o", msh.string()};
  for (const auto& [name, value] : req.numbers) {
    args.push_back("-setnumber");
    args.push_back(name);
    args.push_back(number_text(value));
  }
  ProcessOptions opt;
  opt.timeout_s = req.timeout_s;
  opt.memory_bytes = static_cast<std::uint64_t>(req.memory_mb * 1048576.0);
  opt.file_bytes = opt.memory_bytes;  // its mesh file is read back into memory whole
  opt.cwd = tmp->path();
  // Its home and temporary folder are the private folder: no ~/.gmshrc read, no options saved.
  opt.env = {{"HOME", tmp->path()}, {"TMPDIR", tmp->path()}};
  const ProcessResult run = run_program(exe, args, opt);
  if (!run.start_error.empty())
    throw MeshError("cannot mesh '" + req.geo_path + "': starting " + exe + " failed: " + run.start_error);
  // gmsh 4.8 reports some script errors (Error(...), a failed transfinite volume) and still exits
  // with 0: its log's "Error" lines count as a failure too.
  std::string errors;
  {
    std::istringstream in(run.output);
    for (std::string l; std::getline(in, l);)
      if (l.rfind("Error", 0) == 0 && errors.size() < 2000) errors += "\n    " + log_line(l);
  }
  const bool logged_error = !errors.empty();
  if (!run.ok() || logged_error || !fs::is_regular_file(msh, ec) || fs::file_size(msh, ec) == 0) {
    std::ostringstream os;
    os << "gmsh could not mesh '" << req.geo_path << "' (" << run.describe(req.timeout_s) << ")";
    if (run.timed_out) os << "; raise mesh.gmsh_timeout_s if the mesh really takes longer";
    if (logged_error) os << "; its errors:" << errors;
    os << "; last lines of its output:" << last_lines(run.output, 4);
    throw MeshError(os.str());
  }
  return parse_gmsh(read_input_file(msh.string(), InputKind::Mesh), req.geo_path + " (meshed by gmsh)");
}

}  // namespace granflow
