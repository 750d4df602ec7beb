#pragma once
// ALGORITHM.md §8, "per-edge counts n_e with opposite-side equality": the
// number of quads along every quasi-dual edge, equal on opposite sides of
// each chart so the charts' grids meet. Edges tied by opposite sides form
// classes (the strips of charts a row of quads crosses); each class gets one
// count. A long thin chart then gets few quads across and many along instead
// of s x s slivers, and the total can be fitted to a quad-count target
// without recomputing the charts.
#include <cstdint>
#include <vector>

#include "core/mesh/surface.h"
#include "core/param/chart_param.h"

namespace wq {

struct SideCounts {
  std::vector<int> edge_count;  // per quasi-dual edge, >= 1
  int64_t quads = 0;            // sum over charts of count(side 0) * count(side 1)
};

// Per class the rounded mean, over its (chart, side) occurrences, of
// scale * (side length / the chart's domain extent along the side); at least
// 1. With scale = s a chart as large as its domain gets s x s quads.
SideCounts side_counts(const TriMesh& mesh, const ChartParameterization& param, double scale);

// The counts whose total is closest to target_quads (scale found by
// bisection; the total only grows with the scale).
SideCounts fit_side_counts(const TriMesh& mesh, const ChartParameterization& param, int64_t target_quads);

// Every edge s: the uniform subdivision of the paper.
SideCounts uniform_side_counts(const ChartParameterization& param, int s);

}  // namespace wq
