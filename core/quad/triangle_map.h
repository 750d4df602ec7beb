#pragma once
// Charts laid out in a domain of their own instead of their rectangle.
// A chart cut at a flat corner (side_counts.h) is a triangle on the surface,
// and its rectangle domain squeezes the surface at the flat corner: the
// blocks laid out there start folded. triangle_chart_map maps the chart anew
// onto the triangle its sides' lengths span, the flat corner on the side
// between its neighbours. A digon (two flat corners) is mapped onto the kite
// of its two triangles, their sides' lengths their quad counts.
// Every side vertex goes to its side parameter lambda on the domain's
// boundary, so the edge points the neighbouring charts share sit on it. The
// interior is Floater's mean-value map, bijective on a convex domain.
#include <array>
#include <vector>

#include <Eigen/Core>

#include "core/mesh/surface.h"
#include "core/param/chart_param.h"

namespace wq {

// A chart in a domain of its own: its corners there, and its faces'.
struct OwnDomainMap {
  std::array<Eigen::Vector2d, 4> corner;  // per chart corner
  std::vector<int> faces;                 // the chart's faces
  std::vector<std::array<Eigen::Vector2d, 3>> face_uv;  // per entry of faces, in fv_range order
};

OwnDomainMap triangle_chart_map(const TriMesh& mesh, const ChartParameterization& param, int chart,
                                int flat_corner);

// The digon with real corners r0, r1 (A from r0 to r1, B back, their quads
// from edge_count) and its cut {x1, y1, quads} as in SideCounts::digon_cut.
// map.corner[r0] and map.corner[r1] are the kite's ends, cut_on_a and
// cut_on_b the cut's ends.
struct DigonChartMap {
  OwnDomainMap map;
  Eigen::Vector2d cut_on_a, cut_on_b;
};
DigonChartMap digon_chart_map(const TriMesh& mesh, const ChartParameterization& param, int chart,
                              const std::array<int, 2>& real_corners, const std::vector<int>& edge_count,
                              const std::array<int, 3>& cut);

}  // namespace wq
