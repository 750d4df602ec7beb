#include "core/report/quad_metrics.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "core/report/statistics.h"

namespace wq {

namespace {
constexpr double kDeg = 180.0 / M_PI;
}

std::vector<Eigen::Vector3d> face_points(const QuadMesh& mesh, int face) {
  std::vector<Eigen::Vector3d> pts;
  for (auto v : mesh.fv_range(mesh.face_handle(face))) pts.push_back(to_eigen(mesh.point(v)));
  return pts;
}

std::vector<double> corner_angles_deg(const std::vector<Eigen::Vector3d>& polygon) {
  const size_t n = polygon.size();
  std::vector<double> angles(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d a = polygon[(i + 1) % n] - polygon[i];
    const Eigen::Vector3d b = polygon[(i + n - 1) % n] - polygon[i];
    const double la = a.norm(), lb = b.norm();
    if (la <= 0 || lb <= 0) continue;
    // atan2 of |a x b| and a.b stays accurate near 0 and 180 degrees.
    angles[i] = std::atan2(a.cross(b).norm(), a.dot(b)) * kDeg;
  }
  return angles;
}

std::vector<SingularVertex> find_singularities(const QuadMesh& mesh) {
  std::vector<SingularVertex> out;
  for (auto v : mesh.vertices()) {
    if (mesh.is_isolated(v)) continue;
    int valence = 0;
    for (auto e : v.edges()) {
      (void)e;
      ++valence;
    }
    SingularVertex s;
    s.vertex = v.idx();
    s.valence = valence;
    s.on_boundary = v.is_boundary();
    s.position = to_eigen(mesh.point(v));
    if (s.on_boundary) {
      // The corner angles this vertex has in its faces, summed.
      double sum = 0;
      for (auto h : v.outgoing_halfedges()) {
        if (h.is_boundary()) continue;
        const Eigen::Vector3d p = to_eigen(mesh.point(v));
        const Eigen::Vector3d a = to_eigen(mesh.point(h.to())) - p;
        const Eigen::Vector3d b = to_eigen(mesh.point(h.prev().from())) - p;
        if (a.norm() > 0 && b.norm() > 0) sum += std::atan2(a.cross(b).norm(), a.dot(b)) * kDeg;
      }
      s.regular_valence = 1 + std::max(1, static_cast<int>(std::lround(sum / 90.0)));
    } else {
      s.regular_valence = 4;
    }
    if (s.valence != s.regular_valence) out.push_back(s);
  }
  return out;
}

wavequad::v1::QuadReport measure_quads(const QuadMesh& mesh, const QuadMetricsOptions& options) {
  wavequad::v1::QuadReport r;
  std::vector<double> angles, jacobians, lengths;
  uint64_t quads = 0, others = 0, inverted = 0;
  for (auto f : mesh.faces()) {
    const auto pts = face_points(mesh, f.idx());
    const auto a = corner_angles_deg(pts);
    angles.insert(angles.end(), a.begin(), a.end());
    if (pts.size() == 4) {
      ++quads;
      const double sj = scaled_jacobian({pts[0], pts[1], pts[2], pts[3]});
      jacobians.push_back(sj);
      if (sj <= 0) ++inverted;
    } else {
      ++others;
    }
  }
  uint64_t boundary_edges = 0, used_vertices = 0;
  for (auto e : mesh.edges()) {
    lengths.push_back(mesh.calc_edge_length(e));
    if (e.is_boundary()) ++boundary_edges;
  }
  for (auto v : mesh.vertices())
    if (!mesh.is_isolated(v)) ++used_vertices;

  r.set_quads(quads);
  r.set_vertices(used_vertices);
  r.set_edges(mesh.n_edges());
  r.set_non_quad_faces(others);
  r.set_boundary_edges(boundary_edges);
  r.set_euler_characteristic(static_cast<int64_t>(used_vertices) - static_cast<int64_t>(mesh.n_edges()) +
                             static_cast<int64_t>(mesh.n_faces()));

  const int angle_bins = static_cast<int>(std::lround(180.0 / options.angle_bin_deg));
  *r.mutable_corner_angle_hist() = make_histogram(angles, 0.0, options.angle_bin_deg, angle_bins);
  double dev = 0;
  uint64_t near = 0;
  for (double a : angles) {
    dev += std::abs(a - 90.0);
    if (std::abs(a - 90.0) <= options.regular_band_deg) ++near;
  }
  if (!angles.empty()) {
    r.set_mean_abs_deviation_from_90(dev / static_cast<double>(angles.size()));
    r.set_share_within_10_of_90(static_cast<double>(near) / static_cast<double>(angles.size()));
  }
  *r.mutable_corner_angle() = summarize(angles);

  const int sj_bins = static_cast<int>(std::lround(2.0 / options.jacobian_bin));
  *r.mutable_scaled_jacobian_hist() = make_histogram(jacobians, -1.0, options.jacobian_bin, sj_bins);
  *r.mutable_scaled_jacobian() = summarize(jacobians);
  r.set_inverted_quads(inverted);

  *r.mutable_edge_length() = summarize(lengths);
  if (!lengths.empty() && r.edge_length().min() > 0)
    r.set_edge_length_ratio(r.edge_length().max() / r.edge_length().min());
  return r;
}

}  // namespace wq
