// ALGORITHM.md §7 tests: linear precision of Step 0, the exact flat grid,
// continuity across charts with different domains, holonomy around nodes,
// gauge invariance of the domains, and refusal of broken complexes.
#include <gtest/gtest.h>

#include <cmath>

#include "core/common/errors.h"
#include "core/param/chart_param.h"
#include "param/hand_complex.h"

namespace wq {
namespace {

using testing::HandCase;
using testing::make_cube_case;
using testing::make_grid_case;

// Largest |uv - (p - chart origin)| over all face corners of a grid case.
double grid_uv_error(const HandCase& hc, const ChartParameterization& p, int cx, double cw,
                     double ch) {
  const TriMesh& m = hc.surface.mesh;
  double err = 0;
  for (auto f : m.faces()) {
    const int c = p.face_chart[f.idx()];
    const double x0 = (c % cx) * cw, y0 = (c / cx) * ch;
    int k = 0;
    for (auto v : f.vertices()) {
      const auto q = m.point(v);
      const Eigen::Vector2d want(q[0] - x0, q[1] - y0);
      err = std::max(err, (p.face_uv[f.idx()][k] - want).norm());
      ++k;
    }
  }
  return err;
}

TEST(ChartParam, SinglePlanarChartHasLinearPrecision) {
  // One chart equal to the rectangle [0,0.2] x [0,0.125] with jittered
  // interior vertices: the mean-value map reproduces the coordinates.
  HandCase hc = make_grid_case(16, 10, 0.2, 0.125, 1, 1, 0.2, 0.125, true, 0.3);
  for (bool relax : {false, true}) {
    StageContext ctx;
    ParamOptions opt;
    opt.relax = relax;
    const ChartParameterization p =
        parameterize_charts(hc.surface, hc.fields, hc.complex, opt, ctx);
    ASSERT_EQ(p.domains.size(), 1u);
    EXPECT_NEAR(p.domains[0].width, 0.2, 1e-12);
    EXPECT_NEAR(p.domains[0].height, 0.125, 1e-12);
    EXPECT_EQ(p.chart_orientation[0], 1);
    EXPECT_LT(grid_uv_error(hc, p, 1, 0.2, 0.125), 1e-10) << "relax " << relax;
  }
}

TEST(ChartParam, FlatSquareGridIsExactAndRelaxationKeepsIt) {
  HandCase hc = make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125);
  StageContext ctx;
  const ChartParameterization p =
      parameterize_charts(hc.surface, hc.fields, hc.complex, ParamOptions{}, ctx);
  ASSERT_EQ(p.domains.size(), 40u);
  for (const auto& d : p.domains) {
    EXPECT_NEAR(d.width, 0.2, 1e-12);
    EXPECT_NEAR(d.height, 0.125, 1e-12);
  }
  EXPECT_EQ(p.relaxation_rounds, 1);
  EXPECT_FALSE(p.used_fallback);
  EXPECT_LT(grid_uv_error(hc, p, 5, 0.2, 0.125), 1e-10);
}

TEST(ChartParam, DomainsSwapWhenTheCrossRunsAcrossTheFirstSide) {
  // Cross along y with mu = 0.125: side q0q1 runs along Y, so w = eta.
  HandCase hc = make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125);
  testing::set_frames(
      hc.surface.mesh, hc.fields,
      [](const Eigen::Vector3d&, const Eigen::Vector3d&) { return Eigen::Vector3d(0, 1, 0); },
      0.125, 0.2);
  StageContext ctx;
  const ChartParameterization p =
      parameterize_charts(hc.surface, hc.fields, hc.complex, ParamOptions{}, ctx);
  for (const auto& d : p.domains) {
    EXPECT_NEAR(d.width, 0.2, 1e-12);
    EXPECT_NEAR(d.height, 0.125, 1e-12);
  }
}

TEST(ChartParam, DomainsAreGaugeInvariant) {
  HandCase hc = make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125, true, 0.2);
  StageContext ctx;
  const ChartParameterization a =
      parameterize_charts(hc.surface, hc.fields, hc.complex, ParamOptions{}, ctx);
  testing::set_frames(
      hc.surface.mesh, hc.fields,
      [](const Eigen::Vector3d&, const Eigen::Vector3d&) { return Eigen::Vector3d(1, 0, 0); },
      0.2, 0.125, /*flip_seed=*/7);
  const ChartParameterization b =
      parameterize_charts(hc.surface, hc.fields, hc.complex, ParamOptions{}, ctx);
  for (size_t c = 0; c < a.domains.size(); ++c) {
    EXPECT_NEAR(a.domains[c].width, b.domains[c].width, 1e-12);
    EXPECT_NEAR(a.domains[c].height, b.domains[c].height, 1e-12);
  }
  for (size_t f = 0; f < a.face_uv.size(); ++f)
    for (int k = 0; k < 3; ++k) EXPECT_LT((a.face_uv[f][k] - b.face_uv[f][k]).norm(), 1e-12);
}

TEST(ChartParam, CornerRelabellingGivesTheSameMap) {
  // Starting chart 0's corner list one step later rotates its domain; the
  // map must be the same map, rotated.
  HandCase hc = make_grid_case(20, 16, 0.4, 0.25, 2, 2, 0.2, 0.125, true, 0.3);
  StageContext ctx;
  ParamOptions opt;
  opt.relax = false;
  const ChartParameterization a = parameterize_charts(hc.surface, hc.fields, hc.complex, opt, ctx);
  Chart& c0 = hc.complex.charts[0];
  const Chart old = c0;
  for (int k = 0; k < 4; ++k) {
    c0.corners[k] = old.corners[(k + 1) % 4];
    c0.sides[k] = old.sides[(k + 1) % 4];
    c0.reversed[k] = old.reversed[(k + 1) % 4];
  }
  const ChartParameterization b = parameterize_charts(hc.surface, hc.fields, hc.complex, opt, ctx);
  EXPECT_NEAR(b.domains[0].width, a.domains[0].height, 1e-12);
  EXPECT_NEAR(b.domains[0].height, a.domains[0].width, 1e-12);
  // Old corner 1 is new corner 0: new (u,v) = (v_old, w_old - u_old).
  const double w = a.domains[0].width;
  for (int f : hc.complex.charts[0].faces)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d o = a.face_uv[f][k];
      EXPECT_LT((b.face_uv[f][k] - Eigen::Vector2d(o.y(), w - o.x())).norm(), 1e-12);
    }
}

TEST(ChartParam, AdjacentChartsWithDifferentDomainsAreContinuous) {
  // Two charts side by side with different sizes: the shared side must map
  // onto itself through the transition (eq. 23), before and after relaxing.
  HandCase hc = make_grid_case(24, 10, 0.4, 0.125, 2, 1, 0.2, 0.125, true, 0.25);
  const TriMesh& m = hc.surface.mesh;
  for (auto e : m.edges()) {
    const auto mid = 0.5 * (m.point(e.v0()) + m.point(e.v1()));
    if (mid[0] > 0.2 + 1e-9) {  // right chart: larger sizes
      hc.fields.sizes.log_mu[e.idx()] += std::log(1.5);
      hc.fields.sizes.log_eta[e.idx()] += std::log(1.2);
    }
  }
  for (bool relax : {false, true}) {
    StageContext ctx;
    ParamOptions opt;
    opt.relax = relax;
    const ChartParameterization p =
        parameterize_charts(hc.surface, hc.fields, hc.complex, opt, ctx);
    ASSERT_EQ(p.domains.size(), 2u);
    EXPECT_GT(std::abs(p.domains[0].width - p.domains[1].width), 0.01);
    EXPECT_GT(std::abs(p.domains[0].height - p.domains[1].height), 0.005);
    // The shared edge: the vertical one between the charts.
    int shared = -1;
    for (size_t e = 0; e < p.edge_incidence.size(); ++e)
      if (p.edge_incidence[e].chart[1] >= 0) shared = static_cast<int>(e);
    ASSERT_GE(shared, 0);
    const EdgeIncidence& inc = p.edge_incidence[shared];
    // Transitions are inverse to each other.
    for (const Eigen::Vector2d& x : {Eigen::Vector2d(0.01, 0.02), Eigen::Vector2d(0.3, -0.1)})
      EXPECT_LT((inc.to_first.apply(inc.to_second.apply(x)) - x).norm(), 1e-14);
    // Every face corner on the shared side, seen from both charts.
    double jump = 0;
    int checked = 0;
    std::vector<std::array<Eigen::Vector2d, 2>> seen(m.n_vertices());
    std::vector<std::array<bool, 2>> has(m.n_vertices(), {false, false});
    for (auto f : m.faces()) {
      const int c = p.face_chart[f.idx()];
      const int slot = c == inc.chart[0] ? 0 : 1;
      int k = 0;
      for (auto v : f.vertices()) {
        seen[v.idx()][slot] = p.face_uv[f.idx()][k++];
        has[v.idx()][slot] = true;
      }
    }
    for (size_t v = 0; v < m.n_vertices(); ++v)
      if (has[v][0] && has[v][1]) {
        jump = std::max(jump, (inc.to_first.apply(seen[v][1]) - seen[v][0]).norm());
        ++checked;
      }
    EXPECT_EQ(checked, 11);
    EXPECT_LT(jump, 1e-12) << "relax " << relax;
    // No flipped face in either chart.
    for (auto f : m.faces()) {
      const auto& q = p.face_uv[f.idx()];
      const double a = (q[1] - q[0]).x() * (q[2] - q[0]).y() - (q[1] - q[0]).y() * (q[2] - q[0]).x();
      EXPECT_GT(a, 0) << "face " << f.idx();
    }
    if (relax) {
      EXPECT_EQ(p.relaxation_rounds, 1);
      // Sliding moved the shared side's vertices off arc length: lambda
      // stays monotone and inside (0,1).
      const auto& lam = p.edge_lambda[shared];
      for (size_t i = 1; i < lam.size(); ++i) EXPECT_GT(lam[i], lam[i - 1]);
    }
  }
}

TEST(ChartParam, HolonomyIsTheIdentityAroundRegularNodes) {
  HandCase hc = make_grid_case(40, 40, 1.0, 1.0, 5, 8, 0.2, 0.125);
  StageContext ctx;
  const ChartParameterization p =
      parameterize_charts(hc.surface, hc.fields, hc.complex, ParamOptions{}, ctx);
  int interior = 0, boundary = 0;
  for (int I = 0; I <= 5; ++I)
    for (int J = 0; J <= 8; ++J) {
      const NodeHolonomy h = node_holonomy(p, I + J * 6);
      const bool inside = I > 0 && I < 5 && J > 0 && J < 8;
      EXPECT_EQ(h.closed, inside);
      if (!inside) {
        ++boundary;
        continue;
      }
      ++interior;
      EXPECT_EQ(h.valence, 4);
      EXPECT_LT((h.rigid - Eigen::Matrix2d::Identity()).norm(), 1e-15);
      EXPECT_LT((h.linear - Eigen::Matrix2d::Identity()).norm(), 1e-12);
      EXPECT_LT(h.translation.norm(), 1e-12);
    }
  EXPECT_EQ(interior, 28);
  EXPECT_EQ(boundary, 26);
}

TEST(ChartParam, HolonomyIsAQuarterTurnAroundCubeCorners) {
  HandCase hc = make_cube_case(6);
  StageContext ctx;
  const ChartParameterization p =
      parameterize_charts(hc.surface, hc.fields, hc.complex, ParamOptions{}, ctx);
  for (auto o : p.chart_orientation) EXPECT_EQ(o, 1);
  Eigen::Matrix2d r90;
  r90 << 0, -1, 1, 0;
  for (int n = 0; n < 8; ++n) {
    const NodeHolonomy h = node_holonomy(p, n);
    ASSERT_TRUE(h.closed) << "node " << n;
    EXPECT_EQ(h.valence, 3);
    const bool plus = (h.rigid - r90).norm() < 1e-15;
    const bool minus = (h.rigid - r90.transpose()).norm() < 1e-15;
    EXPECT_TRUE(plus || minus) << "node " << n << " rigid\n" << h.rigid;
    // The affine holonomy fixes the node's own position in the start chart.
    const Chart& c = p.complex.charts[h.start_chart];
    int k = 0;
    while (c.corners[k] != n) ++k;
    const ChartDomain& d = p.domains[h.start_chart];
    const Eigen::Vector2d corner((k == 1 || k == 2) ? d.width : 0, (k >= 2) ? d.height : 0);
    EXPECT_LT((h.linear * corner + h.translation - corner).norm(), 1e-12);
  }
}

TEST(ChartParam, RefusesChartsThatAreNotValid) {
  StageContext ctx;
  {
    HandCase hc = make_grid_case(10, 10, 1.0, 1.0, 2, 2, 0.5, 0.5);
    hc.complex.charts[0].corners[2] = hc.complex.charts[0].corners[0];
    EXPECT_THROW(parameterize_charts(hc.surface, hc.fields, hc.complex, ParamOptions{}, ctx),
                 NumericalFailure);
  }
  {
    HandCase hc = make_grid_case(10, 10, 1.0, 1.0, 2, 2, 0.5, 0.5);
    const int f = hc.complex.charts[1].faces.back();
    hc.complex.charts[1].faces.pop_back();
    hc.complex.face_chart[f] = -1;
    EXPECT_THROW(parameterize_charts(hc.surface, hc.fields, hc.complex, ParamOptions{}, ctx),
                 NumericalFailure);
  }
  {
    // A face moved to the neighbouring chart: the sides no longer bound it.
    HandCase hc = make_grid_case(10, 10, 1.0, 1.0, 2, 2, 0.5, 0.5);
    const int f = hc.complex.charts[0].faces.back();
    hc.complex.charts[0].faces.pop_back();
    hc.complex.charts[1].faces.push_back(f);
    hc.complex.face_chart[f] = 1;
    EXPECT_THROW(parameterize_charts(hc.surface, hc.fields, hc.complex, ParamOptions{}, ctx),
                 NumericalFailure);
  }
}

}  // namespace
}  // namespace wq
