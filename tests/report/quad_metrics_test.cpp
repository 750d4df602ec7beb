// Quad-mesh metrics against shapes whose answers are known exactly.
#include <gtest/gtest.h>

#include <cmath>

#include "core/report/quad_metrics.h"
#include "report_test_meshes.h"

namespace wq {
namespace {

TEST(QuadMetrics, RegularGridHasNoSingularitiesAndRightAngles) {
  const QuadMesh grid = make_quad_grid(6, 4, 2.0, 1.0);
  EXPECT_TRUE(find_singularities(grid).empty());
  const auto r = measure_quads(grid);
  EXPECT_EQ(r.quads(), 24u);
  EXPECT_EQ(r.vertices(), 35u);
  EXPECT_EQ(r.non_quad_faces(), 0u);
  EXPECT_EQ(r.euler_characteristic(), 1);
  EXPECT_EQ(r.boundary_edges(), 20u);
  EXPECT_NEAR(r.corner_angle().min(), 90.0, 1e-9);
  EXPECT_NEAR(r.corner_angle().max(), 90.0, 1e-9);
  EXPECT_NEAR(r.mean_abs_deviation_from_90(), 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(r.share_within_10_of_90(), 1.0);
  // All 96 corners in the bin [90, 95).
  ASSERT_EQ(r.corner_angle_hist().counts_size(), 36);
  EXPECT_EQ(r.corner_angle_hist().counts(18), 96u);
  EXPECT_NEAR(r.scaled_jacobian().min(), 1.0, 1e-12);
  EXPECT_EQ(r.inverted_quads(), 0u);
  EXPECT_NEAR(r.edge_length().min(), 0.25, 1e-12);
  EXPECT_NEAR(r.edge_length().max(), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.edge_length_ratio(), 4.0 / 3.0, 1e-12);
}

TEST(QuadMetrics, CubeHasEightValenceThreeCorners) {
  const QuadMesh cube = make_quad_cube(3);
  const auto sing = find_singularities(cube);
  ASSERT_EQ(sing.size(), 8u);
  for (const auto& s : sing) {
    EXPECT_EQ(s.valence, 3);
    EXPECT_FALSE(s.on_boundary);
    EXPECT_NEAR(s.position.cwiseAbs().minCoeff(), 0.5, 1e-12);  // a corner of the unit cube
  }
  const auto r = measure_quads(cube);
  EXPECT_EQ(r.quads(), 54u);
  EXPECT_EQ(r.euler_characteristic(), 2);
  EXPECT_EQ(r.boundary_edges(), 0u);
}

TEST(QuadMetrics, SkewedQuadHasItsKnownAnglesAndJacobian) {
  // A parallelogram with 60 and 120 degree corners: scaled Jacobian sin 60.
  const double c = std::cos(M_PI / 3), s = std::sin(M_PI / 3);
  const std::vector<Eigen::Vector3d> p = {{0, 0, 0}, {2, 0, 0}, {2 + c, s, 0}, {c, s, 0}};
  const auto a = corner_angles_deg(p);
  EXPECT_NEAR(a[0], 60.0, 1e-12);
  EXPECT_NEAR(a[1], 120.0, 1e-12);
  EXPECT_NEAR(a[2], 60.0, 1e-12);
  EXPECT_NEAR(a[3], 120.0, 1e-12);
  EXPECT_NEAR(scaled_jacobian({p[0], p[1], p[2], p[3]}), std::sqrt(3.0) / 2.0, 1e-12);

  // A kite (0,0) (2,0) (3,3) (0,2): corners 90, atan2-derived, and the
  // Jacobian is the smallest sine of its corners.
  const std::vector<Eigen::Vector3d> k = {{0, 0, 0}, {2, 0, 0}, {3, 3, 0}, {0, 2, 0}};
  const auto ka = corner_angles_deg(k);
  EXPECT_NEAR(ka[0], 90.0, 1e-12);
  const double at1 = std::atan2(3.0, 1.0) * 180 / M_PI;  // between (-2,0) and (1,3)
  EXPECT_NEAR(ka[1], 180.0 - at1, 1e-12);
  EXPECT_NEAR(ka[0] + ka[1] + ka[2] + ka[3], 360.0, 1e-9);
  double min_sin = 1;
  for (double x : ka) min_sin = std::min(min_sin, std::sin(x * M_PI / 180));
  EXPECT_NEAR(scaled_jacobian({k[0], k[1], k[2], k[3]}), min_sin, 1e-12);

  // A bow tie has no normal: degenerate, 0. A concave quad: negative at its
  // reflex corner (0.5, 1), where e1 x e2 = -1 and |e1||e2| = 5/4.
  EXPECT_EQ(scaled_jacobian({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0),
                             Eigen::Vector3d(1, 1, 0)}),
            0.0);
  EXPECT_NEAR(scaled_jacobian({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2, 1, 0), Eigen::Vector3d(0, 2, 0),
                               Eigen::Vector3d(0.5, 1, 0)}),
              -0.8, 1e-12);

  QuadMesh m;
  std::vector<QuadMesh::VertexHandle> vh;
  for (const auto& q : p) vh.push_back(m.add_vertex(to_om(q)));
  m.add_face(vh);
  const auto r = measure_quads(m);
  EXPECT_NEAR(r.corner_angle().min(), 60.0, 1e-9);
  EXPECT_NEAR(r.corner_angle().max(), 120.0, 1e-9);
  EXPECT_NEAR(r.mean_abs_deviation_from_90(), 30.0, 1e-9);
  EXPECT_DOUBLE_EQ(r.share_within_10_of_90(), 0.0);
  EXPECT_EQ(r.corner_angle_hist().counts(12), 2u);  // [60, 65)
  EXPECT_EQ(r.corner_angle_hist().counts(24), 2u);  // [120, 125)
  EXPECT_NEAR(r.scaled_jacobian().min(), std::sqrt(3.0) / 2.0, 1e-12);
  EXPECT_EQ(r.scaled_jacobian_hist().counts(18), 1u);  // [0.8, 0.9)
  // A lone quad: each corner has valence 2 and a 60 or 120 degree corner,
  // one right angle rounded, so it is regular.
  EXPECT_TRUE(find_singularities(m).empty());
}

TEST(QuadMetrics, BoundarySingularitiesFollowTheCornerAngle) {
  // An L-shaped grid: the reflex corner (270 degrees) has valence 4 and is
  // regular; a boundary vertex of valence 2 on a straight side is singular.
  QuadMesh m;
  // 2x2 grid of unit squares minus the top-right one.
  std::vector<QuadMesh::VertexHandle> v;
  for (int j = 0; j <= 2; ++j)
    for (int i = 0; i <= 2; ++i) v.push_back(m.add_vertex(QuadMesh::Point(i, j, 0)));
  auto id = [&](int i, int j) { return v[j * 3 + i]; };
  m.add_face(std::vector<QuadMesh::VertexHandle>{id(0, 0), id(1, 0), id(1, 1), id(0, 1)});
  m.add_face(std::vector<QuadMesh::VertexHandle>{id(1, 0), id(2, 0), id(2, 1), id(1, 1)});
  m.add_face(std::vector<QuadMesh::VertexHandle>{id(0, 1), id(1, 1), id(1, 2), id(0, 2)});
  m.delete_isolated_vertices();
  EXPECT_TRUE(find_singularities(m).empty());

  // Five quads around one vertex: an interior valence-5 singularity.
  QuadMesh fan;
  const int n = 5;
  auto c = fan.add_vertex(QuadMesh::Point(0, 0, 0));
  std::vector<QuadMesh::VertexHandle> ring;
  for (int k = 0; k < 2 * n; ++k) {
    const double r = k % 2 ? 1.2 : 1.0, t = 2 * M_PI * k / (2 * n);
    ring.push_back(fan.add_vertex(QuadMesh::Point(r * std::cos(t), r * std::sin(t), 0)));
  }
  for (int k = 0; k < n; ++k)
    fan.add_face(std::vector<QuadMesh::VertexHandle>{c, ring[2 * k], ring[2 * k + 1], ring[(2 * k + 2) % (2 * n)]});
  const auto sing = find_singularities(fan);
  bool centre = false;
  for (const auto& s : sing)
    if (s.vertex == c.idx()) {
      centre = true;
      EXPECT_EQ(s.valence, 5);
      EXPECT_FALSE(s.on_boundary);
    }
  EXPECT_TRUE(centre);
}

}  // namespace
}  // namespace wq
