// The chart repair of paper §8 is bounded: block.off at 2000 quads leaves
// charts that are not 4-sided disks, and repairing them would refine the
// surface to several times its first round (43K -> 308K vertices and 9 GB in
// the wave, before). The remesh fails instead, naming the regions, with the
// surface never past the growth cap.
#include <gtest/gtest.h>

#include "core/common/errors.h"
#include "core/mesh/io.h"
#include "core/pipeline.h"

namespace wq {
namespace {

TEST(ChartRepair, RefinementPastTheGrowthCapFailsNamingTheRegions) {
  const PolygonSoup input = read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/block.off");
  wavequad::v1::Constraints c;
  c.mutable_targets()->set_quads(2000);
  PipelineOptions popt;
  popt.repair_max_growth = 1.5;
  StageContext ctx;
  PipelineArtifacts art;
  try {
    remesh(input, c, wavequad::v1::RemeshOptions{}, ctx, popt, &art);
    FAIL() << "block.off at 2000 quads gave valid charts: this test needs another failing case";
  } catch (const NumericalFailure& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("give no valid quad chart"), std::string::npos) << what;
    EXPECT_NE(what.find("would refine the surface past"), std::string::npos) << what;
    EXPECT_NE(what.find("in input units"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace wq
