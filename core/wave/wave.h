#pragma once
// Paper §5 / ALGORITHM.md §5: the standing wave cos(theta) cos(phi) as four
// unknowns per vertex, f = (cc, cs, sc, ss), by Gauss-Newton/LM on eq. 19
// with the hard constraints of eqs. 20-21 eliminated.
#include <vector>

#include <Eigen/Core>

#include "core/common/context.h"
#include "core/field/fields.h"
#include "core/mesh/surface.h"

namespace wq {

enum class WaveInit { Linear, Seed };
enum class WaveMethod { Direct, Indirect };

struct WaveOptions {
  double w_norm = 0.15;  // w1
  double w_rank = 0.15;  // w2
  WaveInit init = WaveInit::Linear;
  WaveMethod method = WaveMethod::Direct;
  int max_iterations = 200;
  double relative_energy_tol = 1e-8;
  double step_tol = 1e-7;
  double initial_damping = 1e-4;
  int init_inverse_iterations = 30;
  unsigned seed = 1;
};

struct WaveResult {
  std::vector<Eigen::Vector4d> f;  // per vertex (cc, cs, sc, ss)
  int iterations = 0;
  double edge_energy = 0, norm_energy = 0, rank_energy = 0;
  std::vector<double> vertex_residual;  // per vertex, for the dump
  double cc(int v) const { return f[v][0]; }
};

WaveResult solve_wave(const Surface& surface, const FieldResult& fields,
                      const WaveOptions& options, StageContext& ctx);

}  // namespace wq
