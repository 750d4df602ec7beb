#pragma once
// The wave picture from a `remesh --dump` directory: wave_cc.ply (the
// surface with its per-vertex cc, input units), msc_critical_points.ply
// (extrema and saddles) and quasi_dual_edges.obj (chart sides), as written
// by dump_wave and dump_msc. The last two are optional.
#include <string>

#include "core/report/pictures.h"
#include "core/report/raster.h"

namespace wq {

// Throws InvalidInput naming the file and what is wrong with it.
Scene wave_scene_from_dump(const std::string& dir, const PictureStyle& style = {});

}  // namespace wq
