#include "core/mesh/closest_point.h"

#include <algorithm>
#include <numeric>

namespace wq {

Eigen::Vector3d closest_point_on_segment(const Eigen::Vector3d& q, const Eigen::Vector3d& a,
                                         const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0.0) return a;
  const double t = std::clamp((q - a).dot(ab) / len2, 0.0, 1.0);
  return a + t * ab;
}

// Region tests on the barycentric coordinates of the projection: vertex
// regions, then edge regions, then the face.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& q, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, aq = q - a;
  const double d1 = ab.dot(aq), d2 = ac.dot(aq);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bq = q - b;
  const double d3 = ab.dot(bq), d4 = ac.dot(bq);
  if (d3 >= 0 && d4 <= d3) return b;
  const Eigen::Vector3d cq = q - c;
  const double d5 = ab.dot(cq), d6 = ac.dot(cq);
  if (d6 >= 0 && d5 <= d6) return c;

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double denom = d1 - d3;
    return denom > 0 ? Eigen::Vector3d(a + (d1 / denom) * ab) : a;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double denom = d2 - d6;
    return denom > 0 ? Eigen::Vector3d(a + (d2 / denom) * ac) : a;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double denom = (d4 - d3) + (d5 - d6);
    return denom > 0 ? Eigen::Vector3d(b + ((d4 - d3) / denom) * (c - b)) : b;
  }
  const double sum = va + vb + vc;
  if (!(sum > 0)) {
    // Degenerate (zero-area) triangle: the nearest of its edges.
    Eigen::Vector3d best = closest_point_on_segment(q, a, b);
    for (auto p : {closest_point_on_segment(q, b, c), closest_point_on_segment(q, c, a)})
      if ((p - q).squaredNorm() < (best - q).squaredNorm()) best = p;
    return best;
  }
  return a + ab * (vb / sum) + ac * (vc / sum);
}

namespace {
constexpr int kLeafSize = 4;
}

template <int Corners>
ClosestPointTree<Corners>::ClosestPointTree(std::vector<Primitive> primitives)
    : prims_(std::move(primitives)) {
  const int n = static_cast<int>(prims_.size());
  prim_boxes_.resize(n);
  std::vector<Eigen::Vector3d> centers(n);
  for (int i = 0; i < n; ++i) {
    for (const auto& p : prims_[i]) prim_boxes_[i].extend(p);
    centers[i] = prim_boxes_[i].center();
  }
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0);
  if (n > 0) {
    nodes_.reserve(2 * (n / kLeafSize + 1));
    build(0, n, centers);
  }
}

// Median split along the longest axis of the centres' box.
template <int Corners>
int ClosestPointTree<Corners>::build(int first, int count, std::vector<Eigen::Vector3d>& centers) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Box3 box, cbox;
  for (int i = first; i < first + count; ++i) {
    box.extend(prim_boxes_[order_[i]]);
    cbox.extend(centers[order_[i]]);
  }
  nodes_[id].box = box;
  if (count <= kLeafSize) {
    nodes_[id].first = first;
    nodes_[id].count = count;
    return id;
  }
  int axis = 0;
  (cbox.hi - cbox.lo).maxCoeff(&axis);
  const int mid = first + count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                   [&](int a, int b) { return centers[a][axis] < centers[b][axis]; });
  const int left = build(first, mid - first, centers);
  const int right = build(mid, first + count - mid, centers);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

template <int Corners>
Eigen::Vector3d ClosestPointTree<Corners>::closest_on(int prim, const Eigen::Vector3d& q) const {
  const auto& p = prims_[prim];
  if constexpr (Corners == 1) {
    (void)q;
    return p[0];
  } else if constexpr (Corners == 2) {
    return closest_point_on_segment(q, p[0], p[1]);
  } else {
    return closest_point_on_triangle(q, p[0], p[1], p[2]);
  }
}

template <int Corners>
ClosestHit ClosestPointTree<Corners>::closest(const Eigen::Vector3d& q, double max_distance) const {
  ClosestHit hit;
  if (nodes_.empty()) return hit;
  double best2 = max_distance * max_distance;
  // Depth-first, nearer child first, pruning boxes farther than the best hit.
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (node.box.squared_distance(q) >= best2 && hit.index >= 0) continue;
    if (node.box.squared_distance(q) > best2) continue;
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const int prim = order_[i];
        if (prim_boxes_[prim].squared_distance(q) > best2) continue;
        const Eigen::Vector3d p = closest_on(prim, q);
        const double d2 = (p - q).squaredNorm();
        if (d2 < best2 || (hit.index < 0 && d2 <= best2)) {
          best2 = d2;
          hit.index = prim;
          hit.point = p;
        }
      }
      continue;
    }
    const double dl = nodes_[node.left].box.squared_distance(q);
    const double dr = nodes_[node.right].box.squared_distance(q);
    // Push the farther child first so the nearer one is searched first.
    if (dl < dr) {
      stack[top++] = node.right;
      stack[top++] = node.left;
    } else {
      stack[top++] = node.left;
      stack[top++] = node.right;
    }
  }
  if (hit.index >= 0) hit.distance = std::sqrt(best2);
  return hit;
}

template class ClosestPointTree<1>;
template class ClosestPointTree<2>;
template class ClosestPointTree<3>;

}  // namespace wq
