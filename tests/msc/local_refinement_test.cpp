// split_node_stars: splitting the edges opposite the extrema leaves F's
// critical points, the complex and the fields where they were.
#include <algorithm>
#include <array>

#include <gtest/gtest.h>

#include "core/field/frames.h"
#include "core/field/tangent_space.h"
#include "core/msc/local_refinement.h"
#include "msc_test_util.h"

namespace wq::test {
namespace {

struct Square {
  Surface surface;
  FieldResult fields;
  WaveResult wave;
};

// Whether the frame X[e] of edge e runs along the x axis.
bool frame_along_x(const TriMesh& m, const EdgeFrames& frames, int e) {
  const auto eh = m.edge_handle(e);
  const auto h = m.is_boundary(m.halfedge_handle(eh, 0)) ? m.halfedge_handle(eh, 1) : m.halfedge_handle(eh, 0);
  const Eigen::Vector3d x = edge_frame_x(m, frames, e, m.face_handle(h).idx());
  return std::abs(x[0]) > std::abs(x[1]);
}

void set_sizes_along_axes(Square& sq, int e) {
  const bool along_x = frame_along_x(sq.surface.mesh, sq.fields.frames, e);
  sq.fields.sizes.log_mu[e] = std::log(along_x ? 0.2 : 0.125);
  sq.fields.sizes.log_eta[e] = std::log(along_x ? 0.125 : 0.2);
}

// `surface` with its boundary as features, the cross along x, and sizes
// 0.2 along x and 0.125 across.
Square with_axis_fields(Surface surface) {
  Square sq;
  sq.surface = std::move(surface);
  const TriMesh& m = sq.surface.mesh;
  sq.fields = boundary_features(m);
  sq.fields.tangents = build_tangent_spaces(m);
  sq.fields.cross.vertex_angle.resize(m.n_vertices());
  for (size_t v = 0; v < m.n_vertices(); ++v)
    sq.fields.cross.vertex_angle[v] =
        tangent_angle(m, sq.fields.tangents, static_cast<int>(v), Eigen::Vector3d::UnitX());
  sq.fields.frames = compute_edge_frames(m, sq.fields.tangents, sq.fields.cross.vertex_angle, sq.fields.features);
  // mu along X[e]: 0.2 where X[e] runs along x, 0.125 where it runs across.
  sq.fields.sizes.log_mu.resize(m.n_edges());
  sq.fields.sizes.log_eta.resize(m.n_edges());
  for (size_t e = 0; e < m.n_edges(); ++e) set_sizes_along_axes(sq, static_cast<int>(e));
  return sq;
}

// The unit square, X = (1, 0), mu = 0.2, eta = 0.125, the exact standing wave.
Square make_square() {
  Square sq = with_axis_fields(surface_as_is(make_grid(40, 64, 1.0, 1.0, true)));
  const TriMesh& m = sq.surface.mesh;
  sq.wave = wave_from(m, [&](int v) {
    const auto p = m.point(m.vertex_handle(v));
    return standing(kPi * p[0] / 0.2, kPi * p[1] / 0.125);
  });
  return sq;
}

TEST(NodeStars, SplitsEveryExtremumStarAndKeepsTheComplex) {
  Square sq = make_square();
  const size_t nv = sq.surface.mesh.n_vertices(), ne = sq.surface.mesh.n_edges(), nf = sq.surface.mesh.n_faces();
  const PlCriticalCounts before = classify_pl_critical_points(sq.surface.mesh, cc_of(sq.wave));
  const EdgeFrames frames_before = sq.fields.frames;
  std::vector<int> degree_before(nv);
  for (size_t v = 0; v < nv; ++v) degree_before[v] = sq.surface.mesh.valence(TriMesh::VertexHandle(v));
  std::vector<std::array<int, 2>> ends_before(ne);
  for (size_t e = 0; e < ne; ++e) {
    const auto h = sq.surface.mesh.halfedge_handle(sq.surface.mesh.edge_handle(static_cast<int>(e)), 0);
    ends_before[e] = {sq.surface.mesh.from_vertex_handle(h).idx(), sq.surface.mesh.to_vertex_handle(h).idx()};
  }

  const NodeStarResult r = split_node_stars(sq.surface, sq.fields, sq.wave, NodeStarOptions{}, quiet_context());
  const TriMesh& m = sq.surface.mesh;
  EXPECT_GT(r.extrema, 0);
  EXPECT_GT(r.split_edges, 0);
  EXPECT_EQ(m.n_vertices(), nv + r.split_edges);
  // Each split adds a vertex, and an edge and a face per side.
  EXPECT_GT(m.n_faces(), nf + r.split_edges);
  EXPECT_LE(m.n_faces(), nf + 2 * r.split_edges);
  EXPECT_EQ(m.n_vertices() - m.n_edges() + m.n_faces(), nv - ne + nf);
  // Every per-element array follows the mesh.
  EXPECT_EQ(sq.wave.f.size(), m.n_vertices());
  EXPECT_EQ(sq.fields.sizes.log_mu.size(), m.n_edges());
  EXPECT_EQ(sq.fields.sizes.log_eta.size(), m.n_edges());
  EXPECT_EQ(sq.fields.frames.angle.size(), m.n_edges());
  EXPECT_EQ(sq.fields.features.edge_is_feature.size(), m.n_edges());
  EXPECT_EQ(sq.fields.features.vertex_is_corner.size(), m.n_vertices());
  EXPECT_EQ(sq.fields.cross.vertex_angle.size(), m.n_vertices());
  EXPECT_EQ(sq.surface.input_face_of.size(), m.n_faces());
  for (size_t f = nf; f < m.n_faces(); ++f) EXPECT_GE(sq.surface.input_face_of[f], 0);

  // The PL critical points of F are those of before.
  const PlCriticalCounts after = classify_pl_critical_points(m, cc_of(sq.wave));
  EXPECT_EQ(after.minima, before.minima);
  EXPECT_EQ(after.maxima, before.maxima);
  EXPECT_EQ(after.saddle_multiplicity, before.saddle_multiplicity);
  EXPECT_EQ(after.boundary_minima, before.boundary_minima);
  EXPECT_EQ(after.boundary_maxima, before.boundary_maxima);

  // An interior extremum's degree doubled; old edges that were not split
  // keep their frames.
  int doubled = 0;
  for (size_t v = 0; v < nv; ++v)
    if (m.valence(TriMesh::VertexHandle(v)) == 2u * static_cast<unsigned>(degree_before[v])) ++doubled;
  EXPECT_GE(doubled, before.minima + before.maxima);
  for (size_t e = 0; e < ne; ++e) {
    const auto h = m.halfedge_handle(m.edge_handle(static_cast<int>(e)), 0);
    if (m.from_vertex_handle(h).idx() != ends_before[e][0] || m.to_vertex_handle(h).idx() != ends_before[e][1])
      continue;
    EXPECT_EQ(sq.fields.frames.angle[e], frames_before.angle[e]) << "edge " << e;
    EXPECT_EQ(sq.fields.frames.matching[e], frames_before.matching[e]) << "edge " << e;
  }
  // New edges carry the field, X[e] along x or y, and the anisotropic sizes
  // along it.
  for (size_t e = ne; e < m.n_edges(); ++e) {
    const auto eh = m.edge_handle(static_cast<int>(e));
    const int face = m.face_handle(m.halfedge_handle(eh, 0)).idx();
    const Eigen::Vector3d x = edge_frame_x(m, sq.fields.frames, static_cast<int>(e), face);
    EXPECT_NEAR(std::max(std::abs(x[0]), std::abs(x[1])), 1.0, 1e-9) << "edge " << e;
    const bool along_x = std::abs(x[0]) > std::abs(x[1]);
    EXPECT_NEAR(std::exp(sq.fields.sizes.log_mu[e]), along_x ? 0.2 : 0.125, 1e-12) << "edge " << e;
    EXPECT_NEAR(std::exp(sq.fields.sizes.log_eta[e]), along_x ? 0.125 : 0.2, 1e-12) << "edge " << e;
  }

  // The same 40 charts, their nodes at the lattice points.
  QuasiDualComplex q = build_quasi_dual(sq.surface, sq.fields, sq.wave, MscOptions{}, quiet_context());
  expect_consistent(m, q);
  EXPECT_TRUE(q.invalid_regions.empty()) << (q.invalid_reasons.empty() ? "" : q.invalid_reasons[0]);
  EXPECT_EQ(q.charts.size(), 40u);
  for (const QuasiDualNode& n : q.nodes) {
    ASSERT_LT(static_cast<size_t>(n.vertex), nv) << "a node on a new vertex";
    const auto p = m.point(m.vertex_handle(n.vertex));
    EXPECT_NEAR(p[0] / 0.2, std::round(p[0] / 0.2), 0.05) << p;
    EXPECT_NEAR(p[1] / 0.125, std::round(p[1] / 0.125), 0.05) << p;
  }
}

TEST(LocalRefinement, RefinedFacesKeepTheComplexTheSizesAndTheFeatures) {
  Square sq = make_square();
  const TriMesh& m = sq.surface.mesh;
  const size_t nv = m.n_vertices(), ne = m.n_edges();
  const PlCriticalCounts before = classify_pl_critical_points(m, cc_of(sq.wave));
  size_t feature_edges_before = 0;
  for (uint8_t f : sq.fields.features.edge_is_feature) feature_edges_before += f;
  // The faces of the lower-left quarter, boundary included.
  std::vector<int> faces;
  for (auto fh : m.faces()) {
    const auto c = m.calc_face_centroid(fh);
    if (c[0] < 0.5 && c[1] < 0.5) faces.push_back(fh.idx());
  }
  const int split = refine_faces(sq.surface, sq.fields, sq.wave, faces, quiet_context());
  EXPECT_GT(split, static_cast<int>(faces.size()));
  EXPECT_EQ(m.n_vertices(), nv + split);
  EXPECT_EQ(sq.wave.f.size(), m.n_vertices());
  EXPECT_EQ(sq.surface.input_face_of.size(), m.n_faces());
  const PlCriticalCounts after = classify_pl_critical_points(m, cc_of(sq.wave));
  EXPECT_EQ(after.minima, before.minima);
  EXPECT_EQ(after.maxima, before.maxima);
  EXPECT_EQ(after.saddle_multiplicity, before.saddle_multiplicity);
  // Boundary edges were split into feature halves, nothing else is a feature.
  size_t feature_edges = 0;
  for (size_t e = 0; e < m.n_edges(); ++e) {
    const bool boundary = m.is_boundary(m.edge_handle(static_cast<int>(e)));
    EXPECT_EQ(sq.fields.features.edge_is_feature[e] != 0, boundary) << "edge " << e;
    feature_edges += sq.fields.features.edge_is_feature[e];
  }
  EXPECT_GT(feature_edges, feature_edges_before);
  for (size_t e = ne; e < m.n_edges(); ++e) {
    const bool along_x = frame_along_x(m, sq.fields.frames, static_cast<int>(e));
    EXPECT_NEAR(std::exp(sq.fields.sizes.log_mu[e]), along_x ? 0.2 : 0.125, 1e-12) << "edge " << e;
  }
  QuasiDualComplex q = build_quasi_dual(sq.surface, sq.fields, sq.wave, MscOptions{}, quiet_context());
  expect_consistent(m, q);
  EXPECT_TRUE(q.invalid_regions.empty()) << (q.invalid_reasons.empty() ? "" : q.invalid_reasons[0]);
  EXPECT_EQ(q.charts.size(), 40u);
  EXPECT_THROW(refine_faces(sq.surface, sq.fields, sq.wave, {static_cast<int>(m.n_faces())}, quiet_context()),
               InvalidInput);
}

// The unit square folded at right angles along y = 1/2 (a sharp edge along
// x), sizes 0.2 along x and 0.125 across it on both sides: refining the
// faces along the fold keeps every size between the two. Summing the two
// sides' frames unturned gave edges on the fold no metric across (eta = inf:
// fandisk at 5000 quads failed with a chart of infinite height).
TEST(LocalRefinement, SizesAcrossASharpFoldStayBetweenTheInputSizes) {
  TriMesh grid = make_grid(20, 20, 1.0, 1.0, true);
  for (auto v : grid.vertices()) {
    const auto p = grid.point(v);
    if (p[1] > 0.5) grid.set_point(v, TriMesh::Point(p[0], 0.5, p[1] - 0.5));
  }
  Square sq = with_axis_fields(surface_as_is(std::move(grid)));
  const TriMesh& m = sq.surface.mesh;
  sq.wave = wave_from(m, [&](int v) {
    const auto p = m.point(m.vertex_handle(v));
    return standing(kPi * p[0] / 0.2, kPi * (p[1] + p[2]) / 0.125);
  });
  std::vector<int> faces;
  for (auto fh : m.faces()) {
    const auto c = m.calc_face_centroid(fh);
    if (std::abs(c[1] - 0.5) + std::abs(c[2]) < 0.15) faces.push_back(fh.idx());
  }
  ASSERT_FALSE(faces.empty());
  const size_t ne = m.n_edges();
  refine_faces(sq.surface, sq.fields, sq.wave, faces, quiet_context());
  ASSERT_GT(m.n_edges(), ne);
  // A mean of metrics whose sizes are 0.2 and 0.125 in their planes, read in
  // the same plane, has its sizes between those.
  for (size_t e = 0; e < m.n_edges(); ++e) {
    const double mu = std::exp(sq.fields.sizes.log_mu[e]), eta = std::exp(sq.fields.sizes.log_eta[e]);
    const auto at = m.calc_edge_midpoint(m.edge_handle(static_cast<int>(e)));
    EXPECT_TRUE(mu >= 0.125 - 1e-9 && mu <= 0.2 + 1e-9) << "edge " << e << " at " << at << ": mu " << mu;
    EXPECT_TRUE(eta >= 0.125 - 1e-9 && eta <= 0.2 + 1e-9) << "edge " << e << " at " << at << ": eta " << eta;
  }
}

// A diagonal that leaves an extremum between two others needs a free
// corridor out of its star, not a pocket: every new neighbour of an interior
// extremum has a neighbour outside the extremum's old closed star (a
// centroid split would join it only to the extremum and two of its ring).
TEST(NodeStars, EveryNewSpokeLeadsOutOfTheStar) {
  Square sq = make_square();
  const TriMesh& m = sq.surface.mesh;
  const size_t nv = m.n_vertices();
  std::vector<int> kind;
  classify_pl_critical_points(m, cc_of(sq.wave), &kind);
  std::vector<std::vector<int>> closed_star(nv);
  for (size_t v = 0; v < nv; ++v) {
    const auto vh = m.vertex_handle(static_cast<int>(v));
    if ((kind[v] != -1 && kind[v] != 1) || m.is_boundary(vh)) continue;
    closed_star[v].push_back(static_cast<int>(v));
    for (auto w : m.vv_range(vh)) closed_star[v].push_back(w.idx());
  }
  split_node_stars(sq.surface, sq.fields, sq.wave, NodeStarOptions{}, quiet_context());
  int extrema = 0, spokes = 0;
  for (size_t v = 0; v < nv; ++v) {
    if (closed_star[v].empty()) continue;
    ++extrema;
    const auto& star = closed_star[v];
    for (auto w : m.vv_range(m.vertex_handle(static_cast<int>(v)))) {
      if (static_cast<size_t>(w.idx()) < nv) continue;
      ++spokes;
      bool leads_out = false;
      for (auto x : m.vv_range(w))
        if (std::find(star.begin(), star.end(), x.idx()) == star.end()) leads_out = true;
      EXPECT_TRUE(leads_out) << "new vertex " << w.idx() << " next to extremum " << v << " is a pocket";
    }
  }
  EXPECT_GT(extrema, 0);
  EXPECT_GE(spokes, 4 * extrema);
}

TEST(NodeStars, ZeroRoundsChangeNothingAndMismatchedInputIsRefused) {
  Square sq = make_square();
  const size_t nv = sq.surface.mesh.n_vertices();
  NodeStarOptions none;
  none.rounds = 0;
  EXPECT_EQ(split_node_stars(sq.surface, sq.fields, sq.wave, none, quiet_context()).split_edges, 0);
  EXPECT_EQ(sq.surface.mesh.n_vertices(), nv);
  sq.wave.f.pop_back();
  EXPECT_THROW(split_node_stars(sq.surface, sq.fields, sq.wave, NodeStarOptions{}, quiet_context()), InvalidInput);
}

}  // namespace
}  // namespace wq::test
