// Wall time of the field stage (features, cross field, size field,
// refinement) on fandisk and igea, sized as `wavequad remesh --quads N` sizes
// them (the pipeline's target and subdivision s), with the vertex count after
// refinement and the refinement rounds.
#include <benchmark/benchmark.h>

#include <string>

#include "core/common/errors.h"
#include "core/common/heap.h"
#include "core/field/fields.h"
#include "core/mesh/io.h"
#include "core/mesh/validate.h"
#include "core/pipeline.h"
#include "core/solve/sparse_solver.h"

namespace {

void run(benchmark::State& state, const std::string& name, int quads, bool refine) {
  const wq::Surface input =
      wq::prepare_surface(wq::read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/" + name));
  wavequad::v1::Constraints constraints;
  constraints.mutable_targets()->set_quads(quads);
  const wq::QuadSizing sizing = wq::choose_sizing(input, constraints, wavequad::v1::RemeshOptions{});
  wq::FieldOptions opt;
  opt.refine = refine;
  wq::set_chart_targets(sizing, opt);
  size_t vertices = 0, singularities = 0;
  int rounds = 0;
  for (auto _ : state) {
    state.PauseTiming();
    wq::Surface s = input;
    state.ResumeTiming();
    wq::StageContext ctx;
    try {
      wq::FieldResult r = wq::compute_fields(s, constraints, opt, ctx);
      vertices = s.mesh.n_vertices();
      singularities = r.cross.singularities.size();
      rounds = r.refinement_rounds;
      benchmark::DoNotOptimize(r);
    } catch (const wq::Error& e) {
      state.SkipWithError(e.what());
      return;
    }
  }
  state.counters["s"] = sizing.subdivision;
  state.counters["vertices_in"] = static_cast<double>(input.mesh.n_vertices());
  state.counters["vertices_out"] = static_cast<double>(vertices);
  state.counters["rounds"] = rounds;
  state.counters["singularities"] = static_cast<double>(singularities);
  state.SetLabel(wq::SparseSolver::backend());
}

void BM_FieldsFandisk2000qNoRefine(benchmark::State& s) { run(s, "fandisk.off", 2000, false); }
void BM_FieldsFandisk2000q(benchmark::State& s) { run(s, "fandisk.off", 2000, true); }
void BM_FieldsFandisk5000q(benchmark::State& s) { run(s, "fandisk.off", 5000, true); }
void BM_FieldsIgea5000q(benchmark::State& s) { run(s, "igea.ply", 5000, true); }

BENCHMARK(BM_FieldsFandisk2000qNoRefine)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_FieldsFandisk2000q)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_FieldsFandisk5000q)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_FieldsIgea5000q)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

// The fields stage timed as the CLI runs it, with its heap settings.
int main(int argc, char** argv) {
  wq::keep_freed_heap_memory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
