#include <algorithm>
#include <cmath>
#include <string>

#include "core/common/errors.h"
#include "core/field/cross_field.h"
#include "core/field/curvature.h"
#include "core/field/features.h"
#include "core/field/field_constraints.h"
#include "core/field/fields.h"
#include "core/field/frames.h"
#include "core/field/geometry.h"
#include "core/field/size_field.h"
#include "core/field/tangent_space.h"
#include "core/mesh/refine.h"

namespace wq {

void apply_targets(const wavequad::v1::Constraints& c, const Surface& s, FieldOptions& opt) {
  const auto& t = c.targets();
  const double unit = s.to_unit.scale * opt.subdivision;
  switch (t.target_case()) {
    case wavequad::v1::Targets::kSize:
      if (!(t.size() > 0) || !std::isfinite(t.size()))
        throw InvalidInput("constraints.targets.size must be positive");
      opt.target_mu = opt.target_eta = t.size() * unit;
      break;
    case wavequad::v1::Targets::kSizeXy:
      if (!(t.size_xy().size_x() > 0) || !(t.size_xy().size_y() > 0) ||
          !std::isfinite(t.size_xy().size_x()) || !std::isfinite(t.size_xy().size_y()))
        throw InvalidInput("constraints.targets.size_xy needs positive size_x and size_y");
      opt.target_mu = t.size_xy().size_x() * unit;
      opt.target_eta = t.size_xy().size_y() * unit;
      break;
    case wavequad::v1::Targets::kQuads: {
      if (t.quads() == 0) throw InvalidInput("constraints.targets.quads must be positive");
      double area = 0;
      for (auto f : s.mesh.faces()) area += face_area(s.mesh, f);
      opt.target_mu = opt.target_eta = std::sqrt(area / t.quads()) * opt.subdivision;
      break;
    }
    default:
      break;
  }
}

namespace {

void check_options(const FieldOptions& o) {
  auto positive = [](double x, const char* name) {
    if (!(x > 0) || !std::isfinite(x))
      throw InvalidInput(std::string("field option ") + name + " must be positive");
  };
  positive(o.target_mu, "target_mu");
  positive(o.target_eta, "target_eta");
  positive(o.samples_per_chart_side, "samples_per_chart_side");
  positive(o.subdivision, "subdivision");
  if (o.w_size < 0 || o.w_smooth < 0 || o.w_aniso < 0)
    throw InvalidInput("field weights w_size, w_smooth, w_aniso must be non-negative");
  if (!(o.curvature_smoothing >= 0) || !std::isfinite(o.curvature_smoothing))
    throw InvalidInput("field option curvature_smoothing must be a non-negative number of charts");
  if (!(o.curvature_coherence >= 0) || !std::isfinite(o.curvature_coherence))
    throw InvalidInput("field option curvature_coherence must be a non-negative exponent");
  if (!(o.curvature_coherence_length >= 0) || !std::isfinite(o.curvature_coherence_length))
    throw InvalidInput("field option curvature_coherence_length must be a non-negative number of charts");
  if (o.curvature_rings < 1) throw InvalidInput("field option curvature_rings must be at least 1");
  if (!(o.refine_again_split_fraction >= 0 && o.refine_again_split_fraction <= 1))
    throw InvalidInput("field option refine_again_split_fraction must be in [0, 1]");
}

}  // namespace

FieldResult compute_fields(Surface& surface, const wavequad::v1::Constraints& constraints,
                           const FieldOptions& options, StageContext& ctx) {
  check_options(options);
  TriMesh& m = surface.mesh;
  if (m.n_faces() == 0) throw InvalidInput("fields: the surface has no faces");
  ResolvedConstraints rc = resolve_constraints(constraints, surface, options);
  const FieldOptions& opt = rc.options;

  FieldResult r;
  r.vertices_before_refinement = static_cast<int>(m.n_vertices());
  r.tangents = build_tangent_spaces(m);
  r.features = detect_features(m, r.tangents, rc.features, opt);
  std::vector<uint8_t> forced_corner(m.n_vertices(), 0);
  for (int v : rc.features.forced_corners) forced_corner[v] = 1;

  // The curvature comes from the mesh as given and is carried through
  // refinement, so the field does not depend on it.
  std::vector<Eigen::Matrix3d> tensors = curvature_tensors(m, opt, r.features.edge_is_feature);
  std::vector<double> coherence;  // measured in round 0, on the input mesh as the tensors are, and carried
  if (opt.curvature_smoothing > 0)
    tensors = smooth_tensors(m, tensors, opt.curvature_smoothing * std::min(opt.target_mu, opt.target_eta),
                             r.features.edge_is_feature);
  const int max_rounds = opt.refine ? std::max(0, opt.max_refinement_rounds) : 0;
  double last_split_fraction = -1;  // of the edges, in the last refinement round
  for (int round = 0;; ++round) {
    const double base = static_cast<double>(round) / (max_rounds + 1);
    const double span = 1.0 / (max_rounds + 1);
    if (round > 0) {
      r.tangents = build_tangent_spaces(m);
      forced_corner.resize(m.n_vertices(), 0);
      finish_features(m, r.tangents, forced_corner, opt, r.features);
    }
    ctx.progress(base, "curvature");
    r.curvature = curvature_from_tensors(m, r.tangents, tensors, opt);
    if (round == 0 && opt.curvature_coherence > 0)
      coherence = curvature_coherence(m, r.tangents, r.curvature,
                                      opt.curvature_coherence_length * std::min(opt.target_mu, opt.target_eta),
                                      r.features.edge_is_feature);
    for (size_t v = 0; v < coherence.size(); ++v)
      r.curvature.confidence[v] *= std::pow(coherence[v], opt.curvature_coherence);
    ctx.check_cancelled();
    ctx.progress(base + 0.2 * span, "cross field");
    auto strokes = stroke_targets(rc.strokes, surface, r.tangents, opt.stroke_max_distance);
    r.cross =
        compute_cross_field(m, r.tangents, r.features, r.curvature, strokes, opt, ctx);
    r.frames = compute_edge_frames(m, r.tangents, r.cross.vertex_angle, r.features);
    ctx.check_cancelled();
    ctx.progress(base + 0.5 * span, "size field");
    SizeProblem problem = build_size_problem(rc, surface, r.tangents, r.frames, r.curvature);
    problem.phase_chains = phase_chains(m, r.features);
    r.sizes = optimize_size_field(m, r.frames, problem, opt, ctx);
    ctx.log().debug("fields: corner spacing fitted on {} of {} lines, largest mismatch {:.3f} -> {:.3f} chart sides",
                    r.sizes.spacing_fitted_lines, r.sizes.spacing_lines, r.sizes.spacing_mismatch_before,
                    r.sizes.spacing_mismatch_after);
    if (round >= max_rounds) break;

    // Refinement: every edge at most min(mu, eta) / k_s long.
    std::vector<double> max_len(m.n_edges());
    int too_long = 0;
    for (auto e : m.edges()) {
      max_len[e.idx()] = std::min(r.sizes.mu(e.idx()), r.sizes.eta(e.idx())) / opt.samples_per_chart_side;
      too_long += m.calc_edge_length(e) > max_len[e.idx()];
    }
    if (ctx.log().should_log(spdlog::level::debug)) {  // the sort is for the log only
      std::vector<double> sorted = max_len;
      std::sort(sorted.begin(), sorted.end());
      ctx.log().debug("fields: round {} target {:.4g} x {:.4g}; edge bound min {:.4g} median {:.4g} max {:.4g}; "
                      "{} of {} edges too long",
                      round, opt.target_mu, opt.target_eta, sorted.front(), sorted[sorted.size() / 2],
                      sorted.back(), too_long, sorted.size());
    }
    // ALGORITHM.md §1.4: the fields are solved again only after a round that
    // split more than refine_again_split_fraction of the edges. They have
    // just been solved on this mesh, so the round's few remaining long edges
    // stay (fandisk at 2000 quads: 673 of 133380 edges).
    if (too_long == 0 || (last_split_fraction >= 0 && last_split_fraction <= opt.refine_again_split_fraction))
      break;
    ctx.progress(base + 0.9 * span, "refinement");
    RefineOptions ro;
    ro.max_vertices = opt.max_refined_vertices;
    auto tags = rc.vertex_tags();
    RefineResult rr = refine_to_lengths(surface, max_len, r.features.edge_is_feature, tags, ro, ctx);
    last_split_fraction = static_cast<double>(rr.split_edges) / static_cast<double>(max_len.size());
    carry_tensors(tensors, rr.split_ends);
    if (!coherence.empty())
      for (const auto& ends : rr.split_ends) coherence.push_back(0.5 * (coherence[ends[0]] + coherence[ends[1]]));
    ++r.refinement_rounds;
    ctx.log().debug("fields: refinement round {} split {} edges, flipped {} ({} vertices)",
                    r.refinement_rounds, rr.split_edges, rr.flipped_edges, m.n_vertices());
  }
  ctx.progress(1.0, "done");
  ctx.log().info("fields: {} feature edges, {} corners, {} singularities (index sum {}), "
                 "curl {:.4g} -> {:.4g}, {} -> {} vertices",
                 r.features.feature_edge_count(), r.features.corner_count(),
                 r.cross.singularities.size(), r.cross.index_sum(), r.sizes.curl_before,
                 r.sizes.curl_after, r.vertices_before_refinement, m.n_vertices());
  return r;
}

}  // namespace wq
