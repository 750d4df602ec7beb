// ALGORITHM.md §6 tests: analytic waves on procedural meshes.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <numeric>
#include <random>

#include "core/msc/cut_surface.h"
#include "core/msc/discrete_gradient.h"
#include "core/msc/dump.h"
#include "msc_test_util.h"

namespace wq::test {
namespace {

// F = cos(a u) cos(b v) on the torus: periods 2a x 2b half-waves.
QuasiDualComplex torus_complex(int a, int b, double jitter, double noise, unsigned seed,
                               int per_side = 8, TriMesh* mesh_out = nullptr,
                               const MscOptions& options = {}) {
  ParamMesh pm = make_param_torus(2 * a * per_side, 2 * b * per_side, jitter, seed);
  std::mt19937 rng(seed + 17);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  WaveResult w = wave_from(pm.mesh, [&](int v) {
    Eigen::Vector4d f = standing(a * pm.param[v][0], b * pm.param[v][1]);
    f[0] += noise * U(rng);
    return f;
  });
  Surface s = surface_as_is(pm.mesh);
  FieldResult fr;
  QuasiDualComplex q = build_quasi_dual(s, fr, w, options, quiet_context());
  expect_consistent(s.mesh, q);
  if (mesh_out) *mesh_out = s.mesh;
  return q;
}

void expect_torus_counts(const QuasiDualComplex& q, int a, int b) {
  EXPECT_EQ(q.minima, 2 * a * b);
  EXPECT_EQ(q.maxima, 2 * a * b);
  EXPECT_EQ(q.saddles, 4 * a * b);
  EXPECT_EQ(q.charts.size(), static_cast<size_t>(4 * a * b));
  EXPECT_TRUE(q.invalid_regions.empty()) << (q.invalid_reasons.empty() ? "" : q.invalid_reasons[0]);
  EXPECT_EQ(q.nodes.size(), static_cast<size_t>(4 * a * b));
  EXPECT_EQ(q.edges.size(), static_cast<size_t>(8 * a * b));
  for (int v : node_valence(q)) EXPECT_EQ(v, 4);
  // Corners alternate max, min around each chart.
  for (const Chart& ch : q.charts)
    for (int k = 0; k < 4; ++k)
      EXPECT_NE(q.nodes[ch.corners[k]].is_maximum, q.nodes[ch.corners[(k + 1) % 4]].is_maximum);
}

TEST(QuasiDual, FlatTorusCounts) {
  for (auto [a, b] : {std::pair{1, 1}, std::pair{2, 1}, std::pair{3, 2}}) {
    SCOPED_TRACE(testing::Message() << "a=" << a << " b=" << b);
    QuasiDualComplex q = torus_complex(a, b, 0.0, 0.0, 1);
    EXPECT_EQ(q.pl_counts.minima, 2 * a * b);
    EXPECT_EQ(q.pl_counts.maxima, 2 * a * b);
    EXPECT_EQ(q.pl_counts.saddle_multiplicity, 4 * a * b);
    EXPECT_EQ(q.cancelled_pairs, 0);
    expect_torus_counts(q, a, b);
  }
}

TEST(QuasiDual, FlatTorusJittered) {
  for (unsigned seed : {2u, 3u, 4u}) {
    SCOPED_TRACE(seed);
    expect_torus_counts(torus_complex(2, 2, 0.1, 0.0, seed), 2, 2);
  }
}

TEST(QuasiDual, FlatTorusNoiseIsCancelled) {
  for (unsigned seed : {5u, 6u, 7u}) {
    SCOPED_TRACE(seed);
    QuasiDualComplex q = torus_complex(2, 2, 0.1, 0.02, seed);
    expect_torus_counts(q, 2, 2);
    EXPECT_EQ(q.suspicious_extrema, 0);
    EXPECT_EQ(q.suspicious_saddles, 0);
  }
}

TEST(QuasiDual, ChartsAreCcwAndSidesFollowTheirEdges) {
  TriMesh mesh;
  QuasiDualComplex q = torus_complex(2, 1, 0.0, 0.0, 1, 8, &mesh);
  mesh.request_face_normals();
  mesh.update_face_normals();
  for (const Chart& ch : q.charts) {
    // Corner polygon orientation agrees with the surface normal at the chart.
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (int f : ch.faces) n += to_eigen(mesh.normal(mesh.face_handle(f)));
    std::array<Eigen::Vector3d, 4> p;
    for (int k = 0; k < 4; ++k) p[k] = to_eigen(mesh.point(mesh.vertex_handle(q.nodes[ch.corners[k]].vertex)));
    Eigen::Vector3d area = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) area += (p[k] - p[0]).cross(p[(k + 1) % 4] - p[0]);
    EXPECT_GT(area.dot(n), 0);
  }
}

// The unit square with its boundary as a feature: 0.2 x 0.125 charts, the
// boundary extrema at x = 0.2 i, y = 0.125 j.
QuasiDualComplex square_complex(double jitter, unsigned seed, TriMesh* mesh_out = nullptr,
                                const MscOptions& options = {}) {
  const double mu = 0.2, eta = 0.125;
  TriMesh mesh = make_grid(40, 64, 1.0, 1.0, true);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  if (jitter > 0)
    for (auto vh : mesh.vertices()) {
      if (mesh.is_boundary(vh)) continue;
      auto p = mesh.point(vh);
      p[0] += jitter * U(rng) / 40;
      p[1] += jitter * U(rng) / 64;
      mesh.set_point(vh, p);
    }
  Surface s = surface_as_is(mesh);
  FieldResult fr = boundary_features(s.mesh);
  WaveResult w = wave_from(s.mesh, [&](int v) {
    const auto p = s.mesh.point(s.mesh.vertex_handle(v));
    return standing(kPi * p[0] / mu, kPi * p[1] / eta);
  });
  QuasiDualComplex q = build_quasi_dual(s, fr, w, options, quiet_context());
  expect_consistent(s.mesh, q);
  if (mesh_out) *mesh_out = s.mesh;
  return q;
}

MscOptions subdivided() {
  MscOptions o;
  o.subdivide_layout = true;
  return o;
}

// The last resort splits only around invalid regions: a valid layout (the
// flat torus, the square with its boundary as a feature) is left as it is.
TEST(QuasiDual, SubdividedLayoutLeavesAValidLayoutAlone) {
  const QuasiDualComplex q = torus_complex(2, 1, 0.1, 0.0, 3, 8, nullptr, subdivided());
  expect_torus_counts(q, 2, 1);
  EXPECT_EQ(q.split_sides, 0);
  EXPECT_EQ(q.fanned_regions, 0);
  TriMesh mesh;
  const QuasiDualComplex sq = square_complex(0.1, 11, &mesh, subdivided());
  EXPECT_TRUE(sq.invalid_regions.empty());
  EXPECT_EQ(sq.charts.size(), 40u);
  EXPECT_EQ(sq.split_sides, 0);
}

// The unit square on a 40 x 64 grid with the paper's wave (mu 0.2, eta
// 0.125); its boundary and the line x = 0.4 (an extremum line of the wave)
// from y = line_start up to line_end are features.
struct SquareWithLine {
  Surface s;
  FieldResult fr;
  WaveResult w;
};
SquareWithLine square_with_line(double line_end, double line_start = 0.0) {
  const double mu = 0.2, eta = 0.125;
  SquareWithLine sq{surface_as_is(make_grid(40, 64, 1.0, 1.0, true)), {}, {}};
  const TriMesh& m = sq.s.mesh;
  sq.fr = boundary_features(m);
  for (auto eh : m.edges()) {
    const auto a = m.point(m.to_vertex_handle(m.halfedge_handle(eh, 0)));
    const auto b = m.point(m.to_vertex_handle(m.halfedge_handle(eh, 1)));
    if (std::abs(a[0] - 0.4) < 1e-9 && std::abs(b[0] - 0.4) < 1e-9 && std::max(a[1], b[1]) < line_end + 1e-9 &&
        std::min(a[1], b[1]) > line_start - 1e-9)
      sq.fr.features.edge_is_feature[eh.idx()] = 1;
  }
  sq.w = wave_from(m, [&](int v) {
    const auto p = m.point(m.vertex_handle(v));
    return standing(kPi * p[0] / mu, kPi * p[1] / eta);
  });
  return sq;
}

// Count of chart sides along the line x = 0.4.
int sides_on_line(const TriMesh& m, const QuasiDualComplex& q) {
  int on_line = 0;
  for (const QuasiDualEdge& e : q.edges) {
    const auto p = m.point(m.vertex_handle(e.vertices[1]));
    if (e.on_feature && std::abs(p[0] - 0.4) < 1e-9) ++on_line;
  }
  return on_line;
}

// A feature line through the middle of the square: both sides see the same
// nodes and share the sides along it.
TEST(QuasiDual, InteriorFeatureLineIsSharedByBothSides) {
  auto [s, fr, w] = square_with_line(1.0);
  QuasiDualComplex q = build_quasi_dual(s, fr, w, MscOptions{}, quiet_context());
  expect_consistent(s.mesh, q);
  EXPECT_TRUE(q.invalid_regions.empty()) << (q.invalid_reasons.empty() ? "" : q.invalid_reasons[0]);
  EXPECT_EQ(q.charts.size(), 40u);
  EXPECT_EQ(q.nodes.size(), 54u);
  int on_line = 0;
  std::vector<int> uses(q.edges.size(), 0);
  for (const Chart& ch : q.charts)
    for (int e : ch.sides) ++uses[e];
  for (size_t i = 0; i < q.edges.size(); ++i) {
    const QuasiDualEdge& e = q.edges[i];
    const auto p = s.mesh.point(s.mesh.vertex_handle(e.vertices[1]));
    if (e.on_feature && std::abs(p[0] - 0.4) < 1e-9) {
      ++on_line;
      EXPECT_EQ(uses[i], 2);
    }
  }
  EXPECT_EQ(on_line, 8);
}

// The same square with the feature line x = 0.4 stopping inside, at
// y = 0.5625, halfway between the wave's extrema y = 0.5 and 0.625 along it.
// The free end is cut back to y = 0.5, a node of the wave, and the complex
// is the wave's 5 x 8 grid; cut up to its end, the chart the line stops in
// has the line's last node twice as a corner.
TEST(QuasiDual, AFeatureLineStoppingOffTheGridIsCutBackToANodeOfTheWave) {
  const double tip_y = 0.5625;
  auto [s, fr, w] = square_with_line(tip_y);
  int tip = -1;
  for (auto v : s.mesh.vertices()) {
    const auto p = s.mesh.point(v);
    if (std::abs(p[0] - 0.4) < 1e-9 && std::abs(p[1] - tip_y) < 1e-9) tip = v.idx();
  }
  ASSERT_GE(tip, 0);
  auto tip_is_node = [&](const QuasiDualComplex& q) {
    return std::any_of(q.nodes.begin(), q.nodes.end(), [&](const QuasiDualNode& n) { return n.vertex == tip; });
  };

  QuasiDualComplex q = build_quasi_dual(s, fr, w, MscOptions{}, quiet_context());
  expect_consistent(s.mesh, q);
  EXPECT_EQ(q.trimmed_free_ends, 1);
  EXPECT_EQ(q.trimmed_edges, 4);  // y = 0.5 .. 0.5625 in steps of 1/64
  EXPECT_FALSE(tip_is_node(q));
  EXPECT_TRUE(q.invalid_regions.empty()) << (q.invalid_reasons.empty() ? "" : q.invalid_reasons[0]);
  EXPECT_EQ(q.charts.size(), 40u);
  EXPECT_EQ(sides_on_line(s.mesh, q), 4);  // y = 0 .. 0.5: four sides of charts along the line

  MscOptions keep;
  keep.trim_free_ends = false;
  QuasiDualComplex uncut = build_quasi_dual(s, fr, w, keep, quiet_context());
  EXPECT_EQ(uncut.trimmed_free_ends, 0);
  // The chart beyond the end wraps round it and meets both sides of the
  // line's last node.
  ASSERT_FALSE(uncut.invalid_regions.empty());
  EXPECT_EQ(invalid_reason_kind(uncut.invalid_reasons.front()), "a repeated corner");
}

// A line free at both ends, y = 0.1875 .. 0.5625 (each end halfway between
// two of the wave's extrema along it), is cut back at both ends to the
// extrema y = 0.25 and 0.5: two chart sides of the 5 x 8 grid. Cut whole, it
// is a slit in the charts it ends in.
TEST(QuasiDual, AFloatingFeatureLineIsCutBackToNodesOfTheWaveAtBothEnds) {
  auto [s, fr, w] = square_with_line(0.5625, 0.1875);
  QuasiDualComplex q = build_quasi_dual(s, fr, w, MscOptions{}, quiet_context());
  expect_consistent(s.mesh, q);
  EXPECT_EQ(q.trimmed_free_ends, 1);
  EXPECT_EQ(q.trimmed_edges, 8);  // 4 edges of 1/64 at each end
  EXPECT_EQ(q.uncut_lines, 0);
  EXPECT_TRUE(q.invalid_regions.empty()) << (q.invalid_reasons.empty() ? "" : q.invalid_reasons[0]);
  EXPECT_EQ(q.charts.size(), 40u);
  EXPECT_EQ(sides_on_line(s.mesh, q), 2);  // y = 0.25 .. 0.375 .. 0.5, each shared by the charts beside it

  MscOptions keep;
  keep.trim_free_ends = false;
  QuasiDualComplex uncut = build_quasi_dual(s, fr, w, keep, quiet_context());
  EXPECT_FALSE(uncut.invalid_regions.empty());
}

// A line free at both ends with no extremum of the wave strictly inside,
// y = 17/64 .. 23/64 (between the extrema 0.25 and 0.375), is no chart side:
// it is not cut at all, and the complex is the plain 5 x 8 grid.
TEST(QuasiDual, AFloatingFeatureLineShorterThanAChartSideIsNotCut) {
  auto [s, fr, w] = square_with_line(23.0 / 64, 17.0 / 64);
  QuasiDualComplex q = build_quasi_dual(s, fr, w, MscOptions{}, quiet_context());
  expect_consistent(s.mesh, q);
  EXPECT_EQ(q.trimmed_free_ends, 1);
  EXPECT_EQ(q.uncut_lines, 1);
  EXPECT_EQ(q.trimmed_edges, 6);
  EXPECT_TRUE(q.invalid_regions.empty()) << (q.invalid_reasons.empty() ? "" : q.invalid_reasons[0]);
  EXPECT_EQ(q.charts.size(), 40u);
  EXPECT_EQ(sides_on_line(s.mesh, q), 0);
}

// A polar disk: centre, rings of n_around vertices.
TriMesh make_polar_disk(int rings, int n_around) {
  std::vector<Eigen::Vector3d> pts{Eigen::Vector3d::Zero()};
  for (int r = 1; r <= rings; ++r)
    for (int k = 0; k < n_around; ++k) {
      const double t = 2 * kPi * (k + 0.25) / n_around, rad = double(r) / rings;
      pts.emplace_back(rad * std::cos(t), rad * std::sin(t), 0.0);
    }
  auto id = [&](int r, int k) { return 1 + (r - 1) * n_around + k % n_around; };
  std::vector<std::array<int, 3>> tris;
  for (int k = 0; k < n_around; ++k) tris.push_back({0, id(1, k), id(1, k + 1)});
  for (int r = 1; r < rings; ++r)
    for (int k = 0; k < n_around; ++k) {
      tris.push_back({id(r, k), id(r + 1, k), id(r + 1, k + 1)});
      tris.push_back({id(r, k), id(r + 1, k + 1), id(r, k + 1)});
    }
  return mesh_from_triangles(pts, tris);
}

TEST(QuasiDual, MonkeySaddleSplitsIntoTwoQuads) {
  TriMesh mesh = make_polar_disk(12, 48);
  Surface s = surface_as_is(mesh);
  FieldResult fr = boundary_features(s.mesh);
  WaveResult w = wave_from(s.mesh, [&](int v) {
    const auto p = s.mesh.point(s.mesh.vertex_handle(v));
    Eigen::Vector4d f = Eigen::Vector4d::Zero();
    f[0] = p[0] * p[0] * p[0] - 3 * p[0] * p[1] * p[1];
    return f;
  });
  std::vector<int> kind;
  PlCriticalCounts pl = classify_pl_critical_points(s.mesh, cc_of(w), &kind);
  EXPECT_EQ(pl.saddles, 1);
  EXPECT_EQ(pl.saddle_multiplicity, 2);
  EXPECT_EQ(kind[0], 3);  // multiplicity 2 at the centre
  EXPECT_EQ(pl.boundary_minima, 3);
  EXPECT_EQ(pl.boundary_maxima, 3);
  EXPECT_EQ(pl.doubled_morse_sum(), 2);  // the double of a disk is a sphere

  // The four boundary nodes no diagonal leaves are flat: kept, so that the
  // split is what is seen.
  MscOptions options;
  options.dissolve_flat_nodes = false;
  QuasiDualComplex q = build_quasi_dual(s, fr, w, options, quiet_context());
  expect_consistent(s.mesh, q);
  EXPECT_EQ(q.saddles, 2);
  EXPECT_EQ(q.charts.size(), 2u);
  EXPECT_TRUE(q.invalid_regions.empty()) << (q.invalid_reasons.empty() ? "" : q.invalid_reasons[0]);
  EXPECT_EQ(q.nodes.size(), 6u);
  // One interior diagonal splits the hexagon.
  int interior = 0;
  for (const QuasiDualEdge& e : q.edges) interior += !e.on_feature;
  EXPECT_EQ(interior, 1);
}

// A random low-frequency wave on a jittered torus (seed 114 of a search):
// two diagonals join the same minimum and maximum around a region with no
// other corner. Merging that digon into the region across one of its
// diagonals leaves every region a valid chart.
TEST(QuasiDual, DigonBetweenTwoDiagonalsIsMerged) {
  const unsigned seed = 114;
  const RandomTorusWave r = random_torus_wave(24, 12, seed);
  const WaveResult& w = r.wave;
  Surface s = surface_as_is(r.torus.mesh);
  MscOptions options;
  options.persistence = 0;
  options.dissolve_flat_nodes = false;  // the random waves leave inner nodes between two diagonals
  const QuasiDualComplex q = build_quasi_dual(s, FieldResult{}, w, options, quiet_context());
  EXPECT_EQ(q.merged_digons, 1);
  EXPECT_TRUE(q.invalid_regions.empty()) << q.invalid_reasons[0];
  EXPECT_EQ(q.charts.size(), 14u);
  expect_consistent(s.mesh, q);
}

// A random low-frequency wave on a coarse jittered torus (seed 62 of a
// search): one region has 6 corners, and none of its opposite corner pairs
// can be joined inside it. A new node inside, joined to three alternate
// corners, splits it into three quads; without that the region stays
// invalid.
TEST(QuasiDual, HexagonWithoutDiagonalSplitsAtANewNode) {
  const unsigned seed = 62;
  const RandomTorusWave r = random_torus_wave(12, 6, seed);
  const WaveResult& w = r.wave;
  Surface s = surface_as_is(r.torus.mesh);
  MscOptions options;
  options.persistence = 0;
  options.dissolve_flat_nodes = false;  // the random waves leave inner nodes between two diagonals
  const QuasiDualComplex q = build_quasi_dual(s, FieldResult{}, w, options, quiet_context());
  EXPECT_EQ(q.center_splits, 1);
  EXPECT_TRUE(q.invalid_regions.empty()) << q.invalid_reasons[0];
  EXPECT_EQ(q.charts.size(), 14u);
  expect_consistent(s.mesh, q);
  // The new node is no extremum of the wave, and three charts meet there.
  std::vector<int> charts_at(q.nodes.size(), 0);
  for (const Chart& c : q.charts)
    for (int n : c.corners) ++charts_at[n];
  std::vector<int> kind;
  classify_pl_critical_points(s.mesh, cc_of(w), &kind);
  int centres = 0;
  for (size_t n = 0; n < q.nodes.size(); ++n)
    if (kind[q.nodes[n].vertex] != -1 && kind[q.nodes[n].vertex] != 1) {
      ++centres;
      EXPECT_EQ(charts_at[n], 3);
    }
  EXPECT_EQ(centres, 1);

  options.max_center_split_valence = 0;
  const QuasiDualComplex without = build_quasi_dual(s, FieldResult{}, w, options, quiet_context());
  ASSERT_EQ(without.invalid_regions.size(), 1u);
  EXPECT_EQ(without.invalid_reasons[0], "6 corners instead of 4");
}

// An open tube with half a wave along its axis and none around it: each
// rim is a feature loop with one maximum and one minimum, and no diagonal
// crosses the wall, which is one annulus. Two seams from rim to rim cut it
// into two quads; without them it stays invalid.
TEST(QuasiDual, ATubeThinnerThanAChartIsCutIntoTwoQuads) {
  const int around = 32, along = 16;
  const double radius = 0.1, height = 0.5;
  std::vector<Eigen::Vector3d> points;
  for (int j = 0; j <= along; ++j)
    for (int i = 0; i < around; ++i) {
      const double a = 2 * kPi * i / around;
      points.emplace_back(radius * std::cos(a), radius * std::sin(a), height * j / along);
    }
  auto id = [&](int i, int j) { return j * around + i % around; };
  std::vector<std::array<int, 3>> triangles;
  for (int j = 0; j < along; ++j)
    for (int i = 0; i < around; ++i) {
      triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  Surface s = surface_as_is(mesh_from_triangles(points, triangles));
  const FieldResult fr = boundary_features(s.mesh);
  const WaveResult w = wave_from(s.mesh, [&](int v) {
    return standing(kPi * s.mesh.point(s.mesh.vertex_handle(v))[2] / height, 0.0);
  });
  const QuasiDualComplex q = build_quasi_dual(s, fr, w, MscOptions{}, quiet_context());
  EXPECT_EQ(q.annuli_cut, 1);
  EXPECT_TRUE(q.invalid_regions.empty()) << q.invalid_reasons[0];
  EXPECT_EQ(q.charts.size(), 2u);
  expect_consistent(s.mesh, q);
  for (const Chart& ch : q.charts)
    for (int k = 0; k < 4; ++k)
      EXPECT_NE(q.nodes[ch.corners[k]].is_maximum, q.nodes[ch.corners[(k + 1) % 4]].is_maximum);

  MscOptions uncut;
  uncut.cut_annuli = false;
  const QuasiDualComplex without = build_quasi_dual(s, fr, w, uncut, quiet_context());
  ASSERT_EQ(without.invalid_regions.size(), 1u);
  EXPECT_EQ(without.invalid_reasons[0], "not a disk (Euler characteristic 0)");
}

// A random low-frequency wave on a coarse jittered torus (seed 67 of a
// search): one diagonal ends inside the region on both its sides, which
// pinches that region's outline. Dropped, it leaves valid charts.
TEST(QuasiDual, ADiagonalEndingInsideItsRegionIsDropped) {
  const RandomTorusWave r = random_torus_wave(12, 6, 67);
  Surface s = surface_as_is(r.torus.mesh);
  MscOptions options;
  options.persistence = 0;
  options.dissolve_flat_nodes = false;  // the random waves leave inner nodes between two diagonals
  const QuasiDualComplex q = build_quasi_dual(s, FieldResult{}, r.wave, options, quiet_context());
  EXPECT_EQ(q.dropped_slits, 1);
  EXPECT_TRUE(q.invalid_regions.empty()) << q.invalid_reasons[0];
  EXPECT_EQ(q.charts.size(), 10u);
  expect_consistent(s.mesh, q);
}

// Random waves without simplification, 200 on each of two tori: every
// complex is consistent (charts valid or reported), whatever its defects.
// An annulus outline once sent the seam search past the end of its loop.
TEST(QuasiDual, RandomWavesGiveConsistentComplexes) {
  int slits = 0, annuli = 0;
  for (const auto& [major, minor] : {std::pair{12, 6}, std::pair{24, 12}})
    for (unsigned seed = 1; seed <= 200; ++seed) {
      SCOPED_TRACE(testing::Message() << major << " x " << minor << ", seed " << seed);
      const RandomTorusWave r = random_torus_wave(major, minor, seed);
      Surface s = surface_as_is(r.torus.mesh);
      MscOptions options;
      options.persistence = 0;
      const QuasiDualComplex q = build_quasi_dual(s, FieldResult{}, r.wave, options, quiet_context());
      expect_consistent(s.mesh, q);
      slits += q.dropped_slits;
      annuli += q.annuli_cut;
    }
  // Both repairs are exercised.
  EXPECT_GT(slits, 0);
  EXPECT_GT(annuli, 0);
}

// Random low-frequency waves leave a few disks that are no charts (2 or 6
// corners, repeated corners) besides regions that are no disks. Split where
// needed, the complexes stay consistent and fewer disks are invalid.
TEST(QuasiDual, SubdividedLayoutStaysConsistentAndRepairsInvalidDisks) {
  int invalid = 0, invalid_after = 0, complexes = 0;
  std::vector<unsigned> repaired;
  auto disks = [](const QuasiDualComplex& q) {
    int n = 0;
    for (const auto& why : q.invalid_reasons) n += invalid_reason_kind(why).rfind("not a disk", 0) != 0;
    return n;
  };
  for (unsigned seed = 1; seed <= 100; ++seed) {
    SCOPED_TRACE(testing::Message() << "seed " << seed);
    const RandomTorusWave r = random_torus_wave(96, 48, seed);
    Surface s = surface_as_is(r.torus.mesh);
    const QuasiDualComplex q = build_quasi_dual(s, FieldResult{}, r.wave, MscOptions{}, quiet_context());
    if (disks(q) == 0) continue;
    const QuasiDualComplex qs = build_quasi_dual(s, FieldResult{}, r.wave, subdivided(), quiet_context());
    expect_consistent(s.mesh, qs);
    ++complexes;
    invalid += disks(q);
    invalid_after += disks(qs);
    if (qs.invalid_regions.empty()) repaired.push_back(seed);
  }
  std::printf("%d complexes with %d invalid disks; subdivided: %d, %zu complexes all valid (seed %u first)\n",
              complexes, invalid, invalid_after, repaired.size(), repaired.empty() ? 0u : repaired[0]);
  ASSERT_GT(complexes, 5);
  EXPECT_LT(invalid_after, invalid);
  EXPECT_FALSE(repaired.empty());
}

TEST(QuasiDual, ConstantWaveIsConsistent) {
  ParamMesh pm = make_param_torus(24, 12, 0.0, 1);
  Surface s = surface_as_is(pm.mesh);
  WaveResult w = wave_from(s.mesh, [](int) { return Eigen::Vector4d(0.5, 0, 0, 0); });
  std::vector<double> F(s.mesh.n_vertices(), 0.5);
  PlCriticalCounts pl = classify_pl_critical_points(s.mesh, F);
  EXPECT_EQ(pl.doubled_morse_sum(), 0);  // 2 chi(torus)
  QuasiDualComplex q = build_quasi_dual(s, FieldResult{}, w, MscOptions{}, quiet_context());
  expect_consistent(s.mesh, q);
  EXPECT_EQ(q.minima - q.saddles + q.maxima, 0);
}

TEST(QuasiDual, SphereMorseRelation) {
  Surface s = surface_as_is(make_sphere(12));
  WaveResult w = wave_from(s.mesh, [&](int v) {
    const auto p = s.mesh.point(s.mesh.vertex_handle(v));
    Eigen::Vector4d f = Eigen::Vector4d::Zero();
    f[0] = std::cos(3 * p[0]) * std::cos(3 * p[1]) * std::cos(2 * p[2]) + 0.05 * p[2];
    return f;
  });
  std::vector<double> F(s.mesh.n_vertices());
  for (size_t v = 0; v < F.size(); ++v) F[v] = w.f[v][0];
  PlCriticalCounts pl = classify_pl_critical_points(s.mesh, F);
  EXPECT_EQ(pl.minima + pl.maxima - pl.saddle_multiplicity, 2);
  QuasiDualComplex q = build_quasi_dual(s, FieldResult{}, w, MscOptions{}, quiet_context());
  expect_consistent(s.mesh, q);
  EXPECT_EQ(q.minima + q.maxima - q.saddles, 2);
  EXPECT_GT(q.saddles, 0);
}

// Only cc is a gauge invariant; the complex must not depend on the rest.
TEST(QuasiDual, GaugeInvariance) {
  ParamMesh pm = make_param_torus(32, 16, 0.1, 9);
  Surface s = surface_as_is(pm.mesh);
  WaveResult w = wave_from(s.mesh, [&](int v) { return standing(2 * pm.param[v][0], pm.param[v][1]); });
  QuasiDualComplex q0 = build_quasi_dual(s, FieldResult{}, w, MscOptions{}, quiet_context());
  std::mt19937 rng(3);
  for (auto& f : w.f) {
    const int k = static_cast<int>(rng() % 4);
    const Eigen::Vector4d g = f;
    if (k == 1) f = {g[0], g[2], -g[1], -g[3]};
    if (k == 2) f = {g[0], -g[1], -g[2], g[3]};
    if (k == 3) f = {g[0], -g[2], g[1], -g[3]};
  }
  QuasiDualComplex q1 = build_quasi_dual(s, FieldResult{}, w, MscOptions{}, quiet_context());
  ASSERT_EQ(q0.charts.size(), q1.charts.size());
  EXPECT_EQ(q0.face_chart, q1.face_chart);
  for (size_t c = 0; c < q0.charts.size(); ++c) EXPECT_EQ(q0.charts[c].corners, q1.charts[c].corners);
}

TEST(QuasiDual, RejectsMismatchedWave) {
  ParamMesh pm = make_param_torus(8, 6, 0.0, 1);
  Surface s = surface_as_is(pm.mesh);
  WaveResult w;
  w.f.resize(3);
  EXPECT_THROW(build_quasi_dual(s, FieldResult{}, w, MscOptions{}, quiet_context()), InvalidInput);
  w = wave_from(s.mesh, [](int v) { return Eigen::Vector4d(v == 5 ? std::nan("") : 0.1 * v, 0, 0, 0); });
  EXPECT_THROW(build_quasi_dual(s, FieldResult{}, w, MscOptions{}, quiet_context()), NumericalFailure);
}

// The discrete gradient alone: its critical cells satisfy the Euler relation
// and every V-path terminates.
TEST(DiscreteGradient, EulerRelationOnCutSquare) {
  TriMesh mesh = make_grid(12, 10, 1.0, 1.0, true);
  std::vector<uint8_t> cut(mesh.n_edges(), 0);
  CutSurface cs = build_cut_surface(mesh, cut);
  EXPECT_EQ(cs.n_vertices(), static_cast<int>(mesh.n_vertices()));
  std::mt19937 rng(1);
  std::vector<int> rank(cs.n_vertices());
  std::iota(rank.begin(), rank.end(), 0);
  std::shuffle(rank.begin(), rank.end(), rng);
  DiscreteGradient g = lower_star_gradient(cs, rank, quiet_context());
  int c0 = 0, c1 = 0, c2 = 0;
  for (int v = 0; v < cs.n_vertices(); ++v) c0 += g.vertex_critical(v);
  for (int e = 0; e < cs.n_edges(); ++e) c1 += g.edge_critical(e);
  for (int f = 0; f < cs.n_faces(); ++f) c2 += g.face_critical(f);
  EXPECT_EQ(c0 - c1 + c2, 1);  // a disk
  // Each cell is paired at most once and pairs are mutual.
  for (int v = 0; v < cs.n_vertices(); ++v)
    if (g.vertex_pair[v] >= 0) {
      EXPECT_EQ(g.edge_vertex[g.vertex_pair[v]], v);
    }
  for (int f = 0; f < cs.n_faces(); ++f)
    if (g.face_pair[f] >= 0) {
      EXPECT_EQ(g.edge_face[g.face_pair[f]], f);
    }
  for (int e = 0; e < cs.n_edges(); ++e) {
    EXPECT_FALSE(g.edge_vertex[e] >= 0 && g.edge_face[e] >= 0);
    if (cs.edge_on_boundary(e)) {
      EXPECT_LT(g.edge_face[e], 0);  // the mirror rule
    }
  }
}

TEST(CutSurface, FeatureLineSplitsVertices) {
  TriMesh mesh = make_grid(4, 4, 1.0, 1.0, false);
  std::vector<uint8_t> cut(mesh.n_edges(), 0);
  int n_cut = 0;
  for (auto eh : mesh.edges()) {
    const auto a = mesh.point(mesh.to_vertex_handle(mesh.halfedge_handle(eh, 0)));
    const auto b = mesh.point(mesh.to_vertex_handle(mesh.halfedge_handle(eh, 1)));
    if (std::abs(a[0] - 0.5) < 1e-9 && std::abs(b[0] - 0.5) < 1e-9) cut[eh.idx()] = 1, ++n_cut;
  }
  ASSERT_EQ(n_cut, 4);
  CutSurface cs = build_cut_surface(mesh, cut);
  // The 5 vertices on x = 0.5 are doubled.
  EXPECT_EQ(cs.n_vertices(), static_cast<int>(mesh.n_vertices()) + 5);
  EXPECT_EQ(cs.n_edges(), static_cast<int>(mesh.n_edges()) + 4);
}

}  // namespace
}  // namespace wq::test

namespace wq::test {
namespace {

TEST(QuasiDual, DumpWritesEveryFile) {
  TriMesh mesh;
  QuasiDualComplex q = square_complex(0.0, 1, &mesh);
  Surface s = surface_as_is(mesh);
  const std::string dir = testing::TempDir() + "/msc_dump";
  dump_msc(dir, s, q);
  auto read = [&](const char* name) {
    std::ifstream in(dir + "/" + name, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  EXPECT_NE(read("msc_critical_points.ply").find("element vertex " + std::to_string(q.critical_points.size())),
            std::string::npos);
  EXPECT_NE(read("charts.ply").find("element face " + std::to_string(mesh.n_faces())), std::string::npos);
  const std::string edges = read("quasi_dual_edges.obj");
  size_t polylines = 0;
  for (size_t at = edges.find("\nl "); at != std::string::npos; at = edges.find("\nl ", at + 1)) ++polylines;
  EXPECT_EQ(polylines, q.edges.size());
  EXPECT_NE(read("msc_separatrices.obj").find("g ascending"), std::string::npos);
  Surface wrong = surface_as_is(make_grid(2, 2));
  EXPECT_THROW(dump_msc(dir, wrong, q), InvalidInput);
}

}  // namespace
}  // namespace wq::test
