#pragma once
// Paper §4 / ALGORITHM.md §1.4, §2, §3, §4: features and corners, the cross
// field, per-edge frames and matchings, the size fields mu and eta, and the
// refinement of the mesh to the size field.
#include <array>
#include <cstdint>
#include <vector>

#include "core/common/context.h"
#include "core/mesh/surface.h"
#include "wavequad/v1/constraints.pb.h"

namespace wq {

struct FieldOptions {
  double feature_angle_deg = 45.0;   // ZHLB §7
  double corner_angle_deg = 45.0;    // ALGORITHM.md §2 tau_c
  bool dangling_ends_are_corners = false;
  double curvature_alignment = 0.05;  // t in (A + eps M) u = t M q
  double stroke_weight = 1e3;         // times max diag(A)
  double w_size = 1.0;                // w_z
  double w_smooth = 1.0;              // w_s
  double w_aniso = 0.3;               // w_a
  double max_curvature_ratio = 4.0;   // gamma_max
  bool area_weighted_curl = false;    // rows times sqrt|T|
  double samples_per_chart_side = 8;  // k_s of the refinement bound
  uint64_t max_refined_vertices = 4'000'000;
  // Chart sizes (unit frame) the size fields aim at when no constraint says
  // otherwise: mu along X, eta along Y. Set by the pipeline from the targets
  // and the subdivision (chart = s x quad size).
  double target_mu = 0.05;
  double target_eta = 0.05;
};

struct FeaturePolyline {
  std::vector<int> vertices;  // mesh vertex indices along the line
  bool closed = false;
};

struct FeatureSet {
  std::vector<uint8_t> edge_is_feature;    // per edge
  std::vector<uint8_t> vertex_is_feature;  // per vertex
  std::vector<uint8_t> vertex_is_corner;   // per vertex
  std::vector<FeaturePolyline> polylines;
  size_t feature_edge_count() const;
  size_t corner_count() const;
};

// Tangent angle coordinates (ALGORITHM.md §0): per halfedge the angle
// a_{v->w} of the outgoing halfedge in T_v.
struct TangentSpaces {
  std::vector<double> halfedge_angle;  // per halfedge, a_{from->to}
  std::vector<double> angle_scale;     // per vertex, s_v
  // Levi-Civita transport v->w along halfedge h: rho = a_{w->v} + pi - a_{v->w}.
  double transport(int halfedge, const TriMesh& m) const;
};

struct FieldSingularity {
  int face = -1;        // face holding the singularity
  double index = 0.0;   // multiple of 1/4
};

struct CrossField {
  std::vector<double> vertex_angle;  // psi_v in T_v
  std::vector<FieldSingularity> singularities;
};

// Per-edge frames in the paper's storage (ALGORITHM.md §0).
struct EdgeFrames {
  std::vector<double> angle;                   // psi_e in [0, pi/2) from e-hat (v0 -> v1)
  std::vector<std::array<int8_t, 2>> matching;  // kappa(v0,e), kappa(v1,e) in Z_4
};

// Log sizes per edge: mu along X[e], eta along Y[e] (unit frame, chart sizes).
struct SizeField {
  std::vector<double> log_mu;
  std::vector<double> log_eta;
  double mu(int e) const;
  double eta(int e) const;
  // Energy terms of eq. 14 before and after the optimization.
  double curl_before = 0, curl_after = 0;
  double size_term = 0, smooth_term = 0, aniso_term = 0;
};

struct FieldResult {
  FeatureSet features;
  TangentSpaces tangents;
  CrossField cross;
  EdgeFrames frames;
  SizeField sizes;
  int refinement_rounds = 0;
  int vertices_before_refinement = 0;
};

// Detects features, builds the cross and size fields and refines `surface`
// until every edge is short enough for its local size (so it may add
// vertices and faces). Throws InvalidInput for constraints that do not fit
// the mesh, naming the constraint.
FieldResult compute_fields(Surface& surface, const wavequad::v1::Constraints& constraints,
                           const FieldOptions& options, StageContext& ctx);

}  // namespace wq
