#pragma once
// Refinement to a length bound (ALGORITHM.md §1.4, the paper's §8
// limitation): split-only, so the surface is kept exactly, then
// Delaunay flips inside flat parts for triangle quality.
#include <array>
#include <cstdint>
#include <vector>

#include "core/common/context.h"
#include "core/mesh/surface.h"

namespace wq {

// The default limit on the vertices after refinement, for the library and
// the CLI alike. The wave's solve needs about 30 KB per vertex at this
// scale (block: 9 GB at 308K vertices), so it keeps a job near 15 GB.
inline constexpr uint64_t kDefaultMaxRefinedVertices = 500'000;

struct RefineOptions {
  uint64_t max_vertices = kDefaultMaxRefinedVertices;  // LimitExceeded beyond this
  bool flip_for_quality = true;
  double flip_max_dihedral_deg = 1.0;  // only flip where the two faces are this flat
  int max_flip_passes = 10;
};

struct RefineResult {
  int split_edges = 0;
  int flipped_edges = 0;
  // Per vertex added, in index order (the first is the old vertex count):
  // the endpoints of the edge it split, so per-vertex data can be carried
  // by midpoint interpolation.
  std::vector<std::array<int, 2>> split_ends;
};

// Splits every edge e longer than max_length[e] at its midpoint, relatively
// longest first, until none is. An edge is split as a longest-edge
// bisection (Rivara): when a face next to it has a longer edge, that edge
// (and the longer ones on its path) is split first, even within its bound,
// so the angles stay bounded below and refinement ends on any bounds. It
// costs O((edges + splits) log) time. Per-edge data follow the edges: both halves
// of a split edge keep max_length and edge_flag (a feature stays a feature);
// the new edges across get the smallest max_length of their face and flag 0.
// Flagged edges are never flipped. Every vector in vertex_tags gets, for a new
// vertex, the OR of the split edge's endpoints. surface.input_face_of and
// input_vertex_of are kept (new vertices map to -1). Vertex and face indices
// valid before stay valid.
RefineResult refine_to_lengths(Surface& surface, std::vector<double>& max_length,
                               std::vector<uint8_t>& edge_flag,
                               const std::vector<std::vector<uint8_t>*>& vertex_tags,
                               const RefineOptions& options, StageContext& ctx);

}  // namespace wq
