// The chart repair of paper §8 is bounded: block.off at 2000 quads leaves
// charts that are not 4-sided disks, and a repair that shrinks the sizes
// there to a fifth refines the surface past its first round's vertices.
// The remesh fails instead, naming the regions, with the surface never past
// the growth cap.
#include <gtest/gtest.h>

#include <cmath>

#include "core/common/errors.h"
#include "core/field/dump.h"
#include "core/mesh/io.h"
#include "core/msc/dump.h"
#include "core/msc/quasi_dual.h"
#include "core/pipeline.h"
#include "core/wave/dump.h"

namespace wq {
namespace {

TEST(ChartRepair, RefinementPastTheGrowthCapFailsNamingTheRegions) {
  const PolygonSoup input = read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/block.off");
  wavequad::v1::Constraints c;
  c.mutable_targets()->set_quads(2000);
  wavequad::v1::RemeshOptions options;
  options.set_chart_repair_growth(1.0);
  PipelineOptions pipeline;
  pipeline.repair_shrink = 0.2;
  StageContext ctx;
  PipelineArtifacts art;
  std::string what;
  try {
    remesh(input, c, options, ctx, pipeline, &art);
    FAIL() << "block.off at 2000 quads gave valid charts: this test needs another failing case";
  } catch (const NumericalFailure& e) {
    what = e.what();
    EXPECT_NE(what.find("give no valid quad chart"), std::string::npos) << what;
    EXPECT_NE(what.find("would refine the surface past"), std::string::npos) << what;
    EXPECT_NE(what.find("(1 times the first round's, the chart repair growth limit)"), std::string::npos) << what;
    EXPECT_NE(what.find("in input units"), std::string::npos) << what;
  }
  // The repair round that stopped at the cap left the failed round's
  // surface, so what the stages made (for --dump) still belongs to it.
  const std::string dir = ::testing::TempDir() + "/wq_chart_repair_dump";
  EXPECT_NO_THROW(dump_fields(dir, art.surface, art.fields));
  EXPECT_NO_THROW(dump_wave(dir, art.surface, art.wave));
  EXPECT_NO_THROW(dump_msc(dir, art.surface, art.complex));
  ASSERT_FALSE(art.complex.invalid_regions.empty());
  // The message says what is wrong with the first region, without the
  // refined mesh's vertex ids, which mean nothing to the user.
  const std::string kind = invalid_reason_kind(art.complex.invalid_reasons.front());
  EXPECT_NE(what.find(" faces, " + kind + "): " + invalid_region_cause(kind) + "; "), std::string::npos)
      << what << "\nexpected kind: " << kind;
  EXPECT_EQ(kind.find(" at vertex "), std::string::npos) << kind;
}

// remesh() refuses `options` before any stage runs, with `message` in the error.
void expect_refused(const wavequad::v1::RemeshOptions& options, const std::string& message,
                    const std::string& what_was_given) {
  static const PolygonSoup input = read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/fandisk.off");
  StageContext ctx;
  try {
    remesh(input, wavequad::v1::Constraints{}, options, ctx);
    ADD_FAILURE() << what_was_given << " was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

TEST(ChartRepair, GrowthBelowOneOrRoundsPastTwentyAreRefused) {
  for (double growth : {0.5, 0.0, -2.0, std::nan(""), 1e9}) {
    wavequad::v1::RemeshOptions options;
    options.set_chart_repair_growth(growth);
    expect_refused(options, "chart_repair_growth must be between 1 and 1000", "growth " + std::to_string(growth));
  }
  const PolygonSoup input = read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/fandisk.off");
  StageContext ctx;
  wavequad::v1::RemeshOptions options;
  options.set_chart_repair_rounds(21);
  EXPECT_THROW(remesh(input, wavequad::v1::Constraints{}, options, ctx), InvalidInput);
}

TEST(RemeshOptions, CurvatureSmoothingOutsideZeroToTenChartsIsRefused) {
  for (double smoothing : {-0.5, 10.5, std::nan("")}) {
    wavequad::v1::RemeshOptions options;
    options.set_curvature_smoothing(smoothing);
    expect_refused(options, "curvature_smoothing must be between 0 and 10 charts",
                   "curvature smoothing " + std::to_string(smoothing));
  }
}

TEST(RemeshOptions, CurvatureCoherenceOutsideZeroToFourIsRefused) {
  for (double p : {-0.5, 4.5, std::nan("")}) {
    wavequad::v1::RemeshOptions options;
    options.set_curvature_coherence(p);
    expect_refused(options, "curvature_coherence must be between 0 and 4", "curvature coherence " + std::to_string(p));
  }
}

TEST(RemeshOptions, CornerWeightOutsideOneToThousandIsRefused) {
  for (double w : {0.5, 1001.0, std::nan("")}) {
    wavequad::v1::RemeshOptions options;
    options.set_corner_weight(w);
    expect_refused(options, "corner_weight must be between 1 and 1000", "corner weight " + std::to_string(w));
  }
}

TEST(ChartRepair, ReasonKindsDropVertexIds) {
  EXPECT_EQ(invalid_reason_kind("corner 1234 repeats"), "a repeated corner");
  EXPECT_EQ(invalid_reason_kind("boundary pinched at vertex 77"), "boundary pinched");
  EXPECT_EQ(invalid_reason_kind("side 2 is not one whole quasi-dual edge"),
            "a side that is not one whole quasi-dual edge");
  EXPECT_EQ(invalid_reason_kind("6 corners instead of 4"), "6 corners instead of 4");
  EXPECT_EQ(invalid_reason_kind("not a disk (Euler characteristic 0)"), "not a disk (Euler characteristic 0)");
}

TEST(ChartRepair, EachReasonKindNamesItsUsualCause) {
  EXPECT_EQ(invalid_region_cause("not a disk (Euler characteristic 0)"), "a handle smaller than the quad size");
  const std::string repeated = invalid_region_cause("a repeated corner");
  EXPECT_NE(repeated.find("free end"), std::string::npos) << repeated;
  EXPECT_NE(repeated.find("--feature-angle"), std::string::npos) << repeated;
  for (const char* kind : {"6 corners instead of 4", "2 corners instead of 4", "boundary pinched"})
    EXPECT_NE(invalid_region_cause(kind).find("too few wave extrema"), std::string::npos) << kind;
}

}  // namespace
}  // namespace wq
