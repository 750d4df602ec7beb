// The real chain fields -> wave -> quasi-dual -> param -> quads on
// procedural meshes with known answers (ALGORITHM.md §8 "Flat-square case").
#include <gtest/gtest.h>

#include <cmath>

#include "core/field/fields.h"
#include "core/mesh/primitives.h"
#include "core/msc/quasi_dual.h"
#include "core/quad/extract.h"
#include "core/wave/wave.h"
#include "msc/msc_test_util.h"
#include "param/hand_complex.h"
#include "quad/quad_checks.h"

namespace wq {
namespace {

struct ChainOut {
  Surface surface;
  FieldResult fields;
  QuasiDualComplex complex;
  ChartParameterization param;
  QuadResult quads;
};

ChainOut run_chain(TriMesh mesh, double mu, double eta, int s) {
  ChainOut out;
  out.surface = surface_as_is(std::move(mesh));
  StageContext ctx;
  FieldOptions fo;
  fo.target_mu = mu;
  fo.target_eta = eta;
  out.fields = compute_fields(out.surface, wavequad::v1::Constraints{}, fo, ctx);
  const WaveResult wave = solve_wave(out.surface, out.fields, WaveOptions{}, ctx);
  out.complex = build_quasi_dual(out.surface, out.fields, wave, MscOptions{}, ctx);
  out.param = parameterize_charts(out.surface, out.fields, out.complex, ParamOptions{}, ctx);
  QuadOptions qo;
  qo.subdivision = s;
  out.quads = extract_quads(out.surface, out.fields, out.param, qo, ctx);
  return out;
}

// Every quad an axis-aligned a x b (or b x a) rectangle.
int count_rectangles(const QuadMesh& m, double a, double b, double tol) {
  int ok = 0;
  for (auto fh : m.faces()) {
    std::vector<Eigen::Vector3d> c;
    for (auto v : m.fv_range(fh)) c.push_back(to_eigen(m.point(v)));
    const Eigen::Vector3d d0 = c[1] - c[0], d1 = c[2] - c[1], d2 = c[3] - c[2], d3 = c[0] - c[3];
    auto axis = [&](const Eigen::Vector3d& d, double len) {
      return (std::abs(d.x()) < tol || std::abs(d.y()) < tol) && std::abs(d.norm() - len) < tol;
    };
    const bool ab = axis(d0, a) && axis(d1, b) && axis(d2, a) && axis(d3, b);
    const bool ba = axis(d0, b) && axis(d1, a) && axis(d2, b) && axis(d3, a);
    if (ab || ba) ++ok;
  }
  return ok;
}

// The quasi-dual of the analytic flat-square wave (ALGORITHM.md §5 test),
// boundary as features: msc -> param -> quads must give the exact grid.
struct AnalyticSquare {
  Surface surface;
  FieldResult fields;
  QuasiDualComplex complex;
};

AnalyticSquare analytic_square(double jitter) {
  const double mu = 0.2, eta = 0.125;
  TriMesh mesh = make_grid(40, 64, 1.0, 1.0, true);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  if (jitter > 0)
    for (auto v : mesh.vertices()) {
      if (mesh.is_boundary(v)) continue;
      auto p = mesh.point(v);
      p[0] += jitter * u(rng) / 40;
      p[1] += jitter * u(rng) / 64;
      mesh.set_point(v, p);
    }
  AnalyticSquare a;
  a.surface = surface_as_is(std::move(mesh));
  const TriMesh& m = a.surface.mesh;
  FeatureSet& fs = a.fields.features;
  fs.edge_is_feature.assign(m.n_edges(), 0);
  fs.vertex_is_feature.assign(m.n_vertices(), 0);
  fs.vertex_is_corner.assign(m.n_vertices(), 0);
  for (auto e : m.edges())
    if (m.is_boundary(e)) {
      fs.edge_is_feature[e.idx()] = 1;
      fs.vertex_is_feature[e.v0().idx()] = fs.vertex_is_feature[e.v1().idx()] = 1;
    }
  for (auto v : m.vertices()) {
    const auto p = m.point(v);
    const bool cx = std::abs(p[0]) < 1e-12 || std::abs(p[0] - 1) < 1e-12;
    const bool cy = std::abs(p[1]) < 1e-12 || std::abs(p[1] - 1) < 1e-12;
    if (cx && cy) fs.vertex_is_corner[v.idx()] = 1;
  }
  testing::set_frames(
      m, a.fields,
      [](const Eigen::Vector3d&, const Eigen::Vector3d&) { return Eigen::Vector3d(1, 0, 0); }, mu,
      eta);
  WaveResult w;
  for (auto v : m.vertices()) {
    const auto p = m.point(v);
    const double th = M_PI * p[0] / mu, ph = M_PI * p[1] / eta;
    w.f.emplace_back(std::cos(th) * std::cos(ph), std::cos(th) * std::sin(ph),
                     std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph));
  }
  w.vertex_residual.assign(m.n_vertices(), 0.0);
  StageContext ctx;
  a.complex = build_quasi_dual(a.surface, a.fields, w, MscOptions{}, ctx);
  return a;
}

TEST(Chain, AnalyticSquareWaveGivesTheExactGrid) {
  AnalyticSquare a = analytic_square(0.0);
  ASSERT_TRUE(a.complex.invalid_regions.empty());
  ASSERT_EQ(a.complex.charts.size(), 40u);
  StageContext ctx;
  const ChartParameterization p =
      parameterize_charts(a.surface, a.fields, a.complex, ParamOptions{}, ctx);
  for (int s : {1, 2}) {
    QuadOptions qo;
    qo.subdivision = s;
    const QuadResult q = extract_quads(a.surface, a.fields, p, qo, ctx);
    EXPECT_EQ(q.mesh.n_faces(), 40u * s * s);
    EXPECT_EQ(count_rectangles(q.mesh, 0.2 / s, 0.125 / s, 1e-9), 40 * s * s) << "s " << s;
  }
}

TEST(Chain, JitteredAnalyticSquareWaveGivesAWatertightMesh) {
  AnalyticSquare a = analytic_square(0.1);
  ASSERT_TRUE(a.complex.invalid_regions.empty());
  StageContext ctx;
  const ChartParameterization p =
      parameterize_charts(a.surface, a.fields, a.complex, ParamOptions{}, ctx);
  QuadOptions qo;
  qo.subdivision = 3;
  const QuadResult q = extract_quads(a.surface, a.fields, p, qo, ctx);
  EXPECT_EQ(q.mesh.n_faces(), 40u * 9);
  long chi = long(q.mesh.n_vertices()) - long(q.mesh.n_edges()) + long(q.mesh.n_faces());
  EXPECT_EQ(chi, 1);
  size_t boundary = 0;
  for (auto e : q.mesh.edges()) boundary += q.mesh.is_boundary(e) ? 1 : 0;
  EXPECT_EQ(boundary, 3u * 2 * (5 + 8));
  // Boundary vertices stay on the square's boundary.
  for (auto v : q.mesh.vertices())
    if (q.mesh.is_boundary(v)) {
      const auto pt = q.mesh.point(v);
      const double d = std::min({std::abs(pt[0]), std::abs(pt[0] - 1), std::abs(pt[1]),
                                 std::abs(pt[1] - 1)});
      EXPECT_LT(d, 1e-12);
    }
}

TEST(Chain, FlatSquareS1Gives40ExactQuads) {
  ChainOut r = run_chain(make_grid(40, 40, 1.0, 1.0, true), 0.2, 0.125, 1);
  EXPECT_EQ(r.complex.charts.size(), 40u);
  EXPECT_EQ(r.quads.mesh.n_faces(), 40u);
  EXPECT_EQ(count_rectangles(r.quads.mesh, 0.2, 0.125, 1e-9), 40);
}

// The refined square's chart sides are mesh paths that may zigzag by half a
// refined edge (0.00625 measured), and the side midpoints follow them; the
// quads are then 0.1 x 0.0625 only to within that. Exactness needs straight
// diagonals upstream (or the migrating relaxation).
TEST(Chain, FlatSquareS2Gives160NearlyExactQuads) {
  ChainOut r = run_chain(make_grid(40, 40, 1.0, 1.0, true), 0.2, 0.125, 2);
  EXPECT_EQ(r.quads.mesh.n_faces(), 160u);
  EXPECT_EQ(count_rectangles(r.quads.mesh, 0.1, 0.0625, 0.0125), 160);
  long chi = long(r.quads.mesh.n_vertices()) - long(r.quads.mesh.n_edges()) +
             long(r.quads.mesh.n_faces());
  EXPECT_EQ(chi, 1);
  // Diagnose: how far the side paths stray from straight lines.
  const TriMesh& m = r.surface.mesh;
  double worst = 0;
  for (const auto& e : r.complex.edges) {
    const auto a = to_eigen(m.point(m.vertex_handle(e.vertices.front())));
    const auto b = to_eigen(m.point(m.vertex_handle(e.vertices.back())));
    for (int v : e.vertices) {
      const auto p = to_eigen(m.point(m.vertex_handle(v)));
      const double t = (p - a).dot(b - a) / (b - a).squaredNorm();
      worst = std::max(worst, (a + t * (b - a) - p).norm());
    }
  }
  std::printf("mesh %zu vertices, side path deviation %.3g, relaxed %d\n", m.n_vertices(), worst,
              r.param.relaxation_rounds);
}

// The last resort's layout goes on through param and quads: a random wave
// on the torus whose complex has a disk that is no chart (seed 87 of the
// msc tests) comes out, subdivided, as a closed quad mesh (extract_quads
// throws unless it is manifold, oriented and of the torus's Euler
// characteristic).
TEST(Chain, SubdividedLayoutGivesAClosedQuadMesh) {
  const test::RandomTorusWave r = test::random_torus_wave(96, 48, 87);
  Surface surface = surface_as_is(r.torus.mesh);
  FieldResult fields;
  testing::set_frames(
      surface.mesh, fields,
      [](const Eigen::Vector3d& p, const Eigen::Vector3d&) { return Eigen::Vector3d(-p.y(), p.x(), 0).normalized(); },
      1.0, 1.0);
  StageContext ctx;
  const QuasiDualComplex plain = build_quasi_dual(surface, fields, r.wave, MscOptions{}, ctx);
  ASSERT_FALSE(plain.invalid_regions.empty());
  MscOptions options;
  options.subdivide_layout = true;
  const QuasiDualComplex q = build_quasi_dual(surface, fields, r.wave, options, ctx);
  ASSERT_TRUE(q.invalid_regions.empty()) << q.invalid_reasons[0];
  EXPECT_GT(q.split_sides, 0);
  const ChartParameterization param = parameterize_charts(surface, fields, q, ParamOptions{}, ctx);
  QuadOptions qo;
  qo.subdivision = 2;
  const QuadResult quads = extract_quads(surface, fields, param, qo, ctx);
  EXPECT_EQ(quads.mesh.n_faces(), 4 * param.domains.size());
  for (auto f : quads.mesh.faces()) ASSERT_EQ(quads.mesh.valence(f), 4u);
  const double worst = testing::worst_scaled_jacobian(quads.mesh);
  EXPECT_GT(worst, 0);
  std::printf("%zu charts (%zu before, %zu invalid), %d sides split, %zu quads, worst scaled Jacobian %.3f\n",
              q.charts.size(), plain.charts.size(), plain.invalid_regions.size(), q.split_sides,
              quads.mesh.n_faces(), worst);
}

}  // namespace
}  // namespace wq
