// The procedural meshes other stages' analytic tests rely on: topology,
// orientation (outward normals, via the signed volume) and extent.
#include <gtest/gtest.h>

#include <cmath>

#include "core/mesh/primitives.h"

namespace wq {
namespace {

int euler(const TriMesh& m) {
  return static_cast<int>(m.n_vertices()) - static_cast<int>(m.n_edges()) +
         static_cast<int>(m.n_faces());
}
int boundary_edges(const TriMesh& m) {
  int n = 0;
  for (auto e : m.edges()) n += m.is_boundary(e);
  return n;
}
double signed_volume(const TriMesh& m) {
  double vol = 0;
  for (auto f : m.faces()) {
    auto h = m.halfedge_handle(f);
    Eigen::Vector3d a = to_eigen(m.point(m.from_vertex_handle(h)));
    Eigen::Vector3d b = to_eigen(m.point(m.to_vertex_handle(h)));
    Eigen::Vector3d c = to_eigen(m.point(m.to_vertex_handle(m.next_halfedge_handle(h))));
    vol += a.dot(b.cross(c)) / 6.0;
  }
  return vol;
}
double signed_area_z(const TriMesh& m) {
  double area = 0;
  for (auto f : m.faces()) {
    auto h = m.halfedge_handle(f);
    Eigen::Vector3d a = to_eigen(m.point(m.from_vertex_handle(h)));
    Eigen::Vector3d b = to_eigen(m.point(m.to_vertex_handle(h)));
    Eigen::Vector3d c = to_eigen(m.point(m.to_vertex_handle(m.next_halfedge_handle(h))));
    area += 0.5 * (b - a).cross(c - a).z();
  }
  return area;
}
constexpr double kPi = 3.14159265358979323846;

TEST(Primitives, GridIsAFlatSquareDisk) {
  TriMesh m = make_grid(4, 3, 2.0, 1.5, true);
  EXPECT_EQ(m.n_vertices(), 20u);
  EXPECT_EQ(m.n_faces(), 24u);
  EXPECT_EQ(euler(m), 1);
  EXPECT_EQ(boundary_edges(m), 14);
  EXPECT_NEAR(signed_area_z(m), 3.0, 1e-12);
}

TEST(Primitives, AnnulusHasTwoBoundaryLoopsAndItsArea) {
  TriMesh m = make_annulus(1.0, 2.0, 8, 64);
  EXPECT_EQ(euler(m), 0);
  EXPECT_EQ(boundary_edges(m), 128);
  // Polygonal annulus area: (n/2) sin(2pi/n) (R^2 - r^2).
  EXPECT_NEAR(signed_area_z(m), 32 * std::sin(2 * kPi / 64) * 3.0, 1e-9);
}

TEST(Primitives, ClosedShapesHaveTheirEulerCharacteristicAndOutwardNormals) {
  TriMesh cube = make_cube(3, 2.0);
  EXPECT_EQ(euler(cube), 2);
  EXPECT_EQ(boundary_edges(cube), 0);
  EXPECT_NEAR(signed_volume(cube), 8.0, 1e-12);

  TriMesh sphere = make_sphere(8, 1.0);
  EXPECT_EQ(euler(sphere), 2);
  EXPECT_EQ(boundary_edges(sphere), 0);
  EXPECT_GT(signed_volume(sphere), 0.95 * 4.0 / 3.0 * kPi);
  EXPECT_LT(signed_volume(sphere), 4.0 / 3.0 * kPi);

  TriMesh torus = make_torus(2.0, 0.5, 32, 16);
  EXPECT_EQ(euler(torus), 0);
  EXPECT_EQ(boundary_edges(torus), 0);
  EXPECT_NEAR(signed_volume(torus), 2 * kPi * kPi * 2.0 * 0.25, 0.05 * 2 * kPi * kPi * 0.5);
  EXPECT_GT(signed_volume(torus), 0);

  TriMesh cyl = make_cylinder(1.0, 2.0, 32, 4, 3);
  EXPECT_EQ(euler(cyl), 2);
  EXPECT_EQ(boundary_edges(cyl), 0);
  EXPECT_NEAR(signed_volume(cyl), 16 * std::sin(2 * kPi / 32) * 2.0, 1e-9);
}

TEST(Primitives, MakeSurfaceNormalizesAndSurfaceAsIsKeepsCoordinates) {
  Surface s = make_surface(make_cube(2, 3.0));
  double lo = INFINITY, hi = -INFINITY;
  for (auto v : s.mesh.vertices()) {
    lo = std::min(lo, s.mesh.point(v)[0]);
    hi = std::max(hi, s.mesh.point(v)[0]);
  }
  EXPECT_NEAR(hi - lo, 1.0 / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(s.to_unit.length_to_input(1.0), 3.0 * std::sqrt(3.0), 1e-12);
  EXPECT_EQ(s.vertex_of_input.size(), s.mesh.n_vertices());
  EXPECT_EQ(s.input_face_of.size(), s.mesh.n_faces());

  Surface a = surface_as_is(make_grid(2, 2, 4.0, 4.0));
  EXPECT_DOUBLE_EQ(a.mesh.point(TriMesh::VertexHandle(8))[0], 4.0);
  EXPECT_DOUBLE_EQ(a.to_unit.scale, 1.0);
}

}  // namespace
}  // namespace wq
