// Refinement figures (refine_to_lengths alone): fandisk (many feature edges)
// and the decimated bunny, refined to the bound the field stage asks for at
// 2000 quads: chart = 6 x sqrt(area / 2000), edges at most chart / 8.
//  - Uniform: that bound on every edge, edges sharper than 45 degrees (and
//    boundaries) flagged as features.
//  - FieldBounds: the per-edge bound min(mu, eta) / k_s of the first size
//    field (compute_fields without refinement, outside the timing) and its
//    feature edges, as in the first refinement round of the field stage.
// Counters: vertices before/after, split and flipped edges.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include "core/field/fields.h"
#include "core/field/geometry.h"
#include "core/mesh/io.h"
#include "core/mesh/refine.h"
#include "core/mesh/validate.h"

namespace {

struct Case {
  wq::Surface surface;
  std::vector<double> max_length;
  std::vector<uint8_t> edge_flag;
  std::vector<uint8_t> corner;  // a vertex tag, so the tag path is timed too
};

std::string path(const char* name) { return std::string(WAVEQUAD_SHARED_MESHES) + "/" + name; }

double area(const wq::TriMesh& m) {
  double a = 0;
  for (auto f : m.faces()) a += wq::face_area(m, f);
  return a;
}

// The 2000-quad chart size of the pipeline's default subdivision (6).
double chart_size(const wq::TriMesh& m) { return 6.0 * std::sqrt(area(m) / 2000.0); }

Case uniform_case(const char* name) {
  Case c{wq::prepare_surface(wq::read_mesh(path(name))), {}, {}, {}};
  const wq::TriMesh& m = c.surface.mesh;
  c.max_length.assign(m.n_edges(), chart_size(m) / 8.0);
  c.edge_flag.assign(m.n_edges(), 0);
  for (auto e : m.edges()) {
    if (m.is_boundary(e)) {
      c.edge_flag[e.idx()] = 1;
      continue;
    }
    auto n0 = m.calc_face_normal(m.face_handle(m.halfedge_handle(e, 0)));
    auto n1 = m.calc_face_normal(m.face_handle(m.halfedge_handle(e, 1)));
    c.edge_flag[e.idx()] = OpenMesh::dot(n0, n1) < std::cos(45.0 * M_PI / 180.0);
  }
  c.corner.assign(m.n_vertices(), 0);
  return c;
}

Case field_case(const char* name) {
  Case c{wq::prepare_surface(wq::read_mesh(path(name))), {}, {}, {}};
  const wq::TriMesh& m = c.surface.mesh;
  wq::FieldOptions opt;
  opt.refine = false;
  opt.target_mu = opt.target_eta = chart_size(m);
  wq::StageContext ctx;
  wq::FieldResult r = wq::compute_fields(c.surface, {}, opt, ctx);
  c.max_length.resize(m.n_edges());
  for (auto e : m.edges())
    c.max_length[e.idx()] =
        std::min(r.sizes.mu(e.idx()), r.sizes.eta(e.idx())) / opt.samples_per_chart_side;
  c.edge_flag = r.features.edge_is_feature;
  c.corner = r.features.vertex_is_corner;
  return c;
}

const Case& cached(const char* name, bool field) {
  static std::map<std::pair<std::string, bool>, Case> cache;
  auto key = std::make_pair(std::string(name), field);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, field ? field_case(name) : uniform_case(name)).first;
  return it->second;
}

void BM_Refine(benchmark::State& state, const char* name, bool field) {
  if (!std::filesystem::exists(path(name))) {
    state.SkipWithError("shared mesh missing");
    return;
  }
  const Case& input = cached(name, field);
  wq::RefineResult r;
  size_t vertices = 0;
  for (auto _ : state) {
    state.PauseTiming();
    Case c = input;
    state.ResumeTiming();
    wq::StageContext ctx;
    r = wq::refine_to_lengths(c.surface, c.max_length, c.edge_flag, {&c.corner}, wq::RefineOptions{},
                              ctx);
    vertices = c.surface.mesh.n_vertices();
  }
  state.counters["vertices_in"] = static_cast<double>(input.surface.mesh.n_vertices());
  state.counters["vertices_out"] = static_cast<double>(vertices);
  state.counters["split"] = r.split_edges;
  state.counters["flipped"] = r.flipped_edges;
}

}  // namespace

BENCHMARK_CAPTURE(BM_Refine, UniformFandisk, "fandisk.off", false)
    ->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Refine, UniformBunny, "bunny_decimated_libigl.off", false)
    ->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Refine, FieldBoundsFandisk, "fandisk.off", true)
    ->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Refine, FieldBoundsBunny, "bunny_decimated_libigl.off", true)
    ->Unit(benchmark::kMillisecond)->Iterations(1);

BENCHMARK_MAIN();
