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

TEST(Features, ANetworkShorterThanOneChartIsDropped) {
  // A cube's creases form one network of 12 edges: 12 x 0.05 = 0.6 is longer
  // than the chart (0.5) and stays; 12 x 0.04 = 0.48 is shorter and goes.
  FieldOptions opt;
  opt.target_mu = 0.5;
  opt.target_eta = 0.8;  // the smaller chart size is the bound
  EXPECT_EQ(features_of(surface_as_is(make_cube(2, 0.05)), opt).feature_edge_count(), 24u);
  EXPECT_EQ(features_of(surface_as_is(make_cube(2, 0.04)), opt).feature_edge_count(), 0u);
}

// A flat 20 x 20 grid of side 1 with two ridges raised along y = 0.5: from
// x = 0.2 on for `short_len` and from x = 0.6 on for 0.3. Each ridge is a
// crease line of about 77 degrees that ends inside the surface at both ends.
Surface grid_with_ridges(double short_len) {
  TriMesh m = make_grid(20, 20);
  for (auto v : m.vertices()) {
    auto p = m.point(v);
    const bool on_line = std::abs(p[1] - 0.5) < 1e-9;
    const bool in_short = p[0] > 0.2 - 1e-9 && p[0] < 0.2 + short_len + 1e-9;
    const bool in_long = p[0] > 0.6 - 1e-9 && p[0] < 0.9 + 1e-9;
    if (on_line && (in_short || in_long)) m.set_point(v, p + TriMesh::Point(0, 0, 0.04));
  }
  return surface_as_is(std::move(m));
}

size_t interior_feature_edges(const Surface& s, const FeatureSet& fs) {
  size_t n = 0;
  for (auto e : s.mesh.edges()) n += fs.edge_is_feature[e.idx()] && !s.mesh.is_boundary(e);
  return n;
}

TEST(Features, SpursShorterThanHalfAChartAreDroppedLongerLinesStay) {
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.4;  // spurs below 0.2 go
  FieldOptions keep_all = opt;
  keep_all.min_dangling_chain_fraction = 0.0;
  for (double short_len : {0.1, 0.15}) {
    const Surface s = grid_with_ridges(short_len);
    const FeatureSet all = features_of(s, keep_all);
    const FeatureSet pruned = features_of(s, opt);
    const size_t n_all = interior_feature_edges(s, all), n_pruned = interior_feature_edges(s, pruned);
    // Both ridges are found, and the clean-up removes only the short one.
    EXPECT_GT(n_all, n_pruned) << "short ridge " << short_len;
    EXPECT_GE(n_pruned, 6u) << "short ridge " << short_len;  // the long ridge's 6 edges
    for (auto e : s.mesh.edges()) {
      if (!pruned.edge_is_feature[e.idx()] || s.mesh.is_boundary(e)) continue;
      EXPECT_TRUE(all.edge_is_feature[e.idx()]);
      const auto p = s.mesh.calc_edge_midpoint(e);
      EXPECT_GT(p[0], 0.5) << "an edge of the short ridge stayed, at x = " << p[0];
    }
  }
  // The same ridge made longer than half a chart stays, all of it (only the
  // short creases across its ends go).
  const Surface s = grid_with_ridges(0.25);
  const FeatureSet pruned = features_of(s, opt);
  int ridge_edges = 0;
  for (auto e : s.mesh.edges()) {
    const auto p = s.mesh.calc_edge_midpoint(e);
    if (std::abs(p[1] - 0.5) > 1e-9 || p[0] < 0.2 || p[0] > 0.45) continue;
    EXPECT_TRUE(pruned.edge_is_feature[e.idx()]) << "ridge edge at x = " << p[0];
    ++ridge_edges;
  }
  EXPECT_EQ(ridge_edges, 5);
}

}  // namespace
}  // namespace wq
