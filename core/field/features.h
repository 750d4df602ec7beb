#pragma once
// Feature lines and corners (ALGORITHM.md §2).
#include <vector>

#include "core/field/fields.h"

namespace wq {

struct FeatureInputs {
  bool auto_detect = true;                 // dihedral-angle detection
  std::vector<int> forced_edges;           // mesh edges that are features
  std::vector<int> excluded_edges;         // mesh edges that never are (boundaries excepted)
  std::vector<int> forced_corners;         // mesh vertices that are corners
};

// Detects features (boundaries, dihedral angle above options.feature_angle_deg,
// forced edges), drops short automatic chains, and finds corners and polylines.
FeatureSet detect_features(const TriMesh& mesh, const TangentSpaces& tangents,
                           const FeatureInputs& inputs, const FieldOptions& options);

// Recomputes vertex flags, corners, polylines and feature tangents from
// fs.edge_is_feature (after refinement split feature edges), keeping the
// corners in forced_corner (per vertex, may be empty).
void finish_features(const TriMesh& mesh, const TangentSpaces& tangents,
                     const std::vector<uint8_t>& forced_corner, const FieldOptions& options,
                     FeatureSet& fs);

}  // namespace wq
