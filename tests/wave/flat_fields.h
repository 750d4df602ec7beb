#pragma once
// Hand-built fields on flat grids for the wave's analytic tests: a constant
// frame X at angle `frame_angle`, constant sizes, and the edge frames and
// matchings of ALGORITHM.md §0 computed from the parameter-plane geometry.
// A periodic grid is a flat torus: its edge lengths come from the unwrapped
// parameter coordinates, not from the 3D embedding OpenMesh holds.
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/field/features.h"
#include "core/field/fields.h"
#include "core/mesh/primitives.h"
#include "core/mesh/surface.h"

namespace wq::test {

struct FlatCase {
  TriMesh mesh;
  FieldResult fields;
  std::vector<Eigen::Vector2d> uv;   // parameter-plane position per vertex
  std::vector<double> edge_length;   // from the unwrapped parameter vectors
  double frame_angle = 0, mu = 0, eta = 0;
  double period_x = 0, period_y = 0;  // 0 unless periodic
};

inline int wrap_mod4(int k) { return ((k % 4) + 4) % 4; }

// The unwrapped parameter vector of halfedge h (from -> to).
inline Eigen::Vector2d parameter_vector(const FlatCase& c, OpenMesh::HalfedgeHandle h) {
  Eigen::Vector2d d = c.uv[c.mesh.to_vertex_handle(h).idx()] - c.uv[c.mesh.from_vertex_handle(h).idx()];
  if (c.period_x > 0) d.x() -= c.period_x * std::round(d.x() / c.period_x);
  if (c.period_y > 0) d.y() -= c.period_y * std::round(d.y() / c.period_y);
  return d;
}

// Fills tangents, cross field, edge frames, matchings and sizes for a
// constant frame (all vertex representatives X_v = X). Features: boundary
// edges and vertices; corners, polylines and feature tangents from
// finish_features (turning angle above 45°).
inline void fill_constant_fields(FlatCase& c) {
  TriMesh& m = c.mesh;
  FieldResult& f = c.fields;
  const size_t nv = m.n_vertices(), ne = m.n_edges(), nh = m.n_halfedges();
  f = FieldResult{};
  f.tangents.halfedge_angle.resize(nh);
  f.tangents.angle_scale.assign(nv, 1.0);  // flat: tip angles sum to 2pi (pi on straight boundary)
  for (size_t h = 0; h < nh; ++h) {
    const Eigen::Vector2d d = parameter_vector(c, m.halfedge_handle(static_cast<int>(h)));
    f.tangents.halfedge_angle[h] = std::atan2(d.y(), d.x());
  }
  f.cross.vertex_angle.assign(nv, c.frame_angle);
  f.frames.angle.resize(ne);
  f.frames.matching.resize(ne);
  f.sizes.log_mu.resize(ne);
  f.sizes.log_eta.resize(ne);
  f.features.edge_is_feature.assign(ne, 0);
  c.edge_length.resize(ne);
  for (size_t e = 0; e < ne; ++e) {
    const auto eh = m.edge_handle(static_cast<int>(e));
    const auto h0 = m.halfedge_handle(eh, 0);
    const Eigen::Vector2d d = parameter_vector(c, h0);
    c.edge_length[e] = d.norm();
    const double edge_angle = std::atan2(d.y(), d.x());
    // psi_e in [0, pi/2): X[e] = R90^{-k} X, so odd k swaps the sizes.
    const double raw = c.frame_angle - edge_angle;
    const int k = static_cast<int>(std::floor(raw / (M_PI / 2) + 1e-12));
    f.frames.angle[e] = raw - k * (M_PI / 2);
    const bool odd = (k & 1) != 0;
    f.sizes.log_mu[e] = std::log(odd ? c.eta : c.mu);
    f.sizes.log_eta[e] = std::log(odd ? c.mu : c.eta);
    // kappa(v,e) = round((psi_v - angle of X[e] in T_v) / (pi/2)) (§0).
    const int v0 = m.from_vertex_handle(h0).idx();
    const int v1 = m.to_vertex_handle(h0).idx();
    const double at_v0 = f.tangents.halfedge_angle[h0.idx()] + f.frames.angle[e];
    const double at_v1 = f.tangents.halfedge_angle[m.opposite_halfedge_handle(h0).idx()] + M_PI +
                         f.frames.angle[e];
    f.frames.matching[e][0] = static_cast<int8_t>(
        wrap_mod4(static_cast<int>(std::lround((f.cross.vertex_angle[v0] - at_v0) / (M_PI / 2)))));
    f.frames.matching[e][1] = static_cast<int8_t>(
        wrap_mod4(static_cast<int>(std::lround((f.cross.vertex_angle[v1] - at_v1) / (M_PI / 2)))));
    if (m.is_boundary(eh)) f.features.edge_is_feature[e] = 1;
  }
  // Vertex flags, corners, polylines and feature tangents as the field
  // stage finds them from the feature edges.
  finish_features(m, f.tangents, {}, FieldOptions{}, f.features);
}

// nx x ny cells over [0,lx] x [0,ly]; `keep(i, j)` selects cells (L shapes).
template <typename Keep>
FlatCase make_flat_grid(int nx, int ny, double lx, double ly, double frame_angle, double mu, double eta,
                        Keep keep) {
  FlatCase c;
  c.frame_angle = frame_angle;
  c.mu = mu;
  c.eta = eta;
  std::vector<int> id((nx + 1) * (ny + 1), -1);
  std::vector<std::array<int, 3>> tris;
  std::vector<Eigen::Vector3d> points;
  auto vid = [&](int i, int j) {
    int& slot = id[j * (nx + 1) + i];
    if (slot < 0) {
      slot = static_cast<int>(points.size());
      const double x = lx * i / nx, y = ly * j / ny;
      points.emplace_back(x, y, 0.0);
      c.uv.emplace_back(x, y);
    }
    return slot;
  };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      if (!keep(i, j)) continue;
      const int a = vid(i, j), b = vid(i + 1, j), cc = vid(i + 1, j + 1), d = vid(i, j + 1);
      tris.push_back({a, b, cc});
      tris.push_back({a, cc, d});
    }
  c.mesh = mesh_from_triangles(points, tris);
  fill_constant_fields(c);
  return c;
}

inline FlatCase make_flat_square(int n, double frame_angle, double mu, double eta) {
  return make_flat_grid(n, n, 1.0, 1.0, frame_angle, mu, eta, [](int, int) { return true; });
}

// The flat torus [0,lx) x [0,ly) with opposite sides identified. OpenMesh
// holds it embedded as a round torus; only its connectivity is used.
inline FlatCase make_flat_torus(int nx, int ny, double lx, double ly, double frame_angle, double mu,
                                double eta) {
  FlatCase c;
  c.frame_angle = frame_angle;
  c.mu = mu;
  c.eta = eta;
  c.period_x = lx;
  c.period_y = ly;
  std::vector<Eigen::Vector3d> points;
  std::vector<std::array<int, 3>> tris;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double u = 2 * M_PI * i / nx, v = 2 * M_PI * j / ny;
      points.emplace_back((2 + std::cos(v)) * std::cos(u), (2 + std::cos(v)) * std::sin(u), std::sin(v));
      c.uv.emplace_back(lx * i / nx, ly * j / ny);
    }
  auto vid = [&](int i, int j) { return (j % ny) * nx + (i % nx); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      tris.push_back({vid(i, j), vid(i + 1, j), vid(i + 1, j + 1)});
      tris.push_back({vid(i, j), vid(i + 1, j + 1), vid(i, j + 1)});
    }
  c.mesh = mesh_from_triangles(points, tris);
  fill_constant_fields(c);
  return c;
}

// ALGORITHM.md §0 gauge test: add k_v pi/2 to every psi_v and m_e pi/2 to
// every psi_e (swapping mu and eta for odd m_e), and update the matchings
// kappa(v,e) = kappa + k_v - m_e. Works on any FieldResult.
inline void randomize_gauge(const TriMesh& m, FieldResult& f, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> quarter(0, 3);
  std::vector<int> kv(m.n_vertices());
  for (size_t v = 0; v < kv.size(); ++v) {
    kv[v] = quarter(rng);
    if (v < f.cross.vertex_angle.size()) f.cross.vertex_angle[v] += kv[v] * M_PI / 2;
  }
  for (size_t e = 0; e < m.n_edges(); ++e) {
    const int me = quarter(rng);
    f.frames.angle[e] += me * M_PI / 2;
    if (me & 1) std::swap(f.sizes.log_mu[e], f.sizes.log_eta[e]);
    const auto h0 = m.halfedge_handle(m.edge_handle(static_cast<int>(e)), 0);
    const int v0 = m.from_vertex_handle(h0).idx(), v1 = m.to_vertex_handle(h0).idx();
    f.frames.matching[e][0] = static_cast<int8_t>(wrap_mod4(f.frames.matching[e][0] + kv[v0] - me));
    f.frames.matching[e][1] = static_cast<int8_t>(wrap_mod4(f.frames.matching[e][1] + kv[v1] - me));
  }
}

// Strict local extrema of cc over the one-ring.
inline int count_extrema(const TriMesh& m, const std::vector<Eigen::Vector4d>& f) {
  int count = 0;
  for (auto vh : m.vertices()) {
    bool is_max = true, is_min = true;
    for (auto w : m.vv_range(vh)) {
      if (f[w.idx()][0] >= f[vh.idx()][0]) is_max = false;
      if (f[w.idx()][0] <= f[vh.idx()][0]) is_min = false;
    }
    if (is_max || is_min) ++count;
  }
  return count;
}

}  // namespace wq::test
