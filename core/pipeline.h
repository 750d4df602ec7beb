#pragma once
// The whole remesh: prepare -> fields -> wave -> msc -> param -> quads ->
// report, with per-stage progress and cancellation. The CLI and the service
// both call remesh(); neither runs a stage by itself.
#include <array>
#include <cstdint>
#include <string>

#include "core/common/context.h"
#include "core/field/fields.h"
#include "core/mesh/soup.h"
#include "core/mesh/surface.h"
#include "core/mesh/validate.h"
#include "core/msc/local_refinement.h"
#include "core/msc/quasi_dual.h"
#include "core/param/chart_param.h"
#include "core/quad/extract.h"
#include "core/wave/wave.h"
#include "wavequad/v1/constraints.pb.h"
#include "wavequad/v1/options.pb.h"
#include "wavequad/v1/report.pb.h"

namespace wq {

inline constexpr std::array<const char*, 7> kStages = {"prepare", "fields", "wave", "msc",
                                                       "param",   "quads",  "report"};

// How the target quad size and the subdivision s are chosen (ALGORITHM.md 8a).
struct SizingOptions {
  // Without a size or quad count: about (input triangles / this) quads,
  // clamped to [default_min_quads, default_max_quads].
  double default_faces_per_quad = 8.0;
  double default_min_quads = 200;
  double default_max_quads = 20000;
  // Automatic s: the smallest s whose chart side s*size holds
  // samples_per_chart_side median input edges once the edges are refined by
  // at most auto_refinement, and whose refinement is estimated to leave at
  // most auto_vertex_budget vertices; capped at max_auto_subdivision.
  double samples_per_chart_side = 8.0;
  double auto_refinement = 1.5;
  double auto_vertex_budget = 200000;
  int max_auto_subdivision = 6;
  // Limits: a quad edge below this fraction of the bounding-box diagonal, or
  // more than max_quads quads, is refused.
  double min_quad_size = 1e-4;
  double max_quads = 2e6;
};

struct QuadSizing {
  double quad_x = 0, quad_y = 0;  // target quad edge lengths, unit frame
  int subdivision = 1;            // s
  std::string rule;               // size | size_xy | quads | default
  std::string subdivision_rule;   // given | auto
};

QuadSizing choose_sizing(const Surface& surface, const wavequad::v1::Constraints& constraints,
                         const wavequad::v1::RemeshOptions& options, const SizingOptions& opt = {});

// The field stage's chart targets for this sizing: charts of s x s quads
// (ALGORITHM.md, "Sizing"), so mu, eta are s times the quad sizes.
void set_chart_targets(const QuadSizing& sizing, FieldOptions& fields);

// The largest chart repair settings a remesh accepts (RemeshOptions).
inline constexpr uint32_t kMaxChartRepairRounds = 20;
inline constexpr double kMaxChartRepairGrowth = 1000;
// The largest curvature smoothing a remesh accepts (RemeshOptions), in charts.
inline constexpr double kMaxCurvatureSmoothing = 10;
inline constexpr double kMaxCurvatureCoherence = 4;
inline constexpr double kMaxCornerWeight = 1000;

// Every stage's options; the defaults are the paper's.
struct PipelineOptions {
  RepairOptions repair;
  SizingOptions sizing;
  FieldOptions fields;
  WaveOptions wave;
  NodeStarOptions node_stars;
  MscOptions msc;
  ParamOptions param;
  QuadOptions quads;
  // Rounds of refining the invalid regions and rebuilding the complex on the
  // same wave, before the size is shrunk and the wave recomputed.
  int msc_refinement_rounds = 2;
  int chart_repair_rounds = 3;  // RemeshOptions.chart_repair_rounds overrides
  double repair_shrink = 0.6;   // size factor where charts failed
  // A chart repair round may refine the surface to at most this many times
  // the vertices of the first round; past that the remesh fails with the
  // regions (block at 2000 quads went from 43K to 308K vertices and 9 GB in
  // the wave before failing anyway).
  double repair_max_growth = 3.0;
  // With a quad-count target: rerun the fields when the predicted count
  // (charts x s^2) is off by more than count_tolerance, at most this often.
  int max_count_corrections = 2;
  double count_tolerance = 0.05;
};

// What each stage produced, for --dump, the report and tests.
struct PipelineArtifacts {
  MeshFindings findings;
  Surface surface;
  QuadSizing sizing;
  FieldResult fields;
  WaveResult wave;
  QuasiDualComplex complex;
  ChartParameterization param;
  QuadResult quads;
};

struct RemeshOutput {
  QuadMesh mesh;  // input units
  wavequad::v1::Report report;
};

// Runs every stage on the input soup. Throws InvalidInput for bad meshes or
// constraints, NumericalFailure when no valid quad mesh could be made,
// Cancelled when ctx's token fires.
RemeshOutput remesh(const PolygonSoup& input, const wavequad::v1::Constraints& constraints,
                    const wavequad::v1::RemeshOptions& options, StageContext& ctx);

// The same with explicit stage options; fills *artifacts when given.
RemeshOutput remesh(const PolygonSoup& input, const wavequad::v1::Constraints& constraints,
                    const wavequad::v1::RemeshOptions& options, StageContext& ctx,
                    const PipelineOptions& pipeline_options, PipelineArtifacts* artifacts);

}  // namespace wq
