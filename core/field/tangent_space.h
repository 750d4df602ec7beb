#pragma once
// Tangent angle coordinates per vertex (ALGORITHM.md §0) and conversions
// between angles in T_v and 3D tangent vectors.
#include <vector>

#include <Eigen/Core>

#include "core/field/fields.h"

namespace wq {

TangentSpaces build_tangent_spaces(const TriMesh& mesh);

// Area-weighted vertex normals.
std::vector<Eigen::Vector3d> vertex_normals(const TriMesh& mesh);
// Barycentric vertex areas (a third of each incident face).
std::vector<double> vertex_areas(const TriMesh& mesh);

// Angle in T_v of the 3D direction d (projected into the wedge it falls in).
double tangent_angle(const TriMesh& mesh, const TangentSpaces& ts, int v, const Eigen::Vector3d& d);
// Unit 3D vector at v with angle a in T_v (in the plane of the face wedge).
Eigen::Vector3d tangent_vector(const TriMesh& mesh, const TangentSpaces& ts, int v, double a);

}  // namespace wq
