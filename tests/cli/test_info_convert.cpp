// `wavequad info` and `wavequad convert` as a user runs them: output, exit
// codes (sysexits) and the files they write.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "cli_run.h"
#include "core/mesh/io.h"

namespace {

using wq::test::CliRun;
using wq::test::kData;
using wq::test::run;
const std::string kShared = WAVEQUAD_SHARED_MESHES;

std::string tmp(const std::string& name) { return ::testing::TempDir() + "/wq_cli_" + name; }

bool has(const std::string& s, const std::string& w) { return s.find(w) != std::string::npos; }

}  // namespace

TEST(CliInfo, DescribesACleanMesh) {
  CliRun r = run("info " + kData + "/fandisk.off");
  EXPECT_EQ(r.code, 0);
  EXPECT_TRUE(has(r.out, "V=7229")) << r.out;
  EXPECT_TRUE(has(r.out, "F=14454"));
  EXPECT_TRUE(has(r.out, "E=21681"));
  EXPECT_TRUE(has(r.out, "chi=2 genus=0"));
  EXPECT_TRUE(has(r.out, "sharp edges (> 45 deg)"));
  EXPECT_TRUE(has(r.out, "findings: none"));
}

TEST(CliInfo, JsonHasFiguresFindingsAndRepairs) {
  CliRun r = run("info --json " + kData + "/tetrahedron_duplicates.off");
  EXPECT_EQ(r.code, 0);
  for (const char* w : {"\"vertices\": 8", "\"components\": 2", "\"kind\": \"duplicate_vertex\", \"count\": 4",
                        "\"action\": \"weld_duplicates\"", "\"refused\": null", "\"edge_length\"", "\"genus\": 0"})
    EXPECT_TRUE(has(r.out, w)) << w << "\n" << r.out;
}

TEST(CliInfo, RepairedNonManifoldVertex) {
  CliRun r = run("info " + kData + "/non_manifold.off");
  EXPECT_EQ(r.code, 0);
  EXPECT_TRUE(has(r.out, "non-manifold vertices: 1 [0]")) << r.out;
  EXPECT_TRUE(has(r.out, "repaired: split 1 non-manifold vertices")) << r.out;
}

TEST(CliInfo, RefusalsExit65) {
  const std::string bad = tmp("garbage.off");
  std::ofstream(bad) << "OFF\n3 1 0\n0 0 0\n1 0 0\n";
  EXPECT_EQ(run("info " + bad).code, 65);
  const std::string nm = tmp("fin.off");
  std::ofstream(nm) << "OFF\n6 4 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n"
                       "3 0 1 2\n3 1 0 3\n3 0 1 4\n3 1 0 5\n";
  CliRun r = run("info " + nm);
  EXPECT_EQ(r.code, 65);
  EXPECT_TRUE(has(r.out, "refused: 1 non-manifold edges")) << r.out;
  EXPECT_EQ(run("info --non-manifold drop-faces " + nm).code, 0);
}

TEST(CliInfo, SharedBadMeshes) {
  if (!std::filesystem::exists(kShared + "/beetle.obj")) GTEST_SKIP();
  EXPECT_EQ(run("info " + kShared + "/all_degen.off").code, 65);
  EXPECT_EQ(run("info " + kShared + "/beetle.obj").code, 65);
  EXPECT_EQ(run("info " + kShared + "/cycloidal.ply").code, 65);
  EXPECT_EQ(run("info --non-manifold drop-faces " + kShared + "/beetle.obj").code, 0);
  EXPECT_EQ(run("info " + kShared + "/fused_vertices.off").code, 0);
}

TEST(CliInfo, UsageNoInputAndLimits) {
  CliRun h = run("info --help");
  EXPECT_EQ(h.code, 0);
  for (const char* w : {"--json", "(default: 45)", "--max-vertices", "(default: 20000000)", "--max-file-mb"})
    EXPECT_TRUE(has(h.out, w)) << w << "\n" << h.out;
  EXPECT_EQ(run("info").code, 64);
  EXPECT_EQ(run("info --bogus " + kData + "/fandisk.off").code, 64);
  EXPECT_EQ(run("info --non-manifold maybe " + kData + "/fandisk.off").code, 64);
  EXPECT_EQ(run("info " + tmp("does-not-exist.obj")).code, 66);
  EXPECT_EQ(run("info --max-vertices 100 " + kData + "/fandisk.off").code, 65);
}

TEST(CliConvert, DracoExactRoundTripIsBitExact) {
  const std::string drc = tmp("fandisk.drc"), off = tmp("fandisk_back.off");
  ASSERT_EQ(run("convert " + kData + "/fandisk.off " + drc).code, 0);
  ASSERT_EQ(run("convert " + drc + " " + off).code, 0);
  const wq::PolygonSoup a = wq::read_mesh(kData + "/fandisk.off"), b = wq::read_mesh(off);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (size_t i = 0; i < a.points.size(); ++i) ASSERT_EQ(std::memcmp(a.points[i].data(), b.points[i].data(), 24), 0);
  EXPECT_EQ(a.polygons, b.polygons);
}

TEST(CliConvert, CompactQuadsAndEveryFormat) {
  const std::string drc = tmp("cube.drc");
  ASSERT_EQ(run("convert --draco-mode compact --quantization 12 " + kData + "/cube_quads.obj " + drc).code, 0);
  EXPECT_EQ(wq::read_mesh(drc).polygons, wq::read_mesh(kData + "/cube_quads.obj").polygons);
  for (const char* ext : {".obj", ".ply", ".off"}) {
    const std::string out = tmp(std::string("cube") + ext);
    ASSERT_EQ(run("convert " + drc + " " + out).code, 0) << ext;
    EXPECT_EQ(wq::read_mesh(out).polygons.size(), 6u) << ext;
  }
}

TEST(CliConvert, ExitCodes) {
  const std::string in = kData + "/cube_quads.obj";
  EXPECT_EQ(run("convert " + in + " /nonexistent-dir/sub/out.obj").code, 73);
  EXPECT_EQ(run("convert " + in + " " + tmp("out.xyz")).code, 64);
  EXPECT_EQ(run("convert " + in + " " + tmp("out.drc") + " --quantization 0").code, 64);
  EXPECT_EQ(run("convert " + in + " " + tmp("out.drc") + " --draco-mode lossy").code, 64);
  EXPECT_EQ(run("convert " + tmp("missing.obj") + " " + tmp("out.obj")).code, 66);
  const std::string bad = tmp("bad_index.obj");
  std::ofstream(bad) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
  EXPECT_EQ(run("convert " + bad + " " + tmp("bad.drc")).code, 65);
  CliRun h = run("convert --help");
  EXPECT_TRUE(has(h.out, "(default: exact)")) << h.out;
  EXPECT_TRUE(has(h.out, "(default: 14)"));
}

TEST(CliRender, LookAtFramesAPointAndRefusesBadPoints) {
  const std::string in = kData + "/cube_quads.obj", a = tmp("render_a.png"), b = tmp("render_b.png");
  ASSERT_EQ(run("render " + in + " -o " + a + " --width 80 --height 60").code, 0);
  ASSERT_EQ(run("render " + in + " -o " + b + " --width 80 --height 60 --zoom 3 --look-at 1,1,1").code, 0);
  auto bytes = [](const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  };
  EXPECT_NE(bytes(a), bytes(b));
  const std::string err = tmp("render_err.txt");
  for (const char* bad : {"1,2", "1,2,x", "1;2;3", "1,2,3,4", "nan,0,0"}) {
    CliRun r = run("render " + in + " -o " + b + " --look-at '" + bad + "'", err);
    EXPECT_EQ(r.code, 64) << bad;
    EXPECT_TRUE(has(r.err, "--look-at")) << bad << ": " << r.err;
  }
}
