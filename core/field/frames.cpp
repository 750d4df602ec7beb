#include "core/field/frames.h"

#include "core/field/geometry.h"

namespace wq {

namespace {
// |s_v - 1| above which a vertex is a cone (corner) for the frames.
constexpr double kConeScale = 0.2;
double reduce_quarter(double a) {  // to [0, pi/2)
  const double q = kPi / 2;
  a = std::fmod(a, q);
  if (a < 0) a += q;
  if (a >= q) a -= q;
  return a;
}
}  // namespace

void compute_matchings(const TriMesh& m, const TangentSpaces& ts, const std::vector<double>& psi,
                       EdgeFrames& fr) {
  fr.matching.assign(m.n_edges(), {0, 0});
  for (auto e : m.edges())
    for (int side = 0; side < 2; ++side) {
      auto h = m.halfedge_handle(e, side);
      int v = m.from_vertex_handle(h).idx();
      // psi_v relative to the edge direction, measured as the surface turns
      // (unscaled by s_v): psi_e and the reversal of e-hat are angles in the
      // edge's plane. Where s_v = 1 this is ALGORITHM.md §0's formula; at
      // corners (s_v far from 1, e.g. 2 at a square's corner) it keeps
      // "parallel or perpendicular to X[e]" geometric, which is what the
      // sizes' parity needs.
      double d = wrap_angle(psi[v] - ts.halfedge_angle[h.idx()]) / ts.angle_scale[v] -
                 fr.angle[e.idx()] - (side == 1 ? kPi : 0.0);
      fr.matching[e.idx()][side] = static_cast<int8_t>(mod4(static_cast<int>(std::lround(d / (kPi / 2)))));
    }
}

EdgeFrames compute_edge_frames(const TriMesh& m, const TangentSpaces& ts,
                               const std::vector<double>& psi, const FeatureSet& fs) {
  EdgeFrames fr;
  fr.angle.assign(m.n_edges(), 0.0);
  const double q = kPi / 2;
  for (auto e : m.edges()) {
    if (!fs.edge_is_feature.empty() && fs.edge_is_feature[e.idx()]) continue;  // X[e] along the feature
    auto h0 = m.halfedge_handle(e, 0), h1 = m.halfedge_handle(e, 1);
    int v0 = m.from_vertex_handle(h0).idx(), v1 = m.from_vertex_handle(h1).idx();
    // Each end's cross relative to e-hat, as the surface turns (unscaled).
    double a0 = wrap_angle(psi[v0] - ts.halfedge_angle[h0.idx()]) / ts.angle_scale[v0];
    double a1 = wrap_angle(psi[v1] - ts.halfedge_angle[h1.idx()]) / ts.angle_scale[v1] - kPi;
    // A cone vertex (s_v far from 1: corners) has no meaningful cross; the
    // other end decides alone.
    const bool cone0 = std::abs(ts.angle_scale[v0] - 1) > kConeScale;
    const bool cone1 = std::abs(ts.angle_scale[v1] - 1) > kConeScale;
    if (cone0 && !cone1) {
      fr.angle[e.idx()] = reduce_quarter(a1);
      continue;
    }
    if (cone1 && !cone0) {
      fr.angle[e.idx()] = reduce_quarter(a0);
      continue;
    }
    // Representative of a1 closest to a0 (mod pi/2), then the mean.
    double d = a1 - a0;
    d -= q * std::round(d / q);
    fr.angle[e.idx()] = reduce_quarter(a0 + 0.5 * d);
  }
  compute_matchings(m, ts, psi, fr);
  return fr;
}

Eigen::Vector3d edge_frame_x(const TriMesh& m, const EdgeFrames& fr, int e, int face) {
  auto h = m.halfedge_handle(TriMesh::EdgeHandle(e), 0);
  Eigen::Vector3d eh = halfedge_vector(m, h).normalized();
  Eigen::Vector3d n = face_normal(m, TriMesh::FaceHandle(face));
  const double a = fr.angle[e];
  return std::cos(a) * eh + std::sin(a) * n.cross(eh);
}

std::vector<uint8_t> consistent_parity(const TriMesh& m, const EdgeFrames& fr,
                                       const std::vector<uint8_t>& in_region) {
  const int ne = static_cast<int>(m.n_edges());
  std::vector<uint8_t> parity(ne, 0), seen(ne, 0);
  auto inside = [&](int e) { return in_region.empty() || in_region[e]; };
  std::vector<int> stack;
  for (int e0 = 0; e0 < ne; ++e0) {
    if (seen[e0] || !inside(e0)) continue;
    seen[e0] = 1;
    stack.push_back(e0);
    while (!stack.empty()) {
      int e = stack.back();
      stack.pop_back();
      for (int side = 0; side < 2; ++side) {
        auto h = m.halfedge_handle(TriMesh::EdgeHandle(e), side);
        auto v = m.from_vertex_handle(h);
        // X_v = R^kappa(v,e) X[e]: the parity of X_v relative to X[e].
        int pv = (parity[e] + fr.matching[e][side]) & 1;
        for (auto o : m.voh_range(v)) {
          int f = m.edge_handle(o).idx();
          if (seen[f] || !inside(f)) continue;
          int fside = m.halfedge_handle(TriMesh::EdgeHandle(f), 0) == o ? 0 : 1;
          parity[f] = static_cast<uint8_t>((pv + fr.matching[f][fside]) & 1);
          seen[f] = 1;
          stack.push_back(f);
        }
      }
    }
  }
  return parity;
}

}  // namespace wq
