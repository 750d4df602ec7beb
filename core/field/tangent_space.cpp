#include "core/field/tangent_space.h"

#include "core/field/geometry.h"

namespace wq {

namespace {
// First outgoing halfedge of the CCW sweep: after the boundary gap at a
// boundary vertex, any one at an interior vertex.
TriMesh::HalfedgeHandle sweep_start(const TriMesh& m, TriMesh::VertexHandle v) {
  for (auto h : m.voh_range(v))
    if (m.is_boundary(h)) return ccw_outgoing(m, h);
  return m.halfedge_handle(v);
}
}  // namespace

double TangentSpaces::transport(int halfedge, const TriMesh& m) const {
  auto h = TriMesh::HalfedgeHandle(halfedge);
  return halfedge_angle[m.opposite_halfedge_handle(h).idx()] + kPi - halfedge_angle[halfedge];
}

TangentSpaces build_tangent_spaces(const TriMesh& m) {
  TangentSpaces ts;
  ts.halfedge_angle.assign(m.n_halfedges(), 0.0);
  ts.angle_scale.assign(m.n_vertices(), 1.0);
  for (auto v : m.vertices()) {
    if (m.is_isolated(v)) continue;
    const bool boundary = m.is_boundary(v);
    auto start = sweep_start(m, v);
    auto h = start;
    double sum = 0;
    do {
      ts.halfedge_angle[h.idx()] = sum;
      if (m.is_boundary(h)) break;  // the last one: the sweep closes at the gap
      sum += tip_angle(m, h);
      h = ccw_outgoing(m, h);
    } while (h != start);
    const double s = sum > 0 ? (boundary ? kPi : 2 * kPi) / sum : 1.0;
    ts.angle_scale[v.idx()] = s;
    for (auto o : m.voh_range(v)) ts.halfedge_angle[o.idx()] *= s;
  }
  return ts;
}

std::vector<Eigen::Vector3d> vertex_normals(const TriMesh& m) {
  std::vector<Eigen::Vector3d> n(m.n_vertices(), Eigen::Vector3d::Zero());
  for (auto f : m.faces()) {
    Eigen::Vector3d an = face_area_normal(m, f);
    for (auto v : m.fv_range(f)) n[v.idx()] += an;
  }
  for (auto& x : n) {
    double l = x.norm();
    x = l > 0 ? Eigen::Vector3d(x / l) : Eigen::Vector3d::UnitZ();
  }
  return n;
}

std::vector<double> vertex_areas(const TriMesh& m) {
  std::vector<double> a(m.n_vertices(), 0.0);
  for (auto f : m.faces()) {
    double t = face_area(m, f) / 3.0;
    for (auto v : m.fv_range(f)) a[v.idx()] += t;
  }
  return a;
}

double tangent_angle(const TriMesh& m, const TangentSpaces& ts, int vi, const Eigen::Vector3d& d) {
  auto v = TriMesh::VertexHandle(vi);
  if (m.is_isolated(v)) return 0.0;
  const double s = ts.angle_scale[vi];
  double best_angle = 0, best_miss = INFINITY;
  for (auto h : m.voh_range(v)) {
    if (m.is_boundary(h)) continue;
    auto f = m.face_handle(h);
    Eigen::Vector3d n = face_normal(m, f);
    Eigen::Vector3d a = halfedge_vector(m, h).normalized();
    Eigen::Vector3d dp = d - d.dot(n) * n;
    if (dp.squaredNorm() == 0) continue;
    double phi = std::atan2(a.cross(dp).dot(n), a.dot(dp));
    const double alpha = tip_angle(m, h);
    // Distance of phi outside [0, alpha]; 0 when the direction is in the wedge.
    double miss = phi < 0 ? -phi : (phi > alpha ? phi - alpha : 0.0);
    if (miss < best_miss) {
      best_miss = miss;
      double clamped = std::min(std::max(phi, 0.0), alpha);
      best_angle = ts.halfedge_angle[h.idx()] + s * clamped;
      if (miss == 0) break;
    }
  }
  return best_angle;
}

Eigen::Vector3d tangent_vector(const TriMesh& m, const TangentSpaces& ts, int vi, double angle) {
  auto v = TriMesh::VertexHandle(vi);
  if (m.is_isolated(v)) return Eigen::Vector3d::UnitX();
  const double s = ts.angle_scale[vi];
  const bool boundary = m.is_boundary(v);
  const double period = 2 * kPi;
  double a = std::fmod(angle, period);
  if (a < 0) a += period;
  TriMesh::HalfedgeHandle best;
  double best_phi = 0, best_miss = INFINITY;
  for (auto h : m.voh_range(v)) {
    if (m.is_boundary(h)) continue;
    const double alpha = tip_angle(m, h) * s;
    double phi = a - ts.halfedge_angle[h.idx()];
    if (!boundary && phi < 0) phi += period;
    double miss = phi < 0 ? -phi : (phi > alpha ? phi - alpha : 0.0);
    if (miss < best_miss) {
      best_miss = miss;
      best = h;
      best_phi = std::min(std::max(phi, 0.0), alpha) / s;
      if (miss == 0) break;
    }
  }
  if (!best.is_valid()) return Eigen::Vector3d::UnitX();
  Eigen::Vector3d n = face_normal(m, m.face_handle(best));
  Eigen::Vector3d e = halfedge_vector(m, best).normalized();
  return std::cos(best_phi) * e + std::sin(best_phi) * n.cross(e);
}

}  // namespace wq
