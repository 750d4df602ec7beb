#pragma once
// Principal curvatures and directions from the normal-cycle tensor
// (Cohen-Steiner & Morvan 2003; ALGORITHM.md §3.1).
#include "core/field/fields.h"

namespace wq {

// Edges flagged in skip_edges (features: creases, not curvature of the
// smooth patches they bound) do not contribute.
CurvatureField compute_curvature(const TriMesh& mesh, const TangentSpaces& tangents,
                                 const FieldOptions& options,
                                 const std::vector<uint8_t>& skip_edges = {});

// Normal curvature along the direction at angle a in T_v (Euler's formula).
double normal_curvature(const CurvatureField& k, int v, double a);

}  // namespace wq
