#pragma once
// Forman discrete gradient on the cut surface by the lower-star algorithm
// (Robins, Wood, Sheppard 2011), with the mirror rule on the cuts: a cut
// (boundary) vertex pairs only with a cut edge and a cut edge never pairs
// with a triangle, so the gradient is the restriction of a symmetric one on
// the reflection-doubled surface. Then persistence cancellation by path
// reversal.
#include <vector>

#include "core/common/context.h"
#include "core/msc/cut_surface.h"

namespace wq {

struct DiscreteGradient {
  std::vector<int> vertex_pair;  // per cut vertex: paired edge, -1 critical
  std::vector<int> edge_vertex;  // per cut edge: paired vertex or -1
  std::vector<int> edge_face;    // per cut edge: paired face or -1
  std::vector<int> face_pair;    // per face: paired edge, -1 critical

  bool vertex_critical(int v) const { return vertex_pair[v] < 0; }
  bool edge_critical(int e) const { return edge_vertex[e] < 0 && edge_face[e] < 0; }
  bool face_critical(int f) const { return face_pair[f] < 0; }
};

// rank: a total order on the cut vertices (a permutation of 0..n-1).
DiscreteGradient lower_star_gradient(const CutSurface& s, const std::vector<int>& rank,
                                     StageContext& ctx);

// The descending V-path from vertex v: the edges it follows; ends at the
// critical vertex returned.
int descend(const CutSurface& s, const DiscreteGradient& g, int v, std::vector<int>* edges = nullptr);
// The ascending dual path from face f: the faces it visits (f first); ends
// at the critical face returned.
int ascend(const CutSurface& s, const DiscreteGradient& g, int f, std::vector<int>* faces = nullptr);

// The highest (by rank) cut vertex of face f.
int highest_vertex(const CutSurface& s, const std::vector<int>& rank, int f);

struct CancellationOptions {
  double persistence = 0.3;
  long max_cancellations = 1L << 40;
};

// Cancels (saddle, extremum) pairs joined by a unique V-path, in increasing
// persistence |F_s - F_e| while below options.persistence. Saddles are
// critical interior edges. Minima on a cut and maxima whose highest vertex
// is on a cut are the feature/boundary extrema and are never cancelled.
// value: per cut vertex. Returns the number of cancelled pairs.
int cancel_persistence_pairs(const CutSurface& s, const std::vector<double>& value,
                             const std::vector<int>& rank, const CancellationOptions& options,
                             DiscreteGradient& g, StageContext& ctx);

}  // namespace wq
