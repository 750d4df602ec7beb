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
  // A face whose parameter area (relative to its chart's domain area) is below
  // -this counts as flipped in the acceptance test of a relaxation round.
  double flip_tolerance = 1e-12;
};

struct ChartDomain {
  double width = 1, height = 1;  // w_c, h_c (unit frame)
};

// The affine map of eq. 23 from chart `from`'s domain to chart `to`'s across
// one shared quasi-dual edge: x_to = linear * x_from + translation, with
// linear = S(w_to,h_to) * rigid * S(w_from,h_from)^-1. `rigid` is the
// unit-square map R90^r (a reflection only if the two charts disagree in
// orientation).
struct ChartTransition {
  int edge = -1;
  int from_chart = -1, to_chart = -1;
  int from_side = -1, to_side = -1;
  Eigen::Matrix2d rigid = Eigen::Matrix2d::Identity();
  Eigen::Vector2d rigid_translation = Eigen::Vector2d::Zero();
  Eigen::Matrix2d linear = Eigen::Matrix2d::Identity();
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();
  Eigen::Vector2d apply(const Eigen::Vector2d& x) const { return linear * x + translation; }
};

// Which charts hold a quasi-dual edge as a side (chart[1] = -1 on an open
// boundary) and the two transitions between them.
struct EdgeIncidence {
  std::array<int, 2> chart{-1, -1};
  std::array<int, 2> side{-1, -1};
  // to_first: chart[1] -> chart[0]; to_second: chart[0] -> chart[1].
  ChartTransition to_first, to_second;
};

struct ChartParameterization {
  std::vector<ChartDomain> domains;               // per chart
  std::vector<int> face_chart;                    // per mesh face, after migration
  // Per face corner, in the order of mesh.fv_range(face), in its chart's domain.
  std::vector<std::array<Eigen::Vector2d, 3>> face_uv;
  // The quasi-dual the parameterization ended with (node relocation moves
  // corners to other vertices).
  QuasiDualComplex complex;
  // Per quasi-dual edge, per vertex of edge.vertices: the side parameter
  // lambda in [0,1] from node `from` to node `to`, the same seen from both
  // charts (arc length in Step 0; slid by the relaxation).
  std::vector<std::vector<double>> edge_lambda;
  std::vector<EdgeIncidence> edge_incidence;  // per quasi-dual edge
  // +1 when the chart's corners run CCW seen from the surface normal (the
  // map preserves orientation), -1 when they run CW.
  std::vector<int> chart_orientation;
  int relaxation_rounds = 0;  // solves of the accepted relaxation
  int pinned_sides = 0;       // quasi-dual edges the relaxation kept at Step 0
  bool used_fallback = false;
};

ChartParameterization parameterize_charts(const Surface& surface, const FieldResult& fields,
                                          const QuasiDualComplex& complex,
                                          const ParamOptions& options, StageContext& ctx);

// The composition of the transitions around a node (ALGORITHM.md §7): the
// identity around a regular interior node, R90^k around a singular one.
struct NodeHolonomy {
  bool closed = false;  // false for a node on an open boundary (open fan)
  int valence = 0;      // charts around the node
  int start_chart = -1;
  Eigen::Matrix2d rigid = Eigen::Matrix2d::Identity();  // unit-square part
  Eigen::Matrix2d linear = Eigen::Matrix2d::Identity();
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();  // in start_chart's domain
};

NodeHolonomy node_holonomy(const ChartParameterization& param, int node);

}  // namespace wq
