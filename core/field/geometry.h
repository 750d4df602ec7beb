#pragma once
// Small geometric helpers on TriMesh shared by the field steps.
#include <cmath>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/mesh/surface.h"

namespace wq {

inline constexpr double kPi = 3.14159265358979323846;

inline Eigen::Vector3d point(const TriMesh& m, TriMesh::VertexHandle v) {
  return to_eigen(m.point(v));
}
inline Eigen::Vector3d point(const TriMesh& m, int v) {
  return to_eigen(m.point(TriMesh::VertexHandle(v)));
}
// Vector of halfedge h (from -> to).
inline Eigen::Vector3d halfedge_vector(const TriMesh& m, TriMesh::HalfedgeHandle h) {
  return point(m, m.to_vertex_handle(h)) - point(m, m.from_vertex_handle(h));
}
// The three corners of face f in CCW order, starting at its halfedge's source.
inline void face_corners(const TriMesh& m, TriMesh::FaceHandle f, int out[3]) {
  auto h = m.halfedge_handle(f);
  for (int k = 0; k < 3; ++k) {
    out[k] = m.from_vertex_handle(h).idx();
    h = m.next_halfedge_handle(h);
  }
}
// Unnormalized face normal (twice the area).
inline Eigen::Vector3d face_area_normal(const TriMesh& m, TriMesh::FaceHandle f) {
  int c[3];
  face_corners(m, f, c);
  Eigen::Vector3d a = point(m, c[0]), b = point(m, c[1]), d = point(m, c[2]);
  return (b - a).cross(d - a);
}
inline Eigen::Vector3d face_normal(const TriMesh& m, TriMesh::FaceHandle f) {
  Eigen::Vector3d n = face_area_normal(m, f);
  double l = n.norm();
  return l > 0 ? Eigen::Vector3d(n / l) : Eigen::Vector3d::UnitZ();
}
inline double face_area(const TriMesh& m, TriMesh::FaceHandle f) {
  return 0.5 * face_area_normal(m, f).norm();
}
// Angle at the source of h inside face(h), between h and prev(h) reversed.
inline double tip_angle(const TriMesh& m, TriMesh::HalfedgeHandle h) {
  Eigen::Vector3d a = halfedge_vector(m, h);
  Eigen::Vector3d b = -halfedge_vector(m, m.prev_halfedge_handle(h));
  return std::atan2(a.cross(b).norm(), a.dot(b));
}
// The next outgoing halfedge counter-clockwise around its source.
inline TriMesh::HalfedgeHandle ccw_outgoing(const TriMesh& m, TriMesh::HalfedgeHandle h) {
  return m.opposite_halfedge_handle(m.prev_halfedge_handle(h));
}
// Cotangent of the angle opposite halfedge h in its face (0 for a boundary h).
inline double cot_opposite(const TriMesh& m, TriMesh::HalfedgeHandle h) {
  if (m.is_boundary(h)) return 0.0;
  auto hn = m.next_halfedge_handle(h);
  // The corner opposite h is the tip of next(h).
  Eigen::Vector3d o = point(m, m.to_vertex_handle(hn));
  Eigen::Vector3d a = point(m, m.to_vertex_handle(h)) - o;
  Eigen::Vector3d b = point(m, m.from_vertex_handle(h)) - o;
  double s = a.cross(b).norm();
  return s > 0 ? a.dot(b) / s : 0.0;
}
// Half the cotangent sum of edge e (Meyer 2002), the Laplacian weight.
inline double cot_weight(const TriMesh& m, TriMesh::EdgeHandle e) {
  return 0.5 * (cot_opposite(m, m.halfedge_handle(e, 0)) + cot_opposite(m, m.halfedge_handle(e, 1)));
}
inline double wrap_angle(double a) {  // to (-pi, pi]
  a = std::fmod(a, 2 * kPi);
  if (a <= -kPi) a += 2 * kPi;
  if (a > kPi) a -= 2 * kPi;
  return a;
}
inline int mod4(int k) { return ((k % 4) + 4) % 4; }

// tan(angle/2) of the angle between a and b, stable for small and large angles.
inline double half_angle_tan(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = a.cross(b).norm();
  const double d = a.norm() * b.norm() + a.dot(b);
  if (d <= 0) return 1e12;  // angle of pi: a degenerate corner
  return c / d;
}

// Mean-value weights of the one-ring of v (Floater 2003): w_vk for every
// neighbour k, over all faces around v.
inline void mean_value_weights(const TriMesh& mesh, int v, std::vector<std::pair<int, double>>& out) {
  out.clear();
  const auto vh = mesh.vertex_handle(v);
  const Eigen::Vector3d p = to_eigen(mesh.point(vh));
  for (auto h : mesh.voh_range(vh)) {
    const int k = h.to().idx();
    const Eigen::Vector3d d = to_eigen(mesh.point(h.to())) - p;
    const double len = d.norm();
    double w = 0;
    // The face left of v->k and the face left of k->v each hold one angle at v.
    if (!h.is_boundary()) {
      const Eigen::Vector3d q = to_eigen(mesh.point(h.next().to())) - p;
      w += half_angle_tan(d, q);
    }
    const auto o = h.opp();
    if (!o.is_boundary()) {
      const Eigen::Vector3d q = to_eigen(mesh.point(o.prev().from())) - p;
      w += half_angle_tan(d, q);
    }
    out.emplace_back(k, len > 0 ? w / len : 0.0);
  }
}

}  // namespace wq
