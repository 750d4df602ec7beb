#pragma once
// A chart cut at a flat corner (side_counts.h) is a triangle on the surface,
// and its rectangle domain squeezes the surface at the flat corner: the
// blocks laid out there start folded. This maps the chart anew onto the
// triangle its sides' lengths span, the flat corner on the side between its
// neighbours and every side vertex at its side parameter lambda, so the
// edge points the neighbouring charts share sit on the domain's sides. The
// interior is Floater's mean-value map, bijective on a convex domain.
#include <array>
#include <vector>

#include <Eigen/Core>

#include "core/mesh/surface.h"
#include "core/param/chart_param.h"

namespace wq {

struct TriangleChartMap {
  std::array<Eigen::Vector2d, 4> corner;  // per chart corner
  std::vector<int> faces;                 // the chart's faces
  std::vector<std::array<Eigen::Vector2d, 3>> face_uv;  // per entry of faces, in fv_range order
};

TriangleChartMap triangle_chart_map(const TriMesh& mesh, const ChartParameterization& param, int chart,
                                    int flat_corner);

}  // namespace wq
