// The `granflow` command line: run | check | info | --version.
#include <CLI/CLI.hpp>
#include <H5public.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "core/comm.hpp"
#include "core/error.hpp"
#include "core/types.hpp"
#include "io/case.hpp"
#include "io/output.hpp"
#include "io/process.hpp"
#include "scenes/scene.hpp"

#ifndef GRANFLOW_VERSION
#define GRANFLOW_VERSION "unknown"
#endif
#ifndef GRANFLOW_CASES_DIR
#define GRANFLOW_CASES_DIR "cases"
#endif

namespace fs = std::filesystem;
using namespace granflow;

namespace {

// Exit codes: 0 success, 1 internal error, 2 bad input (case, mesh, command line),
// 3 numerical failure during the run, 4 output could not be written, 5 interrupted by
// SIGINT/SIGTERM after writing a final checkpoint (continue with `run --restart`).
enum Exit { kOk = 0, kInternal = 1, kInput = 2, kNumerical = 3, kOutput = 4, kInterrupted = 5 };

std::string backend_name() { return ExecSpace::name(); }

Json info_json() {
  Json j;
  j["granflow"] = GRANFLOW_VERSION;
  j["kokkos_version"] = std::to_string(KOKKOS_VERSION / 10000) + "." + std::to_string(KOKKOS_VERSION / 100 % 100) + "." +
                        std::to_string(KOKKOS_VERSION % 100);
  j["backend"] = backend_name();
  j["concurrency"] = ExecSpace().concurrency();
  j["memory_space"] = MemSpace::name();
  j["mpi_ranks"] = Comm::world().size();
  j["mpi"] = mpi_compiled();
  unsigned maj = 0, min = 0, rel = 0;
  H5get_libversion(&maj, &min, &rel);
  j["hdf5"] = std::to_string(maj) + "." + std::to_string(min) + "." + std::to_string(rel);
  j["spdlog"] = std::to_string(SPDLOG_VER_MAJOR) + "." + std::to_string(SPDLOG_VER_MINOR) + "." +
                std::to_string(SPDLOG_VER_PATCH);
  j["cli11"] = CLI11_VERSION;
  j["scenes"] = scene_names();
  return j;
}

struct Loaded {
  std::shared_ptr<CaseFile> file;
  std::unique_ptr<Scene> scene;
};

Loaded load_case_here(const std::string& path, const std::vector<std::string>& overrides);

// load_case on every rank, agreed: a case or mesh error that only some ranks raise (a section
// read on rank 0 only, a file one rank cannot open) is raised on every rank with the message of
// the lowest failing rank, so no rank is left waiting in a collective.
Loaded load_case(const std::string& path, const std::vector<std::string>& overrides) {
  const Comm& comm = Comm::world();
  if (!comm.parallel()) return load_case_here(path, overrides);
  Loaded l;
  std::string err;
  int kind = 0;  // 1 input, 2 mesh
  try {
    l = load_case_here(path, overrides);
  } catch (const InputError& e) {
    err = e.what();
    kind = 1;
  } catch (const MeshError& e) {
    err = e.what();
    kind = 2;
  }
  const int first = static_cast<int>(comm.min(static_cast<double>(kind != 0 ? comm.rank() : comm.size())));
  if (first == comm.size()) return l;
  comm.bcast(err, first);
  comm.bcast(kind, first);
  if (kind == 2) throw MeshError(err);
  throw InputError(err);
}

Loaded load_case_here(const std::string& path, const std::vector<std::string>& overrides) {
  Loaded l;
  l.file = CaseFile::load(path, overrides);
  l.scene = make_scene(l.file->root());
  l.file->check_unknown_keys();
  return l;
}

// The scene's figure script, by Debian's python3 (it carries matplotlib/h5py; a python3 earlier
// on PATH may not), without a shell, in isolated mode (-I: no PYTHON* variables, no user site),
// under a time and memory limit, in a private temporary folder (its working folder, TMPDIR and
// matplotlib's cache) that is removed afterwards. The figures it writes are recorded in the run
// folder's manifest.
int run_figures(const std::string& script, const std::string& out_dir) {
  const fs::path p = fs::path(GRANFLOW_CASES_DIR) / script;
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) {
    spdlog::warn("figure script {} not found; no figures made", p.string());
    return 1;
  }
  const std::string py = find_executable(fs::exists("/usr/bin/python3", ec) ? "/usr/bin/python3" : "python3");
  if (py.empty()) {
    spdlog::warn("python3 not found; no figures made (the run's data are complete)");
    return 1;
  }
  const std::string out_abs = fs::absolute(out_dir, ec).lexically_normal().string();
  ProcessResult r;
  ProcessOptions opt;
  opt.timeout_s = 600;
  opt.memory_bytes = 8ull << 30;
  try {
    TempDir tmp("granflow-figures-");
    opt.cwd = tmp.path();
    opt.env = {{"TMPDIR", tmp.path()}, {"MPLCONFIGDIR", tmp.path()}, {"MPLBACKEND", "Agg"}};
    spdlog::info("figures: {} {}", p.string(), out_abs);
    const auto before = output_tree_files();
    r = run_program(py, {"-I", fs::absolute(p, ec).string(), out_abs}, opt);
    record_new_outputs(before);
  } catch (const Error& e) {
    spdlog::warn("figures not made: {}; the run's data are complete", e.what());
    return 1;
  }
  if (!r.ok()) {
    spdlog::warn("figure script failed ({}); the run's data are complete{}", r.describe(opt.timeout_s),
                 r.output.empty() ? std::string() : "; its last output:\n" + r.output.substr(r.output.size() > 2000 ? r.output.size() - 2000 : 0));
    return 1;
  }
  if (!r.output.empty()) std::cout << r.output << std::flush;
  return 0;
}

// Whether the failure being handled was raised on every rank alike (set by report()).
bool collective_failure = false;

// Failures every rank raises alike (case, mesh, guard, shared output errors) are printed once, by
// rank 0; any other failure is printed by the rank that hit it, naming the rank.
void report(const Comm& comm, bool collective, const char* kind, const char* what) {
  collective_failure = collective;
  if (!comm.parallel())
    std::cerr << "granflow: " << kind << ": " << what << "\n";
  else if (!collective)
    std::cerr << "granflow: " << kind << " on rank " << comm.rank() << ": " << what << "\n";
  else if (comm.root())
    std::cerr << "granflow: " << kind << ": " << what << "\n";
}

// Runs `what` on rank 0 only and makes its OutputError every rank's (collective).
void on_root(const Comm& comm, const std::function<void()>& what) {
  std::string err;
  if (comm.root()) {
    try {
      what();
    } catch (const OutputError& e) {
      err = e.what();
      if (err.empty()) err = "output failed";
    }
  }
  comm.bcast(err);
  if (!err.empty()) throw SharedOutputError(err);
}

// One device per rank: under an MPI launcher, unless the user chose (a --kokkos-device-id /
// --kokkos-map-device-id-by / --kokkos-num-devices argument, or KOKKOS_DEVICE_ID), Kokkos >= 3.7 is
// asked to map devices by the node-local MPI rank (device = local rank mod visible devices), so
// `mpirun -np 4` on a 4-GPU node drives four GPUs, not one. Older Kokkos: pass
// --kokkos-num-devices=N yourself. Host backends ignore the setting.
std::vector<char*> with_device_per_rank(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
#if defined(KOKKOS_VERSION) && KOKKOS_VERSION >= 30700
  static char map_by_rank[] = "--kokkos-map-device-id-by=mpi_rank";
  bool chosen = std::getenv("KOKKOS_DEVICE_ID") != nullptr;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    for (const char* k : {"--kokkos-device-id", "--kokkos-map-device-id-by", "--kokkos-num-devices", "--device-id"})
      chosen = chosen || a.rfind(k, 0) == 0;
  }
  if (launched_by_mpi() && !chosen) args.insert(args.begin() + 1, map_by_rank);
#endif
  args.push_back(nullptr);
  return args;
}

}  // namespace

int main(int argc, char** argv) {
  MpiSession mpi(argc, argv);  // MPI first (only when an MPI launcher started us), then Kokkos
  std::vector<char*> kargs = with_device_per_rank(argc, argv);
  argc = static_cast<int>(kargs.size()) - 1;
  argv = kargs.data();
  Kokkos::initialize(argc, argv);  // removes --kokkos-* arguments
  const Comm& comm = Comm::world();
  int rc = kOk;
  {
    CLI::App app{"granflow: continuum simulation of segregation, degradation and caking of granular materials"};
    app.set_version_flag("--version", std::string("granflow ") + GRANFLOW_VERSION);
    app.require_subcommand(1);
    std::string log_level = "info";
    app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off")
        ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));

    std::string case_path, out_dir;
    std::vector<std::string> overrides;
    bool overwrite = false, no_figures = false, quiet = false, restart = false;
    auto* run = app.add_subcommand("run", "run a case");
    run->add_option("case", case_path, "case file (YAML)")->required();
    run->add_option("--out", out_dir, "output folder (default: out/<case name>)");
    run->add_option("--set", overrides, "override a case value: key.path=value (repeatable)");
    auto* overwrite_flag = run->add_flag("--overwrite", overwrite, "replace a previous run in the output folder");
    run->add_flag("--restart", restart,
                  "continue the run in the output folder from its newest valid checkpoint (same case and --set)")
        ->excludes(overwrite_flag);
    run->add_flag("--no-figures", no_figures, "do not run the figure script");
    run->add_flag("--quiet", quiet, "no progress line");
    std::string field_files = "gathered";
    run->add_option("--field-files", field_files,
                    "cell fields of a multi-rank run: 'gathered' to rank 0 into one file per output (the files of a "
                    "1-rank run), or 'per-rank' pieces (no gather) joined by fields.xdmf")
        ->check(CLI::IsMember({"gathered", "per-rank"}));

    auto* check = app.add_subcommand("check", "validate a case without running it");
    check->add_option("case", case_path, "case file (YAML)")->required();
    check->add_option("--set", overrides, "override a case value: key.path=value (repeatable)");

    std::string info_case;
    auto* info = app.add_subcommand("info", "backend, devices, library versions; memory estimate for a case");
    info->add_option("--case", info_case, "case file to estimate memory per cell for");

    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      std::ostringstream none;
      rc = comm.root() ? app.exit(e) : app.exit(e, none, none);
      Kokkos::finalize();
      return rc == 0 ? kOk : kInput;
    }
    spdlog::set_level(spdlog::level::from_str(log_level));
    // Only rank 0 logs at info and below; every rank still reports warnings and errors.
    if (!comm.root() && spdlog::get_level() < spdlog::level::warn) spdlog::set_level(spdlog::level::warn);
    spdlog::set_pattern("[%l] %v");

    try {
      if (*info) {
        Json j = info_json();
        if (!info_case.empty()) {
          Loaded l = load_case(info_case, {});
          j["case"] = info_case;
          j["scene"] = l.scene->name();
          j["estimated_device_bytes_mesh"] = l.scene->estimated_bytes();
        }
        if (comm.root()) std::cout << j.dump(2) << "\n";
        std::ostringstream cfg;
        Kokkos::print_configuration(cfg, false);
        spdlog::debug("{}", cfg.str());
      } else if (*check) {
        Loaded l = load_case(case_path, overrides);
        if (comm.root()) std::cout << case_path << ": valid " << l.scene->name() << " case\n";
      } else if (*run) {
        const auto t0 = std::chrono::steady_clock::now();
        Loaded l = load_case(case_path, overrides);  // every input error is raised here, before any output
        if (comm.parallel() && !l.scene->supports_ranks())
          throw InputError(case_path + ": scene '" + l.scene->name() + "' runs on one MPI rank only (" +
                           std::to_string(comm.size()) +
                           " ranks started); only 'advect' and 'bin_discharge' are domain-decomposed: run it without mpirun "
                           "or with -np 1");
        if (out_dir.empty()) out_dir = (fs::path("out") / fs::path(case_path).stem()).string();
        RunContext ctx;
        ctx.out_dir = out_dir;
        ctx.resolved_case = l.file->resolved_yaml();
        ctx.progress = !quiet && comm.root();
        ctx.restart = restart;
        ctx.handle_signals = true;
        ctx.field_files = field_files == "per-rank" ? FieldFiles::PerRank : FieldFiles::Gathered;
        if (ctx.field_files == FieldFiles::PerRank && !l.scene->supports_ranks())
          spdlog::warn("--field-files per-rank: scene {} runs on one rank and writes one file per output",
                       l.scene->name());
        on_root(comm, [&] {
          prepare_output_dir(out_dir, overwrite, restart);
          write_text_atomic(join_path(out_dir, "case.resolved.yaml"), ctx.resolved_case);
        });
        if (comm.parallel())
          spdlog::info("{}: scene {} on {} MPI ranks x {} ({} threads each), output in {}", case_path,
                       l.scene->name(), comm.size(), backend_name(), ExecSpace().concurrency(), out_dir);
        else
          spdlog::info("{}: scene {} on {} ({} threads), output in {}", case_path, l.scene->name(), backend_name(),
                       ExecSpace().concurrency(), out_dir);
        Json scene_summary = l.scene->run(ctx);
        Json s;
        s["scene"] = l.scene->name();
        s["case"] = case_path;
        s["backend"] = backend_name();
        s["ranks"] = comm.size();
        s["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        for (auto it = scene_summary.begin(); it != scene_summary.end(); ++it) s[it.key()] = it.value();
        on_root(comm, [&] { write_json_atomic(join_path(out_dir, "summary.json"), s); });
        const std::string script = l.scene->figure_script();
        if (!no_figures && !script.empty() && comm.root()) run_figures(script, out_dir);
        spdlog::info("done in {:.1f} s; summary: {}", s["wall_time_s"].get<double>(), join_path(out_dir, "summary.json"));
      }
    } catch (const InputError& e) {
      report(comm, true, "input error", e.what());
      rc = kInput;
    } catch (const MeshError& e) {
      report(comm, true, "mesh error", e.what());
      rc = kInput;
    } catch (const NumericalError& e) {
      report(comm, true, "numerical failure", e.what());
      rc = kNumerical;
    } catch (const SharedOutputError& e) {
      report(comm, true, "output error", e.what());
      rc = kOutput;
    } catch (const OutputError& e) {
      report(comm, false, "output error", e.what());
      rc = kOutput;
    } catch (const Interrupted& e) {
      // The checkpointer agrees on a signal across ranks: every rank stops at the same step.
      report(comm, true, "interrupted", e.what());
      rc = kInterrupted;
    } catch (const std::exception& e) {
      report(comm, false, "internal error", e.what());
      rc = kInternal;
    }
    // A failure only this rank saw (a file rank 0 could not write, an internal error) would leave
    // the other ranks waiting in their next collective: end them all with this exit code.
    if (rc != kOk && comm.parallel() && !collective_failure) {
      std::cerr.flush();
      Kokkos::finalize();
      comm.abort(rc);
    }
  }
  Kokkos::finalize();
  return rc;
}
