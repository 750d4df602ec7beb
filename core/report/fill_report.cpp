#include "core/report/fill_report.h"

#include <cmath>
#include <map>
#include <sstream>

#include "core/common/errors.h"
#include "core/mesh/closest_point.h"
#include "core/report/statistics.h"

namespace wq {

namespace v1 = wavequad::v1;

namespace {

Surface input_units(const Surface& s) {
  Surface out;
  out.mesh = s.mesh;
  for (auto v : out.mesh.vertices()) out.mesh.set_point(v, to_om(s.to_unit.to_input(to_eigen(s.mesh.point(v)))));
  return out;
}

void fill_fields(const Surface* surface, const FieldResult& f, v1::FieldStageReport& r) {
  r.set_vertices_before_refinement(uint64_t(std::max(0, f.vertices_before_refinement)));
  if (surface) {
    r.set_refined_vertices(surface->mesh.n_vertices());
    r.set_refined_faces(surface->mesh.n_faces());
  }
  r.set_refinement_rounds(uint32_t(std::max(0, f.refinement_rounds)));
  uint64_t fe = 0, fc = 0;
  for (auto x : f.features.edge_is_feature) fe += x ? 1 : 0;
  for (auto x : f.features.vertex_is_corner) fc += x ? 1 : 0;
  r.set_feature_edges(fe);
  r.set_feature_corners(fc);
  r.set_feature_polylines(f.features.polylines.size());
  r.set_cross_field_singularities(f.cross.singularities.size());
  r.set_curl_before(f.sizes.curl_before);
  r.set_curl_after(f.sizes.curl_after);
  r.set_size_term(f.sizes.size_term);
  r.set_smooth_term(f.sizes.smooth_term);
  r.set_aniso_term(f.sizes.aniso_term);
  r.set_corner_spaced_lines(f.sizes.spacing_lines);
  r.set_corner_spacing_mismatch(f.sizes.spacing_mismatch_after);
  std::vector<double> mu, eta;
  for (double x : f.sizes.log_mu) mu.push_back(std::exp(x));
  for (double x : f.sizes.log_eta) eta.push_back(std::exp(x));
  *r.mutable_mu() = summarize(std::move(mu));
  *r.mutable_eta() = summarize(std::move(eta));
}

void fill_wave(const WaveResult& w, v1::WaveStageReport& r) {
  r.set_iterations(uint32_t(std::max(0, w.iterations)));
  r.set_edge_energy(w.edge_energy);
  r.set_norm_energy(w.norm_energy);
  r.set_rank_energy(w.rank_energy);
  r.set_total_energy(w.edge_energy + w.norm_energy + w.rank_energy);
  *r.mutable_vertex_residual() = summarize(w.vertex_residual);
  r.set_corner_lines(uint64_t(std::max(0, w.corner_parity.lines)));
  r.set_corner_parity_violations(uint64_t(std::max(0, w.corner_parity.violated)));
  *r.mutable_amplitude() = summarize(w.amplitude.amplitude);
  r.set_unit_amplitude_share(w.amplitude.unit_share);
  *r.mutable_corner_amplitude() = summarize(w.amplitude.corner_amplitude);
  r.set_weak_corners(uint64_t(std::max(0, w.amplitude.weak_corners)));
}

void fill_msc(const QuasiDualComplex& c, v1::MscStageReport& r) {
  uint64_t mn = 0, sd = 0, mx = 0;
  for (const auto& p : c.critical_points) {
    if (p.kind == CriticalKind::Minimum) ++mn;
    if (p.kind == CriticalKind::Saddle) ++sd;
    if (p.kind == CriticalKind::Maximum) ++mx;
  }
  r.set_minima(mn);
  r.set_saddles(sd);
  r.set_maxima(mx);
  r.set_critical_points(c.critical_points.size());
  r.set_cancelled_pairs(uint32_t(std::max(0, c.cancelled_pairs)));
  r.set_nodes(c.nodes.size());
  r.set_edges(c.edges.size());
  r.set_charts(c.charts.size());
  r.set_invalid_regions(c.invalid_regions.size());
}

void fill_param(const ChartParameterization& p, v1::ParamStageReport& r) {
  r.set_charts(p.domains.size());
  r.set_relaxation_rounds(uint32_t(std::max(0, p.relaxation_rounds)));
  r.set_used_fallback(p.used_fallback);
  std::vector<double> w, h, a;
  for (const auto& d : p.domains) {
    w.push_back(d.width);
    h.push_back(d.height);
    if (d.height > 0) a.push_back(d.width / d.height);
  }
  *r.mutable_chart_width() = summarize(std::move(w));
  *r.mutable_chart_height() = summarize(std::move(h));
  *r.mutable_chart_aspect() = summarize(std::move(a));
}

const char* wave_init_name(WaveInit i) { return i == WaveInit::Seed ? "seed" : "linear"; }
const char* wave_method_name(WaveMethod m) { return m == WaveMethod::Indirect ? "indirect" : "direct"; }

void fill_effective(const ReportInputs& in, v1::EffectiveOptions& e) {
  if (const FieldOptions* f = in.field_options) {
    e.set_feature_angle_deg(f->feature_angle_deg);
    e.set_corner_angle_deg(f->corner_angle_deg);
    e.set_curvature_alignment(f->curvature_alignment);
    e.set_stroke_weight(f->stroke_weight);
    e.set_w_size(f->w_size);
    e.set_w_smooth(f->w_smooth);
    e.set_w_aniso(f->w_aniso);
    e.set_curvature_smoothing(f->curvature_smoothing);
    e.set_curvature_coherence(f->curvature_coherence);
    e.set_max_curvature_ratio(f->max_curvature_ratio);
    e.set_samples_per_chart_side(f->samples_per_chart_side);
    e.set_max_refined_vertices(f->max_refined_vertices);
    e.set_fit_corner_spacing(f->fit_corner_spacing);
    e.set_target_mu(f->target_mu);
    e.set_target_eta(f->target_eta);
  }
  if (const WaveOptions* w = in.wave_options) {
    e.set_w_norm(w->w_norm);
    e.set_w_rank(w->w_rank);
    e.set_corner_weight(w->corner_norm_weight);
    e.set_wave_init(wave_init_name(w->init));
    e.set_wave_method(wave_method_name(w->method));
    e.set_wave_max_iterations(uint32_t(std::max(0, w->max_iterations)));
  }
  if (in.msc_options) e.set_persistence(in.msc_options->persistence);
  if (const ParamOptions* p = in.param_options) {
    e.set_max_relaxation_rounds(uint32_t(std::max(0, p->max_relaxation_rounds)));
    e.set_relax(p->relax);
  }
  if (in.quad_options) e.set_subdivision(uint32_t(std::max(0, in.quad_options->subdivision)));
  if (in.surface) {
    e.set_quad_size_x(in.surface->to_unit.length_to_input(in.quad_size_x));
    e.set_quad_size_y(in.surface->to_unit.length_to_input(in.quad_size_y));
  }
  e.set_sizing_rule(in.sizing_rule);
  e.set_subdivision_rule(in.subdivision_rule);
  if (in.chart_repair_rounds >= 0) e.set_chart_repair_rounds(uint32_t(in.chart_repair_rounds));
  if (in.chart_repair_growth > 0) e.set_chart_repair_growth(in.chart_repair_growth);
}

}  // namespace

v1::InputReport input_report(const MeshFindings& f) {
  v1::InputReport r;
  const Topology& t = f.input;
  r.set_vertices(uint64_t(t.vertices));
  r.set_faces(uint64_t(t.faces));
  r.set_polygons_not_triangles(uint64_t(f.polygons_not_triangles));
  r.set_edges(uint64_t(t.edges));
  r.set_euler_characteristic(t.euler_characteristic);
  r.set_components(uint32_t(t.components));
  r.set_boundary_loops(uint32_t(t.boundary_loops));
  r.set_genus(t.genus ? int32_t(*t.genus) : -1);
  r.set_manifold(t.manifold);
  r.set_closed(t.manifold && t.boundary_edges == 0);
  set_point(r.mutable_bbox_min(), f.bbox_min);
  set_point(r.mutable_bbox_max(), f.bbox_max);
  r.set_bbox_diagonal(f.bbox_diagonal);
  *r.mutable_edge_length() = to_statistics(f.edge_lengths);
  r.set_sharp_edges(uint64_t(f.sharp_edges));
  r.set_sharp_angle_deg(f.sharp_angle_degrees);

  // Every finding kind the validation names, the empty ones left out.
  for (const auto& item : f.items()) {
    if (item.count == 0) continue;
    auto* out = r.add_findings();
    out->set_kind(item.kind);
    out->set_count(uint64_t(item.count));
    std::ostringstream d;
    d << item.count << " " << item.what;
    if (!item.examples.empty()) {
      d << (item.edges ? ", first (vertex pairs):" : ", first:");
      for (size_t i = 0; i < item.examples.size(); ++i)
        d << (item.edges && i % 2 ? "-" : " ") << item.examples[i];
    }
    out->set_detail(d.str());
    for (auto x : item.examples) out->add_examples(x);
  }

  if (f.repaired) {
    const Topology& rt = f.result;
    r.set_repaired_vertices(uint64_t(rt.used_vertices));
    r.set_repaired_faces(uint64_t(rt.faces));
    r.set_repaired_edges(uint64_t(rt.edges));
    r.set_repaired_euler_characteristic(rt.euler_characteristic);
    r.set_repaired_components(uint32_t(rt.components));
    r.set_repaired_boundary_loops(uint32_t(rt.boundary_loops));
    r.set_repaired_genus(rt.genus ? int32_t(*rt.genus) : -1);
  }
  for (const auto& rep : f.repairs) {
    auto* out = r.add_repairs();
    out->set_action(rep.action);
    out->set_count(uint64_t(std::max<int64_t>(0, rep.count)));
    out->set_detail(rep.detail);
  }
  return r;
}

v1::SingularityReport singularity_report(const QuadMesh& quads, const Surface* surface, size_t max_listed) {
  v1::SingularityReport r;
  const auto sing = find_singularities(quads);
  r.set_count(sing.size());

  // Nearest input vertex: a point tree over the surface vertices that came
  // from the input, in input units.
  PointTree tree;
  std::vector<int> input_index;
  if (surface) {
    std::vector<PointTree::Primitive> pts;
    const auto& m = surface->mesh;
    for (auto v : m.vertices()) {
      const int iv = v.idx() < int(surface->input_vertex_of.size()) ? surface->input_vertex_of[v.idx()] : -1;
      if (iv < 0) continue;
      pts.push_back({surface->to_unit.to_input(to_eigen(m.point(v)))});
      input_index.push_back(iv);
    }
    tree = PointTree(std::move(pts));
  }

  std::map<int, uint64_t> by_valence;
  uint64_t boundary = 0;
  for (const auto& s : sing) {
    if (s.on_boundary)
      ++boundary;
    else
      ++by_valence[s.valence];
    if (size_t(r.singularities_size()) >= max_listed) continue;
    auto* out = r.add_singularities();
    out->set_vertex(uint64_t(s.vertex));
    out->set_valence(uint32_t(s.valence));
    out->set_on_boundary(s.on_boundary);
    out->set_regular_valence(uint32_t(s.regular_valence));
    set_point(out->mutable_position(), s.position);
    out->set_nearest_input_vertex(-1);
    if (!tree.empty()) {
      const ClosestHit hit = tree.closest(s.position);
      out->set_nearest_input_vertex(input_index[hit.index]);
      out->set_distance_to_input_vertex(hit.distance);
    }
  }
  for (auto [valence, count] : by_valence) {
    auto* vc = r.add_interior_valences();
    vc->set_valence(uint32_t(valence));
    vc->set_count(count);
  }
  r.set_boundary(boundary);
  return r;
}

void fill_report(const ReportInputs& in, v1::Report& report, StageContext& ctx, const ReportOptions& options) {
  ctx.progress(0.0, "report");
  if (!in.version.empty()) report.set_version(in.version);
  if (in.findings) *report.mutable_input() = input_report(*in.findings);
  if (in.fields) fill_fields(in.surface, *in.fields, *report.mutable_fields());
  if (in.wave) fill_wave(*in.wave, *report.mutable_wave());
  if (in.complex) fill_msc(*in.complex, *report.mutable_msc());
  if (in.param) fill_param(*in.param, *report.mutable_param());
  if (in.constraints) *report.mutable_constraints() = *in.constraints;
  if (in.options) *report.mutable_options() = *in.options;
  fill_effective(in, *report.mutable_effective());

  const QuadMesh* quads = in.quads ? &in.quads->mesh : in.quad_mesh;
  if (!quads) {
    ctx.progress(1.0, "no quads");
    return;
  }
  ctx.check_cancelled();
  *report.mutable_singularities() = singularity_report(*quads, in.surface, options.max_listed_singularities);
  *report.mutable_quads() = measure_quads(*quads, options.quads);
  ctx.progress(0.2, "quad quality");
  ctx.check_cancelled();

  // Fit error needs the size field; a FieldResult without one (features only)
  // skips it.
  if (in.surface && in.fields && !in.fields->sizes.log_mu.empty()) {
    FitErrorInputs fit;
    fit.quads = quads;
    fit.surface = in.surface;
    fit.fields = in.fields;
    fit.param = in.param;
    fit.quad_chart = in.quads ? &in.quads->quad_chart : nullptr;
    *report.mutable_fit_error() = summarize_fit_errors(quad_fit_errors(fit, options.fit), options.fit);
  }
  ctx.progress(0.4, "fit error");
  ctx.check_cancelled();

  if (in.surface && options.measure_distances) {
    const Surface input = input_units(*in.surface);
    const double diagonal = in.findings && in.findings->bbox_diagonal > 0 ? in.findings->bbox_diagonal
                                                                        : bbox_diagonal(input.mesh);
    *report.mutable_distances() = measure_distances(*quads, input.mesh, options.distances, diagonal);
    ctx.progress(0.8, "distances");
    ctx.check_cancelled();
    if (in.fields && in.fields->features.edge_is_feature.size() == input.mesh.n_edges()) {
      std::vector<SegmentTree::Primitive> feature_edges;
      for (auto e : input.mesh.edges())
        if (in.fields->features.edge_is_feature[e.idx()])
          feature_edges.push_back({to_eigen(input.mesh.point(e.v0())), to_eigen(input.mesh.point(e.v1()))});
      *report.mutable_feature_alignment() =
          measure_feature_alignment(*quads, feature_edges, diagonal, options.distances);
    }
  }
  ctx.progress(1.0, "report");
}

}  // namespace wq
