#pragma once
// ALGORITHM.md §6.5: "if there is no path, split the edges inside the cell
// and retry". Every quasi-dual node meets as many min-max diagonals as it
// has neighbouring extrema, and the diagonals are vertex-disjoint, so a node
// needs more mesh edges than its valence, with free ones in every wedge
// between two diagonals. A vertex of degree 6 with a valence-5 node (a field
// singularity) leaves almost none: its diagonals cannot all be routed, and a
// region with a missing diagonal has 6 corners. Splitting the faces around
// every extremum at their centroids doubles its degree without changing F:
// the new vertex takes the mean of its face, so the PL critical points stay
// as they are.
#include "core/common/context.h"
#include "core/field/fields.h"
#include "core/mesh/surface.h"
#include "core/wave/wave.h"

namespace wq {

struct NodeStarOptions {
  // Rounds of splitting the faces around every extremum (each doubles the
  // extremum's degree); 0 disables.
  int rounds = 1;
};

struct NodeStarResult {
  int extrema = 0;       // vertices whose stars were split
  int split_faces = 0;   // faces split 1-to-3, over all rounds
};

// Local refinement for the complex, keeping the wave (ALGORITHM.md §6.5:
// "if there is no path, split the edges inside the cell and retry"). Both
// operations interpolate cc linearly, so F's PL critical points stay where
// they are; only the room between the diagonals grows.
//
// split_node_stars: splits, in place, the faces around the extrema of F = cc
// (interior PL extrema and extrema along feature lines) 1-to-3, and carries everything the later
// stages read onto the new vertices, edges and faces: the surface's maps to
// the input (new faces name their parent's input face), the features (new
// edges and vertices are not features), the cross field (new vertices take
// their face corner's direction, new edges get frames and matchings),
// the sizes (new edges read them from the size metric of the old edges at
// their ends, so anisotropy survives), the curvature, and the wave
// (new vertices the mean cc of their face). Existing indices stay valid.
NodeStarResult split_node_stars(Surface& surface, FieldResult& fields, WaveResult& wave,
                                const NodeStarOptions& options, StageContext& ctx);

// Splits every edge of `faces` once at its midpoint (each face into about
// four), carrying the same data as split_node_stars; halves of a feature edge stay
// feature edges. Where two diagonals leave a node side by side,
// vertex-disjoint but adjacent, this opens a corridor between them. Returns
// the number of edges split.
int refine_faces(Surface& surface, FieldResult& fields, WaveResult& wave, const std::vector<int>& faces,
                 StageContext& ctx);

}  // namespace wq
