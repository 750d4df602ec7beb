// Validation and repair (ALGORITHM.md §1). Everything works on flat arrays
// and sorted edge lists rather than a half-edge structure, because the input
// may be anything: non-manifold, inconsistently oriented, full of duplicates.

#include "core/mesh/validate.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include "core/common/errors.h"
#include "core/mesh/readers.h"

namespace wq {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Faces as one flat corner array; face f is corners[off[f] .. off[f+1]).
struct Faces {
  std::vector<int64_t> corners;
  std::vector<size_t> off{0};
  std::vector<int64_t> origin;  // face -> index in the caller's numbering
  size_t size() const { return off.size() - 1; }
  size_t degree(size_t f) const { return off[f + 1] - off[f]; }
  const int64_t* begin(size_t f) const { return corners.data() + off[f]; }
  void add(const int64_t* c, size_t n, int64_t from) {
    corners.insert(corners.end(), c, c + n);
    off.push_back(corners.size());
    origin.push_back(from);
  }
};

class UnionFind {
 public:
  explicit UnionFind(size_t n) : p_(n) { std::iota(p_.begin(), p_.end(), size_t(0)); }
  size_t find(size_t x) {
    while (p_[x] != x) {
      p_[x] = p_[p_[x]];
      x = p_[x];
    }
    return x;
  }
  // The smaller index becomes the root, so a root is its set's first member.
  void unite(size_t a, size_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (a < b)
      p_[b] = a;
    else
      p_[a] = b;
  }

 private:
  std::vector<size_t> p_;
};

// Newell normal (length = 2 * area for planar polygons).
Eigen::Vector3d newell(const std::vector<Eigen::Vector3d>& pts, const int64_t* c, size_t n) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) s += pts[c[i]].cross(pts[c[(i + 1) % n]]);
  return s;
}

double min_corner_angle(const std::vector<Eigen::Vector3d>& pts, const int64_t* c, size_t n) {
  if (n == 3) {
    // The smallest angle is opposite the shortest edge:
    // sin(min) = 2 * area / (product of the two longer edges), and min <= 60 deg.
    const Eigen::Vector3d &p = pts[c[0]], &q = pts[c[1]], &r = pts[c[2]];
    double l[3] = {(q - r).norm(), (r - p).norm(), (p - q).norm()};
    std::sort(l, l + 3);
    const double twice_area = (q - p).cross(r - p).norm();
    if (!(l[1] * l[2] > 0)) return 0;
    return std::asin(std::min(1.0, twice_area / (l[1] * l[2])));
  }
  double m = kPi;
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector3d a = pts[c[(i + n - 1) % n]] - pts[c[i]], b = pts[c[(i + 1) % n]] - pts[c[i]];
    m = std::min(m, std::atan2(a.cross(b).norm(), a.dot(b)));
  }
  return m;
}

// One use of an undirected edge lo < hi by a face, forward when the face runs lo -> hi.
struct EdgeUse {
  int32_t lo, hi;
  uint32_t face : 31;
  uint32_t forward : 1;
  bool operator<(const EdgeUse& o) const { return lo != o.lo ? lo < o.lo : hi != o.hi ? hi < o.hi : face < o.face; }
};

std::vector<EdgeUse> edge_uses(const Faces& F) {
  // Bucket by the lower vertex (counting sort), then sort each small bucket.
  int64_t max_v = -1;
  for (int64_t v : F.corners) max_v = std::max(max_v, v);
  std::vector<uint32_t> start(size_t(max_v + 2), 0);
  size_t total = 0;
  auto each = [&](auto&& fn) {
    for (size_t f = 0; f < F.size(); ++f) {
      const int64_t* c = F.begin(f);
      const size_t n = F.degree(f);
      for (size_t i = 0; i < n; ++i) {
        const int64_t a = c[i], b = c[(i + 1) % n];
        if (a != b) fn(a, b, uint32_t(f));  // a repeated index is no edge
      }
    }
  };
  each([&](int64_t a, int64_t b, uint32_t) { ++start[size_t(std::min(a, b)) + 1], ++total; });
  for (size_t v = 1; v < start.size(); ++v) start[v] += start[v - 1];
  std::vector<EdgeUse> uses(total);
  std::vector<uint32_t> fill(start.begin(), start.end() - 1);
  each([&](int64_t a, int64_t b, uint32_t f) {
    uses[fill[size_t(std::min(a, b))]++] = {int32_t(std::min(a, b)), int32_t(std::max(a, b)), f, a < b};
  });
  for (size_t v = 0; v + 1 < start.size(); ++v)
    if (start[v + 1] - start[v] > 1) std::sort(uses.begin() + start[v], uses.begin() + start[v + 1]);
  return uses;
}

// Calls fn(first, last) for each run of uses of the same edge.
template <class Fn>
void for_each_edge(const std::vector<EdgeUse>& uses, Fn fn) {
  for (size_t i = 0; i < uses.size();) {
    size_t j = i + 1;
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) ++j;
    fn(i, j);
    i = j;
  }
}

// Number of edge-connected fans of faces around each vertex (0 if unused).
std::vector<int> fans_per_vertex(const Faces& F, size_t nv) {
  // For every corner at v: (neighbour, face) for both neighbours, plus
  // (-1, face) so that faces without a proper edge at v still count.
  // Bucketed by v (counting sort); indices fit in 32 bits (checked by callers).
  struct Entry {
    int32_t w;
    uint32_t f;
  };
  std::vector<uint32_t> start(nv + 1, 0);
  auto each = [&](auto&& fn) {
    for (size_t f = 0; f < F.size(); ++f) {
      const int64_t* c = F.begin(f);
      const size_t n = F.degree(f);
      for (size_t i = 0; i < n; ++i) {
        const int64_t v = c[i], p = c[(i + n - 1) % n], q = c[(i + 1) % n];
        fn(v, Entry{-1, uint32_t(f)});
        if (p != v) fn(v, Entry{int32_t(p), uint32_t(f)});
        if (q != v) fn(v, Entry{int32_t(q), uint32_t(f)});
      }
    }
  };
  each([&](int64_t v, const Entry&) { ++start[size_t(v) + 1]; });
  for (size_t v = 1; v <= nv; ++v) start[v] += start[v - 1];
  std::vector<Entry> e(start[nv]);
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    each([&](int64_t v, const Entry& x) { e[fill[size_t(v)]++] = x; });
  }
  // Union-find over global face ids, reset after each vertex.
  std::vector<uint32_t> parent(F.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<int> fans(nv, 0);
  for (size_t v = 0; v < nv; ++v) {
    const auto b = e.begin() + start[v], end = e.begin() + start[v + 1];
    if (b == end) continue;
    std::sort(b, end, [](const Entry& x, const Entry& y) { return x.w != y.w ? x.w < y.w : x.f < y.f; });
    int groups = 0;
    auto k = b;
    for (; k != end && k->w == -1; ++k)
      if (k == b || k->f != (k - 1)->f) ++groups;  // distinct faces at v
    while (k != end) {
      auto m = k + 1;
      while (m != end && m->w == k->w) ++m;
      for (auto t = k + 1; t != m; ++t) {
        const uint32_t x = find(k->f), y = find(t->f);
        if (x != y) parent[x] = y, --groups;
      }
      k = m;
    }
    for (auto t = b; t != end; ++t) parent[t->f] = t->f;
    fans[v] = groups;
  }
  return fans;
}

// Topology and the edge findings of a face set whose indices are all valid.
Topology analyze(const std::vector<Eigen::Vector3d>& pts, const Faces& F, const RepairOptions& opt, MeshFindings* out,
                 std::vector<EdgeUse>* uses_out = nullptr) {
  Topology t;
  const size_t nv = pts.size();
  t.vertices = int64_t(nv);
  t.faces = int64_t(F.size());
  std::vector<char> used(nv, 0);
  UnionFind comp(nv);
  for (size_t f = 0; f < F.size(); ++f) {
    const int64_t* c = F.begin(f);
    for (size_t i = 0; i < F.degree(f); ++i) {
      used[c[i]] = 1;
      comp.unite(size_t(c[0]), size_t(c[i]));
    }
  }
  for (size_t v = 0; v < nv; ++v)
    if (used[v]) {
      ++t.used_vertices;
      if (comp.find(v) == v) ++t.components;
    }

  std::vector<EdgeUse> uses = edge_uses(F);
  UnionFind bloops(nv);
  std::vector<char> on_boundary(nv, 0);
  int64_t nm_edges = 0;
  std::vector<double> lengths;
  const double cos_sharp = std::cos(opt.sharp_angle_degrees * kPi / 180.0);
  std::vector<Eigen::Vector3d> normals;
  if (out) {
    normals.resize(F.size());
    for (size_t f = 0; f < F.size(); ++f) {
      Eigen::Vector3d n = newell(pts, F.begin(f), F.degree(f));
      double l = n.norm();
      normals[f] = (l > 0 && std::isfinite(l)) ? Eigen::Vector3d(n / l) : Eigen::Vector3d::Zero();
    }
    lengths.reserve(uses.size() / 2 + 1);
  }
  for_each_edge(uses, [&](size_t i, size_t j) {
    const EdgeUse& u = uses[i];
    ++t.edges;
    const size_t n = j - i;
    if (n == 1) {
      ++t.boundary_edges;
      bloops.unite(size_t(u.lo), size_t(u.hi));
      on_boundary[u.lo] = on_boundary[u.hi] = 1;
    }
    if (n > 2) ++nm_edges;
    if (!out) return;
    const double len = (pts[u.hi] - pts[u.lo]).norm();
    if (std::isfinite(len)) lengths.push_back(len);
    if (n > 2) out->non_manifold_edges.add(u.lo, u.hi, opt.max_listed);
    // A directed edge used k > 1 times counts k - 1 duplicates.
    size_t fwd = 0;
    for (size_t k = i; k < j; ++k) fwd += uses[k].forward;
    if (fwd > 1) out->duplicated_halfedges.add(u.lo, u.hi, opt.max_listed, int64_t(fwd) - 1);
    if (n - fwd > 1) out->duplicated_halfedges.add(u.hi, u.lo, opt.max_listed, int64_t(n - fwd) - 1);
    if (n == 2 && uses[i].face != uses[i + 1].face) {
      if (uses[i].forward == uses[i + 1].forward) out->inconsistent_orientation_edges.add(u.lo, u.hi, opt.max_listed);
      const Eigen::Vector3d& a = normals[uses[i].face];
      const Eigen::Vector3d& b = normals[uses[i + 1].face];
      if (a.squaredNorm() > 0 && b.squaredNorm() > 0) {
        // Consistently oriented neighbours have parallel normals on a flat
        // surface; with opposite traversal flip one so the angle is the dihedral.
        const double d = (uses[i].forward != uses[i + 1].forward) ? a.dot(b) : -a.dot(b);
        if (d < cos_sharp) ++out->sharp_edges;
      }
    }
  });
  for (size_t v = 0; v < nv; ++v)
    if (on_boundary[v] && bloops.find(v) == v) ++t.boundary_loops;

  const auto fans = fans_per_vertex(F, nv);
  int64_t nm_vertices = 0;
  for (size_t v = 0; v < nv; ++v)
    if (fans[v] > 1) {
      ++nm_vertices;
      if (out) out->non_manifold_vertices.add(int64_t(v), opt.max_listed);
    }
  t.euler_characteristic = t.used_vertices - t.edges + t.faces;
  t.manifold = nm_edges == 0 && nm_vertices == 0;
  if (t.manifold) t.genus = (2 * t.components - t.euler_characteristic - t.boundary_loops) / 2;

  if (out) out->edge_lengths = sample_stats(std::move(lengths));
  if (uses_out) *uses_out = std::move(uses);
  return t;
}

// Per-face orientation flips that make every manifold edge run opposite ways
// in its two faces. Returns false for a component that admits none
// (non-orientable); bad_component receives its lowest face.
bool orient(const Faces& F, std::vector<char>& flip, std::vector<int64_t>* bad_components, bool keep_majority,
            const std::vector<EdgeUse>* given_uses = nullptr) {
  const size_t nf = F.size();
  std::vector<EdgeUse> own;
  if (!given_uses) own = edge_uses(F);
  const std::vector<EdgeUse>& uses = given_uses ? *given_uses : own;
  // Adjacency over manifold edges as CSR: (other face, same direction).
  std::vector<uint32_t> start(nf + 1, 0);
  auto each_pair = [&](auto&& fn) {
    for_each_edge(uses, [&](size_t i, size_t j) {
      if (j - i != 2 || uses[i].face == uses[i + 1].face) return;
      const bool same = uses[i].forward == uses[i + 1].forward;
      fn(uses[i].face, uses[i + 1].face, same);
      fn(uses[i + 1].face, uses[i].face, same);
    });
  };
  each_pair([&](uint32_t f, uint32_t, bool) { ++start[f + 1]; });
  for (size_t f = 1; f <= nf; ++f) start[f] += start[f - 1];
  std::vector<std::pair<uint32_t, bool>> adj_list(start[nf]);
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    each_pair([&](uint32_t f, uint32_t g, bool same) { adj_list[fill[f]++] = {g, same}; });
  }
  flip.assign(nf, 0);
  std::vector<char> seen(nf, 0);
  std::vector<uint32_t> stack, members;
  bool ok = true;
  for (size_t s = 0; s < nf; ++s) {
    if (seen[s]) continue;
    seen[s] = 1;
    stack.assign(1, uint32_t(s));
    members.clear();
    bool good = true;
    while (!stack.empty()) {
      uint32_t f = stack.back();
      stack.pop_back();
      members.push_back(f);
      for (uint32_t a = start[f]; a < start[f + 1]; ++a) {
        const auto [g, same] = adj_list[a];
        const char want = char(flip[f] ^ (same ? 1 : 0));
        if (!seen[g]) {
          seen[g] = 1;
          flip[g] = want;
          stack.push_back(g);
        } else if (flip[g] != want) {
          good = false;
        }
      }
    }
    if (!good) {
      ok = false;
      if (bad_components) bad_components->push_back(int64_t(s));
    }
    if (keep_majority) {
      size_t flipped = 0;
      for (uint32_t f : members) flipped += flip[f];
      if (2 * flipped > members.size())
        for (uint32_t f : members) flip[f] ^= 1;
    }
  }
  return ok;
}

std::string list_indices(const Finding& f) {
  std::ostringstream o;
  for (size_t i = 0; i < f.first.size(); ++i) o << (i ? ", " : "") << f.first[i];
  if (f.count > int64_t(f.first.size())) o << ", ...";
  return o.str();
}
std::string list_edges(const EdgeFinding& f) {
  std::ostringstream o;
  for (size_t i = 0; i < f.first.size(); ++i)
    o << (i ? ", " : "") << "(" << f.first[i][0] << "," << f.first[i][1] << ")";
  if (f.count > int64_t(f.first.size())) o << ", ...";
  return o.str();
}

// Input vertices welded to the first vertex within tol of them (transitively);
// rep[v] is the lowest index of v's cluster. Non-finite points stay alone.
std::vector<int64_t> weld_clusters(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& lo, double tol) {
  const size_t n = pts.size();
  UnionFind uf(n);
  (void)lo;
  // Sweep along x: only points within tol in x can be within tol.
  std::vector<uint32_t> order;
  order.reserve(n);
  for (uint32_t i = 0; i < n; ++i)
    if (pts[i].allFinite()) order.push_back(i);
  std::sort(order.begin(), order.end(),
            [&](uint32_t a, uint32_t b) { return pts[a][0] != pts[b][0] ? pts[a][0] < pts[b][0] : a < b; });
  const double tol2 = tol * tol;
  for (size_t k = 0; k < order.size(); ++k) {
    const Eigen::Vector3d& p = pts[order[k]];
    for (size_t m = k + 1; m < order.size() && pts[order[m]][0] - p[0] <= tol; ++m)
      if ((pts[order[m]] - p).squaredNorm() <= tol2) uf.unite(order[k], order[m]);
  }
  std::vector<int64_t> rep(n);
  for (size_t i = 0; i < n; ++i) rep[i] = int64_t(uf.find(i));
  return rep;
}

struct Prepared {
  MeshFindings findings;
  Faces valid;                // input faces whose indices are all in range
  std::vector<int64_t> weld;  // input vertex -> cluster representative
};

Prepared run_validation(const PolygonSoup& soup, const RepairOptions& opt) {
  // The edge and fan tables use 32-bit indices.
  detail::check_limit(soup.points.size(), INT32_MAX, "vertices", "32-bit index range");
  detail::check_limit(soup.polygons.size(), INT32_MAX, "faces", "32-bit index range");
  Prepared P;
  MeshFindings& m = P.findings;
  m.sharp_angle_degrees = opt.sharp_angle_degrees;
  const auto& pts = soup.points;
  const size_t nv = pts.size();
  const auto nvi = int64_t(nv);

  // The bounding box (and so every relative tolerance) is that of the
  // vertices faces use; stray unreferenced points must not shrink tolerances.
  std::vector<char> in_face(nv, 0);
  bool any_referenced = false;
  for (const auto& p : soup.polygons)
    for (int64_t i : p)
      if (i >= 0 && i < nvi) in_face[size_t(i)] = 1, any_referenced = true;
  bool any_finite = false;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(HUGE_VAL), hi = Eigen::Vector3d::Constant(-HUGE_VAL);
  for (size_t v = 0; v < nv; ++v) {
    if (!pts[v].allFinite()) {
      m.nonfinite_vertices.add(int64_t(v), opt.max_listed);
      continue;
    }
    if (any_referenced && !in_face[v]) continue;
    any_finite = true;
    lo = lo.cwiseMin(pts[v]);
    hi = hi.cwiseMax(pts[v]);
  }
  if (any_finite) {
    m.bbox_min = lo;
    m.bbox_max = hi;
    m.bbox_diagonal = (hi - lo).norm();
  }
  const double B = m.bbox_diagonal;

  // Per-face checks on the faces whose indices are valid.
  std::vector<char> referenced(nv, 0);
  for (size_t f = 0; f < soup.polygons.size(); ++f) {
    const auto& p = soup.polygons[f];
    bool in_range = true;
    for (int64_t i : p)
      if (i < 0 || i >= nvi) in_range = false;
    if (!in_range) {
      m.out_of_range_faces.add(int64_t(f), opt.max_listed);
      continue;
    }
    for (int64_t i : p) referenced[i] = 1;
    P.valid.add(p.data(), p.size(), int64_t(f));
    if (p.size() != 3) ++m.polygons_not_triangles;
    if (p.size() >= 3) m.triangles_after_triangulation += int64_t(p.size()) - 2;
    if (p.size() < 3) {
      m.too_few_corner_faces.add(int64_t(f), opt.max_listed);
      continue;
    }
    bool repeated = false;
    if (p.size() <= 16) {
      for (size_t a = 0; a < p.size() && !repeated; ++a)
        for (size_t b = a + 1; b < p.size(); ++b) repeated = repeated || p[a] == p[b];
    } else {
      std::vector<int64_t> s(p);
      std::sort(s.begin(), s.end());
      repeated = std::adjacent_find(s.begin(), s.end()) != s.end();
    }
    if (repeated) {
      m.repeated_index_faces.add(int64_t(f), opt.max_listed);
      continue;
    }
    bool finite = true;
    for (int64_t i : p) finite = finite && pts[i].allFinite();
    if (!finite) continue;
    const double area = 0.5 * newell(pts, p.data(), p.size()).norm();
    if (area < opt.zero_area_tolerance * B * B || B == 0) {
      m.zero_area_faces.add(int64_t(f), opt.max_listed);
    } else if (min_corner_angle(pts, p.data(), p.size()) < opt.sliver_min_angle) {
      m.sliver_faces.add(int64_t(f), opt.max_listed);
    }
  }
  for (size_t v = 0; v < nv; ++v)
    if (!referenced[v]) m.unreferenced_vertices.add(int64_t(v), opt.max_listed);

  // Duplicate faces: same vertex set as an earlier face. Sort by a hash of
  // the sorted corners, then compare within runs of equal hashes.
  {
    const Faces& F = P.valid;
    std::vector<int64_t> sorted(F.corners);
    std::vector<std::pair<uint64_t, uint32_t>> keys(F.size());
    for (size_t f = 0; f < F.size(); ++f) {
      std::sort(sorted.begin() + F.off[f], sorted.begin() + F.off[f + 1]);
      uint64_t h = 1469598103934665603ULL ^ F.degree(f);
      for (size_t k = F.off[f]; k < F.off[f + 1]; ++k) h = (h ^ uint64_t(sorted[k])) * 1099511628211ULL;
      keys[f] = {h, uint32_t(f)};
    }
    std::sort(keys.begin(), keys.end());
    auto same = [&](uint32_t a, uint32_t b) {
      return F.degree(a) == F.degree(b) &&
             std::equal(sorted.begin() + F.off[a], sorted.begin() + F.off[a + 1], sorted.begin() + F.off[b]);
    };
    std::vector<int64_t> dups;
    for (size_t i = 0; i < keys.size();) {
      size_t j = i + 1;
      while (j < keys.size() && keys[j].first == keys[i].first) ++j;
      for (size_t k = i + 1; k < j; ++k)
        for (size_t l = i; l < k; ++l)
          if (same(keys[l].second, keys[k].second)) {
            dups.push_back(F.origin[keys[k].second]);
            break;
          }
      i = j;
    }
    std::sort(dups.begin(), dups.end());
    for (int64_t f : dups) m.duplicate_faces.add(f, opt.max_listed);
  }

  // Bit-identical positions, and positions within the weld tolerance.
  {
    // Equal coordinates (so -0 equals 0); NaN equals nothing.
    std::vector<uint32_t> order;
    order.reserve(nv);
    for (uint32_t v = 0; v < nv; ++v)
      if (pts[v].allFinite()) order.push_back(v);
    auto value_less = [&](uint32_t a, uint32_t b) {
      const Eigen::Vector3d &p = pts[a], &q = pts[b];
      if (p[0] != q[0]) return p[0] < q[0];
      if (p[1] != q[1]) return p[1] < q[1];
      if (p[2] != q[2]) return p[2] < q[2];
      return a < b;
    };
    std::sort(order.begin(), order.end(), value_less);
    std::vector<int64_t> dups;
    for (size_t k = 1; k < order.size(); ++k)
      if (pts[order[k]] == pts[order[k - 1]]) dups.push_back(order[k]);
    std::sort(dups.begin(), dups.end());
    for (int64_t v : dups) m.duplicate_positions.add(v, opt.max_listed);
    P.weld = weld_clusters(pts, lo, opt.weld_tolerance * B);
    for (size_t v = 0; v < nv; ++v)
      if (P.weld[v] != int64_t(v)) m.near_duplicate_vertices.add(int64_t(v), opt.max_listed);
  }

  std::vector<EdgeUse> uses;
  m.input = analyze(pts, P.valid, opt, &m, &uses);
  m.input.faces = int64_t(soup.polygons.size());
  std::vector<char> flip;
  std::vector<int64_t> bad;
  orient(P.valid, flip, &bad, false, &uses);
  for (int64_t f : bad) m.non_orientable_components.add(P.valid.origin[size_t(f)], opt.max_listed);
  return P;
}

}  // namespace

std::vector<MeshFindings::Item> MeshFindings::items() const {
  std::vector<Item> v;
  auto one = [&](const char* kind, const char* what, const Finding& f) {
    v.push_back({kind, what, f.count, f.first, false});
  };
  auto pairs = [&](const char* kind, const char* what, const EdgeFinding& f) {
    Item it{kind, what, f.count, {}, true};
    for (const auto& e : f.first) it.examples.insert(it.examples.end(), e.begin(), e.end());
    v.push_back(std::move(it));
  };
  one("nonfinite_vertex", "NaN/Inf vertices", nonfinite_vertices);
  one("out_of_range_index", "faces with out-of-range indices", out_of_range_faces);
  one("too_few_corners", "faces with fewer than 3 corners", too_few_corner_faces);
  one("repeated_index_face", "faces with repeated indices", repeated_index_faces);
  one("zero_area_face", "zero-area faces", zero_area_faces);
  one("sliver_face", "sliver faces", sliver_faces);
  one("duplicate_face", "duplicate faces", duplicate_faces);
  one("duplicate_vertex", "duplicate vertex positions", duplicate_positions);
  one("near_duplicate_vertex", "vertices within the weld tolerance of another", near_duplicate_vertices);
  one("unreferenced_vertex", "unreferenced vertices", unreferenced_vertices);
  pairs("non_manifold_edge", "non-manifold edges", non_manifold_edges);
  one("non_manifold_vertex", "non-manifold vertices", non_manifold_vertices);
  pairs("duplicated_halfedge", "duplicated directed half-edges", duplicated_halfedges);
  pairs("inconsistent_orientation", "inconsistently oriented edges", inconsistent_orientation_edges);
  one("non_orientable_component", "non-orientable components (first face)", non_orientable_components);
  return v;
}

bool MeshFindings::clean() const {
  for (const Item& it : items())
    if (it.count) return false;
  return true;
}

std::string MeshFindings::summary() const {
  std::ostringstream o;
  auto topo = [&](const char* label, const Topology& t) {
    o << label << ": V=" << t.vertices << " (used " << t.used_vertices << ") F=" << t.faces << " E=" << t.edges
      << " components=" << t.components << " boundary loops=" << t.boundary_loops << " (edges " << t.boundary_edges
      << ") chi=" << t.euler_characteristic << " genus=";
    if (t.genus)
      o << *t.genus;
    else
      o << "n/a (non-manifold)";
    o << "\n";
  };
  topo("input", input);
  o << "bounding box: [" << bbox_min.transpose() << "] .. [" << bbox_max.transpose() << "], diagonal " << bbox_diagonal
    << "\n";
  o << "edge lengths: min " << edge_lengths.min << " mean " << edge_lengths.mean << " median " << edge_lengths.median
    << " max " << edge_lengths.max << "\n";
  o << "sharp edges (> " << sharp_angle_degrees << " deg): " << sharp_edges << "\n";
  if (polygons_not_triangles) o << "polygons (not triangles): " << polygons_not_triangles << "\n";
  bool any = false;
  for (const Item& it : items()) {
    if (!it.count) continue;
    any = true;
    o << it.what << ": " << it.count << " [";
    const size_t step = it.edges ? 2 : 1;
    for (size_t i = 0; i < it.examples.size(); i += step) {
      o << (i ? ", " : "");
      if (it.edges)
        o << "(" << it.examples[i] << "," << it.examples[i + 1] << ")";
      else
        o << it.examples[i];
    }
    o << (size_t(it.count) * step > it.examples.size() ? ", ...]\n" : "]\n");
  }
  if (!any) o << "findings: none\n";
  if (repaired) {
    for (const auto& r : repairs) o << "repaired: " << r.detail << "\n";
    topo("repaired", result);
  }
  return o.str();
}

MeshFindings validate(const PolygonSoup& soup, const RepairOptions& opt) { return run_validation(soup, opt).findings; }

Surface prepare_surface(const PolygonSoup& soup, const RepairOptions& opt, MeshFindings* findings_out) {
  detail::check_limit(soup.points.size(), opt.limits.max_vertices, "vertices", "max_vertices");
  detail::check_limit(soup.polygons.size(), opt.limits.max_faces, "faces", "max_faces");
  Prepared P = run_validation(soup, opt);
  MeshFindings& m = P.findings;
  const auto& pts = soup.points;
  const size_t nv = pts.size();
  auto refuse = [&](const std::string& msg) {
    if (findings_out) *findings_out = m;
    throw InvalidInput(msg);
  };

  // What cannot be repaired without guessing.
  if (m.out_of_range_faces.count)
    refuse(std::to_string(m.out_of_range_faces.count) + " faces use vertex indices outside 0.." +
           std::to_string(int64_t(nv) - 1) + " (faces " + list_indices(m.out_of_range_faces) + ")");
  {
    Finding used_nonfinite;
    for (size_t f = 0; f < P.valid.size(); ++f)
      for (size_t k = 0; k < P.valid.degree(f); ++k) {
        const int64_t v = P.valid.begin(f)[k];
        if (!pts[v].allFinite() && (used_nonfinite.first.empty() || used_nonfinite.first.back() != v))
          used_nonfinite.add(v, opt.max_listed);
      }
    if (used_nonfinite.count)
      refuse("faces use vertices with NaN or infinite coordinates (vertices " + list_indices(used_nonfinite) + ")");
  }
  const double B = m.bbox_diagonal;
  if (!(B > 0) || !std::isfinite(B)) refuse("the mesh has no extent (all referenced vertices coincide, or none)");

  // Triangulate (quads along the shorter diagonal, larger polygons as fans)
  // on welded indices, dropping what is degenerate.
  std::vector<std::array<int64_t, 3>> tris;
  std::vector<int64_t> tri_face;  // triangle -> input face
  tris.reserve(size_t(m.triangles_after_triangulation));
  tri_face.reserve(size_t(m.triangles_after_triangulation));
  int64_t degenerate = 0;
  const double min_area = opt.zero_area_tolerance * B * B;
  auto add_tri = [&](int64_t a, int64_t b, int64_t c, int64_t f) {
    a = P.weld[a];
    b = P.weld[b];
    c = P.weld[c];
    if (a == b || b == c || a == c) return ++degenerate, void();
    const int64_t t[3] = {a, b, c};
    const double area = 0.5 * newell(pts, t, 3).norm();
    if (!(area >= min_area) || min_corner_angle(pts, t, 3) < opt.sliver_min_angle) return ++degenerate, void();
    tris.push_back({a, b, c});
    tri_face.push_back(f);
  };
  for (size_t f = 0; f < P.valid.size(); ++f) {
    const int64_t* c = P.valid.begin(f);
    const size_t n = P.valid.degree(f);
    const int64_t from = P.valid.origin[f];
    if (n < 3) {
      ++degenerate;
    } else if (n == 4 && (pts[c[0]] - pts[c[2]]).squaredNorm() > (pts[c[1]] - pts[c[3]]).squaredNorm()) {
      add_tri(c[1], c[2], c[3], from);
      add_tri(c[1], c[3], c[0], from);
    } else {
      for (size_t k = 1; k + 1 < n; ++k) add_tri(c[0], c[k], c[k + 1], from);
    }
  }
  int64_t welded = 0;
  for (size_t v = 0; v < nv; ++v) welded += P.weld[v] != int64_t(v);
  m.welded_vertices = welded;
  m.dropped_degenerate_faces = degenerate;
  if (welded) {
    std::ostringstream o;
    o << "welded " << welded << " vertices onto vertices within " << opt.weld_tolerance << " x bbox diagonal";
    m.repairs.push_back({"weld_duplicates", welded, o.str()});
  }
  if (degenerate)
    m.repairs.push_back({"drop_degenerate_faces", degenerate,
                         "dropped " + std::to_string(degenerate) +
                             " degenerate triangles (repeated corner after welding, zero area or sliver)"});

  // Duplicate triangles (same vertex set): keep the first.
  {
    std::vector<uint32_t> order(tris.size());
    std::iota(order.begin(), order.end(), 0u);
    auto key = [&](uint32_t t) {
      auto k = tris[t];
      std::sort(k.begin(), k.end());
      return k;
    };
    std::vector<std::array<int64_t, 3>> keys(tris.size());
    for (uint32_t t = 0; t < tris.size(); ++t) keys[t] = key(t);
    std::sort(order.begin(), order.end(),
              [&](uint32_t a, uint32_t b) { return keys[a] != keys[b] ? keys[a] < keys[b] : a < b; });
    std::vector<char> drop(tris.size(), 0);
    int64_t dups = 0;
    for (size_t k = 1; k < order.size(); ++k)
      if (keys[order[k]] == keys[order[k - 1]]) drop[order[k]] = 1, ++dups;
    if (dups) {
      size_t w = 0;
      for (size_t t = 0; t < tris.size(); ++t)
        if (!drop[t]) tris[w] = tris[t], tri_face[w] = tri_face[t], ++w;
      tris.resize(w);
      tri_face.resize(w);
      m.dropped_duplicate_faces = dups;
      m.repairs.push_back(
          {"drop_duplicate_faces", dups,
           "dropped " + std::to_string(dups) + " duplicate triangles (same vertices as an earlier one)"});
    }
  }
  auto as_faces = [&]() {
    Faces F;
    F.corners.reserve(tris.size() * 3);
    F.off.reserve(tris.size() + 1);
    for (size_t t = 0; t < tris.size(); ++t) F.add(tris[t].data(), 3, int64_t(t));
    return F;
  };

  // Non-manifold edges: refuse, or keep the two best-matching faces.
  for (int round = 0; round < 8; ++round) {
    const Faces F = as_faces();
    const auto uses = edge_uses(F);
    EdgeFinding nm;
    std::vector<char> drop(tris.size(), 0);
    for_each_edge(uses, [&](size_t i, size_t j) {
      if (j - i <= 2) return;
      nm.add(uses[i].lo, uses[i].hi, opt.max_listed);
      if (opt.non_manifold_edges != NonManifoldEdgePolicy::DropFaces) return;
      // Best pair: opposite traversal first, then the most parallel normals.
      double best = -HUGE_VAL;
      size_t bi = i, bj = i + 1;
      for (size_t a = i; a < j; ++a)
        for (size_t b = a + 1; b < j; ++b) {
          Eigen::Vector3d na = newell(pts, tris[uses[a].face].data(), 3).normalized();
          Eigen::Vector3d nb = newell(pts, tris[uses[b].face].data(), 3).normalized();
          const bool opposite = uses[a].forward != uses[b].forward;
          const double score = (opposite ? 10.0 : 0.0) + (opposite ? na.dot(nb) : -na.dot(nb));
          if (score > best) best = score, bi = a, bj = b;
        }
      for (size_t a = i; a < j; ++a)
        if (a != bi && a != bj) drop[uses[a].face] = 1;
    });
    if (nm.count == 0) break;
    if (opt.non_manifold_edges == NonManifoldEdgePolicy::Refuse)
      refuse(std::to_string(nm.count) + " non-manifold edges (used by more than 2 faces), e.g. vertex pairs " +
             list_edges(nm) + "; choose a policy that drops faces to repair them");
    size_t w = 0;
    int64_t dropped = 0;
    for (size_t t = 0; t < tris.size(); ++t)
      if (!drop[t])
        tris[w] = tris[t], tri_face[w] = tri_face[t], ++w;
      else
        ++dropped;
    tris.resize(w);
    tri_face.resize(w);
    m.dropped_non_manifold_faces += dropped;
    if (round == 7) refuse("non-manifold edges remain after dropping faces, e.g. " + list_edges(nm));
  }
  if (m.dropped_non_manifold_faces)
    m.repairs.push_back({"drop_non_manifold_faces", m.dropped_non_manifold_faces,
                         "dropped " + std::to_string(m.dropped_non_manifold_faces) +
                             " triangles at non-manifold edges (kept the two best-matching faces of each)"});
  if (tris.empty()) refuse("no faces are left after dropping degenerate and duplicate ones");

  // Orientation: consistent per component, keeping the majority's.
  {
    const Faces F = as_faces();
    std::vector<char> flip;
    std::vector<int64_t> bad;
    if (!orient(F, flip, &bad, true)) {
      std::ostringstream o;
      for (size_t i = 0; i < bad.size() && i < opt.max_listed; ++i) o << (i ? ", " : "") << tri_face[size_t(bad[i])];
      refuse(std::to_string(bad.size()) + " components are non-orientable (a Moebius-like band), at input faces " +
             o.str());
    }
    int64_t flipped = 0;
    for (size_t t = 0; t < tris.size(); ++t)
      if (flip[t]) std::swap(tris[t][1], tris[t][2]), ++flipped;
    if (flipped && !opt.reorient)
      refuse(std::to_string(m.inconsistent_orientation_edges.count) + " edges are inconsistently oriented, e.g. " +
             list_edges(m.inconsistent_orientation_edges));
    m.reoriented_faces = flipped;
    if (flipped)
      m.repairs.push_back({"reorient_faces", flipped,
                           "flipped " + std::to_string(flipped) + " triangles to orient every component consistently"});
  }

  // Non-manifold vertices: one copy per fan of faces.
  std::vector<int64_t> source_of_new;  // new vertex (index nv + k) -> input vertex
  {
    const Faces F = as_faces();
    const auto fans = fans_per_vertex(F, nv);
    Finding nmv;
    for (size_t v = 0; v < nv; ++v)
      if (fans[v] > 1) nmv.add(int64_t(v), opt.max_listed);
    if (nmv.count && !opt.split_non_manifold_vertices)
      refuse(std::to_string(nmv.count) +
             " non-manifold vertices (faces around them form several fans): " + list_indices(nmv));
    if (nmv.count) {
      // Corners at each non-manifold vertex, grouped by fan through the edges at it.
      struct Corner {
        int64_t v;
        uint32_t t;
        int k;
      };
      std::vector<Corner> corners;
      for (uint32_t t = 0; t < tris.size(); ++t)
        for (int k = 0; k < 3; ++k)
          if (fans[size_t(tris[t][k])] > 1) corners.push_back({tris[t][k], t, k});
      std::sort(corners.begin(), corners.end(),
                [](const Corner& a, const Corner& b) { return a.v != b.v ? a.v < b.v : a.t < b.t; });
      for (size_t i = 0; i < corners.size();) {
        size_t j = i;
        while (j < corners.size() && corners[j].v == corners[i].v) ++j;
        const int64_t v = corners[i].v;
        const size_t n = j - i;
        std::vector<size_t> parent(n);
        std::iota(parent.begin(), parent.end(), size_t(0));
        auto find = [&](size_t x) {
          while (parent[x] != x) x = parent[x] = parent[parent[x]];
          return x;
        };
        // Faces sharing a neighbour w of v share the edge (v, w).
        std::vector<std::pair<int64_t, size_t>> nb;
        for (size_t a = 0; a < n; ++a) {
          const auto& tri = tris[corners[i + a].t];
          const int k = corners[i + a].k;
          nb.push_back({tri[(k + 1) % 3], a});
          nb.push_back({tri[(k + 2) % 3], a});
        }
        std::sort(nb.begin(), nb.end());
        for (size_t a = 1; a < nb.size(); ++a)
          if (nb[a].first == nb[a - 1].first) parent[find(nb[a].second)] = find(nb[a - 1].second);
        // The fan holding the first corner keeps v; each other fan gets a copy.
        std::vector<std::pair<size_t, int64_t>> label;  // root -> vertex
        for (size_t a = 0; a < n; ++a) {
          const size_t r = find(a);
          int64_t target = -1;
          for (auto& [root, vert] : label)
            if (root == r) target = vert;
          if (target < 0) {
            target = label.empty() ? v : int64_t(nv + source_of_new.size());
            if (!label.empty()) source_of_new.push_back(v);
            label.push_back({r, target});
          }
          tris[corners[i + a].t][corners[i + a].k] = target;
        }
        i = j;
      }
      m.split_vertices = int64_t(source_of_new.size());
      m.repairs.push_back({"split_non_manifold_vertices", nmv.count,
                           "split " + std::to_string(nmv.count) + " non-manifold vertices into one vertex per fan (" +
                               std::to_string(source_of_new.size()) + " copies added)"});
    }
  }

  // Compact the vertices: referenced input vertices in input order, then the copies.
  const size_t total = nv + source_of_new.size();
  std::vector<char> used(total, 0);
  for (const auto& t : tris)
    for (int64_t v : t) used[size_t(v)] = 1;
  std::vector<int> mesh_index(total, -1);
  Surface S;
  int next = 0;
  for (size_t v = 0; v < total; ++v)
    if (used[v]) {
      mesh_index[v] = next++;
      S.input_vertex_of.push_back(int(v < nv ? int64_t(v) : source_of_new[v - nv]));
    }
  int64_t unreferenced = 0;
  S.vertex_of_input.assign(nv, -1);
  for (size_t v = 0; v < nv; ++v) {
    S.vertex_of_input[v] = mesh_index[size_t(P.weld[v])];
    if (S.vertex_of_input[v] < 0 && P.weld[v] == int64_t(v)) ++unreferenced;
  }
  m.dropped_unreferenced_vertices = unreferenced;
  if (unreferenced)
    m.repairs.push_back({"drop_unreferenced_vertices", unreferenced,
                         "dropped " + std::to_string(unreferenced) + " vertices that no face uses"});

  // Unit frame: bbox centre at the origin, diagonal 1.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(HUGE_VAL), hi = Eigen::Vector3d::Constant(-HUGE_VAL);
  for (size_t v = 0; v < total; ++v)
    if (used[v]) {
      const Eigen::Vector3d& p = pts[size_t(S.input_vertex_of[size_t(mesh_index[v])])];
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  const double diag = (hi - lo).norm();
  if (!(diag > 0)) refuse("the repaired mesh has no extent");
  S.to_unit.center = 0.5 * (lo + hi);
  S.to_unit.scale = 1.0 / diag;

  S.mesh.reserve(size_t(next), tris.size() * 3 / 2 + 3, tris.size());
  for (size_t k = 0; k < size_t(next); ++k)
    S.mesh.add_vertex(to_om(S.to_unit.to_unit(pts[size_t(S.input_vertex_of[k])])));
  S.input_face_of.reserve(tris.size());
  for (size_t t = 0; t < tris.size(); ++t) {
    const auto& tri = tris[t];
    auto fh = S.mesh.add_face(TriMesh::VertexHandle(mesh_index[size_t(tri[0])]),
                              TriMesh::VertexHandle(mesh_index[size_t(tri[1])]),
                              TriMesh::VertexHandle(mesh_index[size_t(tri[2])]));
    if (!fh.is_valid())
      refuse("input face " + std::to_string(tri_face[t]) +
             " cannot join the mesh after repair (complex vertex or edge)");
    S.input_face_of.push_back(int(tri_face[t]));
  }

  // Topology of the result.
  {
    Faces F;
    F.corners.reserve(tris.size() * 3);
    for (size_t t = 0; t < tris.size(); ++t) {
      int64_t c[3] = {mesh_index[size_t(tris[t][0])], mesh_index[size_t(tris[t][1])], mesh_index[size_t(tris[t][2])]};
      F.add(c, 3, int64_t(t));
    }
    std::vector<Eigen::Vector3d> unit_pts(static_cast<size_t>(next));
    for (size_t k = 0; k < size_t(next); ++k) unit_pts[k] = to_eigen(S.mesh.point(TriMesh::VertexHandle(int(k))));
    m.result = analyze(unit_pts, F, opt, nullptr);
  }
  m.repaired = true;
  if (findings_out) *findings_out = std::move(m);
  return S;
}

}  // namespace wq
