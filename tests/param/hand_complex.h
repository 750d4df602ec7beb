#pragma once
// Hand-built quasi-dual complexes on procedural meshes, for the param and
// quad tests: a flat rectangle cut into an array of rectangular charts along
// grid lines, and the cube with one chart per face. Vertices are found by
// position, so the builders do not depend on the primitives' numbering.
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <stdexcept>
#include <vector>

#include "core/field/fields.h"
#include "core/mesh/primitives.h"
#include "core/msc/quasi_dual.h"

namespace wq::testing {

struct HandCase {
  Surface surface;
  FieldResult fields;
  QuasiDualComplex complex;
};

// Per edge: psi_e and the (swapped) log sizes so that the cross holds the
// 3D direction x_dir(midpoint) with size mu along it and eta across
// (ALGORITHM.md §0 storage, psi_e in [0, pi/2)). `flip` re-picks the
// representative of some edges (psi + pi/2 with mu <-> eta) for gauge tests.
template <class XDir>
void set_frames(const TriMesh& mesh, FieldResult& fields, XDir x_dir, double mu, double eta,
                unsigned flip_seed = 0) {
  fields.frames.angle.assign(mesh.n_edges(), 0.0);
  fields.sizes.log_mu.assign(mesh.n_edges(), 0.0);
  fields.sizes.log_eta.assign(mesh.n_edges(), 0.0);
  std::mt19937 rng(flip_seed);
  for (auto e : mesh.edges()) {
    const auto h = e.halfedge(0);
    const Eigen::Vector3d a = to_eigen(mesh.point(h.from())), b = to_eigen(mesh.point(h.to()));
    const Eigen::Vector3d ehat = (b - a).normalized();
    const auto fh = h.is_boundary() ? h.opp().face() : h.face();
    Eigen::Vector3d p[3];
    int k = 0;
    for (auto v : fh.vertices()) p[k++] = to_eigen(mesh.point(v));
    const Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]).normalized();
    const Eigen::Vector3d x = x_dir(0.5 * (a + b), n);
    double ang = std::atan2(x.dot(n.cross(ehat)), x.dot(ehat));
    int q = static_cast<int>(std::floor(ang / (M_PI / 2) + 1e-9));
    double psi = ang - q * (M_PI / 2);
    if (psi < 0) psi = 0;
    if (flip_seed != 0 && (rng() & 1)) {
      // Another representative of the same cross: X' = R90 X, sizes swapped
      // (psi leaves [0, pi/2), which the formulas of §0 do not need).
      psi += M_PI / 2;
      ++q;
    }
    fields.frames.angle[e.idx()] = psi;
    const bool odd = (q % 2 + 2) % 2 == 1;
    fields.sizes.log_mu[e.idx()] = std::log(odd ? eta : mu);
    fields.sizes.log_eta[e.idx()] = std::log(odd ? mu : eta);
  }
}

inline int find_vertex(const TriMesh& mesh, const Eigen::Vector3d& p, double tol = 1e-9) {
  for (auto v : mesh.vertices())
    if ((to_eigen(mesh.point(v)) - p).norm() < tol) return v.idx();
  throw std::runtime_error("test: no vertex at the requested position");
}

// Vertices on the segment a-b, sorted from a to b.
inline std::vector<int> segment_path(const TriMesh& mesh, const Eigen::Vector3d& a,
                                     const Eigen::Vector3d& b, double tol = 1e-9) {
  const Eigen::Vector3d d = b - a;
  const double len2 = d.squaredNorm();
  std::vector<std::pair<double, int>> on;
  for (auto v : mesh.vertices()) {
    const Eigen::Vector3d p = to_eigen(mesh.point(v));
    const double t = (p - a).dot(d) / len2;
    if (t < -tol || t > 1 + tol) continue;
    if ((a + t * d - p).norm() < tol) on.emplace_back(t, v.idx());
  }
  std::sort(on.begin(), on.end());
  std::vector<int> out;
  for (auto& x : on) out.push_back(x.second);
  return out;
}

// The rectangle [0,sx] x [0,sy] as an nx x ny grid, cut into cx x cy
// rectangular charts along grid lines (nx % cx == 0, ny % cy == 0), with the
// cross along x (size mu) and y (size eta). jitter moves interior grid
// vertices that are on no chart side by up to jitter cell widths.
inline HandCase make_grid_case(int nx, int ny, double sx, double sy, int cx, int cy, double mu,
                               double eta, bool alternate = true, double jitter = 0.0,
                               unsigned seed = 1) {
  HandCase hc;
  TriMesh mesh = make_grid(nx, ny, sx, sy, alternate);
  const int gx = nx / cx, gy = ny / cy;
  const double hx = sx / nx, hy = sy / ny;
  if (jitter > 0) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-jitter, jitter);
    for (auto v : mesh.vertices()) {
      auto p = mesh.point(v);
      const int i = static_cast<int>(std::lround(p[0] / hx));
      const int j = static_cast<int>(std::lround(p[1] / hy));
      if (i % gx == 0 || j % gy == 0) continue;
      p[0] += u(rng) * hx;
      p[1] += u(rng) * hy;
      mesh.set_point(v, p);
    }
  }
  hc.surface = surface_as_is(std::move(mesh));
  const TriMesh& m = hc.surface.mesh;
  auto corner = [&](int I, int J) { return Eigen::Vector3d(I * sx / cx, J * sy / cy, 0); };
  QuasiDualComplex& qd = hc.complex;
  for (int J = 0; J <= cy; ++J)
    for (int I = 0; I <= cx; ++I) {
      QuasiDualNode n;
      n.vertex = find_vertex(m, corner(I, J));
      n.is_maximum = (I + J) % 2 == 0;
      qd.nodes.push_back(n);
    }
  auto node = [&](int I, int J) { return I + J * (cx + 1); };
  auto h_edge = [&](int I, int J) { return I + J * cx; };
  auto v_edge = [&](int I, int J) { return (cy + 1) * cx + I + J * (cx + 1); };
  for (int J = 0; J <= cy; ++J)
    for (int I = 0; I < cx; ++I) {
      QuasiDualEdge e;
      e.from = node(I, J);
      e.to = node(I + 1, J);
      e.vertices = segment_path(m, corner(I, J), corner(I + 1, J));
      e.on_feature = J == 0 || J == cy;
      qd.edges.push_back(e);
    }
  for (int J = 0; J < cy; ++J)
    for (int I = 0; I <= cx; ++I) {
      QuasiDualEdge e;
      e.from = node(I, J);
      e.to = node(I, J + 1);
      e.vertices = segment_path(m, corner(I, J), corner(I, J + 1));
      e.on_feature = I == 0 || I == cx;
      qd.edges.push_back(e);
    }
  qd.face_chart.assign(m.n_faces(), -1);
  for (int J = 0; J < cy; ++J)
    for (int I = 0; I < cx; ++I) {
      Chart c;
      c.corners = {node(I, J), node(I + 1, J), node(I + 1, J + 1), node(I, J + 1)};
      c.sides = {h_edge(I, J), v_edge(I + 1, J), h_edge(I, J + 1), v_edge(I, J)};
      c.reversed = {false, false, true, true};
      qd.charts.push_back(c);
    }
  for (auto f : m.faces()) {
    Eigen::Vector3d ctr = Eigen::Vector3d::Zero();
    for (auto v : f.vertices()) ctr += to_eigen(m.point(v)) / 3.0;
    const int I = std::min(cx - 1, static_cast<int>(ctr.x() / (sx / cx)));
    const int J = std::min(cy - 1, static_cast<int>(ctr.y() / (sy / cy)));
    const int c = I + J * cx;
    qd.charts[c].faces.push_back(f.idx());
    qd.face_chart[f.idx()] = c;
  }
  (void)gx;
  (void)gy;
  set_frames(
      m, hc.fields, [](const Eigen::Vector3d&, const Eigen::Vector3d&) {
        return Eigen::Vector3d(1, 0, 0);
      },
      mu, eta);
  return hc;
}

// The cube [-1/2,1/2]^3 (n x n grid per face), one chart per face, the 12
// cube edges as quasi-dual edges (on features), the 8 corners as nodes.
inline HandCase make_cube_case(int n, double size = 0.5) {
  HandCase hc;
  hc.surface = surface_as_is(make_cube(n, 1.0));
  const TriMesh& m = hc.surface.mesh;
  QuasiDualComplex& qd = hc.complex;
  std::map<std::array<int, 3>, int> node_at;
  for (int i = 0; i < 8; ++i) {
    const std::array<int, 3> s{(i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1};
    QuasiDualNode nd;
    nd.vertex = find_vertex(m, Eigen::Vector3d(0.5 * s[0], 0.5 * s[1], 0.5 * s[2]));
    nd.is_maximum = (s[0] * s[1] * s[2]) > 0;
    node_at[s] = static_cast<int>(qd.nodes.size());
    qd.nodes.push_back(nd);
  }
  auto pos = [&](int node) { return to_eigen(m.point(m.vertex_handle(qd.nodes[node].vertex))); };
  std::map<std::pair<int, int>, int> edge_of;
  auto edge_between = [&](int a, int b) {
    auto it = edge_of.find({std::min(a, b), std::max(a, b)});
    if (it != edge_of.end()) return it->second;
    QuasiDualEdge e;
    e.from = std::min(a, b);
    e.to = std::max(a, b);
    e.vertices = segment_path(m, pos(e.from), pos(e.to));
    e.on_feature = true;
    const int id = static_cast<int>(qd.edges.size());
    qd.edges.push_back(e);
    edge_of[{e.from, e.to}] = id;
    return id;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int sign = -1; sign <= 1; sign += 2) {
      Eigen::Vector3d nrm = Eigen::Vector3d::Zero();
      nrm[axis] = sign;
      Eigen::Vector3d u = Eigen::Vector3d::Zero();
      u[(axis + 1) % 3] = 1;
      const Eigen::Vector3d v = nrm.cross(u);
      Chart c;
      const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d p = 0.5 * (nrm + su[k] * u + sv[k] * v);
        c.corners[k] = node_at[{static_cast<int>(std::lround(2 * p.x())),
                                static_cast<int>(std::lround(2 * p.y())),
                                static_cast<int>(std::lround(2 * p.z()))}];
      }
      for (int k = 0; k < 4; ++k) {
        const int a = c.corners[k], b = c.corners[(k + 1) % 4];
        c.sides[k] = edge_between(a, b);
        c.reversed[k] = qd.edges[c.sides[k]].from != a;
      }
      qd.charts.push_back(c);
    }
  qd.face_chart.assign(m.n_faces(), -1);
  for (auto f : m.faces()) {
    Eigen::Vector3d ctr = Eigen::Vector3d::Zero();
    for (auto v : f.vertices()) ctr += to_eigen(m.point(v)) / 3.0;
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(ctr[a]) > std::abs(ctr[axis])) axis = a;
    const int c = 2 * axis + (ctr[axis] > 0 ? 1 : 0);
    qd.charts[c].faces.push_back(f.idx());
    qd.face_chart[f.idx()] = c;
  }
  // Cross along the cube's edges: on each face the first tangent axis.
  set_frames(
      m, hc.fields,
      [](const Eigen::Vector3d&, const Eigen::Vector3d& nrm) {
        int axis = 0;
        for (int a = 1; a < 3; ++a)
          if (std::abs(nrm[a]) > std::abs(nrm[axis])) axis = a;
        Eigen::Vector3d u = Eigen::Vector3d::Zero();
        u[(axis + 1) % 3] = 1;
        return u;
      },
      size, size);
  return hc;
}

}  // namespace wq::testing
