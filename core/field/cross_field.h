#pragma once
// The smooth cross field (ALGORITHM.md §3.2): Knoppel-style power field on
// u_v = e^{4 i psi_v}, features as hard constraints, strokes as heavily
// weighted soft ones, principal directions as a confidence-weighted fit.
#include <vector>

#include "core/common/context.h"
#include "core/field/fields.h"

namespace wq {

// A wanted cross direction at a vertex (angle in T_v), from a stroke.
struct DirectionTarget {
  int vertex = -1;
  double angle = 0.0;
  double weight = 1.0;  // relative; scaled by options.stroke_weight * max diag(A)
};

// The curvature fit weighs options.curvature_alignment * stiffness * area *
// confidence per vertex. The cot Laplacian's energy does not change under
// refinement but the mean stiffness grows as 1/h^2, so the refined rounds
// pass the stiffness of the mesh before refinement (cross_field_stiffness);
// 0 takes this mesh's.
CrossField compute_cross_field(const TriMesh& mesh, const TangentSpaces& tangents,
                               const FeatureSet& features, const CurvatureField& curvature,
                               const std::vector<DirectionTarget>& strokes,
                               const FieldOptions& options, StageContext& ctx,
                               double alignment_stiffness = 0);

// Mean smoothness stiffness: the sum over vertices of their cot weights over
// the total vertex area (about 4/h^2 on a regular mesh of edge length h).
double cross_field_stiffness(const TriMesh& mesh);

// Face indices of the cross field psi (ALGORITHM.md §3.2), nonzero ones only.
std::vector<FieldSingularity> find_singularities(const TriMesh& mesh, const TangentSpaces& tangents,
                                                 const std::vector<double>& vertex_angle);

}  // namespace wq
