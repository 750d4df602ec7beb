// ALGORITHM.md §8 tests: the exact flat-square grids, watertightness, Euler
// characteristic, no duplicate positions, orientation, cube feature edges
// on output edges, input units, and refusal of a broken result.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/common/errors.h"
#include "core/quad/extract.h"
#include "param/hand_complex.h"

namespace wq {
namespace {

using testing::HandCase;

QuadResult run(const HandCase& hc, int s, bool relax = true) {
  StageContext ctx;
  ParamOptions po;
  po.relax = relax;
  const ChartParameterization p = parameterize_charts(hc.surface, hc.fields, hc.complex, po, ctx);
  QuadOptions qo;
  qo.subdivision = s;
  return extract_quads(hc.surface, hc.fields, p, qo, ctx);
}

Eigen::Vector3d pt(const QuadMesh& m, QuadMesh::VertexHandle v) { return to_eigen(m.point(v)); }

// Mesh invariants every output must satisfy.
void expect_clean(const QuadMesh& m, long chi, size_t boundary_edges) {
  long v = static_cast<long>(m.n_vertices()), e = static_cast<long>(m.n_edges()),
       f = static_cast<long>(m.n_faces());
  EXPECT_EQ(v - e + f, chi);
  size_t boundary = 0;
  for (auto ed : m.edges()) boundary += m.is_boundary(ed) ? 1 : 0;
  EXPECT_EQ(boundary, boundary_edges);
  for (auto fh : m.faces()) EXPECT_EQ(m.valence(fh), 4u);
  for (auto vh : m.vertices()) EXPECT_TRUE(m.is_manifold(vh));
  // No two distinct vertices at one position.
  std::vector<Eigen::Vector3d> ps;
  for (auto vh : m.vertices()) ps.push_back(pt(m, vh));
  std::sort(ps.begin(), ps.end(), [](const auto& a, const auto& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  double closest = 1e300;
  for (size_t i = 1; i < ps.size(); ++i) closest = std::min(closest, (ps[i] - ps[i - 1]).norm());
  // Sorting is lexicographic, so also test all pairs on small meshes.
  if (ps.size() < 3000)
    for (size_t i = 0; i < ps.size(); ++i)
      for (size_t j = i + 1; j < ps.size(); ++j) closest = std::min(closest, (ps[i] - ps[j]).norm());
  EXPECT_GT(closest, 1e-9);
}

// Every quad of a planar +z mesh is an axis-aligned a x b rectangle, CCW.
void expect_rectangles(const QuadMesh& m, double a, double b) {
  for (auto fh : m.faces()) {
    std::vector<Eigen::Vector3d> c;
    for (auto v : m.fv_range(fh)) c.push_back(pt(m, v));
    ASSERT_EQ(c.size(), 4u);
    const Eigen::Vector3d n = (c[2] - c[0]).cross(c[3] - c[1]);
    EXPECT_GT(n.z(), 0) << "quad " << fh.idx() << " is not oriented with +z";
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d d = c[(k + 1) % 4] - c[k];
      const double len = d.norm();
      const bool along_x = std::abs(d.y()) < 1e-12 && std::abs(len - a) < 1e-12;
      const bool along_y = std::abs(d.x()) < 1e-12 && std::abs(len - b) < 1e-12;
      EXPECT_TRUE(along_x || along_y) << "quad " << fh.idx() << " edge " << d.transpose();
      EXPECT_LT(std::abs(d.z()), 1e-15);
    }
  }
}

TEST(ExtractQuads, FlatSquareGivesExactly40QuadsAtS1) {
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125);
  const QuadResult r = run(hc, 1);
  EXPECT_EQ(r.mesh.n_faces(), 40u);
  EXPECT_EQ(r.mesh.n_vertices(), 54u);
  expect_rectangles(r.mesh, 0.2, 0.125);
  expect_clean(r.mesh, 1, 2 * (5 + 8));
  EXPECT_EQ(r.quad_chart.size(), 40u);
  EXPECT_EQ(r.vertex_face.size(), r.mesh.n_vertices());
}

TEST(ExtractQuads, FlatSquareGivesExactly160QuadsAtS2) {
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125);
  for (bool relax : {false, true}) {
    const QuadResult r = run(hc, 2, relax);
    EXPECT_EQ(r.mesh.n_faces(), 160u);
    EXPECT_EQ(r.mesh.n_vertices(), 11u * 17u);
    expect_rectangles(r.mesh, 0.1, 0.0625);
    expect_clean(r.mesh, 1, 2 * 2 * (5 + 8));
  }
}

TEST(ExtractQuads, JitteredGridStaysOnTheSurfaceAndWatertight) {
  // Jittered interior vertices: the grid points are no longer exact, but
  // they lie in the plane, the mesh is clean, and each vertex's face holds it.
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125, true, 0.3);
  const QuadResult r = run(hc, 4);
  EXPECT_EQ(r.mesh.n_faces(), 40u * 16u);
  expect_clean(r.mesh, 1, 2 * 4 * (5 + 8));
  const TriMesh& tm = hc.surface.mesh;
  for (auto v : r.mesh.vertices()) {
    const Eigen::Vector3d p = pt(r.mesh, v);
    EXPECT_LT(std::abs(p.z()), 1e-15);
    // Inside (or on) the triangle vertex_face names.
    const auto f = tm.face_handle(r.vertex_face[v.idx()]);
    std::vector<Eigen::Vector3d> c;
    for (auto w : tm.fv_range(f)) c.push_back(to_eigen(tm.point(w)));
    double area = 0;
    for (int k = 0; k < 3; ++k) area += ((c[k] - p).cross(c[(k + 1) % 3] - p)).norm();
    EXPECT_NEAR(area, (c[1] - c[0]).cross(c[2] - c[0]).norm(), 1e-12);
  }
  for (auto fh : r.mesh.faces()) {
    std::vector<Eigen::Vector3d> c;
    for (auto w : r.mesh.fv_range(fh)) c.push_back(pt(r.mesh, w));
    EXPECT_GT((c[2] - c[0]).cross(c[3] - c[1]).z(), 0);
  }
}

TEST(ExtractQuads, CubeIsClosedAndItsFeatureEdgesAreOutputEdges) {
  HandCase hc = testing::make_cube_case(6);
  for (int s : {1, 3}) {
    const QuadResult r = run(hc, s);
    EXPECT_EQ(r.mesh.n_faces(), 6u * s * s);
    expect_clean(r.mesh, 2, 0);
    // Outward orientation: each quad's normal points away from the centre.
    for (auto fh : r.mesh.faces()) {
      std::vector<Eigen::Vector3d> c;
      for (auto w : r.mesh.fv_range(fh)) c.push_back(pt(r.mesh, w));
      const Eigen::Vector3d n = (c[2] - c[0]).cross(c[3] - c[1]);
      EXPECT_GT(n.dot(c[0] + c[1] + c[2] + c[3]), 0);
    }
    // Each of the 12 cube edges is covered by output edges lying on it.
    std::map<std::array<int, 3>, double> covered;  // edge key -> length
    for (auto e : r.mesh.edges()) {
      const Eigen::Vector3d a = pt(r.mesh, e.v0()), b = pt(r.mesh, e.v1());
      std::array<int, 3> key{};
      int on = 0;
      for (int k = 0; k < 3; ++k) {
        const bool fixed = std::abs(std::abs(a[k]) - 0.5) < 1e-12 &&
                           std::abs(a[k] - b[k]) < 1e-12;
        key[k] = fixed ? (a[k] > 0 ? 1 : -1) : 0;
        on += fixed ? 1 : 0;
      }
      if (on == 2) covered[key] += (a - b).norm();
    }
    EXPECT_EQ(covered.size(), 12u);
    for (const auto& [key, len] : covered) EXPECT_NEAR(len, 1.0, 1e-12);
  }
}

TEST(ExtractQuads, OutputIsInInputUnits) {
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125);
  hc.surface.to_unit.scale = 0.5;
  hc.surface.to_unit.center = Eigen::Vector3d(1, 2, 3);
  const QuadResult r = run(hc, 1);
  // input = unit / scale + center
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (auto v : r.mesh.vertices()) {
    const auto p = pt(r.mesh, v);
    xmin = std::min(xmin, p.x());
    xmax = std::max(xmax, p.x());
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
    EXPECT_NEAR(p.z(), 3.0, 1e-12);
  }
  EXPECT_NEAR(xmin, 1.0, 1e-12);
  EXPECT_NEAR(xmax, 3.0, 1e-12);
  EXPECT_NEAR(ymin, 2.0, 1e-12);
  EXPECT_NEAR(ymax, 4.0, 1e-12);
}

TEST(ExtractQuads, RefusesABrokenResult) {
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125);
  StageContext ctx;
  ChartParameterization p =
      parameterize_charts(hc.surface, hc.fields, hc.complex, ParamOptions{}, ctx);
  // One chart claiming the opposite orientation makes its quads disagree
  // with their neighbours' across every shared edge.
  p.chart_orientation[7] = -1;
  QuadOptions qo;
  qo.subdivision = 2;
  EXPECT_THROW(extract_quads(hc.surface, hc.fields, p, qo, ctx), NumericalFailure);
  qo.subdivision = 0;
  EXPECT_THROW(extract_quads(hc.surface, hc.fields, p, qo, ctx), InvalidInput);
  qo.subdivision = 100;
  qo.max_quads = 1000;
  EXPECT_THROW(extract_quads(hc.surface, hc.fields, p, qo, ctx), LimitExceeded);
}

}  // namespace
}  // namespace wq
