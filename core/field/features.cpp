#include "core/field/features.h"

#include <algorithm>
#include <complex>
#include <limits>

#include <Eigen/Geometry>

#include "core/field/geometry.h"

namespace wq {

size_t FeatureSet::feature_edge_count() const {
  size_t n = 0;
  for (auto f : edge_is_feature) n += f != 0;
  return n;
}
size_t FeatureSet::corner_count() const {
  size_t n = 0;
  for (auto c : vertex_is_corner) n += c != 0;
  return n;
}

namespace {

double dihedral_angle(const TriMesh& m, TriMesh::EdgeHandle e) {
  auto h0 = m.halfedge_handle(e, 0), h1 = m.halfedge_handle(e, 1);
  Eigen::Vector3d n0 = face_normal(m, m.face_handle(h0)), n1 = face_normal(m, m.face_handle(h1));
  return std::atan2(n0.cross(n1).norm(), n0.dot(n1));
}

// Outgoing feature halfedges per vertex.
std::vector<std::vector<TriMesh::HalfedgeHandle>> feature_star(const TriMesh& m,
                                                               const FeatureSet& fs) {
  std::vector<std::vector<TriMesh::HalfedgeHandle>> star(m.n_vertices());
  for (auto e : m.edges())
    if (fs.edge_is_feature[e.idx()]) {
      auto h = m.halfedge_handle(e, 0);
      star[m.from_vertex_handle(h).idx()].push_back(h);
      star[m.to_vertex_handle(h).idx()].push_back(m.opposite_halfedge_handle(h));
    }
  return star;
}

}  // namespace

void finish_features(const TriMesh& m, const TangentSpaces& ts,
                     const std::vector<uint8_t>& forced_corner, const FieldOptions& opt,
                     FeatureSet& fs) {
  const int nv = static_cast<int>(m.n_vertices());
  auto star = feature_star(m, fs);
  fs.vertex_is_feature.assign(nv, 0);
  fs.vertex_is_corner.assign(nv, 0);
  fs.vertex_tangent_angle.assign(nv, std::numeric_limits<double>::quiet_NaN());
  fs.polylines.clear();
  const double tau_c = opt.corner_angle_deg * kPi / 180.0;
  const double window = opt.corner_turn_window_fraction * std::min(opt.target_mu, opt.target_eta);
  // Walks the line from v out along h to `window` (or to the line's end, a
  // vertex whose feature valence is not 2), calling visit on each vertex
  // passed; returns the vector from v to where it stops.
  auto walk_line = [&](int v, TriMesh::HalfedgeHandle h, const auto& visit) {
    const Eigen::Vector3d from = to_eigen(m.point(TriMesh::VertexHandle(v)));
    double walked = 0;
    for (size_t steps = 0; steps < m.n_edges(); ++steps) {
      const Eigen::Vector3d a = to_eigen(m.point(m.from_vertex_handle(h)));
      const Eigen::Vector3d b = to_eigen(m.point(m.to_vertex_handle(h)));
      const double len = (b - a).norm();
      if (walked + len >= window && len > 0) return Eigen::Vector3d(a + (b - a) * ((window - walked) / len) - from);
      walked += len;
      const int w = m.to_vertex_handle(h).idx();
      if (star[w].size() != 2 || w == v) break;
      visit(w);
      h = star[w][0] == m.opposite_halfedge_handle(h) ? star[w][1] : star[w][0];
    }
    return Eigen::Vector3d(to_eigen(m.point(m.to_vertex_handle(h))) - from);
  };
  // Turning angle: 0 for a straight continuation (a = -b).
  auto turn = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::atan2(a.normalized().cross(-b.normalized()).norm(), -a.normalized().dot(b.normalized()));
  };
  // Per vertex of feature valence 2 whose edges (or whose boundary angle)
  // turn by more than tau_c: the turn over the window, else -1.
  std::vector<double> window_turn(nv, -1);
  for (int v = 0; v < nv; ++v) {
    const auto& s = star[v];
    if (s.size() != 2) continue;
    bool turns = turn(halfedge_vector(m, s[0]), halfedge_vector(m, s[1])) > tau_c;
    auto vh = TriMesh::VertexHandle(v);
    if (m.is_boundary(vh)) turns = turns || std::abs(kPi / ts.angle_scale[v] - kPi) > tau_c;
    if (turns) window_turn[v] = window > 0 ? turn(walk_line(v, s[0], [](int) {}), walk_line(v, s[1], [](int) {})) : kPi;
  }
  for (int v = 0; v < nv; ++v) {
    const auto& s = star[v];
    const bool forced = !forced_corner.empty() && forced_corner[v];
    if (s.empty() && !forced) continue;
    fs.vertex_is_feature[v] = 1;
    bool corner = forced || s.size() >= 3 || (s.size() == 1 && opt.dangling_ends_are_corners);
    if (!corner && window_turn[v] > tau_c) {
      // A corner where the line turns most within the window round it.
      corner = true;
      auto weaker = [&](int w) {
        if (std::make_pair(window_turn[w], -w) > std::make_pair(window_turn[v], -v)) corner = false;
      };
      walk_line(v, s[0], weaker);
      walk_line(v, s[1], weaker);
    }
    fs.vertex_is_corner[v] = corner;
    if (!corner && !s.empty()) {
      std::complex<double> sum = 0;
      for (auto h : s) sum += std::polar(1.0, 4 * ts.halfedge_angle[h.idx()]);
      fs.vertex_tangent_angle[v] = std::arg(sum) / 4;
    }
  }
  // Polylines: walk from every node (corner or d_f != 2), then the loops.
  std::vector<uint8_t> visited(m.n_edges(), 0);
  auto is_node = [&](int v) { return fs.vertex_is_corner[v] || star[v].size() != 2; };
  auto walk = [&](TriMesh::HalfedgeHandle h, bool stop_at_start) {
    FeaturePolyline pl;
    const int start = m.from_vertex_handle(h).idx();
    pl.vertices.push_back(start);
    while (true) {
      visited[m.edge_handle(h).idx()] = 1;
      int v = m.to_vertex_handle(h).idx();
      pl.vertices.push_back(v);
      if (stop_at_start && v == start) {
        pl.closed = true;
        pl.vertices.pop_back();
        break;
      }
      if (is_node(v)) break;
      TriMesh::HalfedgeHandle next;
      for (auto o : star[v])
        if (!visited[m.edge_handle(o).idx()]) next = o;
      if (!next.is_valid()) break;
      h = next;
    }
    return pl;
  };
  for (int v = 0; v < nv; ++v)
    if (is_node(v))
      for (auto h : star[v])
        if (!visited[m.edge_handle(h).idx()]) fs.polylines.push_back(walk(h, false));
  for (int v = 0; v < nv; ++v)
    for (auto h : star[v])
      if (!visited[m.edge_handle(h).idx()]) fs.polylines.push_back(walk(h, true));
}

FeatureSet detect_features(const TriMesh& m, const TangentSpaces& ts, const FeatureInputs& in,
                           const FieldOptions& opt) {
  FeatureSet fs;
  fs.edge_is_feature.assign(m.n_edges(), 0);
  std::vector<uint8_t> kept(m.n_edges(), 0);  // never dropped by the clean-up
  const double tau_f = opt.feature_angle_deg * kPi / 180.0;
  if (in.auto_detect)
    for (auto e : m.edges())
      if (!m.is_boundary(e) && dihedral_angle(m, e) > tau_f) fs.edge_is_feature[e.idx()] = 1;
  for (int e : in.excluded_edges) fs.edge_is_feature[e] = 0;
  for (auto e : m.edges())
    if (m.is_boundary(e)) fs.edge_is_feature[e.idx()] = kept[e.idx()] = 1;
  for (int e : in.forced_edges) fs.edge_is_feature[e] = kept[e] = 1;

  std::vector<uint8_t> forced_corner(m.n_vertices(), 0);
  for (int v : in.forced_corners) forced_corner[v] = 1;
  finish_features(m, ts, forced_corner, opt, fs);

  const double chart = std::min(opt.target_mu, opt.target_eta);
  // Clean-up: a line that ends inside the surface (a free end, d_f = 1) and
  // is shorter than half a chart is a spur: no chart side can end there, so
  // it only cuts the chart it lies in. Spurs go until none is left; a node
  // that loses its spurs joins the lines through it, measured whole then.
  const double min_dangling = opt.min_dangling_chain_fraction * chart;
  auto star = feature_star(m, fs);
  auto free_end = [&](int v) { return star[v].size() == 1 && !forced_corner[v]; };
  for (bool pruned = true; pruned;) {
    pruned = false;
    for (const FeaturePolyline& pl : fs.polylines) {
      if (pl.closed || pl.vertices.size() < 2) continue;
      if (!free_end(pl.vertices.front()) && !free_end(pl.vertices.back())) continue;
      double len = 0;
      bool keep = false;
      std::vector<int> edges;
      for (size_t i = 0; i + 1 < pl.vertices.size(); ++i) {
        auto h = m.find_halfedge(TriMesh::VertexHandle(pl.vertices[i]),
                                 TriMesh::VertexHandle(pl.vertices[i + 1]));
        edges.push_back(m.edge_handle(h).idx());
        len += halfedge_vector(m, h).norm();
        keep |= kept[edges.back()] != 0;
      }
      if (keep || len >= min_dangling) continue;
      for (int e : edges) fs.edge_is_feature[e] = 0;
      pruned = true;
    }
    if (pruned) {
      finish_features(m, ts, forced_corner, opt, fs);
      star = feature_star(m, fs);
    }
  }

  // Clean-up: a connected feature network that fits in a box smaller than a
  // chart (its bounding-box diagonal) is confetti, or a detail no chart can
  // follow: a short line, a cluster of creases, the rim of a hole narrower
  // than a chart. Unless it holds a boundary or a user edge.
  const double min_extent = opt.min_feature_extent_fraction * chart;
  std::vector<uint8_t> seen(m.n_vertices(), 0);
  bool dropped = false;
  for (auto v0 : m.vertices()) {
    if (seen[v0.idx()] || star[v0.idx()].empty()) continue;
    std::vector<int> stack{v0.idx()}, edges;
    seen[v0.idx()] = 1;
    Eigen::AlignedBox3d box;
    bool keep = false;
    while (!stack.empty()) {
      int v = stack.back();
      stack.pop_back();
      box.extend(to_eigen(m.point(TriMesh::VertexHandle(v))));
      for (auto h : star[v]) {
        int w = m.to_vertex_handle(h).idx();
        int e = m.edge_handle(h).idx();
        if (v < w) {  // count each edge once
          edges.push_back(e);
          keep |= kept[e] != 0;
        }
        if (!seen[w]) {
          seen[w] = 1;
          stack.push_back(w);
        }
      }
    }
    if (keep || box.diagonal().norm() >= min_extent) continue;
    for (int e : edges) fs.edge_is_feature[e] = 0;
    dropped = true;
  }
  if (dropped) finish_features(m, ts, forced_corner, opt, fs);
  return fs;
}

}  // namespace wq
