#include "core/param/chart_topology.h"

#include <sstream>
#include <string>

#include "core/common/errors.h"

namespace wq {

namespace {

[[noreturn]] void fail(const std::string& what) { throw NumericalFailure("param: " + what); }

std::string chart_name(size_t c) { return "chart " + std::to_string(c); }

}  // namespace

ChartTopology analyze_charts(const TriMesh& mesh, const QuasiDualComplex& qd) {
  const int nv = static_cast<int>(mesh.n_vertices());
  const int nf = static_cast<int>(mesh.n_faces());
  const int nn = static_cast<int>(qd.nodes.size());
  const int ne = static_cast<int>(qd.edges.size());
  const size_t nc = qd.charts.size();
  if (!qd.invalid_regions.empty())
    fail(std::to_string(qd.invalid_regions.size()) + " regions of the quasi-dual are not valid charts" +
         (qd.invalid_reasons.empty() ? std::string() : " (first: " + qd.invalid_reasons[0] + ")"));
  if (nc == 0) fail("the quasi-dual complex has no charts");
  ChartTopology t;
  t.role.assign(nv, {});

  for (int n = 0; n < nn; ++n) {
    const int v = qd.nodes[n].vertex;
    if (v < 0 || v >= nv) fail("node " + std::to_string(n) + " has no valid vertex");
    if (t.role[v].node >= 0)
      fail("nodes " + std::to_string(t.role[v].node) + " and " + std::to_string(n) +
           " share vertex " + std::to_string(v));
    t.role[v].node = n;
  }
  for (int e = 0; e < ne; ++e) {
    const QuasiDualEdge& ed = qd.edges[e];
    const std::string name = "quasi-dual edge " + std::to_string(e);
    if (ed.from < 0 || ed.from >= nn || ed.to < 0 || ed.to >= nn) fail(name + " names no node");
    if (ed.from == ed.to) fail(name + " starts and ends at node " + std::to_string(ed.from));
    if (ed.vertices.size() < 2) fail(name + " has fewer than 2 vertices");
    if (ed.vertices.front() != qd.nodes[ed.from].vertex ||
        ed.vertices.back() != qd.nodes[ed.to].vertex)
      fail(name + " does not start and end at its nodes' vertices");
    for (size_t i = 0; i < ed.vertices.size(); ++i) {
      const int v = ed.vertices[i];
      if (v < 0 || v >= nv) fail(name + " has an invalid vertex");
      if (i > 0) {
        const auto h = mesh.find_halfedge(mesh.vertex_handle(ed.vertices[i - 1]),
                                          mesh.vertex_handle(v));
        if (!h.is_valid())
          fail(name + " jumps between vertices " + std::to_string(ed.vertices[i - 1]) + " and " +
               std::to_string(v) + ", which share no mesh edge");
      }
      if (i == 0 || i + 1 == ed.vertices.size()) continue;
      VertexRole& r = t.role[v];
      if (r.node >= 0) fail(name + " passes through node " + std::to_string(r.node));
      if (r.edge >= 0)
        fail(name + " and quasi-dual edge " + std::to_string(r.edge) + " meet at vertex " +
             std::to_string(v));
      r.edge = e;
      r.index = static_cast<int>(i);
    }
  }

  // Faces to charts.
  t.face_chart.assign(nf, -1);
  for (size_t c = 0; c < nc; ++c) {
    if (qd.charts[c].faces.empty()) fail(chart_name(c) + " has no faces");
    for (int f : qd.charts[c].faces) {
      if (f < 0 || f >= nf) fail(chart_name(c) + " lists an invalid face");
      if (t.face_chart[f] >= 0)
        fail("face " + std::to_string(f) + " is in both " + chart_name(t.face_chart[f]) +
             " and " + chart_name(c));
      t.face_chart[f] = static_cast<int>(c);
    }
  }
  for (int f = 0; f < nf; ++f)
    if (t.face_chart[f] < 0) fail("face " + std::to_string(f) + " is in no chart");
  if (qd.face_chart.size() == static_cast<size_t>(nf))
    for (int f = 0; f < nf; ++f)
      if (qd.face_chart[f] != t.face_chart[f])
        fail("face_chart of face " + std::to_string(f) + " disagrees with the chart face lists");

  t.edge_charts.assign(ne, {-1, -1});
  t.edge_sides.assign(ne, {-1, -1});
  t.orientation.assign(nc, 1);
  t.side_reversed.assign(nc, {});
  t.chart_sides.assign(nc, {});
  std::vector<int> stamp(nv, -1);
  std::vector<int> face_seen(nf, -1);
  for (size_t c = 0; c < nc; ++c) {
    const Chart& ch = qd.charts[c];
    const std::string name = chart_name(c);
    for (int k = 0; k < 4; ++k) {
      if (ch.corners[k] < 0 || ch.corners[k] >= nn) fail(name + " has an invalid corner");
      if (ch.sides[k] < 0 || ch.sides[k] >= ne) fail(name + " has an invalid side");
      for (int j = 0; j < k; ++j) {
        if (ch.corners[j] == ch.corners[k]) fail(name + " repeats corner node " +
                                                 std::to_string(ch.corners[k]));
        if (ch.sides[j] == ch.sides[k]) fail(name + " repeats side edge " +
                                             std::to_string(ch.sides[k]));
      }
    }
    t.chart_sides[c] = ch.sides;
    std::vector<int> loop;
    for (int k = 0; k < 4; ++k) {
      const QuasiDualEdge& ed = qd.edges[ch.sides[k]];
      const int a = ch.corners[k], b = ch.corners[(k + 1) & 3];
      bool rev;
      if (ed.from == a && ed.to == b) rev = false;
      else if (ed.from == b && ed.to == a) rev = true;
      else
        fail(name + " side " + std::to_string(k) + " (edge " + std::to_string(ch.sides[k]) +
             ") does not join its corners " + std::to_string(a) + " and " + std::to_string(b));
      t.side_reversed[c][k] = rev;
      const int e = ch.sides[k];
      int slot = t.edge_charts[e][0] < 0 ? 0 : 1;
      if (t.edge_charts[e][slot] >= 0)
        fail("quasi-dual edge " + std::to_string(e) + " bounds more than two charts");
      t.edge_charts[e][slot] = static_cast<int>(c);
      t.edge_sides[e][slot] = k;
      const auto& vs = ed.vertices;
      const int m = static_cast<int>(vs.size());
      for (int i = 0; i + 1 < m; ++i) loop.push_back(rev ? vs[m - 1 - i] : vs[i]);
    }
    for (int v : loop) {
      if (stamp[v] == static_cast<int>(c))
        fail(name + " boundary passes twice through vertex " + std::to_string(v));
      stamp[v] = static_cast<int>(c);
    }
    // The loop must bound the chart's faces on one consistent side.
    int orient = 0;
    for (size_t i = 0; i < loop.size(); ++i) {
      const auto h = mesh.find_halfedge(mesh.vertex_handle(loop[i]),
                                        mesh.vertex_handle(loop[(i + 1) % loop.size()]));
      const bool left = !h.is_boundary() && t.face_chart[h.face().idx()] == static_cast<int>(c);
      const bool right =
          !h.opp().is_boundary() && t.face_chart[h.opp().face().idx()] == static_cast<int>(c);
      if (left == right)
        fail(name + (left ? " has a side running through its interior"
                          : " has a side that does not touch it") +
             " at vertex " + std::to_string(loop[i]));
      const int o = left ? 1 : -1;
      if (orient != 0 && o != orient)
        fail(name + " has sides on both of its faces' sides (not a disk bounded by its sides)");
      orient = o;
    }
    t.orientation[c] = orient;
    // Disk test: connected, one boundary loop equal to the sides, chi = 1.
    int boundary_halfedges = 0, face_count = 0;
    std::vector<int> vertices;
    std::vector<int> queue{ch.faces.front()};
    face_seen[ch.faces.front()] = static_cast<int>(c);
    const int vstamp = static_cast<int>(nc + c);
    for (size_t qi = 0; qi < queue.size(); ++qi) {
      const auto f = mesh.face_handle(queue[qi]);
      ++face_count;
      for (auto h : mesh.fh_range(f)) {
        const int v = h.to().idx();
        if (stamp[v] != vstamp && stamp[v] != static_cast<int>(c)) {
          if (t.role[v].node >= 0 || t.role[v].edge >= 0)
            fail(name + " holds " +
                 (t.role[v].node >= 0 ? "node " + std::to_string(t.role[v].node)
                                      : "a vertex of quasi-dual edge " +
                                            std::to_string(t.role[v].edge)) +
                 " in its interior (vertex " + std::to_string(v) + ")");
          if (t.role[v].chart >= 0)
            fail("vertex " + std::to_string(v) + " is inside both " +
                 chart_name(t.role[v].chart) + " and " + name);
          t.role[v].chart = static_cast<int>(c);
          stamp[v] = vstamp;
          vertices.push_back(v);
        }
        const auto o = h.opp();
        if (o.is_boundary() || t.face_chart[o.face().idx()] != static_cast<int>(c)) {
          ++boundary_halfedges;
          continue;
        }
        const int g = o.face().idx();
        if (face_seen[g] != static_cast<int>(c)) {
          face_seen[g] = static_cast<int>(c);
          queue.push_back(g);
        }
      }
    }
    if (face_count != static_cast<int>(ch.faces.size()))
      fail(name + " is not connected");
    if (boundary_halfedges != static_cast<int>(loop.size()))
      fail(name + " has more boundary than its 4 sides (a hole or a second loop)");
    const int v_count = static_cast<int>(vertices.size() + loop.size());
    const int e_count = (3 * face_count + boundary_halfedges) / 2;
    if (v_count - e_count + face_count != 1)
      fail(name + " is not a disk (Euler characteristic " +
           std::to_string(v_count - e_count + face_count) + ")");
  }
  for (int v = 0; v < nv; ++v) {
    const VertexRole& r = t.role[v];
    if (r.node < 0 && r.edge < 0 && r.chart < 0 && !mesh.is_isolated(mesh.vertex_handle(v)))
      fail("vertex " + std::to_string(v) + " is in no chart");
  }
  return t;
}

}  // namespace wq
