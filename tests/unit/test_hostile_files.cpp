// SPDX-License-Identifier: BSD-3-Clause
// Hostile input files where a row of tests/data/hostile_inputs.yaml cannot say it: input
// files that are FIFOs (a reader that opens them blocking hangs) or larger than their kind's limit
// (src/core/input_file.cpp), errors that must not quote a file reached through `..`, and a case
// whose resolved YAML exceeds HDF5's 64 KiB attribute limit, which must run and restart and whose
// `case` attribute reads back (fixed-length below 60 KiB, variable-length above:
// src/io/field_writer.cpp). Every run goes through the real binary.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/stat.h>

#include <fstream>

#include "../table_runner.hpp"
#include "io/field_writer.hpp"

using namespace granflow_tables;

namespace {

const char* const kAdvect = kSmallAdvectCase;

// The same case on a Gmsh mesh (MESH is replaced by the file).
const std::string kAdvectGmsh = replace_all(kSmallAdvectCase, "{type: box, cells: [8, 8, 1], lower: [0, 0, 0], upper: [1, 1, 0.125]}",
                                            "{type: gmsh, file: MESH}");

void write(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

// One input of each kind pointed at `target`: the case file to run and its --set overrides.
struct Probe {
  std::string what;  // also the key the message must name ("" for the case file itself)
  fs::path case_file;
  std::vector<std::string> set;
};

std::vector<Probe> probes(const fs::path& d, const std::string& target) {
  write(d / "gmsh_probe.yaml", replace_all(kAdvectGmsh, "MESH", target));
  return {
      {"", target, {}},
      {"material.file", d / "paper_bag.yaml", {"material.file=" + target}},
      {"breakage.impact_table.file", d / "paper_conveyor.yaml", {"sweep=null", "breakage.impact_table.file=" + target}},
      {"stages.bin.case", d / "process_chain.yaml", {"stages.bin.case=" + target}},
      {"mesh.file", d / "gmsh_probe.yaml", {}},
  };
}

RunResult run_probe(const Probe& p, const fs::path& out, int limit_s = 30) {
  std::vector<std::string> args{"run", p.case_file.string(), "--out", out.string(), "--quiet", "--no-figures"};
  for (const auto& s : p.set) args.insert(args.end(), {"--set", s});
  return run_granflow(args, limit_s);
}

void expect_refused(const RunResult& r, const Probe& p, const fs::path& out) {
  EXPECT_FALSE(r.timed_out) << "hung:\n" << r.out;
  EXPECT_FALSE(r.signaled) << r.out;
  EXPECT_EQ(r.rc, 2) << r.out;
  if (!p.what.empty()) {
    EXPECT_NE(r.out.find(p.what), std::string::npos) << "no key " << p.what << ":\n" << r.out;
  }
  EXPECT_FALSE(fs::exists(out)) << "the output folder was created";
}

}  // namespace

// A FIFO with no writer: opened without O_NONBLOCK, every reader would wait for ever.
TEST(HostileFiles, FifoInputsAreRefusedAtOnce) {
  const fs::path d = make_scratch("hostile_fifo");
  const fs::path fifo = d / "input.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  int i = 0;
  for (const auto& p : probes(d, fifo.string())) {
    SCOPED_TRACE("input " + (p.what.empty() ? std::string("case file") : p.what));
    const fs::path out = d / ("out_" + std::to_string(i++));
    const RunResult r = run_probe(p, out);
    expect_refused(r, p, out);
    EXPECT_NE(r.out.find("FIFO"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(fifo.string()), std::string::npos) << r.out;
  }
  fs::remove_all(d);
}

// Larger than the kind's limit (4 MiB for YAML files, 16 MiB for an impact table): refused before
// it is read, with both sizes in the message.
TEST(HostileFiles, OversizedInputsAreRefusedBeforeReading) {
  const fs::path d = make_scratch("hostile_size");
  const std::string comment_line = "# padding of an otherwise valid file\n";
  std::string pad;
  while (pad.size() <= 4u * 1024 * 1024) pad += comment_line;
  // A valid case padded with comments past 4 MiB.
  write(d / "big_case.yaml", std::string(kAdvect) + pad);
  // The shipped material padded likewise.
  write(d / "big_material.yaml", slurp(fs::path(GRANFLOW_CASES) / "materials" / "sugar.yaml") + pad);
  // The shipped impact table padded past 16 MiB.
  std::string table = slurp(fs::path(GRANFLOW_CASES) / "data" / "friable_impact_tests.csv");
  while (table.size() <= 16u * 1024 * 1024) table += pad;
  write(d / "big_table.csv", table);
  const std::vector<std::pair<Probe, std::string>> cases{
      {{"", d / "big_case.yaml", {}}, "4 MiB"},
      {{"material.file", d / "paper_bag.yaml", {"material.file=" + (d / "big_material.yaml").string()}}, "4 MiB"},
      {{"breakage.impact_table.file", d / "paper_conveyor.yaml",
        {"sweep=null", "breakage.impact_table.file=" + (d / "big_table.csv").string()}},
       "16 MiB"},
  };
  int i = 0;
  for (const auto& [p, limit] : cases) {
    SCOPED_TRACE("input " + (p.what.empty() ? std::string("case file") : p.what));
    const fs::path out = d / ("out_" + std::to_string(i++));
    const RunResult r = run_probe(p, out, 60);
    expect_refused(r, p, out);
    EXPECT_NE(r.out.find("over the limit of " + limit), std::string::npos) << r.out;
  }
  fs::remove_all(d);
}

// A file of another kind reached through `..`: the message names it and its line, and quotes
// none of its text (here a line that stands for /etc/shadow or a key file).
TEST(HostileFiles, ErrorsDoNotQuoteTheFilesTheyName) {
  const fs::path d = make_scratch("hostile_echo");
  fs::create_directories(d / "sub");
  write(d / "secret.txt", "SECRET-hunter2-first-line\nsecond line of the secret\n");
  const std::string rel = "sub/../secret.txt";
  int i = 0;
  for (const auto& p : probes(d, rel)) {
    if (p.what.empty()) continue;  // the case file itself is the user's own text
    SCOPED_TRACE("input " + p.what);
    const fs::path out = d / ("out_" + std::to_string(i++));
    const RunResult r = run_probe(p, out);
    expect_refused(r, p, out);
    EXPECT_NE(r.out.find("secret.txt"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("hunter2"), std::string::npos) << "the message quotes the file:\n" << r.out;
    EXPECT_EQ(r.out.find("second line"), std::string::npos) << "the message quotes the file:\n" << r.out;
  }
  fs::remove_all(d);
}

// A resolved case of more than 64 KiB (2000 blobs, re-emitted by the resolver, so no comment
// counts) is stored as a variable-length `case` attribute: the run and a restart from its
// checkpoint succeed, and the attribute reads back as the resolved case; a small case keeps the
// fixed-length attribute, which reads back too.
TEST(HostileFiles, LargeResolvedCaseRunsAndRestarts) {
  const fs::path d = make_scratch("hostile_bigcase");
  std::string text = replace_all(kAdvect, "cells: [8, 8, 1]", "cells: [32, 32, 1]");
  text = replace_all(text, "end_s: 0.05, output_interval_s: 0.05", "end_s: 0.1, output_interval_s: 0.05");
  text = replace_all(text, "  background: [0.1, 0.2]\n", "  background: [0.1, 0.2]\n  blobs:\n");
  for (int k = 0; k < 2000; ++k) {
    const double x = 0.05 + 0.9 * (k % 50) / 49.0, y = 0.05 + 0.9 * (k / 50) / 39.0;
    std::ostringstream b;
    b << "    - {center: [" << x << ", " << y << ", 0.0], radius_m: 0.004, fractions: [0.3, 0.3]}\n";
    text.insert(text.find("boundaries:"), b.str());
  }
  text += "checkpoint: {interval_steps: 2, keep: 2}\n";
  write(d / "big.yaml", text);
  const fs::path out = d / "out";
  const std::vector<std::string> args{"run", (d / "big.yaml").string(), "--out", out.string(), "--quiet", "--no-figures"};
  RunResult r = run_granflow(args, 300);
  ASSERT_EQ(r.rc, 0) << r.out;
  const std::string resolved = slurp(out / "case.resolved.yaml");
  ASSERT_GT(resolved.size(), 64u * 1024) << "the test case is too small to test the attribute limit";
  EXPECT_EQ(granflow::read_string_attribute((out / "mesh.h5").string(), "case"), resolved);
  hid_t f = H5Fopen((out / "mesh.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  hid_t a = H5Aopen(f, "case", H5P_DEFAULT);
  hid_t t = H5Aget_type(a);
  EXPECT_GT(H5Tis_variable_str(t), 0) << "a large case is stored as a variable-length string";
  H5Tclose(t);
  H5Aclose(a);
  H5Fclose(f);

  std::vector<std::string> again = args;
  again.push_back("--restart");
  r = run_granflow(again, 300);
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_EQ(granflow::read_string_attribute((out / "mesh.h5").string(), "case"), resolved);

  // A small case: fixed-length, as every shipped case's files are.
  write(d / "small.yaml", kAdvect);
  const fs::path out2 = d / "out_small";
  r = run_granflow({"run", (d / "small.yaml").string(), "--out", out2.string(), "--quiet", "--no-figures"}, 120);
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_EQ(granflow::read_string_attribute((out2 / "mesh.h5").string(), "case"), slurp(out2 / "case.resolved.yaml"));
  f = H5Fopen((out2 / "mesh.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  a = H5Aopen(f, "case", H5P_DEFAULT);
  t = H5Aget_type(a);
  EXPECT_EQ(H5Tis_variable_str(t), 0) << "a small case keeps the fixed-length attribute";
  H5Tclose(t);
  H5Aclose(a);
  H5Fclose(f);
  fs::remove_all(d);
}
