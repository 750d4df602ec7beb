#pragma once
// The checked combinatorics of a quasi-dual complex on its mesh: which role
// every mesh vertex plays (node, side vertex, chart interior), which charts
// hold each quasi-dual edge, and each chart's orientation. analyze_charts()
// refuses a complex whose charts are not disks bounded by their 4 sides.
#include <array>
#include <vector>

#include "core/mesh/surface.h"
#include "core/msc/quasi_dual.h"

namespace wq {

struct VertexRole {
  int node = -1;   // quasi-dual node at this vertex
  int edge = -1;   // quasi-dual edge through this vertex (not at its ends)
  int index = -1;  // position in that edge's vertex list
  int chart = -1;  // chart whose interior holds this vertex
};

struct ChartTopology {
  std::vector<VertexRole> role;                  // per mesh vertex
  std::vector<int> face_chart;                   // per mesh face
  std::vector<int> orientation;                  // per chart: +1 CCW, -1 CW
  std::vector<std::array<bool, 4>> side_reversed;  // per chart side, from the node ids
  std::vector<std::array<int, 4>> chart_sides;     // per chart: its edge ids
  std::vector<std::array<int, 2>> edge_charts;     // per edge, -1 when unused
  std::vector<std::array<int, 2>> edge_sides;      // per edge: the side index in that chart
  int side_of_edge(int chart, int edge) const {
    for (int k = 0; k < 4; ++k)
      if (chart_sides[chart][k] == edge) return k;
    return -1;
  }
};

// Throws NumericalFailure naming the chart, edge or face that breaks the
// contract of quasi_dual.h.
ChartTopology analyze_charts(const TriMesh& mesh, const QuasiDualComplex& complex);

}  // namespace wq
