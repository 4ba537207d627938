// SPDX-License-Identifier: BSD-3-Clause
// Checkpoint files in-process: exact round trip of Views and scalars, checksum and truncation
// detection with fallback to the previous checkpoint, keep-K rotation, a failed write that keeps
// the previous checkpoint, the case-mismatch refusal, and the SIGTERM flag -> Interrupted path.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/error.hpp"
#include "core/types.hpp"
#include "io/checkpoint.hpp"
#include "io/output.hpp"

using namespace granflow;
namespace fs = std::filesystem;

namespace {

const char* kCase = "scene: advect\ntime: {end_s: 1.0}\ncheckpoint: {interval_steps: 0, interval_wall_s: 600, keep: 2}\n";

struct TempDir {
  fs::path p;
  explicit TempDir(const std::string& tag)
      : p(fs::temp_directory_path() / ("granflow_ckpt_" + tag + "_" + std::to_string(::getpid()))) {
    fs::remove_all(p);
    fs::create_directories(p);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(p, ec);
  }
};

CheckpointSetup setup(const fs::path& out, bool restart, int keep = 2, const std::string& resolved = kCase) {
  CheckpointSetup s;
  s.out_dir = out.string();
  s.resolved_case = resolved;
  s.scene = "advect";
  s.restart = restart;
  s.options.keep = keep;
  s.options.interval_steps = 0;
  s.options.interval_wall_s = 0;
  return s;
}

// Fills a state whose values depend on `seed` (so each checkpoint step is distinguishable).
struct Fields {
  ScalarField a{"a", 7};
  CellField b{"b", 5, 3};
  IndexView m{"m", 4};
  explicit Fields(double seed) {
    auto ha = Kokkos::create_mirror_view(a);
    auto hb = Kokkos::create_mirror_view(b);
    auto hm = Kokkos::create_mirror_view(m);
    for (int i = 0; i < 7; ++i) ha(i) = seed + 1.0 / (i + 3.0);
    ha(0) = -0.0;
    ha(1) = std::numeric_limits<double>::denorm_min();
    ha(2) = std::numeric_limits<double>::quiet_NaN();
    for (int i = 0; i < 5; ++i)
      for (int k = 0; k < 3; ++k) hb(i, k) = seed * 1e-7 + i * 10 + k + 0.1;
    for (int i = 0; i < 4; ++i) hm(i) = i * 3 - 2;
    Kokkos::deep_copy(a, ha);
    Kokkos::deep_copy(b, hb);
    Kokkos::deep_copy(m, hm);
  }
  void save(CheckpointState& s, double seed) const {
    s.put_view("a", a);
    s.put_view("b", b);
    s.put_view("m", m);
    s.put("seed", seed);
    s.put("count", 42L);
    s.put("list", std::vector<double>{1.5, -2.25, 1e300});
    s.put("text", std::string("time_s,a\n0,1\n"));
    s.put("table", std::vector<std::vector<double>>{{1, 2}, {3, 4}, {5, 6}}, 2);
  }
};

template <class V>
bool same_bits(const V& x, const V& y) {
  auto hx = Kokkos::create_mirror_view_and_copy(HostMemSpace(), x);
  auto hy = Kokkos::create_mirror_view_and_copy(HostMemSpace(), y);
  return hx.span() == hy.span() &&
         std::memcmp(hx.data(), hy.data(), hx.span() * sizeof(typename V::value_type)) == 0;
}

// Flips one byte inside the raw data of dataset `name` (contiguous layout).
void flip_payload_byte(const fs::path& file, const std::string& name) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  ASSERT_GE(d, 0);
  const haddr_t off = H5Dget_offset(d);
  H5Dclose(d);
  H5Fclose(f);
  ASSERT_NE(off, HADDR_UNDEF);
  std::fstream io(file, std::ios::in | std::ios::out | std::ios::binary);
  io.seekg(static_cast<std::streamoff>(off) + 3);
  char c = 0;
  io.read(&c, 1);
  c ^= 0x10;
  io.seekp(static_cast<std::streamoff>(off) + 3);
  io.write(&c, 1);
}

}  // namespace

TEST(Checkpoint, RoundTripIsBitwiseForViewsScalarsTextAndTables) {
  TempDir d("roundtrip");
  Fields f(1.0);
  {
    Checkpointer ck(setup(d.p, false));
    ck.write(17, 0.125, [&](CheckpointState& s) { f.save(s, 1.0); });
  }
  EXPECT_TRUE(fs::exists(d.p / "checkpoints" / "checkpoint_000017.h5"));
  Checkpointer ck(setup(d.p, true));
  auto c = ck.restore();
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->step, 17);
  EXPECT_EQ(c->time, 0.125);
  Fields g(99.0);
  c->state.get_view("a", g.a);
  c->state.get_view("b", g.b);
  c->state.get_view("m", g.m);
  EXPECT_TRUE(same_bits(f.a, g.a));
  EXPECT_TRUE(same_bits(f.b, g.b));
  EXPECT_TRUE(same_bits(f.m, g.m));
  EXPECT_EQ(c->state.real("seed"), 1.0);
  EXPECT_EQ(c->state.integer("count"), 42);
  EXPECT_EQ(c->state.reals("list"), (std::vector<double>{1.5, -2.25, 1e300}));
  EXPECT_EQ(c->state.text("text"), "time_s,a\n0,1\n");
  EXPECT_EQ(c->state.table("table"), (std::vector<std::vector<double>>{{1, 2}, {3, 4}, {5, 6}}));
  ScalarField wrong("wrong", 8);
  EXPECT_THROW(c->state.get_view("a", wrong), Error);
  EXPECT_THROW(c->state.real("absent"), Error);
}

TEST(Checkpoint, KeepsTheNewestKAndFallsBackPastCorruptOrTruncatedOnes) {
  TempDir d("fallback");
  {
    Checkpointer ck(setup(d.p, false, 2));
    for (long step : {10L, 20L, 30L, 40L}) {
      Fields f(static_cast<double>(step));
      ck.write(step, step * 0.5, [&](CheckpointState& s) { f.save(s, static_cast<double>(step)); });
    }
    ck.write(50, 25.0, [&](CheckpointState& s) { Fields(50.0).save(s, 50.0); });
  }
  auto list = list_checkpoints((d.p / "checkpoints").string());
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].first, 40);
  EXPECT_EQ(list[1].first, 50);

  // Flipped payload byte in the newest: checksum mismatch -> previous one, newest renamed.
  flip_payload_byte(d.p / "checkpoints" / "checkpoint_000050.h5", "/state/b");
  {
    Checkpointer ck(setup(d.p, true, 2));
    auto c = ck.restore();
    ASSERT_TRUE(c.has_value());
    EXPECT_EQ(c->step, 40);
    EXPECT_EQ(c->state.real("seed"), 40.0);
  }
  EXPECT_TRUE(fs::exists(d.p / "checkpoints" / "checkpoint_000050.h5.corrupt"));
  EXPECT_FALSE(fs::exists(d.p / "checkpoints" / "checkpoint_000050.h5"));
  try {
    read_checkpoint_file((d.p / "checkpoints" / "checkpoint_000050.h5.corrupt").string(), nullptr, nullptr);
    ADD_FAILURE() << "corrupt checkpoint read without error";
  } catch (const CheckpointCorrupt& e) {
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos) << e.what();
  }

  // Truncated newest (killed mid-copy, disk trouble): also detected.
  {
    Checkpointer ck(setup(d.p, false, 3));
    ck.write(60, 30.0, [&](CheckpointState& s) { Fields(60.0).save(s, 60.0); });
  }
  const fs::path p60 = d.p / "checkpoints" / "checkpoint_000060.h5";
  fs::resize_file(p60, fs::file_size(p60) / 2);
  {
    Checkpointer ck(setup(d.p, true, 3));
    auto c = ck.restore();
    ASSERT_TRUE(c.has_value());
    EXPECT_EQ(c->step, 40);
  }
  // Nothing usable left: a fresh start (nullopt), not an error.
  fs::remove(d.p / "checkpoints" / "checkpoint_000040.h5");
  Checkpointer ck(setup(d.p, true, 3));
  EXPECT_FALSE(ck.restore().has_value());
}

TEST(Checkpoint, FailedWriteIsAnOutputErrorAndKeepsThePreviousCheckpoint) {
  TempDir d("failed");
  Checkpointer ck(setup(d.p, false, 1));
  ck.write(1, 0.1, [&](CheckpointState& s) { Fields(1.0).save(s, 1.0); });
  const fs::path dir = d.p / "checkpoints";
  // Something in the way of the final name (rename fails) ...
  fs::create_directories(dir / "checkpoint_000002.h5" / "x");
  EXPECT_THROW(ck.write(2, 0.2, [&](CheckpointState& s) { Fields(2.0).save(s, 2.0); }), OutputError);
  // ... and of the temporary file (create fails).
  fs::create_directories(dir / (std::string("checkpoint_000003.h5.tmp.") + std::to_string(::getpid())) / "x");
  try {
    ck.write(3, 0.3, [&](CheckpointState& s) { Fields(3.0).save(s, 3.0); });
    ADD_FAILURE() << "no OutputError";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("checkpoint_000001.h5 is kept"), std::string::npos) << e.what();
  }
  const Checkpoint c = read_checkpoint_file((dir / "checkpoint_000001.h5").string(), nullptr, nullptr);
  EXPECT_EQ(c.step, 1);
  EXPECT_EQ(c.state.real("seed"), 1.0);
}

TEST(Checkpoint, RefusesACheckpointOfAnotherCaseOrSceneNamingTheDifference) {
  TempDir d("mismatch");
  {
    Checkpointer ck(setup(d.p, false));
    ck.write(5, 0.5, [&](CheckpointState& s) { Fields(5.0).save(s, 5.0); });
  }
  // Only the checkpoint section differs: accepted.
  {
    Checkpointer ck(setup(d.p, true, 2, "scene: advect\ntime: {end_s: 1.0}\ncheckpoint: {interval_steps: 7, keep: 5}\n"));
    EXPECT_TRUE(ck.restore().has_value());
  }
  try {
    Checkpointer ck(setup(d.p, true, 2, "scene: advect\ntime: {end_s: 2.0}\n"));
    ck.restore();
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("time.end_s = 1.0 in the checkpoint, 2.0 now"), std::string::npos) << e.what();
  }
  CheckpointSetup other = setup(d.p, true);
  other.scene = "bag_storage";
  Checkpointer ck(other);
  EXPECT_THROW(ck.restore(), InputError);
}

TEST(Checkpoint, StepIntervalAndSigtermWriteAndInterrupt) {
  TempDir d("signal");
  CheckpointSetup s = setup(d.p, false, 10);
  s.options.interval_steps = 3;
  s.handle_signals = true;
  {
    Checkpointer ck(s);
    auto save = [&](CheckpointState& st) { st.put("x", 1.0); };
    for (long step = 1; step <= 7; ++step) ck.end_of_step(step, step * 0.1, save);
    EXPECT_EQ(ck.written(), 2);  // steps 3 and 6
    std::raise(SIGTERM);         // the handler only sets the flag
    EXPECT_EQ(interrupt_signal(), SIGTERM);
    EXPECT_THROW(ck.end_of_step(8, 0.8, save), Interrupted);
    EXPECT_EQ(interrupt_signal(), 0);
  }
  auto list = list_checkpoints((d.p / "checkpoints").string());
  ASSERT_EQ(list.size(), 3u);
  EXPECT_EQ(list.back().first, 8);
  // The previous disposition is back once the Checkpointer is gone.
  struct sigaction now;
  sigaction(SIGTERM, nullptr, &now);
  EXPECT_EQ(now.sa_handler, SIG_DFL);
}

TEST(Checkpoint, CaseHashIgnoresTheCheckpointSection) {
  EXPECT_EQ(case_for_checkpoint("a: 1\ncheckpoint: {keep: 4}\nb: [1, 2]\n"), case_for_checkpoint("a: 1\nb: [1, 2]\n"));
  EXPECT_NE(case_for_checkpoint("a: 1\n"), case_for_checkpoint("a: 2\n"));
}
