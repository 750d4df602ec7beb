// The report of remesh() on fandisk at 2000 quads against a recount from the
// mesh as written to an OBJ file and read back: quad count, corner angles
// and singularities. The recount works on the polygon soup only, so it
// shares no code with core/report.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include <unistd.h>

#include <Eigen/Dense>

#include "core/mesh/io.h"
#include "core/pipeline.h"

namespace wq {
namespace {

namespace v1 = wavequad::v1;

constexpr double kPi = 3.14159265358979323846;

struct FandiskRun {
  v1::Report report;
  PolygonSoup written;  // the output, read back from its OBJ file
};

FandiskRun fandisk_run() {
  FandiskRun r;
  const PolygonSoup input = read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/fandisk.off");
  v1::Constraints c;
  c.mutable_targets()->set_quads(2000);
  StageContext ctx;
  RemeshOutput out = remesh(input, c, v1::RemeshOptions{}, ctx);
  const auto path = std::filesystem::temp_directory_path() /
                    ("wavequad_fandisk_recount_" + std::to_string(::getpid()) + ".obj");
  write_mesh(path.string(), out.mesh);
  r.written = read_mesh(path.string());
  std::filesystem::remove(path);
  r.report = std::move(out.report);
  return r;
}

void check_quad_count(const FandiskRun& r) {
  size_t quads = 0;
  for (const auto& p : r.written.polygons) quads += p.size() == 4;
  EXPECT_EQ(r.report.quads().quads(), quads);
  EXPECT_EQ(r.report.quads().non_quad_faces(), r.written.polygons.size() - quads);
  EXPECT_EQ(r.report.quads().vertices(), r.written.points.size());
  EXPECT_GT(quads, 1000u);
}

void check_corner_angles(const FandiskRun& r) {
  std::vector<double> angles;
  for (const auto& poly : r.written.polygons) {
    const size_t n = poly.size();
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d& p = r.written.points[size_t(poly[i])];
      const Eigen::Vector3d a = r.written.points[size_t(poly[(i + 1) % n])] - p;
      const Eigen::Vector3d b = r.written.points[size_t(poly[(i + n - 1) % n])] - p;
      angles.push_back(std::acos(std::clamp(a.dot(b) / (a.norm() * b.norm()), -1.0, 1.0)) * 180.0 / kPi);
    }
  }
  const v1::QuadReport& q = r.report.quads();
  ASSERT_EQ(q.corner_angle().count(), angles.size());
  double dev = 0;
  size_t within = 0, near_edge = 0;
  for (double a : angles) {
    dev += std::abs(a - 90.0);
    within += std::abs(a - 90.0) <= 10.0;
    near_edge += std::abs(std::abs(a - 90.0) - 10.0) < 1e-3;  // the file's rounding may move these
  }
  // The file holds rounded coordinates: the figures agree to that rounding.
  EXPECT_NEAR(q.mean_abs_deviation_from_90(), dev / double(angles.size()), 1e-3);
  EXPECT_LE(std::abs(q.share_within_10_of_90() * double(angles.size()) - double(within)), double(near_edge) + 0.5);
  EXPECT_NEAR(q.corner_angle().min(), *std::min_element(angles.begin(), angles.end()), 1e-2);
  EXPECT_NEAR(q.corner_angle().max(), *std::max_element(angles.begin(), angles.end()), 1e-2);
  uint64_t histogram_total = q.corner_angle_hist().below() + q.corner_angle_hist().above();
  for (auto c : q.corner_angle_hist().counts()) histogram_total += c;
  EXPECT_EQ(histogram_total, angles.size());
}

void check_singularities(const FandiskRun& r) {
  // fandisk is closed: every vertex is interior and valence 4 is regular.
  std::vector<std::set<int64_t>> neighbours(r.written.points.size());
  for (const auto& poly : r.written.polygons)
    for (size_t i = 0; i < poly.size(); ++i) {
      const int64_t a = poly[i], b = poly[(i + 1) % poly.size()];
      neighbours[size_t(a)].insert(b);
      neighbours[size_t(b)].insert(a);
    }
  std::map<int64_t, int> singular;
  int index_sum = 0;
  for (size_t v = 0; v < neighbours.size(); ++v) {
    const int valence = int(neighbours[v].size());
    index_sum += 4 - valence;
    if (valence != 4) singular[int64_t(v)] = valence;
  }
  EXPECT_EQ(index_sum, 8);  // Poincare-Hopf for a closed quad mesh: 4 chi

  const v1::SingularityReport& s = r.report.singularities();
  EXPECT_EQ(s.count(), singular.size());
  EXPECT_EQ(s.boundary(), 0u);
  ASSERT_EQ(size_t(s.singularities_size()), singular.size());
  for (const auto& x : s.singularities()) {
    ASSERT_TRUE(singular.count(int64_t(x.vertex()))) << "vertex " << x.vertex();
    EXPECT_EQ(int(x.valence()), singular.at(int64_t(x.vertex()))) << "vertex " << x.vertex();
    const Eigen::Vector3d& p = r.written.points[size_t(x.vertex())];
    EXPECT_NEAR(x.position().x(), p.x(), 1e-5);
    EXPECT_NEAR(x.position().y(), p.y(), 1e-5);
    EXPECT_NEAR(x.position().z(), p.z(), 1e-5);
  }
  std::map<int, int> by_valence;
  for (const auto& [v, valence] : singular) ++by_valence[valence];
  for (const auto& iv : s.interior_valences())
    EXPECT_EQ(by_valence[int(iv.valence())], int(iv.count())) << "valence " << iv.valence();
}

// One test, so ctest runs the remesh once.
TEST(FandiskRecount, ReportAgreesWithTheWrittenMesh) {
  const FandiskRun r = fandisk_run();
  {
    SCOPED_TRACE("quad count");
    check_quad_count(r);
  }
  {
    SCOPED_TRACE("corner angles");
    check_corner_angles(r);
  }
  {
    SCOPED_TRACE("singularities");
    check_singularities(r);
  }
}

}  // namespace
}  // namespace wq
