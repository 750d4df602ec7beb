// ALGORITHM.md §6: the quasi-dual complex of the wave F = cc.
//
// 1. Cut the surface along features and open boundaries (cut_surface.h).
// 2. Extrema along each feature chain from the 1D restriction of F, with
//    1D persistence cancellation; the chain values are made strictly
//    monotone between them and the extrema are lifted above (below) their
//    neighbours, so every side of a feature sees the same strict extrema.
// 3. Discrete gradient with the mirror rule, persistence cancellation.
// 4. MS cells: face corners labelled (min reached from the vertex, max
//    reached from the face), flooded without crossing separatrices.
// 5. One min-max diagonal per cell, by Dijkstra inside the cell, vertex
//    disjoint from the others (rip-up and reroute where earlier ones wall a
//    cell in); a cell along a cut between consecutive feature extrema uses
//    the cut itself.
// 6. Charts: the face components between diagonals and cuts. Diagonals
//    that end inside their region are dropped; digons merge into a
//    neighbour; annuli are cut into two disks from rim to rim; 2m-gons
//    split into quads by interior max-min diagonals, or at a new node inside
//    joined to every other corner. Nodes that every chart at them has as a
//    flat corner are dissolved where the charts merge into quads. Each
//    region is checked (disk, one boundary loop, 4 distinct corners, 4 whole
//    sides).
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <set>
#include <string>
#include <utility>

#include "core/common/errors.h"
#include "core/msc/cut_surface.h"
#include "core/msc/discrete_gradient.h"
#include "core/msc/quasi_dual.h"

namespace wq {

namespace {

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

void unite(std::vector<int>& parent, int a, int b) {
  a = find_root(parent, a);
  b = find_root(parent, b);
  if (a != b) parent[a] = b;
}

// Feature chains of the mesh: maximal paths of cut edges between junctions
// (feature valence != 2, or corners), or closed loops.
struct Chain {
  std::vector<int> vertices;  // mesh vertices; open chains start and end at junctions
  std::vector<int> edges;     // mesh edges, edges[i] from vertices[i] to the next
  bool closed = false;
};

struct FeatureExtrema {
  std::vector<double> value;    // per mesh vertex: F, modified along the cuts
  std::vector<int8_t> node;     // per mesh vertex: +1 max, -1 min on a cut, 0 otherwise
  std::vector<uint8_t> free_end;  // per mesh vertex: one cut edge (a line stops there)
  std::vector<uint8_t> junction;  // per mesh vertex: a chain ends there (cut valence != 2, or a corner)
  std::vector<Chain> chains;
  int cancelled_1d = 0;
};

FeatureExtrema feature_extrema(const TriMesh& mesh, const std::vector<double>& F,
                               const std::vector<uint8_t>& edge_is_cut,
                               const std::vector<uint8_t>& vertex_is_corner, const MscOptions& opt) {
  const int nv = static_cast<int>(mesh.n_vertices());
  FeatureExtrema out;
  out.value = F;
  out.node.assign(nv, 0);
  auto is_cut = [&](int e) {
    return mesh.is_boundary(mesh.edge_handle(e)) ||
           (e < static_cast<int>(edge_is_cut.size()) && edge_is_cut[e] != 0);
  };
  std::vector<std::vector<int>> cut_edges(nv);
  for (auto eh : mesh.edges()) {
    if (!is_cut(eh.idx())) continue;
    cut_edges[mesh.to_vertex_handle(mesh.halfedge_handle(eh, 0)).idx()].push_back(eh.idx());
    cut_edges[mesh.to_vertex_handle(mesh.halfedge_handle(eh, 1)).idx()].push_back(eh.idx());
  }
  auto other = [&](int e, int v) {
    const auto eh = mesh.edge_handle(e);
    const int a = mesh.to_vertex_handle(mesh.halfedge_handle(eh, 0)).idx();
    return a == v ? mesh.to_vertex_handle(mesh.halfedge_handle(eh, 1)).idx() : a;
  };
  std::vector<uint8_t> junction(nv, 0);
  for (int v = 0; v < nv; ++v) {
    const size_t d = cut_edges[v].size();
    const bool corner = v < static_cast<int>(vertex_is_corner.size()) && vertex_is_corner[v];
    junction[v] = d > 0 && (d != 2 || corner);
  }
  out.free_end.assign(nv, 0);
  for (int v = 0; v < nv; ++v) out.free_end[v] = cut_edges[v].size() == 1;
  out.junction = junction;
  auto less = [&](int a, int b) { return F[a] != F[b] ? F[a] < F[b] : a < b; };
  auto ring_extreme = [&](int v, bool max) {
    double r = F[v];
    for (auto w : mesh.vv_range(mesh.vertex_handle(v))) r = max ? std::max(r, F[w.idx()]) : std::min(r, F[w.idx()]);
    return r;
  };
  const double lift = opt.feature_extremum_lift;
  auto make_node = [&](int v, int type) {
    out.node[v] = static_cast<int8_t>(type);
    out.value[v] = type > 0 ? ring_extreme(v, true) + lift : ring_extreme(v, false) - lift;
  };
  // Junctions are always nodes: a max if every cut neighbour is lower, a
  // min if every one is higher, else by the sign of the wave there.
  for (int v = 0; v < nv; ++v) {
    if (!junction[v]) continue;
    bool all_lower = true, all_higher = true;
    for (int e : cut_edges[v]) {
      const int w = other(e, v);
      if (less(v, w)) all_lower = false;
      else all_higher = false;
    }
    make_node(v, all_lower ? 1 : all_higher ? -1 : (F[v] >= 0 ? 1 : -1));
  }

  // Walk the chains.
  std::vector<Chain>& chains = out.chains;
  std::vector<uint8_t> used(mesh.n_edges(), 0);
  auto walk = [&](int start, int e0) {
    Chain c;
    c.vertices.push_back(start);
    int v = start, e = e0;
    for (;;) {
      used[e] = 1;
      c.edges.push_back(e);
      v = other(e, v);
      if (v == start) {
        c.closed = !junction[start];
        if (!c.closed) c.vertices.push_back(v);
        break;
      }
      c.vertices.push_back(v);
      if (junction[v]) break;
      int next = -1;
      for (int f : cut_edges[v])
        if (!used[f]) next = f;
      if (next < 0) break;
      e = next;
    }
    chains.push_back(std::move(c));
  };
  for (int v = 0; v < nv; ++v)
    if (junction[v])
      for (int e : cut_edges[v])
        if (!used[e]) walk(v, e);
  for (int v = 0; v < nv; ++v)
    for (int e : cut_edges[v])
      if (!used[e]) walk(v, e);

  for (const Chain& c : chains) {
    const std::vector<int>& p = c.vertices;
    const int n = static_cast<int>(p.size());
    if (n < 2) continue;
    // Critical positions of the 1D restriction (junction ends included).
    std::vector<int> crit;
    std::vector<int> type;
    auto value_less = [&](int i, int j) {
      const double a = out.value[p[i]], b = out.value[p[j]];
      return a != b ? a < b : p[i] < p[j];
    };
    if (!c.closed) {
      crit.push_back(0);
      type.push_back(out.node[p[0]]);
    }
    const int first = c.closed ? 0 : 1, last = c.closed ? n - 1 : n - 2;
    for (int i = first; i <= last; ++i) {
      const int a = (i - 1 + n) % n, b = (i + 1) % n;
      const bool lo_a = value_less(a, i), lo_b = value_less(b, i);
      if (lo_a && lo_b) crit.push_back(i), type.push_back(1);
      else if (!lo_a && !lo_b) crit.push_back(i), type.push_back(-1);
    }
    if (!c.closed) {
      crit.push_back(n - 1);
      type.push_back(out.node[p[n - 1]]);
    }
    // 1D cancellation of adjacent interior pairs below tau_p.
    auto fixed = [&](size_t k) { return !c.closed && (k == 0 || k + 1 == crit.size()); };
    for (;;) {
      const size_t m = crit.size();
      if (c.closed ? m <= 2 : m <= 3) break;
      double best = opt.persistence;
      size_t bi = m;
      const size_t pairs = c.closed ? m : m - 1;
      for (size_t k = 0; k < pairs; ++k) {
        const size_t k2 = (k + 1) % m;
        if (fixed(k) || fixed(k2)) continue;
        const double d = std::abs(out.value[p[crit[k]]] - out.value[p[crit[k2]]]);
        if (d < best) best = d, bi = k;
      }
      if (bi == m) break;
      const size_t k2 = (bi + 1) % m;
      // Erase the higher index first.
      const size_t hi = std::max(bi, k2), lo = std::min(bi, k2);
      crit.erase(crit.begin() + hi);
      type.erase(type.begin() + hi);
      crit.erase(crit.begin() + lo);
      type.erase(type.begin() + lo);
      ++out.cancelled_1d;
    }
    for (size_t k = 0; k < crit.size(); ++k)
      if (!fixed(k)) make_node(p[crit[k]], type[k]);
    // Strictly monotone values between consecutive extrema.
    const size_t m = crit.size();
    const size_t segments = c.closed ? m : m - 1;
    const double delta = 0.5 * lift;
    for (size_t k = 0; k < segments; ++k) {
      const int i0 = crit[k], i1 = crit[(k + 1) % m];
      std::vector<int> inner;
      for (int i = (i0 + 1) % n; i != i1; i = (i + 1) % n) inner.push_back(p[i]);
      if (inner.empty()) continue;
      int lo_v = p[i0], hi_v = p[i1];
      if (out.value[lo_v] > out.value[hi_v]) {
        std::swap(lo_v, hi_v);
        std::reverse(inner.begin(), inner.end());
      }
      const double lo = out.value[lo_v], hi = out.value[hi_v];
      const double t = static_cast<double>(inner.size() + 1);
      double r = lo;
      for (size_t i = 0; i < inner.size(); ++i) {
        if (hi - lo > 2 * delta) {
          r = std::max(r, std::clamp(F[inner[i]], lo, hi - delta));
          out.value[inner[i]] = r + delta * static_cast<double>(i + 1) / t;
        } else {
          out.value[inner[i]] = lo + (hi - lo) * static_cast<double>(i + 1) / t;
        }
      }
    }
  }
  return out;
}

// MscOptions::trim_free_ends: uncuts, from each free end of a line, the
// edges back to the first vertex that is an extremum of the 1D wave along the
// line with |F| >= threshold, or to its junction. A line free at both ends
// keeps the stretch between its first and last such extremum, a chart side
// or more whose ends are nodes of the wave; with fewer than two it is not cut
// at all: it is shorter than a chart side, and the chart it lies in would
// wrap round it. Returns the number of lines trimmed; adds the edges uncut to
// *uncut and the lines left wholly uncut to *dropped.
int trim_free_ends(const std::vector<double>& F, const FeatureExtrema& fx, double threshold,
                   std::vector<uint8_t>& cut, int* uncut, int* dropped) {
  int trimmed = 0;
  for (const Chain& c : fx.chains) {
    if (c.closed) continue;
    const int n = static_cast<int>(c.vertices.size());
    const bool free_first = fx.free_end[c.vertices[0]] != 0, free_last = fx.free_end[c.vertices[n - 1]] != 0;
    if (!free_first && !free_last) continue;
    auto wave_node = [&](int i) {
      const int v = c.vertices[i];
      return fx.node[v] != 0 && std::abs(F[v]) >= threshold;
    };
    // Vertices lo..hi (by index along the chain) stay cut.
    int lo = 0, hi = n - 1;
    if (free_first)
      for (lo = 1; lo < n - 1 && !wave_node(lo);) ++lo;
    if (free_last)
      for (hi = n - 2; hi > 0 && !wave_node(hi);) --hi;
    if (lo >= hi) lo = hi = 0;  // nothing between: the whole line is uncut
    for (int i = 0; i < n - 1; ++i)
      if (i < lo || i >= hi) {
        cut[c.edges[i]] = 0;
        ++*uncut;
      }
    *dropped += lo == hi;
    ++trimmed;
  }
  return trimmed;
}

struct Cell {
  int min_vertex = -1;  // cut vertex
  int max_face = -1;
  int max_vertex = -1;  // cut vertex: highest of max_face
  int corners = 0;
  bool touches_min = false, touches_max = false;
  int boundary_segment = -1;  // the cut segment serving as its diagonal
  int diagonal = -1;
};

struct BoundarySegment {
  std::vector<int> vertices;  // cut vertices, node to node along the cut (face orientation)
  std::vector<int> edges;
};

// A path on the cut surface: its vertices from source to target, the edges
// between them, and its cost. Empty when the target was not reached.
struct CutPath {
  double cost = std::numeric_limits<double>::infinity();
  std::vector<int> vertices, edges;
};

// Dijkstra over the cut surface's edges, with buffers kept between
// searches so each costs only what it visits. step(e, v, w) is the cost of
// walking edge e from v to w, negative to forbid it. At most `budget`
// vertices are settled; `settled` (optional) gets each one but the source
// with its distance, nearest first.
class PathSearch {
 public:
  explicit PathSearch(const CutSurface& s)
      : s_(s), dist_(s.n_vertices(), std::numeric_limits<double>::infinity()), via_(s.n_vertices(), -1) {}

  template <class Step>
  CutPath run(int source, int target, const Step& step, size_t budget = std::numeric_limits<size_t>::max(),
              std::vector<std::pair<int, double>>* settled_out = nullptr) {
    if (settled_out) settled_out->clear();
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
    dist_[source] = 0;
    touched_.push_back(source);
    pq.push({0.0, source});
    bool found = false;
    size_t settled = 0;
    while (!pq.empty()) {
      const auto [d, v] = pq.top();
      pq.pop();
      if (d > dist_[v]) continue;
      if (++settled > budget) break;
      if (settled_out && v != source) settled_out->push_back({v, d});
      if (v == target) {
        found = true;
        break;
      }
      for (int i = s_.vertex_edge_offset[v]; i < s_.vertex_edge_offset[v + 1]; ++i) {
        const int e = s_.vertex_edges[i];
        const int w = s_.other_vertex(e, v);
        const double cost = step(e, v, w);
        if (cost < 0) continue;
        const double nd = d + cost;
        if (nd < dist_[w]) {
          if (std::isinf(dist_[w])) touched_.push_back(w);
          dist_[w] = nd;
          via_[w] = e;
          pq.push({nd, w});
        }
      }
    }
    CutPath path;
    if (found) {
      path.cost = dist_[target];
      path.vertices.push_back(target);
      for (int v = target; v != source;) {
        path.edges.push_back(via_[v]);
        v = s_.other_vertex(via_[v], v);
        path.vertices.push_back(v);
      }
      std::reverse(path.vertices.begin(), path.vertices.end());
      std::reverse(path.edges.begin(), path.edges.end());
    }
    for (int v : touched_) dist_[v] = std::numeric_limits<double>::infinity(), via_[v] = -1;
    touched_.clear();
    return path;
  }

 private:
  const CutSurface& s_;
  std::vector<double> dist_;
  std::vector<int> via_;
  std::vector<int> touched_;
};

}  // namespace

std::string invalid_reason_kind(const std::string& reason) {
  if (reason.rfind("corner ", 0) == 0) return "a repeated corner";
  if (reason.rfind("side ", 0) == 0) return "a side that is not one whole quasi-dual edge";
  return reason.substr(0, reason.find(" at vertex "));
}

std::string invalid_region_cause(const std::string& kind) {
  if (kind.rfind("not a disk", 0) == 0) return "a handle smaller than the quad size";
  // Both cut copies of one feature node are corners: the chart wraps round
  // the end of a feature line that stops inside it.
  if (kind == "a repeated corner")
    return "the chart reaches both sides of one feature line, usually round the free end of a line that stops "
           "inside it (a higher --feature-angle, or excluding that line's edges in --constraints, removes the line)";
  return "a feature detail smaller than the quad size, or too few wave extrema there for 4-sided charts";
}

QuasiDualComplex build_quasi_dual(const Surface& surface, const FieldResult& fields,
                                  const WaveResult& wave, const MscOptions& options,
                                  StageContext& ctx) {
  const TriMesh& mesh = surface.mesh;
  const int nv = static_cast<int>(mesh.n_vertices());
  const int nf = static_cast<int>(mesh.n_faces());
  if (static_cast<int>(wave.f.size()) != nv)
    throw InvalidInput("msc: the wave has " + std::to_string(wave.f.size()) + " values for " +
                       std::to_string(nv) + " vertices");
  const auto& feat = fields.features;
  if (!feat.edge_is_feature.empty() && feat.edge_is_feature.size() != mesh.n_edges())
    throw InvalidInput("msc: the feature flags cover " + std::to_string(feat.edge_is_feature.size()) +
                       " edges of " + std::to_string(mesh.n_edges()));
  if (!(options.persistence >= 0) || !(options.outside_cell_penalty >= 1) || !(options.feature_extremum_lift > 0) ||
      !(options.rip_up_penalty >= 1) || options.max_rip_ups_per_cell < 0)
    throw InvalidInput(
        "msc: options need persistence >= 0, outside_cell_penalty >= 1, feature_extremum_lift > 0, "
        "rip_up_penalty >= 1, max_rip_ups_per_cell >= 0");
  std::vector<double> F(nv);
  for (int v = 0; v < nv; ++v) {
    F[v] = wave.f[v][0];
    if (!std::isfinite(F[v]))
      throw NumericalFailure("msc: the wave is not finite at vertex " + std::to_string(v));
  }
  QuasiDualComplex out;
  out.face_chart.assign(nf, -1);
  if (nf == 0) return out;

  ctx.progress(0.0, "critical points");
  out.pl_counts = classify_pl_critical_points(mesh, F);

  // 1-2. Cut surface and feature extrema.
  std::vector<uint8_t> cut = feat.edge_is_feature;
  FeatureExtrema fx = feature_extrema(mesh, F, cut, feat.vertex_is_corner, options);
  if (options.trim_free_ends && !cut.empty()) {
    out.trimmed_free_ends =
        trim_free_ends(F, fx, options.sanity_threshold, cut, &out.trimmed_edges, &out.uncut_lines);
    if (out.trimmed_free_ends > 0) {
      fx = feature_extrema(mesh, F, cut, feat.vertex_is_corner, options);
      ctx.log().info("msc: {} feature lines end inside the surface; {} edges from their free ends back to a node "
                     "of the wave are not cut ({} lines shorter than a chart side not cut at all)",
                     out.trimmed_free_ends, out.trimmed_edges, out.uncut_lines);
    }
  }
  const CutSurface s = build_cut_surface(mesh, cut);
  const int ns = s.n_vertices();
  const int ne = s.n_edges();
  std::vector<double> value(ns);
  for (int v = 0; v < ns; ++v) value[v] = fx.value[s.mesh_vertex[v]];
  std::vector<int> order(ns);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    if (value[a] != value[b]) return value[a] < value[b];
    if (s.mesh_vertex[a] != s.mesh_vertex[b]) return s.mesh_vertex[a] < s.mesh_vertex[b];
    return a < b;
  });
  std::vector<int> rank(ns);
  for (int i = 0; i < ns; ++i) rank[order[i]] = i;
  ctx.check_cancelled();

  // 3. Gradient and simplification.
  ctx.progress(0.1, "discrete gradient");
  DiscreteGradient g = lower_star_gradient(s, rank, ctx);
  CancellationOptions copt;
  copt.persistence = options.persistence;
  copt.max_cancellations = static_cast<long>(options.max_cancellations_per_vertex * nv) + 16;
  ctx.progress(0.25, "simplification");
  out.cancelled_pairs = cancel_persistence_pairs(s, value, rank, copt, g, ctx) + fx.cancelled_1d;

  // Critical points, merged per mesh vertex.
  std::vector<uint8_t> is_node(ns, 0);  // cut vertices that are quasi-dual nodes
  std::vector<int8_t> mesh_kind(nv, 0);  // -1 min, +1 max
  std::map<int, int> saddle_mult;
  for (int v = 0; v < ns; ++v)
    if (g.vertex_critical(v)) is_node[v] = 1, mesh_kind[s.mesh_vertex[v]] = -1;
  for (int f = 0; f < nf; ++f)
    if (g.face_critical(f)) {
      const int hv = highest_vertex(s, rank, f);
      is_node[hv] = 1;
      mesh_kind[s.mesh_vertex[hv]] = 1;
    }
  for (int v = 0; v < ns; ++v)
    if (s.on_boundary[v] && fx.node[s.mesh_vertex[v]] != 0) is_node[v] = 1;
  std::vector<int> saddle_edges;
  for (int e = 0; e < ne; ++e) {
    if (s.edge_on_boundary(e) || !g.edge_critical(e)) continue;
    saddle_edges.push_back(e);
    const int a = s.edge_vertices[e][0], b = s.edge_vertices[e][1];
    ++saddle_mult[s.mesh_vertex[rank[a] > rank[b] ? a : b]];
  }
  std::vector<uint8_t> mesh_on_cut(nv, 0);
  for (int v = 0; v < ns; ++v)
    if (s.on_boundary[v]) mesh_on_cut[s.mesh_vertex[v]] = 1;
  for (int v = 0; v < nv; ++v) {
    if (mesh_kind[v] == 0) continue;
    CriticalPoint cp;
    cp.vertex = v;
    cp.kind = mesh_kind[v] < 0 ? CriticalKind::Minimum : CriticalKind::Maximum;
    cp.on_boundary = mesh_on_cut[v];
    out.critical_points.push_back(cp);
    (mesh_kind[v] < 0 ? out.minima : out.maxima)++;
    if (std::abs(F[v]) < options.sanity_threshold) ++out.suspicious_extrema;
  }
  for (const auto& [v, m] : saddle_mult) {
    CriticalPoint cp;
    cp.vertex = v;
    cp.kind = CriticalKind::Saddle;
    cp.multiplicity = m;
    cp.on_boundary = mesh_on_cut[v];
    out.critical_points.push_back(cp);
    out.saddles += m;
    if (std::abs(F[v]) > options.sanity_threshold) ++out.suspicious_saddles;
  }
  if (out.suspicious_extrema + out.suspicious_saddles > 0)
    ctx.log().warn("msc: {} extrema with |F| < {} and {} saddles with |F| > {}: the wave may be under-sampled",
                   out.suspicious_extrema, options.sanity_threshold, out.suspicious_saddles,
                   options.sanity_threshold);
  ctx.check_cancelled();

  // Separatrices: edges on descending paths, face-edge steps on ascending ones.
  ctx.progress(0.35, "separatrices");
  auto point = [&](int cut_vertex) { return to_eigen(mesh.point(mesh.vertex_handle(s.mesh_vertex[cut_vertex]))); };
  auto face_center = [&](int f) {
    return (point(s.face_vertices[f][0]) + point(s.face_vertices[f][1]) + point(s.face_vertices[f][2])) / 3.0;
  };
  auto edge_mid = [&](int e) { return 0.5 * (point(s.edge_vertices[e][0]) + point(s.edge_vertices[e][1])); };
  std::vector<uint8_t> edge_sep(ne, 0);
  std::vector<uint8_t> step_blocked(3 * static_cast<size_t>(nf), 0);
  {
    std::vector<int> path;
    for (int e : saddle_edges) {
      edge_sep[e] = 1;
      for (int end = 0; end < 2; ++end) {
        int v = s.edge_vertices[e][end];
        Separatrix sep;
        sep.points.push_back(edge_mid(e));
        sep.points.push_back(point(v));
        descend(s, g, v, &path);
        for (int pe : path) {
          edge_sep[pe] = 1;
          v = s.other_vertex(pe, v);
          sep.points.push_back(point(v));
        }
        out.separatrices.push_back(std::move(sep));
      }
      for (int side = 0; side < 2; ++side) {
        const int f0 = s.edge_faces[e][side];
        Separatrix sep;
        sep.ascending = true;
        sep.points.push_back(edge_mid(e));
        ascend(s, g, f0, &path);
        int entry = e;
        for (int f : path) {
          step_blocked[3 * f + s.local_edge(f, entry)] = 1;
          sep.points.push_back(face_center(f));
          const int exit = g.face_pair[f];
          if (exit < 0) break;
          step_blocked[3 * f + s.local_edge(f, exit)] = 1;
          sep.points.push_back(edge_mid(exit));
          entry = exit;
        }
        out.separatrices.push_back(std::move(sep));
      }
    }
  }
  ctx.check_cancelled();

  // 4. MS cells over face corners.
  ctx.progress(0.45, "cells");
  std::vector<int> dmin(ns, -1), dmax(nf, -1);
  {
    std::vector<int> stack;
    for (int v = 0; v < ns; ++v) {
      int x = v;
      stack.clear();
      while (dmin[x] < 0 && g.vertex_pair[x] >= 0) {
        stack.push_back(x);
        x = s.other_vertex(g.vertex_pair[x], x);
      }
      const int d = dmin[x] >= 0 ? dmin[x] : x;
      dmin[x] = d;
      for (int y : stack) dmin[y] = d;
    }
    for (int f = 0; f < nf; ++f) {
      int x = f;
      stack.clear();
      while (dmax[x] < 0 && g.face_pair[x] >= 0) {
        stack.push_back(x);
        x = s.other_face(g.face_pair[x], x);
      }
      const int d = dmax[x] >= 0 ? dmax[x] : x;
      dmax[x] = d;
      for (int y : stack) dmax[y] = d;
    }
  }
  const int ncorner = 3 * nf;
  auto corner_vertex = [&](int c) { return s.face_vertices[c / 3][c % 3]; };
  auto same_label = [&](int c1, int c2) {
    return dmin[corner_vertex(c1)] == dmin[corner_vertex(c2)] && dmax[c1 / 3] == dmax[c2 / 3];
  };
  std::vector<int> parent(ncorner);
  std::iota(parent.begin(), parent.end(), 0);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const int c1 = 3 * f + k, c2 = 3 * f + (k + 1) % 3;
      if (!step_blocked[c1] && same_label(c1, c2)) unite(parent, c1, c2);
    }
  auto corner_of = [&](int f, int v) {
    for (int k = 0; k < 3; ++k)
      if (s.face_vertices[f][k] == v) return 3 * f + k;
    return -1;
  };
  for (int e = 0; e < ne; ++e) {
    if (s.edge_on_boundary(e) || edge_sep[e]) continue;
    const int f = s.edge_faces[e][0], h = s.edge_faces[e][1];
    for (int v : s.edge_vertices[e]) {
      const int c1 = corner_of(f, v), c2 = corner_of(h, v);
      if (same_label(c1, c2)) unite(parent, c1, c2);
    }
  }
  std::vector<int> corner_cell(ncorner, -1);
  std::vector<Cell> cells;
  for (int c = 0; c < ncorner; ++c) {
    const int r = find_root(parent, c);
    if (corner_cell[r] < 0) {
      corner_cell[r] = static_cast<int>(cells.size());
      Cell cell;
      cell.min_vertex = dmin[corner_vertex(c)];
      cell.max_face = dmax[c / 3];
      cell.max_vertex = highest_vertex(s, rank, cell.max_face);
      cells.push_back(cell);
    }
    const int id = corner_cell[r];
    corner_cell[c] = id;
    Cell& cell = cells[id];
    ++cell.corners;
    if (corner_vertex(c) == cell.min_vertex) cell.touches_min = true;
    if (corner_vertex(c) == cell.max_vertex) cell.touches_max = true;
  }
  out.cells = static_cast<int>(cells.size());
  ctx.check_cancelled();

  // Cut segments between consecutive nodes.
  std::vector<int> out_boundary(ns, -1);
  for (int e = 0; e < ne; ++e)
    if (s.edge_on_boundary(e)) out_boundary[s.edge_vertices[e][0]] = e;
  std::vector<BoundarySegment> segments;
  std::vector<int> seg_of_edge(ne, -1);
  auto trace_segment = [&](int start) {
    BoundarySegment seg;
    seg.vertices.push_back(start);
    int v = start;
    for (;;) {
      const int e = out_boundary[v];
      if (e < 0 || seg_of_edge[e] >= 0) break;
      seg_of_edge[e] = static_cast<int>(segments.size());
      seg.edges.push_back(e);
      v = s.edge_vertices[e][1];
      seg.vertices.push_back(v);
      if (is_node[v]) break;
    }
    if (!seg.edges.empty()) segments.push_back(std::move(seg));
  };
  auto trace_segments = [&] {
    segments.clear();
    std::fill(seg_of_edge.begin(), seg_of_edge.end(), -1);
    for (int v = 0; v < ns; ++v)
      if (s.on_boundary[v] && is_node[v]) trace_segment(v);
    for (int e = 0; e < ne; ++e)  // cut loops without nodes (not expected)
      if (s.edge_on_boundary(e) && seg_of_edge[e] < 0) trace_segment(s.edge_vertices[e][0]);
  };
  trace_segments();
  // Whether a cut path runs against the direction its mesh path is keyed by
  // (the lower of its first two and its last two vertices first), so that
  // both cut copies of a feature segment name one quasi-dual edge.
  auto runs_backwards = [&](const std::vector<int>& cut_path) {
    const size_t n = cut_path.size();
    return std::make_pair(s.mesh_vertex[cut_path[n - 1]], s.mesh_vertex[cut_path[n - 2]]) <
           std::make_pair(s.mesh_vertex[cut_path[0]], s.mesh_vertex[cut_path[1]]);
  };
  auto mesh_path = [&](const std::vector<int>& cut_path) {
    std::vector<int> p(cut_path.size());
    for (size_t i = 0; i < p.size(); ++i) p[i] = s.mesh_vertex[cut_path[i]];
    return p;
  };
  // The mesh path of a cut path in its keyed direction.
  auto keyed_mesh_path = [&](const std::vector<int>& cut_path) {
    std::vector<int> p = mesh_path(cut_path);
    if (runs_backwards(cut_path)) std::reverse(p.begin(), p.end());
    return p;
  };
  for (int e = 0; e < ne; ++e) {
    if (!s.edge_on_boundary(e)) continue;
    const int seg = seg_of_edge[e];
    const int f = s.edge_faces[e][0];
    const int k = s.local_edge(f, e);
    const int a = segments[seg].vertices.front(), b = segments[seg].vertices.back();
    for (int c : {3 * f + k, 3 * f + (k + 1) % 3}) {
      Cell& cell = cells[corner_cell[c]];
      if ((cell.min_vertex == a && cell.max_vertex == b) || (cell.min_vertex == b && cell.max_vertex == a))
        cell.boundary_segment = seg;
    }
  }

  // 5. Diagonals.
  ctx.progress(0.55, "diagonals");
  std::vector<double> edge_length(ne);
  for (int e = 0; e < ne; ++e) edge_length[e] = (point(s.edge_vertices[e][0]) - point(s.edge_vertices[e][1])).norm();
  auto edge_in_cell = [&](int e, int cell) {
    for (int f : s.edge_faces[e]) {
      if (f < 0) continue;
      const int k = s.local_edge(f, e);
      if (corner_cell[3 * f + k] == cell && corner_cell[3 * f + (k + 1) % 3] == cell) return true;
    }
    return false;
  };
  auto edge_ascends_to = [&](int e, int max_face) {
    for (int f : s.edge_faces[e])
      if (f >= 0 && dmax[f] == max_face) return true;
    return false;
  };
  // The cell holding every corner of a vertex, -1 on cell borders.
  std::vector<int> vertex_cell(ns, -2);
  for (int c = 0; c < ncorner; ++c) {
    int& vc = vertex_cell[corner_vertex(c)];
    vc = vc == -2 ? corner_cell[c] : (vc == corner_cell[c] ? vc : -1);
  }
  std::vector<int> diag_of_vertex(ns, -1);  // inner vertices of diagonals
  std::vector<int> diag_of_edge(ne, -1);
  std::vector<CutPath> diagonals;  // cut-vertex paths, min -> max; empty once ripped up
  std::vector<int> cell_of_diagonal;  // -1 for the split diagonals
  // No diagonal walks a cut or another diagonal's edge, nor passes through a
  // vertex on another diagonal, a node or a cut on its way to `target`.
  auto on_other_diagonal = [&](int e, int w, int target) {
    return diag_of_edge[e] >= 0 || (w != target && diag_of_vertex[w] >= 0);
  };
  auto closed_to_all = [&](int e, int w, int target) {
    return s.edge_on_boundary(e) || (w != target && (is_node[w] || s.on_boundary[w]));
  };
  auto closed = [&](int e, int w, int target) {
    return closed_to_all(e, w, target) || on_other_diagonal(e, w, target);
  };
  // Takes a found path (vertices min -> max) as the next diagonal: its edges
  // and inner vertices are closed to the others. Returns its id.
  auto add_diagonal = [&](CutPath& path, int cell) {
    const int id = static_cast<int>(diagonals.size());
    for (int e : path.edges) diag_of_edge[e] = id;
    for (size_t i = 1; i + 1 < path.vertices.size(); ++i) diag_of_vertex[path.vertices[i]] = id;
    diagonals.push_back(std::move(path));
    cell_of_diagonal.push_back(cell);
    return id;
  };
  auto rip_up = [&](int id) {
    CutPath& path = diagonals[id];
    for (int e : path.edges) diag_of_edge[e] = -1;
    for (size_t i = 1; i + 1 < path.vertices.size(); ++i) diag_of_vertex[path.vertices[i]] = -1;
    path = CutPath{};
    if (cell_of_diagonal[id] >= 0) cells[cell_of_diagonal[id]].diagonal = -1;
  };
  PathSearch search(s);
  // Pass 0 stays in the ascending manifold of the minimum (the vertices
  // whose descending paths end there), so the diagonals leave each minimum
  // in the cyclic order of its cells, and in the descending manifold of the
  // maximum (the edges of faces whose ascending paths end there): the
  // maximum vertex descends to one minimum only, and the sectors of the
  // others pinch a few edges before they reach it (their separatrices merge
  // entering the maximum triangle). Pass 1, the fallback, may leave both at
  // a high cost. With `through_others`, the path may also cross other
  // diagonals, at rip_up_penalty times the cost, to find the ones in its way.
  auto route_cell = [&](int c, bool through_others) {
    const Cell& cell = cells[c];
    const int src = cell.min_vertex, dst = cell.max_vertex;
    CutPath path;
    for (int pass = 0; pass < 2 && path.vertices.empty(); ++pass) {
      // The fallback may roam outside the cell; bound its work so a hopeless
      // cell costs O(cell) and the whole stage stays O(n log n).
      const size_t budget = pass == 0 ? std::numeric_limits<size_t>::max()
                                      : static_cast<size_t>(options.fallback_search_factor * cell.corners) + 64;
      path = search.run(src, dst, [&](int e, int v, int w) {
        if (closed_to_all(e, w, dst)) return -1.0;
        const bool crossing = on_other_diagonal(e, w, dst);
        if (crossing && !through_others) return -1.0;
        const bool in_manifold = w == dst || dmin[w] == src || edge_ascends_to(e, cell.max_face);
        if (pass == 0 && !in_manifold) return -1.0;
        double factor;
        if (edge_in_cell(e, c)) {
          const bool inner_v = v == src || vertex_cell[v] == c, inner_w = w == dst || vertex_cell[w] == c;
          factor = inner_v && inner_w ? 1.0 : options.cell_border_factor;
        } else {
          factor = in_manifold ? options.outside_cell_factor : options.outside_cell_penalty;
        }
        if (crossing) factor *= options.rip_up_penalty;
        return edge_length[e] * factor;
      }, budget);
    }
    return path;
  };
  std::vector<int> cell_order;
  for (int c = 0; c < static_cast<int>(cells.size()); ++c)
    if (cells[c].boundary_segment < 0) cell_order.push_back(c);
  std::stable_sort(cell_order.begin(), cell_order.end(), [&](int a, int b) {
    const bool pa = cells[a].touches_min && cells[a].touches_max;
    const bool pb = cells[b].touches_min && cells[b].touches_max;
    return pa > pb;
  });
  // Greedy routing with rip-up and reroute: a cell whose diagonal is walled
  // in by earlier ones takes its path through them, and the ones in its way
  // are routed again after it. Each cell is ripped up at most
  // max_rip_ups_per_cell times, so the loop ends.
  {
    std::deque<int> queue(cell_order.begin(), cell_order.end());
    std::vector<int> times_ripped(cells.size(), 0);
    size_t done = 0;
    while (!queue.empty()) {
      if ((++done & 0xff) == 0) {
        ctx.check_cancelled();
        ctx.progress(0.55 + 0.3 * std::min(1.0, static_cast<double>(done) / static_cast<double>(cell_order.size())),
                     "diagonals");
      }
      const int c = queue.front();
      queue.pop_front();
      CutPath path = route_cell(c, false);
      if (path.vertices.empty() && options.max_rip_ups_per_cell > 0) {
        CutPath through = route_cell(c, true);
        std::vector<int> blockers;
        for (int e : through.edges)
          if (diag_of_edge[e] >= 0) blockers.push_back(diag_of_edge[e]);
        for (size_t k = 1; k + 1 < through.vertices.size(); ++k)
          if (diag_of_vertex[through.vertices[k]] >= 0) blockers.push_back(diag_of_vertex[through.vertices[k]]);
        std::sort(blockers.begin(), blockers.end());
        blockers.erase(std::unique(blockers.begin(), blockers.end()), blockers.end());
        const bool allowed = !through.vertices.empty() && std::all_of(blockers.begin(), blockers.end(), [&](int d) {
          return times_ripped[cell_of_diagonal[d]] < options.max_rip_ups_per_cell;
        });
        if (allowed) {
          for (int d : blockers) {
            const int other = cell_of_diagonal[d];
            rip_up(d);
            ++times_ripped[other];
            ++out.ripped_up_diagonals;
            queue.push_front(other);
          }
          path = std::move(through);
        }
      }
      if (!path.vertices.empty()) cells[c].diagonal = add_diagonal(path, c);
    }
    for (int c : cell_order)
      if (cells[c].diagonal < 0) ++out.failed_diagonals;
  }
  if (out.failed_diagonals > 0)
    ctx.log().warn("msc: {} cells have no routable diagonal ({} diagonals routed again around walled-in cells)",
                   out.failed_diagonals, out.ripped_up_diagonals);
  else if (out.ripped_up_diagonals > 0)
    ctx.log().info("msc: {} diagonals routed again around walled-in cells", out.ripped_up_diagonals);

  // 6. Charts: the face components between diagonals and cuts.
  ctx.progress(0.85, "charts");
  auto face_components = [&] {
    std::vector<int> fparent(nf);
    std::iota(fparent.begin(), fparent.end(), 0);
    for (int e = 0; e < ne; ++e)
      if (!s.edge_on_boundary(e) && diag_of_edge[e] < 0) unite(fparent, s.edge_faces[e][0], s.edge_faces[e][1]);
    std::vector<std::vector<int>> comps;
    std::vector<int> comp_of(nf, -1);
    for (int f = 0; f < nf; ++f) {
      const int r = find_root(fparent, f);
      if (comp_of[r] < 0) comp_of[r] = static_cast<int>(comps.size()), comps.emplace_back();
      comps[comp_of[r]].push_back(f);
    }
    return comps;
  };

  // The outline of a region: a disk with one boundary loop (border
  // halfedges in order) and the positions of the nodes on it, or the reason
  // it is not one.
  struct Halfedge {
    int from, to, edge;
  };
  struct RegionShape {
    std::string reason;  // empty: a disk with one simple boundary loop
    std::vector<Halfedge> loop;
    std::vector<int> corner_pos;  // indices into loop of the halfedges leaving a node
  };
  std::vector<int> seen_vertex(ns, -1), seen_edge(ne, -1);
  std::vector<int> out_half(ns, -1);
  std::vector<uint8_t> walked_corner(3 * static_cast<size_t>(nf), 0);
  int next_tag = 0;
  // A region's border halfedges (along cuts and diagonals, in face order)
  // and its Euler characteristic.
  auto region_border = [&](const std::vector<int>& faces, int& euler) {
    const int tag = next_tag++;
    int nvc = 0, nec = 0;
    std::vector<Halfedge> border;
    for (int f : faces)
      for (int k = 0; k < 3; ++k) {
        const int v = s.face_vertices[f][k], e = s.face_edges[f][k];
        if (seen_vertex[v] != tag) seen_vertex[v] = tag, ++nvc;
        if (seen_edge[e] != tag) seen_edge[e] = tag, ++nec;
        if (s.edge_on_boundary(e) || diag_of_edge[e] >= 0)
          border.push_back({v, s.face_vertices[f][(k + 1) % 3], e});
      }
    euler = nvc - nec + static_cast<int>(faces.size());
    return border;
  };
  // The border loops of a region, walked with the region on the left:
  // at each vertex the walk turns through the region's faces to the
  // next border edge, so a diagonal with the region on both sides is
  // walked twice, once each way.
  auto border_loops = [&](const std::vector<int>& faces) {
    auto is_border = [&](int f, int k) {
      const int e = s.face_edges[f][k];
      return s.edge_on_boundary(e) || diag_of_edge[e] >= 0;
    };
    std::vector<std::vector<Halfedge>> loops;
    std::vector<int> started;
    for (int f0 : faces)
      for (int k0 = 0; k0 < 3; ++k0) {
        if (!is_border(f0, k0) || walked_corner[3 * f0 + k0]) continue;
        std::vector<Halfedge> loop;
        int f = f0, k = k0;
        while (!walked_corner[3 * f + k]) {
          walked_corner[3 * f + k] = 1;
          started.push_back(3 * f + k);
          const int w = s.face_vertices[f][(k + 1) % 3];
          loop.push_back({s.face_vertices[f][k], w, s.face_edges[f][k]});
          int g = f, j = (k + 1) % 3;
          for (int turns = 0; !is_border(g, j) && turns < 1000; ++turns) {
            g = s.other_face(s.face_edges[g][j], g);
            j = s.face_vertices[g][0] == w ? 0 : s.face_vertices[g][1] == w ? 1 : 2;
          }
          f = g, k = j;
        }
        loops.push_back(std::move(loop));
      }
    for (int c : started) walked_corner[c] = 0;
    return loops;
  };
  // With walk_faces, the loop is walked through the region's faces, so an
  // outline that touches itself at a node (a pinch) is one loop too.
  auto region_shape = [&](const std::vector<int>& faces, bool walk_faces = false) {
    RegionShape shape;
    int euler = 0;
    const std::vector<Halfedge> border = region_border(faces, euler);
    if (euler != 1) {
      shape.reason = "not a disk (Euler characteristic " + std::to_string(euler) + ")";
      return shape;
    }
    if (border.empty()) {
      shape.reason = "a closed surface without chart sides";
      return shape;
    }
    if (walk_faces) {
      std::vector<std::vector<Halfedge>> loops = border_loops(faces);
      if (loops.size() != 1) {
        shape.reason = "more than one boundary loop";
        return shape;
      }
      shape.loop = std::move(loops[0]);
      for (size_t i = 0; i < shape.loop.size(); ++i)
        if (is_node[shape.loop[i].from]) shape.corner_pos.push_back(static_cast<int>(i));
      return shape;
    }
    for (size_t i = 0; i < border.size(); ++i) {
      if (out_half[border[i].from] >= 0) {
        shape.reason = "boundary pinched at vertex " + std::to_string(s.mesh_vertex[border[i].from]);
        break;
      }
      out_half[border[i].from] = static_cast<int>(i);
    }
    if (shape.reason.empty()) {
      size_t i = 0, steps = 0;
      do {
        shape.loop.push_back(border[i]);
        const int next = out_half[border[i].to];
        i = next < 0 ? border.size() : static_cast<size_t>(next);
      } while (i < border.size() && i != 0 && ++steps <= border.size());
      if (i != 0 || shape.loop.size() != border.size()) shape.reason = "more than one boundary loop";
    }
    for (const Halfedge& h : border) out_half[h.from] = -1;
    if (!shape.reason.empty()) {
      shape.loop.clear();
      return shape;
    }
    for (size_t i = 0; i < shape.loop.size(); ++i)
      if (is_node[shape.loop[i].from]) shape.corner_pos.push_back(static_cast<int>(i));
    return shape;
  };

  // The quasi-dual edge that the loop's halfedges [p0, p1) run along whole:
  // (true, diagonal id) or (false, cut segment id); id -1 when they are not
  // exactly one whole diagonal or segment.
  auto whole_side = [&](const std::vector<Halfedge>& loop, int p0, int p1) {
    const int n = static_cast<int>(loop.size());
    const int e0 = loop[p0 % n].edge;
    const bool diag = diag_of_edge[e0] >= 0;
    const int id = diag ? diag_of_edge[e0] : seg_of_edge[e0];
    for (int p = p0; p < p1; ++p) {
      const int e = loop[p % n].edge;
      if ((diag_of_edge[e] >= 0) != diag || (diag ? diag_of_edge[e] : seg_of_edge[e]) != id)
        return std::make_pair(diag, -1);
    }
    const size_t expected = diag ? diagonals[id].edges.size() : segments[id].edges.size();
    return std::make_pair(diag, static_cast<size_t>(p1 - p0) == expected ? id : -1);
  };
  auto diagonal_length = [&](int d) {
    double l = 0;
    for (int e : diagonals[d].edges) l += edge_length[e];
    return l;
  };
  // Why a disk-shaped region (shape.reason empty) is no quad chart, or ""
  // when it is one: 4 distinct corners and 4 sides that are each one whole
  // quasi-dual edge (their sources in *sides).
  auto chart_failure = [&](const RegionShape& shape, std::array<std::pair<bool, int>, 4>& sides) -> std::string {
    const std::vector<int>& corner_pos = shape.corner_pos;
    if (corner_pos.size() != 4) return std::to_string(corner_pos.size()) + " corners instead of 4";
    std::array<int, 4> mesh_corner{};
    for (int k = 0; k < 4; ++k) mesh_corner[k] = s.mesh_vertex[shape.loop[corner_pos[k]].from];
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b)
        if (mesh_corner[a] == mesh_corner[b]) return "corner " + std::to_string(mesh_corner[a]) + " repeats";
    const int n = static_cast<int>(shape.loop.size());
    for (int k = 0; k < 4; ++k) {
      const int p0 = corner_pos[k], p1 = k + 1 < 4 ? corner_pos[k + 1] : corner_pos[0] + n;
      sides[k] = whole_side(shape.loop, p0, p1);
      if (sides[k].second < 0) return "side " + std::to_string(k) + " is not one whole quasi-dual edge";
    }
    return "";
  };

  // Whether a node (a cut vertex) is a maximum: an extremum of the wave, or
  // a node of a feature line.
  auto is_maximum_node = [&](int cut_vertex) {
    const int mv = s.mesh_vertex[cut_vertex];
    return mesh_kind[mv] > 0 || (mesh_kind[mv] == 0 && fx.node[mv] > 0);
  };

  // 6a. A diagonal with one disk-shaped region on both sides ends inside
  // it (the other diagonals of its end node could not be routed): a slit,
  // which pinches the region's outline. It is dropped; its end node is
  // then no chart's corner.
  {
    const std::vector<std::vector<int>> comps = face_components();
    for (const std::vector<int>& faces : comps) {
      int euler = 0;
      const std::vector<Halfedge> border = region_border(faces, euler);
      if (euler != 1) continue;
      std::map<int, int> sides;  // diagonal edge -> border halfedges along it
      for (const Halfedge& h : border)
        if (diag_of_edge[h.edge] >= 0) ++sides[h.edge];
      std::set<int> slits;
      for (const auto& [e, n] : sides)
        if (n == 2) slits.insert(diag_of_edge[e]);
      for (int d : slits) rip_up(d);
      out.dropped_slits += static_cast<int>(slits.size());
    }
    if (out.dropped_slits > 0) ctx.log().info("msc: {} diagonals ending inside their region dropped", out.dropped_slits);
  }

  // 6b. A region with only 2 corners (a digon) lies between two quasi-dual
  // edges joining the same minimum and maximum: both arcs of its saddle
  // reached one extremum, or a cell's diagonal runs beside a feature segment
  // between the same nodes. The two sides are parallel copies of one edge,
  // so dropping a diagonal side merges the digon into the region across it
  // and leaves that region's corners as they were (a quad stays a quad).
  // Each pass merges every digon whose neighbours it does not disturb.
  {
    auto whole_diagonal = [&](const RegionShape& shape, int p0, int p1) {
      const auto [diag, id] = whole_side(shape.loop, p0, p1);
      return diag ? id : -1;
    };
    for (bool changed = true; changed;) {
      ctx.check_cancelled();
      changed = false;
      const std::vector<std::vector<int>> comps = face_components();
      std::vector<int> comp_of_face(nf, -1);
      for (size_t ci = 0; ci < comps.size(); ++ci)
        for (int f : comps[ci]) comp_of_face[f] = static_cast<int>(ci);
      std::vector<uint8_t> touched(comps.size(), 0);
      for (size_t ci = 0; ci < comps.size(); ++ci) {
        if (touched[ci]) continue;
        const RegionShape shape = region_shape(comps[ci]);
        if (!shape.reason.empty() || shape.corner_pos.size() != 2) continue;
        const int n = static_cast<int>(shape.loop.size());
        const int p0 = shape.corner_pos[0], p1 = shape.corner_pos[1];
        const int a = whole_diagonal(shape, p0, p1), b = whole_diagonal(shape, p1, p0 + n);
        const int drop = a >= 0 && b >= 0 ? (diagonal_length(a) >= diagonal_length(b) ? a : b)
                                          : std::max(a, b);  // keep the shorter
        if (drop < 0) continue;
        std::vector<int> across;  // the regions on both sides of the dropped diagonal
        for (int e : diagonals[drop].edges)
          for (int f : s.edge_faces[e])
            if (f >= 0) across.push_back(comp_of_face[f]);
        if (std::any_of(across.begin(), across.end(), [&](int c) { return touched[c]; })) continue;
        for (int c : across) touched[c] = 1;
        rip_up(drop);
        ++out.merged_digons;
        changed = true;
      }
    }
    if (out.merged_digons > 0) ctx.log().info("msc: {} digon regions merged into their neighbours", out.merged_digons);
  }

  // 6c and 6d add diagonals through the interior of one region at a time.
  {
    std::vector<int> face_region(nf, -1);
    // Steps through the region's interior towards `target` (-1: none).
    auto interior_step = [&](int target, int region) {
      return [&, target, region](int e, int, int w) {
        if (closed(e, w, target)) return -1.0;
        if (face_region[s.edge_faces[e][0]] != region || face_region[s.edge_faces[e][1]] != region) return -1.0;
        return edge_length[e];
      };
    };
    // The cut edge between cut vertices u and w, -1 if none.
    auto edge_between_cut = [&](int u, int w) {
      for (int k = s.vertex_edge_offset[u]; k < s.vertex_edge_offset[u + 1]; ++k)
        if (s.other_vertex(s.vertex_edges[k], u) == w) return s.vertex_edges[k];
      return -1;
    };
    // Shortest path from a to b through the region's interior; empty if none.
    auto route = [&](int a, int b, int region) { return search.run(a, b, interior_step(b, region)); };
    // Up to center_split_candidates interior vertices that every target
    // reaches through the region, nearest to all of them first (the
    // farthest target, then the sum of the distances).
    auto nearest_common_vertices = [&](const std::vector<int>& targets, int region) {
      std::vector<std::pair<int, double>> reached;
      std::map<int, std::array<double, 3>> score;  // farthest, sum, targets reaching it
      for (int t : targets) {
        search.run(t, -1, interior_step(-1, region), std::numeric_limits<size_t>::max(), &reached);
        for (const auto& [v, d] : reached) {
          auto& sc = score[v];
          sc[0] = std::max(sc[0], d), sc[1] += d, sc[2] += 1;
        }
      }
      std::vector<std::pair<std::pair<double, double>, int>> ranked;
      for (const auto& [v, sc] : score)
        if (sc[2] == static_cast<double>(targets.size())) ranked.push_back({{sc[0], sc[1]}, v});
      std::sort(ranked.begin(), ranked.end());
      if (ranked.size() > static_cast<size_t>(options.center_split_candidates))
        ranked.resize(options.center_split_candidates);
      std::vector<int> vertices;
      for (const auto& r : ranked) vertices.push_back(r.second);
      return vertices;
    };
    // Paths from x to every target, vertex-disjoint but at x, through the
    // region's interior, as a maximum flow with unit vertex capacities
    // (shortest augmenting paths); empty when fewer vertices than targets
    // separate x from them.
    std::vector<int> flow_id(ns, -1);
    auto disjoint_paths = [&](int x, const std::vector<int>& targets, int region) {
      const int m = static_cast<int>(targets.size());
      std::vector<int> vertex_of;  // flow vertex i: entry 2i, exit 2i + 1; x first, then the targets
      auto add_vertex = [&](int v) {
        flow_id[v] = static_cast<int>(vertex_of.size());
        vertex_of.push_back(v);
      };
      add_vertex(x);
      for (int tv : targets) add_vertex(tv);
      for (size_t head = 0; head < vertex_of.size(); ++head) {
        if (head >= 1 && head <= static_cast<size_t>(m)) continue;  // paths end at a target
        const int v = vertex_of[head];
        for (int k = s.vertex_edge_offset[v]; k < s.vertex_edge_offset[v + 1]; ++k) {
          const int e = s.vertex_edges[k], w = s.other_vertex(e, v);
          if (flow_id[w] < 0 && interior_step(-1, region)(e, v, w) >= 0) add_vertex(w);
        }
      }
      struct Arc {
        int to, cap, rev;
      };
      const int nvx = static_cast<int>(vertex_of.size()), sink = 2 * nvx;
      std::vector<std::vector<Arc>> arcs(2 * nvx + 1);
      auto add_arc = [&](int a, int b) {
        arcs[a].push_back({b, 1, static_cast<int>(arcs[b].size())});
        arcs[b].push_back({a, 0, static_cast<int>(arcs[a].size()) - 1});
      };
      auto is_target = [&](int i) { return i >= 1 && i <= m; };
      for (int i = 0; i < nvx; ++i) {
        if (is_target(i)) {
          add_arc(2 * i, sink);
          continue;
        }
        if (i > 0) add_arc(2 * i, 2 * i + 1);
        const int v = vertex_of[i];
        for (int k = s.vertex_edge_offset[v]; k < s.vertex_edge_offset[v + 1]; ++k) {
          const int e = s.vertex_edges[k], w = s.other_vertex(e, v);
          const int j = flow_id[w];
          if (j > 0 && interior_step(is_target(j) ? w : -1, region)(e, v, w) >= 0) add_arc(2 * i + 1, 2 * j);
        }
      }
      for (int v : vertex_of) flow_id[v] = -1;
      int flow = 0;
      std::vector<std::pair<int, int>> via(arcs.size());
      for (; flow < m; ++flow) {
        std::fill(via.begin(), via.end(), std::make_pair(-1, -1));
        std::deque<int> queue{1};
        via[1] = {1, -1};
        while (!queue.empty() && via[sink].first < 0) {
          const int a = queue.front();
          queue.pop_front();
          for (int k = 0; k < static_cast<int>(arcs[a].size()); ++k)
            if (arcs[a][k].cap > 0 && via[arcs[a][k].to].first < 0) {
              via[arcs[a][k].to] = {a, k};
              queue.push_back(arcs[a][k].to);
            }
        }
        if (via[sink].first < 0) break;
        for (int b = sink; b != 1;) {
          const auto [a, k] = via[b];
          --arcs[a][k].cap;
          ++arcs[b][arcs[a][k].rev].cap;
          b = a;
        }
      }
      std::vector<CutPath> paths;
      if (flow < m) return paths;
      // Each path follows the saturated arcs from an exit to a neighbour's entry.
      for (int p = 0; p < m; ++p) {
        CutPath path;
        path.vertices.push_back(x);
        for (int a = 1; a != sink;) {
          int next = -1;
          for (Arc& arc : arcs[a])
            if (arc.to != sink && arc.to % 2 == 0 && arc.to / 2 != a / 2 && arc.cap == 0) {
              next = arc.to;
              arc.cap = -1;  // taken
              break;
            }
          const int w = vertex_of[next / 2];
          path.edges.push_back(edge_between_cut(path.vertices.back(), w));
          path.vertices.push_back(w);
          a = is_target(next / 2) ? sink : next + 1;
        }
        paths.push_back(std::move(path));
      }
      return paths;
    };
    // Joins a new node inside the region to every target by disjoint paths;
    // false (and nothing added) when no candidate node allows that. Shortest
    // paths found one after another are the straightest, but an early one
    // can wall a later target in; then the disjoint paths of a flow.
    auto fan_from_center = [&](const std::vector<int>& targets, int region) {
      const std::vector<int> candidates = nearest_common_vertices(targets, region);
      for (int x : candidates) {
        is_node[x] = 1;
        std::vector<int> added_ids;
        for (int tv : targets) {
          CutPath path = route(x, tv, region);
          if (path.vertices.empty()) break;
          added_ids.push_back(add_diagonal(path, -1));
        }
        if (added_ids.size() == targets.size()) return true;
        for (int d : added_ids) rip_up(d);
        is_node[x] = 0;
      }
      for (int x : candidates) {
        std::vector<CutPath> paths = disjoint_paths(x, targets, region);
        if (paths.empty()) continue;
        is_node[x] = 1;
        for (CutPath& path : paths) add_diagonal(path, -1);
        return true;
      }
      return false;
    };
    // A 2m-gon with no interior max-min path (one of its corners is walled
    // in on that side) still splits into m quads at a new node inside it,
    // joined to every other corner: the paths to the corners of one parity
    // leave the others alone. The new node is the interior vertex nearest
    // to all of them (minimax), or the next candidates when the paths from
    // it cannot be made disjoint.
    auto split_at_center = [&](const RegionShape& shape, int region) {
      const int n = static_cast<int>(shape.corner_pos.size());
      for (int parity = 0; parity < 2; ++parity) {
        std::vector<int> targets;
        for (int i = parity; i < n; i += 2) targets.push_back(shape.loop[shape.corner_pos[i]].from);
        if (fan_from_center(targets, region)) return true;
      }
      return false;
    };
    auto add_split_diagonal = [&](CutPath& path) {
      if (is_maximum_node(path.vertices.front()))
        std::reverse(path.vertices.begin(), path.vertices.end());  // diagonals run min -> max
      return add_diagonal(path, -1);
    };
    // 6c. An annulus (Euler characteristic 0: a tube round a hole or a
    // handle thinner than the charts, its two rims feature loops or
    // diagonals) has no 4-sided outline. Two disjoint seams from one rim to
    // the other cut it into two disks whose corners alternate as a chart's
    // do; a diagonal that already crosses it, or a node where its rims
    // touch, is one of them. The disks with more than 4 corners are split
    // below.
    {
      // An annulus's two rims as the nodes on each (cut vertices), and the
      // ends of the seam it already has: the diagonal that crosses it from
      // rim to rim, or the node where its rims touch. Empty rims when the
      // region is not an annulus or its outline is none of these.
      struct Annulus {
        int euler = 1;
        std::array<std::vector<int>, 2> rims;
        std::vector<int> seam_ends;
      };
      auto annulus = [&](const std::vector<int>& faces) {
        Annulus out_annulus;
        region_border(faces, out_annulus.euler);
        if (out_annulus.euler != 0) return out_annulus;
        const std::vector<std::vector<Halfedge>> loops = border_loops(faces);
        auto nodes_of = [&](const std::vector<Halfedge>& loop, size_t from, size_t count) {
          std::vector<int> nodes;
          for (size_t i = 0; i < count; ++i)
            if (is_node[loop[(from + i) % loop.size()].from]) nodes.push_back(loop[(from + i) % loop.size()].from);
          return nodes;
        };
        if (loops.size() == 2) {
          for (int r = 0; r < 2; ++r) out_annulus.rims[r] = nodes_of(loops[r], 0, loops[r].size());
        } else if (loops.size() == 1) {
          // One loop: rim, crossing diagonal, other rim, the diagonal back.
          const std::vector<Halfedge>& loop = loops[0];
          const size_t n = loop.size();
          std::map<int, int> walks;
          for (const Halfedge& h : loop) ++walks[h.edge];
          auto doubled = [&](size_t i) { return walks[loop[i % n].edge] == 2; };
          size_t p = 0;
          while (p < n && !(doubled(p) && !doubled(p + n - 1))) ++p;  // a run's first halfedge
          if (p == n) {
            // No crossing: the region touches itself at a node, where its
            // rims meet.
            std::map<int, size_t> first_at;
            for (size_t i = 0; i < n; ++i) {
              const auto [it, fresh] = first_at.emplace(loop[i].from, i);
              if (fresh || !is_node[loop[i].from]) continue;
              out_annulus.rims[0] = nodes_of(loop, it->second, i - it->second);
              out_annulus.rims[1] = nodes_of(loop, i, n - (i - it->second));
              out_annulus.seam_ends = {loop[i].from};
              break;
            }
            return out_annulus;
          }
          size_t q = p;
          while (doubled(q)) ++q;  // the crossing, p..q
          size_t r = q;
          while (r < q + n && !doubled(r)) ++r;  // the far rim, q..r
          size_t t = r;
          while (t < r + n && doubled(t)) ++t;  // the crossing back, r..t
          if (t > p + n || t - r != q - p || loop[p % n].from != loop[(t - 1) % n].to || (t - p) % n == 0 ||
              loop[(q - 1) % n].to != loop[r % n].from)
            return out_annulus;
          out_annulus.rims[0] = nodes_of(loop, q, r - q);
          out_annulus.rims[1] = nodes_of(loop, t, p + n - t);
          out_annulus.seam_ends = {loop[p % n].from, loop[(q - 1) % n].to};
        }
        return out_annulus;
      };
      // A seam from a node of one rim to a node of the other, skipping the
      // nodes in `skip`: the shortest interior max-min path, or, when the
      // rims offer no max-min pair, two paths from a pair of the same kind
      // to a new node of the other kind inside (as the centre splits
      // below). Returns the diagonals added and the new node (-1: none).
      struct Seam {
        std::vector<int> diagonals;
        int node = -1;
        std::vector<int> ends;  // on the rims
      };
      auto add_seam = [&](const std::array<std::vector<int>, 2>& rims, const std::vector<int>& skip,
                          int region) {
        Seam seam;
        auto usable = [&](int v) { return std::count(skip.begin(), skip.end(), v) == 0; };
        CutPath best;
        for (int a : rims[0])
          for (int b : rims[1])
            if (usable(a) && usable(b) && is_maximum_node(a) != is_maximum_node(b) &&
                s.mesh_vertex[a] != s.mesh_vertex[b]) {
              CutPath candidate = route(a, b, region);
              if (candidate.cost < best.cost) best = std::move(candidate);
            }
        if (!best.vertices.empty()) {
          seam.ends = {best.vertices.front(), best.vertices.back()};
          seam.diagonals.push_back(add_split_diagonal(best));
          return seam;
        }
        // Through a new node x, of the kind opposite to the ends': the
        // interior vertex nearest to both.
        for (int a : rims[0])
          for (int b : rims[1]) {
            if (!usable(a) || !usable(b) || is_maximum_node(a) != is_maximum_node(b) ||
                s.mesh_vertex[a] == s.mesh_vertex[b])
              continue;
            const int8_t kind = is_maximum_node(a) ? -1 : 1;
            for (int x : nearest_common_vertices({a, b}, region)) {
              const int mx = s.mesh_vertex[x];
              is_node[x] = 1, mesh_kind[mx] = kind;
              CutPath to_a = route(x, a, region);
              if (!to_a.vertices.empty()) {
                const int id_a = add_split_diagonal(to_a);
                CutPath to_b = route(x, b, region);
                if (!to_b.vertices.empty()) {
                  seam.diagonals = {id_a, add_split_diagonal(to_b)};
                  seam.node = x;
                  seam.ends = {a, b};
                  return seam;
                }
                rip_up(id_a);
              }
              is_node[x] = 0, mesh_kind[mx] = 0;
            }
          }
        return seam;
      };
      auto remove_seam = [&](const Seam& seam) {
        for (int id : seam.diagonals) rip_up(id);
        if (seam.node >= 0) is_node[seam.node] = 0, mesh_kind[s.mesh_vertex[seam.node]] = 0;
      };
      const std::vector<std::vector<int>> comps =
          options.cut_annuli ? face_components() : std::vector<std::vector<int>>{};
      for (size_t ci = 0; ci < comps.size(); ++ci) {
        ctx.check_cancelled();
        const Annulus ring = annulus(comps[ci]);
        if (ring.rims[0].empty() || ring.rims[1].empty()) {
          if (ring.euler == 0)
            ctx.log().debug("msc: an annulus of {} faces has rims of {} and {} nodes", comps[ci].size(),
                            ring.rims[0].size(), ring.rims[1].size());
          continue;
        }
        const int region = static_cast<int>(ci);
        for (int f : comps[ci]) face_region[f] = region;
        Seam first;
        std::vector<int> skip = ring.seam_ends;
        if (skip.empty()) {
          first = add_seam(ring.rims, {}, region);
          skip = first.ends;
        }
        if (!skip.empty()) {
          const Seam second = add_seam(ring.rims, skip, region);
          if (second.diagonals.empty()) {
            ctx.log().debug("msc: an annulus of {} faces (rims of {} and {} nodes) has {} seam from rim to rim",
                            comps[ci].size(), ring.rims[0].size(), ring.rims[1].size(),
                            first.diagonals.empty() ? "no" : "only one");
            remove_seam(first);
          } else {
            out.split_diagonals += static_cast<int>(first.diagonals.size() + second.diagonals.size());
            ++out.annuli_cut;
          }
        }
        for (int f : comps[ci]) face_region[f] = -1;
      }
      if (out.annuli_cut > 0) ctx.log().info("msc: {} annuli cut into disks", out.annuli_cut);
    }
    // 6d. A multi-saddle of multiplicity m - 1 (ALGORITHM.md §6.5), and two
    // charts whose shared diagonal could not be routed, leave a disk with 2m
    // alternating max/min corners. Split it by interior max-min diagonals,
    // one quad at a time, the shortest first, or, when there is none, into m
    // quads at a new node inside.
    auto split_even_regions = [&] {
      for (int pass = 0; pass < options.max_split_passes; ++pass) {
        ctx.check_cancelled();
        const std::vector<std::vector<int>> comps = face_components();
        int added = 0;
        for (size_t ci = 0; ci < comps.size(); ++ci) {
          const RegionShape shape = region_shape(comps[ci]);
          const int n = static_cast<int>(shape.corner_pos.size());
          if (!shape.reason.empty() || n < 6 || n % 2 != 0) continue;
          for (int f : comps[ci]) face_region[f] = static_cast<int>(ci);
          CutPath best;
          for (int i = 0; i < (n == 6 ? 3 : n); ++i) {
            const int a = shape.loop[shape.corner_pos[i]].from;
            const int b = shape.loop[shape.corner_pos[(i + 3) % n]].from;
            if (s.mesh_vertex[a] == s.mesh_vertex[b]) continue;
            auto candidate = route(a, b, static_cast<int>(ci));
            if (candidate.cost < best.cost) best = std::move(candidate);
          }
          if (best.vertices.empty() && n <= 2 * options.max_center_split_valence &&
              split_at_center(shape, static_cast<int>(ci))) {
            ++out.center_splits;
            ++added;
            for (int f : comps[ci]) face_region[f] = -1;
            continue;
          }
          if (best.vertices.empty())
            ctx.log().debug("msc: a region of {} faces with {} corners has no interior max-min path",
                            comps[ci].size(), n);
          for (int f : comps[ci]) face_region[f] = -1;
          if (best.vertices.empty()) continue;
          add_split_diagonal(best);
          ++added;
        }
        out.split_diagonals += added;
        if (added == 0) break;
      }
    };
    split_even_regions();
    if (out.center_splits > 0) ctx.log().info("msc: {} regions split into quads at a new node", out.center_splits);

    // 6e. Last resort (ALGORITHM.md §6, failure modes), when asked: new
    // nodes at the middle of chosen sides, so that every region that is a
    // disk has an even number of nodes and can be cut into quads. The sides
    // of every disk that is no chart are split (k sides give 2k nodes); each
    // split side adds a node to the region across it too, and the sides
    // split besides are, from each region left odd, those on a shortest walk
    // through neighbouring regions to another odd one (or to an open
    // boundary, or to a region that is no disk). A quad chart on such a
    // walk gets two middles and is cut in two by one path between them; a
    // region with 2m >= 8 nodes is fanned from a new node to every other
    // one (the side middles), into m quads (a pentagon into 5 around a
    // valence-5 node); the rest are split one quad at a time as in 6d.
    if (options.subdivide_layout) {
      std::vector<uint8_t> is_midpoint(ns, 0);
      // Edges at cut vertex v strictly between edges a and b, turning from a
      // through its face f; -1 if the turn meets a cut first.
      auto edges_between = [&](int v, int a, int b, int f) {
        int count = 0;
        for (int e = a, guard = 0; guard < 1000; ++guard) {
          int next = -1;
          for (int fe : s.face_edges[f])
            if (fe != e && (s.edge_vertices[fe][0] == v || s.edge_vertices[fe][1] == v)) next = fe;
          if (next == b) return count;
          if (next < 0 || s.edge_on_boundary(next)) return -1;
          ++count;
          f = s.other_face(next, f);
          e = next;
        }
        return -1;
      };
      // Whether path vertex i has an edge into the region on each side of
      // the path (a fan path can reach it from both); on a cut, the side it
      // has. A vertex where the path turns by one face on a side has none.
      auto open_at = [&](const std::vector<int>& path, int i) {
        const int v = path[i];
        const int a = edge_between_cut(path[i - 1], v), b = edge_between_cut(v, path[i + 1]);
        if (a < 0 || b < 0) return false;
        for (int f : s.edge_faces[a])
          if (f >= 0 && edges_between(v, a, b, f) < 1) return false;
        return true;
      };
      // The open path vertex nearest to half its length, counted in the
      // keyed direction (runs_backwards), so both sides of a feature pick
      // the same one; -1 when there is none (a path of one edge).
      auto middle_index = [&](const std::vector<int>& path, const auto& open) {
        const int n = static_cast<int>(path.size());
        if (n < 3) return -1;
        const bool flip = runs_backwards(path);
        auto at = [&](int i) { return flip ? n - 1 - i : i; };
        std::vector<double> arc(n, 0.0);
        for (int i = 1; i < n; ++i) arc[i] = arc[i - 1] + (point(path[at(i)]) - point(path[at(i - 1)])).norm();
        int best = -1;
        for (int i = 1; i < n - 1; ++i)
          if (open(at(i)) && (best < 0 || std::abs(2 * arc[i] - arc[n - 1]) < std::abs(2 * arc[best] - arc[n - 1])))
            best = i;
        return best < 0 ? -1 : at(best);
      };
      const std::vector<std::vector<int>> comps = face_components();
      std::vector<int> comp_of_face(nf, -1);
      for (size_t ci = 0; ci < comps.size(); ++ci)
        for (int f : comps[ci]) comp_of_face[f] = static_cast<int>(ci);
      // The layout's sides: a diagonal, or the cut segments (one per side
      // of a feature, one on an open boundary) along one mesh path; the
      // regions beside it (-1: outside an open boundary).
      struct LayoutSide {
        int diagonal = -1;
        std::vector<int> segments;
        std::array<int, 2> region{-1, -1};
        int middle = -1;  // index into the path; -1: no middle
        bool split = false;
      };
      std::vector<LayoutSide> sides;
      for (size_t d = 0; d < diagonals.size(); ++d) {
        if (diagonals[d].vertices.empty()) continue;
        LayoutSide side;
        side.diagonal = static_cast<int>(d);
        const int e = diagonals[d].edges[0];
        side.region = {comp_of_face[s.edge_faces[e][0]], comp_of_face[s.edge_faces[e][1]]};
        side.middle = middle_index(diagonals[d].vertices, [&](int i) { return open_at(diagonals[d].vertices, i); });
        sides.push_back(std::move(side));
      }
      {
        std::map<std::pair<int, int>, size_t> side_of_key;
        for (size_t sg = 0; sg < segments.size(); ++sg) {
          const std::vector<int> p = keyed_mesh_path(segments[sg].vertices);
          auto [it, fresh] = side_of_key.emplace(std::make_pair(p[0], p[1]), sides.size());
          if (fresh) sides.emplace_back();
          LayoutSide& side = sides[it->second];
          side.region[side.segments.size() < 2 ? side.segments.size() : 1] =
              comp_of_face[s.edge_faces[segments[sg].edges[0]][0]];
          side.segments.push_back(static_cast<int>(sg));
        }
      }
      for (LayoutSide& side : sides) {
        if (side.segments.empty()) continue;
        const std::vector<int>& path = segments[side.segments[0]].vertices;
        side.middle = middle_index(path, [&](int i) {
          for (int sg : side.segments) {
            const std::vector<int>& copy = segments[sg].vertices;
            const int j = s.mesh_vertex[copy[i]] == s.mesh_vertex[path[i]] ? i : static_cast<int>(copy.size()) - 1 - i;
            if (s.mesh_vertex[copy[j]] != s.mesh_vertex[path[i]] || !open_at(copy, j)) return false;
          }
          return true;
        });
      }
      const int nr = static_cast<int>(comps.size());
      std::vector<int> corners(nr, 0);  // of a disk; -1 for a region that is none
      std::vector<uint8_t> invalid(nr, 0);  // a disk that is no chart: its sides are all split
      for (int r = 0; r < nr; ++r) {
        const RegionShape shape = region_shape(comps[r], true);
        corners[r] = shape.reason.empty() ? static_cast<int>(shape.corner_pos.size()) : -1;
        if (corners[r] < 0) continue;
        std::set<int> distinct;
        for (int p : shape.corner_pos) distinct.insert(s.mesh_vertex[shape.loop[p].from]);
        invalid[r] = corners[r] != 4 || distinct.size() != 4;
      }
      // Sides the search may not toggle: without a middle, or forced.
      std::vector<uint8_t> fixed(sides.size(), 0);
      for (size_t i = 0; i < sides.size(); ++i) {
        LayoutSide& side = sides[i];
        fixed[i] = side.middle < 0;
        for (int r : side.region)
          if (r >= 0 && invalid[r] && side.middle >= 0) side.split = true, fixed[i] = 1;
      }
      std::vector<uint8_t> odd(nr, 0);
      std::vector<std::vector<int>> sides_of_region(nr);
      for (int r = 0; r < nr; ++r) odd[r] = corners[r] > 0 && corners[r] % 2 == 1;
      for (size_t i = 0; i < sides.size(); ++i)
        for (int r : sides[i].region) {
          if (r < 0) continue;
          if (sides[i].split) odd[r] ^= 1;
          if (!fixed[i]) sides_of_region[r].push_back(static_cast<int>(i));
        }
      for (int r = 0; r < nr; ++r) odd[r] &= corners[r] > 0;
      int walked = 0, unpaired = 0;
      std::vector<int> via(nr, -2);  // per region: the side the search reached it by
      for (int r0 = 0; r0 < nr; ++r0) {
        if (!odd[r0]) continue;
        std::fill(via.begin(), via.end(), -2);
        via[r0] = -1;
        std::deque<int> queue{r0};
        int end = -1;                          // the region the walk ends in, or
        int exit_side = -1, exit_region = -1;  // the side it leaves to the outside by
        while (!queue.empty() && end < 0 && exit_side < 0) {
          const int r = queue.front();
          queue.pop_front();
          for (int i : sides_of_region[r]) {
            const LayoutSide& side = sides[i];
            const int other = side.region[0] == r ? side.region[1] : side.region[0];
            if (other < 0) {
              exit_side = i, exit_region = r;
              break;
            }
            if (via[other] != -2) continue;
            via[other] = i;
            if (odd[other] || corners[other] < 0) {
              end = other;
              break;
            }
            queue.push_back(other);
          }
        }
        if (end < 0 && exit_side < 0) {
          ++unpaired;
          continue;
        }
        auto toggle = [&](int i) {
          sides[i].split = !sides[i].split;
          ++walked;
        };
        if (exit_side >= 0) toggle(exit_side);
        for (int r = end >= 0 ? end : exit_region; via[r] >= 0;) {
          const LayoutSide& side = sides[via[r]];
          toggle(via[r]);
          r = side.region[0] == r ? side.region[1] : side.region[0];
        }
        odd[r0] = 0;
        if (end >= 0) odd[end] = 0;
      }
      // Split the others at their middle.
      int split_sides = 0, short_sides = 0;
      std::vector<uint8_t> middle_of_cut(nv, 0);
      std::vector<std::pair<int, int>> split_diagonals;  // (diagonal, middle)
      for (const LayoutSide& side : sides) {
        if (side.middle < 0) ++short_sides;
        if (!side.split) continue;
        ++split_sides;
        if (side.diagonal >= 0) split_diagonals.push_back({side.diagonal, side.middle});
        else middle_of_cut[s.mesh_vertex[segments[side.segments[0]].vertices[side.middle]]] = 1;
      }
      for (int v = 0; v < ns; ++v)
        if (s.on_boundary[v] && middle_of_cut[s.mesh_vertex[v]]) is_node[v] = 1, is_midpoint[v] = 1;
      trace_segments();
      for (const auto& [d, k] : split_diagonals) {
        const CutPath whole = diagonals[d];
        rip_up(d);
        // The halves' edges from their vertices: a path's edges need not run
        // in the order of its vertices (split diagonals are reversed to run
        // min -> max).
        auto half = [&](size_t from, size_t to) {
          CutPath h;
          h.vertices.assign(whole.vertices.begin() + from, whole.vertices.begin() + to + 1);
          for (size_t i = 1; i < h.vertices.size(); ++i)
            h.edges.push_back(edge_between_cut(h.vertices[i - 1], h.vertices[i]));
          return h;
        };
        CutPath first = half(0, static_cast<size_t>(k)), second = half(static_cast<size_t>(k), whole.vertices.size() - 1);
        add_diagonal(first, -1);
        add_diagonal(second, -1);
        is_node[whole.vertices[k]] = 1, is_midpoint[whole.vertices[k]] = 1;
      }
      // Fan every region with 2m >= 8 nodes into m quads; the rest (6
      // nodes, or no fan) are split one quad at a time as in 6d.
      int fanned = 0;
      for (size_t ci = 0; ci < comps.size(); ++ci) {
        ctx.check_cancelled();
        const RegionShape shape = region_shape(comps[ci], true);
        const int n = static_cast<int>(shape.corner_pos.size());
        if (!shape.reason.empty() || n < 8 || n % 2 != 0) continue;
        const int region = static_cast<int>(ci);
        auto node_at = [&](int i) { return shape.loop[shape.corner_pos[i % n]].from; };
        for (int f : comps[ci]) face_region[f] = region;
        int middles_at_even = 0;
        for (int i = 0; i < n; i += 2) middles_at_even += is_midpoint[node_at(i)];
        bool done = false;
        for (int attempt = 0; attempt < 2 && !done; ++attempt) {
          const int parity = (2 * middles_at_even >= n / 2) == (attempt == 0) ? 0 : 1;
          std::vector<int> targets;
          for (int i = parity; i < n; i += 2) targets.push_back(node_at(i));
          done = fan_from_center(targets, region);
        }
        fanned += done;
        for (int f : comps[ci]) face_region[f] = -1;
      }
      const int split_before = out.split_diagonals + out.center_splits;
      split_even_regions();
      const int split = out.split_diagonals + out.center_splits - split_before;
      out.split_sides = split_sides;
      out.fanned_regions = fanned;
      ctx.log().info("msc: layout subdivided: {} of {} sides split at their middle ({} toggled for parity, {} "
                     "without a middle, {} odd regions unpaired), {} regions fanned from a new node, {} more "
                     "diagonals",
                     split_sides, sides.size(), walked, short_sides, unpaired, fanned, split);
    }
  }

  // 6f. Flat nodes (MscOptions::dissolve_flat_nodes): a line node that no
  // diagonal leaves goes with a neighbour along the line, an inner node with
  // its two diagonals. Each change is checked on the regions it merges and
  // undone if one is no chart.
  if (options.dissolve_flat_nodes) {
    std::vector<std::vector<int>> copies(nv);  // cut vertices per mesh vertex
    for (int v = 0; v < ns; ++v) copies[s.mesh_vertex[v]].push_back(v);
    std::vector<std::vector<int>> diagonals_at(ns);
    for (size_t d = 0; d < diagonals.size(); ++d)
      if (!diagonals[d].vertices.empty())
        for (int v : {diagonals[d].vertices.front(), diagonals[d].vertices.back()})
          diagonals_at[v].push_back(static_cast<int>(d));
    // A node in the middle of a line: every copy a node on the cut, one
    // copy per side.
    auto line_node = [&](int mv) {
      if (fx.junction[mv]) return false;
      for (int c : copies[mv])
        if (!s.on_boundary[c] || !is_node[c]) return false;
      return !copies[mv].empty();
    };
    auto live_diagonals = [&](int c) {
      return std::count_if(diagonals_at[c].begin(), diagonals_at[c].end(),
                           [&](int d) { return !diagonals[d].vertices.empty(); });
    };
    // A line node flat on some side, or an inner node between two diagonals.
    auto flat = [&](int mv) {
      if (line_node(mv))
        return std::any_of(copies[mv].begin(), copies[mv].end(), [&](int c) { return live_diagonals(c) == 0; });
      const int c = copies[mv][0];
      return copies[mv].size() == 1 && !s.on_boundary[c] && is_node[c] && live_diagonals(c) == 2;
    };
    std::vector<int> candidates;
    for (int mv = 0; mv < nv; ++mv)
      if (!copies[mv].empty() && flat(mv)) candidates.push_back(mv);
    // The faces of the region holding `seed` (between cuts and diagonals),
    // each tagged with a number new per call: the few charts a change
    // merges, not the whole surface.
    std::vector<int> region_tag(nf, -1);
    int next_region = 0;
    auto region_of = [&](int seed) {
      const int tag = next_region++;
      std::vector<int> faces{seed};
      region_tag[seed] = tag;
      for (size_t i = 0; i < faces.size(); ++i)
        for (int k = 0; k < 3; ++k) {
          const int e = s.face_edges[faces[i]][k];
          if (s.edge_on_boundary(e) || diag_of_edge[e] >= 0) continue;
          const int g = s.other_face(e, faces[i]);
          if (region_tag[g] != tag) region_tag[g] = tag, faces.push_back(g);
        }
      return faces;
    };
    std::vector<uint8_t> touched(nv, 0);
    int line_pairs = 0, inner_nodes = 0;
    for (int mv : candidates) {
      if (touched[mv] || !flat(mv)) continue;
      ctx.check_cancelled();
      std::vector<int> removed{mv};  // mesh vertices that stop being nodes
      std::vector<int> kept;         // their neighbours along the line
      if (line_node(mv)) {
        // The neighbour along the line nearest to it, the other kind of
        // extremum, such that on every side one diagonal leaves the two:
        // dropped, it merges the two charts at them on that side into one.
        std::map<int, std::pair<int, double>> sides_to;  // neighbour -> (sides that pass, length)
        for (const BoundarySegment& seg : segments) {
          const int a = seg.vertices.front(), b = seg.vertices.back();
          const bool from_a = s.mesh_vertex[a] == mv;
          if (!from_a && s.mesh_vertex[b] != mv) continue;
          const int other = s.mesh_vertex[from_a ? b : a];
          kept.push_back(other);
          auto& [passing, length] = sides_to[other];
          passing += live_diagonals(a) + live_diagonals(b) == 1;
          length = 0;
          for (int e : seg.edges) length += edge_length[e];
        }
        int partner = -1;
        double best = std::numeric_limits<double>::infinity();
        for (const auto& [other, passed] : sides_to)
          if (other != mv && !touched[other] && line_node(other) && copies[other].size() == copies[mv].size() &&
              passed.first == static_cast<int>(copies[mv].size()) &&
              is_maximum_node(copies[other][0]) != is_maximum_node(copies[mv][0]) && passed.second < best)
            best = passed.second, partner = other;
        if (partner < 0) {
          ctx.log().debug("msc: flat node at vertex {} kept: no partner along its line", mv);
          continue;
        }
        removed.push_back(partner);
      }
      // Apply, then check every region the dropped diagonals bordered.
      std::vector<std::pair<CutPath, int>> dropped;  // (path, cell)
      for (int r : removed)
        for (int c : copies[r]) {
          is_node[c] = 0;
          for (int d : diagonals_at[c]) {
            if (diagonals[d].vertices.empty()) continue;
            dropped.push_back({diagonals[d], cell_of_diagonal[d]});
            rip_up(d);
          }
        }
      trace_segments();
      std::string why_kept = dropped.empty() ? "no diagonal to drop" : "";
      const int first_tag = next_region;
      for (const auto& [path, cell] : dropped)
        for (int f : s.edge_faces[path.edges[0]]) {
          if (f < 0 || region_tag[f] >= first_tag || !why_kept.empty()) continue;
          const RegionShape shape = region_shape(region_of(f));
          std::array<std::pair<bool, int>, 4> sides{};
          why_kept = shape.reason.empty() ? chart_failure(shape, sides) : shape.reason;
        }
      const bool valid = why_kept.empty();
      if (!valid)
        ctx.log().debug("msc: flat node at vertex {} kept: dissolved, {}", mv, why_kept);
      if (valid) {
        ++(removed.size() == 2 ? line_pairs : inner_nodes);
        for (int r : removed) touched[r] = 1;
        for (int k : kept) touched[k] = 1;
        continue;
      }
      for (int r : removed)
        for (int c : copies[r]) is_node[c] = 1;
      for (auto& [path, cell] : dropped) {
        const int front = path.vertices.front(), back = path.vertices.back();
        const int id = add_diagonal(path, cell);
        if (cell >= 0) cells[cell].diagonal = id;
        for (int v : {front, back}) {
          auto& at = diagonals_at[v];
          at.erase(std::remove_if(at.begin(), at.end(), [&](int d) { return diagonals[d].vertices.empty(); }),
                   at.end());
          at.push_back(id);
        }
      }
      trace_segments();
    }
    out.dissolved_line_nodes = 2 * line_pairs;
    out.dissolved_inner_nodes = inner_nodes;
    if (line_pairs + inner_nodes > 0)
      ctx.log().info("msc: {} flat nodes dissolved ({} pairs along lines, {} inside between two diagonals), of {} "
                     "found",
                     line_pairs + inner_nodes, line_pairs, inner_nodes, candidates.size());
  }

  const std::vector<std::vector<int>> components = face_components();
  std::vector<int> node_of_mesh_vertex(nv, -1);
  auto node_id = [&](int cut_vertex) {
    const int mv = s.mesh_vertex[cut_vertex];
    if (node_of_mesh_vertex[mv] < 0) {
      node_of_mesh_vertex[mv] = static_cast<int>(out.nodes.size());
      QuasiDualNode n;
      n.vertex = mv;
      n.is_maximum = is_maximum_node(cut_vertex);
      out.nodes.push_back(n);
    }
    return node_of_mesh_vertex[mv];
  };
  std::vector<int> edge_of_diagonal(diagonals.size(), -1);
  std::map<std::pair<int, int>, int> edge_of_segment_key;
  auto qd_edge_of_diagonal = [&](int d) {
    if (edge_of_diagonal[d] < 0) {
      QuasiDualEdge qe;
      qe.from = node_id(diagonals[d].vertices.front());
      qe.to = node_id(diagonals[d].vertices.back());
      qe.vertices = mesh_path(diagonals[d].vertices);
      edge_of_diagonal[d] = static_cast<int>(out.edges.size());
      out.edges.push_back(std::move(qe));
    }
    return edge_of_diagonal[d];
  };
  auto qd_edge_of_segment = [&](int sg) {
    std::vector<int> p = keyed_mesh_path(segments[sg].vertices);
    const auto key = std::make_pair(p[0], p[1]);
    auto it = edge_of_segment_key.find(key);
    if (it != edge_of_segment_key.end()) return it->second;
    QuasiDualEdge qe;
    const int a = segments[sg].vertices.front(), b = segments[sg].vertices.back();
    const bool same_dir = s.mesh_vertex[a] == p.front();
    qe.from = node_id(same_dir ? a : b);
    qe.to = node_id(same_dir ? b : a);
    qe.vertices = std::move(p);
    qe.on_feature = true;
    const int id = static_cast<int>(out.edges.size());
    out.edges.push_back(std::move(qe));
    edge_of_segment_key.emplace(key, id);
    return id;
  };

  for (size_t ci = 0; ci < components.size(); ++ci) {
    if ((ci & 0xff) == 0) ctx.check_cancelled();
    const std::vector<int>& faces = components[ci];
    const RegionShape shape = region_shape(faces);
    std::string reason = shape.reason;
    const std::vector<Halfedge>& border = shape.loop;
    const std::vector<int>& corner_pos = shape.corner_pos;
    std::array<std::pair<bool, int>, 4> side_source{};  // (diagonal?, diagonal or segment id)
    if (reason.empty()) reason = chart_failure(shape, side_source);
    Chart chart;
    std::array<int, 4> corner_cut{};
    for (int k = 0; k < 4 && reason.empty(); ++k) corner_cut[k] = border[corner_pos[k]].from;
    if (reason.empty()) {
      for (int k = 0; k < 4; ++k) chart.corners[k] = node_id(corner_cut[k]);
      for (int k = 0; k < 4; ++k) {
        const auto [diag, id] = side_source[k];
        chart.sides[k] = diag ? qd_edge_of_diagonal(id) : qd_edge_of_segment(id);
        chart.reversed[k] = out.edges[chart.sides[k]].from != chart.corners[k];
      }
      chart.faces = faces;
      const int id = static_cast<int>(out.charts.size());
      for (int f : faces) out.face_chart[f] = id;
      out.charts.push_back(std::move(chart));
    } else {
      out.invalid_regions.push_back(faces);
      out.invalid_reasons.push_back(reason);
    }
  }
  if (!out.invalid_regions.empty()) {
    // The reasons by kind (without their vertex ids), most frequent first.
    std::map<std::string, int> kinds;
    for (const std::string& r : out.invalid_reasons) {
      ++kinds[invalid_reason_kind(r)];
    }
    std::vector<std::pair<int, std::string>> sorted;
    for (const auto& [k, n] : kinds) sorted.push_back({-n, k});
    std::sort(sorted.begin(), sorted.end());
    std::string summary;
    for (const auto& [n, k] : sorted) summary += (summary.empty() ? "" : "; ") + std::to_string(-n) + " x " + k;
    ctx.log().warn("msc: {} of {} charts are invalid ({})", out.invalid_regions.size(), components.size(), summary);
  }
  ctx.progress(1.0, std::to_string(out.charts.size()) + " charts");
  return out;
}

}  // namespace wq
