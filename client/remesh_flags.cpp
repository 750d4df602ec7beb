#include "client/remesh_flags.h"

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include <google/protobuf/util/json_util.h>

#include "core/common/errors.h"
#include "core/mesh/refine.h"

namespace wq::cli {

void add_remesh_flags(Args& args) {
  args.option("quads", "", "target quad count (the result lands within about 10%)");
  args.option("size", "", "target quad edge length, input units");
  args.option("size-x", "", "quad edge length along the first field direction, input units (with --size-y)");
  args.option("size-y", "", "quad edge length along the second field direction, input units (with --size-x)");
  args.option("feature-angle", "45", "dihedral angle (degrees) above which an edge is a feature line");
  args.option("subdivision", "0", "quads per chart side s (every chart becomes s x s quads); 0 = automatic");
  args.option("constraints", "", "constraints file: wavequad.v1.Constraints in protobuf JSON");
  args.option("threads", "1", "threads inside the pipeline; accepted, but every stage runs on one thread today");
  args.option("non-manifold", "refuse", "non-manifold edges: refuse | drop-faces");
  args.option("chart-repair-rounds", "3", "rounds of shrink-refine-recompute where charts are invalid");
  args.option("chart-repair-growth", "3", "largest vertex count of a repair round, as a multiple of the first round's");
  args.option("curvature-smoothing", "0",
              "diffusion length of the curvature before the cross field follows it, in charts (0-10);\n"
              "      about 1 removes most singularities a scan's noise makes, at some cost in alignment");
  args.option("curvature-coherence", "0",
              "p (0-4): the cross field follows the curvature with its confidence times coherence^p;\n"
              "      1 drops most singularities a scan's noise makes and keeps coherent directions");
  args.flag("fit-corner-spacing",
            "fit the chart sizes along each feature line between corners to a whole number of charts");
  args.option("corner-weight", "1",
              "the wave's normalization at corners, times the paper's w1 (1-1000); about 30 holds\n"
              "      the wave at an extremum on every corner");
  args.option("flat-corner-angle", "165",
              "a chart corner of at least this many degrees (90-360) is flat: its chart is cut into\n"
              "      three blocks around a centre instead of a grid; 360 keeps every chart a grid");
  args.option("max-file-mb", "1024", "largest input file, MiB");
  args.option("max-vertices", "20000000", "largest input vertex count");
  args.option("max-refined-vertices", std::to_string(kDefaultMaxRefinedVertices), "largest vertex count after refinement (the wave needs about 30 KB per vertex)");
}

wavequad::v1::Constraints constraints_from_json(const std::string& json, const std::string& where) {
  wavequad::v1::Constraints c;
  google::protobuf::util::JsonParseOptions opt;
  opt.ignore_unknown_fields = false;
  auto status = google::protobuf::util::JsonStringToMessage(json, &c, opt);
  if (!status.ok())
    throw InvalidInput(where + ": not a valid wavequad.v1.Constraints JSON: " + std::string(status.message()));
  return c;
}

RemeshRequestSpec remesh_spec_from_flags(const Args& args) {
  RemeshRequestSpec spec;
  if (!args.get("constraints").empty()) {
    std::ifstream f(args.get("constraints"), std::ios::binary);
    if (!f) throw InvalidInput("cannot read constraints file '" + args.get("constraints") + "'");
    std::stringstream ss;
    ss << f.rdbuf();
    spec.constraints = constraints_from_json(ss.str(), args.get("constraints"));
  }
  auto* targets = spec.constraints.mutable_targets();
  const int given = int(args.has("quads")) + int(args.has("size")) + int(args.has("size-x") || args.has("size-y"));
  if (given > 1) throw UsageError("remesh: give only one of --quads, --size, --size-x/--size-y");
  if (args.has("size-x") != args.has("size-y")) throw UsageError("remesh: --size-x and --size-y go together");
  auto positive = [&](const char* name) {
    double v = args.number(name);
    if (!(v > 0)) throw UsageError(std::string("remesh: --") + name + " must be positive");
    return v;
  };
  if (args.has("quads")) {
    long long n = args.integer("quads");
    if (n < 1 || n > 100'000'000) throw UsageError("remesh: --quads must be between 1 and 100000000");
    targets->set_quads(uint32_t(n));
  } else if (args.has("size")) {
    targets->set_size(positive("size"));
  } else if (args.has("size-x")) {
    targets->mutable_size_xy()->set_size_x(positive("size-x"));
    targets->mutable_size_xy()->set_size_y(positive("size-y"));
  }
  if (args.has("feature-angle")) {
    double a = args.number("feature-angle");
    if (!(a > 0 && a < 180)) throw UsageError("remesh: --feature-angle must be in (0, 180) degrees");
    spec.constraints.mutable_features()->set_angle_deg(a);
  }
  long long s = args.integer("subdivision");
  if (s < 0 || s > 64) throw UsageError("remesh: --subdivision must be between 0 (automatic) and 64");
  spec.options.set_subdivision(uint32_t(s));
  long long threads = args.integer("threads");
  if (threads < 1 || threads > 256) throw UsageError("remesh: --threads must be between 1 and 256");
  spec.options.set_threads(uint32_t(threads));
  const std::string nm = args.get("non-manifold");
  if (nm == "refuse")
    spec.options.set_non_manifold(wavequad::v1::NON_MANIFOLD_POLICY_REFUSE);
  else if (nm == "drop-faces")
    spec.options.set_non_manifold(wavequad::v1::NON_MANIFOLD_POLICY_DROP_FACES);
  else
    throw UsageError("remesh: --non-manifold must be refuse or drop-faces, got '" + nm + "'");
  long long rounds = args.integer("chart-repair-rounds");
  if (rounds < 0 || rounds > kMaxChartRepairRounds)
    throw UsageError("remesh: --chart-repair-rounds must be between 0 and " + std::to_string(kMaxChartRepairRounds));
  spec.options.set_chart_repair_rounds(uint32_t(rounds));
  const double growth = args.number("chart-repair-growth");
  if (!(growth >= 1 && growth <= kMaxChartRepairGrowth))
    throw UsageError("remesh: --chart-repair-growth must be between 1 and " +
                     std::to_string(int(kMaxChartRepairGrowth)));
  spec.options.set_chart_repair_growth(growth);
  const double smoothing = args.number("curvature-smoothing");
  if (!(smoothing >= 0 && smoothing <= kMaxCurvatureSmoothing))
    throw UsageError("remesh: --curvature-smoothing must be between 0 and " +
                     std::to_string(int(kMaxCurvatureSmoothing)) + " charts");
  if (smoothing > 0) spec.options.set_curvature_smoothing(smoothing);
  const double coherence = args.number("curvature-coherence");
  if (!(coherence >= 0 && coherence <= kMaxCurvatureCoherence))
    throw UsageError("remesh: --curvature-coherence must be between 0 and " +
                     std::to_string(int(kMaxCurvatureCoherence)));
  if (coherence > 0) spec.options.set_curvature_coherence(coherence);
  if (args.has("fit-corner-spacing")) spec.options.set_fit_corner_spacing(true);
  const double corner_weight = args.number("corner-weight");
  if (!(corner_weight >= 1 && corner_weight <= kMaxCornerWeight))
    throw UsageError("remesh: --corner-weight must be between 1 and " + std::to_string(int(kMaxCornerWeight)));
  if (corner_weight != 1) spec.options.set_corner_weight(corner_weight);
  const double flat_angle = args.number("flat-corner-angle");
  if (!(flat_angle >= 90 && flat_angle <= 360))
    throw UsageError("remesh: --flat-corner-angle must be between 90 and 360 degrees");
  if (flat_angle != 165) spec.options.set_flat_corner_angle(flat_angle);
  long long mb = args.integer("max-file-mb");
  long long mv = args.integer("max-vertices");
  long long mr = args.integer("max-refined-vertices");
  if (mb < 1 || mv < 3 || mr < 3) throw UsageError("remesh: limits must be positive");
  spec.read.max_file_bytes = uint64_t(mb) << 20;
  spec.read.max_vertices = uint64_t(mv);
  spec.options.set_max_refined_vertices(uint64_t(mr));
  spec.pipeline.repair.limits = spec.read;
  return spec;
}

void warn_about_quality(const wavequad::v1::Report& report, const std::string& out_path) {
  const auto& q = report.quads();
  if (q.inverted_quads() > 0)
    std::cerr << "wavequad: warning: " << q.inverted_quads() << " of " << q.quads() << " quads in '" << out_path
              << "' are inverted (a corner's scaled Jacobian <= 0, the lowest " << q.scaled_jacobian().min()
              << ")\n";
  // --quads promises about 10 %; with --subdivision the counts are s x s per
  // chart and the total follows the charts, not the target.
  const uint64_t target = report.constraints().targets().quads();
  if (target > 0 && std::abs(double(q.quads()) - double(target)) > kQuadCountTolerance * double(target))
    std::cerr << "wavequad: warning: '" << out_path << "' has " << q.quads() << " quads, "
              << std::lround(100 * (double(q.quads()) / double(target) - 1)) << " % off the target of " << target
              << " (more than " << 100 * kQuadCountTolerance << " %)"
              << (report.effective().subdivision_rule() == "given" ? "; --subdivision fixes the quads per chart" : "")
              << "\n";
  const auto& d = report.distances();
  if (d.hausdorff_relative() > kFarFromInputRelative) {
    const bool input_side = d.input_to_quads_max() >= d.quads_to_input_max();
    const auto& at = input_side ? d.input_to_quads_max_at() : d.quads_to_input_max_at();
    std::cerr << "wavequad: warning: the quads in '" << out_path << "' are up to " << 100 * d.hausdorff_relative()
              << " % of the bounding-box diagonal from the input (more than " << 100 * kFarFromInputRelative
              << " %), at (" << at.x() << ", " << at.y() << ", " << at.z() << ") on the "
              << (input_side ? "input" : "quads") << "\n";
  }
}

}  // namespace wq::cli
