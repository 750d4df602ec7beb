// Closest points, Hausdorff distances and feature alignment on shapes with
// known distances.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Geometry>

#include "core/mesh/primitives.h"
#include "core/mesh/closest_point.h"
#include "core/report/distances.h"
#include "report_test_meshes.h"

namespace wq {
namespace {

TEST(ClosestPoint, TriangleRegions) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_TRUE(closest_point_on_triangle({0.2, 0.2, 3}, a, b, c).isApprox(Eigen::Vector3d(0.2, 0.2, 0)));
  EXPECT_TRUE(closest_point_on_triangle({-1, -1, 0}, a, b, c).isApprox(a));
  EXPECT_TRUE(closest_point_on_triangle({2, -1, 0}, a, b, c).isApprox(b));
  EXPECT_TRUE(closest_point_on_triangle({-1, 2, 1}, a, b, c).isApprox(c));
  EXPECT_TRUE(closest_point_on_triangle({0.5, -2, 0}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0, 0)));
  EXPECT_TRUE(closest_point_on_triangle({1, 1, 0}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0.5, 0)));
  EXPECT_TRUE(closest_point_on_segment({0.3, 5, 0}, a, b).isApprox(Eigen::Vector3d(0.3, 0, 0)));
}

TEST(ClosestPoint, TreeAgreesWithBruteForce) {
  const TriMesh sphere = make_sphere(6, 1.0);
  const auto tris = mesh_triangles(sphere);
  const TriangleTree tree(tris);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d q(u(rng), u(rng), u(rng));
    double best = 1e300;
    for (const auto& t : tris) best = std::min(best, (closest_point_on_triangle(q, t[0], t[1], t[2]) - q).norm());
    const ClosestHit hit = tree.closest(q);
    ASSERT_GE(hit.index, 0);
    EXPECT_NEAR(hit.distance, best, 1e-12);
    EXPECT_NEAR((hit.point - q).norm(), hit.distance, 1e-12);
  }
  // A search radius below the distance finds nothing.
  EXPECT_LT(tree.closest(Eigen::Vector3d(5, 0, 0), 1.0).index, 0);
}

TEST(Distances, MeshAgainstItselfIsZero) {
  const QuadMesh quads = make_quad_grid(5, 5, 1.0, 1.0);
  const TriMesh tris = make_tri_grid(5, 5, 1.0, 1.0);
  const auto r = measure_distances(quads, tris);
  EXPECT_NEAR(r.hausdorff(), 0.0, 1e-12);
  EXPECT_NEAR(r.quads_to_input_mean(), 0.0, 1e-12);
  EXPECT_NEAR(r.input_to_quads_mean(), 0.0, 1e-12);
  EXPECT_NEAR(r.bbox_diagonal(), std::sqrt(2.0), 1e-12);
  EXPECT_EQ(r.samples_on_quads(), 50u * 10u);
  EXPECT_EQ(r.samples_on_input(), 50u * 10u);
}

TEST(Distances, OffsetCopyIsTheOffset) {
  const double d = 0.125;
  const QuadMesh quads = make_quad_grid(4, 3, 2.0, 1.0, d);
  const TriMesh tris = make_tri_grid(7, 5, 2.0, 1.0);
  const auto r = measure_distances(quads, tris);
  EXPECT_NEAR(r.quads_to_input_max(), d, 1e-12);
  EXPECT_NEAR(r.input_to_quads_max(), d, 1e-12);
  EXPECT_NEAR(r.hausdorff(), d, 1e-12);
  EXPECT_NEAR(r.quads_to_input_mean(), d, 1e-12);
  EXPECT_NEAR(r.input_to_quads_rms(), d, 1e-12);
  EXPECT_NEAR(r.hausdorff_relative(), d / std::sqrt(5.0), 1e-12);

  // A sphere against the cube of quads around it: one-sided distances differ.
  const TriMesh sphere = make_sphere(8, 0.5);
  const QuadMesh cube = make_quad_cube(4);
  DistanceOptions fine;
  fine.triangle_sample_level = 8;
  const auto s = measure_distances(cube, sphere, fine);
  // Cube corners are sqrt(3)/2 from the centre, the sphere is at 1/2.
  EXPECT_NEAR(s.quads_to_input_max(), std::sqrt(3.0) / 2 - 0.5, 1e-9);
  // Every sphere point is at most ... and at least 0 from the cube: the
  // sphere touches the face centres.
  EXPECT_GT(s.input_to_quads_max(), 0.0);
  EXPECT_LT(s.input_to_quads_max(), s.quads_to_input_max());
  // The farthest cube sample is a corner (|x| = |y| = |z| = 1/2).
  const auto& at = s.quads_to_input_max_at();
  EXPECT_NEAR(std::abs(at.x()), 0.5, 1e-12);
  EXPECT_NEAR(std::abs(at.y()), 0.5, 1e-12);
  EXPECT_NEAR(std::abs(at.z()), 0.5, 1e-12);
  // The farthest sphere sample lies on the sphere, that far from the cube.
  const Eigen::Vector3d p(s.input_to_quads_max_at().x(), s.input_to_quads_max_at().y(), s.input_to_quads_max_at().z());
  EXPECT_LT(p.norm(), 0.5 + 1e-9);
  EXPECT_GT(p.norm(), 0.45);
  const TriangleTree cube_tree(quad_triangles(cube));
  EXPECT_NEAR(cube_tree.closest(p).distance, s.input_to_quads_max(), 1e-12);
}

TEST(FeatureAlignment, EdgesOnTheGridLinesAndOffThem) {
  const QuadMesh quads = make_quad_grid(4, 4, 1.0, 1.0);
  // The line x = 0.5 is a grid line; y = 0.1 lies 0.1 from y = 0 and 0.15 from y = 0.25.
  std::vector<SegmentTree::Primitive> on = {{Eigen::Vector3d(0.5, 0, 0), Eigen::Vector3d(0.5, 1, 0)}};
  const auto a = measure_feature_alignment(quads, on, std::sqrt(2.0));
  EXPECT_NEAR(a.max_distance(), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(a.covered_share(), 1.0);
  EXPECT_NEAR(a.feature_length(), 1.0, 1e-15);

  // y = 0.1 from x = 0.1 to 0.2: nearest grid lines are y = 0 (0.1 away) and
  // x = 0 (0.1 .. 0.2 away) and x = 0.25 (0.05 .. 0.15): distances vary.
  std::vector<SegmentTree::Primitive> off = {{Eigen::Vector3d(0.1, 0.1, 0), Eigen::Vector3d(0.2, 0.1, 0)}};
  DistanceOptions o;
  o.feature_edge_samples = 3;  // x = 0.1, 0.15, 0.2
  const auto b = measure_feature_alignment(quads, off, 1.0, o);
  EXPECT_NEAR(b.max_distance(), 0.1, 1e-12);                       // at x = 0.1 and 0.15
  EXPECT_NEAR(b.mean_distance(), (0.1 + 0.1 + 0.05) / 3.0, 1e-12);  // x = 0.2 is 0.05 from x = 0.25
  EXPECT_DOUBLE_EQ(b.covered_share(), 0.0);
}

}  // namespace
}  // namespace wq
