#pragma once
// The quasi-dual complex as files for inspection (`remesh --dump DIR`), in
// input units: msc_critical_points.ply (points with kind 0 min, 1 saddle,
// 2 max), msc_separatrices.obj (polylines, groups ascending/descending),
// quasi_dual_edges.obj (chart sides as polylines), charts.ply (the surface
// with a per-face chart id, -1 in invalid regions, and a colour per chart).
#include <string>

#include "core/mesh/surface.h"
#include "core/msc/quasi_dual.h"

namespace wq {

void dump_msc(const std::string& dir, const Surface& surface, const QuasiDualComplex& complex);

}  // namespace wq
