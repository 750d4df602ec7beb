#pragma once
// ALGORITHM.md §6.5: "if there is no path, split the edges inside the cell
// and retry". Every quasi-dual node meets as many min-max diagonals as it
// has neighbouring extrema, and the diagonals are vertex-disjoint, so a node
// needs more mesh edges than its valence, with free ones in every wedge
// between two diagonals. A vertex of degree 6 with a valence-5 node (a field
// singularity) leaves almost none: its diagonals cannot all be routed, and a
// region with a missing diagonal has 6 corners. Splitting the edges
// opposite every extremum doubles its degree without changing F: the
// midpoint takes the mean of its edge, so the PL critical points stay as
// they are, and it joins the apex across the edge too, so every new spoke
// is a corridor out of the star. (A centroid split of the star's faces also
// doubles the degree, but its new vertices touch only the extremum and two
// of its ring: a diagonal entering one is walled in by the two beside it.)
#include "core/common/context.h"
#include "core/field/fields.h"
#include "core/mesh/surface.h"
#include "core/wave/wave.h"

namespace wq {

struct NodeStarOptions {
  // Rounds of splitting the edges opposite every extremum (each doubles the
  // extremum's degree); 0 disables.
  int rounds = 1;
};

struct NodeStarResult {
  int extrema = 0;       // vertices whose stars were split
  int split_edges = 0;   // edges opposite the extrema split, over all rounds
};

// Local refinement for the complex, keeping the wave (ALGORITHM.md §6.5:
// "if there is no path, split the edges inside the cell and retry"). Both
// operations interpolate cc linearly, so F's PL critical points stay where
// they are; only the room between the diagonals grows.
//
// split_node_stars: splits, in place, every edge opposite an extremum of
// F = cc in its star (interior PL extrema, extrema along feature lines,
// corners) at its midpoint, and carries everything the later stages read
// onto the new vertices, edges and faces: the surface's maps to the input
// (new faces name their parent's input face), the features (halves of a
// feature edge stay feature edges, the edges across are not), the cross
// field (new vertices take an end's direction, new edges get frames and
// matchings), the sizes (from the size metric of the old edges, so
// anisotropy survives), the curvature, and the wave (new vertices the mean
// cc of their edge). Existing indices stay valid.
NodeStarResult split_node_stars(Surface& surface, FieldResult& fields, WaveResult& wave,
                                const NodeStarOptions& options, StageContext& ctx);

// Splits every edge of `faces` once at its midpoint (each face into about
// four), carrying the data as split_node_stars does. Where two diagonals leave a node side by side,
// vertex-disjoint but adjacent, this opens a corridor between them. Returns
// the number of edges split.
int refine_faces(Surface& surface, FieldResult& fields, WaveResult& wave, const std::vector<int>& faces,
                 StageContext& ctx);

}  // namespace wq
