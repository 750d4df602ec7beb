#pragma once
// The wave and its residual as coloured PLY meshes (like ZHLB Figs. 4 and 12),
// for `remesh --dump DIR`.
#include <string>

#include "core/mesh/surface.h"
#include "core/wave/wave.h"

namespace wq {

// Writes DIR/wave_cc.ply (coloured by cc, blue -1 .. white 0 .. red +1) and
// DIR/wave_residual.ply (coloured by log10 of the per-vertex eq. 19
// residual). Both carry the scalar properties `cc` and `residual` per vertex,
// positions in input units. Creates DIR. Throws InvalidInput when DIR cannot
// be written or the result does not match the surface.
void dump_wave(const std::string& dir, const Surface& surface, const WaveResult& wave);

}  // namespace wq
