#pragma once
// Paper §6-7 / ALGORITHM.md §7: rectangle domains [0,w] x [0,h] per chart,
// the anisotropic transitions of eq. 23, and the relaxed parameterization
// (per-chart Floater maps as the always-valid start and fallback).
#include <array>
#include <vector>

#include <Eigen/Core>

#include "core/common/context.h"
#include "core/field/fields.h"
#include "core/mesh/surface.h"
#include "core/msc/quasi_dual.h"

namespace wq {

struct ParamOptions {
  int max_relaxation_rounds = 10;
  int max_migrations_per_vertex = 3;
  bool relax = true;
};

struct ChartDomain {
  double width = 1, height = 1;  // w_c, h_c (unit frame)
};

struct ChartParameterization {
  std::vector<ChartDomain> domains;               // per chart
  std::vector<int> face_chart;                    // per mesh face, after migration
  std::vector<std::array<Eigen::Vector2d, 3>> face_uv;  // per face corner, in its chart's domain
  // The quasi-dual the parameterization ended with (node relocation moves
  // corners to other vertices).
  QuasiDualComplex complex;
  int relaxation_rounds = 0;
  bool used_fallback = false;
};

ChartParameterization parameterize_charts(const Surface& surface, const FieldResult& fields,
                                          const QuasiDualComplex& complex,
                                          const ParamOptions& options, StageContext& ctx);

}  // namespace wq
