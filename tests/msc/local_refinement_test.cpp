// split_node_stars: the extrema's stars split 1-to-3 leave F's critical
// points, the complex and the fields where they were.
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

// The unit square, X = (1, 0), mu = 0.2, eta = 0.125, the exact standing wave.
Square make_square() {
  Square sq;
  sq.surface = surface_as_is(make_grid(40, 64, 1.0, 1.0, true));
  const TriMesh& m = sq.surface.mesh;
  sq.fields = boundary_features(m);
  sq.fields.tangents = build_tangent_spaces(m);
  sq.fields.cross.vertex_angle.resize(m.n_vertices());
  for (size_t v = 0; v < m.n_vertices(); ++v)
    sq.fields.cross.vertex_angle[v] =
        tangent_angle(m, sq.fields.tangents, static_cast<int>(v), Eigen::Vector3d::UnitX());
  sq.fields.frames = compute_edge_frames(m, sq.fields.tangents, sq.fields.cross.vertex_angle, sq.fields.features);
  sq.fields.sizes.log_mu.assign(m.n_edges(), std::log(0.2));
  sq.fields.sizes.log_eta.assign(m.n_edges(), std::log(0.2));
  sq.wave = wave_from(m, [&](int v) {
    const auto p = m.point(m.vertex_handle(v));
    return standing(kPi * p[0] / 0.2, kPi * p[1] / 0.125);
  });
  return sq;
}

std::vector<double> cc_of(const WaveResult& w) {
  std::vector<double> F(w.f.size());
  for (size_t v = 0; v < F.size(); ++v) F[v] = w.f[v][0];
  return F;
}

TEST(NodeStars, SplitsEveryExtremumStarAndKeepsTheComplex) {
  Square sq = make_square();
  const size_t nv = sq.surface.mesh.n_vertices(), ne = sq.surface.mesh.n_edges(), nf = sq.surface.mesh.n_faces();
  const PlCriticalCounts before = classify_pl_critical_points(sq.surface.mesh, cc_of(sq.wave));
  const EdgeFrames frames_before = sq.fields.frames;
  std::vector<int> degree_before(nv);
  for (size_t v = 0; v < nv; ++v) degree_before[v] = sq.surface.mesh.valence(TriMesh::VertexHandle(v));

  const NodeStarResult r = split_node_stars(sq.surface, sq.fields, sq.wave, NodeStarOptions{}, quiet_context());
  const TriMesh& m = sq.surface.mesh;
  EXPECT_GT(r.extrema, 0);
  EXPECT_EQ(m.n_vertices(), nv + r.split_faces);
  EXPECT_EQ(m.n_edges(), ne + 3 * r.split_faces);
  EXPECT_EQ(m.n_faces(), nf + 2 * r.split_faces);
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

  // An interior extremum's degree doubled; old edges keep their frames.
  int doubled = 0;
  for (size_t v = 0; v < nv; ++v)
    if (m.valence(TriMesh::VertexHandle(v)) == 2 * degree_before[v]) ++doubled;
  EXPECT_GE(doubled, before.minima + before.maxima);
  for (size_t e = 0; e < ne; ++e) {
    EXPECT_EQ(sq.fields.frames.angle[e], frames_before.angle[e]) << "edge " << e;
    EXPECT_EQ(sq.fields.frames.matching[e], frames_before.matching[e]) << "edge " << e;
  }
  // New edges carry the field: X[e] along x or y.
  for (size_t e = ne; e < m.n_edges(); ++e) {
    const auto eh = m.edge_handle(static_cast<int>(e));
    const int face = m.face_handle(m.halfedge_handle(eh, 0)).idx();
    const Eigen::Vector3d x = edge_frame_x(m, sq.fields.frames, static_cast<int>(e), face);
    EXPECT_NEAR(std::max(std::abs(x[0]), std::abs(x[1])), 1.0, 1e-9) << "edge " << e;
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

TEST(NodeStars, ZeroRoundsChangeNothingAndMismatchedInputIsRefused) {
  Square sq = make_square();
  const size_t nv = sq.surface.mesh.n_vertices();
  NodeStarOptions none;
  none.rounds = 0;
  EXPECT_EQ(split_node_stars(sq.surface, sq.fields, sq.wave, none, quiet_context()).split_faces, 0);
  EXPECT_EQ(sq.surface.mesh.n_vertices(), nv);
  sq.wave.f.pop_back();
  EXPECT_THROW(split_node_stars(sq.surface, sq.fields, sq.wave, NodeStarOptions{}, quiet_context()), InvalidInput);
}

}  // namespace
}  // namespace wq::test
