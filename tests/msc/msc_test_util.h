#pragma once
// Shared helpers of the quasi-dual tests: procedural meshes with an
// analytic wave, and a structural checker for the complex.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "core/common/context.h"
#include "core/common/errors.h"
#include "core/mesh/primitives.h"
#include "core/msc/quasi_dual.h"

namespace wq::test {

constexpr double kPi = 3.14159265358979323846;

// A torus whose vertices sit at (possibly jittered) parameters (u, v) in
// [0, 2pi)^2; the returned params are the ones actually used.
struct ParamMesh {
  TriMesh mesh;
  std::vector<Eigen::Vector2d> param;
};

inline ParamMesh make_param_torus(int n_major, int n_minor, double jitter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  ParamMesh pm;
  std::vector<Eigen::Vector3d> pts;
  const double R = 3.0, r = 1.0;
  const double hu = 2 * kPi / n_major, hv = 2 * kPi / n_minor;
  for (int i = 0; i < n_major; ++i)
    for (int j = 0; j < n_minor; ++j) {
      const double u = i * hu + jitter * hu * U(rng), v = j * hv + jitter * hv * U(rng);
      pm.param.emplace_back(u, v);
      const double rho = R + r * std::cos(v);
      pts.emplace_back(rho * std::cos(u), rho * std::sin(u), r * std::sin(v));
    }
  auto id = [&](int i, int j) { return (i % n_major) * n_minor + (j % n_minor); };
  std::vector<std::array<int, 3>> tris;
  for (int i = 0; i < n_major; ++i)
    for (int j = 0; j < n_minor; ++j) {
      tris.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      tris.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  pm.mesh = mesh_from_triangles(pts, tris);
  return pm;
}

inline WaveResult wave_from(const TriMesh& mesh, const std::function<Eigen::Vector4d(int)>& f) {
  WaveResult w;
  w.f.resize(mesh.n_vertices());
  for (size_t v = 0; v < mesh.n_vertices(); ++v) w.f[v] = f(static_cast<int>(v));
  w.vertex_residual.assign(mesh.n_vertices(), 0.0);
  return w;
}

// The wave's cc per vertex (the F of the complex).
inline std::vector<double> cc_of(const WaveResult& w) {
  std::vector<double> F(w.f.size());
  for (size_t v = 0; v < F.size(); ++v) F[v] = w.f[v][0];
  return F;
}

// A random low-frequency wave (16 cosine modes of the torus parameters,
// amplitudes falling with frequency) on a jittered torus, both from `seed`:
// searching seeds finds complexes with a given defect.
struct RandomTorusWave {
  ParamMesh torus;
  WaveResult wave;
};
inline RandomTorusWave random_torus_wave(int n_major, int n_minor, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  RandomTorusWave r{make_param_torus(n_major, n_minor, 0.2, seed), {}};
  double amplitude[4][4], phase[4][4];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) amplitude[i][j] = U(rng) / (1 + i + j), phase[i][j] = 3 * U(rng);
  const auto& param = r.torus.param;
  r.wave = wave_from(r.torus.mesh, [&](int v) {
    double f = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) f += amplitude[i][j] * std::cos(i * param[v][0] + j * param[v][1] + phase[i][j]);
    return Eigen::Vector4d(f, 0, 0, 0);
  });
  return r;
}

// The standing wave (cc, cs, sc, ss) of phases theta, phi.
inline Eigen::Vector4d standing(double theta, double phi) {
  return {std::cos(theta) * std::cos(phi), std::cos(theta) * std::sin(phi),
          std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi)};
}

// Features: every boundary edge, corners where the boundary turns by more
// than 45 degrees.
inline FieldResult boundary_features(const TriMesh& mesh) {
  FieldResult fr;
  auto& fs = fr.features;
  fs.edge_is_feature.assign(mesh.n_edges(), 0);
  fs.vertex_is_feature.assign(mesh.n_vertices(), 0);
  fs.vertex_is_corner.assign(mesh.n_vertices(), 0);
  for (auto eh : mesh.edges())
    if (mesh.is_boundary(eh)) {
      fs.edge_is_feature[eh.idx()] = 1;
      fs.vertex_is_feature[mesh.to_vertex_handle(mesh.halfedge_handle(eh, 0)).idx()] = 1;
      fs.vertex_is_feature[mesh.to_vertex_handle(mesh.halfedge_handle(eh, 1)).idx()] = 1;
    }
  for (auto vh : mesh.vertices()) {
    if (!mesh.is_boundary(vh)) continue;
    auto h = mesh.halfedge_handle(vh);  // outgoing boundary halfedge
    auto hin = mesh.prev_halfedge_handle(h);
    const Eigen::Vector3d a = to_eigen(mesh.calc_edge_vector(hin)).normalized();
    const Eigen::Vector3d b = to_eigen(mesh.calc_edge_vector(h)).normalized();
    if (std::acos(std::clamp(a.dot(b), -1.0, 1.0)) > kPi / 4) fs.vertex_is_corner[vh.idx()] = 1;
  }
  return fr;
}

// Structural invariants every complex must satisfy, valid charts or not.
inline void expect_consistent(const TriMesh& mesh, const QuasiDualComplex& q) {
  ASSERT_EQ(q.face_chart.size(), mesh.n_faces());
  std::vector<int> covered(mesh.n_faces(), 0);
  for (size_t c = 0; c < q.charts.size(); ++c)
    for (int f : q.charts[c].faces) {
      EXPECT_EQ(q.face_chart[f], static_cast<int>(c));
      ++covered[f];
    }
  for (const auto& region : q.invalid_regions)
    for (int f : region) {
      EXPECT_EQ(q.face_chart[f], -1);
      ++covered[f];
    }
  for (size_t f = 0; f < mesh.n_faces(); ++f) EXPECT_EQ(covered[f], 1) << "face " << f;
  EXPECT_EQ(q.invalid_regions.size(), q.invalid_reasons.size());
  std::vector<int> uses(q.edges.size(), 0);
  for (const Chart& ch : q.charts) {
    std::set<int> distinct(ch.corners.begin(), ch.corners.end());
    EXPECT_EQ(distinct.size(), 4u);
    for (int k = 0; k < 4; ++k) {
      ASSERT_GE(ch.sides[k], 0);
      ASSERT_LT(ch.sides[k], static_cast<int>(q.edges.size()));
      const QuasiDualEdge& e = q.edges[ch.sides[k]];
      ++uses[ch.sides[k]];
      const int a = ch.reversed[k] ? e.to : e.from, b = ch.reversed[k] ? e.from : e.to;
      EXPECT_EQ(a, ch.corners[k]);
      EXPECT_EQ(b, ch.corners[(k + 1) % 4]);
    }
  }
  for (size_t i = 0; i < q.edges.size(); ++i) {
    const QuasiDualEdge& e = q.edges[i];
    ASSERT_GE(e.vertices.size(), 2u);
    EXPECT_EQ(e.vertices.front(), q.nodes[e.from].vertex);
    EXPECT_EQ(e.vertices.back(), q.nodes[e.to].vertex);
    for (size_t k = 0; k + 1 < e.vertices.size(); ++k) {
      bool adjacent = false;
      for (auto w : mesh.vv_range(mesh.vertex_handle(e.vertices[k])))
        if (w.idx() == e.vertices[k + 1]) adjacent = true;
      EXPECT_TRUE(adjacent) << "edge " << i << " step " << k;
    }
    EXPECT_GE(uses[i], 1);
    EXPECT_LE(uses[i], 2);
  }
}

// Node valences (charts around each node).
inline std::vector<int> node_valence(const QuasiDualComplex& q) {
  std::vector<int> val(q.nodes.size(), 0);
  for (const Chart& ch : q.charts)
    for (int c : ch.corners) ++val[c];
  return val;
}

inline StageContext& quiet_context() {
  static StageContext ctx;
  return ctx;
}

}  // namespace wq::test
