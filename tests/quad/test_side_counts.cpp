// ALGORITHM.md §8 per-edge counts: one count per class of edges tied by
// opposite chart sides, from the sides' lengths against the chart domains,
// fitted to a quad-count target, and the grids they give.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/common/errors.h"
#include "core/quad/extract.h"
#include "core/quad/side_counts.h"
#include "core/mesh/primitives.h"
#include "param/hand_complex.h"
#include "quad/quad_checks.h"

namespace wq {
namespace {

using testing::HandCase;
using testing::worst_scaled_jacobian;

ChartParameterization param_of(const HandCase& hc) {
  StageContext ctx;
  return parameterize_charts(hc.surface, hc.fields, hc.complex, ParamOptions{}, ctx);
}

QuadResult extract(const HandCase& hc, const ChartParameterization& p, const SideCounts& c) {
  StageContext ctx;
  QuadOptions qo;
  qo.counts = c;
  return extract_quads(hc.surface, hc.fields, p, qo, ctx);
}

// Every quad an axis-aligned a x b rectangle (either orientation).
void expect_rectangles(const QuadMesh& m, double a, double b) {
  for (auto fh : m.faces()) {
    std::vector<Eigen::Vector3d> c;
    for (auto v : m.fv_range(fh)) c.push_back(to_eigen(m.point(v)));
    ASSERT_EQ(c.size(), 4u);
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d d = c[(k + 1) % 4] - c[k];
      const bool along_x = std::abs(d.y()) < 1e-12 && std::abs(d.norm() - a) < 1e-12;
      const bool along_y = std::abs(d.x()) < 1e-12 && std::abs(d.norm() - b) < 1e-12;
      EXPECT_TRUE(along_x || along_y) << "quad " << fh.idx() << " edge " << d.transpose();
    }
  }
}

TEST(SideCounts, ChartsTwiceTheirSizeGetTwiceTheQuadsPerSide) {
  // 0.2 x 0.125 charts whose field sizes are 0.1: the chart is 2 x 1.25
  // domains, so at s = 4 it gets 8 x 5 quads of 0.025 x 0.025.
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.1, 0.1);
  const ChartParameterization p = param_of(hc);
  const SideCounts c = side_counts(hc.surface.mesh, p, 4.0);
  EXPECT_EQ(c.quads, 40 * 8 * 5);
  const QuadResult r = extract(hc, p, c);
  EXPECT_EQ(r.mesh.n_faces(), 1600u);
  expect_rectangles(r.mesh, 0.025, 0.025);
}

TEST(SideCounts, OppositeSidesOfEveryChartAgree) {
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125, true, 0.3, 5);
  const ChartParameterization p = param_of(hc);
  const SideCounts c = side_counts(hc.surface.mesh, p, 3.0);
  for (const Chart& ch : p.complex.charts) {
    EXPECT_EQ(c.edge_count[ch.sides[0]], c.edge_count[ch.sides[2]]);
    EXPECT_EQ(c.edge_count[ch.sides[1]], c.edge_count[ch.sides[3]]);
    EXPECT_GE(c.edge_count[ch.sides[0]], 1);
  }
}

TEST(SideCounts, FitLandsOnTheClosestReachableTotal) {
  // 40 charts of 0.2 x 0.125 at sizes 0.1: the totals one scale k can give
  // are 40 round(2k) round(1.25k); the fit must find the closest of them.
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.1, 0.1);
  const ChartParameterization p = param_of(hc);
  for (int64_t target : {40, 200, 1000, 5000}) {
    const SideCounts c = fit_side_counts(hc.surface.mesh, p, target);
    EXPECT_LE(std::llabs(c.quads - target), target / 5) << "target " << target;
    // No single scale gives a total closer to the target.
    for (double scale = 0.05; scale < 60; scale *= 1.01)
      EXPECT_GE(std::llabs(side_counts(hc.surface.mesh, p, scale).quads - target),
                std::llabs(c.quads - target))
          << "target " << target << " scale " << scale;
    EXPECT_EQ(extract(hc, p, c).mesh.n_faces(), static_cast<size_t>(c.quads));
  }
  // Fewer quads than charts: every count is 1.
  EXPECT_EQ(fit_side_counts(hc.surface.mesh, p, 10).quads, 40);
}

TEST(SideCounts, FitRoundsStripsOneAtATimeBetweenTheTotalsOfOneScale) {
  // 40 charts in 5 columns of 8: a column strip moves the total by 8 times
  // its rows' count, a row strip by 5 times its columns'. One scale gives 40
  // round(2k) round(1.25k) and jumps from 1800 (9 x 5 per chart) to 2160;
  // rounding strips one at a time lands within one strip's step (45).
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.1, 0.1);
  const ChartParameterization p = param_of(hc);
  int64_t best_of_one_scale = 0;
  for (double scale = 0.05; scale < 60; scale *= 1.001) {
    const int64_t q = side_counts(hc.surface.mesh, p, scale).quads;
    if (std::llabs(q - 1980) < std::llabs(best_of_one_scale - 1980)) best_of_one_scale = q;
  }
  EXPECT_EQ(std::llabs(best_of_one_scale - 1980), 180);
  const SideCounts c = fit_side_counts(hc.surface.mesh, p, 1980);
  EXPECT_LE(std::llabs(c.quads - 1980), 45 / 2 + 1);
  const QuadResult r = extract(hc, p, c);
  EXPECT_EQ(r.mesh.n_faces(), static_cast<size_t>(c.quads));
  for (const Chart& ch : p.complex.charts) {
    EXPECT_EQ(c.edge_count[ch.sides[0]], c.edge_count[ch.sides[2]]);
    EXPECT_EQ(c.edge_count[ch.sides[1]], c.edge_count[ch.sides[3]]);
  }
}

TEST(SideCounts, UniformIsThePapersSubdivision) {
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125);
  const ChartParameterization p = param_of(hc);
  const SideCounts c = uniform_side_counts(hc.surface.mesh, p, 2);
  EXPECT_EQ(c.quads, 160);
  const QuadResult r = extract(hc, p, c);
  EXPECT_EQ(r.mesh.n_faces(), 160u);
  expect_rectangles(r.mesh, 0.1, 0.0625);
}

TEST(SideCounts, ExtractRefusesCountsThatDisagreeAcrossAChart) {
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125);
  const ChartParameterization p = param_of(hc);
  SideCounts c = uniform_side_counts(hc.surface.mesh, p, 2);
  c.edge_count[p.complex.charts[0].sides[0]] = 3;
  EXPECT_THROW(extract(hc, p, c), InvalidInput);
  c = uniform_side_counts(hc.surface.mesh, p, 2);
  c.edge_count.pop_back();
  EXPECT_THROW(extract(hc, p, c), InvalidInput);
  EXPECT_THROW(side_counts(hc.surface.mesh, p, 0.0), InvalidInput);
  EXPECT_THROW(fit_side_counts(hc.surface.mesh, p, 0), InvalidInput);
}

// Whether p is inside (or on) the convex CCW polygon `corners`.
bool inside_polygon(const std::array<Eigen::Vector3d, 4>& corners, const Eigen::Vector3d& p) {
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d e = corners[(k + 1) % 4] - corners[k], d = p - corners[k];
    if (e.x() * d.y() - e.y() * d.x() < 0) return false;
  }
  return true;
}

// The faces of the unit square's grid (diagonals along y = x) inside the
// given convex charts (corners CCW), each chart one of them. Sides between
// consecutive corners follow the grid's straight mesh paths.
HandCase polygon_case(int n, const std::vector<std::array<Eigen::Vector3d, 4>>& charts) {
  HandCase hc;
  const TriMesh grid = make_grid(n, n, 1.0, 1.0, false);
  std::vector<Eigen::Vector3d> pts;
  std::vector<std::array<int, 3>> tris;
  std::map<int, int> index;
  for (auto f : grid.faces()) {
    std::array<int, 3> t{};
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    int k = 0;
    for (auto v : grid.fv_range(f)) centre += to_eigen(grid.point(v)) / 3.0, t[k++] = v.idx();
    if (std::none_of(charts.begin(), charts.end(), [&](const auto& c) { return inside_polygon(c, centre); }))
      continue;
    for (int& v : t) {
      auto [it, added] = index.emplace(v, static_cast<int>(pts.size()));
      if (added) pts.push_back(to_eigen(grid.point(grid.vertex_handle(v))));
      v = it->second;
    }
    tris.push_back(t);
  }
  hc.surface = surface_as_is(mesh_from_triangles(pts, tris));
  const TriMesh& m = hc.surface.mesh;
  QuasiDualComplex& qd = hc.complex;
  std::map<int, int> node_of_vertex;
  auto node = [&](const Eigen::Vector3d& p) {
    const int v = testing::find_vertex(m, p);
    auto [it, added] = node_of_vertex.emplace(v, static_cast<int>(qd.nodes.size()));
    if (added) {
      QuasiDualNode nd;
      nd.vertex = v;
      nd.is_maximum = qd.nodes.size() % 2 == 0;
      qd.nodes.push_back(nd);
    }
    return it->second;
  };
  std::map<std::pair<int, int>, int> edge_of;
  qd.face_chart.assign(m.n_faces(), -1);
  for (const auto& corners : charts) {
    Chart ch;
    for (int k = 0; k < 4; ++k) ch.corners[k] = node(corners[k]);
    for (int k = 0; k < 4; ++k) {
      const int a = ch.corners[k], b = ch.corners[(k + 1) % 4];
      auto it = edge_of.find({std::min(a, b), std::max(a, b)});
      if (it == edge_of.end()) {
        QuasiDualEdge e;
        e.from = a;
        e.to = b;
        e.vertices = testing::segment_path(m, corners[k], corners[(k + 1) % 4]);
        it = edge_of.emplace(std::make_pair(std::min(a, b), std::max(a, b)), static_cast<int>(qd.edges.size())).first;
        qd.edges.push_back(e);
      }
      ch.sides[k] = it->second;
      ch.reversed[k] = qd.edges[it->second].from != a;
    }
    qd.charts.push_back(ch);
  }
  for (auto f : m.faces()) {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (auto v : m.fv_range(f)) centre += to_eigen(m.point(v)) / 3.0;
    for (size_t c = 0; c < charts.size(); ++c) {
      if (!inside_polygon(charts[c], centre)) continue;
      qd.charts[c].faces.push_back(f.idx());
      qd.face_chart[f.idx()] = static_cast<int>(c);
      break;
    }
  }
  for (auto e : m.edges())
    if (m.is_boundary(e))
      for (auto& qe : qd.edges)
        if (std::count(qe.vertices.begin(), qe.vertices.end(), e.v0().idx()) &&
            std::count(qe.vertices.begin(), qe.vertices.end(), e.v1().idx()))
          qe.on_feature = true;
  testing::set_frames(
      m, hc.fields, [](const Eigen::Vector3d&, const Eigen::Vector3d&) { return Eigen::Vector3d(1, 0, 0); }, 0.25,
      0.25);
  return hc;
}

// Valence of the output vertex nearest p (an inner node moves in the smoothing).
int valence_at(const QuadMesh& m, const Eigen::Vector3d& p) {
  double best = 1e300;
  int valence = -1;
  for (auto v : m.vertices())
    if ((to_eigen(m.point(v)) - p).norm() < best)
      best = (to_eigen(m.point(v)) - p).norm(), valence = static_cast<int>(m.valence(v));
  return valence;
}

TEST(SideCounts, AChartWithAFlatCornerIsCutIntoThreeBlocksAroundACentre) {
  // The triangle (0,0), (1,0), (1,1) as one chart whose fourth corner is the
  // midpoint of its hypotenuse: gridded as a rectangle, the quad there has a
  // straight corner. Cut, the sides opposite the flat corner get P + Q and
  // R + Q quads, the blocks meet at a centre of valence 3, and no corner folds.
  const Eigen::Vector3d x(0, 0, 0), a(1, 0, 0), b(1, 1, 0), v(0.5, 0.5, 0);
  HandCase hc = polygon_case(16, {{x, a, b, v}});
  const ChartParameterization p = param_of(hc);
  EXPECT_EQ(flat_corners(hc.surface.mesh, p, 165), std::vector<int>{3});
  for (int s : {2, 3, 4}) {
    const SideCounts c = uniform_side_counts(hc.surface.mesh, p, s);
    ASSERT_EQ(c.flat_corner, std::vector<int>{3});
    const Chart& ch = p.complex.charts[0];
    const int P = c.edge_count[ch.sides[2]], R = c.edge_count[ch.sides[3]], Q = c.corner_rows[0];
    EXPECT_GE(Q, 1);
    EXPECT_EQ(c.edge_count[ch.sides[0]], P + Q);  // x-a, across from b-v
    EXPECT_EQ(c.edge_count[ch.sides[1]], R + Q);  // a-b, across from v-x
    EXPECT_EQ(c.quads, P * Q + R * Q + P * R);
    const QuadResult r = extract(hc, p, c);
    EXPECT_EQ(r.mesh.n_faces(), static_cast<size_t>(c.quads)) << "s " << s;
    EXPECT_EQ(r.mesh.n_vertices() - r.mesh.n_edges() + r.mesh.n_faces(), 1u);
    EXPECT_GT(worst_scaled_jacobian(r.mesh), 0.3) << "s " << s;
    EXPECT_EQ(valence_at(r.mesh, v), 3) << "s " << s;  // two boundary edges and the cut to the centre
    int valence3_inside = 0;
    for (auto vh : r.mesh.vertices()) valence3_inside += !r.mesh.is_boundary(vh) && r.mesh.valence(vh) == 3;
    EXPECT_EQ(valence3_inside, 1) << "s " << s;
  }
  // Gridded as a rectangle instead, the corner at v is straight.
  SideCountOptions grid_only;
  grid_only.flat_corner_degrees = 400;
  const SideCounts g = uniform_side_counts(hc.surface.mesh, p, 2, grid_only);
  EXPECT_EQ(g.flat_corner, std::vector<int>{-1});
  EXPECT_LT(worst_scaled_jacobian(extract(hc, p, g).mesh), 0.05);
}

TEST(SideCounts, TwoTrianglesSharingTheirFlatCornerMakeItRegular) {
  // The unit square cut along its diagonal into two charts whose flat corner
  // is the centre: a node between two charts only (valence 2). Both are cut;
  // the centre gets valence 4, and the fit still lands within 10 % of the
  // target.
  const Eigen::Vector3d o(0, 0, 0), a(1, 0, 0), b(1, 1, 0), d(0, 1, 0), v(0.5, 0.5, 0);
  HandCase hc = polygon_case(16, {{o, a, b, v}, {o, v, b, d}});
  const ChartParameterization p = param_of(hc);
  EXPECT_EQ(flat_corners(hc.surface.mesh, p, 165), (std::vector<int>{3, 1}));
  for (int64_t target : {60, 200}) {
    const SideCounts c = fit_side_counts(hc.surface.mesh, p, target);
    ASSERT_EQ(c.flat_corner, (std::vector<int>{3, 1}));
    EXPECT_LE(std::llabs(c.quads - target), target / 10) << "target " << target;
    const QuadResult r = extract(hc, p, c);
    EXPECT_EQ(r.mesh.n_faces(), static_cast<size_t>(c.quads));
    EXPECT_GT(worst_scaled_jacobian(r.mesh), 0.3) << "target " << target;
    EXPECT_EQ(valence_at(r.mesh, v), 4) << "target " << target;
  }
  // At 20 the cut charts give 16 quads at best, 20 % off: the fit grids them.
  const SideCounts c = fit_side_counts(hc.surface.mesh, p, 20);
  EXPECT_EQ(c.flat_corner, (std::vector<int>{-1, -1}));
  EXPECT_LE(std::llabs(c.quads - 20), 2);
}

TEST(SideCounts, ACutThatPushesAStripFarFromItsSizeIsGriddedAgain) {
  // Two triangles in a row: the top side of the lower one (its side across
  // from its flat corner) is half of the upper one's flat side. Each cut adds
  // its corner rows to the strip through it, so both cut, the upper one's
  // side x2-a2 gets at least 3 quads where the size asks for 1.
  const Eigen::Vector3d x1(0.25, 0.25, 0), a1(0, 0.25, 0), b1(0, 0, 0), v1(0.125, 0.125, 0);
  const Eigen::Vector3d x2(0.5, 0.25, 0), a2(0.5, 0.75, 0), b2 = a1, v2 = x1;
  HandCase hc = polygon_case(16, {{x1, a1, b1, v1}, {x2, a2, b2, v2}});
  const ChartParameterization p = param_of(hc);
  ASSERT_EQ(flat_corners(hc.surface.mesh, p, 165), (std::vector<int>{3, 3}));
  SideCountOptions keep_all;
  keep_all.max_strip_deviation = 1e9;
  const SideCounts all = uniform_side_counts(hc.surface.mesh, p, 1, keep_all);
  ASSERT_EQ(all.flat_corner, (std::vector<int>{3, 3}));
  EXPECT_GE(all.edge_count[p.complex.charts[1].sides[0]], 3);
  // By default the upper one is gridded again, and no strip strays by more
  // than one quad from its size.
  for (int s : {1, 2, 3}) {
    const SideCounts c = uniform_side_counts(hc.surface.mesh, p, s);
    if (s == 1) {
      EXPECT_EQ(c.flat_corner, (std::vector<int>{3, -1}));
    }
    for (int n : c.edge_count) EXPECT_LE(std::abs(n - s), std::max(1, s / 2)) << "s " << s;
    const QuadResult r = extract(hc, p, c);
    EXPECT_EQ(r.mesh.n_faces(), static_cast<size_t>(c.quads)) << "s " << s;
  }
}

// The unit disk (full) or its upper half, as rings around the centre: the
// upper half one chart [u, v1, v2, w] with u = (-1, 0), v1 = (-1/3, 0),
// v2 = (1/3, 0), w = (1, 0) and side w-u the arc; the full disk adds the
// lower half [w, v2, v1, u]. Each chart is a digon: real corners u and w
// (90 degrees), v1 and v2 flat on the diameter.
HandCase disk_case(bool full) {
  const int rings = 12, around = full ? 48 : 24;
  std::vector<Eigen::Vector3d> pts{Eigen::Vector3d::Zero()};
  const int per_ring = full ? around : around + 1;
  auto at = [&](int ring, int j) { return ring == 0 ? 0 : 1 + (ring - 1) * per_ring + (j % (full ? around : 1 << 30)); };
  for (int i = 1; i <= rings; ++i)
    for (int j = 0; j < per_ring; ++j) {
      const double r = double(i) / rings, t = (full ? 2 : 1) * M_PI * j / around;
      pts.emplace_back(r * std::cos(t), r * std::sin(t), 0);
    }
  std::vector<std::array<int, 3>> tris;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < around; ++j) {
      if (i == 0) {
        tris.push_back({0, at(1, j), at(1, j + 1)});
        continue;
      }
      tris.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      tris.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  HandCase hc;
  hc.surface = surface_as_is(mesh_from_triangles(pts, tris));
  const TriMesh& m = hc.surface.mesh;
  QuasiDualComplex& qd = hc.complex;
  const std::array<Eigen::Vector3d, 4> node_at{Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(-1.0 / 3, 0, 0),
                                               Eigen::Vector3d(1.0 / 3, 0, 0), Eigen::Vector3d(1, 0, 0)};
  for (int k = 0; k < 4; ++k) {
    QuasiDualNode nd;
    nd.vertex = testing::find_vertex(m, node_at[k]);
    nd.is_maximum = k % 2 == 0;
    qd.nodes.push_back(nd);
  }
  auto add_edge = [&](int from, int to, std::vector<int> vertices, bool on_boundary) {
    QuasiDualEdge e;
    e.from = from, e.to = to, e.vertices = std::move(vertices), e.on_feature = on_boundary;
    qd.edges.push_back(e);
  };
  for (int k = 0; k < 3; ++k) add_edge(k, k + 1, testing::segment_path(m, node_at[k], node_at[k + 1]), !full);
  auto arc = [&](int from_j, int to_j) {  // ring `rings` from sample from_j to to_j, counter-clockwise
    std::vector<int> vs;
    for (int j = from_j; j <= to_j; ++j) vs.push_back(at(rings, j));
    return vs;
  };
  add_edge(3, 0, arc(0, around / (full ? 2 : 1)), true);  // edge 3: w -> u over the top
  Chart upper;
  upper.corners = {0, 1, 2, 3};
  upper.sides = {0, 1, 2, 3};
  upper.reversed = {false, false, false, false};
  qd.charts.push_back(upper);
  if (full) {
    add_edge(0, 3, arc(around / 2, around), true);  // edge 4: u -> w under the bottom
    Chart lower;
    lower.corners = {3, 2, 1, 0};
    lower.sides = {2, 1, 0, 4};
    lower.reversed = {true, true, true, false};
    qd.charts.push_back(lower);
  }
  qd.face_chart.assign(m.n_faces(), -1);
  for (auto f : m.faces()) {
    double y = 0;
    for (auto v : m.fv_range(f)) y += m.point(v)[1] / 3.0;
    const int c = y > 0 ? 0 : 1;
    qd.charts[c].faces.push_back(f.idx());
    qd.face_chart[f.idx()] = c;
  }
  testing::set_frames(
      m, hc.fields, [](const Eigen::Vector3d&, const Eigen::Vector3d&) { return Eigen::Vector3d(1, 0, 0); }, 0.25,
      0.25);
  return hc;
}

// Interior vertices of valence 3, and the lowest valence of an interior
// vertex.
std::pair<int, int> inner_valences(const QuadMesh& m) {
  int threes = 0, lowest = 1 << 30;
  for (auto v : m.vertices()) {
    if (m.is_boundary(v)) continue;
    threes += m.valence(v) == 3;
    lowest = std::min(lowest, static_cast<int>(m.valence(v)));
  }
  return {threes, lowest};
}

TEST(SideCounts, ADigonIsCutIntoTwoTrianglesOfThreeBlocks) {
  // The half disk as one chart with two flat corners: gridded, its quads at
  // v1 and v2 have straight corners. Cut into two triangles, it gets two
  // centres of valence 3 and no corner folds.
  HandCase hc = disk_case(false);
  const ChartParameterization p = param_of(hc);
  EXPECT_EQ(flat_corners(hc.surface.mesh, p, 165), std::vector<int>{-1});
  ASSERT_EQ(digon_corners(hc.surface.mesh, p, 165), (std::vector<std::array<int, 2>>{{0, 3}}));
  for (int64_t target : {40, 120}) {
    const SideCounts c = fit_side_counts(hc.surface.mesh, p, target);
    ASSERT_EQ(c.digon_corners, (std::vector<std::array<int, 2>>{{0, 3}})) << "target " << target;
    EXPECT_LE(std::llabs(c.quads - target), target / 10) << "target " << target;
    const QuadResult r = extract(hc, p, c);
    EXPECT_EQ(r.mesh.n_faces(), static_cast<size_t>(c.quads));
    EXPECT_EQ(r.mesh.n_vertices() - r.mesh.n_edges() + r.mesh.n_faces(), 1u);
    EXPECT_GT(worst_scaled_jacobian(r.mesh), 0.2) << "target " << target;
    EXPECT_EQ(inner_valences(r.mesh).first, 2) << "target " << target;
    for (int k : {1, 2})  // two boundary edges and one inside
      EXPECT_EQ(valence_at(r.mesh, to_eigen(hc.surface.mesh.point(hc.surface.mesh.vertex_handle(
                                       p.complex.nodes[k].vertex)))),
                3)
          << "target " << target << " node " << k;
  }
  SideCountOptions grid_only;
  grid_only.flat_corner_degrees = 400;
  const SideCounts g = fit_side_counts(hc.surface.mesh, p, 40, grid_only);
  EXPECT_EQ(g.digon_corners, (std::vector<std::array<int, 2>>{{-1, -1}}));
  EXPECT_LT(worst_scaled_jacobian(extract(hc, p, g).mesh), 0.05);
}

TEST(SideCounts, TwoDigonsSharingTheirFlatSideLeaveNoVertexOfValenceTwo) {
  // The disk as two digons on its diameter (a cap split in two, as at a
  // bunny's ear tip): gridded, v1 and v2 are inner vertices of valence 2.
  // Cut, each gets one edge from either side, and the disk four centres.
  HandCase hc = disk_case(true);
  const ChartParameterization p = param_of(hc);
  ASSERT_EQ(digon_corners(hc.surface.mesh, p, 165), (std::vector<std::array<int, 2>>{{0, 3}, {0, 3}}));
  for (int64_t target : {80, 240}) {
    const SideCounts c = fit_side_counts(hc.surface.mesh, p, target);
    ASSERT_EQ(c.digon_corners, (std::vector<std::array<int, 2>>{{0, 3}, {0, 3}})) << "target " << target;
    EXPECT_LE(std::llabs(c.quads - target), target / 10) << "target " << target;
    const QuadResult r = extract(hc, p, c);
    EXPECT_EQ(r.mesh.n_faces(), static_cast<size_t>(c.quads));
    EXPECT_GT(worst_scaled_jacobian(r.mesh), 0.2) << "target " << target;
    const auto [threes, lowest] = inner_valences(r.mesh);
    EXPECT_EQ(threes, 4) << "target " << target;
    EXPECT_GE(lowest, 3) << "target " << target;
  }
  SideCountOptions grid_only;
  grid_only.flat_corner_degrees = 400;
  EXPECT_EQ(inner_valences(extract(hc, p, fit_side_counts(hc.surface.mesh, p, 80, grid_only)).mesh).second, 2);
}

}  // namespace
}  // namespace wq
