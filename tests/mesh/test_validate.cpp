// Validation and repair on small meshes whose answers are known by hand
// (ALGORITHM.md §1 tests), and the Surface that prepare_surface builds.
#include <gtest/gtest.h>

#include <cmath>

#include "core/common/errors.h"
#include "core/mesh/validate.h"

using namespace wq;

namespace {

// Outward tetrahedron on 0..3, offset by o in x.
void add_tet(PolygonSoup& s, double o, bool shared_apex = false, int64_t apex = 0) {
  const int64_t b = int64_t(s.points.size());
  if (!shared_apex) s.points.emplace_back(o, 0, 0);
  s.points.emplace_back(o + 1, 0, 0);
  s.points.emplace_back(o, 1, 0);
  s.points.emplace_back(o, 0, 1);
  const int64_t a = shared_apex ? apex : b;
  const int64_t x = shared_apex ? b : b + 1, y = x + 1, z = x + 2;
  s.polygons.push_back({a, y, x});
  s.polygons.push_back({a, x, z});
  s.polygons.push_back({a, z, y});
  s.polygons.push_back({x, y, z});
}

PolygonSoup tet() {
  PolygonSoup s;
  add_tet(s, 0);
  return s;
}

std::string refusal(const PolygonSoup& s, const RepairOptions& o = {}) {
  try {
    prepare_surface(s, o);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Validate, CleanTetrahedron) {
  MeshFindings f = validate(tet());
  EXPECT_TRUE(f.clean()) << f.summary();
  EXPECT_EQ(f.input.vertices, 4);
  EXPECT_EQ(f.input.edges, 6);
  EXPECT_EQ(f.input.euler_characteristic, 2);
  EXPECT_EQ(f.input.genus, 0);
  EXPECT_EQ(f.input.boundary_loops, 0);
  EXPECT_TRUE(f.input.manifold);
  EXPECT_DOUBLE_EQ(f.bbox_diagonal, std::sqrt(3.0));
  EXPECT_EQ(f.edge_lengths.count, 6);
  EXPECT_DOUBLE_EQ(f.edge_lengths.min, 1.0);
  EXPECT_DOUBLE_EQ(f.edge_lengths.max, std::sqrt(2.0));
  // Three edges of 1 and three of sqrt 2: the median is the mean of the two
  // middle ones, the nearest-rank 90th percentile the 6th.
  EXPECT_DOUBLE_EQ(f.edge_lengths.mean, (1 + std::sqrt(2.0)) / 2);
  EXPECT_DOUBLE_EQ(f.edge_lengths.median, (1 + std::sqrt(2.0)) / 2);
  EXPECT_NEAR(f.edge_lengths.std, (std::sqrt(2.0) - 1) / 2, 1e-15);
  EXPECT_DOUBLE_EQ(f.edge_lengths.p90, std::sqrt(2.0));
  // Angles between face normals: three at 90 deg, three at
  // 180 - acos(1/sqrt 3) = 125.3 deg.
  EXPECT_EQ(f.sharp_edges, 6);
  RepairOptions o;
  o.sharp_angle_degrees = 100;
  EXPECT_EQ(validate(tet(), o).sharp_edges, 3);
}

TEST(Validate, TwoTetrahedraSharingAVertexSplitIntoTwoSpheres) {
  PolygonSoup s = tet();  // 0 = origin, 1, 2, 3 on the axes
  s.points.insert(s.points.end(), {{-1, 0, 0}, {0, -1, 0}, {0, 0, -1}});
  s.polygons.insert(s.polygons.end(), {{0, 4, 5}, {0, 6, 4}, {0, 5, 6}, {4, 6, 5}});
  MeshFindings f = validate(s);
  EXPECT_EQ(f.non_manifold_vertices.count, 1);
  EXPECT_EQ(f.non_manifold_vertices.first[0], 0);
  EXPECT_EQ(f.input.components, 1);
  EXPECT_FALSE(f.input.genus.has_value());
  MeshFindings r;
  Surface surf = prepare_surface(s, {}, &r);
  EXPECT_EQ(r.split_vertices, 1);
  EXPECT_EQ(r.result.components, 2);
  EXPECT_EQ(r.result.euler_characteristic, 4);  // 2 per sphere
  EXPECT_EQ(r.result.genus, 0);
  EXPECT_EQ(surf.mesh.n_vertices(), 8u);
  EXPECT_EQ(surf.input_vertex_of[7], 0);  // the copy names the input vertex
}

TEST(Validate, DuplicatedTetrahedronWeldsToFourVertices) {
  PolygonSoup s = tet();
  PolygonSoup t = tet();
  for (auto& p : t.polygons)
    for (auto& i : p) i += 4;
  s.points.insert(s.points.end(), t.points.begin(), t.points.end());
  s.polygons.insert(s.polygons.end(), t.polygons.begin(), t.polygons.end());
  MeshFindings f;
  Surface surf = prepare_surface(s, {}, &f);
  EXPECT_EQ(f.duplicate_positions.count, 4);
  EXPECT_EQ(f.input.components, 2);
  EXPECT_EQ(f.welded_vertices, 4);
  EXPECT_EQ(f.dropped_duplicate_faces, 4);
  EXPECT_EQ(surf.mesh.n_vertices(), 4u);
  EXPECT_EQ(surf.mesh.n_faces(), 4u);
  for (int v = 0; v < 4; ++v) EXPECT_EQ(surf.vertex_of_input[v], surf.vertex_of_input[v + 4]);
}

TEST(Validate, WeldToleranceIsRelativeToTheBoundingBox) {
  PolygonSoup s = tet();
  for (auto& p : s.points) p *= 1e6;
  s.points.push_back(s.points[1] + Eigen::Vector3d(1e-4, 0, 0));  // 1e-10 of B: welded
  s.points.push_back(s.points[2] + Eigen::Vector3d(0, 1e-2, 0));  // 1e-8 of B: kept
  MeshFindings f = validate(s);
  EXPECT_EQ(f.near_duplicate_vertices.count, 1);
  EXPECT_EQ(f.near_duplicate_vertices.first[0], 4);
  EXPECT_EQ(f.duplicate_positions.count, 0);
  EXPECT_EQ(f.unreferenced_vertices.count, 2);
}

TEST(Validate, RepeatedIndexFaceIsRemoved) {
  PolygonSoup s = tet();
  s.polygons.push_back({0, 1, 0});
  MeshFindings f = validate(s);
  EXPECT_EQ(f.repeated_index_faces.count, 1);
  EXPECT_EQ(f.repeated_index_faces.first[0], 4);
  EXPECT_EQ(f.non_manifold_edges.count, 1);  // (0,1) used 4 times
  Surface surf = prepare_surface(s, {}, &f);
  EXPECT_EQ(surf.mesh.n_faces(), 4u);
  EXPECT_EQ(f.dropped_degenerate_faces, 1);
  EXPECT_TRUE(f.result.manifold);
}

TEST(Validate, CollinearMidpointTriangleIsDroppedAndRestStaysValid) {
  // 2x1 rectangle: corners 0..3, midpoint 4 of the bottom edge; triangle
  // (0,4,1) is collinear (zero area).
  PolygonSoup s;
  s.points = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}, {1, 0, 0}};
  s.polygons = {{0, 4, 1}, {0, 4, 3}, {4, 2, 3}, {4, 1, 2}};
  std::swap(s.polygons[1][1], s.polygons[1][2]);  // (0,3,4)? keep CCW: (0,4,3) is CW
  s.polygons[1] = {0, 4, 3};
  MeshFindings f = validate(s);
  EXPECT_EQ(f.zero_area_faces.count, 1);
  EXPECT_EQ(f.zero_area_faces.first[0], 0);
  Surface surf = prepare_surface(s, {}, &f);
  EXPECT_EQ(surf.mesh.n_faces(), 3u);
  EXPECT_EQ(f.result.boundary_loops, 1);
  EXPECT_EQ(f.result.euler_characteristic, 1);
  double area = 0;
  for (auto fh : surf.mesh.faces()) area += surf.mesh.calc_face_area(fh);
  EXPECT_NEAR(area / (surf.to_unit.scale * surf.to_unit.scale), 2.0, 1e-12);
}

TEST(Validate, SliverIsFoundSeparatelyFromZeroArea) {
  PolygonSoup s;
  s.points = {{0, 0, 0}, {1, 0, 0}, {0.5, 1e-8, 0}, {0, 1, 0}};
  s.polygons = {{0, 1, 2}, {0, 1, 3}};
  MeshFindings f = validate(s);
  EXPECT_EQ(f.zero_area_faces.count, 0);
  EXPECT_EQ(f.sliver_faces.count, 1);
}

TEST(Validate, NaNAndOutOfRangeAreRefusedWithIndices) {
  PolygonSoup s = tet();
  s.points[2][1] = NAN;
  MeshFindings f = validate(s);
  EXPECT_EQ(f.nonfinite_vertices.count, 1);
  EXPECT_NE(refusal(s).find("vertices 2"), std::string::npos) << refusal(s);
  s = tet();
  s.polygons.push_back({0, 1, 9});
  s.polygons.push_back({-3, 1, 2});
  f = validate(s);
  EXPECT_EQ(f.out_of_range_faces.count, 2);
  const std::string msg = refusal(s);
  EXPECT_NE(msg.find("faces 4, 5"), std::string::npos) << msg;
  // An unreferenced NaN vertex is merely dropped.
  s = tet();
  s.points.emplace_back(NAN, 0, 0);
  EXPECT_NO_THROW(prepare_surface(s));
}

TEST(Validate, EmptyAndFlatInputsAreRefused) {
  PolygonSoup s;
  EXPECT_FALSE(refusal(s).empty());
  s.points = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  s.polygons = {{0, 1, 2}};
  EXPECT_FALSE(refusal(s).empty());
}

TEST(Validate, NonManifoldEdgeRefusedOrDroppedByPolicy) {
  // A fin: a third triangle on edge (1,2) of the tetrahedron's bottom... use
  // a flap sticking out of edge (0,1).
  PolygonSoup s = tet();
  s.points.emplace_back(0.5, -1, 0.5);
  s.polygons.push_back({0, 1, 4});
  MeshFindings f = validate(s);
  EXPECT_EQ(f.non_manifold_edges.count, 1);
  EXPECT_EQ(f.non_manifold_edges.first[0], (std::array<int64_t, 2>{0, 1}));
  const std::string msg = refusal(s);
  EXPECT_NE(msg.find("(0,1)"), std::string::npos) << msg;
  RepairOptions o;
  o.non_manifold_edges = NonManifoldEdgePolicy::DropFaces;
  Surface surf = prepare_surface(s, o, &f);
  EXPECT_EQ(f.dropped_non_manifold_faces, 1);
  EXPECT_EQ(surf.mesh.n_faces(), 4u);
  EXPECT_EQ(f.result.genus, 0);
}

TEST(Validate, InconsistentOrientationIsRepairedByMajority) {
  PolygonSoup s = tet();
  std::swap(s.polygons[2][1], s.polygons[2][2]);
  MeshFindings f = validate(s);
  EXPECT_EQ(f.inconsistent_orientation_edges.count, 3);
  Surface surf = prepare_surface(s, {}, &f);
  EXPECT_EQ(f.reoriented_faces, 1);
  // Outward again: the signed volume is positive.
  double vol = 0;
  for (auto fh : surf.mesh.faces()) {
    std::vector<Eigen::Vector3d> p;
    for (auto v : surf.mesh.fv_range(fh)) p.push_back(to_eigen(surf.mesh.point(v)));
    vol += p[0].dot(p[1].cross(p[2])) / 6;
  }
  EXPECT_GT(vol, 0);
  RepairOptions o;
  o.reorient = false;
  EXPECT_FALSE(refusal(s, o).empty());
}

TEST(Validate, MoebiusBandIsRefusedAsNonOrientable) {
  // A strip of 5 quads (10 triangles) with a half twist.
  PolygonSoup s;
  const int n = 5;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n, c = std::cos(t), d = std::sin(t), w = 0.3;
    const double a = t / 2;
    s.points.emplace_back((1 + w * std::cos(a)) * c, (1 + w * std::cos(a)) * d, w * std::sin(a));
    s.points.emplace_back((1 - w * std::cos(a)) * c, (1 - w * std::cos(a)) * d, -w * std::sin(a));
  }
  for (int i = 0; i < n; ++i) {
    int64_t a = 2 * i, b = 2 * i + 1, c = 2 * ((i + 1) % n), d = c + 1;
    if (i == n - 1) std::swap(c, d);  // the twist
    s.polygons.push_back({a, b, d});
    s.polygons.push_back({a, d, c});
  }
  MeshFindings f = validate(s);
  EXPECT_EQ(f.non_orientable_components.count, 1);
  EXPECT_NE(refusal(s).find("non-orientable"), std::string::npos);
}

TEST(Validate, PolygonsAreTriangulatedAndMapped) {
  PolygonSoup s;
  s.points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0.5, 0}};
  s.polygons = {{0, 1, 2, 3}, {1, 4, 2}};
  MeshFindings f;
  Surface surf = prepare_surface(s, {}, &f);
  EXPECT_EQ(f.polygons_not_triangles, 1);
  EXPECT_EQ(surf.mesh.n_faces(), 3u);
  EXPECT_EQ(surf.input_face_of, (std::vector<int>{0, 0, 1}));
  EXPECT_EQ(surf.vertex_of_input, (std::vector<int>{0, 1, 2, 3, 4}));
}

TEST(Validate, UnitFrameAndMapsBack) {
  PolygonSoup s = tet();
  for (auto& p : s.points) p = p * 10 + Eigen::Vector3d(5, -3, 100);
  s.points.emplace_back(1e9, 1e9, 1e9);  // unreferenced: must not affect the frame
  std::rotate(s.points.begin(), s.points.end() - 1, s.points.end());
  for (auto& p : s.polygons)
    for (auto& i : p) ++i;
  MeshFindings f;
  Surface surf = prepare_surface(s, {}, &f);
  EXPECT_EQ(f.dropped_unreferenced_vertices, 1);
  EXPECT_EQ(surf.vertex_of_input[0], -1);
  Eigen::Vector3d lo(1e9, 1e9, 1e9), hi = -lo;
  for (auto v : surf.mesh.vertices()) {
    lo = lo.cwiseMin(to_eigen(surf.mesh.point(v)));
    hi = hi.cwiseMax(to_eigen(surf.mesh.point(v)));
  }
  EXPECT_NEAR((hi - lo).norm(), 1.0, 1e-12);
  EXPECT_NEAR((hi + lo).norm(), 0.0, 1e-12);
  for (size_t i = 1; i < s.points.size(); ++i) {
    const int m = surf.vertex_of_input[i];
    ASSERT_GE(m, 0);
    EXPECT_EQ(surf.input_vertex_of[size_t(m)], int(i));
    EXPECT_NEAR((surf.to_unit.to_input(to_eigen(surf.mesh.point(TriMesh::VertexHandle(m)))) - s.points[i]).norm(), 0,
                1e-12);
  }
}

TEST(Validate, SummaryNamesEveryFinding) {
  PolygonSoup s = tet();
  s.polygons.push_back({0, 1, 0});
  s.points.emplace_back(0, 0, 0);
  const std::string t = validate(s).summary();
  for (const char* w : {"repeated indices", "non-manifold edges", "duplicate vertex positions", "unreferenced", "chi="})
    EXPECT_NE(t.find(w), std::string::npos) << w << "\n" << t;
}

TEST(Validate, LimitsAreChecked) {
  RepairOptions o;
  o.limits.max_vertices = 3;
  EXPECT_THROW(prepare_surface(tet(), o), LimitExceeded);
}
