#include "core/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "core/common/errors.h"
#include "core/field/fields.h"
#include "core/mesh/soup.h"
#include "core/mesh/validate.h"
#include "core/msc/quasi_dual.h"
#include "core/param/chart_param.h"
#include "core/quad/extract.h"
#include "core/quad/side_counts.h"
#include "core/report/fill_report.h"
#include "core/wave/wave.h"

namespace wq {

namespace {

using Clock = std::chrono::steady_clock;

// Times one stage and records it in the report.
class StageTimer {
 public:
  StageTimer(StageContext& ctx, wavequad::v1::Report& report, const char* name)
      : ctx_(ctx), stage_(report.add_stages()), start_(Clock::now()) {
    stage_->set_name(name);
    ctx_.check_cancelled();
    ctx_.begin_stage(name);
  }
  ~StageTimer() { stage_->set_seconds(std::chrono::duration<double>(Clock::now() - start_).count()); }
  void figure(const std::string& key, double value) { (*stage_->mutable_figures())[key] = value; }
  void done() { ctx_.progress(1.0, "done"); }

 private:
  StageContext& ctx_;
  wavequad::v1::StageReport* stage_;
  Clock::time_point start_;
};

double surface_area(const TriMesh& m) {
  double a = 0;
  for (auto f : m.faces()) {
    auto he = m.halfedge_handle(f);
    auto p0 = to_eigen(m.point(m.from_vertex_handle(he)));
    auto p1 = to_eigen(m.point(m.to_vertex_handle(he)));
    auto p2 = to_eigen(m.point(m.to_vertex_handle(m.next_halfedge_handle(he))));
    a += 0.5 * (p1 - p0).cross(p2 - p0).norm();
  }
  return a;
}

std::vector<double> sorted_edge_lengths(const TriMesh& m) {
  std::vector<double> l;
  l.reserve(m.n_edges());
  for (auto e : m.edges()) l.push_back(m.calc_edge_length(e));
  std::sort(l.begin(), l.end());
  return l;
}

// Vertices after refining to charts of side `chart`. Split-only refinement
// halves every edge longer than chart / k_s, and each such split makes
// about one more (its new edges are too long too): 1.8 splits per edge too
// long on fandisk at 2000 quads, 2.0 on igea at 5000. So a chart a little
// shorter than k_s input edges costs about four times the vertices of one
// that is not, not the (k_s e / chart)^2 of a remesher that could stop in
// between.
double refined_vertices_estimate(size_t vertices, const std::vector<double>& sorted_lengths, double chart,
                                 double samples_per_chart_side) {
  const auto first_too_long =
      std::upper_bound(sorted_lengths.begin(), sorted_lengths.end(), chart / samples_per_chart_side);
  return double(vertices) + 2.0 * double(sorted_lengths.end() - first_too_long);
}

}  // namespace

QuadSizing choose_sizing(const Surface& surface, const wavequad::v1::Constraints& constraints,
                         const wavequad::v1::RemeshOptions& options, const SizingOptions& opt) {
  QuadSizing s;
  const auto& t = constraints.targets();
  const double area = surface_area(surface.mesh);
  const double scale = surface.to_unit.scale;
  auto positive = [](double v, const char* what) {
    if (!(v > 0) || !std::isfinite(v))
      throw InvalidInput(std::string("constraints.targets.") + what + " must be a positive number, got " +
                         std::to_string(v));
    return v;
  };
  switch (t.target_case()) {
    case wavequad::v1::Targets::kSize:
      s.quad_x = s.quad_y = positive(t.size(), "size") * scale;
      s.rule = "size";
      break;
    case wavequad::v1::Targets::kSizeXy:
      s.quad_x = positive(t.size_xy().size_x(), "size_xy.size_x") * scale;
      s.quad_y = positive(t.size_xy().size_y(), "size_xy.size_y") * scale;
      s.rule = "size_xy";
      break;
    case wavequad::v1::Targets::kQuads: {
      if (t.quads() == 0) throw InvalidInput("constraints.targets.quads must be at least 1");
      s.quad_x = s.quad_y = std::sqrt(area / t.quads());
      s.rule = "quads";
      break;
    }
    default: {
      const double n = std::clamp(double(surface.mesh.n_faces()) / opt.default_faces_per_quad,
                                  opt.default_min_quads, opt.default_max_quads);
      s.quad_x = s.quad_y = std::sqrt(area / n);
      s.rule = "default";
    }
  }
  const double smallest = std::min(s.quad_x, s.quad_y);
  if (smallest < opt.min_quad_size)
    throw InvalidInput("the requested quad size (" + std::to_string(smallest / scale) +
                       " input units) is below the limit of " + std::to_string(opt.min_quad_size) +
                       " of the bounding-box diagonal");
  const double expected_quads = area / (s.quad_x * s.quad_y);
  if (expected_quads > opt.max_quads)
    throw LimitExceeded("the requested size asks for about " + std::to_string(int64_t(expected_quads)) +
                        " quads; the limit is " + std::to_string(int64_t(opt.max_quads)));

  if (options.subdivision() > 0) {
    s.subdivision = int(options.subdivision());
    s.subdivision_rule = "given";
  } else {
    // Smallest s whose chart side s*size holds k_s input edges after at most
    // `auto_refinement` times refinement of the median edge (ALGORITHM.md 8a),
    // then larger while its refinement would take the mesh past the vertex
    // budget (igea at 5000 quads: s = 2 asks for 490K vertices, s = 3 for
    // none).
    const std::vector<double> lengths = sorted_edge_lengths(surface.mesh);
    const double e = lengths.empty() ? 0.0 : lengths[lengths.size() / 2];
    const double need = opt.samples_per_chart_side * e / (smallest * opt.auto_refinement);
    s.subdivision = std::clamp(int(std::ceil(need - 1e-9)), 1, opt.max_auto_subdivision);
    const size_t nv = surface.mesh.n_vertices();
    while (s.subdivision < opt.max_auto_subdivision) {
      const double refined =
          refined_vertices_estimate(nv, lengths, s.subdivision * smallest, opt.samples_per_chart_side);
      if (refined <= opt.auto_vertex_budget || refined <= double(nv)) break;
      ++s.subdivision;
    }
    s.subdivision_rule = "auto";
  }
  return s;
}

void set_chart_targets(const QuadSizing& sizing, FieldOptions& fields) {
  fields.subdivision = sizing.subdivision;
  fields.target_mu = sizing.subdivision * sizing.quad_x;
  fields.target_eta = sizing.subdivision * sizing.quad_y;
}

RemeshOutput remesh(const PolygonSoup& input, const wavequad::v1::Constraints& constraints,
                    const wavequad::v1::RemeshOptions& options, StageContext& ctx,
                    const PipelineOptions& popt, PipelineArtifacts* artifacts) {
  RemeshOutput out;
  auto& report = out.report;
  PipelineArtifacts local;
  PipelineArtifacts& art = artifacts ? *artifacts : local;
  if (options.has_chart_repair_rounds() && options.chart_repair_rounds() > kMaxChartRepairRounds)
    throw InvalidInput("options: chart_repair_rounds must be at most " + std::to_string(kMaxChartRepairRounds) +
                       ", got " + std::to_string(options.chart_repair_rounds()));
  // A real option, when given, within [lo, hi]; `unit` follows hi in the message.
  auto check_range = [](bool given, double value, const char* name, double lo, double hi, const char* unit) {
    if (given && !(value >= lo && value <= hi))
      throw InvalidInput(std::string("options: ") + name + " must be between " + std::to_string(int(lo)) + " and " +
                         std::to_string(int(hi)) + unit + ", got " + std::to_string(value));
  };
  check_range(options.has_curvature_smoothing(), options.curvature_smoothing(), "curvature_smoothing", 0,
              kMaxCurvatureSmoothing, " charts");
  check_range(options.has_curvature_coherence(), options.curvature_coherence(), "curvature_coherence", 0,
              kMaxCurvatureCoherence, "");
  check_range(options.has_corner_weight(), options.corner_weight(), "corner_weight", 1, kMaxCornerWeight, "");
  check_range(options.has_flat_corner_angle(), options.flat_corner_angle(), "flat_corner_angle", 90, 360, " degrees");
  check_range(options.has_chart_repair_growth(), options.chart_repair_growth(), "chart_repair_growth", 1,
              kMaxChartRepairGrowth, " (a multiple of the first round's vertex count)");

  // 1. prepare
  {
    StageTimer t(ctx, report, "prepare");
    RepairOptions ropt = popt.repair;
    if (options.non_manifold() == wavequad::v1::NON_MANIFOLD_POLICY_DROP_FACES)
      ropt.non_manifold_edges = NonManifoldEdgePolicy::DropFaces;
    art.surface = prepare_surface(input, ropt, &art.findings);
    t.figure("vertices", art.surface.mesh.n_vertices());
    t.figure("faces", art.surface.mesh.n_faces());
    t.done();
  }
  Surface& surface = art.surface;
  art.sizing = choose_sizing(surface, constraints, options, popt.sizing);
  const int s = art.sizing.subdivision;

  FieldOptions fopt = popt.fields;
  const auto& targets = constraints.targets();
  if (constraints.features().has_angle_deg()) fopt.feature_angle_deg = constraints.features().angle_deg();
  if (constraints.features().has_corner_angle_deg())
    fopt.corner_angle_deg = constraints.features().corner_angle_deg();
  if (targets.has_w_size()) fopt.w_size = targets.w_size();
  if (targets.has_w_smooth()) fopt.w_smooth = targets.w_smooth();
  if (targets.has_w_aniso()) fopt.w_aniso = targets.w_aniso();
  if (options.max_refined_vertices() > 0) fopt.max_refined_vertices = options.max_refined_vertices();
  if (options.has_curvature_smoothing()) fopt.curvature_smoothing = options.curvature_smoothing();
  if (options.has_curvature_coherence()) fopt.curvature_coherence = options.curvature_coherence();
  if (options.has_fit_corner_spacing()) fopt.fit_corner_spacing = options.fit_corner_spacing();
  WaveOptions wopt = popt.wave;
  if (options.has_corner_weight()) wopt.corner_norm_weight = options.corner_weight();
  set_chart_targets(art.sizing, fopt);

  // 2-4. fields, wave, msc; charts that are not valid disks with 4 sides
  // shrink the size locally and go round again (paper §8).
  wavequad::v1::Constraints working = constraints;
  const int repair_rounds =
      options.has_chart_repair_rounds() ? int(options.chart_repair_rounds()) : popt.chart_repair_rounds;
  const double repair_growth =
      options.has_chart_repair_growth() ? options.chart_repair_growth() : popt.repair_max_growth;
  // With a quad-count target the chart count is only known after the msc;
  // when N_c * s^2 misses the target, the sizes are rescaled and the fields
  // recomputed on the prepared (unrefined) surface.
  const Surface prepared = surface;
  const bool count_target = constraints.targets().target_case() == wavequad::v1::Targets::kQuads;
  // With s given every chart is s x s (the paper); otherwise the quads along
  // each strip of charts follow its length (ALGORITHM.md §8, per-edge counts).
  const bool auto_counts = options.subdivision() == 0;
  int count_corrections = 0;
  const uint64_t refined_vertex_limit = fopt.max_refined_vertices;
  uint64_t first_round_vertices = 0;
  std::string repair_failure;  // why the charts failed, while a repair round runs
  Surface failed_round_surface;  // the surface art's fields, wave and complex belong to, meanwhile
  // The complex of the current wave; regions that give no valid chart have
  // their faces split and the complex is built again, at most
  // msc_refinement_rounds times (ALGORITHM.md §6.5). Returns the edges split.
  auto build_complex = [&](const MscOptions& msc) {
    art.complex = build_quasi_dual(surface, art.fields, art.wave, msc, ctx);
    int refined_edges = 0;
    for (int r = 0; r < popt.msc_refinement_rounds && !art.complex.invalid_regions.empty(); ++r) {
      std::vector<int> faces;
      for (const auto& region : art.complex.invalid_regions) faces.insert(faces.end(), region.begin(), region.end());
      ctx.log().info("msc refinement round {}: {} invalid region(s), {} faces", r + 1,
                     art.complex.invalid_regions.size(), faces.size());
      refined_edges += refine_faces(surface, art.fields, art.wave, faces, ctx);
      art.complex = build_quasi_dual(surface, art.fields, art.wave, msc, ctx);
    }
    return refined_edges;
  };
  // How many regions give no valid chart, where the first one is and what
  // is wrong with it, in the user's terms.
  auto invalid_charts_message = [&](const std::string& after) {
    const auto& faces = art.complex.invalid_regions.front();
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int f : faces) {
      for (auto v : surface.mesh.fv_range(TriMesh::FaceHandle(f))) c += to_eigen(surface.mesh.point(v));
    }
    c /= std::max<size_t>(1, 3 * faces.size());
    c = surface.to_unit.to_input(c);
    const std::string kind = invalid_reason_kind(art.complex.invalid_reasons.front());
    const std::string cause = invalid_region_cause(kind);
    std::ostringstream msg;
    msg << art.complex.invalid_regions.size() << " region(s) still give no valid quad chart after " << after
        << "; the first is near (" << c.x() << ", " << c.y() << ", " << c.z() << ") in input units ("
        << faces.size() << " faces, " << kind << "): " << cause << "; try a smaller size";
    return msg.str();
  };
  // The last resort once the repair rounds are spent: the same wave's
  // complex with its layout subdivided where it is invalid (side middles as
  // new nodes, the regions cut into quads; MscOptions::subdivide_layout). On
  // failure repair_failure describes what is left.
  bool subdivided_layout = false;
  auto subdivided_layout_is_valid = [&](int rounds_done, const std::string& why_rounds_stopped) {
    StageTimer t(ctx, report, "msc");
    ctx.log().info("subdividing the layout: {} invalid region(s) left", art.complex.invalid_regions.size());
    MscOptions msc = popt.msc;
    msc.subdivide_layout = true;
    build_complex(msc);
    t.figure("charts", art.complex.charts.size());
    t.figure("split_sides", art.complex.split_sides);
    t.figure("fanned_regions", art.complex.fanned_regions);
    t.figure("invalid_regions", art.complex.invalid_regions.size());
    t.done();
    subdivided_layout = art.complex.invalid_regions.empty();
    if (!subdivided_layout)
      repair_failure = invalid_charts_message(std::to_string(rounds_done) +
                                              " repair round(s) and subdividing the layout") +
                       why_rounds_stopped;
    return subdivided_layout;
  };
  for (int round = 0;; ++round) {
    {
      StageTimer t(ctx, report, "fields");
      if (round == 0) {
        fopt.max_refined_vertices = refined_vertex_limit;
        repair_failure.clear();
      } else {
        fopt.max_refined_vertices = std::min<uint64_t>(
            refined_vertex_limit, uint64_t(repair_growth * double(first_round_vertices)));
      }
      try {
        art.fields = compute_fields(surface, working, fopt, ctx);
      } catch (const LimitExceeded&) {
        if (repair_failure.empty()) throw;
        // The fields, wave and complex are the failed round's: give them back its surface.
        surface = std::move(failed_round_surface);
        std::ostringstream msg;
        msg << "; repairing them would refine the surface past " << fopt.max_refined_vertices << " vertices ("
            << repair_growth << " times the first round's, the chart repair growth limit)";
        if (subdivided_layout_is_valid(round - 1, msg.str())) break;
        throw NumericalFailure(repair_failure);
      }
      failed_round_surface = Surface{};  // the artifacts belong to this round's surface now
      if (round == 0) first_round_vertices = surface.mesh.n_vertices();
      t.figure("vertices", surface.mesh.n_vertices());
      t.figure("feature_edges", art.fields.features.feature_edge_count());
      t.figure("corners", art.fields.features.corner_count());
      t.figure("field_singularities", art.fields.cross.singularities.size());
      t.figure("refinement_rounds", art.fields.refinement_rounds);
      t.figure("curl_before", art.fields.sizes.curl_before);
      t.figure("curl_after", art.fields.sizes.curl_after);
      t.figure("corner_spacing_mismatch", art.fields.sizes.spacing_mismatch_after);
      t.done();
    }
    {
      StageTimer t(ctx, report, "wave");
      art.wave = solve_wave(surface, art.fields, wopt, ctx);
      t.figure("iterations", art.wave.iterations);
      t.figure("edge_energy", art.wave.edge_energy);
      t.figure("norm_energy", art.wave.norm_energy);
      t.figure("rank_energy", art.wave.rank_energy);
      t.figure("corner_lines", art.wave.corner_parity.lines);
      t.figure("corner_parity_violations", art.wave.corner_parity.violated);
      t.done();
    }
    {
      StageTimer t(ctx, report, "msc");
      const NodeStarResult stars = split_node_stars(surface, art.fields, art.wave, popt.node_stars, ctx);
      const int refined_edges = build_complex(popt.msc);
      t.figure("split_node_edges", stars.split_edges);
      t.figure("refined_edges", refined_edges);
      int minima = 0, maxima = 0, saddles = 0;
      for (auto& c : art.complex.critical_points) {
        if (c.kind == CriticalKind::Minimum) ++minima;
        if (c.kind == CriticalKind::Maximum) ++maxima;
        if (c.kind == CriticalKind::Saddle) ++saddles;
      }
      t.figure("minima", minima);
      t.figure("maxima", maxima);
      t.figure("saddles", saddles);
      t.figure("charts", art.complex.charts.size());
      t.figure("cancelled_pairs", art.complex.cancelled_pairs);
      t.figure("invalid_regions", art.complex.invalid_regions.size());
      t.done();
    }
    if (art.complex.invalid_regions.empty()) {
      const double target = constraints.targets().quads();
      // An automatic s lets the quads stage fit the per-edge counts to the
      // target, which fails only when there are more charts than quads.
      const double charts = double(art.complex.charts.size());
      const double predicted = auto_counts ? std::max(charts, target) : charts * s * s;
      if (!count_target || count_corrections >= popt.max_count_corrections || predicted <= 0 ||
          std::abs(predicted - target) <= popt.count_tolerance * target)
        break;
      const double factor = std::sqrt(predicted / target);
      ++count_corrections;
      ctx.log().info("quad count correction {}: {} charts x {} predict {} quads for a target of {}; sizes x {}",
                     count_corrections, art.complex.charts.size(), s * s, predicted, target, factor);
      fopt.target_mu *= factor;
      fopt.target_eta *= factor;
      art.sizing.quad_x *= factor;
      art.sizing.quad_y *= factor;
      surface = prepared;
      working = constraints;
      round = -1;
      continue;
    }
    repair_failure = invalid_charts_message(std::to_string(round) + " repair round(s)");
    if (round >= repair_rounds) {
      if (subdivided_layout_is_valid(round, "")) break;
      throw NumericalFailure(repair_failure);
    }
    // Shrink the size where the charts failed: a size constraint on the input
    // faces of each region, at popt.repair_shrink times the size there now.
    // The fields start again from the prepared surface, so the curvature is
    // measured on the input and the refinement is not compounded.
    ctx.log().info("chart repair round {}: {} invalid region(s)", round + 1,
                   art.complex.invalid_regions.size());
    for (const auto& faces : art.complex.invalid_regions) {
      double log_size = 0;
      int n = 0;
      auto* sc = working.add_sizes();
      auto* idx = sc->mutable_region()->mutable_faces();
      std::vector<int> input_faces;
      for (int f : faces) {
        for (auto e : surface.mesh.fe_range(TriMesh::FaceHandle(f))) {
          log_size += std::min(art.fields.sizes.log_mu[e.idx()], art.fields.sizes.log_eta[e.idx()]);
          ++n;
        }
        if (f < int(surface.input_face_of.size()) && surface.input_face_of[f] >= 0)
          input_faces.push_back(surface.input_face_of[f]);
      }
      std::sort(input_faces.begin(), input_faces.end());
      input_faces.erase(std::unique(input_faces.begin(), input_faces.end()), input_faces.end());
      for (int f : input_faces) idx->add_indices(f);
      const double chart_size = std::exp(log_size / std::max(1, n));
      sc->set_size(popt.repair_shrink * surface.to_unit.length_to_input(chart_size / s));
    }
    failed_round_surface = std::move(surface);
    surface = prepared;
  }

  // 5. param
  {
    StageTimer t(ctx, report, "param");
    art.param = parameterize_charts(surface, art.fields, art.complex, popt.param, ctx);
    t.figure("charts", art.param.domains.size());
    t.figure("relaxation_rounds", art.param.relaxation_rounds);
    t.figure("pinned_sides", art.param.pinned_sides);
    t.figure("used_fallback", art.param.used_fallback ? 1 : 0);
    t.done();
  }
  // 6. quads
  QuadOptions qopt = popt.quads;  // the quads stage and the report read the same
  qopt.subdivision = s;
  if (options.has_flat_corner_angle()) qopt.count_options.flat_corner_degrees = options.flat_corner_angle();
  {
    StageTimer t(ctx, report, "quads");
    // A subdivided layout has charts smaller than the wave's: with s given,
    // the quads along their sides follow their length, so the quads keep their size.
    const SideCountOptions& co = qopt.count_options;
    if (auto_counts || subdivided_layout)
      qopt.counts = count_target && auto_counts
                        ? fit_side_counts(surface.mesh, art.param, constraints.targets().quads(), co)
                        : side_counts(surface.mesh, art.param, s, co);
    else
      qopt.counts = uniform_side_counts(surface.mesh, art.param, s, co);
    int triangles = 0, digons = 0;
    for (size_t c = 0; c < qopt.counts.flat_corner.size(); ++c)
      triangles += qopt.counts.flat_corner[c] >= 0, digons += qopt.counts.digon_corners[c][0] >= 0;
    art.quads = extract_quads(surface, art.fields, art.param, qopt, ctx);
    t.figure("quads", art.quads.mesh.n_faces());
    t.figure("vertices", art.quads.mesh.n_vertices());
    t.figure("subdivision", s);
    t.figure("subdivided_layout", subdivided_layout ? 1 : 0);
    t.figure("flat_corner_charts", triangles);
    t.figure("digon_charts", digons);
    t.figure("smoothing_moves", art.quads.smoothing.moves);
    t.figure("smoothing_refused", art.quads.smoothing.refused);
    t.figure("untangle_moves", art.quads.smoothing.untangle_moves);
    t.done();
  }
  // 7. report: the quality figures of the output against the input and the
  // stage results, so every caller (CLI, service) gets the same report.
  {
    StageTimer t(ctx, report, "report");
    ReportInputs in;
    in.findings = &art.findings;
    in.surface = &surface;
    in.fields = &art.fields;
    in.wave = &art.wave;
    in.complex = &art.complex;
    in.param = &art.param;
    in.version = WAVEQUAD_VERSION;
    in.quads = &art.quads;
    in.constraints = &constraints;
    in.options = &options;
    in.field_options = &fopt;
    in.wave_options = &wopt;
    in.msc_options = &popt.msc;
    in.param_options = &popt.param;
    in.quad_options = &qopt;
    in.quad_size_x = art.sizing.quad_x;
    in.quad_size_y = art.sizing.quad_y;
    in.sizing_rule = art.sizing.rule;
    in.subdivision_rule = art.sizing.subdivision_rule;
    in.chart_repair_rounds = repair_rounds;
    in.chart_repair_growth = repair_growth;
    fill_report(in, report, ctx);
    t.figure("singularities", report.singularities().count());
    t.figure("mean_abs_deviation_from_90", report.quads().mean_abs_deviation_from_90());
    t.figure("fit_error_median", report.fit_error().error().median());
    t.figure("hausdorff_relative", report.distances().hausdorff_relative());
    t.figure("inverted_quads", double(report.quads().inverted_quads()));
    if (report.quads().inverted_quads() > 0)
      ctx.log().warn("report: {} of {} quads are inverted (a corner's scaled Jacobian <= 0, the lowest {:.3g})",
                     report.quads().inverted_quads(), report.quads().quads(),
                     report.quads().scaled_jacobian().min());
    t.done();
  }
  out.mesh = art.quads.mesh;
  return out;
}

RemeshOutput remesh(const PolygonSoup& input, const wavequad::v1::Constraints& constraints,
                    const wavequad::v1::RemeshOptions& options, StageContext& ctx) {
  return remesh(input, constraints, options, ctx, PipelineOptions{}, nullptr);
}

}  // namespace wq
