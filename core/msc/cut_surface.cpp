#include "core/msc/cut_surface.h"

#include <numeric>

#include "core/common/errors.h"

namespace wq {

namespace {

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

void build_csr(int n, const std::vector<std::pair<int, int>>& pairs, std::vector<int>& offset,
               std::vector<int>& items) {
  offset.assign(n + 1, 0);
  for (const auto& p : pairs) ++offset[p.first + 1];
  for (int i = 0; i < n; ++i) offset[i + 1] += offset[i];
  items.resize(pairs.size());
  std::vector<int> fill(offset.begin(), offset.end() - 1);
  for (const auto& p : pairs) items[fill[p.first]++] = p.second;
}

}  // namespace

CutSurface build_cut_surface(const TriMesh& mesh, const std::vector<uint8_t>& edge_is_cut) {
  const int nf = static_cast<int>(mesh.n_faces());
  const int ne = static_cast<int>(mesh.n_edges());
  auto is_cut = [&](int e) {
    const auto eh = mesh.edge_handle(e);
    if (mesh.is_boundary(eh)) return true;
    return e < static_cast<int>(edge_is_cut.size()) && edge_is_cut[e] != 0;
  };

  // Corners 3f+k; corner k of face f is the from-vertex of its k-th halfedge.
  std::vector<int> corner_vertex(3 * nf);
  std::vector<int> corner_halfedge(3 * nf);
  for (auto fh : mesh.faces()) {
    const int f = fh.idx();
    int k = 0;
    for (auto h : mesh.fh_range(fh)) {
      if (k >= 3) throw InvalidInput("msc: face " + std::to_string(f) + " is not a triangle");
      corner_vertex[3 * f + k] = mesh.from_vertex_handle(h).idx();
      corner_halfedge[3 * f + k] = h.idx();
      ++k;
    }
    if (k != 3) throw InvalidInput("msc: face " + std::to_string(f) + " is not a triangle");
  }
  // halfedge -> (face, k)
  std::vector<int> halfedge_corner(mesh.n_halfedges(), -1);
  for (int c = 0; c < 3 * nf; ++c) halfedge_corner[corner_halfedge[c]] = c;

  // Corners around a vertex are one cut vertex unless a cut edge separates them.
  std::vector<int> parent(3 * nf);
  std::iota(parent.begin(), parent.end(), 0);
  for (int e = 0; e < ne; ++e) {
    if (is_cut(e)) continue;
    const auto eh = mesh.edge_handle(e);
    const int h = mesh.halfedge_handle(eh, 0).idx();
    const int ho = mesh.halfedge_handle(eh, 1).idx();
    const int c = halfedge_corner[h], co = halfedge_corner[ho];
    if (c < 0 || co < 0) continue;
    const int f = c / 3, k = c % 3, g = co / 3, ko = co % 3;
    // h: a -> b in f (corner k = a, corner k+1 = b); ho: b -> a in g.
    auto unite = [&](int x, int y) {
      x = find_root(parent, x);
      y = find_root(parent, y);
      if (x != y) parent[x] = y;
    };
    unite(3 * f + k, 3 * g + (ko + 1) % 3);
    unite(3 * f + (k + 1) % 3, 3 * g + ko);
  }

  CutSurface s;
  std::vector<int> root_id(3 * nf, -1);
  s.face_vertices.resize(nf);
  for (int c = 0; c < 3 * nf; ++c) {
    const int r = find_root(parent, c);
    if (root_id[r] < 0) {
      root_id[r] = static_cast<int>(s.mesh_vertex.size());
      s.mesh_vertex.push_back(corner_vertex[c]);
    }
    s.face_vertices[c / 3][c % 3] = root_id[r];
  }

  // Edges: a non-cut interior mesh edge is one cut edge with two faces; a cut
  // edge gives one boundary cut edge per side.
  s.face_edges.resize(nf);
  std::vector<int> mesh_edge_id(ne, -1);
  for (int c = 0; c < 3 * nf; ++c) {
    const int f = c / 3, k = c % 3;
    const auto hh = mesh.halfedge_handle(corner_halfedge[c]);
    const int e = mesh.edge_handle(hh).idx();
    int id;
    if (!is_cut(e) && mesh_edge_id[e] >= 0) {
      id = mesh_edge_id[e];
      s.edge_faces[id][1] = f;
    } else {
      id = static_cast<int>(s.edge_vertices.size());
      s.edge_vertices.push_back({s.face_vertices[f][k], s.face_vertices[f][(k + 1) % 3]});
      s.edge_faces.push_back({f, -1});
      s.edge_mesh.push_back(e);
      if (!is_cut(e)) mesh_edge_id[e] = id;
    }
    s.face_edges[f][k] = id;
  }

  const int nv = s.n_vertices();
  s.on_boundary.assign(nv, 0);
  std::vector<std::pair<int, int>> ve, vf;
  ve.reserve(2 * s.edge_vertices.size());
  for (int e = 0; e < s.n_edges(); ++e) {
    for (int v : s.edge_vertices[e]) {
      ve.push_back({v, e});
      if (s.edge_on_boundary(e)) s.on_boundary[v] = 1;
    }
  }
  vf.reserve(3 * nf);
  for (int f = 0; f < nf; ++f)
    for (int v : s.face_vertices[f]) vf.push_back({v, f});
  build_csr(nv, ve, s.vertex_edge_offset, s.vertex_edges);
  build_csr(nv, vf, s.vertex_face_offset, s.vertex_faces);
  return s;
}

}  // namespace wq
