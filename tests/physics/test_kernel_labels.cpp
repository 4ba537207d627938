// SPDX-License-Identifier: BSD-3-Clause
// Every kernel a scene launches carries the project's label prefix (GF_LABEL in core/types.hpp:
// "granflow::"), so profiles and Kokkos Tools traces name the kernel. Kokkos Tools callbacks
// (Kokkos::Tools::Experimental::set_begin_parallel_{for,reduce,scan}_callback, in Kokkos 3.4's
// impl/Kokkos_Profiling.hpp and in 4.x) record the name of every launch while a shortened shipped
// case runs in-process: an advect transport run, bin steps, bag steps and a conveyor march.
//
// Exempt: launches Kokkos makes itself and names "Kokkos::..." (View initialisation, deep_copy
// fills, e.g. "Kokkos::View::initialization [granflow::face_flux]" or "Kokkos::ViewFill-1D"),
// and launches inside Kokkos Kernels ("KokkosBlas::", "KokkosSparse::", "KokkosKernels::", ...)
// whose names the library chooses. Anything else, in particular a lambda launched without a name
// (Kokkos then names it by its mangled type), fails the test with its name.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <map>
#include <mutex>
#include <set>
#include <string>

#include "io/case.hpp"
#include "io/output.hpp"
#include "scenes/scene.hpp"

using namespace granflow;

namespace {

std::mutex g_mutex;
std::map<std::string, long> g_launches;  // name -> launches while recording
bool g_recording = false;
uint64_t g_next_id = 0;

void on_begin(const char* name, const uint32_t, uint64_t* id) {
  std::lock_guard<std::mutex> lock(g_mutex);
  *id = g_next_id++;
  if (g_recording) ++g_launches[name ? name : "<null>"];
}

bool exempt(const std::string& n) {
  for (const char* p : {"Kokkos::", "KokkosBlas", "KokkosSparse", "KokkosKernels", "KokkosGraph", "KokkosBatched"})
    if (n.rfind(p, 0) == 0) return true;
  return false;
}

// Runs the shipped case `file` with `overrides` in-process and returns the launches by name.
std::map<std::string, long> launches_of(const std::string& file, const std::vector<std::string>& overrides) {
  namespace kt = Kokkos::Tools::Experimental;
  kt::set_begin_parallel_for_callback(on_begin);
  kt::set_begin_parallel_reduce_callback(on_begin);
  kt::set_begin_parallel_scan_callback(on_begin);
  auto cf = CaseFile::load(std::string(GRANFLOW_CASES) + "/" + file, overrides);
  auto scene = make_scene(cf->root());
  cf->check_unknown_keys();
  const std::string out = ::testing::TempDir() + "granflow_labels_" + scene->name() + "_" + std::to_string(::getpid());
  prepare_output_dir(out, true);
  RunContext ctx{out, cf->resolved_yaml(), false};
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_launches.clear();
    g_recording = true;
  }
  scene->run(ctx);
  std::lock_guard<std::mutex> lock(g_mutex);
  g_recording = false;
  kt::set_begin_parallel_for_callback(nullptr);
  kt::set_begin_parallel_reduce_callback(nullptr);
  kt::set_begin_parallel_scan_callback(nullptr);
  return g_launches;
}

// Every recorded name is exempt or starts with "granflow::"; `expected` kernels were seen (so the
// callbacks fired and the scene really stepped).
void expect_labelled(const std::map<std::string, long>& seen, const std::vector<std::string>& expected) {
  long ours = 0, theirs = 0;
  for (const auto& [name, n] : seen) {
    if (exempt(name)) {
      theirs += n;
      continue;
    }
    EXPECT_EQ(name.rfind("granflow::", 0), 0u) << "kernel without the granflow:: label (" << n << " launches): " << name;
    ours += n;
  }
  std::printf("%zu kernel names: %ld granflow:: launches, %ld exempt (Kokkos-internal)\n", seen.size(), ours, theirs);
  EXPECT_GT(ours, 0) << "no labelled kernel was recorded: the Tools callbacks did not fire";
  for (const auto& e : expected) EXPECT_GT(seen.count(e), 0u) << "expected kernel not launched: " << e;
}

}  // namespace

TEST(KernelLabels, AdvectTransportSteps) {
  const auto seen = launches_of("advect_box.yaml", {"mesh.cells=[16,16,1]", "time.end_s=0.05", "time.output_interval_s=0.05"});
  expect_labelled(seen, {"granflow::transport_fused_stage", "granflow::face_flux_interior", "granflow::face_flux_boundary"});
}

TEST(KernelLabels, BinDischargeSteps) {
  const auto seen = launches_of("paper_bin.yaml", {"mesh.nr=8", "mesh.nz=20", "time.end_s=1.0", "time.output_interval_s=0.5",
                                                   "time.field_times_s=[]"});
  expect_labelled(seen, {"granflow::transport_fused_stage", "granflow::drift_exchange", "granflow::kinematic_channel_flux"});
}

TEST(KernelLabels, BagStorageSteps) {
  const auto seen = launches_of("paper_bag.yaml", {"mesh.wall_cells=2", "mesh.bulk_cells=20", "mesh.first_bulk_cell_m=0.004",
                                                   "time.end_s=3600", "outputs.times_s=[3600]", "outputs.fields_hdf5=false"});
  expect_labelled(seen, {});
}

TEST(KernelLabels, ConveyorMarch) {
  const auto seen = launches_of("paper_conveyor.yaml", {});
  expect_labelled(seen, {});
}
