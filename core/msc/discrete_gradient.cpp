#include "core/msc/discrete_gradient.h"

#include <algorithm>
#include <queue>
#include <utility>

namespace wq {

namespace {

// Lower-star cells are ordered by the ranks of their other vertices, highest
// first; an edge (v,w) precedes the triangles (v,w,x) with x < w.
struct CellKey {
  int first = -1, second = -1;
  bool operator<(const CellKey& o) const {
    return first != o.first ? first < o.first : second < o.second;
  }
};

}  // namespace

DiscreteGradient lower_star_gradient(const CutSurface& s, const std::vector<int>& rank,
                                     StageContext& ctx) {
  const int nv = s.n_vertices();
  DiscreteGradient g;
  g.vertex_pair.assign(nv, -1);
  g.edge_vertex.assign(s.n_edges(), -1);
  g.edge_face.assign(s.n_edges(), -1);
  g.face_pair.assign(s.n_faces(), -1);

  struct LowerEdge {
    int edge;
    CellKey key;
    bool assigned;
  };
  struct LowerFace {
    int face;
    CellKey key;
    int e[2];  // indices into the lower edges
    bool assigned;
  };
  std::vector<LowerEdge> le;
  std::vector<LowerFace> lf;
  std::vector<int> pq_one;                 // lower faces
  std::vector<std::pair<int, int>> pq_zero;  // (0 edge | 1 face, index)

  for (int v = 0; v < nv; ++v) {
    if ((v & 0xffff) == 0) ctx.check_cancelled();
    le.clear();
    lf.clear();
    const int rv = rank[v];
    for (int i = s.vertex_edge_offset[v]; i < s.vertex_edge_offset[v + 1]; ++i) {
      const int e = s.vertex_edges[i];
      const int w = s.other_vertex(e, v);
      if (rank[w] < rv) le.push_back({e, {rank[w], -1}, false});
    }
    if (le.empty()) continue;  // a minimum
    auto local_edge = [&](int e) {
      for (size_t i = 0; i < le.size(); ++i)
        if (le[i].edge == e) return static_cast<int>(i);
      return -1;
    };
    for (int i = s.vertex_face_offset[v]; i < s.vertex_face_offset[v + 1]; ++i) {
      const int f = s.vertex_faces[i];
      int k = 0;
      while (s.face_vertices[f][k] != v) ++k;
      const int a = s.face_vertices[f][(k + 1) % 3], b = s.face_vertices[f][(k + 2) % 3];
      if (rank[a] > rv || rank[b] > rv) continue;
      const int ea = local_edge(s.face_edges[f][k]);            // v -> a
      const int eb = local_edge(s.face_edges[f][(k + 2) % 3]);  // b -> v
      if (ea < 0 || eb < 0) continue;  // cannot happen on a valid complex
      lf.push_back({f, {std::max(rank[a], rank[b]), std::min(rank[a], rank[b])}, {ea, eb}, false});
    }

    // The vertex itself: a cut vertex pairs with its steepest lower cut
    // edge; the other lower cut edges stay critical (they belong to the 1D
    // gradient along the cut). An interior vertex pairs with its steepest
    // lower edge.
    if (s.on_boundary[v]) {
      int best = -1;
      for (size_t i = 0; i < le.size(); ++i) {
        if (!s.edge_on_boundary(le[i].edge)) continue;
        le[i].assigned = true;  // critical unless chosen below
        if (best < 0 || le[i].key < le[best].key) best = static_cast<int>(i);
      }
      if (best >= 0) {
        g.vertex_pair[v] = le[best].edge;
        g.edge_vertex[le[best].edge] = v;
      }
    } else {
      int best = 0;
      for (size_t i = 1; i < le.size(); ++i)
        if (le[i].key < le[best].key) best = static_cast<int>(i);
      g.vertex_pair[v] = le[best].edge;
      g.edge_vertex[le[best].edge] = v;
      le[best].assigned = true;
    }

    auto unassigned = [&](const LowerFace& f) { return int(!le[f.e[0]].assigned) + int(!le[f.e[1]].assigned); };
    auto push_cofaces = [&](int edge_index) {
      for (size_t j = 0; j < lf.size(); ++j) {
        if (lf[j].assigned) continue;
        if (lf[j].e[0] != edge_index && lf[j].e[1] != edge_index) continue;
        if (unassigned(lf[j]) == 1) pq_one.push_back(static_cast<int>(j));
      }
    };
    pq_one.clear();
    pq_zero.clear();
    for (size_t j = 0; j < lf.size(); ++j)
      if (unassigned(lf[j]) == 1) pq_one.push_back(static_cast<int>(j));
    for (size_t i = 0; i < le.size(); ++i)
      if (!le[i].assigned) pq_zero.push_back({0, static_cast<int>(i)});

    auto key_of = [&](const std::pair<int, int>& c) { return c.first == 0 ? le[c.second].key : lf[c.second].key; };
    while (!pq_one.empty() || !pq_zero.empty()) {
      while (!pq_one.empty()) {
        auto it = std::min_element(pq_one.begin(), pq_one.end(),
                                   [&](int x, int y) { return lf[x].key < lf[y].key; });
        const int j = *it;
        pq_one.erase(it);
        if (lf[j].assigned) continue;
        const int n = unassigned(lf[j]);
        if (n == 0) {
          pq_zero.push_back({1, j});
          continue;
        }
        if (n != 1) continue;  // re-queued later when it drops to one
        const int ei = !le[lf[j].e[0]].assigned ? lf[j].e[0] : lf[j].e[1];
        le[ei].assigned = true;
        lf[j].assigned = true;
        g.edge_face[le[ei].edge] = lf[j].face;
        g.face_pair[lf[j].face] = le[ei].edge;
        push_cofaces(ei);
      }
      if (!pq_zero.empty()) {
        auto it = std::min_element(pq_zero.begin(), pq_zero.end(),
                                   [&](const auto& x, const auto& y) { return key_of(x) < key_of(y); });
        const auto c = *it;
        pq_zero.erase(it);
        if (c.first == 0) {
          if (le[c.second].assigned) continue;
          le[c.second].assigned = true;  // critical edge
          push_cofaces(c.second);
        } else {
          lf[c.second].assigned = true;  // critical face
        }
      }
    }
  }
  return g;
}

int descend(const CutSurface& s, const DiscreteGradient& g, int v, std::vector<int>* edges) {
  if (edges) edges->clear();
  while (g.vertex_pair[v] >= 0) {
    const int e = g.vertex_pair[v];
    if (edges) edges->push_back(e);
    v = s.other_vertex(e, v);
  }
  return v;
}

int ascend(const CutSurface& s, const DiscreteGradient& g, int f, std::vector<int>* faces) {
  if (faces) faces->clear();
  for (;;) {
    if (faces) faces->push_back(f);
    const int e = g.face_pair[f];
    if (e < 0) return f;
    f = s.other_face(e, f);
  }
}

int highest_vertex(const CutSurface& s, const std::vector<int>& rank, int f) {
  int best = s.face_vertices[f][0];
  for (int k = 1; k < 3; ++k)
    if (rank[s.face_vertices[f][k]] > rank[best]) best = s.face_vertices[f][k];
  return best;
}

int cancel_persistence_pairs(const CutSurface& s, const std::vector<double>& value,
                             const std::vector<int>& rank, const CancellationOptions& options,
                             DiscreteGradient& g, StageContext& ctx) {
  auto edge_value = [&](int e) { return std::max(value[s.edge_vertices[e][0]], value[s.edge_vertices[e][1]]); };
  auto face_value = [&](int f) { return value[highest_vertex(s, rank, f)]; };
  auto fixed_min = [&](int v) { return s.on_boundary[v] != 0; };
  auto fixed_max = [&](int f) { return s.on_boundary[highest_vertex(s, rank, f)] != 0; };

  struct Candidate {
    double persistence;
    int saddle;
    int start;  // endpoint vertex (descending) or coface (ascending)
    bool ascending;
    bool operator>(const Candidate& o) const { return persistence > o.persistence; }
  };
  auto best_candidate = [&](int e, Candidate& out) {
    bool found = false;
    const double ve = edge_value(e);
    const int a = s.edge_vertices[e][0], b = s.edge_vertices[e][1];
    const int ma = descend(s, g, a), mb = descend(s, g, b);
    if (ma != mb) {
      for (int k = 0; k < 2; ++k) {
        const int m = k == 0 ? ma : mb;
        if (fixed_min(m)) continue;
        const double p = ve - value[m];
        if (!found || p < out.persistence) out = {p, e, k == 0 ? a : b, false}, found = true;
      }
    }
    const int f0 = s.edge_faces[e][0], f1 = s.edge_faces[e][1];
    if (f1 >= 0) {
      const int Ma = ascend(s, g, f0), Mb = ascend(s, g, f1);
      if (Ma != Mb) {
        for (int k = 0; k < 2; ++k) {
          const int M = k == 0 ? Ma : Mb;
          if (fixed_max(M)) continue;
          const double p = face_value(M) - ve;
          if (!found || p < out.persistence) out = {p, e, k == 0 ? f0 : f1, true}, found = true;
        }
      }
    }
    return found && out.persistence < options.persistence;
  };

  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> pq;
  for (int e = 0; e < s.n_edges(); ++e) {
    if (s.edge_on_boundary(e) || !g.edge_critical(e)) continue;
    Candidate c;
    if (best_candidate(e, c)) pq.push(c);
  }
  int cancelled = 0;
  std::vector<int> path;
  while (!pq.empty() && cancelled < options.max_cancellations) {
    if ((cancelled & 0xff) == 0) ctx.check_cancelled();
    const Candidate top = pq.top();
    pq.pop();
    if (!g.edge_critical(top.saddle)) continue;
    Candidate c;
    if (!best_candidate(top.saddle, c)) continue;
    if (c.persistence > top.persistence + 1e-15) {
      pq.push(c);
      continue;
    }
    const int e = c.saddle;
    if (!c.ascending) {
      // s - x0 - e0 - x1 - ... - m  becomes  (x0,s) (x1,e0) ... (m,e_{k-1}).
      int x = c.start;
      int paired = e;
      for (;;) {
        const int next_edge = g.vertex_pair[x];
        g.vertex_pair[x] = paired;
        g.edge_vertex[paired] = x;
        if (next_edge < 0) break;
        paired = next_edge;
        x = s.other_vertex(next_edge, x);
      }
    } else {
      // s - f0 - e0 - f1 - ... - M  becomes  (s,f0) (e0,f1) ... (e_{k-1},M).
      int f = c.start;
      int paired = e;
      for (;;) {
        const int next_edge = g.face_pair[f];
        g.face_pair[f] = paired;
        g.edge_face[paired] = f;
        if (next_edge < 0) break;
        paired = next_edge;
        f = s.other_face(next_edge, f);
      }
    }
    ++cancelled;
  }
  return cancelled;
}

}  // namespace wq
