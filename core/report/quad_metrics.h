#pragma once
// Quality of any quad mesh, needing nothing from the pipeline: singular
// vertices, corner angles, scaled Jacobians, edge lengths (ALGORITHM.md §9).
#include <array>
#include <vector>

#include <Eigen/Core>

#include "core/mesh/surface.h"
#include "core/quad/scaled_jacobian.h"
#include "wavequad/v1/report.pb.h"

namespace wq {

struct QuadMetricsOptions {
  double angle_bin_deg = 5.0;      // corner-angle histogram on [0, 180]
  double regular_band_deg = 10.0;  // "near 90": within 90 +- this
  double jacobian_bin = 0.1;       // scaled-Jacobian histogram on [-1, 1]
};

struct SingularVertex {
  int vertex = -1;
  int valence = 0;
  bool on_boundary = false;
  int regular_valence = 4;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

// Interior vertices of valence != 4 and boundary vertices whose valence
// differs from 1 + (the sum of their corner angles in right angles, rounded):
// 3 on a straight boundary, 2 at a 90-degree corner, 4 at a 270-degree one.
// Unreferenced vertices are skipped.
std::vector<SingularVertex> find_singularities(const QuadMesh& mesh);

// The corners of face f in order.
std::vector<Eigen::Vector3d> face_points(const QuadMesh& mesh, int face);

// Interior angle in degrees at each corner of a polygon (3D, each from its
// two edges); 0 where an edge has zero length.
std::vector<double> corner_angles_deg(const std::vector<Eigen::Vector3d>& polygon);

// Fills counts, angles, scaled Jacobians and edge lengths. Non-quad faces are
// counted (non_quad_faces) and their angles included; their Jacobians not.
wavequad::v1::QuadReport measure_quads(const QuadMesh& mesh, const QuadMetricsOptions& options = {});

}  // namespace wq
