#pragma once
// Principal curvatures and directions from the normal-cycle tensor
// (Cohen-Steiner & Morvan 2003; ALGORITHM.md §3.1).
#include <array>
#include <vector>

#include <Eigen/Core>

#include "core/field/fields.h"
#include "core/solve/sparse_solver.h"

namespace wq {

// Per vertex the normal-cycle tensor C_v (ambient, divided by |B_v|) over the
// options.curvature_rings-ring; zero where the ring has no area. Edges
// flagged in skip_edges do not contribute.
std::vector<Eigen::Matrix3d> curvature_tensors(const TriMesh& mesh, const FieldOptions& options,
                                               const std::vector<uint8_t>& skip_edges = {});

// The implicit heat flow (M + t L) x = M x0, t = length^2, on the cot
// Laplacian with negative weights clamped, not across skip_edges, that
// smooth_tensors and curvature_coherence (cross_field.h) diffuse with.
struct HeatFlow {
  std::vector<double> mass;         // lumped, kept positive so an isolated vertex keeps its values
  std::vector<double> edge_weight;  // t * max(cot, 0) per edge; 0 on skipped edges
  std::vector<double> diagonal;     // mass plus the weights at the vertex
  SparseMatrix matrix;              // M + t L
};
HeatFlow heat_flow(const TriMesh& mesh, double length, const std::vector<uint8_t>& skip_edges = {});

// The tensors diffused over the surface for a length `length` (implicit
// heat flow, time length^2, on the cotangent Laplacian with negative weights
// clamped), not across the edges flagged in skip_edges. Noise below that
// length averages out of the directions; the shape's curvature at the
// chart scale stays. length <= 0 returns them unchanged.
std::vector<Eigen::Matrix3d> smooth_tensors(const TriMesh& mesh, const std::vector<Eigen::Matrix3d>& tensors,
                                            double length, const std::vector<uint8_t>& skip_edges = {});

// Principal curvatures and directions of the given tensors (one per vertex)
// in each vertex's tangent plane.
CurvatureField curvature_from_tensors(const TriMesh& mesh, const TangentSpaces& tangents,
                                      const std::vector<Eigen::Matrix3d>& tensors,
                                      const FieldOptions& options);

// Extends tensors (one per old vertex) to the vertices refinement added, in
// index order, each the mean of the endpoints of the edge it split
// (RefineResult::split_ends). Refinement only subdivides the flat faces of
// the input, so a k-ring on the refined mesh sees a smaller and smaller piece
// of the surface and its tensor turns to noise (one crease edge in the ring:
// confidence 1 along it); the tensor of the input mesh, carried, keeps the
// curvature the same at every refinement.
void carry_tensors(std::vector<Eigen::Matrix3d>& tensors,
                   const std::vector<std::array<int, 2>>& split_ends);

// Both of the above on one mesh. Edges flagged in skip_edges (features:
// creases, not curvature of the smooth patches they bound) do not contribute.
CurvatureField compute_curvature(const TriMesh& mesh, const TangentSpaces& tangents,
                                 const FieldOptions& options,
                                 const std::vector<uint8_t>& skip_edges = {});

// Normal curvature along the direction at angle a in T_v (Euler's formula).
double normal_curvature(const CurvatureField& k, int v, double a);

}  // namespace wq
