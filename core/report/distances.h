#pragma once
// Distances between an output quad mesh and the input triangle mesh on dense
// samples of both (ALGORITHM.md §9), and how closely the output's edges follow
// the input's feature edges. Both meshes must be in the same units.
#include <vector>

#include <Eigen/Core>

#include "core/mesh/surface.h"
#include "core/mesh/closest_point.h"
#include "wavequad/v1/report.pb.h"

namespace wq {

struct DistanceOptions {
  // Each triangle (a quad is split into two along v0-v2) is sampled on the
  // barycentric grid of this level: (L+1)(L+2)/2 points, 10 for L = 3.
  int triangle_sample_level = 3;
  // Also refine the grid so that samples are at most this far apart,
  // relative to the bounding-box diagonal; 0 = the level alone.
  double max_sample_spacing = 0.0;
  int max_sample_level = 64;
  // Points per feature edge (its ends included).
  int feature_edge_samples = 8;
  // A feature sample this close to an output edge (relative to the
  // diagonal) counts as covered.
  double feature_tolerance = 1e-3;
};

// Points on triangle abc at barycentric grid level `level` (>= 1).
std::vector<Eigen::Vector3d> sample_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                             const Eigen::Vector3d& c, int level);

// The faces of a quad mesh as triangles (fan from each face's first vertex).
std::vector<TriangleTree::Primitive> quad_triangles(const QuadMesh& quads);
std::vector<TriangleTree::Primitive> mesh_triangles(const TriMesh& mesh);

// The diagonal of the bounding box of the referenced vertices.
double bbox_diagonal(const TriMesh& mesh);

// Writes x into the report's point p.
void set_point(wavequad::v1::Point3* p, const Eigen::Vector3d& x);

// Both one-sided Hausdorff distances, means and RMS, absolute and relative
// to `diagonal` (the input's bounding-box diagonal; <= 0 = computed from input).
wavequad::v1::DistanceReport measure_distances(const QuadMesh& quads, const TriMesh& input,
                                               const DistanceOptions& options = {},
                                               double diagonal = 0.0);

// Samples along the given segments (input feature edges), distance of each to
// the nearest edge of `quads`.
wavequad::v1::FeatureAlignmentReport measure_feature_alignment(
    const QuadMesh& quads, const std::vector<SegmentTree::Primitive>& feature_edges,
    double diagonal, const DistanceOptions& options = {});

}  // namespace wq
