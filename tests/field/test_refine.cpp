// Refinement to the size field (ALGORITHM.md §1.4) and constraint checks.
#include <gtest/gtest.h>

#include <cmath>

#include "core/common/errors.h"
#include "core/field/field_constraints.h"
#include "core/field/fields.h"
#include "core/field/geometry.h"
#include "core/mesh/closest_point.h"
#include "core/mesh/primitives.h"
#include "core/mesh/refine.h"

namespace wq {
namespace {

double total_area(const TriMesh& m) {
  double a = 0;
  for (auto f : m.faces()) a += face_area(m, f);
  return a;
}

TEST(Refine, UnitSquareToALengthBoundKeepsAreaAndBoundary) {
  Surface s = surface_as_is(make_grid(1, 1));
  std::vector<double> max_len(s.mesh.n_edges(), 0.1 / 8);
  std::vector<uint8_t> flag(s.mesh.n_edges(), 0);
  for (auto e : s.mesh.edges()) flag[e.idx()] = s.mesh.is_boundary(e);
  std::vector<uint8_t> tag(s.mesh.n_vertices(), 0);
  tag[0] = tag[1] = 1;  // the bottom edge's ends
  StageContext ctx;
  RefineResult r = refine_to_lengths(s, max_len, flag, {&tag}, RefineOptions{}, ctx);
  EXPECT_GT(r.split_edges, 0);
  double longest = 0;
  for (auto e : s.mesh.edges()) longest = std::max(longest, s.mesh.calc_edge_length(e));
  EXPECT_LE(longest, 0.0125 + 1e-15);
  EXPECT_NEAR(total_area(s.mesh), 1.0, 1e-12);
  for (auto e : s.mesh.edges()) EXPECT_EQ(flag[e.idx()] != 0, s.mesh.is_boundary(e)) << e.idx();
  ASSERT_EQ(s.input_face_of.size(), s.mesh.n_faces());
  for (int f : s.input_face_of) EXPECT_TRUE(f == 0 || f == 1);
  for (size_t v = 4; v < s.mesh.n_vertices(); ++v) EXPECT_EQ(s.input_vertex_of[v], -1);
  for (int v = 0; v < 4; ++v) EXPECT_EQ(s.vertex_of_input[v], v);
  // The tag goes to midpoints of edges with a tagged end, never back to
  // the untagged corners.
  ASSERT_EQ(tag.size(), s.mesh.n_vertices());
  EXPECT_EQ(tag[2], 0);
  EXPECT_EQ(tag[3], 0);
  int tagged = 0;
  for (auto t : tag) tagged += t;
  EXPECT_GT(tagged, 2);
  // Each input face's pieces cover exactly its area.
  double a0 = 0;
  for (auto f : s.mesh.faces())
    if (s.input_face_of[f.idx()] == 0) a0 += face_area(s.mesh, f);
  EXPECT_NEAR(a0, 0.5, 1e-12);
}

TEST(Refine, TheVertexLimitIsEnforced) {
  Surface s = surface_as_is(make_grid(2, 2));
  std::vector<double> max_len(s.mesh.n_edges(), 1e-3);
  std::vector<uint8_t> flag;
  RefineOptions opt;
  opt.max_vertices = 500;
  StageContext ctx;
  EXPECT_THROW(refine_to_lengths(s, max_len, flag, {}, opt, ctx), LimitExceeded);
}

TEST(Refine, ComputeFieldsRefinesToTheSizeField) {
  Surface s = surface_as_is(make_grid(4, 4, 1.0, 1.0, true));
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.2;
  StageContext ctx;
  FieldResult r = compute_fields(s, {}, opt, ctx);
  EXPECT_EQ(r.vertices_before_refinement, 25);
  EXPECT_GE(r.refinement_rounds, 1);
  double worst = 0;
  for (auto e : s.mesh.edges()) {
    double bound = std::min(r.sizes.mu(e.idx()), r.sizes.eta(e.idx())) / opt.samples_per_chart_side;
    worst = std::max(worst, s.mesh.calc_edge_length(e) / bound);
  }
  EXPECT_LE(worst, 1.0 + 1e-9);
  EXPECT_EQ(r.features.feature_edge_count(), [&] {
    size_t n = 0;
    for (auto e : s.mesh.edges()) n += s.mesh.is_boundary(e);
    return n;
  }());
  EXPECT_EQ(r.features.corner_count(), 4u);
  EXPECT_EQ(r.sizes.log_mu.size(), s.mesh.n_edges());
  EXPECT_EQ(r.cross.vertex_angle.size(), s.mesh.n_vertices());
}

TEST(Constraints, BadConstraintsAreRefusedByName) {
  Surface s = surface_as_is(make_grid(5, 5));  // 36 vertices, 50 faces
  FieldOptions opt;
  opt.refine = false;
  StageContext ctx;
  auto message = [&](const wavequad::v1::Constraints& c) {
    try {
      compute_fields(s, c, opt, ctx);
    } catch (const InvalidInput& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  wavequad::v1::Constraints c;
  auto* sz = c.add_sizes();
  sz->set_size(0.1);
  sz->mutable_region()->mutable_vertices()->add_indices(3);
  sz->mutable_region()->mutable_vertices()->add_indices(9999);
  EXPECT_EQ(message(c),
            "constraints.sizes[0].region.vertices[1] = 9999 is out of range (input has 36 vertices)");
  sz->mutable_region()->mutable_vertices()->set_indices(1, 4);
  EXPECT_EQ(message(c), "accepted");
  sz->set_size_x(0.2);
  EXPECT_NE(message(c).find("constraints.sizes[0] sets both size and size_x"), std::string::npos);

  wavequad::v1::Constraints empty_region;
  empty_region.add_sizes()->set_size(0.1);
  empty_region.mutable_sizes(0)->mutable_region()->mutable_vertices();
  EXPECT_EQ(message(empty_region), "constraints.sizes[0].region.vertices is empty");

  wavequad::v1::Constraints box;
  auto* b = box.add_anisotropy();
  b->set_ratio(2.0);
  b->mutable_region()->mutable_box()->mutable_min()->set_x(5);
  b->mutable_region()->mutable_box()->mutable_max()->set_x(6);
  EXPECT_EQ(message(box), "constraints.anisotropy[0].region selects no edge of the mesh");

  wavequad::v1::Constraints feat;
  auto* e = feat.mutable_features()->add_edges();
  e->set_a(0);
  e->set_b(14);
  EXPECT_EQ(message(feat), "constraints.features.edges[0] = (0, 14) is not an edge of the mesh");
  e->set_b(1);
  auto* x = feat.mutable_features()->add_exclude_edges();
  x->set_a(1);
  x->set_b(0);
  EXPECT_NE(message(feat).find("is also constraints.features.edges[0]"), std::string::npos);

  wavequad::v1::Constraints stroke;
  stroke.add_strokes()->add_points()->set_x(0.5);
  EXPECT_NE(message(stroke).find("constraints.strokes[0] has 1 points but 0 directions"),
            std::string::npos);
  stroke.mutable_strokes(0)->add_directions();
  EXPECT_EQ(message(stroke), "constraints.strokes[0].directions[0] is zero or not finite");
  stroke.mutable_strokes(0)->mutable_directions(0)->set_x(1);
  stroke.mutable_strokes(0)->mutable_points(0)->set_z(3);
  EXPECT_NE(message(stroke).find("constraints.strokes[0].points[0] is farther than"), std::string::npos);

  wavequad::v1::Constraints faces;
  auto* fz = faces.add_sizes();
  fz->set_size(0.1);
  fz->mutable_region()->mutable_faces()->add_indices(50);
  EXPECT_EQ(message(faces), "constraints.sizes[0].region.faces[0] = 50 is out of range (input has 50 faces)");
}

TEST(Constraints, VertexRegionsSurviveRefinement) {
  Surface s = surface_as_is(make_grid(4, 4, 1.0, 1.0, true));
  wavequad::v1::Constraints c;
  auto* sz = c.add_sizes();
  sz->set_size(0.2);
  for (int v : {0, 1, 5, 6}) sz->mutable_region()->mutable_vertices()->add_indices(v);
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.8;
  opt.max_refinement_rounds = 2;
  StageContext ctx;
  FieldResult r = compute_fields(s, c, opt, ctx);
  EXPECT_GE(r.refinement_rounds, 1);
  // Near vertex 0 the edges are short enough for the 0.2 chart there.
  double near = 0;
  for (auto e : s.mesh.edges()) {
    auto h = s.mesh.halfedge_handle(e, 0);
    Eigen::Vector3d mid = 0.5 * (point(s.mesh, s.mesh.from_vertex_handle(h)) + point(s.mesh, s.mesh.to_vertex_handle(h)));
    if (mid.norm() < 0.1) near = std::max(near, s.mesh.calc_edge_length(e));
  }
  EXPECT_LE(near, 0.2 / 8 * 1.5);
}

TEST(Constraints, ASphereSmallerThanTheTrianglesSelectsTheEdgesThroughIt) {
  // An 8 x 8 grid over the unit square; the sphere round the boundary
  // vertex p = (0.25, 0) is far from every edge's midpoint (1/16 at least)
  // and meets the edges at p.
  Surface s = surface_as_is(make_grid(8, 8));
  const Eigen::Vector3d p(0.25, 0, 0);
  wavequad::v1::Constraints c;
  auto* sz = c.add_sizes();
  sz->set_size(0.01);
  auto* sphere = sz->mutable_region()->mutable_sphere();
  sphere->mutable_center()->set_x(p.x());
  sphere->set_radius(0.02);
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 1;
  ResolvedConstraints rc = resolve_constraints(c, s, opt);
  std::vector<uint8_t> in = region_edges(rc.sizes[0].region, s);
  ASSERT_EQ(in.size(), s.mesh.n_edges());
  int selected = 0;
  for (auto e : s.mesh.edges()) {
    auto h = s.mesh.halfedge_handle(e, 0);
    const Eigen::Vector3d a = point(s.mesh, s.mesh.from_vertex_handle(h)), b = point(s.mesh, s.mesh.to_vertex_handle(h));
    EXPECT_EQ(in[e.idx()] != 0, (a - p).norm() < 1e-12 || (b - p).norm() < 1e-12) << a.transpose() << " - " << b.transpose();
    selected += in[e.idx()];
  }
  EXPECT_GE(selected, 3);
  // The same for a box round p.
  wavequad::v1::Constraints boxed;
  auto* bz = boxed.add_sizes();
  bz->set_size(0.01);
  auto* box = bz->mutable_region()->mutable_box();
  box->mutable_min()->set_x(p.x() - 0.02);
  box->mutable_min()->set_y(-0.02);
  box->mutable_min()->set_z(-0.02);
  box->mutable_max()->set_x(p.x() + 0.02);
  box->mutable_max()->set_y(0.02);
  box->mutable_max()->set_z(0.02);
  EXPECT_EQ(region_edges(resolve_constraints(boxed, s, opt).sizes[0].region, s), in);

  // Refined, the mesh is finer round p than away from it.
  StageContext ctx;
  compute_fields(s, c, opt, ctx);
  double near = 0, far = 0;
  for (auto e : s.mesh.edges()) {
    auto h = s.mesh.halfedge_handle(e, 0);
    const Eigen::Vector3d a = point(s.mesh, s.mesh.from_vertex_handle(h)), b = point(s.mesh, s.mesh.to_vertex_handle(h));
    auto distance = [&](const Eigen::Vector3d& q) { return (closest_point_on_segment(q, a, b) - q).norm(); };
    if (distance(p) < 0.02) near = std::max(near, s.mesh.calc_edge_length(e));
    if (distance(Eigen::Vector3d(1, 1, 0)) < 0.1) far = std::max(far, s.mesh.calc_edge_length(e));
  }
  EXPECT_LT(near, far / 2);
}

}  // namespace
}  // namespace wq
