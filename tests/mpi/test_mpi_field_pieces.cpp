// SPDX-License-Identifier: BSD-3-Clause
// `--field-files per-rank`: every rank writes its own owned cells (no gather to rank 0) into
// fields_NNNNNN.r<k>of<R>.h5 on mesh.r<k>of<R>.h5, and fields.xdmf joins the R pieces of each
// output into one spatial collection. Checked here, for the bin and for advect:
// - the pieces, joined through their /cell_gid, are every cell once and give the 1-rank run's
//   (gathered) fields bit for bit, and each piece's cells have the 1-rank mesh's node coordinates
//   and volumes;
// - every HDF5 reference in fields.xdmf names an existing dataset of the stated size;
// - a checkpoint of a 3-rank run continues on 2 ranks (outputs after it in 2 pieces, the earlier
//   ones kept in 3, the stale 3-piece files of the later outputs removed) and on 1 rank in the
//   gathered layout (one file on mesh.h5), with the same fields;
// - a piece that one rank cannot write fails every rank alike (exit 4, one message naming the
//   file) and leaves no piece of that output behind;
// - a restart on the same rank count keeps the earlier outputs' piece meshes, and refuses a
//   different partition, which would have to replace them.
// ParaView 5.11 (Debian python3-paraview, Xdmf3ReaderS + MergeBlocks) was checked by hand to open
// these indexes as one dataset of the 1-rank cell and point counts (src/README.md, MPI section).
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "mpi_launch.hpp"
#include "mpi_outputs.hpp"

namespace fs = std::filesystem;
using namespace mpitest;

namespace {

const std::string kBinSets =
    " --set time.end_s=8 --set time.field_times_s=[1,4,8] --set checkpoint.interval_steps=100 --set checkpoint.keep=100";

mpitest::Result run_case(int ranks, const std::string& case_file, const fs::path& out, const std::string& more,
                         const std::string& env = "") {
  return mpitest::launch(ranks,
                         std::string(GRANFLOW_BINARY) + " run " + GRANFLOW_CASES + "/" + case_file +
                             " --quiet --no-figures --out " + out.string() + more,
                         env);
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// Outputs 0.. of `out` equal those of `ref` (time, field names, every value bitwise); `pieces`
// is what each output of `out` must be made of. Returns the number of fields compared.
int expect_same_outputs(const fs::path& ref, const fs::path& out, const std::vector<int>& pieces) {
  int compared = 0;
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    SCOPED_TRACE("output " + std::to_string(k));
    const Output a = read_output(ref, static_cast<int>(k)), b = read_output(out, static_cast<int>(k));
    EXPECT_EQ(a.pieces, 0);
    EXPECT_EQ(b.pieces, pieces[k]);
    EXPECT_EQ(a.time, b.time);
    EXPECT_EQ(a.fields.size(), b.fields.size());
    for (const auto& [name, v] : a.fields) {
      const auto it = b.fields.find(name);
      if (it == b.fields.end()) {
        ADD_FAILURE() << name << " missing";
        continue;
      }
      EXPECT_TRUE(same_bits(v, it->second)) << name << " differs from the 1-rank run";
      ++compared;
    }
  }
  EXPECT_EQ(read_output(out, static_cast<int>(pieces.size())).pieces, -1) << "an output beyond the expected ones";
  return compared;
}

// The nodes of every cell of a mesh file (XDMF order), uniform (attribute xdmf_cell_type: the
// one cell type) or Mixed (0: every cell led by its type code).
std::vector<std::vector<long long>> cell_nodes(const fs::path& mesh) {
  const auto topo = read_values<long long>(mesh, "/topology", H5T_NATIVE_LLONG);
  const std::size_t cells = read_values<double>(mesh, "/cell_volume", H5T_NATIVE_DOUBLE).size();
  int type = -1;
  const hid_t f = H5Fopen(mesh.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f >= 0) {
    const hid_t a = H5Aopen(f, "xdmf_cell_type", H5P_DEFAULT);
    if (a >= 0) {
      H5Aread(a, H5T_NATIVE_INT, &type);
      H5Aclose(a);
    }
    H5Fclose(f);
  }
  EXPECT_GE(type, 0) << mesh << ": xdmf_cell_type";
  auto nodes_of = [](long long code) -> std::size_t { return code == 6 ? 4 : code == 7 ? 5 : code == 8 ? 6 : code == 9 ? 8 : 0; };
  std::vector<std::vector<long long>> out;
  std::size_t k = 0;
  for (std::size_t c = 0; c < cells && k < topo.size(); ++c) {
    const std::size_t n = type == 0 ? nodes_of(topo[k++]) : nodes_of(type);
    if (n == 0 || k + n > topo.size()) break;
    out.emplace_back(topo.begin() + static_cast<std::ptrdiff_t>(k), topo.begin() + static_cast<std::ptrdiff_t>(k + n));
    k += n;
  }
  EXPECT_EQ(out.size(), cells) << mesh;
  EXPECT_EQ(k, topo.size()) << mesh;
  return out;
}

// Each piece's cells have the node coordinates (in the same order) and volumes of the same cells
// of the 1-rank mesh, and a piece holds only the points its cells use (no ghost cells' points).
void expect_piece_meshes_match(const fs::path& ref, const fs::path& out, int pieces) {
  const auto rp = read_values<double>(ref / "mesh.h5", "/points", H5T_NATIVE_DOUBLE);
  const auto rv = read_values<double>(ref / "mesh.h5", "/cell_volume", H5T_NATIVE_DOUBLE);
  const auto rn = cell_nodes(ref / "mesh.h5");
  ASSERT_FALSE(rv.empty());
  long long cells = 0;
  for (int r = 0; r < pieces; ++r) {
    const fs::path m = out / ("mesh.r" + std::to_string(r) + "of" + std::to_string(pieces) + ".h5");
    const auto p = read_values<double>(m, "/points", H5T_NATIVE_DOUBLE);
    const auto v = read_values<double>(m, "/cell_volume", H5T_NATIVE_DOUBLE);
    const auto gid = read_values<long long>(m, "/cell_gid", H5T_NATIVE_LLONG);
    const auto pn = cell_nodes(m);
    ASSERT_EQ(gid.size(), v.size()) << m;
    ASSERT_EQ(pn.size(), v.size()) << m;
    std::vector<bool> used(p.size() / 3, false);
    for (std::size_t c = 0; c < gid.size(); ++c) {
      const std::size_t g = static_cast<std::size_t>(gid[c]);
      ASSERT_LT(g, rv.size()) << m;
      EXPECT_EQ(v[c], rv[g]) << m << " cell " << c;
      ASSERT_EQ(pn[c].size(), rn[g].size()) << m << " cell " << c << ": another cell shape";
      for (std::size_t i = 0; i < pn[c].size(); ++i) {
        const std::size_t a = static_cast<std::size_t>(pn[c][i]), b = static_cast<std::size_t>(rn[g][i]);
        ASSERT_LT(a, used.size()) << m;
        used[a] = true;
        for (int d = 0; d < 3; ++d) EXPECT_EQ(p[3 * a + d], rp[3 * b + d]) << m << " cell " << c << " node " << i;
      }
    }
    for (std::size_t a = 0; a < used.size(); ++a) EXPECT_TRUE(used[a]) << m << ": point " << a << " unused";
    cells += static_cast<long long>(gid.size());
  }
  EXPECT_EQ(cells, static_cast<long long>(rv.size()));
}

// A copy of the run folder `from` that keeps only its checkpoint of step `step` (as if the run
// had stopped there).
fs::path copy_at_step(const fs::path& from, const std::string& name, int step) {
  const fs::path out = scratch(name);
  fs::copy(from, out, fs::copy_options::recursive);
  char keep[64];
  std::snprintf(keep, sizeof(keep), "checkpoint_%06d.h5", step);
  for (const auto& e : fs::directory_iterator(out / "checkpoints"))
    if (e.path().filename() != keep) fs::remove(e.path());
  fs::remove(out / "summary.json");
  return out;
}

// Every output of `out` is in `ranks` pieces, its index resolves, and its fields are `ref`'s.
void expect_pieces_of_the_reference(const fs::path& ref, const fs::path& out, int ranks) {
  std::vector<int> pieces;
  expect_xdmf_resolves(out, &pieces);
  ASSERT_GE(pieces.size(), 4u);
  EXPECT_EQ(pieces, std::vector<int>(pieces.size(), ranks));
  EXPECT_GE(expect_same_outputs(ref, out, pieces), static_cast<int>(pieces.size()) * 2);
}

const std::string kAdvectSets = " --set mesh.cells=[40,40,1] --set time.end_s=0.12 --set time.output_interval_s=0.04";

class MpiFieldPieces : public ::testing::Test {
 protected:
  // The wedge bin over 8 s (outputs at 0, 1, 4, 8 s; the step-200 checkpoint is at 1.3 s): the
  // 1-rank gathered reference and the 3-rank per-rank run, shared by the bin tests.
  static void SetUpTestSuite() {
    ref_ = new fs::path(scratch("pieces_bin_ref"));
    np3_ = new fs::path(scratch("pieces_bin_np3"));
    ref_rc_ = run_case(0, "paper_bin.yaml", *ref_, kBinSets).rc;
    const auto r = run_case(3, "paper_bin.yaml", *np3_, kBinSets + " --field-files per-rank");
    np3_rc_ = r.rc;
    np3_output_ = new std::string(r.output);
  }
  static void TearDownTestSuite() {
    delete ref_;
    delete np3_;
    delete np3_output_;
  }
  static fs::path* ref_;
  static fs::path* np3_;
  static std::string* np3_output_;
  static int ref_rc_, np3_rc_;
};
fs::path* MpiFieldPieces::ref_ = nullptr;
fs::path* MpiFieldPieces::np3_ = nullptr;
std::string* MpiFieldPieces::np3_output_ = nullptr;
int MpiFieldPieces::ref_rc_ = -1;
int MpiFieldPieces::np3_rc_ = -1;

}  // namespace

TEST_F(MpiFieldPieces, BinPiecesOnThreeRanksAndOnOneJoinToTheOneRankFieldsBitwise) {
  ASSERT_EQ(ref_rc_, 0);
  ASSERT_EQ(np3_rc_, 0) << *np3_output_;
  EXPECT_EQ(summary(*np3_)["steps"], summary(*ref_)["steps"]);
  EXPECT_FALSE(fs::exists(*np3_ / "mesh.h5")) << "per-rank output gathers nothing";
  EXPECT_FALSE(fs::exists(*np3_ / "fields_000000.h5"));
  EXPECT_GE(expect_same_outputs(*ref_, *np3_, {3, 3, 3, 3}), 4 * 12);
  expect_piece_meshes_match(*ref_, *np3_, 3);
  std::vector<int> pieces;
  EXPECT_EQ(expect_xdmf_resolves(*np3_, &pieces), 4 * 3 * (2 + 12));  // topology, points, 12 fields
  EXPECT_EQ(pieces, (std::vector<int>{3, 3, 3, 3}));

  // Without a launcher: one piece.
  const fs::path np0 = scratch("pieces_bin_np0");
  const auto r = run_case(0, "paper_bin.yaml", np0, kBinSets + " --field-files per-rank");
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_GE(expect_same_outputs(*ref_, np0, {1, 1, 1, 1}), 4 * 12);
  expect_piece_meshes_match(*ref_, np0, 1);
  EXPECT_EQ(expect_xdmf_resolves(np0, &pieces), 4 * (2 + 12));
}

TEST_F(MpiFieldPieces, BinCheckpointOfThreeRankPiecesContinuesOnTwoRanksAndGatheredOnOne) {
  ASSERT_EQ(ref_rc_, 0);
  ASSERT_EQ(np3_rc_, 0) << *np3_output_;
  {
    SCOPED_TRACE("restart on 2 ranks, per-rank");
    const fs::path out = copy_at_step(*np3_, "pieces_bin_restart_np2", 200);
    const auto r = run_case(2, "paper_bin.yaml", out, kBinSets + " --field-files per-rank --restart");
    ASSERT_EQ(r.rc, 0) << r.output;
    EXPECT_NE(r.output.find("restart from"), std::string::npos) << r.output;
    EXPECT_GE(expect_same_outputs(*ref_, out, {3, 3, 2, 2}), 4 * 12);
    for (const char* stale : {"fields_000002.r0of3.h5", "fields_000003.r2of3.h5"})
      EXPECT_FALSE(fs::exists(out / stale)) << stale << ": a later output of the interrupted run was left";
    expect_piece_meshes_match(*ref_, out, 2);
    std::vector<int> pieces;
    EXPECT_EQ(expect_xdmf_resolves(out, &pieces), (2 * 3 + 2 * 2) * (2 + 12));
    EXPECT_EQ(pieces, (std::vector<int>{3, 3, 2, 2}));
  }
  {
    SCOPED_TRACE("restart on 3 ranks, per-rank: the earlier outputs' piece meshes are kept");
    const fs::path out = copy_at_step(*np3_, "pieces_bin_restart_np3", 200);
    const auto r = run_case(3, "paper_bin.yaml", out, kBinSets + " --field-files per-rank --restart");
    ASSERT_EQ(r.rc, 0) << r.output;
    EXPECT_GE(expect_same_outputs(*ref_, out, {3, 3, 3, 3}), 4 * 12);
    expect_piece_meshes_match(*ref_, out, 3);
  }
  {
    SCOPED_TRACE("restart on 1 rank, gathered");
    const fs::path out = copy_at_step(*np3_, "pieces_bin_restart_np0", 200);
    const auto r = run_case(0, "paper_bin.yaml", out, kBinSets + " --restart");
    ASSERT_EQ(r.rc, 0) << r.output;
    EXPECT_GE(expect_same_outputs(*ref_, out, {3, 3, 0, 0}), 4 * 12);
    std::vector<int> pieces;
    EXPECT_EQ(expect_xdmf_resolves(out, &pieces), (2 * 3 + 2 * 1) * (2 + 12));
    EXPECT_EQ(pieces, (std::vector<int>{3, 3, 0, 0}));
  }
}

// Rank 1 cannot put its piece of output 2 in place (a folder of that name is in the way); rank 0
// wrote its piece. Every rank stops with the same output error, and rank 0's piece is removed.
TEST_F(MpiFieldPieces, APieceOneRankCannotWriteFailsEveryRankAndLeavesNoPartOfThatOutput) {
  ASSERT_EQ(np3_rc_, 0) << *np3_output_;
  const fs::path out = copy_at_step(*np3_, "pieces_bin_write_failure", 200);
  fs::create_directories(out / "fields_000002.r1of2.h5" / "in_the_way");
  const auto r = run_case(2, "paper_bin.yaml", out, kBinSets + " --field-files per-rank --restart");
  EXPECT_EQ(r.rc, 4) << r.output;
  std::size_t n = 0;
  for (std::size_t p = r.output.find("granflow: output error"); p != std::string::npos;
       p = r.output.find("granflow: output error", p + 1))
    ++n;
  EXPECT_EQ(n, 1u) << "one message for a failure every rank agreed on:\n" << r.output;
  EXPECT_NE(r.output.find("fields_000002.r1of2.h5: cannot move the finished file into place: Is a directory"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out / "fields_000002.r0of2.h5")) << "rank 0's piece of the failed output is left";
  std::vector<int> pieces;
  EXPECT_EQ(expect_xdmf_resolves(out, &pieces), 2 * 3 * (2 + 12));
  EXPECT_EQ(pieces, (std::vector<int>{3, 3})) << "fields.xdmf lists an output that was not written";
}

// advect (the halo-exchanging transport on a box) on 4 ranks in per-rank pieces.
TEST(MpiFieldPiecesAdvect, FourRankPiecesJoinToTheOneRankFieldsBitwise) {
  const fs::path ref = scratch("pieces_advect_ref"), out = scratch("pieces_advect_np4");
  const auto r0 = run_case(0, "advect_box.yaml", ref, kAdvectSets);
  ASSERT_EQ(r0.rc, 0) << r0.output;
  const auto r = run_case(4, "advect_box.yaml", out, kAdvectSets + " --field-files per-rank");
  ASSERT_EQ(r.rc, 0) << r.output;
  expect_pieces_of_the_reference(ref, out, 4);
  expect_piece_meshes_match(ref, out, 4);
}

// A restart on the same rank count with another partition (METIS before, blocks now) would have
// to overwrite the piece meshes the earlier outputs are drawn on: refused before anything is
// written, naming the ways out; the same partition continues on the pieces in place. (The wedge
// bin's columns form a chain, which METIS and blocks cut alike, so this uses the 2D box.)
TEST(MpiFieldPiecesAdvect, RestartWithAnotherPartitionOnTheSameRankCountIsRefused) {
  const std::string sets =
      kAdvectSets + " --set checkpoint.interval_steps=20 --set checkpoint.keep=10 --field-files per-rank";
  const fs::path ref = scratch("pieces_advect_part_ref"), np3 = scratch("pieces_advect_part_np3");
  ASSERT_EQ(run_case(0, "advect_box.yaml", ref, kAdvectSets).rc, 0);
  const auto r3 = run_case(3, "advect_box.yaml", np3, sets);
  ASSERT_EQ(r3.rc, 0) << r3.output;
  const fs::path block = copy_at_step(np3, "pieces_advect_part_block", 20);
  const std::string before = slurp(block / "mesh.r1of3.h5");
  const auto rb = run_case(3, "advect_box.yaml", block, sets + " --restart", "GRANFLOW_PARTITION=block");
  EXPECT_EQ(rb.rc, 4) << rb.output;
  EXPECT_NE(rb.output.find("another partition"), std::string::npos) << rb.output;
  EXPECT_NE(rb.output.find("--field-files gathered"), std::string::npos) << rb.output;
  EXPECT_EQ(slurp(block / "mesh.r1of3.h5"), before) << "a piece mesh of the earlier outputs was replaced";

  const fs::path same = copy_at_step(np3, "pieces_advect_part_same", 20);
  const auto rs = run_case(3, "advect_box.yaml", same, sets + " --restart");
  ASSERT_EQ(rs.rc, 0) << rs.output;
  expect_pieces_of_the_reference(ref, same, 3);
}
