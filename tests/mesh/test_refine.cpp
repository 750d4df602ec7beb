// Refinement to per-edge bounds ends and keeps the triangles' shape
// (refine_to_lengths, ALGORITHM.md §1.4): the split-only, longest-edge
// bisection bounds the angles below by half the smallest input angle.
#include <gtest/gtest.h>

#include <cmath>

#include "core/common/context.h"
#include "core/mesh/refine.h"

namespace wq {
namespace {

double min_angle(const TriMesh& m) {
  double worst = M_PI;
  for (auto f : m.faces())
    for (auto h : m.fh_range(f)) {
      auto a = m.point(m.from_vertex_handle(h)), b = m.point(m.to_vertex_handle(h));
      auto c = m.point(m.to_vertex_handle(m.next_halfedge_handle(h)));
      auto u = b - a, w = c - a;
      worst = std::min(worst, std::atan2(OpenMesh::cross(u, w).norm(), OpenMesh::dot(u, w)));
    }
  return worst;
}

double area(const TriMesh& m) {
  double sum = 0;
  for (auto f : m.faces()) {
    auto h = m.halfedge_handle(f);
    auto p = m.point(m.from_vertex_handle(h)), q = m.point(m.to_vertex_handle(h));
    auto r = m.point(m.to_vertex_handle(m.next_halfedge_handle(h)));
    sum += 0.5 * OpenMesh::cross(q - p, r - p).norm();
  }
  return sum;
}

// One triangle of fandisk (unit frame) with the bounds its first size field
// gave: the edge C-A, with the smallest bound, is relatively the longest,
// but B-C is longer. Splitting the relatively longest edge of each face let
// the midpoints creep to the thirds of B-C, every new cross edge as long as
// the last (2/3 |BC|, above its bound), until the vertex limit.
TEST(Refine, ABoundSmallerOnAShorterEdgeEndsWithBoundedAngles) {
  TriMesh m;
  auto a = m.add_vertex({0.17027705134493859, 0.18439152141108012, 0.097361349464445163});
  auto b = m.add_vertex({0.17633961609021157, 0.1749240984495424, 0.1018432091110914});
  auto c = m.add_vertex({0.16357238260130336, 0.17271809698277643, 0.095881752766378545});
  m.add_face(a, b, c);
  Surface s;
  s.mesh = m;
  s.input_face_of = {0};
  s.input_vertex_of = {0, 1, 2};
  std::vector<double> max_len(3);
  auto bound = [&](TriMesh::VertexHandle u, TriMesh::VertexHandle v, double l) {
    max_len[s.mesh.edge_handle(s.mesh.find_halfedge(u, v)).idx()] = l;
  };
  bound(a, b, 0.00808061);
  bound(b, c, 0.00897472);
  bound(c, a, 0.00520392);
  std::vector<uint8_t> flag(3, 1);  // the boundary is a feature
  const double angle_before = min_angle(s.mesh), area_before = area(s.mesh);
  RefineOptions opt;
  opt.max_vertices = 10'000;  // the creep blew through any limit
  StageContext ctx;
  RefineResult r = refine_to_lengths(s, max_len, flag, {}, opt, ctx);
  EXPECT_GT(r.split_edges, 0);
  EXPECT_LT(s.mesh.n_vertices(), 100u);
  for (auto e : s.mesh.edges()) EXPECT_LE(s.mesh.calc_edge_length(e), max_len[e.idx()]) << e.idx();
  EXPECT_GE(min_angle(s.mesh), 0.5 * angle_before - 1e-12);
  EXPECT_NEAR(area(s.mesh), area_before, 1e-15);
  for (auto e : s.mesh.edges()) EXPECT_EQ(flag[e.idx()] != 0, s.mesh.is_boundary(e)) << e.idx();
}

}  // namespace
}  // namespace wq
