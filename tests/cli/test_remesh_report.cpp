// `wavequad remesh ... --report r.json --picture p.png --html h.html` as a
// user runs it on the flat square (0.2 x 0.125, s = 1): the three files, the
// report stage's figures in the JSON agreeing with the mesh written, a PNG
// that decodes and is not blank, a self-contained page.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <google/protobuf/util/json_util.h>

#include "cli_run.h"
#include "core/mesh/io.h"
#include "core/report/png.h"
#include "wavequad/v1/report.pb.h"

namespace {

using wq::test::CliRun;
using wq::test::kData;
using wq::test::run;

std::string tmp(const std::string& name) { return ::testing::TempDir() + "/wq_cli_report_" + name; }

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

bool has(const std::string& s, const std::string& w) { return s.find(w) != std::string::npos; }

// The report the CLI wrote to `path`, parsed from protobuf JSON.
::testing::AssertionResult read_report(const std::string& path, wavequad::v1::Report* rep) {
  const std::string text = slurp(path);
  if (google::protobuf::util::JsonStringToMessage(text, rep).ok()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "no report in " << path << ": " << text.substr(0, 500);
}

const std::string kSquare = " --size-x 0.2 --size-y 0.125 --subdivision 1 --quiet";

TEST(CliRemeshReport, WritesReportPictureAndPage) {
  const std::string obj = tmp("square.obj"), json = tmp("r.json"), png = tmp("p.png"), html = tmp("h.html");
  for (const auto& f : {obj, json, png, html}) std::filesystem::remove(f);
  CliRun r = run("remesh " + kData + "/square.off -o " + obj + kSquare + " --report " + json + " --picture " + png +
                     " --html " + html,
                 tmp("square.err"));
  ASSERT_EQ(r.code, 0);
  EXPECT_EQ(r.err, "");  // --quiet, and no quad is inverted

  // The mesh written: all quads.
  const wq::PolygonSoup mesh = wq::read_mesh(obj);
  ASSERT_FALSE(mesh.polygons.empty());
  for (const auto& p : mesh.polygons) ASSERT_EQ(p.size(), 4u);

  // The JSON parses as the Report and holds the report stage's figures for
  // that mesh.
  const std::string text = slurp(json);
  wavequad::v1::Report rep;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(text, &rep).ok()) << text.substr(0, 500);
  ASSERT_GE(rep.stages_size(), 7);
  EXPECT_EQ(rep.stages(rep.stages_size() - 1).name(), "report");
  EXPECT_TRUE(rep.stages(rep.stages_size() - 1).figures().count("singularities"));
  EXPECT_EQ(rep.quads().quads(), mesh.polygons.size());
  EXPECT_EQ(rep.quads().vertices(), mesh.points.size());
  uint64_t corners = rep.quads().corner_angle_hist().below() + rep.quads().corner_angle_hist().above();
  for (auto c : rep.quads().corner_angle_hist().counts()) corners += c;
  EXPECT_EQ(corners, 4 * mesh.polygons.size());
  EXPECT_EQ(rep.fit_error().quads(), mesh.polygons.size());
  EXPECT_GT(rep.distances().samples_on_quads(), 0u);
  EXPECT_LT(rep.distances().hausdorff_relative(), 1e-6);  // flat output in the flat square
  EXPECT_NEAR(rep.distances().bbox_diagonal(), std::sqrt(2.0), 1e-12);
  EXPECT_EQ(rep.input().faces(), 5000u);
  // protobuf's JSON mapping, zeros printed ("0 singularities" is visible).
  for (const char* w : {"\"cornerAngleHist\"", "\"fitError\"", "\"hausdorff\"", "\"singularities\"", "\"count\""})
    EXPECT_TRUE(has(text, w)) << w;

  // A valid PNG of the default size, with pixels other than the background.
  const std::string bytes = slurp(png);
  ASSERT_GE(bytes.size(), 8u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const wq::Image img = wq::decode_png(bytes);
  EXPECT_EQ(img.width, 1200);
  EXPECT_EQ(img.height, 900);
  size_t drawn = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) drawn += img.at(x, y) != wq::Rgb{255, 255, 255} ? 1 : 0;
  EXPECT_GT(drawn, size_t(img.width) * img.height / 50);

  // One page with the pictures inlined, the histograms as SVG, no outside files.
  const std::string page = slurp(html);
  EXPECT_TRUE(has(page, "<html"));
  EXPECT_TRUE(has(page, "data:image/png;base64,"));
  EXPECT_TRUE(has(page, "<svg"));
  EXPECT_FALSE(has(page, "src=\"http"));
}

// A mesh with inverted quads is written, but never silently. fandisk at 2000
// quads has some today (corners at feature nodes with one chart on a side):
// stderr must say how many, as the report does; without any, it must not.
TEST(CliRemeshReport, InvertedQuadsInTheWrittenMeshAreReported) {
  const std::string obj = tmp("fandisk.obj"), json = tmp("fandisk.json");
  CliRun r = run("remesh " + kData + "/fandisk.off -o " + obj + " --quads 2000 --quiet --report " + json,
                 tmp("fandisk.err"));
  ASSERT_EQ(r.code, 0) << r.err;
  wavequad::v1::Report rep;
  ASSERT_TRUE(read_report(json, &rep));
  const uint64_t inverted = rep.quads().inverted_quads();
  const std::string line = "wavequad: warning: " + std::to_string(inverted) + " of " +
                           std::to_string(rep.quads().quads()) + " quads in '" + obj + "' are inverted";
  EXPECT_EQ(has(r.err, line), inverted > 0) << r.err;
  EXPECT_EQ(has(r.err, "inverted"), inverted > 0) << r.err;
  // Within 1 % of the diagonal (0.72 % today): no distance warning.
  EXPECT_EQ(has(r.err, "of the bounding-box diagonal from the input"), rep.distances().hausdorff_relative() > 0.01)
      << r.err;
  const auto& figures = rep.stages(rep.stages_size() - 1).figures();
  ASSERT_TRUE(figures.count("inverted_quads"));
  EXPECT_EQ(figures.at("inverted_quads"), double(inverted));
}

// With --subdivision 4 every chart of the unit square is 4 x 4 quads, and
// its 9 charts make 144 where --quads asked for 50: the mesh is written, and
// stderr says how far off the count is and why.
TEST(CliRemeshReport, AQuadCountFarFromTheTargetIsReported) {
  const std::string obj = tmp("square50.obj"), json = tmp("square50.json");
  CliRun r = run("remesh " + kData + "/square.off -o " + obj + " --quads 50 --subdivision 4 --quiet --report " + json,
                 tmp("square50.err"));
  ASSERT_EQ(r.code, 0) << r.err;
  wavequad::v1::Report rep;
  ASSERT_TRUE(read_report(json, &rep));
  const uint64_t quads = rep.quads().quads();
  ASSERT_GT(quads, 55u);
  EXPECT_TRUE(has(r.err, "wavequad: warning: '" + obj + "' has " + std::to_string(quads) + " quads, ")) << r.err;
  EXPECT_TRUE(has(r.err, " % off the target of 50 (more than 10 %); --subdivision fixes the quads per chart")) << r.err;
  // Without --subdivision the fit lands within 10 %, and nothing is said.
  r = run("remesh " + kData + "/square.off -o " + obj + " --quads 50 --quiet --report " + json, tmp("square50.err"));
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(read_report(json, &rep));
  EXPECT_LE(std::abs(double(rep.quads().quads()) - 50), 5) << rep.quads().quads();
  EXPECT_FALSE(has(r.err, "off the target")) << r.err;
}

// 100 quads cannot follow the torus's tube: the mesh is written, and stderr
// says how far from the input it is and where, as the report does.
TEST(CliRemeshReport, AMeshFarFromTheInputIsReported) {
  const std::string obj = tmp("torus100.obj"), json = tmp("torus100.json");
  CliRun r = run("remesh " + std::string(WAVEQUAD_SHARED_MESHES) + "/torus.obj -o " + obj +
                     " --quads 100 --quiet --report " + json,
                 tmp("torus100.err"));
  ASSERT_EQ(r.code, 0) << r.err;
  wavequad::v1::Report rep;
  ASSERT_TRUE(read_report(json, &rep));
  const auto& d = rep.distances();
  ASSERT_GT(d.hausdorff_relative(), 0.01);
  EXPECT_TRUE(has(r.err, "wavequad: warning: the quads in '" + obj + "' are up to ")) << r.err;
  EXPECT_TRUE(has(r.err, "of the bounding-box diagonal from the input (more than 1 %)")) << r.err;
  const bool input_side = d.input_to_quads_max() >= d.quads_to_input_max();
  const auto& at = input_side ? d.input_to_quads_max_at() : d.quads_to_input_max_at();
  std::ostringstream where;
  where << "at (" << at.x() << ", " << at.y() << ", " << at.z() << ") on the " << (input_side ? "input" : "quads");
  EXPECT_TRUE(has(r.err, where.str())) << r.err << "\nexpected: " << where.str();
}

// A failed remesh writes no mesh, but --dump still writes what the stages
// made, which is what shows why the charts failed (block.off at 2000 quads
// leaves charts that are not 4-sided disks; no repair round here).
TEST(CliRemeshReport, FailedRemeshStillDumpsItsStages) {
  const std::string obj = tmp("block.obj"), dir = tmp("block_dump");
  std::filesystem::remove_all(dir);
  std::filesystem::remove(obj);
  CliRun r = run("remesh " + std::string(WAVEQUAD_SHARED_MESHES) + "/block.off -o " + obj +
                     " --quads 2000 --chart-repair-rounds 0 --quiet --dump " + dir,
                 tmp("block.err"));
  ASSERT_EQ(r.code, 70) << r.err;
  EXPECT_TRUE(has(r.err, "give no valid quad chart")) << r.err;
  EXPECT_TRUE(has(r.err, "wrote what the stages made before the failure to " + dir)) << r.err;
  EXPECT_FALSE(std::filesystem::exists(obj));
  for (const char* f : {"fields.ply", "cross.ply", "features.ply", "wave_cc.ply", "msc_critical_points.ply",
                        "quasi_dual_edges.obj", "charts.ply"}) {
    const std::string path = dir + "/" + f;
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    EXPECT_GT(std::filesystem::file_size(path), 100u) << path;
  }
  // The charts dump marks the failed regions with chart id -1.
  EXPECT_TRUE(has(slurp(dir + "/charts.ply"), "-1: invalid region"));
}

TEST(CliRemeshReport, HelpAndUnwritablePaths) {
  CliRun h = run("remesh --help");
  EXPECT_EQ(h.code, 0);
  for (const char* w : {"--report VALUE", "--picture VALUE", "--html VALUE"}) EXPECT_TRUE(has(h.out, w)) << w;
  const std::string in = kData + "/square.off", obj = tmp("square2.obj");
  // Refused before the remesh runs: nothing is written, not even the mesh.
  std::filesystem::remove(obj);
  for (const char* flag : {"--report", "--picture", "--html"})
    EXPECT_EQ(run("remesh " + in + " -o " + obj + kSquare + " " + flag + " /nonexistent-dir/f").code, 73) << flag;
  EXPECT_FALSE(std::filesystem::exists(obj));
}

TEST(CliRemeshReport, ChartRepairLimitsAreFlagsAndReported) {
  const std::string in = kData + "/square.off", obj = tmp("square3.obj"), json = tmp("square3.json");
  EXPECT_TRUE(has(run("remesh --help").out, "--chart-repair-growth VALUE"));
  for (const char* bad : {" --chart-repair-growth 0.5", " --chart-repair-growth x", " --chart-repair-rounds 21"})
    EXPECT_EQ(run("remesh " + in + " -o " + obj + kSquare + bad).code, 64) << bad;
  CliRun r = run("remesh " + in + " -o " + obj + kSquare + " --chart-repair-growth 2.5 --report " + json);
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream f(json);
  const std::string report((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(has(report, "\"chartRepairGrowth\": 2.5")) << report.substr(0, 2000);
}

}  // namespace
