#pragma once
// Paper §4 / ALGORITHM.md §1.4, §2, §3, §4: features and corners, the cross
// field, per-edge frames and matchings, the size fields mu and eta, and the
// refinement of the mesh to the size field.
#include <array>
#include <cstdint>
#include <vector>

#include "core/common/context.h"
#include "core/mesh/refine.h"
#include "core/mesh/surface.h"
#include "wavequad/v1/constraints.pb.h"

namespace wq {

// Which curl condition the size-field rows enforce (ALGORITHM.md §0 errata 1
// and 2). Only Corrected is right; the printed variants exist so the annulus
// test can show what the paper's equations would give.
enum class CurlConvention {
  Corrected,       // curl(X/mu) = 0, X with mu and Y with eta
  PrintedSign,     // eq. 3/6/9 as printed: the opposite sign on log-size
  PrintedPairing,  // eq. 10 as printed: X with eta, Y with mu
};

struct FieldOptions {
  double feature_angle_deg = 45.0;   // ZHLB §7
  double corner_angle_deg = 45.0;    // ALGORITHM.md §2 tau_c
  // A feature vertex whose two edges turn by more than tau_c is a corner
  // only if the line also turns by more than tau_c between the points this
  // fraction of the smallest target chart size along it on either side (or
  // its ends, if nearer), and turns most there among such vertices within
  // that reach: on a decimated or scanned rim the edges zig-zag, every turn
  // would be a corner a few hundredths of a chart from the next, and the
  // wave cannot put an extremum at each. 0 = the edges' turn only.
  double corner_turn_window_fraction = 0.25;
  bool dangling_ends_are_corners = false;
  // ALGORITHM.md §2 clean-up, for automatic features only (boundaries and
  // user edges stay). First spurs: lines with a free end shorter than
  // min_dangling_chain_fraction of the smallest target chart size, dropped
  // again until none is left (§2's 0.5 min size). Then networks that fit in
  // a box whose diagonal is below min_feature_extent_fraction of it: a
  // network inside one chart cannot be followed by chart sides and splits
  // the chart it lies in. The extent (not the length, as before)
  // also catches clusters of short creases longer than a chart in all but
  // less than one across. 3holes.off has one: with it, at 2000 quads, 7
  // inverted quads, 27 interior singularities, 85 % of corners within
  // 90 +- 10 degrees; without it 0, 16 and 94 % (at 5000 quads 0, 20,
  // 90 %). fandisk.off, eight.off, torus.obj and hemisphere.off at
  // 1800/2000/2200 quads: byte-identical meshes.
  double min_dangling_chain_fraction = 0.5;
  double min_feature_extent_fraction = 1.0;
  // t of (A + eps M) u = t M q (ALGORITHM.md §3.2) in units of 1/chart^2
  // (chart = min(target_mu, target_eta)), so that the field's smoothing
  // length is a fixed part of a chart whatever the input's resolution.
  // Before it was t = 0.05 times the input's mean cot stiffness (~1/h^2):
  // at 2000 quads, with the automatic subdivision, 8-10 per chart^2 on
  // fandisk, 3holes, eight and the decimated bunny, 14-27 on igea,
  // bunny_pmp, camelhead and nefertiti, whose fields followed curvature
  // noise (bunny_pmp: 386 singularities, 224 now).
  double curvature_alignment = 5.0;
  // Diffusion length of the curvature tensors before the field follows
  // them, in charts (min(target_mu, target_eta)); 0 = none. Noise finer than
  // that averages out of the directions. On scans it removes most of the
  // field's singularities (igea at 5000 quads, unrefined: 260 -> 58 at 1.0;
  // bunny_pmp at 2000: 178 -> 70); on fandisk and 3holes it costs curvature
  // alignment, and with it Hausdorff distance (fandisk at 2000: 0.86 ->
  // 1.08 %), so it is off by default.
  double curvature_smoothing = 0.0;
  // The curvature's confidence times coherence^p (p = curvature_coherence;
  // 0 = off), the coherence measured over curvature_coherence_length charts
  // (curvature_coherence in cross_field.h). Unlike curvature_smoothing it
  // keeps every direction and only weakens where the directions disagree.
  // Cross-field singularities, unrefined, p = 1 against 0: igea at 5000
  // quads 32 (260; 58 with curvature_smoothing 1), at 2000 bunny_pmp 56
  // (178), camelhead 36 (66), nefertiti 82 (144), the decimated bunny 38
  // (66); fandisk 32 and eight 8 as before, but 3holes 32 (16), whose
  // curvature lines turn fast, and modular_universal_joint 16 (12). Off by
  // default for those.
  double curvature_coherence = 0.0;
  double curvature_coherence_length = 1.0;
  // Mean confidence below which the curvature gives no direction and the
  // smoothest field (smallest eigenvector) is taken instead.
  double min_mean_curvature_confidence = 0.02;
  double curvature_confidence_eps = 0.1;  // eps in |k1-k2|/(|k1|+|k2|+eps), unit frame
  int curvature_rings = 2;                // k-ring of the curvature tensor
  int smoothest_field_iterations = 30;    // inverse iterations without alignment data
  double stroke_weight = 1e3;         // times max diag(A)
  // Stroke points farther than this (unit frame, plus two mean edge lengths)
  // from every vertex are refused.
  double stroke_max_distance = 0.02;
  double w_size = 1.0;                // w_z
  // Weight (times w_z) with which every edge prefers the global targets
  // where no user size applies. It fixes the constants of the curl rows and
  // the sizes the curl leaves free (the radial size on an annulus whose X is
  // radial), and is small against the curl rows (about 1/h^2 each).
  double size_prior_weight = 0.1;
  double w_smooth = 1.0;              // w_s
  double w_aniso = 0.3;               // w_a
  double max_curvature_ratio = 4.0;   // gamma_max
  bool area_weighted_curl = false;    // rows times sqrt|T|
  CurlConvention curl_convention = CurlConvention::Corrected;
  double samples_per_chart_side = 8;  // k_s of the refinement bound
  uint64_t max_refined_vertices = kDefaultMaxRefinedVertices;
  int max_refinement_rounds = 4;
  // After a refinement round that split at most this fraction of the edges,
  // the fields are solved once more on the refined mesh and the refinement
  // stops (ALGORITHM.md §1.4: "re-run stages 3-4 only if more than 10% of
  // the edges were split"). 0 refines until no edge is too long.
  double refine_again_split_fraction = 0.1;
  bool refine = true;
  // Chart sizes (unit frame) the size fields aim at when no constraint says
  // otherwise: mu along X, eta along Y. Set by the pipeline from the targets
  // and the subdivision (chart = s x quad size).
  double target_mu = 0.05;
  double target_eta = 0.05;
  // Quads per chart side s (ALGORITHM.md §8a): user sizes are quad edge
  // lengths in input units and enter as log(s * size * scale).
  double subdivision = 1.0;
  // Smallest and largest chart size (unit frame) the output is clamped to.
  double min_chart_size = 1e-6;
  double max_chart_size = 1e6;
  // The curl rows grow as 1/|T| under refinement: on a noisy cross field
  // they would shrink the sizes round after round (bunny_decimated: a bound
  // of 1/60 of the target, then more than 4M vertices). Chart sizes stay
  // within this factor of the range of the targets or, with user size
  // constraints, at each edge of the sizes the size and smoothness terms
  // alone give there (a small size in one region leaves the clamp elsewhere).
  double max_size_deviation = 3.0;
  // Raise the level of mu and eta where no user size applies (through the
  // prior's) so that the integral of 1/(mu eta) there, the chart count, is
  // that area / (target_mu target_eta).
  bool normalize_chart_density = true;
  // Corner spacing (ALGORITHM.md §5 pitfalls): the wave has an extremum at
  // every corner, so a feature line between two corners must hold a whole
  // number of chart sides along it (a closed line, or one from a corner back
  // to itself, an even number), or the wave compresses between them. The
  // size field's largest mismatch is always measured. With the fit, each
  // such line's sizes along it are scaled to the nearest whole count of the
  // parity its corners' signs give it (chart_side_parities: lines round a
  // cycle of corners must agree), if that is within max_spacing_stretch of
  // growth and max_spacing_shrink of shrinking (others are left alone), through rows of
  // weight spacing_weight (times the system's diagonal there), and the
  // fields are solved again. Off by default (RemeshOptions::
  // fit_corner_spacing turns it on). At 2000 quads, fandisk with it: 2038
  // quads, 5 inverted (9 without), 69 % of the quad corners within 90 +- 10
  // degrees (54 %), 40 singularities (47), and the wave's corner parity
  // violated on 4 of 33 lines (16); but casting and the Chassis part end
  // with exit 70, and modular_universal_joint has 19 inverted quads (8).
  bool fit_corner_spacing = false;
  double spacing_weight = 1.0;
  double max_spacing_stretch = 2.5;
  double max_spacing_shrink = 2.5;
  // With the normalization, the fit is made again with the density shift
  // corrected by the chart count's excess, at most this many times, until
  // the count is within this log ratio of the targets'.
  int spacing_count_rounds = 2;
  double spacing_count_tolerance = 0.02;
};

// Sets options.target_mu/target_eta from constraints.targets (size, size_xy
// or quads, in input units) and options.subdivision; leaves them alone when
// no target is given. Throws InvalidInput for a non-positive target.
void apply_targets(const wavequad::v1::Constraints& constraints, const Surface& surface,
                   FieldOptions& options);

struct FeaturePolyline {
  std::vector<int> vertices;  // mesh vertex indices along the line
  bool closed = false;
};

struct FeatureSet {
  std::vector<uint8_t> edge_is_feature;    // per edge
  std::vector<uint8_t> vertex_is_feature;  // per vertex
  std::vector<uint8_t> vertex_is_corner;   // per vertex
  std::vector<FeaturePolyline> polylines;
  // Per vertex: the feature direction in T_v mod pi/2 (the cross is held to
  // it), NaN at corners and non-feature vertices.
  std::vector<double> vertex_tangent_angle;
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
  std::vector<uint8_t> vertex_is_constrained;  // hard (feature) or stroke vertex
  // Sum of the singularity indices (Poincare-Hopf: chi on a closed surface).
  double index_sum() const;
};

// Per-edge frames in the paper's storage (ALGORITHM.md §0).
struct EdgeFrames {
  std::vector<double> angle;                   // psi_e in [0, pi/2) from e-hat (v0 -> v1)
  std::vector<std::array<int8_t, 2>> matching;  // kappa(v0,e), kappa(v1,e) in Z_4
};

// Principal curvatures per vertex (Cohen-Steiner & Morvan normal cycle).
struct CurvatureField {
  std::vector<double> k_max, k_min;   // signed, |k_max| >= |k_min|
  std::vector<double> max_dir_angle;  // direction of k_max in T_v
  std::vector<double> confidence;     // |k1-k2|/(|k1|+|k2|+eps)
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
  // Corner spacing: lines with fixed ends, lines fitted, and the largest
  // |P - round(P)| over them (P: chart sides a line holds; even counts for
  // closed lines) before and after the fit (FieldOptions).
  int spacing_lines = 0, spacing_fitted_lines = 0;
  double spacing_mismatch_before = 0, spacing_mismatch_after = 0;
};

struct FieldResult {
  FeatureSet features;
  TangentSpaces tangents;
  CrossField cross;
  EdgeFrames frames;
  SizeField sizes;
  CurvatureField curvature;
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
