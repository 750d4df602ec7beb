#pragma once
// The whole remesh: prepare -> fields -> wave -> msc -> param -> quads ->
// report, with per-stage progress and cancellation. The CLI and the service
// both call remesh(); neither runs a stage by itself.
#include <array>
#include <string>

#include "core/common/context.h"
#include "core/mesh/surface.h"
#include "wavequad/v1/constraints.pb.h"
#include "wavequad/v1/options.pb.h"
#include "wavequad/v1/report.pb.h"

namespace wq {

inline constexpr std::array<const char*, 7> kStages = {"prepare", "fields", "wave", "msc",
                                                       "param",   "quads",  "report"};

struct PolygonSoup;

struct RemeshOutput {
  QuadMesh mesh;  // input units
  wavequad::v1::Report report;
};

// Runs every stage on the input soup. Throws InvalidInput for bad meshes or
// constraints, NumericalFailure when no valid quad mesh could be made,
// Cancelled when ctx's token fires.
RemeshOutput remesh(const PolygonSoup& input, const wavequad::v1::Constraints& constraints,
                    const wavequad::v1::RemeshOptions& options, StageContext& ctx);

}  // namespace wq
