#pragma once
// Fills wavequad.v1.Report from whatever stage results the caller has: the
// input and its findings, each stage's counts, the output's singularities,
// quad quality, fit error (paper §7), distances to the input and feature
// alignment, and the options actually used. Stage timings (Report.stages)
// are the pipeline's; fill_report leaves them alone.
#include <string>
#include <vector>

#include "core/common/context.h"
#include "core/field/fields.h"
#include "core/mesh/soup.h"
#include "core/mesh/surface.h"
#include "core/mesh/validate.h"
#include "core/msc/quasi_dual.h"
#include "core/param/chart_param.h"
#include "core/quad/extract.h"
#include "core/report/distances.h"
#include "core/report/fit_error.h"
#include "core/report/quad_metrics.h"
#include "core/wave/wave.h"
#include "wavequad/v1/constraints.pb.h"
#include "wavequad/v1/options.pb.h"
#include "wavequad/v1/report.pb.h"

namespace wq {

// Every member may be null: the sections that need it are skipped.
struct ReportInputs {
  const MeshFindings* findings = nullptr;
  // The surface the stages ended with (refined, unit frame, index maps).
  const Surface* surface = nullptr;
  const FieldResult* fields = nullptr;
  const WaveResult* wave = nullptr;
  const QuasiDualComplex* complex = nullptr;  // as the msc stage built it
  const ChartParameterization* param = nullptr;
  const QuadResult* quads = nullptr;
  // The output when there is no QuadResult (e.g. a mesh read from a file).
  const QuadMesh* quad_mesh = nullptr;

  const wavequad::v1::Constraints* constraints = nullptr;
  const wavequad::v1::RemeshOptions* options = nullptr;
  const FieldOptions* field_options = nullptr;
  const WaveOptions* wave_options = nullptr;
  const MscOptions* msc_options = nullptr;
  const ParamOptions* param_options = nullptr;
  const QuadOptions* quad_options = nullptr;
  // The pipeline's sizing: target quad edge lengths in the unit frame (0 =
  // not given) and the rules that chose them and s.
  double quad_size_x = 0, quad_size_y = 0;
  std::string sizing_rule, subdivision_rule;
  int chart_repair_rounds = -1;  // -1 = not given
  double chart_repair_growth = 0;  // 0 = not given
  std::string version;
};

struct ReportOptions {
  QuadMetricsOptions quads;
  FitErrorOptions fit;
  DistanceOptions distances;
  bool measure_distances = true;
  // At most this many singular vertices are listed (all are counted).
  size_t max_listed_singularities = 100000;
};

// Throws InvalidInput when the inputs do not fit together (arrays of the
// wrong length for the surface); Cancelled when ctx's token fires.
void fill_report(const ReportInputs& in, wavequad::v1::Report& report, StageContext& ctx,
                 const ReportOptions& options = {});

// The sections one at a time, for callers that have only some results.
wavequad::v1::InputReport input_report(const MeshFindings& findings);
wavequad::v1::SingularityReport singularity_report(const QuadMesh& quads, const Surface* surface,
                                                   size_t max_listed = 100000);

}  // namespace wq
