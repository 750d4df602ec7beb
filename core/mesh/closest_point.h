#pragma once
// Exact closest-point queries against sets of triangles, segments or points
// through a bounding-volume hierarchy (OpenMesh has none). The report's
// distances, feature alignment and nearest-input-vertex lookups and the quad
// smoothing's projection onto the input use it.
#include <array>
#include <limits>
#include <vector>

#include <Eigen/Core>

namespace wq {

struct Box3 {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  void extend(const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void extend(const Box3& b) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
  Eigen::Vector3d center() const { return 0.5 * (lo + hi); }
  // Squared distance from q to the box (0 inside).
  double squared_distance(const Eigen::Vector3d& q) const {
    Eigen::Vector3d d = (lo - q).cwiseMax(q - hi).cwiseMax(0.0);
    return d.squaredNorm();
  }
};

// The point of triangle abc nearest to q.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& q, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c);
// The point of segment ab nearest to q.
Eigen::Vector3d closest_point_on_segment(const Eigen::Vector3d& q, const Eigen::Vector3d& a,
                                         const Eigen::Vector3d& b);

struct ClosestHit {
  int index = -1;  // primitive index, -1 when nothing lies within the search radius
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double distance = std::numeric_limits<double>::infinity();
};

// A BVH over n primitives of one kind: 1 (points), 2 (segments) or 3
// (triangles) corners each.
template <int Corners>
class ClosestPointTree {
 public:
  using Primitive = std::array<Eigen::Vector3d, Corners>;

  ClosestPointTree() = default;
  explicit ClosestPointTree(std::vector<Primitive> primitives);

  // The primitive nearest to q, searching within max_distance only.
  ClosestHit closest(const Eigen::Vector3d& q,
                     double max_distance = std::numeric_limits<double>::infinity()) const;

  size_t size() const { return prims_.size(); }
  bool empty() const { return prims_.empty(); }

 private:
  struct Node {
    Box3 box;
    int first = 0, count = 0;  // leaf: primitives order_[first, first+count)
    int left = -1, right = -1;  // inner: children
  };
  int build(int first, int count, std::vector<Eigen::Vector3d>& centers);
  Eigen::Vector3d closest_on(int prim, const Eigen::Vector3d& q) const;

  std::vector<Primitive> prims_;
  std::vector<Box3> prim_boxes_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

using TriangleTree = ClosestPointTree<3>;
using SegmentTree = ClosestPointTree<2>;
using PointTree = ClosestPointTree<1>;

extern template class ClosestPointTree<1>;
extern template class ClosestPointTree<2>;
extern template class ClosestPointTree<3>;

}  // namespace wq
