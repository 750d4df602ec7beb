// The cross field must not depend on the refinement (issue 3): refinement
// splits the flat faces of the input, so curvature and the alignment weight
// have to come from the input mesh, carried to the new vertices.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "core/common/errors.h"
#include "core/field/curvature.h"
#include "core/field/geometry.h"
#include "core/field/fields.h"
#include "core/field/tangent_space.h"
#include "core/mesh/io.h"
#include "core/mesh/primitives.h"
#include "core/mesh/refine.h"
#include "core/mesh/validate.h"

namespace wq {
namespace {

FieldResult fields_of(Surface& s, FieldOptions opt, bool refine) {
  opt.refine = refine;
  StageContext ctx;
  return compute_fields(s, {}, opt, ctx);
}

TEST(FieldRefinement, SplitEndsNameTheEdgeEveryNewVertexSplit) {
  Surface s = surface_as_is(make_grid(2, 2));
  const size_t nv0 = s.mesh.n_vertices();
  std::vector<double> max_len(s.mesh.n_edges(), 0.05);
  std::vector<uint8_t> flag(s.mesh.n_edges(), 0);
  StageContext ctx;
  RefineOptions ro;
  ro.flip_for_quality = false;  // flips would move the midpoints off their edges' lines
  RefineResult r = refine_to_lengths(s, max_len, flag, {}, ro, ctx);
  ASSERT_EQ(r.split_ends.size(), s.mesh.n_vertices() - nv0);
  for (size_t i = 0; i < r.split_ends.size(); ++i) {
    auto [a, b] = r.split_ends[i];
    ASSERT_LT(static_cast<size_t>(std::max(a, b)), nv0 + i);  // ends exist before the split
    auto mid = 0.5 * (s.mesh.point(TriMesh::VertexHandle(a)) + s.mesh.point(TriMesh::VertexHandle(b)));
    EXPECT_LT((mid - s.mesh.point(TriMesh::VertexHandle(int(nv0 + i)))).norm(), 1e-14) << i;
  }
}

TEST(FieldRefinement, CarriedTensorsInterpolateLinearly) {
  // A tensor field linear in position is reproduced exactly at midpoints.
  Surface s = surface_as_is(make_grid(3, 3));
  auto field = [](const OpenMesh::Vec3d& p) {
    Eigen::Matrix3d t;
    t << p[0], p[1], 0, p[1], 2 * p[0] - p[1], 0, 0, 0, 1;
    return t;
  };
  std::vector<Eigen::Matrix3d> tensors;
  for (auto v : s.mesh.vertices()) tensors.push_back(field(s.mesh.point(v)));
  std::vector<double> max_len(s.mesh.n_edges(), 0.1);
  std::vector<uint8_t> flag(s.mesh.n_edges(), 0);
  StageContext ctx;
  RefineResult r = refine_to_lengths(s, max_len, flag, {}, RefineOptions{}, ctx);
  carry_tensors(tensors, r.split_ends);
  ASSERT_EQ(tensors.size(), s.mesh.n_vertices());
  for (auto v : s.mesh.vertices())
    EXPECT_LT((tensors[v.idx()] - field(s.mesh.point(v))).norm(), 1e-12) << v.idx();
  std::vector<std::array<int, 2>> bad = {{0, static_cast<int>(tensors.size())}};
  EXPECT_THROW(carry_tensors(tensors, bad), InvalidInput);
}

TEST(FieldRefinement, CylinderPrincipalDirectionsAndCurvature) {
  // ALGORITHM.md §3 test: k_max ~ 1/R along the circumference, the axis the
  // minimum direction, confident away from the caps.
  const double R = 0.5;
  Surface s = surface_as_is(make_cylinder(R, 2.0, 64, 40, 4));
  TangentSpaces ts = build_tangent_spaces(s.mesh);
  CurvatureField k = compute_curvature(s.mesh, ts, FieldOptions{});
  int checked = 0;
  for (auto v : s.mesh.vertices()) {
    auto p = s.mesh.point(v);
    if (p[2] < 0.4 || p[2] > 1.6 || std::abs(std::hypot(p[0], p[1]) - R) > 1e-9) continue;
    ++checked;
    EXPECT_NEAR(std::abs(k.k_max[v.idx()]) * R, 1.0, 0.05) << v.idx();
    EXPECT_NEAR(k.k_min[v.idx()], 0.0, 0.05 / R) << v.idx();
    // The max direction is horizontal (around the axis).
    Eigen::Vector3d d = tangent_vector(s.mesh, ts, v.idx(), k.max_dir_angle[v.idx()]);
    EXPECT_LT(std::abs(d.normalized()[2]), 0.05) << v.idx();
    EXPECT_GT(k.confidence[v.idx()], 0.5) << v.idx();
  }
  EXPECT_GT(checked, 100);
}

TEST(FieldRefinement, RefinedTorusKeepsItsPrincipalDirections) {
  // The refined vertices sit on flat pieces of the input's faces; their
  // curvature must still be the torus's: k_max = 1/r around the tube, and
  // the max direction across the parallels.
  const double R = 1.0, r = 0.35;
  Surface s = surface_as_is(make_torus(R, r, 48, 16));
  const size_t nv0 = s.mesh.n_vertices();
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.5;  // edges of ~0.13 to at most 0.0625
  StageContext ctx;
  FieldResult f = compute_fields(s, {}, opt, ctx);
  ASSERT_GE(f.refinement_rounds, 1);
  ASSERT_GT(s.mesh.n_vertices(), 4 * nv0);
  int bad_direction = 0, bad_curvature = 0, n = 0;
  for (auto v : s.mesh.vertices()) {
    auto p = s.mesh.point(v);
    Eigen::Vector3d parallel(-p[1], p[0], 0);
    Eigen::Vector3d d = tangent_vector(s.mesh, f.tangents, v.idx(), f.curvature.max_dir_angle[v.idx()]);
    ++n;
    bad_direction += std::abs(d.normalized().dot(parallel.normalized())) > 0.2;
    bad_curvature += std::abs(std::abs(f.curvature.k_max[v.idx()]) * r - 1) > 0.15;
  }
  EXPECT_EQ(bad_direction, 0) << "of " << n;
  EXPECT_EQ(bad_curvature, 0) << "of " << n;
}

// Refinement halves edges until they are shorter than target / 8; the
// target here asks for about 4x the vertices.
void expect_same_singularities(TriMesh mesh, double target, int tolerance, const char* name) {
  Surface coarse = make_surface(mesh);
  Surface fine = make_surface(mesh);
  FieldOptions opt;
  opt.target_mu = opt.target_eta = target;
  FieldResult a = fields_of(coarse, opt, false);
  FieldResult b = fields_of(fine, opt, true);
  ASSERT_GE(b.refinement_rounds, 1) << name;
  ASSERT_GT(fine.mesh.n_vertices(), 2 * coarse.mesh.n_vertices()) << name;
  EXPECT_DOUBLE_EQ(a.cross.index_sum(), b.cross.index_sum()) << name;
  EXPECT_LE(std::abs(double(a.cross.singularities.size()) - double(b.cross.singularities.size())),
            tolerance)
      << name << ": " << a.cross.singularities.size() << " singularities on "
      << coarse.mesh.n_vertices() << " vertices, " << b.cross.singularities.size() << " on "
      << fine.mesh.n_vertices();
  std::printf("%s: %zu singularities on %zu vertices, %zu on %zu\n", name,
              a.cross.singularities.size(), coarse.mesh.n_vertices(),
              b.cross.singularities.size(), fine.mesh.n_vertices());
}

TEST(FieldRefinement, TorusStaysFreeOfSingularities) {
  Surface s = make_surface(make_torus(1.0, 0.35, 48, 16));
  double h = 0;
  for (auto e : s.mesh.edges()) h = std::max(h, s.mesh.calc_edge_length(e));
  expect_same_singularities(make_torus(1.0, 0.35, 48, 16), 8 * h / 2.5, 0, "torus");
}

TEST(FieldRefinement, SphereKeepsItsSingularities) {
  Surface s = make_surface(make_sphere(8));
  double h = 0;
  for (auto e : s.mesh.edges()) h = std::max(h, s.mesh.calc_edge_length(e));
  expect_same_singularities(make_sphere(8), 8 * h / 2.5, 2, "sphere");
}

// Fandisk at the pipeline's 2000 quads with chart sizes of 4 and 8 quads:
// different refinements of one geometry, (nearly) one field.
TEST(FieldRefinement, FandiskSingularitiesDoNotMultiplyUnderRefinement) {
  std::vector<size_t> counts, vertices;
  for (double subdivision : {8.0, 4.0}) {
    Surface s = prepare_surface(read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/fandisk.off"));
    FieldOptions opt;
    opt.subdivision = subdivision;
    wavequad::v1::Constraints c;
    c.mutable_targets()->set_quads(2000);
    apply_targets(c, s, opt);
    StageContext ctx;
    FieldResult r = compute_fields(s, c, opt, ctx);
    counts.push_back(r.cross.singularities.size());
    vertices.push_back(s.mesh.n_vertices());
    std::printf("fandisk s=%g: %zu singularities, %d -> %zu vertices\n", subdivision,
                counts.back(), r.vertices_before_refinement, vertices.back());
  }
  ASSERT_GT(vertices[1], 2 * vertices[0]);  // the two really differ in refinement
  EXPECT_LE(std::abs(double(counts[0]) - double(counts[1])), 4.0);
  for (size_t n : counts) EXPECT_LE(n, 34u);
}

// ALGORITHM.md §1.4: after a round that split at most 10 % of the edges the
// fields are solved once more and the refinement stops. On fandisk (charts of
// 0.09, as at 2000 quads) that saves the rounds that split a few hundred
// edges each, and leaves almost every edge within its bound: 2268 of 136K
// edges (1.7 %) too long, 4 by more than 1.5 times, at 95 % of the
// exhaustive refinement's vertices.
TEST(FieldRefinement, FewSplitsEndTheRefinement) {
  const Surface input = prepare_surface(read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/fandisk.off"));
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.09;
  auto too_long = [&](const Surface& s, const FieldResult& f, double factor) {
    size_t n = 0;
    for (auto e : s.mesh.edges())
      n += s.mesh.calc_edge_length(e) >
           factor * std::min(f.sizes.mu(e.idx()), f.sizes.eta(e.idx())) / opt.samples_per_chart_side;
    return n;
  };
  Surface stopped = input;
  const FieldResult a = fields_of(stopped, opt, true);
  FieldOptions exhaustive_opt = opt;
  exhaustive_opt.refine_again_split_fraction = 0;
  Surface exhaustive = input;
  const FieldResult b = fields_of(exhaustive, exhaustive_opt, true);
  std::printf("fandisk: %d rounds, %zu vertices, %zu edges too long; exhaustive %d rounds, %zu vertices, %zu\n",
              a.refinement_rounds, stopped.mesh.n_vertices(), too_long(stopped, a, 1.0), b.refinement_rounds,
              exhaustive.mesh.n_vertices(), too_long(exhaustive, b, 1.0));
  EXPECT_LT(a.refinement_rounds, b.refinement_rounds);
  EXPECT_LE(double(too_long(stopped, a, 1.0)), 0.025 * double(stopped.mesh.n_edges()));
  EXPECT_LE(double(too_long(stopped, a, 1.5)), 1e-4 * double(stopped.mesh.n_edges()));
  EXPECT_GT(double(stopped.mesh.n_vertices()), 0.9 * double(exhaustive.mesh.n_vertices()));

  FieldOptions bad = opt;
  bad.refine_again_split_fraction = 1.5;
  Surface s = input;
  EXPECT_THROW(fields_of(s, bad, true), InvalidInput);
}

}  // namespace
}  // namespace wq
