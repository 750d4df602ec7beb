// ALGORITHM.md §8 per-edge counts: one count per class of edges tied by
// opposite chart sides, from the sides' lengths against the chart domains,
// fitted to a quad-count target, and the grids they give.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/common/errors.h"
#include "core/quad/extract.h"
#include "core/quad/side_counts.h"
#include "param/hand_complex.h"

namespace wq {
namespace {

using testing::HandCase;

ChartParameterization param_of(const HandCase& hc) {
  StageContext ctx;
  return parameterize_charts(hc.surface, hc.fields, hc.complex, ParamOptions{}, ctx);
}

QuadResult extract(const HandCase& hc, const ChartParameterization& p, const SideCounts& c) {
  StageContext ctx;
  QuadOptions qo;
  qo.edge_counts = c.edge_count;
  return extract_quads(hc.surface, hc.fields, p, qo, ctx);
}

// Every quad an axis-aligned a x b rectangle (either orientation).
void expect_rectangles(const QuadMesh& m, double a, double b) {
  for (auto fh : m.faces()) {
    std::vector<Eigen::Vector3d> c;
    for (auto v : m.fv_range(fh)) c.push_back(to_eigen(m.point(v)));
    ASSERT_EQ(c.size(), 4u);
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d d = c[(k + 1) % 4] - c[k];
      const bool along_x = std::abs(d.y()) < 1e-12 && std::abs(d.norm() - a) < 1e-12;
      const bool along_y = std::abs(d.x()) < 1e-12 && std::abs(d.norm() - b) < 1e-12;
      EXPECT_TRUE(along_x || along_y) << "quad " << fh.idx() << " edge " << d.transpose();
    }
  }
}

TEST(SideCounts, ChartsTwiceTheirSizeGetTwiceTheQuadsPerSide) {
  // 0.2 x 0.125 charts whose field sizes are 0.1: the chart is 2 x 1.25
  // domains, so at s = 4 it gets 8 x 5 quads of 0.025 x 0.025.
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.1, 0.1);
  const ChartParameterization p = param_of(hc);
  const SideCounts c = side_counts(hc.surface.mesh, p, 4.0);
  EXPECT_EQ(c.quads, 40 * 8 * 5);
  const QuadResult r = extract(hc, p, c);
  EXPECT_EQ(r.mesh.n_faces(), 1600u);
  expect_rectangles(r.mesh, 0.025, 0.025);
}

TEST(SideCounts, OppositeSidesOfEveryChartAgree) {
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125, true, 0.3, 5);
  const ChartParameterization p = param_of(hc);
  const SideCounts c = side_counts(hc.surface.mesh, p, 3.0);
  for (const Chart& ch : p.complex.charts) {
    EXPECT_EQ(c.edge_count[ch.sides[0]], c.edge_count[ch.sides[2]]);
    EXPECT_EQ(c.edge_count[ch.sides[1]], c.edge_count[ch.sides[3]]);
    EXPECT_GE(c.edge_count[ch.sides[0]], 1);
  }
}

TEST(SideCounts, FitLandsOnTheClosestReachableTotal) {
  // 40 charts of 0.2 x 0.125 at sizes 0.1: the totals one scale k can give
  // are 40 round(2k) round(1.25k); the fit must find the closest of them.
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.1, 0.1);
  const ChartParameterization p = param_of(hc);
  for (int64_t target : {40, 200, 1000, 5000}) {
    const SideCounts c = fit_side_counts(hc.surface.mesh, p, target);
    EXPECT_LE(std::llabs(c.quads - target), target / 5) << "target " << target;
    // No single scale gives a total closer to the target.
    for (double scale = 0.05; scale < 60; scale *= 1.01)
      EXPECT_GE(std::llabs(side_counts(hc.surface.mesh, p, scale).quads - target),
                std::llabs(c.quads - target))
          << "target " << target << " scale " << scale;
    EXPECT_EQ(extract(hc, p, c).mesh.n_faces(), static_cast<size_t>(c.quads));
  }
  // Fewer quads than charts: every count is 1.
  EXPECT_EQ(fit_side_counts(hc.surface.mesh, p, 10).quads, 40);
}

TEST(SideCounts, FitRoundsStripsOneAtATimeBetweenTheTotalsOfOneScale) {
  // 40 charts in 5 columns of 8: a column strip moves the total by 8 times
  // its rows' count, a row strip by 5 times its columns'. One scale gives 40
  // round(2k) round(1.25k) and jumps from 1800 (9 x 5 per chart) to 2160;
  // rounding strips one at a time lands within one strip's step (45).
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.1, 0.1);
  const ChartParameterization p = param_of(hc);
  int64_t best_of_one_scale = 0;
  for (double scale = 0.05; scale < 60; scale *= 1.001) {
    const int64_t q = side_counts(hc.surface.mesh, p, scale).quads;
    if (std::llabs(q - 1980) < std::llabs(best_of_one_scale - 1980)) best_of_one_scale = q;
  }
  EXPECT_EQ(std::llabs(best_of_one_scale - 1980), 180);
  const SideCounts c = fit_side_counts(hc.surface.mesh, p, 1980);
  EXPECT_LE(std::llabs(c.quads - 1980), 45 / 2 + 1);
  const QuadResult r = extract(hc, p, c);
  EXPECT_EQ(r.mesh.n_faces(), static_cast<size_t>(c.quads));
  for (const Chart& ch : p.complex.charts) {
    EXPECT_EQ(c.edge_count[ch.sides[0]], c.edge_count[ch.sides[2]]);
    EXPECT_EQ(c.edge_count[ch.sides[1]], c.edge_count[ch.sides[3]]);
  }
}

TEST(SideCounts, UniformIsThePapersSubdivision) {
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125);
  const ChartParameterization p = param_of(hc);
  const SideCounts c = uniform_side_counts(p, 2);
  EXPECT_EQ(c.quads, 160);
  const QuadResult r = extract(hc, p, c);
  EXPECT_EQ(r.mesh.n_faces(), 160u);
  expect_rectangles(r.mesh, 0.1, 0.0625);
}

TEST(SideCounts, ExtractRefusesCountsThatDisagreeAcrossAChart) {
  HandCase hc = testing::make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125);
  const ChartParameterization p = param_of(hc);
  SideCounts c = uniform_side_counts(p, 2);
  c.edge_count[p.complex.charts[0].sides[0]] = 3;
  EXPECT_THROW(extract(hc, p, c), InvalidInput);
  c = uniform_side_counts(p, 2);
  c.edge_count.pop_back();
  EXPECT_THROW(extract(hc, p, c), InvalidInput);
  EXPECT_THROW(side_counts(hc.surface.mesh, p, 0.0), InvalidInput);
  EXPECT_THROW(fit_side_counts(hc.surface.mesh, p, 0), InvalidInput);
}

}  // namespace
}  // namespace wq
