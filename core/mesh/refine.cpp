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

  // Splits e at its midpoint and gives the new edges, faces and vertex
  // their data.
  auto split = [&](TriMesh::EdgeHandle e) {
    const int ei = e.idx();
    auto h0 = m.halfedge_handle(e, 0), h1 = m.halfedge_handle(e, 1);
    auto v0 = m.from_vertex_handle(h0), v1 = m.to_vertex_handle(h0);
    auto o0 = opposite_vertex(m, h0);
    const int f0 = m.is_boundary(h0) ? -1 : m.face_handle(h0).idx();
    const int f1 = m.is_boundary(h1) ? -1 : m.face_handle(h1).idx();
    const int in0 = f0 >= 0 ? s.input_face_of[f0] : -1, in1 = f1 >= 0 ? s.input_face_of[f1] : -1;
    const double len_e = max_length[ei];
    const uint8_t flag_e = edge_flag[ei];
    // The bounds of the other two edges of each face, read through the
    // face's halfedges: a lookup by endpoints (find_halfedge) walks the
    // vertex's ring, and the vertex opposite a long edge next to a sliver
    // gains a spoke per split, so that walk made refinement quadratic.
    auto bound_of = [&](TriMesh::HalfedgeHandle h) { return max_length[m.edge_handle(h).idx()]; };
    auto cross_bound = [&](TriMesh::HalfedgeHandle h) {
      if (m.is_boundary(h)) return len_e;
      auto n = m.next_halfedge_handle(h);
      return std::min({len_e, bound_of(n), bound_of(m.next_halfedge_handle(n))});
    };
    const double cross0 = cross_bound(h0), cross1 = cross_bound(h1);
    const size_t nf_old = m.n_faces();

    OpenMesh::Vec3d mid = 0.5 * (m.point(v0) + m.point(v1));
    auto vm = m.split(e, mid);
    ++result.split_edges;
    result.split_ends.push_back({v0.idx(), v1.idx()});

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
  };

  // The longer edge of a and b, ties by index, so a path of ever longer
  // edges ends.
  auto longer = [&](TriMesh::EdgeHandle a, TriMesh::EdgeHandle b) {
    double la = edge_length(m, a), lb = edge_length(m, b);
    return la > lb || (la == lb && a.idx() > b.idx());
  };
  // The end of e's longest-edge propagation path (Rivara): the first edge,
  // walking to the longest edge of a face next to the current one, that is
  // the longest of all its faces.
  auto terminal_edge = [&](TriMesh::EdgeHandle e) {
    for (;;) {
      auto best = e;
      for (int i = 0; i < 2; ++i) {
        auto h = m.halfedge_handle(e, i);
        if (m.is_boundary(h)) continue;
        for (int k = 0; k < 2; ++k) {
          h = m.next_halfedge_handle(h);
          if (longer(m.edge_handle(h), best)) best = m.edge_handle(h);
        }
      }
      if (best == e) return e;
      e = best;
    }
  };

  while (!queue.empty()) {
    auto [r, ei] = queue.top();
    queue.pop();
    auto e = TriMesh::EdgeHandle(ei);
    if (ratio(e) != r) continue;  // stale: the edge was split since
    // Longest-edge bisection: e is split once it is the longest edge of its
    // faces, after the longer edges on its path. Splitting a shorter edge
    // of a face (its bound may be smaller) need not end: the midpoints can
    // creep towards the thirds of the longer edge, each cross edge as long
    // as the last (fandisk ran into the vertex limit so). Bisecting longest
    // edges keeps the angles bounded below, so refinement ends.
    for (;;) {
      if (m.n_vertices() >= opt.max_vertices)
        throw LimitExceeded("refinement needs more than " + std::to_string(opt.max_vertices) +
                            " vertices (the size field asks for edges shorter than the mesh "
                            "can afford); use a larger size or raise the vertex limit");
      if ((result.split_edges & 1023) == 0) ctx.check_cancelled();
      auto t = terminal_edge(e);
      split(t);
      if (t == e) break;
    }
  }

  if (opt.flip_for_quality) {
    const double max_dihedral = opt.flip_max_dihedral_deg * M_PI / 180.0;
    auto try_flip = [&](TriMesh::EdgeHandle e) {
      if (edge_flag[e.idx()] || m.is_boundary(e)) return false;
      auto h0 = m.halfedge_handle(e, 0), h1 = m.halfedge_handle(e, 1);
      int fa = m.face_handle(h0).idx(), fb = m.face_handle(h1).idx();
      if (s.input_face_of[fa] != s.input_face_of[fb]) return false;  // keep the face map exact
      auto a = m.from_vertex_handle(h0), b = m.to_vertex_handle(h0);
      auto c = opposite_vertex(m, h0), d = opposite_vertex(m, h1);
      // Delaunay: flip when the opposite angles sum beyond pi.
      if (corner_angle(m, c, a, b) + corner_angle(m, d, a, b) <= M_PI + 1e-12) return false;
      Eigen::Vector3d n0 = tri_normal(m, a, b, c), n1 = tri_normal(m, b, a, d);
      if (std::atan2(n0.cross(n1).norm(), n0.dot(n1)) > max_dihedral) return false;
      // The flipped triangles must keep the orientation (no fold-over).
      Eigen::Vector3d m0 = tri_normal(m, c, a, d), m1 = tri_normal(m, d, b, c);
      if (m0.dot(n0) <= 0 || m1.dot(n0) <= 0) return false;
      double new_len = (to_eigen(m.point(c)) - to_eigen(m.point(d))).norm();
      if (new_len > max_length[e.idx()]) return false;
      // Last, as it walks a vertex ring (no edge c-d may exist already).
      if (!m.is_flip_ok(e)) return false;
      m.flip(e);
      return true;
    };
    // A pass looks at the edges whose two faces changed in the pass before
    // (the first at all edges): the others would decide as they did, and
    // rescanning every edge each pass cost O(edges) for a handful of flips.
    std::vector<int> pending(m.n_edges());
    for (size_t i = 0; i < pending.size(); ++i) pending[i] = static_cast<int>(i);
    std::vector<uint8_t> queued(m.n_edges(), 0);
    std::vector<int> next;
    for (int pass = 0; pass < opt.max_flip_passes && !pending.empty(); ++pass) {
      ctx.check_cancelled();
      next.clear();
      for (int ei : pending) {
        auto e = TriMesh::EdgeHandle(ei);
        if (!try_flip(e)) continue;
        ++result.flipped_edges;
        // The four edges around the flipped one now border a new face.
        for (auto h : {m.halfedge_handle(e, 0), m.halfedge_handle(e, 1)}) {
          for (auto g : {m.next_halfedge_handle(h), m.prev_halfedge_handle(h)}) {
            int gi = m.edge_handle(g).idx();
            if (!queued[gi]) {
              queued[gi] = 1;
              next.push_back(gi);
            }
          }
        }
      }
      for (int ei : next) queued[ei] = 0;
      pending.swap(next);
    }
  }
  return result;
}

}  // namespace wq
