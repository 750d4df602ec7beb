// ALGORITHM.md §6.2: PL critical points from the sign changes around each
// vertex link, under the total order (F_i, i).
#include <vector>

#include "core/common/errors.h"
#include "core/msc/quasi_dual.h"

namespace wq {

PlCriticalCounts classify_pl_critical_points(const TriMesh& mesh, const std::vector<double>& F,
                                             std::vector<int>* per_vertex) {
  if (F.size() != mesh.n_vertices())
    throw InvalidInput("msc: " + std::to_string(F.size()) + " values for " +
                       std::to_string(mesh.n_vertices()) + " vertices");
  auto above = [&](int a, int b) { return F[a] != F[b] ? F[a] > F[b] : a > b; };
  PlCriticalCounts c;
  if (per_vertex) per_vertex->assign(mesh.n_vertices(), 0);
  std::vector<int> ring;
  for (auto vh : mesh.vertices()) {
    const int v = vh.idx();
    ring.clear();
    const bool boundary = mesh.is_boundary(vh);
    if (boundary) {
      // Start the walk at the boundary halfedge so the link is one path.
      auto h = mesh.halfedge_handle(vh);  // OpenMesh: the outgoing boundary halfedge
      auto start = h;
      do {
        ring.push_back(mesh.to_vertex_handle(h).idx());
        h = mesh.next_halfedge_handle(mesh.opposite_halfedge_handle(h));
      } while (h != start && ring.size() <= mesh.valence(vh));
    } else {
      for (auto w : mesh.vv_range(vh)) ring.push_back(w.idx());
    }
    if (ring.empty()) continue;
    int changes = 0;
    const size_t n = ring.size();
    const size_t m = boundary ? n - 1 : n;
    for (size_t i = 0; i < m; ++i)
      if (above(ring[i], v) != above(ring[(i + 1) % n], v)) ++changes;
    const bool up = above(ring[0], v);
    int kind = 0;
    if (!boundary) {
      if (changes == 0) {
        kind = up ? -1 : 1;
        (up ? c.minima : c.maxima)++;
      } else if (changes >= 4) {
        const int mult = changes / 2 - 1;
        kind = 1 + mult;
        ++c.saddles;
        c.saddle_multiplicity += mult;
      }
    } else {
      if (changes == 0) {
        kind = up ? -1 : 1;
        (up ? c.boundary_minima : c.boundary_maxima)++;
      } else if (changes >= 2) {
        const int mult = changes - 1;
        kind = 1 + mult;
        ++c.boundary_saddles;
        c.boundary_saddle_multiplicity += mult;
      }
    }
    if (per_vertex) (*per_vertex)[v] = kind;
  }
  return c;
}

}  // namespace wq
