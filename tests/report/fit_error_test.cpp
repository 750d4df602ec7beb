// Fit error (paper §7) on flat grids whose quads match, or miss, the target
// ratio, with the field stored in every gauge the edges allow.
#include <gtest/gtest.h>

#include <cmath>

#include "core/mesh/primitives.h"
#include "core/report/fit_error.h"
#include "report_test_meshes.h"

namespace wq {
namespace {

// Frames with X along +-x or +-y per edge (psi in [0, pi/2) from the edge),
// and mu along X: size_x where X is horizontal, size_y where it is vertical.
FieldResult flat_field(const TriMesh& m, double size_x, double size_y) {
  FieldResult f;
  const size_t ne = m.n_edges();
  f.frames.angle.resize(ne);
  f.sizes.log_mu.resize(ne);
  f.sizes.log_eta.resize(ne);
  for (auto e : m.edges()) {
    const auto h = m.halfedge_handle(e, 0);
    const auto d = m.point(m.to_vertex_handle(h)) - m.point(m.from_vertex_handle(h));
    const double alpha = std::atan2(d[1], d[0]);
    double psi = std::fmod(-alpha, M_PI / 2);
    if (psi < 0) psi += M_PI / 2;
    const long k = std::lround((alpha + psi) / (M_PI / 2));
    const bool x_vertical = (k % 2) != 0;
    f.frames.angle[e.idx()] = psi;
    f.sizes.log_mu[e.idx()] = std::log(x_vertical ? size_y : size_x);
    f.sizes.log_eta[e.idx()] = std::log(x_vertical ? size_x : size_y);
  }
  return f;
}

TEST(FitError, TargetSizeAlongTheFieldDirections) {
  const Surface s = surface_as_is(make_tri_grid(4, 4, 1.0, 1.0));
  const FieldResult f = flat_field(s.mesh, 0.4, 0.1);
  for (int face : {0, 5, 31}) {
    EXPECT_NEAR(target_size_along(s, f, face, Eigen::Vector3d(1, 0, 0)), 0.4, 1e-12);
    EXPECT_NEAR(target_size_along(s, f, face, Eigen::Vector3d(0, -1, 0)), 0.1, 1e-12);
  }
}

TEST(FitError, RegularGridMatchingTheTargetRatioHasZeroError) {
  // Quads 0.5 x 0.25 (ratio 2) on a field asking for mu / eta = 0.6 / 0.3.
  const Surface s = surface_as_is(make_tri_grid(6, 6, 2.0, 2.0, 0.0));
  const FieldResult f = flat_field(s.mesh, 0.6, 0.3);
  const QuadMesh quads = make_quad_grid(4, 8, 2.0, 2.0);
  FitErrorInputs in;
  in.quads = &quads;
  in.surface = &s;
  in.fields = &f;
  const auto errors = quad_fit_errors(in);
  ASSERT_EQ(errors.size(), 32u);
  for (double e : errors) EXPECT_NEAR(e, 0.0, 1e-12);
  const auto r = summarize_fit_errors(errors);
  EXPECT_EQ(r.quads(), 32u);
  EXPECT_NEAR(r.error().median(), 0.0, 1e-12);
  EXPECT_NEAR(r.error().p90(), 0.0, 1e-12);
  EXPECT_EQ(r.hist().counts(20), 32u);  // the bin [0, 0.05)

  // The chart's s axis decides which pair is A_q's numerator: s along y gives
  // A = 0.25 / 0.5 and B = 0.3 / 0.6, still 0.
  ChartParameterization param;
  param.face_chart.assign(s.mesh.n_faces(), 0);
  param.face_uv.resize(s.mesh.n_faces());
  for (auto fh : s.mesh.faces()) {
    int k = 0;
    for (auto v : fh.vertices()) {
      const auto p = s.mesh.point(v);
      param.face_uv[fh.idx()][k++] = Eigen::Vector2d(p[1], p[0]);
    }
  }
  const std::vector<int> quad_chart(quads.n_faces(), 0);
  in.param = &param;
  in.quad_chart = &quad_chart;
  for (double e : quad_fit_errors(in)) EXPECT_NEAR(e, 0.0, 1e-12);
}

TEST(FitError, SquareQuadsOnAnAnisotropicTargetMissIt) {
  const Surface s = surface_as_is(make_tri_grid(5, 5, 1.0, 1.0));
  const FieldResult f = flat_field(s.mesh, 0.2, 0.1);  // ratio 2
  const QuadMesh quads = make_quad_grid(4, 4, 1.0, 1.0);  // ratio 1
  FitErrorInputs in;
  in.quads = &quads;
  in.surface = &s;
  in.fields = &f;
  // s = the quads' first edge (along x): A = 1, B = 2.
  for (double e : quad_fit_errors(in)) EXPECT_NEAR(e, -0.5, 1e-12);

  // s along y through the chart: A = 1, B = 1/2.
  ChartParameterization param;
  param.face_chart.assign(s.mesh.n_faces(), 0);
  param.face_uv.resize(s.mesh.n_faces());
  for (auto fh : s.mesh.faces()) {
    int k = 0;
    for (auto v : fh.vertices()) {
      const auto p = s.mesh.point(v);
      param.face_uv[fh.idx()][k++] = Eigen::Vector2d(-p[1], p[0]);
    }
  }
  const std::vector<int> quad_chart(quads.n_faces(), 0);
  in.param = &param;
  in.quad_chart = &quad_chart;
  const auto errors = quad_fit_errors(in);
  for (double e : errors) EXPECT_NEAR(e, 1.0, 1e-12);
  const auto r = summarize_fit_errors(errors);
  EXPECT_EQ(r.hist().above(), 0u);
  EXPECT_EQ(r.hist().counts(39), 16u);  // 1.0 is the last bin's upper edge
}

TEST(FitError, RefusesAFieldOfTheWrongSize) {
  const Surface s = surface_as_is(make_tri_grid(2, 2, 1.0, 1.0));
  FieldResult f = flat_field(s.mesh, 0.2, 0.1);
  f.sizes.log_mu.pop_back();
  const QuadMesh quads = make_quad_grid(2, 2, 1.0, 1.0);
  FitErrorInputs in;
  in.quads = &quads;
  in.surface = &s;
  in.fields = &f;
  EXPECT_ANY_THROW(quad_fit_errors(in));
}

}  // namespace
}  // namespace wq
