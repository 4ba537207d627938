// SPDX-License-Identifier: BSD-3-Clause
// The .geo policy (src/io/gmsh_geo.hpp): what check_geo_script refuses and
// what it lets through (comments, strings, option names), that the shipped .geo passes, and that a
// trusted script runs under gmsh's sandbox (its own working folder) while an untrusted one never
// reaches gmsh.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "io/gmsh_geo.hpp"
#include "io/process.hpp"

namespace fs = std::filesystem;
using granflow::check_geo_script;

namespace {
std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(GeoPolicy, RefusesProgramsFilesAndOptionsOutsideMeshAndGeometry) {
  const std::vector<std::pair<std::string, std::string>> refused{
      {"SystemCall \"rm -rf /\";", "'SystemCall' runs a program"},
      {"x = 1;\nNonBlockingSystemCall \"sleep 9\";", "line 2: 'NonBlockingSystemCall'"},
      {"systemcall \"x\";", "runs a program"},  // no spelling slips through
      {"Include \"other.geo\";", "reads another file"},
      {"Merge \"a.step\";", "reads another file"},
      {"a() = ShapeFromFile(\"b.brep\");", "reads another file"},
      {"Save \"x.msh\";", "writes a file"},
      {"Printf(\"%g\", 1) > \"/tmp/x\";", "'Printf(...) >' writes a file"},
      {"Printf(\"%g\", Sin(1)) >> \"/tmp/x\";", "writes a file"},
      {"CreateDir \"/tmp/d\";", "creates a folder"},
      {"Plugin(Smooth).Run;", "runs a plugin"},
      {"Sleep 100;", "stalls gmsh"},
      {"OnelabRun(\"x\", \"y\");", "runs a program"},
      {"General.SaveOptions = 1;", "General.SaveOptions"},
      {"Print.Width = 10;", "'Print' writes a file"},
      {"Solver.Executable0 = \"/bin/sh\";", "Solver.Executable0"},
      {"PostProcessing.Format = 1;", "PostProcessing.Format"},
      {"View[0].Visible = 0;", "View"}};
  for (const auto& [text, why] : refused) {
    const std::string r = check_geo_script(text);
    EXPECT_NE(r.find(why), std::string::npos) << "'" << text << "' gave '" << r << "'";
  }
}

TEST(GeoPolicy, LetsCommentsStringsAndMeshOptionsThrough) {
  const std::vector<std::string> allowed{
      "// SystemCall \"x\"; Include \"y\";\nPoint(1) = {0, 0, 0};",
      "/* Save \"x\"\n Merge \"y\" */ Point(1) = {0, 0, 0};",
      "Printf(\"SystemCall Include Save %g\", 1);",
      "Mesh.SaveAll = 0; Mesh.CharacteristicLengthMax = 0.1; Geometry.Tolerance = 1e-8;",
      "General.Terminal = 1; General.NumThreads = 1;",
      "If (x > 1)\n  Error(\"x > 1\");\nEndIf",
      "s = \"a \\\"quoted\\\" Include\"; Point(1) = {0, 0, 0};"};
  for (const auto& text : allowed) EXPECT_EQ(check_geo_script(text), "") << text;
  // The shipped script passes.
  const fs::path shipped = fs::path(GRANFLOW_CASES) / "meshes" / "conical_hopper.geo";
  EXPECT_EQ(check_geo_script(slurp(shipped)), "");
}

// An untrusted script is refused before gmsh runs (the marker is never made); the same script
// with mesh.geo_trusted runs, and gmsh's relative writes land in its private folder only.
TEST(GeoPolicy, TrustedScriptsRunSandboxedUntrustedOnesNever) {
  if (granflow::find_executable("gmsh").empty()) GTEST_SKIP() << "gmsh not installed (Debian package gmsh)";
  granflow::TempDir d("granflow-test-geo-");
  const fs::path marker = fs::path(d.path()) / "marker";
  const fs::path geo = fs::path(d.path()) / "box.geo";
  std::ofstream(geo) << "SystemCall \"touch " << marker.string() << "\";\n"
                     << "Printf(\"relative\") > \"relative_file\";\n"
                     << "SetFactory(\"OpenCASCADE\");\nBox(1) = {0, 0, 0, 1, 1, 1};\n"
                     << "Mesh.CharacteristicLengthMax = 0.5;\n";
  granflow::GeoMeshRequest req;
  req.geo_path = geo.string();
  EXPECT_THROW(granflow::mesh_geo_with_gmsh(req), granflow::MeshError);
  EXPECT_FALSE(fs::exists(marker));
  req.trusted = true;
  const auto source = granflow::mesh_geo_with_gmsh(req);
  EXPECT_GT(source.n_cells(), 0);
  EXPECT_TRUE(fs::exists(marker)) << "the trusted script did not run";
  EXPECT_FALSE(fs::exists(fs::current_path() / "relative_file")) << "gmsh wrote into the caller's folder";
}
