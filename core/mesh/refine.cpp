// GCC 12 reports OpenMesh's default-constructed Vec3d property slots (filled
// right after by add_vertex) as maybe-uninitialized; a false positive.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "core/mesh/refine.h"

#include <cmath>
#include <queue>
#include <string>

#include <Eigen/Geometry>

#include "core/common/errors.h"

namespace wq {

namespace {

double edge_length(const TriMesh& m, TriMesh::EdgeHandle e) { return m.calc_edge_length(e); }

TriMesh::VertexHandle opposite_vertex(const TriMesh& m, TriMesh::HalfedgeHandle h) {
  if (m.is_boundary(h)) return TriMesh::VertexHandle();
  return m.to_vertex_handle(m.next_halfedge_handle(h));
}

double corner_angle(const TriMesh& m, TriMesh::VertexHandle at, TriMesh::VertexHandle a,
                    TriMesh::VertexHandle b) {
  Eigen::Vector3d p = to_eigen(m.point(at));
  Eigen::Vector3d u = to_eigen(m.point(a)) - p, w = to_eigen(m.point(b)) - p;
  return std::atan2(u.cross(w).norm(), u.dot(w));
}

Eigen::Vector3d tri_normal(const TriMesh& m, TriMesh::VertexHandle a, TriMesh::VertexHandle b,
                           TriMesh::VertexHandle c) {
  Eigen::Vector3d pa = to_eigen(m.point(a));
  return (to_eigen(m.point(b)) - pa).cross(to_eigen(m.point(c)) - pa);
}

}  // namespace

RefineResult refine_to_lengths(Surface& s, std::vector<double>& max_length,
                               std::vector<uint8_t>& edge_flag,
                               const std::vector<std::vector<uint8_t>*>& vertex_tags,
                               const RefineOptions& opt, StageContext& ctx) {
  TriMesh& m = s.mesh;
  RefineResult result;
  max_length.resize(m.n_edges(), INFINITY);
  edge_flag.resize(m.n_edges(), 0);
  if (s.input_face_of.size() < m.n_faces()) s.input_face_of.resize(m.n_faces(), -1);
  if (s.input_vertex_of.size() < m.n_vertices()) s.input_vertex_of.resize(m.n_vertices(), -1);
  for (auto* t : vertex_tags) t->resize(m.n_vertices(), 0);

  using Item = std::pair<double, int>;  // (length / max_length, edge)
  std::priority_queue<Item> queue;
  auto ratio = [&](TriMesh::EdgeHandle e) {
    double l = max_length[e.idx()];
    return l > 0 ? edge_length(m, e) / l : INFINITY;
  };
  auto push = [&](TriMesh::EdgeHandle e) {
    double r = ratio(e);
    if (r > 1) queue.push({r, e.idx()});
  };
  for (auto e : m.edges()) push(e);

  while (!queue.empty()) {
    auto [r, ei] = queue.top();
    queue.pop();
    auto e = TriMesh::EdgeHandle(ei);
    if (ratio(e) != r) continue;  // stale: the edge was split since
    if (m.n_vertices() >= opt.max_vertices)
      throw LimitExceeded("refinement needs more than " + std::to_string(opt.max_vertices) +
                          " vertices (the size field asks for edges shorter than the mesh "
                          "can afford); use a larger size or raise the vertex limit");
    if ((result.split_edges & 1023) == 0) ctx.check_cancelled();
    auto h0 = m.halfedge_handle(e, 0), h1 = m.halfedge_handle(e, 1);
    auto v0 = m.from_vertex_handle(h0), v1 = m.to_vertex_handle(h0);
    auto o0 = opposite_vertex(m, h0), o1 = opposite_vertex(m, h1);
    const int f0 = m.is_boundary(h0) ? -1 : m.face_handle(h0).idx();
    const int f1 = m.is_boundary(h1) ? -1 : m.face_handle(h1).idx();
    const int in0 = f0 >= 0 ? s.input_face_of[f0] : -1, in1 = f1 >= 0 ? s.input_face_of[f1] : -1;
    const double len_e = max_length[ei];
    const uint8_t flag_e = edge_flag[ei];
    auto bound_of = [&](TriMesh::VertexHandle a, TriMesh::VertexHandle b) {
      auto h = m.find_halfedge(a, b);
      return h.is_valid() ? max_length[m.edge_handle(h).idx()] : INFINITY;
    };
    const double cross0 = o0.is_valid() ? std::min({len_e, bound_of(v0, o0), bound_of(v1, o0)}) : len_e;
    const double cross1 = o1.is_valid() ? std::min({len_e, bound_of(v0, o1), bound_of(v1, o1)}) : len_e;
    const size_t nf_old = m.n_faces();

    OpenMesh::Vec3d mid = 0.5 * (m.point(v0) + m.point(v1));
    auto vm = m.split(e, mid);
    ++result.split_edges;

    max_length.resize(m.n_edges(), INFINITY);
    edge_flag.resize(m.n_edges(), 0);
    s.input_face_of.resize(m.n_faces(), -1);
    s.input_vertex_of.resize(m.n_vertices(), -1);
    for (auto* t : vertex_tags) {
      t->resize(m.n_vertices(), 0);
      (*t)[vm.idx()] = (*t)[v0.idx()] | (*t)[v1.idx()];
    }
    for (auto f : m.vf_range(vm)) {
      if (static_cast<size_t>(f.idx()) < nf_old) continue;
      bool has_o0 = false;
      for (auto v : m.fv_range(f)) has_o0 |= v == o0;
      s.input_face_of[f.idx()] = has_o0 ? in0 : in1;
    }
    for (auto h : m.voh_range(vm)) {
      auto w = m.to_vertex_handle(h);
      auto ew = m.edge_handle(h);
      if (w == v0 || w == v1) {
        max_length[ew.idx()] = len_e;
        edge_flag[ew.idx()] = flag_e;
      } else {
        max_length[ew.idx()] = w == o0 ? cross0 : cross1;
        edge_flag[ew.idx()] = 0;
      }
      push(ew);
    }
  }

  if (opt.flip_for_quality) {
    const double max_dihedral = opt.flip_max_dihedral_deg * M_PI / 180.0;
    for (int pass = 0; pass < opt.max_flip_passes; ++pass) {
      ctx.check_cancelled();
      int flips = 0;
      for (auto e : m.edges()) {
        if (edge_flag[e.idx()] || m.is_boundary(e) || !m.is_flip_ok(e)) continue;
        auto h0 = m.halfedge_handle(e, 0), h1 = m.halfedge_handle(e, 1);
        int fa = m.face_handle(h0).idx(), fb = m.face_handle(h1).idx();
        if (s.input_face_of[fa] != s.input_face_of[fb]) continue;  // keep the face map exact
        auto a = m.from_vertex_handle(h0), b = m.to_vertex_handle(h0);
        auto c = opposite_vertex(m, h0), d = opposite_vertex(m, h1);
        // Delaunay: flip when the opposite angles sum beyond pi.
        if (corner_angle(m, c, a, b) + corner_angle(m, d, a, b) <= M_PI + 1e-12) continue;
        Eigen::Vector3d n0 = tri_normal(m, a, b, c), n1 = tri_normal(m, b, a, d);
        if (std::atan2(n0.cross(n1).norm(), n0.dot(n1)) > max_dihedral) continue;
        // The flipped triangles must keep the orientation (no fold-over).
        Eigen::Vector3d m0 = tri_normal(m, c, a, d), m1 = tri_normal(m, d, b, c);
        if (m0.dot(n0) <= 0 || m1.dot(n0) <= 0) continue;
        double new_len = (to_eigen(m.point(c)) - to_eigen(m.point(d))).norm();
        if (new_len > max_length[e.idx()]) continue;
        m.flip(e);
        ++flips;
      }
      result.flipped_edges += flips;
      if (flips == 0) break;
    }
  }
  return result;
}

}  // namespace wq
