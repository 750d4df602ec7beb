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

// The curvature fit weighs options.curvature_alignment / chart^2 * area *
// confidence per vertex (chart = the smaller target chart size), against the
// cot Laplacian's energy, which does not depend on the mesh's resolution: so
// the field follows the curvature over distances of about a chart and is
// smooth below, on a coarse input as on a fine one.
CrossField compute_cross_field(const TriMesh& mesh, const TangentSpaces& tangents,
                               const FeatureSet& features, const CurvatureField& curvature,
                               const std::vector<DirectionTarget>& strokes,
                               const FieldOptions& options, StageContext& ctx);

// Per vertex, how far the crosses the curvature asks for agree over a
// diffusion length `length` (implicit heat flow, time length^2, on the cot
// Laplacian with negative weights clamped, not across skip_edges): with
// z_v = confidence_v e^{4 i theta_v} diffused by the connection Laplacian
// (directions compared by parallel transport) and confidence_v by the plain
// one, |z~_v| / confidence~_v, in [0, 1]. Near 1 on a cylinder or a fillet,
// near 0 where the directions are noise (a scan's nearly umbilic patches).
// length <= 0 gives 1 everywhere.
std::vector<double> curvature_coherence(const TriMesh& mesh, const TangentSpaces& tangents,
                                        const CurvatureField& curvature, double length,
                                        const std::vector<uint8_t>& skip_edges = {});

// Face indices of the cross field psi (ALGORITHM.md §3.2), nonzero ones only.
std::vector<FieldSingularity> find_singularities(const TriMesh& mesh, const TangentSpaces& tangents,
                                                 const std::vector<double>& vertex_angle);

}  // namespace wq
