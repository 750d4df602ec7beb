// The wave stage's speed and memory (issue: fandisk <= 0.4 s, igea <= 3 s on
// 2 cores). Fields come from the real pipeline (read_mesh, prepare_surface,
// choose_sizing, compute_fields) once per mesh, outside the timing; each
// benchmark then runs solve_wave alone. Also flat squares of the paper's
// sizes, whose fields are exact. Prints vertices after refinement,
// iterations, seconds per iteration, energies and the peak resident memory
// during the stage; torus and eight at 2000 quads (as `remesh --quads 2000`)
// also with the stall criterion off, and wave/factor/* times one
// factorization of the wave's two-ring pattern per sparse backend.
//
// Measured 2026-12-13 (shared 2-core machine, load 5-10, so CPU seconds):
// - One factorization, CPU ms, supernodal / CHOLMOD simplicial / Eigen LDLT:
//   torus@2000q 11167 unknowns 74 / 131 / 88; eight@2000q 40096: 257 / 1331
//   / 850; eight@3500q 45188: 309 / 1653 / 1164. Supernodal wins from 11K on.
// - torus@2000q whole `remesh` CPU: 200 LM iterations 13.5 s supernodal,
//   33.6 s simplicial.
// - Stall (torus@2000q, msc counts maxima/minima/saddles/charts/invalid):
//   200 iterations 28/28/56/56/0; window 10, tolerance 3e-3 stops at 84-87
//   iterations with the same 28/28/56/56/0 and no cancelled pair; tolerance
//   1e-2 stops at 29 with the same counts but one cancelled pair (not yet
//   settled), hence 3e-3.
// OpenMesh's VectorT leaves its elements uninitialized by design; GCC 12
// flags the property push_back it instantiates. Silence it for the headers.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <sys/resource.h>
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
// CPU seconds of this process (user + system): on a shared machine the wall
// clock also counts other people's work.
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
// Resets the peak so VmHWM afterwards is the peak of what runs in between.
void reset_peak_rss() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
}

// quads = 0: the default target (input triangles / 8).
Case& mesh_case(const std::string& file, int quads = 0) {
  static std::map<std::pair<std::string, int>, std::unique_ptr<Case>> cache;
  auto& slot = cache[{file, quads}];
  if (slot) return *slot;
  slot = std::make_unique<Case>();
  try {
    const PolygonSoup soup = read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/" + file);
    slot->surface = prepare_surface(soup);
    wavequad::v1::Constraints constraints;
    if (quads > 0) constraints.mutable_targets()->set_quads(quads);
    const wavequad::v1::RemeshOptions options;
    const QuadSizing sizing = choose_sizing(slot->surface, constraints, options);
    FieldOptions fopt;
    set_chart_targets(sizing, fopt);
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
  double seconds = 0, cpu = 0;
  for (auto _ : state) {
    StageContext ctx;
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    r = solve_wave(c.problem, options, ctx);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    cpu = cpu_seconds() - c0;
    benchmark::DoNotOptimize(r.f.data());
  }
  state.counters["vertices"] = c.problem.num_vertices;
  state.counters["iterations"] = r.iterations;
  state.counters["accepted"] = r.accepted_steps;
  state.counters["total_s"] = seconds;
  state.counters["s_per_iter"] = r.iterations > 0 ? seconds / r.iterations : 0.0;
  state.counters["cpu_s"] = cpu;
  state.counters["cpu_s_per_iter"] = r.iterations > 0 ? cpu / r.iterations : 0.0;
  state.SetLabel(r.stop_reason);
  state.counters["inv_iter"] = r.init_iterations;
  state.counters["E"] = r.energy();
  state.counters["E_edge"] = r.edge_energy;
  state.counters["E_init"] = r.init_energy;
  state.counters["peak_MiB"] = status_mib("VmHWM:");
  state.counters["base_MiB"] = rss_before;
}

// One numeric factorization of a matrix with the wave's Schur pattern (the
// closed two-ring of every vertex): (L + I)^2 for the edge graph's
// Laplacian L, SPD with exactly that pattern. Best CPU time of 3 after one
// analysis.
void factor(benchmark::State& state, Case& c, SparseBackend backend) {
  if (!c.error.empty()) {
    state.SkipWithError(c.error.c_str());
    return;
  }
  const int n = c.problem.num_vertices;
  std::vector<Eigen::Triplet<double>> t;
  for (int v = 0; v < n; ++v) t.emplace_back(v, v, 1.0);
  for (const WaveEdge& e : c.problem.edges) {
    t.emplace_back(e.v0, e.v0, 1.0);
    t.emplace_back(e.v1, e.v1, 1.0);
    t.emplace_back(e.v0, e.v1, -1.0);
    t.emplace_back(e.v1, e.v0, -1.0);
  }
  SparseMatrix l(n, n);
  l.setFromTriplets(t.begin(), t.end());
  const SparseMatrix full = l * l;
  const SparseMatrix lower = full.triangularView<Eigen::Lower>();
  SparseSolverOptions o;
  o.backend = backend;
  SparseSolver solver(o);
  solver.analyze(lower);
  double best = 1e300;
  for (auto _ : state) {
    for (int k = 0; k < 3; ++k) {
      const double c0 = cpu_seconds();
      solver.factorize(lower, "benchmark");
      best = std::min(best, cpu_seconds() - c0);
    }
  }
  state.counters["unknowns"] = n;
  state.counters["nnz_lower"] = static_cast<double>(lower.nonZeros());
  state.counters["factor_cpu_ms"] = 1e3 * best;
  state.SetLabel(solver.active_backend());
}

void register_all() {
  std::printf("sparse backend: %s (auto: supernodal from %d unknowns)\n", SparseSolver::backend(),
              SparseSolver::default_supernodal_min_size());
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
  // The sizes `remesh --quads 2000` gives: torus ~11K, eight ~40K vertices.
  WaveOptions no_stall;
  no_stall.stall_window = 0;
  for (const char* file : {"torus.obj", "eight.off"}) {
    const std::string f = file;
    benchmark::RegisterBenchmark(("wave/" + f + "@2000q/direct").c_str(),
                                 [f, direct](benchmark::State& s) { run(s, mesh_case(f, 2000), direct); })
        ->Iterations(1)->Unit(unit)->UseRealTime();
    benchmark::RegisterBenchmark(("wave/" + f + "@2000q/direct-no-stall").c_str(),
                                 [f, no_stall](benchmark::State& s) { run(s, mesh_case(f, 2000), no_stall); })
        ->Iterations(1)->Unit(unit)->UseRealTime();
  }
  for (const auto& [f, q] : {std::pair<std::string, int>{"fandisk.off", 0}, {"torus.obj", 2000}, {"eight.off", 2000},
                             {"eight.off", 3500}}) {
    for (const auto& [name, b] : {std::pair<const char*, SparseBackend>{"supernodal", SparseBackend::CholmodSupernodal},
                                  {"simplicial", SparseBackend::CholmodSimplicial},
                                  {"eigen-ldlt", SparseBackend::EigenLdlt}}) {
      const SparseBackend backend = b;
      const std::string file = f;
      const int quads = q;
      benchmark::RegisterBenchmark(("wave/factor/" + f + "@" + std::to_string(q) + "q/" + name).c_str(),
                                   [file, quads, backend](benchmark::State& s) {
                                     factor(s, mesh_case(file, quads), backend);
                                   })
          ->Iterations(1)->Unit(unit)->UseRealTime();
    }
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
