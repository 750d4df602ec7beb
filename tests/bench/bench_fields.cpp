// Wall time of the field stage (features, cross field, size field,
// refinement) on fandisk and igea, and the vertex count after refinement.
#include <benchmark/benchmark.h>

#include <string>

#include "core/field/fields.h"
#include "core/mesh/io.h"
#include "core/mesh/validate.h"
#include "core/solve/sparse_solver.h"

namespace {

void run(benchmark::State& state, const std::string& name, bool refine) {
  const wq::Surface input =
      wq::prepare_surface(wq::read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/" + name));
  wq::FieldOptions opt;
  opt.refine = refine;
  size_t vertices = 0, singularities = 0;
  for (auto _ : state) {
    state.PauseTiming();
    wq::Surface s = input;
    state.ResumeTiming();
    wq::StageContext ctx;
    wq::FieldResult r = wq::compute_fields(s, {}, opt, ctx);
    vertices = s.mesh.n_vertices();
    singularities = r.cross.singularities.size();
    benchmark::DoNotOptimize(r);
  }
  state.counters["vertices_in"] = static_cast<double>(input.mesh.n_vertices());
  state.counters["vertices_out"] = static_cast<double>(vertices);
  state.counters["singularities"] = static_cast<double>(singularities);
  state.SetLabel(wq::SparseSolver::backend());
}

void BM_FieldsFandisk(benchmark::State& s) { run(s, "fandisk.off", true); }
void BM_FieldsFandiskNoRefine(benchmark::State& s) { run(s, "fandisk.off", false); }
void BM_FieldsIgea(benchmark::State& s) { run(s, "igea.ply", true); }

BENCHMARK(BM_FieldsFandiskNoRefine)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_FieldsFandisk)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_FieldsIgea)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
