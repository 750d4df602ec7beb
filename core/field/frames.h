#pragma once
// Per-edge frames in the paper's storage and the matchings (ALGORITHM.md
// §0, §3.3).
#include <vector>

#include <Eigen/Core>

#include "core/field/fields.h"

namespace wq {

// psi_e from the endpoint crosses (0 on feature edges), then the matchings.
EdgeFrames compute_edge_frames(const TriMesh& mesh, const TangentSpaces& tangents,
                               const std::vector<double>& vertex_angle, const FeatureSet& features);

// kappa(v,e) = round((psi_v - angle of X[e] at v) / (pi/2)) mod 4, the
// difference measured unscaled (see frames.cpp).
void compute_matchings(const TriMesh& mesh, const TangentSpaces& tangents,
                       const std::vector<double>& vertex_angle, EdgeFrames& frames);

// X_T[e] in the plane of face f (f incident to e): cos psi e-hat + sin psi n x e-hat.
Eigen::Vector3d edge_frame_x(const TriMesh& mesh, const EdgeFrames& frames, int edge, int face);

// Per edge 0/1: whether the first field direction of a region is X[e] (0)
// or Y[e] (1), propagated through the matchings from the lowest edge of each
// connected part of `in_region` (all edges when it is empty). The cross field
// has no global first direction; this makes one that is consistent away from
// singularities.
std::vector<uint8_t> consistent_parity(const TriMesh& mesh, const EdgeFrames& frames,
                                       const std::vector<uint8_t>& in_region);

}  // namespace wq
