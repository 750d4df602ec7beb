// Cross field (ALGORITHM.md §3): Poincare-Hopf, feature alignment, strokes.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <random>

#include "core/common/errors.h"
#include "core/field/cross_field.h"
#include "core/field/curvature.h"
#include "core/field/field_constraints.h"
#include "core/field/frames.h"
#include "core/field/geometry.h"
#include "core/field/tangent_space.h"
#include "core/mesh/primitives.h"

namespace wq {
namespace {

FieldResult fields_of(Surface& s, FieldOptions opt = {}, const wavequad::v1::Constraints& c = {}) {
  opt.refine = false;
  StageContext ctx;
  return compute_fields(s, c, opt, ctx);
}

TEST(CrossField, TangentSpacesCloseAndTransportIsAntisymmetric) {
  Surface s = make_surface(make_sphere(4));
  TangentSpaces ts = build_tangent_spaces(s.mesh);
  for (auto h : s.mesh.halfedges()) {
    double a = ts.transport(h.idx(), s.mesh);
    double b = ts.transport(s.mesh.opposite_halfedge_handle(h).idx(), s.mesh);
    EXPECT_NEAR(wrap_angle(a + b), 0.0, 1e-12);
  }
  // A 3D direction and its angle round-trip.
  for (int v = 0; v < 20; ++v) {
    Eigen::Vector3d d = tangent_vector(s.mesh, ts, v, 1.0);
    EXPECT_NEAR(tangent_angle(s.mesh, ts, v, d), 1.0, 1e-9);
  }
}

TEST(CrossField, PoincareHopfOnSphereAndTorus) {
  Surface sphere = make_surface(make_sphere(8));
  FieldResult r = fields_of(sphere);
  EXPECT_DOUBLE_EQ(r.cross.index_sum(), 2.0);
  EXPECT_GE(r.cross.singularities.size(), 8u);

  Surface torus = make_surface(make_torus(1.0, 0.35, 48, 16));
  FieldResult t = fields_of(torus);
  EXPECT_DOUBLE_EQ(t.cross.index_sum(), 0.0);
  // Aligned to the principal directions: no singularity at all.
  EXPECT_EQ(t.cross.singularities.size(), 0u);

  // The smoothest field (no alignment data) on the sphere: 8 of +1/4.
  FieldOptions none;
  none.min_mean_curvature_confidence = 2.0;  // never trust the curvature
  Surface s2 = make_surface(make_sphere(8));
  FieldResult e = fields_of(s2, none);
  EXPECT_DOUBLE_EQ(e.cross.index_sum(), 2.0);
  int quarter = 0;
  for (const auto& sg : e.cross.singularities) quarter += sg.index == 0.25;
  EXPECT_EQ(quarter, 8);
}

TEST(CrossField, CubeFollowsFeaturesExactlyWithSingularitiesAtCorners) {
  Surface s = make_surface(make_cube(6));
  FieldResult r = fields_of(s);
  EXPECT_DOUBLE_EQ(r.cross.index_sum(), 2.0);
  const TriMesh& m = s.mesh;
  for (auto e : m.edges()) {
    if (!r.features.edge_is_feature[e.idx()]) continue;
    EXPECT_EQ(r.frames.angle[e.idx()], 0.0);  // X[e] along the feature
    // Both feature endpoints that are not corners hold the feature direction.
    for (int side = 0; side < 2; ++side) {
      auto h = m.halfedge_handle(e, side);
      int v = m.from_vertex_handle(h).idx();
      if (r.features.vertex_is_corner[v]) continue;
      double d = 4 * (r.cross.vertex_angle[v] - r.tangents.halfedge_angle[h.idx()]);
      EXPECT_NEAR(wrap_angle(d), 0.0, 1e-12);
    }
  }
  // Flat faces between straight features: the cross is axis-aligned in 3D.
  for (auto v : m.vertices()) {
    if (r.features.vertex_is_corner[v.idx()]) continue;
    Eigen::Vector3d x = tangent_vector(m, r.tangents, v.idx(), r.cross.vertex_angle[v.idx()]);
    double best = std::max({std::abs(x[0]), std::abs(x[1]), std::abs(x[2])});
    EXPECT_GT(best, std::cos(1.0 * kPi / 180)) << "vertex " << v.idx();
  }
  for (const auto& sg : r.cross.singularities) EXPECT_EQ(sg.index, 0.25);
}

// The stroke's wanted direction at p on the unit sphere: 30 degrees up from
// the equator's tangent.
Eigen::Vector3d stroke_direction(const Eigen::Vector3d& p) {
  const double a = 30 * kPi / 180;
  Eigen::Vector3d east = Eigen::Vector3d(-p[1], p[0], 0).normalized();
  Eigen::Vector3d d = std::cos(a) * east + std::sin(a) * Eigen::Vector3d::UnitZ();
  Eigen::Vector3d n = p.normalized();
  return (d - d.dot(n) * n).normalized();
}

TEST(CrossField, AStrokeIsFollowed) {
  Surface s = make_surface(make_sphere(12));
  wavequad::v1::Constraints c;
  auto* st = c.add_strokes();
  for (int k = 0; k <= 6; ++k) {
    double phi = kPi / 2 * k / 6;
    Eigen::Vector3d p(std::cos(phi), std::sin(phi), 0), d = stroke_direction(p);
    auto* pp = st->add_points();
    pp->set_x(p[0]);
    pp->set_y(p[1]);
    pp->set_z(p[2]);
    auto* dd = st->add_directions();
    dd->set_x(d[0]);
    dd->set_y(d[1]);
    dd->set_z(d[2]);
  }
  FieldResult r = fields_of(s, {}, c);
  ResolvedConstraints rc = resolve_constraints(c, s, FieldOptions{});
  auto targets = stroke_targets(rc.strokes, s, r.tangents, 0.02);
  ASSERT_GT(targets.size(), 6u);
  std::vector<uint8_t> on_stroke(s.mesh.n_vertices(), 0);
  for (const auto& t : targets) on_stroke[t.vertex] = 1;
  // Error of the cross at v against the stroke direction there (mod 90 deg).
  auto error_deg = [&](int v) {
    Eigen::Vector3d p = s.to_unit.to_input(point(s.mesh, v));
    double want = tangent_angle(s.mesh, r.tangents, v, stroke_direction(p));
    return std::abs(wrap_angle(4 * (r.cross.vertex_angle[v] - want))) / 4 * 180 / kPi;
  };
  double worst_vertex = 0, worst_face = 0;
  for (const auto& t : targets) worst_vertex = std::max(worst_vertex, error_deg(t.vertex));
  int faces = 0;
  for (auto f : s.mesh.faces()) {
    int cnr[3];
    face_corners(s.mesh, f, cnr);
    if (!on_stroke[cnr[0]] && !on_stroke[cnr[1]] && !on_stroke[cnr[2]]) continue;
    ++faces;
    for (int k = 0; k < 3; ++k) worst_face = std::max(worst_face, error_deg(cnr[k]));
  }
  EXPECT_LT(worst_vertex, 0.5);
  EXPECT_GT(faces, 30);
  EXPECT_LT(worst_face, 2.0);
  // Without the stroke the field is elsewhere: the test can fail.
  Surface plain = make_surface(make_sphere(12));
  FieldResult q = fields_of(plain);
  double worst_plain = 0;
  for (const auto& t : targets) {
    Eigen::Vector3d p = plain.to_unit.to_input(point(plain.mesh, t.vertex));
    double want = tangent_angle(plain.mesh, q.tangents, t.vertex, stroke_direction(p));
    worst_plain = std::max(worst_plain, std::abs(wrap_angle(4 * (q.cross.vertex_angle[t.vertex] - want))) / 4 * 180 / kPi);
  }
  EXPECT_GT(worst_plain, 5.0);
}

TEST(CrossField, GaugeOfEdgeFramesAndMatchings) {
  // kappa relates the vertex representative to X[e]: rotating psi_v by a
  // quarter turn shifts kappa(v, e) by one on every incident edge.
  Surface s = make_surface(make_torus(1.0, 0.4, 24, 12));
  FieldResult r = fields_of(s);
  std::vector<double> psi = r.cross.vertex_angle;
  psi[5] += kPi / 2;
  EdgeFrames moved = r.frames;
  compute_matchings(s.mesh, r.tangents, psi, moved);
  for (auto h : s.mesh.voh_range(TriMesh::VertexHandle(5))) {
    auto e = s.mesh.edge_handle(h);
    int side = s.mesh.halfedge_handle(e, 0) == h ? 0 : 1;
    EXPECT_EQ(moved.matching[e.idx()][side], mod4(r.frames.matching[e.idx()][side] + 1));
  }
}


// The curvature fit is weighted per chart, not per input edge: the same
// bumpy ellipsoid meshed with 24^2 and 48^2 cells per cube face gives (about)
// the same field. Weighted by the input's own stiffness (~1/h^2), the finer
// mesh followed the bumps' curvature with 42 singularities against 8.
TEST(CrossField, SingularitiesDoNotDependOnTheInputResolution) {
  auto ellipsoid = [](int n) {
    TriMesh m = make_sphere(n);
    for (auto v : m.vertices()) {
      auto p = m.point(v);
      p[1] *= 0.8;
      p[2] *= 0.6;
      const double bump = 0.01 * std::sin(9 * p[0] + 1) * std::sin(11 * p[1] + 2) * std::sin(13 * p[2] + 3);
      m.set_point(v, p * (1 + bump));
    }
    return make_surface(m);
  };
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.15;
  std::vector<size_t> counts;
  for (int n : {24, 48}) {
    Surface s = ellipsoid(n);
    FieldResult r = fields_of(s, opt);
    EXPECT_DOUBLE_EQ(r.cross.index_sum(), 2.0);
    counts.push_back(r.cross.singularities.size());
    std::printf("bumpy ellipsoid n=%d: %zu vertices, %zu singularities\n", n, s.mesh.n_vertices(), counts.back());
  }
  EXPECT_LE(std::abs(double(counts[0]) - double(counts[1])), 4.0);
  for (size_t c : counts) EXPECT_LE(c, 12u);
}

// Heat flow keeps a constant tensor field as it is, and a feature line is a
// wall: the two halves of a plane cut by one keep their own tensors.
TEST(CurvatureSmoothing, KeepsConstantTensorsAndStopsAtFeatureEdges) {
  const TriMesh m = make_grid(20, 20);
  std::vector<Eigen::Matrix3d> t(m.n_vertices());
  std::vector<uint8_t> wall(m.n_edges(), 0);
  Eigen::Matrix3d left, right;
  left << 2, 0.5, 0, 0.5, -1, 0, 0, 0, 0;
  right << -3, 0, 0, 0, 1, 0, 0, 0, 0;
  for (auto v : m.vertices()) t[v.idx()] = left;
  for (const auto& c : smooth_tensors(m, t, 0.3)) EXPECT_LT((c - left).norm(), 1e-12);
  // Cut along x = 0.5: vertices left of it (and on it) hold `left`, the
  // others `right`; only the cut's own edges are flagged, so the diffusion
  // still crosses the cells that straddle it. Test it at the far columns.
  for (auto v : m.vertices()) t[v.idx()] = m.point(v)[0] <= 0.5 + 1e-9 ? left : right;
  for (auto e : m.edges()) {
    const auto a = m.point(m.from_vertex_handle(m.halfedge_handle(e, 0)));
    const auto b = m.point(m.to_vertex_handle(m.halfedge_handle(e, 0)));
    wall[e.idx()] = std::abs(a[0] - 0.5) < 1e-9 || std::abs(b[0] - 0.5) < 1e-9 ? 1 : 0;
  }
  const auto walled = smooth_tensors(m, t, 0.3, wall);
  const auto open = smooth_tensors(m, t, 0.3);
  for (auto v : m.vertices()) {
    const double x = m.point(v)[0];
    if (x < 0.3) {
      EXPECT_LT((walled[v.idx()] - left).norm(), 1e-9);
      EXPECT_GT((open[v.idx()] - left).norm(), 1e-3);
    }
    if (x > 0.7) {
      EXPECT_LT((walled[v.idx()] - right).norm(), 1e-9);
    }
  }
  EXPECT_EQ(smooth_tensors(m, t, 0.0), t);
}

// A sphere with 1 % radial noise (a third of an edge).
TriMesh noisy_sphere() {
  TriMesh m = make_sphere(64);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> noise(-0.01, 0.01);
  for (auto v : m.vertices()) m.set_point(v, m.point(v) * (1 + noise(rng)));
  return m;
}

// The noisy sphere's curvature directions are the noise's, and the field
// that follows them has 88 singularities. Smoothed over a chart, it has 14
// (a sphere needs 8).
TEST(CurvatureSmoothing, RemovesTheSingularitiesOfCurvatureNoise) {
  const TriMesh m = noisy_sphere();
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.15;
  Surface raw = make_surface(m), smoothed = make_surface(m);
  const FieldResult a = fields_of(raw, opt);
  opt.curvature_smoothing = 1.0;
  const FieldResult b = fields_of(smoothed, opt);
  std::printf("noisy sphere: %zu singularities, %zu with the curvature smoothed over a chart\n",
              a.cross.singularities.size(), b.cross.singularities.size());
  EXPECT_DOUBLE_EQ(a.cross.index_sum(), 2.0);
  EXPECT_DOUBLE_EQ(b.cross.index_sum(), 2.0);
  EXPECT_GE(a.cross.singularities.size(), 40u);
  EXPECT_LE(b.cross.singularities.size(), 20u);
}

// Coherence is 1 where the curvature asks for the same cross everywhere
// (a plane with one constant direction), near 1 on the side of a cylinder,
// whose directions are parallel, and 1 everywhere without a length.
TEST(CurvatureCoherence, IsOneForAgreeingDirections) {
  const TriMesh grid = make_grid(40, 40);
  const TangentSpaces grid_ts = build_tangent_spaces(grid);
  CurvatureField k;
  k.confidence.assign(grid.n_vertices(), 0.7);
  k.max_dir_angle.assign(grid.n_vertices(), 0.0);
  for (auto v : grid.vertices())
    k.max_dir_angle[v.idx()] = tangent_angle(grid, grid_ts, v.idx(), Eigen::Vector3d(1, 2, 0).normalized());
  // Away from the boundary: there the angle coordinates scale the boundary
  // vertices' half disks to whole ones (ALGORITHM.md §0).
  const auto flat = curvature_coherence(grid, grid_ts, k, 0.05);
  for (auto v : grid.vertices()) {
    const auto p = grid.point(v);
    if (std::min({p[0], p[1], 1 - p[0], 1 - p[1]}) > 0.3) {
      EXPECT_NEAR(flat[v.idx()], 1.0, 1e-2);
    }
  }

  const double height = 4;
  const TriMesh cyl = make_cylinder(1.0, height, 96, 96, 8);
  std::vector<uint8_t> rims(cyl.n_edges(), 0);
  for (auto e : cyl.edges()) {
    const auto a = cyl.point(cyl.from_vertex_handle(cyl.halfedge_handle(e, 0)));
    const auto b = cyl.point(cyl.to_vertex_handle(cyl.halfedge_handle(e, 0)));
    for (double z : {0.0, height}) rims[e.idx()] |= std::abs(a[2] - z) < 1e-9 && std::abs(b[2] - z) < 1e-9;
  }
  FieldOptions opt;
  const TangentSpaces ts = build_tangent_spaces(cyl);
  const CurvatureField curvature = compute_curvature(cyl, ts, opt, rims);
  const auto coherence = curvature_coherence(cyl, ts, curvature, 0.5, rims);
  double lowest = 1;
  for (auto v : cyl.vertices()) {
    const auto p = cyl.point(v);
    if (p[2] > 1 && p[2] < height - 1) lowest = std::min(lowest, coherence[v.idx()]);
  }
  std::printf("cylinder side: coherence at least %.4f over half a radius\n", lowest);
  EXPECT_GT(lowest, 0.95);
  for (double x : curvature_coherence(cyl, ts, curvature, 0.0)) EXPECT_EQ(x, 1.0);
}

// The noisy sphere: the noise's directions disagree, so
// its coherence is low, and the field that follows the curvature weighted
// by it loses most of the noise's singularities.
TEST(CurvatureCoherence, IsLowForCurvatureNoiseAndRemovesItsSingularities) {
  const TriMesh m = noisy_sphere();
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.15;
  Surface s = make_surface(m);
  const TangentSpaces ts = build_tangent_spaces(s.mesh);
  const auto coherence = curvature_coherence(s.mesh, ts, compute_curvature(s.mesh, ts, opt), 0.15);
  double mean = 0;
  for (double x : coherence) mean += x / coherence.size();
  opt.curvature_coherence = 1.0;
  const FieldResult r = fields_of(s, opt);
  std::printf("noisy sphere: mean coherence %.3f, %zu singularities with the confidence times it\n", mean,
              r.cross.singularities.size());
  EXPECT_LT(mean, 0.3);
  EXPECT_DOUBLE_EQ(r.cross.index_sum(), 2.0);
  EXPECT_LE(r.cross.singularities.size(), 20u);
}

// The fields of a small sphere refuse the options `set` gives.
void expect_refused(void (*set)(FieldOptions&)) {
  Surface s = make_surface(make_sphere(8));
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.3;
  set(opt);
  EXPECT_THROW(fields_of(s, opt), InvalidInput);
}

TEST(CurvatureCoherence, ANegativeExponentOrLengthIsRefused) {
  expect_refused([](FieldOptions& o) { o.curvature_coherence = -1; });
  expect_refused([](FieldOptions& o) {
    o.curvature_coherence = 1;
    o.curvature_coherence_length = -1;
  });
}

TEST(CurvatureSmoothing, ANegativeLengthIsRefused) {
  expect_refused([](FieldOptions& o) { o.curvature_smoothing = -1; });
}

}  // namespace
}  // namespace wq
