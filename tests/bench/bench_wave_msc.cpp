// The wave stage against what the msc stage needs from it, in one pass of
// fields -> wave -> msc (no chart repair or count correction rounds, so one
// run takes seconds where `remesh` takes minutes). Prints the wave's time,
// iterations and energy and the msc's sanity counts (the pipeline's "wave
// may be under-sampled", "no routable diagonal" and "charts are invalid"
// lines), so a wave option can be judged on both at once.
//
//   bench_wave_msc MESH [--quads N] [--subdivision S] [name=value ...]
//
// Measured 2026-12-13 (shared 2-core machine, load 6-8; OMP_NUM_THREADS=1
// OPENBLAS_NUM_THREADS=1 OMP_THREAD_LIMIT=1, see below), wave CPU s, LM
// iterations / factorizations, msc counts max/min/saddles, suspicious
// extrema/saddles, failed diagonals, charts, invalid:
// - fandisk 2000q s=8: old defaults 3.10 s, 82/82, 30/31/59, 6/29, 9, 53, 3;
//   structure rule + factor reuse 2.09 s, 56/27, the same counts.
// - eight 2000q s=8: 0.81 s, 30/30, 12/12/26, 0/0, 4, 21, 4; now 0.53 s,
//   28/10, the same counts.
// - torus 2000q: 1.40 s, 62/62, 12/12/24, 0/0, 4, 14, 6; now 0.43 s, 20/7,
//   12/12/24, 0/0, 4, 16, 6.
// - backtracking_steps=2 on top: fandisk 1.06 s (27/15; failed diagonals 8,
//   charts 55, invalid 2), but torus 8 charts and 13 invalid: off by default.
// - 2026-12-16, at 2000 quads, two runs at a time, LM iterations and wave
//   CPU s with damping_increase 4 fixed (the spec's) against 2 growing 2x
//   per rejection in a row (Nielsen): fandisk 73 / 53
//   (12.1 / 10.6 s), torus 44 / 35, eight 27 / 22, 3holes 24 / 23,
//   hemisphere 32 / 29, bunny_decimated 90 / 75 (14.9 / 11.5 s),
//   modular_universal_joint 55 / 68 (9.5 / 8.5 s), casting 115 / 86
//   (21.8 / 17.5 s); 69.0 / 59.7 s in all. The msc counts are the same but
//   for casting's invalid regions, 7 / 8. In the pipeline's own complex
//   modular_universal_joint then has an invalid region (a chart with 6
//   corners) where it had none: the fixed factor stays the default.
// - CHOLMOD's supernodal factorization runs a compiled-in 4 OpenMP threads
//   whatever OMP_NUM_THREADS says; on this 2-core machine they spin and
//   fandisk's wave takes 5-8 CPU s instead of 3.1. OMP_THREAD_LIMIT=1 caps
//   them.
//
// MESH is a path, or a file name in the shared meshes folder. name=value
// sets a WaveOptions field: max_iterations, stall_window, stall_tolerance,
// structure_window, structure_min_amplitude, relative_energy_tol,
// initial_damping, backtracking_steps, damping_increase,
// damping_increase_growth, reuse_cg_iterations,
// reuse_cg_tolerance. Run with OMP_NUM_THREADS=1.
// OpenMesh's VectorT leaves its elements uninitialized by design; GCC 12
// flags the property push_back it instantiates. Silence it for the headers.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>

#include "core/field/fields.h"
#include "core/mesh/io.h"
#include "core/mesh/validate.h"
#include "core/msc/local_refinement.h"
#include "core/msc/quasi_dual.h"
#include "core/pipeline.h"
#include "core/wave/wave.h"
#pragma GCC diagnostic pop

namespace {

using namespace wq;

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

bool set_option(WaveOptions& o, const std::string& name, const std::string& value) {
  const double x = std::stod(value);
  if (name == "max_iterations") o.max_iterations = static_cast<int>(x);
  else if (name == "stall_window") o.stall_window = static_cast<int>(x);
  else if (name == "stall_tolerance") o.stall_tolerance = x;
  else if (name == "structure_window") o.structure_window = static_cast<int>(x);
  else if (name == "structure_min_amplitude") o.structure_min_amplitude = x;
  else if (name == "relative_energy_tol") o.relative_energy_tol = x;
  else if (name == "initial_damping") o.initial_damping = x;
  else if (name == "backtracking_steps") o.backtracking_steps = static_cast<int>(x);
  else if (name == "damping_increase") o.damping_increase = x;
  else if (name == "damping_increase_growth") o.damping_increase_growth = x;
  else if (name == "reuse_cg_iterations") o.reuse_cg_iterations = static_cast<int>(x);
  else if (name == "reuse_cg_tolerance") o.reuse_cg_tolerance = x;
  else return false;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s MESH [--quads N] [--subdivision S] [name=value ...]\n", argv[0]);
    return 2;
  }
  std::string file = argv[1];
  if (!std::ifstream(file)) file = std::string(WAVEQUAD_SHARED_MESHES) + "/" + file;
  int quads = 0, subdivision = 0;
  WaveOptions wopt;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--quads" || a == "--subdivision") && i + 1 < argc) {
      (a == "--quads" ? quads : subdivision) = std::atoi(argv[++i]);
      continue;
    }
    const auto eq = a.find('=');
    if (eq == std::string::npos || !set_option(wopt, a.substr(0, eq), a.substr(eq + 1))) {
      std::fprintf(stderr, "unknown argument: %s\n", a.c_str());
      return 2;
    }
  }
  try {
    Surface surface = prepare_surface(read_mesh(file));
    wavequad::v1::Constraints constraints;
    if (quads > 0) constraints.mutable_targets()->set_quads(static_cast<uint32_t>(quads));
    wavequad::v1::RemeshOptions ropt;
    if (subdivision > 0) ropt.set_subdivision(static_cast<uint32_t>(subdivision));
    const QuadSizing sizing = choose_sizing(surface, constraints, ropt);
    FieldOptions fopt;
    set_chart_targets(sizing, fopt);
    StageContext ctx;
    FieldResult fields = compute_fields(surface, constraints, fopt, ctx);
    const double c0 = cpu_seconds();
    WaveResult wave = solve_wave(surface, fields, wopt, ctx);
    const double wave_cpu = cpu_seconds() - c0;
    split_node_stars(surface, fields, wave, NodeStarOptions{}, ctx);
    const QuasiDualComplex q = build_quasi_dual(surface, fields, wave, MscOptions{}, ctx);
    std::printf(
        "%s s=%d: %zu vertices | wave %.3f cpu s, %d inverse + %d LM (%d accepted, %d factorizations, %s), E %.4g "
        "(init %.4g) | msc: max %d min %d saddles %d, suspicious extrema %d saddles %d, cancelled "
        "%d, failed diagonals %d, charts %zu, invalid %zu\n",
        file.substr(file.rfind('/') + 1).c_str(), sizing.subdivision, surface.mesh.n_vertices(),
        wave_cpu, wave.init_iterations, wave.iterations, wave.accepted_steps,
        wave.factorizations, wave.stop_reason.c_str(), wave.energy(), wave.init_energy, q.maxima, q.minima, q.saddles,
        q.suspicious_extrema, q.suspicious_saddles, q.cancelled_pairs, q.failed_diagonals,
        q.charts.size(), q.invalid_regions.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
