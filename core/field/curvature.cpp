#include "core/field/curvature.h"

#include <algorithm>
#include <string>

#include <Eigen/Eigenvalues>

#include "core/common/errors.h"
#include "core/field/geometry.h"
#include "core/field/tangent_space.h"
#include "core/solve/sparse_solver.h"

namespace wq {

double normal_curvature(const CurvatureField& k, int v, double a) {
  double c = std::cos(a - k.max_dir_angle[v]);
  return k.k_max[v] * c * c + k.k_min[v] * (1 - c * c);
}

std::vector<Eigen::Matrix3d> curvature_tensors(const TriMesh& m, const FieldOptions& opt,
                                               const std::vector<uint8_t>& skip_edges) {
  const int nv = static_cast<int>(m.n_vertices());
  std::vector<Eigen::Matrix3d> out(nv, Eigen::Matrix3d::Zero());

  // Per edge: beta |e| e e^T (signed dihedral angle, positive when convex).
  std::vector<Eigen::Matrix3d> edge_tensor(m.n_edges(), Eigen::Matrix3d::Zero());
  for (auto e : m.edges()) {
    if (m.is_boundary(e) || (!skip_edges.empty() && skip_edges[e.idx()])) continue;
    auto h = m.halfedge_handle(e, 0);
    Eigen::Vector3d n0 = face_normal(m, m.face_handle(h));
    Eigen::Vector3d n1 = face_normal(m, m.face_handle(m.opposite_halfedge_handle(h)));
    Eigen::Vector3d d = halfedge_vector(m, h);
    double len = d.norm();
    if (len == 0) continue;
    d /= len;
    Eigen::Vector3d c = n0.cross(n1);
    double beta = std::atan2(c.norm(), n0.dot(n1));
    if (c.dot(d) < 0) beta = -beta;
    edge_tensor[e.idx()] = beta * len * d * d.transpose();
  }
  std::vector<double> face_areas(m.n_faces());
  for (auto f : m.faces()) face_areas[f.idx()] = face_area(m, f);

  // k-ring gathering with stamps, so each vertex costs its neighbourhood only.
  std::vector<int> vstamp(nv, -1), fstamp(m.n_faces(), -1);
  std::vector<int> ring;
  for (int v = 0; v < nv; ++v) {
    auto vh = TriMesh::VertexHandle(v);
    if (m.is_isolated(vh)) continue;
    ring.assign(1, v);
    vstamp[v] = v;
    size_t begin = 0;
    for (int r = 0; r < opt.curvature_rings; ++r) {
      size_t end = ring.size();
      for (size_t i = begin; i < end; ++i)
        for (auto w : m.vv_range(TriMesh::VertexHandle(ring[i])))
          if (vstamp[w.idx()] != v) {
            vstamp[w.idx()] = v;
            ring.push_back(w.idx());
          }
      begin = end;
    }
    // B_v is the faces with all three corners in the ring; each face takes
    // half the bending of each of its edges, so an edge counts once inside
    // B_v and half on its rim (|e cap B_v|). Counting rim edges whole made
    // k_max on a cylinder 17% too large.
    Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
    double area = 0;
    for (int u : ring)
      for (auto h : m.voh_range(TriMesh::VertexHandle(u))) {
        if (m.is_boundary(h)) continue;
        auto f = m.face_handle(h);
        if (fstamp[f.idx()] == v) continue;
        auto n = m.next_halfedge_handle(h);
        if (vstamp[m.to_vertex_handle(h).idx()] != v || vstamp[m.to_vertex_handle(n).idx()] != v)
          continue;
        fstamp[f.idx()] = v;
        area += face_areas[f.idx()];
        for (auto fh : m.fh_range(f)) c += 0.5 * edge_tensor[m.edge_handle(fh).idx()];
      }
    if (area > 0) out[v] = c / area;
  }
  return out;
}

HeatFlow heat_flow(const TriMesh& m, double length, const std::vector<uint8_t>& skip_edges) {
  const int nv = static_cast<int>(m.n_vertices());
  HeatFlow flow;
  flow.mass = vertex_areas(m);
  double mean_area = 0;
  for (double a : flow.mass) mean_area += a;
  mean_area = mean_area > 0 ? mean_area / nv : 1.0;
  for (double& a : flow.mass) a = std::max(a, 1e-9 * mean_area);
  const double t = length * length;
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(2 * m.n_edges() + nv);
  flow.edge_weight.assign(m.n_edges(), 0.0);
  flow.diagonal = flow.mass;
  for (auto e : m.edges()) {
    if (!skip_edges.empty() && skip_edges[e.idx()]) continue;
    const double w = t * std::max(cot_weight(m, e), 0.0);
    if (w == 0) continue;
    flow.edge_weight[e.idx()] = w;
    const int a = m.from_vertex_handle(m.halfedge_handle(e, 0)).idx();
    const int b = m.to_vertex_handle(m.halfedge_handle(e, 0)).idx();
    flow.diagonal[a] += w, flow.diagonal[b] += w;
    trip.emplace_back(a, b, -w);
    trip.emplace_back(b, a, -w);
  }
  for (int v = 0; v < nv; ++v) trip.emplace_back(v, v, flow.diagonal[v]);
  flow.matrix.resize(nv, nv);
  flow.matrix.setFromTriplets(trip.begin(), trip.end());
  return flow;
}

std::vector<Eigen::Matrix3d> smooth_tensors(const TriMesh& m, const std::vector<Eigen::Matrix3d>& tensors,
                                            double length, const std::vector<uint8_t>& skip_edges) {
  const int nv = static_cast<int>(m.n_vertices());
  if (tensors.size() != static_cast<size_t>(nv))
    throw InvalidInput("curvature smoothing: " + std::to_string(tensors.size()) + " tensors for " +
                       std::to_string(nv) + " vertices");
  if (!(length > 0) || nv == 0) return tensors;
  const HeatFlow flow = heat_flow(m, length, skip_edges);
  const std::vector<double>& mass = flow.mass;
  // The six components of the symmetric tensors, weighted by mass.
  static constexpr int kRow[6] = {0, 1, 2, 0, 0, 1}, kCol[6] = {0, 1, 2, 1, 2, 2};
  Eigen::MatrixXd rhs(nv, 6);
  for (int v = 0; v < nv; ++v)
    for (int c = 0; c < 6; ++c) rhs(v, c) = mass[v] * tensors[v](kRow[c], kCol[c]);
  SparseSolver solver;
  solver.factorize(flow.matrix, "curvature smoothing");
  const Eigen::MatrixXd x = solver.solve(rhs);
  std::vector<Eigen::Matrix3d> out(nv);
  for (int v = 0; v < nv; ++v) {
    Eigen::Matrix3d& c = out[v];
    for (int k = 0; k < 6; ++k) c(kRow[k], kCol[k]) = c(kCol[k], kRow[k]) = x(v, k);
  }
  return out;
}

void carry_tensors(std::vector<Eigen::Matrix3d>& tensors,
                   const std::vector<std::array<int, 2>>& split_ends) {
  for (const auto& ends : split_ends) {
    const int n = static_cast<int>(tensors.size());
    if (ends[0] < 0 || ends[0] >= n || ends[1] < 0 || ends[1] >= n)
      throw InvalidInput("carry_tensors: a split edge names a vertex without a tensor");
    tensors.push_back(0.5 * (tensors[ends[0]] + tensors[ends[1]]));
  }
}

CurvatureField curvature_from_tensors(const TriMesh& m, const TangentSpaces& ts,
                                      const std::vector<Eigen::Matrix3d>& tensors,
                                      const FieldOptions& opt) {
  const int nv = static_cast<int>(m.n_vertices());
  if (tensors.size() != static_cast<size_t>(nv))
    throw InvalidInput("curvature: " + std::to_string(tensors.size()) + " tensors for " +
                        std::to_string(nv) + " vertices");
  CurvatureField k;
  k.k_max.assign(nv, 0.0);
  k.k_min.assign(nv, 0.0);
  k.max_dir_angle.assign(nv, 0.0);
  k.confidence.assign(nv, 0.0);
  const auto normals = vertex_normals(m);
  for (int v = 0; v < nv; ++v) {
    auto vh = TriMesh::VertexHandle(v);
    if (m.is_isolated(vh)) continue;
    const Eigen::Matrix3d& c = tensors[v];
    // Restrict to the tangent plane of the vertex normal.
    const Eigen::Vector3d n = normals[v];
    Eigen::Vector3d t1 = halfedge_vector(m, m.halfedge_handle(vh));
    t1 -= t1.dot(n) * n;
    if (t1.squaredNorm() == 0) continue;
    t1.normalize();
    Eigen::Vector3d t2 = n.cross(t1);
    Eigen::Matrix2d c2;
    c2 << t1.dot(c * t1), t1.dot(c * t2), t2.dot(c * t1), t2.dot(c * t2);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(c2);
    Eigen::Vector2d lam = es.eigenvalues();
    int big = std::abs(lam[1]) >= std::abs(lam[0]) ? 1 : 0;
    // The eigenvector of the largest |lambda| is the minimum-curvature
    // direction and lambda approximates k_max (the normal-cycle swap).
    Eigen::Vector2d dmin = es.eigenvectors().col(big);
    Eigen::Vector3d dmax3 = n.cross(dmin[0] * t1 + dmin[1] * t2);
    k.k_max[v] = lam[big];
    k.k_min[v] = lam[1 - big];
    k.max_dir_angle[v] = tangent_angle(m, ts, v, dmax3);
    k.confidence[v] = std::abs(lam[1] - lam[0]) /
                      (std::abs(lam[0]) + std::abs(lam[1]) + opt.curvature_confidence_eps);
  }
  return k;
}

CurvatureField compute_curvature(const TriMesh& m, const TangentSpaces& ts, const FieldOptions& opt,
                                 const std::vector<uint8_t>& skip_edges) {
  return curvature_from_tensors(m, ts, curvature_tensors(m, opt, skip_edges), opt);
}

}  // namespace wq
