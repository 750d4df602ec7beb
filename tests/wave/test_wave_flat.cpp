// Analytic tests of the wave (ALGORITHM.md §5) on flat domains where eq. 16
// is exact, so the standing wave cos(pi X.p/mu) cos(pi Y.p/eta) has zero
// energy: the flat square with feature boundary and corners, an L shape, and
// a flat torus with the frame rotated by 30 degrees.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Dense>

#include "core/common/errors.h"
#include "core/wave/wave.h"
#include "wave/flat_fields.h"
#include "wave/wave_expect.h"

namespace wq {
namespace {

using test::expect_constraints_exact;
using test::expect_monotone;
using test::FlatCase;

constexpr double kMu = 0.2, kEta = 0.125;

double expected_square(const Eigen::Vector2d& p) {
  return std::cos(M_PI * p.x() / kMu) * std::cos(M_PI * p.y() / kEta);
}

// max |cc - sigma * expected| over the best sign.
template <typename F>
double max_error_up_to_sign(const FlatCase& c, const WaveResult& r, F expected) {
  double plus = 0, minus = 0;
  for (size_t v = 0; v < c.uv.size(); ++v) {
    const double e = expected(c.uv[v]);
    plus = std::max(plus, std::abs(r.cc(static_cast<int>(v)) - e));
    minus = std::max(minus, std::abs(r.cc(static_cast<int>(v)) + e));
  }
  return std::min(plus, minus);
}


TEST(WaveFlat, SquareRecoversTheStandingWave) {
  FlatCase c = test::make_flat_square(100, 0.0, kMu, kEta);
  const WaveProblem p = make_wave_problem(c.mesh, c.fields);
  ASSERT_EQ(p.num_vertices, 101 * 101);
  int corners = 0;
  for (auto k : p.kind) corners += k == WaveVertexKind::Corner;
  EXPECT_EQ(corners, 4);
  StageContext ctx;
  const WaveResult r = solve_wave(p, WaveOptions{}, ctx);
  EXPECT_LT(max_error_up_to_sign(c, r, expected_square), 1e-6);
  EXPECT_LT(r.energy(), 1e-12);
  EXPECT_LT(r.iterations, 20);
  expect_monotone(r);
  {
    const auto n = expect_constraints_exact(p, r);
    EXPECT_GT(n.features + n.corners, 0);
  }
  // Features along X and along Y are told apart by the matchings.
  int along_x = 0, along_y = 0;
  for (auto k : p.kind) {
    along_x += k == WaveVertexKind::FeatureAlongX;
    along_y += k == WaveVertexKind::FeatureAlongY;
  }
  EXPECT_EQ(along_x, 2 * 99);
  EXPECT_EQ(along_y, 2 * 99);
}

// Along x the unit square holds 1 / 0.2 = 5 chart sides (odd: corners of
// opposite signs), along y 1 / 0.125 = 8 (even: equal signs).
TEST(WaveFlat, CornerParityOfTheSquare) {
  FlatCase c = test::make_flat_square(20, 0.0, kMu, kEta);
  const WaveProblem p = make_wave_problem(c.mesh, c.fields);
  ASSERT_EQ(p.corner_lines.size(), 4u);
  for (const CornerLine& line : p.corner_lines) {
    EXPECT_EQ(p.kind[line.a], WaveVertexKind::Corner);
    EXPECT_EQ(p.kind[line.b], WaveVertexKind::Corner);
    EXPECT_EQ(line.edges.size(), 20u);
  }
  StageContext ctx;
  const WaveResult r = solve_wave(p, WaveOptions{}, ctx);
  EXPECT_EQ(r.corner_parity.lines, 4);
  EXPECT_EQ(r.corner_parity.violated, 0);
  // All corners +1: both lines along x want opposite signs.
  const std::vector<Eigen::Vector4d> flat(p.num_vertices, Eigen::Vector4d(1, 0, 0, 0));
  EXPECT_EQ(corner_parity(p, flat).violated, 2);
  // One corner flipped: its two lines.
  std::vector<Eigen::Vector4d> flipped = r.f;
  flipped[p.corner_lines[0].a] *= -1;
  EXPECT_EQ(corner_parity(p, flipped).violated, 2);
  // A line shorter than one chart side (0.45) still wants opposite signs.
  FlatCase short_x = test::make_flat_square(20, 0.0, 1 / 0.45, kEta);
  const WaveProblem q = make_wave_problem(short_x.mesh, short_x.fields);
  EXPECT_EQ(corner_parity(q, std::vector<Eigen::Vector4d>(q.num_vertices, Eigen::Vector4d(1, 0, 0, 0))).violated, 2);
  EXPECT_THROW(corner_parity(q, {}), InvalidInput);
  WaveProblem broken = q;
  broken.corner_lines[0].edges.push_back(static_cast<int>(q.edges.size()));
  EXPECT_THROW(corner_parity(broken, flat), InvalidInput);
  broken = q;
  broken.corner_lines[0].b = q.num_vertices;
  EXPECT_THROW(corner_parity(broken, flat), InvalidInput);
}

// The post-conditions: the exact wave is unit everywhere with |cc| = 1 at
// the 4 corners; a wave of amplitude 0.3 fails both.
TEST(WaveFlat, AmplitudeOfTheSquare) {
  FlatCase c = test::make_flat_square(40, 0.0, kMu, kEta);
  const WaveProblem p = make_wave_problem(c.mesh, c.fields);
  StageContext ctx;
  const WaveResult r = solve_wave(p, WaveOptions{}, ctx);
  ASSERT_EQ(r.amplitude.amplitude.size(), static_cast<size_t>(p.num_vertices));
  EXPECT_EQ(r.amplitude.unit_share, 1.0);
  for (double a : r.amplitude.amplitude) EXPECT_NEAR(a, 1.0, 1e-6);
  ASSERT_EQ(r.amplitude.corner_amplitude.size(), 4u);
  for (double a : r.amplitude.corner_amplitude) EXPECT_NEAR(a, 1.0, 1e-6);
  EXPECT_EQ(r.amplitude.weak_corners, 0);

  std::vector<Eigen::Vector4d> weak(p.num_vertices, Eigen::Vector4d(0.3, 0, 0, 0));
  const int inside = (p.num_vertices - 1) / 2;  // the middle vertex: no corner
  ASSERT_EQ(p.kind[inside], WaveVertexKind::Free);
  weak[inside] = Eigen::Vector4d(0.5, 0.5, 0.5, 0.5);
  const WaveAmplitude a = wave_amplitude(p, weak);
  EXPECT_DOUBLE_EQ(a.unit_share, 1.0 / p.num_vertices);
  EXPECT_EQ(a.weak_corners, 4);
  for (double x : a.corner_amplitude) EXPECT_DOUBLE_EQ(x, 0.3);
  EXPECT_EQ(wave_amplitude(p, weak, 0.25).weak_corners, 0);
  EXPECT_THROW(wave_amplitude(p, {}), InvalidInput);
}

TEST(WaveFlat, SquareVertexResidualSumsToTheEnergy) {
  FlatCase c = test::make_flat_square(20, 0.0, kMu, kEta);
  const WaveProblem p = make_wave_problem(c.mesh, c.fields);
  // A wave of the wrong frequency has a clear residual.
  std::vector<Eigen::Vector4d> f(p.num_vertices);
  for (int v = 0; v < p.num_vertices; ++v) {
    const double t = 1.3 * M_PI * c.uv[v].x() / kMu, s = M_PI * c.uv[v].y() / kEta;
    f[v] << std::cos(t) * std::cos(s), std::cos(t) * std::sin(s), std::sin(t) * std::cos(s),
        std::sin(t) * std::sin(s);
  }
  const WaveEnergy e = wave_energy(p, f, 0.15, 0.15);
  EXPECT_GT(e.edge, 1e-3);
  EXPECT_LT(e.norm + e.rank, 1e-20);  // rank 1 and unit by construction
  const auto res = wave_vertex_residual(p, f, 0.15, 0.15);
  double sum = 0;
  for (double x : res) sum += x;
  EXPECT_NEAR(sum, e.total(), 1e-12 * e.total());
}

TEST(WaveFlat, TorusWithRotatedFrame) {
  // Periods compatible with a frame at 30 degrees: over (1, 0) theta gains
  // 8 pi and phi -4 pi; over (0, sqrt 3) theta gains 8 pi and phi 12 pi.
  const double angle = M_PI / 6, lx = 1.0, ly = std::sqrt(3.0);
  const double mu = std::cos(angle) / 8, eta = 0.125;
  FlatCase c = test::make_flat_torus(60, 104, lx, ly, angle, mu, eta);
  const WaveProblem p = make_wave_problem(c.mesh, c.fields, c.edge_length);
  // Odd matchings occur (edges whose frame is the rotated cross).
  int odd = 0;
  for (const auto& e : p.edges) odd += (e.k0 & 1);
  EXPECT_GT(odd, 0);
  StageContext ctx;
  const WaveResult r = solve_wave(p, WaveOptions{}, ctx);
  EXPECT_LT(r.energy(), 1e-12);
  EXPECT_LT(r.iterations, 20);
  expect_monotone(r);
  // No features: the phases are free, cc = cos(A + t0) cos(B + p0) =
  // 1/2 cos(A+B + t0+p0) + 1/2 cos(A-B + t0-p0). Fit the four coefficients.
  const Eigen::Vector2d x(std::cos(angle), std::sin(angle)), y(-std::sin(angle), std::cos(angle));
  Eigen::MatrixXd basis(p.num_vertices, 4);
  Eigen::VectorXd cc(p.num_vertices);
  for (int v = 0; v < p.num_vertices; ++v) {
    const double a = M_PI * x.dot(c.uv[v]) / mu, b = M_PI * y.dot(c.uv[v]) / eta;
    basis.row(v) << std::cos(a + b), std::sin(a + b), std::cos(a - b), std::sin(a - b);
    cc[v] = r.cc(v);
  }
  const Eigen::Vector4d coef = basis.colPivHouseholderQr().solve(cc);
  EXPECT_LT((basis * coef - cc).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_NEAR(coef.head<2>().norm(), 0.5, 1e-6);
  EXPECT_NEAR(coef.tail<2>().norm(), 0.5, 1e-6);
}

TEST(WaveFlat, TorusEdgeLengthsComeFromTheParameterPlane) {
  FlatCase c = test::make_flat_torus(12, 10, 1.0, 1.0, 0.0, 0.25, 0.25);
  EXPECT_THROW(make_wave_problem(c.mesh, c.fields, std::vector<double>(3, 0.1)), InvalidInput);
  const WaveProblem p = make_wave_problem(c.mesh, c.fields, c.edge_length);
  double area = 0;
  for (double a : p.vertex_area) area += a;
  EXPECT_NEAR(area, 1.0, 1e-12);
}

TEST(WaveFlat, GaugeInvarianceOnTheSquare) {
  FlatCase c = test::make_flat_square(40, 0.0, kMu, kEta);
  StageContext ctx;
  const WaveResult base = solve_wave(make_wave_problem(c.mesh, c.fields), WaveOptions{}, ctx);
  for (unsigned seed : {3u, 17u}) {
    FieldResult changed = c.fields;
    test::randomize_gauge(c.mesh, changed, seed);
    const WaveResult r = solve_wave(make_wave_problem(c.mesh, changed), WaveOptions{}, ctx);
    double diff = 0;
    for (int v = 0; v < static_cast<int>(r.f.size()); ++v)
      diff = std::max(diff, std::abs(r.cc(v) - base.cc(v)));
    EXPECT_LT(diff, 1e-9) << "gauge seed " << seed;
  }
}

TEST(WaveFlat, GaugeInvarianceOnTheTorus) {
  const double angle = M_PI / 6;
  FlatCase c = test::make_flat_torus(30, 52, 1.0, std::sqrt(3.0), angle, std::cos(angle) / 4, 0.25);
  StageContext ctx;
  const WaveResult base =
      solve_wave(make_wave_problem(c.mesh, c.fields, c.edge_length), WaveOptions{}, ctx);
  FieldResult changed = c.fields;
  test::randomize_gauge(c.mesh, changed, 5);
  const WaveResult r =
      solve_wave(make_wave_problem(c.mesh, changed, c.edge_length), WaveOptions{}, ctx);
  double diff = 0;
  for (int v = 0; v < static_cast<int>(r.f.size()); ++v)
    diff = std::max(diff, std::abs(r.cc(v) - base.cc(v)));
  EXPECT_LT(diff, 1e-9);
}

TEST(WaveFlat, LShapeKeepsFeaturesAndHasExtremaAtAllCorners) {
  const int n = 64;
  const double size = 0.125;  // the re-entrant corner at (1/2, 1/2) is compatible
  FlatCase c = test::make_flat_grid(n, n, 1.0, 1.0, 0.0, size, size,
                                    [&](int i, int j) { return i < n / 2 || j < n / 2; });
  const WaveProblem p = make_wave_problem(c.mesh, c.fields);
  StageContext ctx;
  const WaveResult r = solve_wave(p, WaveOptions{}, ctx);
  {
    const auto n = expect_constraints_exact(p, r);
    EXPECT_GT(n.features + n.corners, 0);
  }
  int corners = 0;
  for (int v = 0; v < p.num_vertices; ++v) {
    if (p.kind[v] != WaveVertexKind::Corner) continue;
    ++corners;
    EXPECT_GT(std::abs(r.cc(v)), 0.999) << "corner at " << c.uv[v].transpose();
    // A strict extremum over its one-ring.
    bool is_max = true, is_min = true;
    for (auto w : c.mesh.vv_range(c.mesh.vertex_handle(v))) {
      if (r.cc(w.idx()) >= r.cc(v)) is_max = false;
      if (r.cc(w.idx()) <= r.cc(v)) is_min = false;
    }
    EXPECT_TRUE(is_max || is_min) << "corner at " << c.uv[v].transpose();
  }
  EXPECT_EQ(corners, 6);
  EXPECT_LT(r.energy(), 1e-12);
  EXPECT_EQ(r.corner_parity.lines, 6);
  EXPECT_EQ(r.corner_parity.violated, 0);
}

TEST(WaveFlat, SeedInitializationReachesTheSameWave) {
  FlatCase c = test::make_flat_square(40, 0.0, kMu, kEta);
  const WaveProblem p = make_wave_problem(c.mesh, c.fields);
  StageContext ctx;
  const WaveResult linear = solve_wave(p, WaveOptions{}, ctx);
  WaveOptions seeded;
  seeded.init = WaveInit::Seed;
  const WaveResult seed = solve_wave(p, seeded, ctx);
  expect_monotone(seed);
  {
    const auto n = expect_constraints_exact(p, seed);
    EXPECT_GT(n.features + n.corners, 0);
  }
  std::printf("seed init: %d iterations (%d accepted), E = %.3e, stop: %s; linear: %d iterations\n",
              seed.iterations, seed.accepted_steps, seed.energy(), seed.stop_reason.c_str(),
              linear.iterations);
  EXPECT_EQ(test::count_extrema(c.mesh, seed.f), test::count_extrema(c.mesh, linear.f));
  EXPECT_LT(seed.energy(), 1e-12);
  EXPECT_LT(max_error_up_to_sign(c, seed, expected_square), 1e-6);
}

// The strict one-ring extrema of cc as signed vertex numbers (+(v+1) max,
// -(v+1) min), and the smallest |cc| among them.
std::vector<int> signed_extrema(const TriMesh& m, const std::vector<Eigen::Vector4d>& f,
                                double* amplitude) {
  std::vector<int> out;
  *amplitude = 1e300;
  for (auto vh : m.vertices()) {
    bool is_max = true, is_min = true;
    for (auto w : m.vv_range(vh)) {
      if (f[w.idx()][0] >= f[vh.idx()][0]) is_max = false;
      if (f[w.idx()][0] <= f[vh.idx()][0]) is_min = false;
    }
    if (is_max || is_min) {
      out.push_back((is_max ? 1 : -1) * (vh.idx() + 1));
      *amplitude = std::min(*amplitude, std::abs(f[vh.idx()][0]));
    }
  }
  return out;
}

// The structure rule only ends the run: its accepted steps are those of a
// run without it, and it stops where the extrema of cc are already the
// exact wave's (same vertices, same signs, |cc| >= the amplitude floor).
TEST(WaveFlat, StructureRuleStopsOnceTheExtremaAreTheExactWaves) {
  FlatCase c = test::make_flat_square(40, 0.0, kMu, kEta);
  const WaveProblem p = make_wave_problem(c.mesh, c.fields);
  StageContext ctx;
  WaveOptions off;
  off.init = WaveInit::Seed;  // a far start, so the structure settles late
  off.stall_window = 0;
  off.structure_window = 0;
  WaveOptions on = off;
  on.structure_window = 3;
  on.structure_min_amplitude = 0.5;
  const WaveResult full = solve_wave(p, off, ctx);
  const WaveResult cut = solve_wave(p, on, ctx);
  std::printf("structure rule: %d iterations (%s, E = %.3e); without: %d (%s, E = %.3e)\n",
              cut.iterations, cut.stop_reason.c_str(), cut.energy(), full.iterations,
              full.stop_reason.c_str(), full.energy());
  ASSERT_EQ(cut.stop_reason, "wave structure settled");
  ASSERT_LT(cut.iterations, full.iterations);
  ASSERT_LE(cut.energy_history.size(), full.energy_history.size());
  for (size_t k = 0; k < cut.energy_history.size(); ++k)
    EXPECT_EQ(cut.energy_history[k], full.energy_history[k]) << "accepted step " << k;
  ASSERT_LT(max_error_up_to_sign(c, full, expected_square), 1e-6);
  double a_cut = 0, a_full = 0;
  const std::vector<int> e_cut = signed_extrema(c.mesh, cut.f, &a_cut);
  const std::vector<int> e_full = signed_extrema(c.mesh, full.f, &a_full);
  EXPECT_FALSE(e_full.empty());
  EXPECT_EQ(e_cut, e_full);
  EXPECT_GE(a_cut, on.structure_min_amplitude);
  // An amplitude floor that low extrema can never reach leaves it to the
  // other criteria.
  WaveOptions unreachable = on;
  unreachable.structure_min_amplitude = 2.0;
  EXPECT_NE(solve_wave(p, unreachable, ctx).stop_reason, "wave structure settled");
}

// Solves the 40 x 40 square from the paper's far seed with `plain` and
// with `variant`, both run to the exact wave, and checks the variant's
// result: every accepted step a decrease, the constraints exact, the exact
// wave. Returns the iterations of both.
std::pair<int, int> variant_reaches_the_exact_wave(WaveOptions plain, WaveOptions variant, const char* name) {
  FlatCase c = test::make_flat_square(40, 0.0, kMu, kEta);
  const WaveProblem p = make_wave_problem(c.mesh, c.fields);
  StageContext ctx;
  for (WaveOptions* o : {&plain, &variant}) {
    o->init = WaveInit::Seed;
    o->structure_window = 0;
  }
  const WaveResult a = solve_wave(p, plain, ctx);
  const WaveResult b = solve_wave(p, variant, ctx);
  std::printf("%s: %d iterations (%d accepted, %s); plain: %d (%d accepted, %s)\n", name, b.iterations,
              b.accepted_steps, b.stop_reason.c_str(), a.iterations, a.accepted_steps, a.stop_reason.c_str());
  expect_monotone(b);
  expect_constraints_exact(p, b);
  EXPECT_LT(b.energy(), 1e-12);
  EXPECT_LT(max_error_up_to_sign(c, b, expected_square), 1e-6);
  return {a.iterations, b.iterations};
}

// Backtracking keeps every accepted step a decrease and reaches the exact
// wave from the paper's far start, with fewer factorizations than plain LM.
TEST(WaveFlat, BacktrackingReachesTheSameWave) {
  WaveOptions plain;
  plain.backtracking_steps = 0;
  WaveOptions halving = plain;
  halving.backtracking_steps = 3;
  const auto [plain_iterations, halving_iterations] = variant_reaches_the_exact_wave(plain, halving, "backtracking");
  EXPECT_LE(halving_iterations, plain_iterations);
}

// The growing increase (WaveOptions::damping_increase_growth) reaches the
// same exact wave from the paper's seed. It saves iterations where runs of
// rejections are long (fandisk: 53 against 73); the square has none (32
// against 30).
TEST(WaveFlat, GrowingDampingIncreaseReachesTheSameWave) {
  WaveOptions growing;
  growing.damping_increase = 2;
  growing.damping_increase_growth = 2;
  variant_reaches_the_exact_wave(WaveOptions{}, growing, "growing increase");
}

TEST(WaveFlat, PgpInitializationReachesTheSameWave) {
  FlatCase c = test::make_flat_square(40, 0.0, kMu, kEta);
  const WaveProblem p = make_wave_problem(c.mesh, c.fields);
  StageContext ctx;
  WaveOptions o;
  o.init = WaveInit::Pgp;
  const WaveResult r = solve_wave(p, o, ctx);
  EXPECT_LT(r.energy(), 1e-12);
  EXPECT_LT(r.iterations, 20);
  EXPECT_LT(max_error_up_to_sign(c, r, expected_square), 1e-6);
  {
    const auto n = expect_constraints_exact(p, r);
    EXPECT_GT(n.features + n.corners, 0);
  }
}

TEST(WaveFlat, DirectResidualNoLargerThanIndirect) {
  FlatCase c = test::make_flat_square(50, 0.0, kMu, kEta);
  const WaveProblem p = make_wave_problem(c.mesh, c.fields);
  StageContext ctx;
  const WaveResult direct = solve_wave(p, WaveOptions{}, ctx);
  WaveOptions io;
  io.method = WaveMethod::Indirect;
  const WaveResult indirect = solve_wave(p, io, ctx);
  expect_monotone(indirect);
  std::printf("flat square eq. 19: direct %.3e, indirect %.3e\n", direct.energy(), indirect.energy());
  EXPECT_LE(direct.energy(), indirect.energy() + 1e-14);
  EXPECT_LT(max_error_up_to_sign(c, indirect, expected_square), 1e-6);
}

TEST(WaveFlat, ReportsProgressAndHonoursCancellation) {
  FlatCase c = test::make_flat_square(20, 0.0, kMu, kEta);
  const WaveProblem p = make_wave_problem(c.mesh, c.fields);
  int events = 0;
  double last = -1;
  bool monotone = true;
  StageContext ctx([&](const Progress& pr) {
    ++events;
    monotone = monotone && pr.fraction >= last;
    last = pr.fraction;
  }, nullptr, nullptr);
  const WaveResult r = solve_wave(p, WaveOptions{}, ctx);
  EXPECT_GE(events, r.init_iterations + r.accepted_steps);
  EXPECT_TRUE(monotone);
  EXPECT_EQ(last, 1.0);

  auto token = std::make_shared<CancelToken>();
  token->cancel();
  StageContext cancelled(nullptr, token, nullptr);
  EXPECT_THROW(solve_wave(p, WaveOptions{}, cancelled), Cancelled);
}

TEST(WaveFlat, RejectsInconsistentInput) {
  FlatCase c = test::make_flat_square(6, 0.0, kMu, kEta);
  FieldResult bad = c.fields;
  bad.sizes.log_mu.pop_back();
  EXPECT_THROW(make_wave_problem(c.mesh, bad), InvalidInput);
  bad = c.fields;
  bad.sizes.log_eta[3] = std::nan("");
  EXPECT_THROW(make_wave_problem(c.mesh, bad), InvalidInput);
  WaveOptions o;
  o.max_iterations = -1;
  StageContext ctx;
  EXPECT_THROW(solve_wave(make_wave_problem(c.mesh, c.fields), o, ctx), InvalidInput);
  o = WaveOptions{};
  o.structure_window = -1;
  EXPECT_THROW(solve_wave(make_wave_problem(c.mesh, c.fields), o, ctx), InvalidInput);
  o = WaveOptions{};
  o.backtracking_steps = -2;
  EXPECT_THROW(solve_wave(make_wave_problem(c.mesh, c.fields), o, ctx), InvalidInput);
  o = WaveOptions{};
  o.damping_increase_growth = 0.5;
  EXPECT_THROW(solve_wave(make_wave_problem(c.mesh, c.fields), o, ctx), InvalidInput);
}

}  // namespace
}  // namespace wq
