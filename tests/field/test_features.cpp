// Feature lines and corners (ALGORITHM.md §2) on shapes with known answers.
#include <gtest/gtest.h>

#include <cmath>

#include "core/field/features.h"
#include "core/field/tangent_space.h"
#include "core/mesh/primitives.h"

namespace wq {
namespace {

FeatureSet features_of(const Surface& s, FieldOptions opt = {}, FeatureInputs in = {}) {
  return detect_features(s.mesh, build_tangent_spaces(s.mesh), in, opt);
}

TEST(Features, CubeHasTwelveFeatureLinesAndEightCornersOfValenceThree) {
  for (int n : {1, 4}) {
    Surface s = make_surface(make_cube(n));
    FeatureSet fs = features_of(s);
    EXPECT_EQ(fs.feature_edge_count(), 12u * n) << "n = " << n;
    EXPECT_EQ(fs.corner_count(), 8u);
    EXPECT_EQ(fs.polylines.size(), 12u);
    for (const auto& pl : fs.polylines) {
      EXPECT_FALSE(pl.closed);
      EXPECT_EQ(pl.vertices.size(), static_cast<size_t>(n + 1));
      EXPECT_TRUE(fs.vertex_is_corner[pl.vertices.front()]);
      EXPECT_TRUE(fs.vertex_is_corner[pl.vertices.back()]);
    }
    for (auto v : s.mesh.vertices()) {
      if (!fs.vertex_is_corner[v.idx()]) continue;
      int df = 0;
      for (auto e : s.mesh.ve_range(v)) df += fs.edge_is_feature[e.idx()];
      EXPECT_EQ(df, 3);
    }
  }
}

TEST(Features, CappedCylinderHasTwoClosedLoopsAndNoCorners) {
  Surface s = make_surface(make_cylinder(1.0, 2.0, 32, 6, 3));
  FeatureSet fs = features_of(s);
  EXPECT_EQ(fs.feature_edge_count(), 64u);
  EXPECT_EQ(fs.corner_count(), 0u);
  ASSERT_EQ(fs.polylines.size(), 2u);
  for (const auto& pl : fs.polylines) {
    EXPECT_TRUE(pl.closed);
    EXPECT_EQ(pl.vertices.size(), 32u);
  }
}

TEST(Features, OpenSquareHasItsBoundaryAndFourCorners) {
  Surface s = surface_as_is(make_grid(5, 5));
  FeatureSet fs = features_of(s);
  EXPECT_EQ(fs.feature_edge_count(), 20u);
  EXPECT_EQ(fs.corner_count(), 4u);
  EXPECT_TRUE(fs.vertex_is_corner[0]);
  EXPECT_EQ(fs.polylines.size(), 4u);
}

TEST(Features, AZigZagBoundaryTurnsAtItsCornersOnlyOverAWindowOfTheChartSize) {
  // The unit square in cells of 1/40 with its bottom side zig-zagging by
  // +-0.015: its edges turn by about 100 degrees at every vertex. At charts
  // of 0.3 the window is 0.075, three edges, over which the side runs
  // straight; the vertices beside the square's corners turn by about 60
  // degrees over it, the corners themselves by more: only the square's 4
  // corners are corners. Without the window, every bottom vertex is one too.
  TriMesh grid = make_grid(40, 40);
  for (auto v : grid.vertices()) {
    auto p = grid.point(v);
    if (p[1] == 0.0 && p[0] > 0.0 && p[0] < 1.0) p[1] = (std::lround(p[0] * 40) % 2 ? 0.015 : -0.015);
    grid.set_point(v, p);
  }
  Surface s = surface_as_is(grid);
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.3;
  const FeatureSet windowed = features_of(s, opt);
  EXPECT_EQ(windowed.corner_count(), 4u);
  for (auto v : s.mesh.vertices()) {
    if (!windowed.vertex_is_corner[v.idx()]) continue;
    const auto p = s.mesh.point(v);
    EXPECT_TRUE((p[0] == 0 || p[0] == 1) && (p[1] == 0 || p[1] == 1)) << p[0] << " " << p[1];
  }
  opt.corner_turn_window_fraction = 0;
  EXPECT_EQ(features_of(s, opt).corner_count(), 4u + 39u);
}

TEST(Features, AngleThresholdAndUserEdgesAndCorners) {
  // The cylinder's side edges turn by 360/8 = 45 degrees.
  Surface s = make_surface(make_cylinder(1.0, 2.0, 8, 2, 1));
  FieldOptions low, high;
  low.feature_angle_deg = 40;
  high.feature_angle_deg = 50;
  EXPECT_EQ(features_of(s, low).feature_edge_count(), 16u + 16u);
  EXPECT_EQ(features_of(s, high).feature_edge_count(), 16u);

  // A user edge inside a flat face, and a user corner on a plain vertex.
  Surface g = surface_as_is(make_grid(4, 4));
  FeatureInputs in;
  auto h = g.mesh.find_halfedge(TriMesh::VertexHandle(6), TriMesh::VertexHandle(7));
  ASSERT_TRUE(h.is_valid());
  in.forced_edges.push_back(g.mesh.edge_handle(h).idx());
  in.forced_corners.push_back(12);
  FeatureSet fs = features_of(g, {}, in);
  EXPECT_TRUE(fs.edge_is_feature[g.mesh.edge_handle(h).idx()]);
  EXPECT_TRUE(fs.vertex_is_corner[12]);
  EXPECT_EQ(fs.feature_edge_count(), 17u);  // 16 boundary + 1, kept though short
  // Excluding an interior crease of the cube leaves 11 lines.
  Surface c = make_surface(make_cube(1));
  FeatureSet all = features_of(c);
  FeatureInputs ex;
  for (auto e : c.mesh.edges())
    if (all.edge_is_feature[e.idx()]) {
      ex.excluded_edges.push_back(e.idx());
      break;
    }
  EXPECT_EQ(features_of(c, {}, ex).feature_edge_count(), 11u);
}

TEST(Features, ShortAutomaticNetworksAreDroppedButBoundariesStay) {
  // A tiny cube: its creases are shorter than half a chart.
  Surface s = surface_as_is(make_cube(2, 0.01));
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.5;
  EXPECT_EQ(features_of(s, opt).feature_edge_count(), 0u);
  Surface g = surface_as_is(make_grid(2, 2, 0.01, 0.01));
  EXPECT_EQ(features_of(g, opt).feature_edge_count(), 8u);
}

TEST(Features, ANetworkInsideABoxSmallerThanOneChartIsDropped) {
  // A cube's creases form one network; its box's diagonal is side x sqrt(3):
  // 0.52 for a side of 0.3 stays against a chart of 0.5, 0.485 for 0.28 goes.
  // Their lengths (3.6 and 3.4) would both have kept it.
  FieldOptions opt;
  opt.target_mu = 0.5;
  opt.target_eta = 0.8;  // the smaller chart size is the bound
  EXPECT_EQ(features_of(surface_as_is(make_cube(2, 0.3)), opt).feature_edge_count(), 24u);
  EXPECT_EQ(features_of(surface_as_is(make_cube(2, 0.28)), opt).feature_edge_count(), 0u);
}

TEST(Features, TheRimsOfAThinCylinderGoWhenTheyFitInAChart) {
  // A cylinder of radius 0.1: each cap's rim is a loop 0.63 long whose box
  // has a diagonal of 0.28. A chart of 0.5 drops both; a chart of 0.25
  // keeps both.
  const Surface s = surface_as_is(make_cylinder(0.1, 2.0, 32, 20, 2));
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.5;
  EXPECT_EQ(features_of(s, opt).feature_edge_count(), 0u);
  opt.target_mu = opt.target_eta = 0.25;
  const FeatureSet kept = features_of(s, opt);
  EXPECT_EQ(kept.feature_edge_count(), 64u);
  EXPECT_EQ(kept.polylines.size(), 2u);
}

// A flat 20 x 20 grid of side 1 whose line y = 0.5 is a user feature, with
// a spur raised from it along x = 0.5, from y = 0.5 to 0.5 + spur_len: a
// crease of about 77 degrees that ends inside the surface.
struct GridWithSpur {
  Surface surface;
  FeatureInputs inputs;
};
GridWithSpur grid_with_spur(double spur_len) {
  TriMesh m = make_grid(20, 20);
  const double eps = 1e-9;
  for (auto v : m.vertices()) {
    auto p = m.point(v);
    if (std::abs(p[0] - 0.5) < eps && p[1] > 0.5 - eps && p[1] < 0.5 + spur_len + eps)
      m.set_point(v, p + TriMesh::Point(0, 0, 0.04));
  }
  GridWithSpur g{surface_as_is(std::move(m)), {}};
  for (auto e : g.surface.mesh.edges()) {
    const auto a = g.surface.mesh.point(g.surface.mesh.from_vertex_handle(g.surface.mesh.halfedge_handle(e, 0)));
    const auto b = g.surface.mesh.point(g.surface.mesh.to_vertex_handle(g.surface.mesh.halfedge_handle(e, 0)));
    if (std::abs(a[1] - 0.5) < eps && std::abs(b[1] - 0.5) < eps) g.inputs.forced_edges.push_back(e.idx());
  }
  return g;
}

TEST(Features, SpursShorterThanHalfAChartAreDroppedLongerOnesStay) {
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.4;  // spurs shorter than 0.2 go
  FieldOptions keep_all = opt;
  keep_all.min_dangling_chain_fraction = 0.0;
  for (double spur_len : {0.1, 0.15}) {
    const GridWithSpur g = grid_with_spur(spur_len);
    const FeatureSet all = features_of(g.surface, keep_all, g.inputs);
    const FeatureSet pruned = features_of(g.surface, opt, g.inputs);
    int spur_edges = 0;
    for (auto e : g.surface.mesh.edges()) {
      const auto p = g.surface.mesh.calc_edge_midpoint(e);
      // The user's line, the other side and the boundary are not the spur.
      if (p[1] < 0.5 + 1e-9 || g.surface.mesh.is_boundary(e)) continue;
      spur_edges += all.edge_is_feature[e.idx()];
      EXPECT_FALSE(pruned.edge_is_feature[e.idx()]) << "spur " << spur_len << ": edge at y = " << p[1];
    }
    EXPECT_GE(spur_edges, 2) << "spur " << spur_len << " was not found as a feature";
    EXPECT_EQ(pruned.feature_edge_count(), 80u + g.inputs.forced_edges.size());  // + the boundary
  }
  // A spur longer than half a chart stays, all of it.
  const GridWithSpur g = grid_with_spur(0.25);
  const FeatureSet pruned = features_of(g.surface, opt, g.inputs);
  int spur_edges = 0;
  for (auto e : g.surface.mesh.edges()) {
    const auto p = g.surface.mesh.calc_edge_midpoint(e);
    if (std::abs(p[0] - 0.5) > 1e-9 || p[1] < 0.5 || p[1] > 0.75) continue;
    EXPECT_TRUE(pruned.edge_is_feature[e.idx()]) << "spur edge at y = " << p[1];
    ++spur_edges;
  }
  EXPECT_EQ(spur_edges, 5);
}

}  // namespace
}  // namespace wq
