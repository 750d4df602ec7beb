// ALGORITHM.md §8: one output vertex per node, n_e - 1 per quasi-dual edge
// (evaluated once, so neighbouring charts share them and the mesh is
// watertight by construction), (n_u - 1)(n_v - 1) per chart by point
// location in the chart's parameter triangles; a chart cut at a flat corner
// (side_counts.h) gets three such blocks in its triangle domain, a digon two
// such triangles in its kite (triangle_map.h).
// OpenMesh's PropertyT<Vec3d>::push_back() value-initializes a VectorT whose
// default constructor leaves it uninitialized; GCC flags that inside the
// library's header when add_vertex() inlines it. The value is overwritten.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "core/quad/extract.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <string>
#include <utility>

#include "core/common/errors.h"
#include "core/quad/triangle_map.h"

namespace wq {

namespace {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Uniform grid over one chart's domain holding its parameter triangles
// (uv[i] the corners of faces[i]).
class ChartLocator {
 public:
  ChartLocator(std::vector<std::array<Vec2, 3>> uv, std::vector<int> faces)
      : uv_(std::move(uv)), faces_(std::move(faces)) {
    lo_ = Vec2::Constant(1e300), hi_ = Vec2::Constant(-1e300);
    for (const auto& q : uv_)
      for (const Vec2& x : q) lo_ = lo_.cwiseMin(x), hi_ = hi_.cwiseMax(x);
    n_ = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(faces_.size()) / 2.0)));
    cells_.assign(static_cast<size_t>(n_) * n_, {});
    for (size_t i = 0; i < uv_.size(); ++i) {
      const auto& q = uv_[i];
      const Vec2 lo = q[0].cwiseMin(q[1]).cwiseMin(q[2]);
      const Vec2 hi = q[0].cwiseMax(q[1]).cwiseMax(q[2]);
      for (int y = cell(lo.y(), 1); y <= cell(hi.y(), 1); ++y)
        for (int x = cell(lo.x(), 0); x <= cell(hi.x(), 0); ++x)
          cells_[static_cast<size_t>(y) * n_ + x].push_back(static_cast<int>(i));
    }
  }

  // The face holding x and its barycentric coordinates; the face with the
  // largest smallest coordinate when x sits on an edge or (numerically) just
  // outside. Returns -1 if no face comes within `tolerance`.
  int locate(const Vec2& x, std::array<double, 3>& bary, double tolerance) const {
    double best = -1e300;
    int best_face = -1;
    auto test = [&](int i) {
      const auto& q = uv_[i];
      const double d = cross2(q[1] - q[0], q[2] - q[0]);
      if (!(std::abs(d) > 0)) return;
      const double b1 = cross2(x - q[0], q[2] - q[0]) / d;
      const double b2 = cross2(q[1] - q[0], x - q[0]) / d;
      const double b0 = 1.0 - b1 - b2;
      const double m = std::min({b0, b1, b2});
      if (m > best) {
        best = m;
        best_face = faces_[i];
        bary = {b0, b1, b2};
      }
    };
    for (int i : cells_[static_cast<size_t>(cell(x.y(), 1)) * n_ + cell(x.x(), 0)]) test(i);
    if (best < -tolerance)
      for (size_t i = 0; i < uv_.size(); ++i) test(static_cast<int>(i));  // fell into a gap of the grid
    if (best < -tolerance) return -1;
    return best_face;
  }

 private:
  int cell(double u, int axis) const {
    const double span = hi_[axis] - lo_[axis];
    if (!(span > 0)) return 0;
    return std::clamp(static_cast<int>(std::floor((u - lo_[axis]) / span * n_)), 0, n_ - 1);
  }
  std::vector<std::array<Vec2, 3>> uv_;
  std::vector<int> faces_;
  Vec2 lo_, hi_;
  int n_ = 1;
  std::vector<std::vector<int>> cells_;
};

[[noreturn]] void fail(const std::string& what) { throw NumericalFailure("quads: " + what); }

// Smooths the assembled quads (smooth.h): nodes on features and open
// boundaries stay, points of feature and boundary sides slide along their
// side's mesh path, every other point moves on the surface.
QuadSmoothStats smooth(const Surface& surface, const QuasiDualComplex& qd,
                       const std::vector<int>& node_vertex, const std::vector<std::vector<int>>& edge_points,
                       const std::vector<std::array<int, 4>>& quads, std::vector<Vec3>& points,
                       std::vector<int>& vertex_face, const QuadSmoothOptions& options, StageContext& ctx) {
  if (options.iterations <= 0) return {};
  const TriMesh& mesh = surface.mesh;
  QuadSmoothInput in;
  in.mesh = &mesh;
  in.points = &points;
  in.vertex_face = &vertex_face;
  in.quads = &quads;
  in.fixed.assign(points.size(), 0);
  // Nodes where feature or boundary sides end, and nodes on an open
  // boundary, stay.
  for (const QuasiDualEdge& edge : qd.edges)
    if (edge.on_feature)
      for (int nd : {edge.from, edge.to})
        if (node_vertex[nd] >= 0) in.fixed[node_vertex[nd]] = 1;
  for (size_t nd = 0; nd < qd.nodes.size(); ++nd)
    if (node_vertex[nd] >= 0 && mesh.is_boundary(mesh.vertex_handle(qd.nodes[nd].vertex)))
      in.fixed[node_vertex[nd]] = 1;
  for (size_t e = 0; e < qd.edges.size(); ++e) {
    const QuasiDualEdge& edge = qd.edges[e];
    if (!edge.on_feature || edge_points[e].empty()) continue;
    SmoothPath path;
    for (size_t i = 0; i < edge.vertices.size(); ++i) {
      const auto va = mesh.vertex_handle(edge.vertices[i]);
      path.polyline.push_back(to_eigen(mesh.point(va)));
      if (i + 1 == edge.vertices.size()) break;
      auto h = mesh.find_halfedge(va, mesh.vertex_handle(edge.vertices[i + 1]));
      if (mesh.is_boundary(h)) h = mesh.opposite_halfedge_handle(h);
      path.segment_faces.push_back(mesh.face_handle(h).idx());
    }
    path.points.push_back(node_vertex[edge.from]);
    path.points.insert(path.points.end(), edge_points[e].begin(), edge_points[e].end());
    path.points.push_back(node_vertex[edge.to]);
    in.paths.push_back(std::move(path));
  }
  return smooth_quads(in, options, ctx);
}

}  // namespace

QuadResult extract_quads(const Surface& surface, const FieldResult& /*fields*/,
                         const ChartParameterization& param, const QuadOptions& options,
                         StageContext& ctx) {
  const TriMesh& mesh = surface.mesh;
  const QuasiDualComplex& qd = param.complex;
  const int s = options.subdivision;
  if (s < 1) throw InvalidInput("quads: subdivision must be at least 1, got " + std::to_string(s));
  const size_t nc = qd.charts.size();
  SideCounts counts = options.counts;
  if (counts.edge_count.empty()) counts.edge_count.assign(qd.edges.size(), s);
  const std::vector<int>& count = counts.edge_count;
  if (count.size() != qd.edges.size())
    throw InvalidInput("quads: " + std::to_string(count.size()) + " edge counts for " +
                       std::to_string(qd.edges.size()) + " quasi-dual edges");
  if (counts.flat_corner.empty()) counts.flat_corner.assign(nc, -1);
  if (counts.corner_rows.empty()) counts.corner_rows.assign(nc, 0);
  if (counts.digon_corners.empty()) counts.digon_corners.assign(nc, {-1, -1});
  if (counts.digon_cut.empty()) counts.digon_cut.assign(nc, {0, 0, 0});
  if (counts.flat_corner.size() != nc || counts.corner_rows.size() != nc || counts.digon_corners.size() != nc ||
      counts.digon_cut.size() != nc)
    throw InvalidInput("quads: the flat corners do not match the " + std::to_string(nc) + " charts");
  uint64_t total = 0;
  for (size_t c = 0; c < nc; ++c) {
    const auto& sd = qd.charts[c].sides;
    for (int k = 0; k < 4; ++k)
      if (count[sd[k]] < 1) throw InvalidInput("quads: edge " + std::to_string(sd[k]) + " has no quads");
    const auto [r0, r1] = counts.digon_corners[c];
    if (r0 >= 0) {
      if (r0 > 3 || r1 < 0 || r1 > 3 || r0 == r1)
        throw InvalidInput("quads: digon chart " + std::to_string(c) + " has no two distinct real corners");
      const auto [a, b] = digon_side_sums(qd.charts[c], counts.digon_corners[c], count);
      for (const auto& t : digon_triangles(a, b, counts.digon_cut[c]))
        if (t[0] < 1 || t[1] < 1 || t[2] < 1)
          throw InvalidInput("quads: the cut of digon chart " + std::to_string(c) + " does not fit its sides");
      total += static_cast<uint64_t>(chart_quads(param, counts, static_cast<int>(c)));
      continue;
    }
    const int f = counts.flat_corner[c];
    if (f < 0 && (count[sd[0]] != count[sd[2]] || count[sd[1]] != count[sd[3]]))
      throw InvalidInput("quads: opposite sides of chart " + std::to_string(c) + " have different counts");
    if (f >= 0) {
      const int q = counts.corner_rows[c];
      if (f > 3 || q < 1 || count[sd[(f + 1) & 3]] != count[sd[(f + 3) & 3]] + q ||
          count[sd[(f + 2) & 3]] != count[sd[f]] + q)
        throw InvalidInput("quads: the sides of chart " + std::to_string(c) + ", cut at corner " +
                           std::to_string(f) + ", do not fit its corner rows");
    }
    total += static_cast<uint64_t>(chart_quads(param, counts, static_cast<int>(c)));
  }
  if (total > options.max_quads)
    throw LimitExceeded("quads: " + std::to_string(nc) + " charts would give " + std::to_string(total) +
                        " quads, over the limit of " + std::to_string(options.max_quads));
  if (param.face_uv.size() != mesh.n_faces() || param.face_chart.size() != mesh.n_faces() ||
      param.domains.size() != nc || param.chart_orientation.size() != nc ||
      param.edge_lambda.size() != qd.edges.size())
    throw InvalidInput("quads: the parameterization does not match the mesh or its complex");

  std::vector<Vec3> points;
  std::vector<int> vertex_face;
  auto add_point = [&](const Vec3& p, int face) {
    if (!p.allFinite()) fail("a non-finite output point on face " + std::to_string(face));
    points.push_back(p);
    vertex_face.push_back(face);
    return static_cast<int>(points.size() - 1);
  };

  // Corners: one output vertex per node.
  std::vector<int> node_vertex(qd.nodes.size(), -1);
  auto node_point = [&](int n) {
    if (node_vertex[n] < 0) {
      const auto vh = mesh.vertex_handle(qd.nodes[n].vertex);
      int face = -1;
      for (auto f : mesh.vf_range(vh)) {
        face = f.idx();
        break;
      }
      node_vertex[n] = add_point(to_eigen(mesh.point(vh)), face);
    }
    return node_vertex[n];
  };

  // Sides: n_e - 1 output vertices per quasi-dual edge at lambda = k/n_e, on
  // the edge's mesh path (so a feature side keeps its points on the feature).
  std::vector<std::vector<int>> edge_points(qd.edges.size());
  auto edge_point = [&](int e, int k) {  // k in 1..n_e-1, from node `from`
    auto& ids = edge_points[e];
    const int n = count[e];
    if (ids.empty()) {
      const auto& vs = qd.edges[e].vertices;
      const auto& lam = param.edge_lambda[e];
      if (lam.size() != vs.size()) fail("edge " + std::to_string(e) + " has no side parameter");
      ids.resize(n - 1);
      size_t seg = 0;
      for (int i = 1; i < n; ++i) {
        const double l = static_cast<double>(i) / n;
        while (seg + 2 < vs.size() && lam[seg + 1] < l) ++seg;
        const double span = lam[seg + 1] - lam[seg];
        const double t = span > 0 ? std::clamp((l - lam[seg]) / span, 0.0, 1.0) : 0.0;
        const auto va = mesh.vertex_handle(vs[seg]), vb = mesh.vertex_handle(vs[seg + 1]);
        const Vec3 p = (1 - t) * to_eigen(mesh.point(va)) + t * to_eigen(mesh.point(vb));
        auto h = mesh.find_halfedge(va, vb);
        if (!h.is_valid()) fail("edge " + std::to_string(e) + " is not a mesh path");
        if (mesh.is_boundary(h)) h = mesh.opposite_halfedge_handle(h);
        ids[i - 1] = add_point(p, mesh.face_handle(h).idx());
      }
    }
    return ids[k - 1];
  };

  std::vector<std::vector<int>> chart_faces(nc);
  for (size_t f = 0; f < param.face_chart.size(); ++f) {
    const int c = param.face_chart[f];
    if (c < 0 || c >= static_cast<int>(nc)) fail("face " + std::to_string(f) + " has no chart");
    chart_faces[c].push_back(static_cast<int>(f));
  }

  const double tolerance = 1e-9;
  std::vector<std::array<int, 4>> quads;
  std::vector<int> quad_chart;
  quads.reserve(total);
  std::vector<int> grid;
  for (size_t c = 0; c < nc; ++c) {
    if ((c & 255) == 0) {
      ctx.check_cancelled();
      ctx.progress(static_cast<double>(c) / nc, "charts");
    }
    const Chart& ch = qd.charts[c];
    const ChartDomain& d = param.domains[c];
    const int flat = counts.flat_corner[c];
    const std::array<int, 2> digon = counts.digon_corners[c];
    // A triangle chart is laid out in its own triangle domain, a digon in
    // its kite, a grid chart in its rectangle.
    std::array<Vec2, 4> corner_at{Vec2(0, 0), Vec2(d.width, 0), Vec2(d.width, d.height), Vec2(0, d.height)};
    std::unique_ptr<ChartLocator> locator;
    Vec2 cut_on_a, cut_on_b;
    if (digon[0] >= 0 || flat >= 0) {
      OwnDomainMap tm;
      if (digon[0] >= 0) {
        DigonChartMap dm = digon_chart_map(mesh, param, static_cast<int>(c), digon, count, counts.digon_cut[c]);
        tm = std::move(dm.map);
        cut_on_a = dm.cut_on_a, cut_on_b = dm.cut_on_b;
      } else {
        tm = triangle_chart_map(mesh, param, static_cast<int>(c), flat);
      }
      corner_at = tm.corner;
      locator = std::make_unique<ChartLocator>(std::move(tm.face_uv), std::move(tm.faces));
    }
    // An output point at domain position x of this chart.
    auto domain_point = [&](const Vec2& x, int i, int j) {
      if (!locator) {
        std::vector<std::array<Vec2, 3>> uv;
        for (int f : chart_faces[c]) uv.push_back(param.face_uv[f]);
        locator = std::make_unique<ChartLocator>(std::move(uv), chart_faces[c]);
      }
      std::array<double, 3> b{};
      const int f = locator->locate(x, b, tolerance);
      if (f < 0) {
        std::ostringstream msg;
        msg << "grid point (" << i << "," << j << ") of chart " << c << " lies outside its parameter triangles";
        fail(msg.str());
      }
      Vec3 p = Vec3::Zero();
      int k = 0;
      for (auto v : mesh.fv_range(mesh.face_handle(f))) p += b[k++] * to_eigen(mesh.point(v));
      return add_point(p, f);
    };
    // Side k's points from corner k to corner k+1, both included.
    auto side_ids = [&](int k) {
      const int n = count[ch.sides[k]];
      std::vector<int> ids(n + 1);
      ids[0] = node_point(ch.corners[k]);
      ids[n] = node_point(ch.corners[(k + 1) & 3]);
      for (int t = 1; t < n; ++t) ids[t] = edge_point(ch.sides[k], ch.reversed[k] ? n - t : t);
      return ids;
    };
    // Points from a to b (both included, n segments) on the straight domain
    // segment between them: the cuts inside a triangle chart.
    auto cut_ids = [&](int a, const Vec2& da, int b, const Vec2& db, int n) {
      std::vector<int> ids(n + 1);
      ids[0] = a;
      ids[n] = b;
      for (int t = 1; t < n; ++t) ids[t] = domain_point(da + (db - da) * (double(t) / n), t, -1);
      return ids;
    };
    const bool ccw = param.chart_orientation[c] > 0;
    // One block: nu x nv quads between corners dom[0..3] of the domain (CCW
    // as the chart's corners), its side k's points given from its corner k;
    // inner points bilinear in the domain.
    auto fill_block = [&](const std::array<Vec2, 4>& dom, const std::array<std::vector<int>, 4>& side) {
      const int nu = static_cast<int>(side[0].size()) - 1, nv = static_cast<int>(side[1].size()) - 1;
      grid.assign(static_cast<size_t>(nu + 1) * (nv + 1), -1);
      auto at = [&](int i, int j) -> int& { return grid[static_cast<size_t>(j) * (nu + 1) + i]; };
      for (int t = 0; t <= nu; ++t) {
        at(t, 0) = side[0][t];
        at(nu - t, nv) = side[2][t];
      }
      for (int t = 0; t <= nv; ++t) {
        at(nu, t) = side[1][t];
        at(0, nv - t) = side[3][t];
      }
      for (int j = 1; j < nv; ++j)
        for (int i = 1; i < nu; ++i) {
          const double u = double(i) / nu, v = double(j) / nv;
          const Vec2 x = (1 - u) * (1 - v) * dom[0] + u * (1 - v) * dom[1] + u * v * dom[2] + (1 - u) * v * dom[3];
          at(i, j) = domain_point(x, i, j);
        }
      for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
          std::array<int, 4> q{at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)};
          if (!ccw) std::swap(q[1], q[3]);
          quads.push_back(q);
          quad_chart.push_back(static_cast<int>(c));
        }
    };
    if (flat < 0 && digon[0] < 0) {
      fill_block(corner_at, {side_ids(0), side_ids(1), side_ids(2), side_ids(3)});
      continue;
    }
    auto reversed = [](std::vector<int> v) {
      std::reverse(v.begin(), v.end());
      return v;
    };
    auto part = [](const std::vector<int>& v, int from, int to) {
      return std::vector<int>(v.begin() + from, v.begin() + to + 1);
    };
    // A triangle a, b, x with sides ab = P + R, bx = P + Q, xa = R + Q
    // (their points from a, b, x): blocks A = (a, v, centre, m_xa),
    // B = (v, b, m_bx, centre), X = (centre, m_bx, x, m_xa), P x Q, R x Q and
    // R x P quads; v, m_bx and m_xa are the points P from a, Q from b and R
    // from x, v at dv in the domain.
    auto fill_triangle = [&](const Vec2& da, const Vec2& dv, const Vec2& db, const Vec2& dx,
                             const std::vector<int>& ab, const std::vector<int>& bx, const std::vector<int>& xa,
                             int P, int R, int Q) {
      const Vec2 dmbx = db + (dx - db) * (double(Q) / (P + Q)), dmxa = dx + (da - dx) * (double(R) / (R + Q));
      // The centre: the mean of the three points where the cuts meet the
      // sides, inside the convex domain whatever the counts.
      const Vec2 dc = (dv + dmbx + dmxa) / 3.0;
      const int centre = domain_point(dc, -1, -1);
      const int mbx = bx[Q], mxa = xa[R];
      const std::vector<int> vc = cut_ids(ab[P], dv, centre, dc, Q);
      const std::vector<int> c_mxa = cut_ids(centre, dc, mxa, dmxa, P);
      const std::vector<int> c_mbx = cut_ids(centre, dc, mbx, dmbx, R);
      fill_block({da, dv, dc, dmxa}, {part(ab, 0, P), vc, c_mxa, part(xa, R, R + Q)});
      fill_block({dv, db, dmbx, dc}, {part(ab, P, P + R), part(bx, 0, Q), reversed(c_mbx), reversed(vc)});
      fill_block({dc, dmbx, dx, dmxa}, {c_mbx, part(bx, Q, P + Q), part(xa, 0, R), reversed(c_mxa)});
    };
    // The points of the sides from corner `from` to corner `to`, in order.
    auto chain_ids = [&](int from, int to) {
      std::vector<int> ids{node_point(ch.corners[from])};
      for (int k = from; k != to; k = (k + 1) & 3) {
        const std::vector<int> side = side_ids(k);
        ids.insert(ids.end(), side.begin() + 1, side.end());
      }
      return ids;
    };
    if (digon[0] >= 0) {
      // Triangles (r0, a, b) and (a, r1, b), a and b the cut's ends on A and B.
      const auto [r0, r1] = digon;
      const std::vector<int> side_a = chain_ids(r0, r1), side_b = chain_ids(r1, r0);
      const int na = static_cast<int>(side_a.size()) - 1, nb = static_cast<int>(side_b.size()) - 1;
      const auto [x1, y1, n_cut] = counts.digon_cut[c];
      const auto tri = digon_triangles(na, nb, counts.digon_cut[c]);
      const Vec2 du = corner_at[r0], dw = corner_at[r1];
      const std::vector<int> cut = cut_ids(side_a[x1], cut_on_a, side_b[nb - y1], cut_on_b, n_cut);
      auto point_on = [](const Vec2& p, const Vec2& q, int t, int n) { return p + (q - p) * (double(t) / n); };
      {
        const auto [P, R, Q] = tri[0];
        fill_triangle(du, point_on(du, cut_on_a, P, x1), cut_on_a, cut_on_b, part(side_a, 0, x1), cut,
                      part(side_b, nb - y1, nb), P, R, Q);
      }
      {
        const auto [P, R, Q] = tri[1];
        fill_triangle(cut_on_a, point_on(cut_on_a, dw, P, na - x1), dw, cut_on_b, part(side_a, x1, na),
                      part(side_b, 0, nb - y1), reversed(cut), P, R, Q);
      }
      continue;
    }
    // A triangle a, v, b, x with v flat: the triangle a, b, x whose spoke on
    // ab meets v.
    const int ka = (flat + 3) & 3, kv = flat, kb = (flat + 1) & 3, kx = (flat + 2) & 3;
    const std::vector<int> ab = chain_ids(ka, kb), bx = side_ids(kb), xa = side_ids(kx);
    const int P = static_cast<int>(side_ids(ka).size()) - 1, R = static_cast<int>(ab.size()) - 1 - P;
    fill_triangle(corner_at[ka], corner_at[kv], corner_at[kb], corner_at[kx], ab, bx, xa, P, R,
                  counts.corner_rows[c]);
  }

  // Refuse a broken result: repeated corners, an edge used twice in one
  // direction (non-manifold or misoriented), then vertex fans and chi.
  std::vector<std::pair<uint64_t, int>> directed;
  directed.reserve(quads.size() * 4);
  for (size_t qi = 0; qi < quads.size(); ++qi) {
    const auto& q = quads[qi];
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b)
        if (q[a] == q[b])
          fail("quad " + std::to_string(qi) + " of chart " + std::to_string(quad_chart[qi]) +
               " repeats a vertex");
    for (int a = 0; a < 4; ++a)
      directed.emplace_back((static_cast<uint64_t>(q[a]) << 32) | static_cast<uint32_t>(q[(a + 1) & 3]),
                            static_cast<int>(qi));
  }
  std::sort(directed.begin(), directed.end());
  for (size_t i = 1; i < directed.size(); ++i)
    if (directed[i].first == directed[i - 1].first)
      fail("quads " + std::to_string(directed[i - 1].second) + " and " +
           std::to_string(directed[i].second) + " (charts " +
           std::to_string(quad_chart[directed[i - 1].second]) + ", " +
           std::to_string(quad_chart[directed[i].second]) +
           ") use one edge in the same direction: non-manifold or misoriented");

  QuadResult out;
  out.smoothing = smooth(surface, qd, node_vertex, edge_points, quads, points, vertex_face,
                         options.smoothing, ctx);
  QuadMesh& qm = out.mesh;
  qm.reserve(points.size(), points.size() * 2, quads.size());
  std::vector<QuadMesh::VertexHandle> vh(points.size());
  for (size_t i = 0; i < points.size(); ++i) vh[i] = qm.add_vertex(to_om(surface.to_unit.to_input(points[i])));
  for (size_t qi = 0; qi < quads.size(); ++qi) {
    const auto& q = quads[qi];
    const auto f = qm.add_face(vh[q[0]], vh[q[1]], vh[q[2]], vh[q[3]]);
    if (!f.is_valid())
      fail("quad " + std::to_string(qi) + " of chart " + std::to_string(quad_chart[qi]) +
           " makes a non-manifold vertex");
  }
  for (auto v : qm.vertices()) {
    if (qm.is_isolated(v)) fail("output vertex " + std::to_string(v.idx()) + " has no quad");
    if (!qm.is_manifold(v)) fail("output vertex " + std::to_string(v.idx()) + " is not manifold");
  }
  const long chi_in = static_cast<long>(mesh.n_vertices()) - static_cast<long>(mesh.n_edges()) +
                      static_cast<long>(mesh.n_faces());
  const long chi_out = static_cast<long>(qm.n_vertices()) - static_cast<long>(qm.n_edges()) +
                       static_cast<long>(qm.n_faces());
  if (chi_in != chi_out)
    fail("the quad mesh has Euler characteristic " + std::to_string(chi_out) +
         ", the surface " + std::to_string(chi_in));
  out.vertex_face = std::move(vertex_face);
  out.quad_chart = std::move(quad_chart);
  ctx.progress(1.0, "done");
  return out;
}

}  // namespace wq
