// The wave stage's speed and memory (issue: fandisk <= 0.4 s, igea <= 3 s on
// 2 cores). Fields come from the real pipeline (read_mesh, prepare_surface,
// choose_sizing, compute_fields) once per mesh, outside the timing; each
// benchmark then runs solve_wave alone. Also flat squares of the paper's
// sizes, whose fields are exact. Prints vertices after refinement,
// iterations, energies and the peak resident memory during the stage.
// OpenMesh's VectorT leaves its elements uninitialized by design; GCC 12
// flags the property push_back it instantiates. Silence it for the headers.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <benchmark/benchmark.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "core/common/errors.h"
#include "core/field/fields.h"
#include "core/mesh/io.h"
#include "core/mesh/primitives.h"
#include "core/mesh/validate.h"
#include "core/pipeline.h"
#include "core/solve/sparse_solver.h"
#include "core/wave/wave.h"
#include "../wave/flat_fields.h"
#pragma GCC diagnostic pop

namespace {

using namespace wq;

struct Case {
  Surface surface;
  FieldResult fields;
  WaveProblem problem;
  std::string error;
};

// VmHWM / VmRSS in MiB from /proc/self/status.
double status_mib(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) return std::stod(line.substr(std::string(key).size())) / 1024.0;
  return 0;
}
// Resets the peak so VmHWM afterwards is the peak of what runs in between.
void reset_peak_rss() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
}

Case& mesh_case(const std::string& file) {
  static std::map<std::string, std::unique_ptr<Case>> cache;
  auto& slot = cache[file];
  if (slot) return *slot;
  slot = std::make_unique<Case>();
  try {
    const PolygonSoup soup = read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/" + file);
    slot->surface = prepare_surface(soup);
    const wavequad::v1::Constraints constraints;
    const wavequad::v1::RemeshOptions options;
    const QuadSizing sizing = choose_sizing(slot->surface, constraints, options);
    FieldOptions fopt;
    fopt.subdivision = sizing.subdivision;
    fopt.target_mu = sizing.subdivision * sizing.quad_x;
    fopt.target_eta = sizing.subdivision * sizing.quad_y;
    StageContext ctx;
    const int before = static_cast<int>(slot->surface.mesh.n_vertices());
    slot->fields = compute_fields(slot->surface, constraints, fopt, ctx);
    slot->problem = make_wave_problem(slot->surface.mesh, slot->fields);
    std::printf("%s: %d -> %zu vertices after refinement, %zu features, %zu corners, s = %d\n",
                file.c_str(), before, slot->surface.mesh.n_vertices(),
                slot->fields.features.feature_edge_count(), slot->fields.features.corner_count(),
                sizing.subdivision);
  } catch (const std::exception& e) {
    slot->error = e.what();
  }
  return *slot;
}

Case& square_case(int n) {
  static std::map<int, std::unique_ptr<Case>> cache;
  auto& slot = cache[n];
  if (slot) return *slot;
  slot = std::make_unique<Case>();
  test::FlatCase flat = test::make_flat_square(n, 0.0, 0.2, 0.125);
  slot->fields = flat.fields;
  slot->surface = surface_as_is(flat.mesh);
  slot->problem = make_wave_problem(slot->surface.mesh, slot->fields);
  return *slot;
}

void run(benchmark::State& state, Case& c, const WaveOptions& options) {
  if (!c.error.empty()) {
    state.SkipWithError(c.error.c_str());
    return;
  }
  WaveResult r;
  const double rss_before = status_mib("VmRSS:");
  reset_peak_rss();
  for (auto _ : state) {
    StageContext ctx;
    r = solve_wave(c.problem, options, ctx);
    benchmark::DoNotOptimize(r.f.data());
  }
  state.counters["vertices"] = c.problem.num_vertices;
  state.counters["iterations"] = r.iterations;
  state.counters["inv_iter"] = r.init_iterations;
  state.counters["E"] = r.energy();
  state.counters["E_edge"] = r.edge_energy;
  state.counters["E_init"] = r.init_energy;
  state.counters["peak_MiB"] = status_mib("VmHWM:");
  state.counters["base_MiB"] = rss_before;
}

void register_all() {
  std::printf("sparse backend: %s\n", SparseSolver::backend());
  WaveOptions direct;
  WaveOptions indirect;
  indirect.method = WaveMethod::Indirect;
  WaveOptions seed;
  seed.init = WaveInit::Seed;
  const auto unit = benchmark::kMillisecond;
  for (int n : {160, 370}) {
    benchmark::RegisterBenchmark(("wave/square" + std::to_string(n)).c_str(),
                                 [n, direct](benchmark::State& s) { run(s, square_case(n), direct); })
        ->Iterations(1)->Unit(unit)->UseRealTime();
  }
  for (const char* file : {"fandisk.off", "bunny_pmp.off", "igea.ply"}) {
    const std::string f = file;
    benchmark::RegisterBenchmark(("wave/" + f + "/direct").c_str(),
                                 [f, direct](benchmark::State& s) { run(s, mesh_case(f), direct); })
        ->Iterations(1)->Unit(unit)->UseRealTime();
    if (f != "igea.ply")
      benchmark::RegisterBenchmark(("wave/" + f + "/indirect").c_str(),
                                   [f, indirect](benchmark::State& s) { run(s, mesh_case(f), indirect); })
          ->Iterations(1)->Unit(unit)->UseRealTime();
  }
  benchmark::RegisterBenchmark("wave/fandisk.off/seed-init",
                               [seed](benchmark::State& s) { run(s, mesh_case("fandisk.off"), seed); })
      ->Iterations(1)->Unit(unit)->UseRealTime();
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  register_all();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
