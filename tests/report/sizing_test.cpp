// The automatic subdivision s (ALGORITHM.md 8a): the smallest s whose chart
// side holds k_s median input edges after a little refinement, larger while
// the refinement it implies would take the mesh past the vertex budget.
#include <gtest/gtest.h>

#include "core/mesh/primitives.h"
#include "core/pipeline.h"

namespace wq {
namespace {

// A unit square of 100 x 100 cells: edges of 0.01 along the axes, 10,000
// diagonals of 0.0141. At 494 quads (quad side 0.045) s = 2 makes charts of
// 0.09 whose bound 0.09 / 8 = 0.01125 every diagonal exceeds: about 10,201 +
// 2 x 10,000 vertices after refinement. s = 3 (bound 0.0169) refines nothing.
QuadSizing sizing_with_budget(double budget, int max_s = 6) {
  static const Surface square = surface_as_is(make_grid(100, 100));
  wavequad::v1::Constraints c;
  c.mutable_targets()->set_quads(494);
  SizingOptions opt;
  opt.auto_vertex_budget = budget;
  opt.max_auto_subdivision = max_s;
  return choose_sizing(square, c, wavequad::v1::RemeshOptions{}, opt);
}

TEST(Sizing, AutomaticSubdivisionIsTheSmallestThatHoldsTheSamplesWithinTheBudget) {
  EXPECT_EQ(sizing_with_budget(SizingOptions{}.auto_vertex_budget).subdivision, 2);
  EXPECT_EQ(sizing_with_budget(30300).subdivision, 2);
  EXPECT_EQ(sizing_with_budget(30100).subdivision, 3);
  EXPECT_EQ(sizing_with_budget(30100).subdivision_rule, "auto");
}

TEST(Sizing, AutomaticSubdivisionStopsGrowingOnceNothingIsRefinedOrAtItsCap) {
  // Even the unrefined square is over a budget of 5000: s stops at 3, where
  // nothing is refined, not at the cap.
  EXPECT_EQ(sizing_with_budget(5000).subdivision, 3);
  EXPECT_EQ(sizing_with_budget(5000, 2).subdivision, 2);
}

TEST(Sizing, GivenSubdivisionIgnoresTheBudget) {
  static const Surface square = surface_as_is(make_grid(100, 100));
  wavequad::v1::Constraints c;
  c.mutable_targets()->set_quads(494);
  wavequad::v1::RemeshOptions ropt;
  ropt.set_subdivision(1);
  SizingOptions opt;
  opt.auto_vertex_budget = 1000;
  const QuadSizing s = choose_sizing(square, c, ropt, opt);
  EXPECT_EQ(s.subdivision, 1);
  EXPECT_EQ(s.subdivision_rule, "given");
}

}  // namespace
}  // namespace wq
