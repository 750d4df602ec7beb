// The msc stage's speed (target: fandisk-sized inputs well under 0.2 s,
// O(n log n)). Fields and wave come from the real stages once per mesh,
// outside the timing; each benchmark runs build_quasi_dual alone and prints
// the counts: critical points, cancelled pairs, cells, charts, invalid
// regions. Also flat tori of growing size with the analytic wave, for the
// scaling.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "core/field/fields.h"
#include "core/mesh/io.h"
#include "core/mesh/primitives.h"
#include "core/mesh/validate.h"
#include "core/msc/quasi_dual.h"
#include "core/pipeline.h"
#include "core/wave/wave.h"

namespace {

using namespace wq;

struct Case {
  Surface surface;
  FieldResult fields;
  WaveResult wave;
  std::string error;
};

Case& mesh_case(const std::string& file, double quads) {
  static std::map<std::string, std::unique_ptr<Case>> cache;
  auto& slot = cache[file + std::to_string(quads)];
  if (slot) return *slot;
  slot = std::make_unique<Case>();
  try {
    slot->surface = prepare_surface(read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/" + file));
    wavequad::v1::Constraints constraints;
    constraints.mutable_targets()->set_quads(static_cast<uint32_t>(quads));
    const QuadSizing sizing = choose_sizing(slot->surface, constraints, wavequad::v1::RemeshOptions{});
    FieldOptions fopt;
    set_chart_targets(sizing, fopt);
    StageContext ctx;
    slot->fields = compute_fields(slot->surface, constraints, fopt, ctx);
    slot->wave = solve_wave(slot->surface, slot->fields, WaveOptions{}, ctx);
  } catch (const std::exception& e) {
    slot->error = e.what();
  }
  return *slot;
}

void report(benchmark::State& state, const Surface& s, const QuasiDualComplex& q) {
  state.counters["vertices"] = static_cast<double>(s.mesh.n_vertices());
  state.counters["minima"] = q.minima;
  state.counters["saddles"] = q.saddles;
  state.counters["maxima"] = q.maxima;
  state.counters["cancelled"] = q.cancelled_pairs;
  state.counters["cells"] = q.cells;
  state.counters["charts"] = static_cast<double>(q.charts.size());
  state.counters["invalid"] = static_cast<double>(q.invalid_regions.size());
  state.counters["failed_diagonals"] = q.failed_diagonals;
}

void BM_MscMesh(benchmark::State& state, const std::string& file, double quads) {
  Case& c = mesh_case(file, quads);
  if (!c.error.empty()) {
    state.SkipWithError(c.error.c_str());
    return;
  }
  StageContext ctx;
  QuasiDualComplex q;
  for (auto _ : state) {
    q = build_quasi_dual(c.surface, c.fields, c.wave, MscOptions{}, ctx);
    benchmark::DoNotOptimize(q.charts.data());
  }
  report(state, c.surface, q);
}

// Torus (R = 3, r = 1) with F = cos(a u) cos(a v) in its angle coordinates:
// 16 edges per wave period in both directions, 4 a^2 charts.
void BM_MscTorus(benchmark::State& state) {
  const int a = static_cast<int>(state.range(0));
  Surface s = surface_as_is(make_torus(3.0, 1.0, 16 * a, 16 * a));
  WaveResult w;
  w.f.resize(s.mesh.n_vertices());
  for (auto vh : s.mesh.vertices()) {
    const auto p = s.mesh.point(vh);
    const double u = std::atan2(p[1], p[0]);
    const double v = std::atan2(p[2], std::hypot(p[0], p[1]) - 3.0);
    w.f[vh.idx()] = Eigen::Vector4d(std::cos(a * u) * std::cos(a * v), 0, 0, 0);
  }
  StageContext ctx;
  QuasiDualComplex q;
  for (auto _ : state) {
    q = build_quasi_dual(s, FieldResult{}, w, MscOptions{}, ctx);
    benchmark::DoNotOptimize(q.charts.data());
  }
  report(state, s, q);
  state.SetComplexityN(static_cast<int64_t>(s.mesh.n_vertices()));
}

}  // namespace

BENCHMARK_CAPTURE(BM_MscMesh, fandisk_5000, std::string("fandisk.off"), 5000.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MscMesh, torus_2000, std::string("torus.obj"), 2000.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MscMesh, igea_5000, std::string("igea.ply"), 5000.0)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MscTorus)->RangeMultiplier(2)->Range(2, 16)->Unit(benchmark::kMillisecond)->Complexity();

BENCHMARK_MAIN();
