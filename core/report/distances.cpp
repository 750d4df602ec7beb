#include "core/report/distances.h"

#include <algorithm>
#include <cmath>

namespace wq {

std::vector<Eigen::Vector3d> sample_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                             const Eigen::Vector3d& c, int level) {
  level = std::max(level, 1);
  std::vector<Eigen::Vector3d> pts;
  pts.reserve((level + 1) * (level + 2) / 2);
  for (int i = 0; i <= level; ++i)
    for (int j = 0; i + j <= level; ++j) {
      const double u = double(i) / level, v = double(j) / level;
      pts.push_back(a + u * (b - a) + v * (c - a));
    }
  return pts;
}

std::vector<TriangleTree::Primitive> quad_triangles(const QuadMesh& quads) {
  std::vector<TriangleTree::Primitive> tris;
  tris.reserve(2 * quads.n_faces());
  for (auto f : quads.faces()) {
    std::vector<Eigen::Vector3d> p;
    for (auto v : f.vertices()) p.push_back(to_eigen(quads.point(v)));
    for (size_t k = 1; k + 1 < p.size(); ++k) tris.push_back({p[0], p[k], p[k + 1]});
  }
  return tris;
}

std::vector<TriangleTree::Primitive> mesh_triangles(const TriMesh& mesh) {
  std::vector<TriangleTree::Primitive> tris;
  tris.reserve(mesh.n_faces());
  for (auto f : mesh.faces()) {
    TriangleTree::Primitive t;
    int k = 0;
    for (auto v : f.vertices()) t[k++] = to_eigen(mesh.point(v));
    tris.push_back(t);
  }
  return tris;
}

double bbox_diagonal(const TriMesh& mesh) {
  Box3 box;
  for (auto v : mesh.vertices())
    if (!mesh.is_isolated(v)) box.extend(to_eigen(mesh.point(v)));
  return box.lo.allFinite() ? (box.hi - box.lo).norm() : 0.0;
}

namespace {

struct OneSided {
  uint64_t samples = 0;
  double max = 0, sum = 0, sum2 = 0;
  Eigen::Vector3d max_at = Eigen::Vector3d::Zero();
  void add(double d, const Eigen::Vector3d& at) {
    if (samples == 0 || d > max) max = d, max_at = at;
    ++samples;
    sum += d;
    sum2 += d * d;
  }
  double mean() const { return samples ? sum / double(samples) : 0.0; }
  double rms() const { return samples ? std::sqrt(sum2 / double(samples)) : 0.0; }
};

// Distances from samples of `from` to the triangles in `to`.
OneSided sampled_distance(const std::vector<TriangleTree::Primitive>& from, const TriangleTree& to,
                          const DistanceOptions& options, double diagonal) {
  OneSided d;
  if (to.empty()) return d;
  const double spacing = options.max_sample_spacing * diagonal;
  for (const auto& t : from) {
    int level = options.triangle_sample_level;
    if (spacing > 0) {
      const double longest = std::max({(t[1] - t[0]).norm(), (t[2] - t[1]).norm(), (t[0] - t[2]).norm()});
      level = std::max(level, static_cast<int>(std::ceil(longest / spacing)));
    }
    level = std::min(level, options.max_sample_level);
    for (const auto& p : sample_triangle(t[0], t[1], t[2], level)) d.add(to.closest(p).distance, p);
  }
  return d;
}

}  // namespace

void set_point(wavequad::v1::Point3* p, const Eigen::Vector3d& x) {
  p->set_x(x.x());
  p->set_y(x.y());
  p->set_z(x.z());
}

wavequad::v1::DistanceReport measure_distances(const QuadMesh& quads, const TriMesh& input,
                                               const DistanceOptions& options, double diagonal) {
  if (diagonal <= 0) diagonal = bbox_diagonal(input);
  const auto qt = quad_triangles(quads);
  const auto it = mesh_triangles(input);
  const TriangleTree quad_tree(qt), input_tree(it);
  const OneSided q2i = sampled_distance(qt, input_tree, options, diagonal);
  const OneSided i2q = sampled_distance(it, quad_tree, options, diagonal);

  wavequad::v1::DistanceReport r;
  r.set_samples_on_quads(q2i.samples);
  r.set_samples_on_input(i2q.samples);
  r.set_quads_to_input_max(q2i.max);
  r.set_input_to_quads_max(i2q.max);
  r.set_hausdorff(std::max(q2i.max, i2q.max));
  r.set_quads_to_input_mean(q2i.mean());
  r.set_input_to_quads_mean(i2q.mean());
  r.set_quads_to_input_rms(q2i.rms());
  r.set_input_to_quads_rms(i2q.rms());
  r.set_bbox_diagonal(diagonal);
  if (q2i.samples > 0) set_point(r.mutable_quads_to_input_max_at(), q2i.max_at);
  if (i2q.samples > 0) set_point(r.mutable_input_to_quads_max_at(), i2q.max_at);
  if (diagonal > 0) {
    r.set_quads_to_input_max_relative(q2i.max / diagonal);
    r.set_input_to_quads_max_relative(i2q.max / diagonal);
    r.set_hausdorff_relative(r.hausdorff() / diagonal);
    r.set_quads_to_input_mean_relative(q2i.mean() / diagonal);
    r.set_input_to_quads_mean_relative(i2q.mean() / diagonal);
  }
  return r;
}

wavequad::v1::FeatureAlignmentReport measure_feature_alignment(
    const QuadMesh& quads, const std::vector<SegmentTree::Primitive>& feature_edges, double diagonal,
    const DistanceOptions& options) {
  wavequad::v1::FeatureAlignmentReport r;
  r.set_feature_edges(feature_edges.size());
  const double tol = options.feature_tolerance * diagonal;
  r.set_tolerance(tol);
  if (feature_edges.empty()) return r;

  std::vector<SegmentTree::Primitive> out_edges;
  out_edges.reserve(quads.n_edges());
  for (auto e : quads.edges())
    out_edges.push_back({to_eigen(quads.point(e.v0())), to_eigen(quads.point(e.v1()))});
  const SegmentTree tree(std::move(out_edges));

  const int k = std::max(options.feature_edge_samples, 2);
  double length = 0, max = 0, sum = 0;
  uint64_t samples = 0, covered = 0;
  for (const auto& s : feature_edges) {
    length += (s[1] - s[0]).norm();
    for (int i = 0; i < k; ++i) {
      const Eigen::Vector3d p = s[0] + (double(i) / (k - 1)) * (s[1] - s[0]);
      const double d = tree.empty() ? 0.0 : tree.closest(p).distance;
      max = std::max(max, d);
      sum += d;
      ++samples;
      if (d <= tol) ++covered;
    }
  }
  r.set_feature_length(length);
  r.set_samples(samples);
  r.set_max_distance(max);
  r.set_mean_distance(sum / double(samples));
  if (diagonal > 0) {
    r.set_max_distance_relative(max / diagonal);
    r.set_mean_distance_relative(sum / double(samples) / diagonal);
  }
  r.set_covered_share(double(covered) / double(samples));
  return r;
}

}  // namespace wq
