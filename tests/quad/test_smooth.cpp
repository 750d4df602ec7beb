// Quad smoothing on the input surface (core/quad/smooth.h): an affine grid is
// a fixed point (anisotropic sizes survive), a jittered grid straightens, a
// folded quad unfolds, points stay on the surface and on their paths, and
// fixed points stay.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "core/mesh/primitives.h"
#include "core/quad/smooth.h"

namespace wq {
namespace {

using Vec3 = Eigen::Vector3d;

// An nu x nv grid of quads over [0, 1]^2 (CCW about +z), its boundary as
// four paths, the four corners fixed.
struct GridCase {
  TriMesh mesh = make_grid(8, 8);  // the plane z = 0 over [0, 1]^2
  int nu, nv;
  std::vector<Vec3> points;
  std::vector<int> faces;
  std::vector<std::array<int, 4>> quads;
  QuadSmoothInput input;
  std::vector<int> side;  // per point: the path it is an inner point of, or -1

  GridCase(int nu_, int nv_) : nu(nu_), nv(nv_) {
    for (int j = 0; j <= nv; ++j)
      for (int i = 0; i <= nu; ++i) points.emplace_back(double(i) / nu, double(j) / nv, 0);
    // Any face of the flat square carries the +z normal, which is all the
    // smoothing reads from a point's face on a plane.
    faces.assign(points.size(), 0);
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) quads.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
    input.mesh = &mesh;
    input.points = &points;
    input.vertex_face = &faces;
    input.quads = &quads;
    input.fixed.assign(points.size(), 0);
    side.assign(points.size(), -1);
    for (int c : {id(0, 0), id(nu, 0), id(nu, nv), id(0, nv)}) input.fixed[c] = 1;
    add_path({id(0, 0), id(nu, 0)}, [&](int t) { return id(t, 0); }, nu);
    add_path({id(nu, 0), id(nu, nv)}, [&](int t) { return id(nu, t); }, nv);
    add_path({id(0, nv), id(nu, nv)}, [&](int t) { return id(t, nv); }, nu);
    add_path({id(0, 0), id(0, nv)}, [&](int t) { return id(0, t); }, nv);
  }
  int id(int i, int j) const { return j * (nu + 1) + i; }
  template <class F>
  void add_path(std::array<int, 2> ends, F point, int n) {
    SmoothPath path;
    path.polyline = {points[ends[0]], points[ends[1]]};
    path.segment_faces = {0};
    for (int t = 0; t <= n; ++t) {
      path.points.push_back(point(t));
      if (t > 0 && t < n) side[point(t)] = int(input.paths.size());
    }
    input.paths.push_back(path);
  }
};

double worst_angle_deviation(const std::vector<Vec3>& p, const std::vector<std::array<int, 4>>& quads) {
  double worst = 0;
  for (const auto& q : quads)
    for (int k = 0; k < 4; ++k) {
      const Vec3 a = p[q[(k + 1) & 3]] - p[q[k]], b = p[q[(k + 3) & 3]] - p[q[k]];
      const double angle = std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI;
      worst = std::max(worst, std::abs(angle - 90));
    }
  return worst;
}

// The worst corner of the quads on the plane z = 0: (a x b).z / (|a| |b|).
double worst_jacobian(const std::vector<Vec3>& p, const std::vector<std::array<int, 4>>& quads) {
  double worst = 1;
  for (const auto& q : quads)
    for (int k = 0; k < 4; ++k) {
      const Vec3 a = p[q[(k + 1) & 3]] - p[q[k]], b = p[q[(k + 3) & 3]] - p[q[k]];
      worst = std::min(worst, a.cross(b).z() / (a.norm() * b.norm()));
    }
  return worst;
}

TEST(QuadSmooth, AnisotropicAffineGridIsAFixedPoint) {
  GridCase g(5, 8);  // quads 0.2 x 0.125
  const std::vector<Vec3> before = g.points;
  StageContext ctx;
  smooth_quads(g.input, QuadSmoothOptions{}, ctx);
  for (size_t i = 0; i < before.size(); ++i) EXPECT_LT((g.points[i] - before[i]).norm(), 1e-12) << "point " << i;
}

TEST(QuadSmooth, JitteredGridStraightensOnThePlaneAndItsPaths) {
  GridCase g(6, 6);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.04, 0.04);
  for (size_t i = 0; i < g.points.size(); ++i) {
    if (g.input.fixed[i]) continue;
    Vec3& p = g.points[i];
    const Vec3 d(jitter(rng), jitter(rng), 0);
    // Path points move along their side only.
    if (g.side[i] >= 0) {
      const auto& line = g.input.paths[g.side[i]].polyline;
      const Vec3 along = (line[1] - line[0]).normalized();
      p += d.dot(along) * along;
    } else {
      p += d;
    }
  }
  const std::vector<Vec3> corners = {g.points[g.id(0, 0)], g.points[g.id(6, 0)], g.points[g.id(6, 6)],
                                     g.points[g.id(0, 6)]};
  const double before = worst_angle_deviation(g.points, g.quads);
  StageContext ctx;
  QuadSmoothOptions o;
  o.iterations = 50;
  const QuadSmoothStats st = smooth_quads(g.input, o, ctx);
  const double after = worst_angle_deviation(g.points, g.quads);
  EXPECT_GT(st.moves, 0);
  EXPECT_LT(after, 0.25 * before) << "before " << before << " deg, after " << after << " deg";
  for (size_t i = 0; i < g.points.size(); ++i) {
    EXPECT_NEAR(g.points[i].z(), 0.0, 1e-15) << "point " << i << " left the plane";
    if (g.side[i] >= 0) {
      const Vec3 a = g.input.paths[g.side[i]].polyline[0], b = g.input.paths[g.side[i]].polyline[1];
      EXPECT_LT((g.points[i] - a).cross((b - a).normalized()).norm(), 1e-12) << "point " << i << " left its side";
    }
  }
  EXPECT_EQ(g.points[g.id(0, 0)], corners[0]);
  EXPECT_EQ(g.points[g.id(6, 0)], corners[1]);
  EXPECT_EQ(g.points[g.id(6, 6)], corners[2]);
  EXPECT_EQ(g.points[g.id(0, 6)], corners[3]);
}

TEST(QuadSmooth, FoldedQuadUnfolds) {
  GridCase g(3, 3);
  // Push interior point (1,1) past (2,2): the quads around it fold.
  g.points[g.id(1, 1)] = Vec3(0.75, 0.75, 0);
  ASSERT_LT(worst_jacobian(g.points, g.quads), 0.0);
  StageContext ctx;
  QuadSmoothOptions o;
  o.iterations = 50;
  smooth_quads(g.input, o, ctx);
  EXPECT_GT(worst_jacobian(g.points, g.quads), 0.9);
}

// A star of four quads around one free point whose eight neighbours are
// fixed so that the mean of its four edge neighbours, (0.31, 0.01), is a
// folded position (a corner's scaled Jacobian -0.04): the mean smoothing
// alone leaves it there. The mean of the points that make each quad a
// parallelogram, (0.48, 0.22), unfolds all four (worst corner 0.38).
TEST(QuadSmooth, FoldThatTheNeighbourMeanKeepsUnfolds) {
  TriMesh mesh = make_grid(4, 4);
  for (auto v : mesh.vertices()) {  // the plane z = 0 over [-2, 2]^2
    auto p = mesh.point(v);
    mesh.set_point(v, TriMesh::Point(4 * p[0] - 2, 4 * p[1] - 2, 0));
  }
  const Vec3 e[4] = {{1.54, 0.56, 0}, {0.49, 0.3, 0}, {-1.18, -0.71, 0}, {0.39, -0.11, 0}};
  const Vec3 d[4] = {{1.04, 1.27, 0}, {-0.7, 0.36, 0}, {-1.23, -1.27, 0}, {1.45, -1.16, 0}};
  std::vector<Vec3> points = {Vec3(0.31, 0.01, 0)};
  for (int k = 0; k < 4; ++k) points.push_back(e[k]);
  for (int k = 0; k < 4; ++k) points.push_back(d[k]);
  std::vector<std::array<int, 4>> quads;
  for (int k = 0; k < 4; ++k) quads.push_back({0, 1 + k, 5 + k, 1 + (k + 1) % 4});
  ASSERT_LT(worst_jacobian(points, quads), 0);
  std::vector<int> faces(points.size(), 0);
  QuadSmoothInput in;
  in.mesh = &mesh;
  in.points = &points;
  in.vertex_face = &faces;
  in.quads = &quads;
  in.fixed.assign(points.size(), 1);
  in.fixed[0] = 0;
  StageContext ctx;
  const QuadSmoothStats stats = smooth_quads(in, QuadSmoothOptions{}, ctx);
  EXPECT_GT(stats.moves, 0);
  EXPECT_GT(worst_jacobian(points, quads), 0.3);
  EXPECT_NEAR(points[0].z(), 0, 1e-12);
}

// The untangling alone (no smoothing iterations): a point pushed past its
// diagonal neighbour folds its four quads; the pattern search around it
// unfolds them, and points of quads that were never folded stay.
TEST(QuadSmooth, UntanglingUnfoldsAndLeavesTheRestAlone) {
  GridCase g(6, 6);
  g.points[g.id(2, 2)] = Vec3(0.55, 0.55, 0);  // past (3,3) at 0.5
  ASSERT_LT(worst_jacobian(g.points, g.quads), 0.0);
  const std::vector<Vec3> before = g.points;
  StageContext ctx;
  QuadSmoothOptions o;
  o.iterations = 0;
  o.untangle_passes = 0;
  smooth_quads(g.input, o, ctx);
  EXPECT_EQ(g.points, before);  // both off: the fold stays
  o.untangle_passes = 10;
  const QuadSmoothStats stats = smooth_quads(g.input, o, ctx);
  EXPECT_GT(stats.untangle_moves, 0);
  EXPECT_GT(worst_jacobian(g.points, g.quads), 0.0);
  for (int j = 0; j <= 6; ++j)
    for (int i = 0; i <= 6; ++i)
      if (i > 4 || j > 4) EXPECT_EQ(g.points[g.id(i, j)], before[g.id(i, j)]) << i << "," << j;
}

TEST(QuadSmooth, ZeroIterationsMovesNothingAndMismatchedInputIsRefused) {
  GridCase g(4, 4);
  g.points[g.id(2, 2)] += Vec3(0.05, 0, 0);
  const std::vector<Vec3> before = g.points;
  StageContext ctx;
  QuadSmoothOptions off;
  off.iterations = 0;
  off.untangle_passes = 0;
  smooth_quads(g.input, off, ctx);
  EXPECT_EQ(g.points, before);
  g.input.fixed.pop_back();
  EXPECT_ANY_THROW(smooth_quads(g.input, QuadSmoothOptions{}, ctx));
}

}  // namespace
}  // namespace wq
