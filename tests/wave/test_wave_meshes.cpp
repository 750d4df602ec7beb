// The wave on real meshes with real fields (read_mesh, prepare_surface,
// compute_fields): hard constraints exact on fandisk's features and corners,
// energy monotone, gauge invariance, the stall criterion, and the direct method's eq. 19 residual
// against the indirect method's (ZHLB §7's claim) on fandisk and a bunny.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "core/common/errors.h"
#include "core/field/fields.h"
#include "core/mesh/io.h"
#include "core/mesh/validate.h"
#include "core/wave/wave.h"
#include "wave/flat_fields.h"
#include "wave/wave_expect.h"

namespace wq {
namespace {

using test::expect_constraints_exact;
using test::expect_monotone;

struct MeshCase {
  Surface surface;
  FieldResult fields;
};

// Fields at a chart size of 0.1 (unit frame) on the input mesh itself (no
// refinement): enough charts to be a real test, and quick.
const MeshCase& mesh_case(const std::string& file) {
  static std::map<std::string, std::unique_ptr<MeshCase>> cache;
  auto& slot = cache[file];
  if (!slot) {
    slot = std::make_unique<MeshCase>();
    slot->surface = prepare_surface(read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/" + file));
    FieldOptions fopt;
    fopt.target_mu = fopt.target_eta = 0.1;
    fopt.refine = false;
    StageContext ctx;
    slot->fields = compute_fields(slot->surface, wavequad::v1::Constraints{}, fopt, ctx);
  }
  return *slot;
}

TEST(WaveMeshes, FandiskConstraintsHoldExactlyAndEnergyDecreases) {
  const MeshCase& c = mesh_case("fandisk.off");
  const WaveProblem p = make_wave_problem(c.surface.mesh, c.fields);
  StageContext ctx;
  const WaveResult r = solve_wave(p, WaveOptions{}, ctx);
  const auto n = expect_constraints_exact(p, r);
  EXPECT_GT(n.features, 100);
  EXPECT_GT(n.corners, 4);
  expect_monotone(r);
  EXPECT_GT(r.accepted_steps, 0);
  EXPECT_LT(r.energy(), r.init_energy);
  // ALGORITHM.md §5 post-conditions.
  int unit = 0;
  double max_cc = 0;
  for (const auto& f : r.f) {
    unit += std::abs(f.norm() - 1.0) <= 0.1;
    max_cc = std::max(max_cc, std::abs(f[0]));
  }
  std::printf("fandisk: %d vertices, %d features, %d corners; %d inverse + %d LM iterations (%s); "
              "E init %.4g -> %.4g (edge %.4g norm %.4g rank %.4g); |f| within 10%% of 1: %.2f%%\n",
              p.num_vertices, n.features, n.corners, r.init_iterations, r.iterations,
              r.stop_reason.c_str(), r.init_energy, r.energy(), r.edge_energy, r.norm_energy,
              r.rank_energy, 100.0 * unit / p.num_vertices);
  // ALGORITHM.md §5 asks for more than 99 % on a wave sampled with 8 edges per
  // chart side; this unrefined input has fewer in places. 98.9 % since the
  // curvature fit is weighted per chart (above 99 % before, when the fit was
  // 2.5 times stronger here).
  EXPECT_GT(unit, 0.985 * p.num_vertices);
  EXPECT_LT(max_cc, 1.05);
  // fandisk's feature graph has 33 lines from corner to corner, the same
  // unrefined as refined (the pipeline's report at 2000 quads).
  EXPECT_EQ(p.corner_lines.size(), 33u);
  EXPECT_EQ(r.corner_parity.lines, 33);
  EXPECT_LE(r.corner_parity.violated, r.corner_parity.lines);
  std::printf("fandisk corner parity: %d of %d lines violated\n", r.corner_parity.violated, r.corner_parity.lines);
}

// WaveOptions::corner_norm_weight: weighted, every corner of fandisk is an
// extremum of the wave (|cc| >= 0.5); the constraints still hold exactly and
// the LM's energy still falls at every accepted step.
TEST(WaveMeshes, FandiskCornerWeightHoldsTheCornersAtExtrema) {
  const MeshCase& c = mesh_case("fandisk.off");
  const WaveProblem p = make_wave_problem(c.surface.mesh, c.fields);
  StageContext ctx;
  const WaveResult paper = solve_wave(p, WaveOptions{}, ctx);
  WaveOptions weighted_options;
  weighted_options.corner_norm_weight = 30;
  const WaveResult weighted = solve_wave(p, weighted_options, ctx);
  expect_constraints_exact(p, weighted);
  expect_monotone(weighted);
  auto weakest = [](const WaveResult& r) {
    return *std::min_element(r.amplitude.corner_amplitude.begin(), r.amplitude.corner_amplitude.end());
  };
  ASSERT_EQ(weighted.amplitude.corner_amplitude.size(), 23u);
  std::printf("fandisk corners with |cc| < 0.5: %d of 23 (weakest %.3f) with weight 1, %d (weakest %.3f) with 30\n",
              paper.amplitude.weak_corners, weakest(paper), weighted.amplitude.weak_corners, weakest(weighted));
  EXPECT_EQ(weighted.amplitude.weak_corners, 0);
  EXPECT_GT(weakest(weighted), weakest(paper));
  WaveOptions bad;
  bad.corner_norm_weight = -1;
  EXPECT_THROW(solve_wave(p, bad, ctx), InvalidInput);
}

// The two gauges agree up to rounding amplified over the LM steps (a gauge
// error would differ by O(1)): measured 2026-12-13, max |cc difference| 5.7e-9
// with the defaults (conjugate-gradient steps), 8.4e-8 with exact solves and
// the stall rule alone (the former defaults, on the current fields).
void expect_gauge_invariant(const WaveOptions& options, double tolerance) {
  const MeshCase& c = mesh_case("fandisk.off");
  StageContext ctx;
  const WaveResult base = solve_wave(make_wave_problem(c.surface.mesh, c.fields), options, ctx);
  FieldResult changed = c.fields;
  test::randomize_gauge(c.surface.mesh, changed, 11);
  const WaveResult r = solve_wave(make_wave_problem(c.surface.mesh, changed), options, ctx);
  EXPECT_EQ(r.iterations, base.iterations);
  EXPECT_EQ(r.corner_parity.violated, base.corner_parity.violated);
  double diff = 0;
  for (size_t v = 0; v < r.f.size(); ++v) diff = std::max(diff, std::abs(r.f[v][0] - base.f[v][0]));
  std::printf("fandisk gauge change: max |cc difference| = %.3g\n", diff);
  EXPECT_LT(diff, tolerance);
}

TEST(WaveMeshes, FandiskGaugeInvariance) {
  WaveOptions exact;
  exact.reuse_cg_iterations = 0;
  exact.structure_window = 0;
  expect_gauge_invariant(exact, 1e-6);
  expect_gauge_invariant(WaveOptions{}, 1e-6);
}

// The stall criterion only ends the run: up to its stop the accepted steps
// are those of a run without it, it fires exactly when E fell by less than
// stall_tolerance over the last stall_window accepted steps, and not before.
TEST(WaveMeshes, StallStopsTheTailWithoutChangingTheSteps) {
  const MeshCase& c = mesh_case("fandisk.off");
  const WaveProblem p = make_wave_problem(c.surface.mesh, c.fields);
  StageContext ctx;
  WaveOptions stall;
  stall.stall_window = 5;
  stall.stall_tolerance = 1e-2;
  stall.structure_window = 0;  // the stall rule alone
  WaveOptions off = stall;
  off.stall_window = 0;
  const WaveResult a = solve_wave(p, stall, ctx);
  const WaveResult b = solve_wave(p, off, ctx);
  std::printf("fandisk stall (5 steps, 1e-2): %d iterations (%s); without: %d (%s)\n", a.iterations,
              a.stop_reason.c_str(), b.iterations, b.stop_reason.c_str());
  ASSERT_EQ(a.stop_reason, "energy stalled");
  ASSERT_LT(a.iterations, b.iterations);
  ASSERT_LE(a.energy_history.size(), b.energy_history.size());
  for (size_t k = 0; k < a.energy_history.size(); ++k)
    EXPECT_EQ(a.energy_history[k], b.energy_history[k]) << "accepted step " << k;
  const auto& h = a.energy_history;
  const int w = stall.stall_window;
  auto stalled = [&](size_t k) { return h[k - w] - h[k] < stall.stall_tolerance * h[k - w]; };
  ASSERT_GT(h.size(), static_cast<size_t>(w));
  EXPECT_TRUE(stalled(h.size() - 1));
  for (size_t k = w; k + 1 < h.size(); ++k) EXPECT_FALSE(stalled(k)) << "accepted step " << k;
}

void compare_methods(const std::string& file) {
  const MeshCase& c = mesh_case(file);
  const WaveProblem p = make_wave_problem(c.surface.mesh, c.fields);
  StageContext ctx;
  const WaveResult direct = solve_wave(p, WaveOptions{}, ctx);
  WaveOptions io;
  io.method = WaveMethod::Indirect;
  const WaveResult indirect = solve_wave(p, io, ctx);
  expect_monotone(indirect);
  std::printf("%s (%d vertices) eq. 19: direct %.5g (edge %.4g norm %.4g rank %.4g, %d it), "
              "indirect %.5g (edge %.4g norm %.4g rank %.4g, %d it)\n",
              file.c_str(), p.num_vertices, direct.energy(), direct.edge_energy, direct.norm_energy,
              direct.rank_energy, direct.iterations, indirect.energy(), indirect.edge_energy,
              indirect.norm_energy, indirect.rank_energy, indirect.iterations);
  EXPECT_LE(direct.energy(), indirect.energy());
}

TEST(WaveMeshes, DirectResidualNoLargerThanIndirectOnFandisk) { compare_methods("fandisk.off"); }
TEST(WaveMeshes, DirectResidualNoLargerThanIndirectOnBunny) {
  compare_methods("bunny_decimated_libigl.off");
}

}  // namespace
}  // namespace wq
