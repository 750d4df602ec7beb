#include "core/field/field_constraints.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <unordered_map>

#include "core/common/errors.h"
#include "core/field/curvature.h"
#include "core/field/frames.h"
#include "core/field/geometry.h"
#include "core/field/tangent_space.h"
#include "core/mesh/closest_point.h"

namespace wq {

namespace v1 = wavequad::v1;

std::vector<std::vector<uint8_t>*> ResolvedConstraints::vertex_tags() {
  std::vector<std::vector<uint8_t>*> tags;
  for (auto& s : sizes)
    if (s.region.kind == ResolvedRegion::Kind::Vertices) tags.push_back(&s.region.vertex_in);
  for (auto& a : anisotropy)
    if (a.region.kind == ResolvedRegion::Kind::Vertices) tags.push_back(&a.region.vertex_in);
  return tags;
}

namespace {

std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

int input_vertex_count(const Surface& s) { return static_cast<int>(s.vertex_of_input.size()); }
int input_face_count(const Surface& s) {
  int n = 0;
  for (int f : s.input_face_of) n = std::max(n, f + 1);
  return n;
}

int map_vertex(const Surface& s, uint32_t input, const std::string& what) {
  if (input >= s.vertex_of_input.size())
    throw InvalidInput(what + " = " + std::to_string(input) + " is out of range (input has " +
                       std::to_string(input_vertex_count(s)) + " vertices)");
  int v = s.vertex_of_input[input];
  if (v < 0)
    throw InvalidInput(what + " = " + std::to_string(input) +
                       " names a vertex that no face uses (dropped by the repair)");
  return v;
}

Eigen::Vector3d to_vec(const v1::Point3& p) { return {p.x(), p.y(), p.z()}; }

void check_positive(double x, const std::string& what) {
  if (!(x > 0) || !std::isfinite(x))
    throw InvalidInput(what + " = " + num(x) + " must be positive and finite");
}
void check_weight(double x, const std::string& what) {
  if (!(x >= 0) || !std::isfinite(x))
    throw InvalidInput(what + " = " + num(x) + " must be non-negative and finite");
}

ResolvedRegion resolve_region(const v1::Region& r, const Surface& s, const std::string& name) {
  ResolvedRegion out;
  out.name = name;
  switch (r.shape_case()) {
    case v1::Region::kVertices: {
      out.kind = ResolvedRegion::Kind::Vertices;
      if (r.vertices().indices_size() == 0) throw InvalidInput(name + ".vertices is empty");
      out.vertex_in.assign(s.mesh.n_vertices(), 0);
      for (int i = 0; i < r.vertices().indices_size(); ++i)
        out.vertex_in[map_vertex(s, r.vertices().indices(i),
                                 name + ".vertices[" + std::to_string(i) + "]")] = 1;
      break;
    }
    case v1::Region::kFaces: {
      out.kind = ResolvedRegion::Kind::Faces;
      if (r.faces().indices_size() == 0) throw InvalidInput(name + ".faces is empty");
      const int nf = input_face_count(s);
      out.input_face_in.assign(nf, 0);
      for (int i = 0; i < r.faces().indices_size(); ++i) {
        uint32_t f = r.faces().indices(i);
        if (f >= static_cast<uint32_t>(nf))
          throw InvalidInput(name + ".faces[" + std::to_string(i) + "] = " + std::to_string(f) +
                             " is out of range (input has " + std::to_string(nf) + " faces)");
        out.input_face_in[f] = 1;
      }
      break;
    }
    case v1::Region::kBox: {
      out.kind = ResolvedRegion::Kind::Box;
      Eigen::Vector3d lo = to_vec(r.box().min()), hi = to_vec(r.box().max());
      if (!(lo.array() <= hi.array()).all() || !lo.allFinite() || !hi.allFinite())
        throw InvalidInput(name + ".box has min above max (or non-finite corners)");
      out.lo = s.to_unit.to_unit(lo);
      out.hi = s.to_unit.to_unit(hi);
      break;
    }
    case v1::Region::kSphere: {
      out.kind = ResolvedRegion::Kind::Sphere;
      check_positive(r.sphere().radius(), name + ".sphere.radius");
      out.center = s.to_unit.to_unit(to_vec(r.sphere().center()));
      out.radius = s.to_unit.length_to_unit(r.sphere().radius());
      break;
    }
    default:
      throw InvalidInput(name + " has no shape (vertices, faces, box or sphere)");
  }
  if (region_edges(out, s).empty()) throw InvalidInput(name + " selects no edge of the mesh");
  return out;
}

int find_edge(const Surface& s, const v1::VertexPair& p, const std::string& what) {
  int a = map_vertex(s, p.a(), what + ".a"), b = map_vertex(s, p.b(), what + ".b");
  auto h = s.mesh.find_halfedge(TriMesh::VertexHandle(a), TriMesh::VertexHandle(b));
  if (!h.is_valid())
    throw InvalidInput(what + " = (" + std::to_string(p.a()) + ", " + std::to_string(p.b()) +
                       ") is not an edge of the mesh");
  return s.mesh.edge_handle(h).idx();
}

// Uniform grid over the vertices for nearest-vertex queries.
class VertexGrid {
 public:
  VertexGrid(const TriMesh& m, double cell) : m_(m), cell_(cell) {
    for (auto v : m.vertices()) cells_[key(point(m, v))].push_back(v.idx());
  }
  // Nearest vertex within `radius`, -1 when none.
  int nearest(const Eigen::Vector3d& p, double radius, double* dist) const {
    const int reach = static_cast<int>(std::ceil(radius / cell_));
    auto k = cell_of(p);
    int best = -1;
    double bd = radius;
    for (int i = -reach; i <= reach; ++i)
      for (int j = -reach; j <= reach; ++j)
        for (int l = -reach; l <= reach; ++l) {
          auto it = cells_.find(pack(k[0] + i, k[1] + j, k[2] + l));
          if (it == cells_.end()) continue;
          for (int v : it->second) {
            double d = (point(m_, v) - p).norm();
            if (d <= bd) {
              bd = d;
              best = v;
            }
          }
        }
    *dist = bd;
    return best;
  }

 private:
  std::array<int64_t, 3> cell_of(const Eigen::Vector3d& p) const {
    return {static_cast<int64_t>(std::floor(p[0] / cell_)), static_cast<int64_t>(std::floor(p[1] / cell_)),
            static_cast<int64_t>(std::floor(p[2] / cell_))};
  }
  static int64_t pack(int64_t a, int64_t b, int64_t c) {
    return ((a & 0x1fffff) << 42) | ((b & 0x1fffff) << 21) | (c & 0x1fffff);
  }
  int64_t key(const Eigen::Vector3d& p) const {
    auto c = cell_of(p);
    return pack(c[0], c[1], c[2]);
  }
  const TriMesh& m_;
  double cell_;
  std::unordered_map<int64_t, std::vector<int>> cells_;
};

// A shape selects the edges that pass through it, not only those whose
// midpoint lies inside: a region smaller than the input's triangles (a CAD
// face of a few long slivers) still selects the edges round it, which the
// refinement then splits until the shape holds edges of its own.
bool segment_meets_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& lo,
                       const Eigen::Vector3d& hi) {
  double t0 = 0, t1 = 1;  // the part of the segment inside every slab so far
  for (int k = 0; k < 3; ++k) {
    const double d = b[k] - a[k];
    if (d == 0) {
      if (a[k] < lo[k] || a[k] > hi[k]) return false;
      continue;
    }
    double s0 = (lo[k] - a[k]) / d, s1 = (hi[k] - a[k]) / d;
    if (s0 > s1) std::swap(s0, s1);
    t0 = std::max(t0, s0);
    t1 = std::min(t1, s1);
    if (t0 > t1) return false;
  }
  return true;
}

double mean_edge_length(const TriMesh& m) {
  double sum = 0;
  for (auto e : m.edges()) sum += m.calc_edge_length(e);
  return m.n_edges() ? sum / m.n_edges() : 1.0;
}

}  // namespace

std::vector<uint8_t> region_edges(const ResolvedRegion& r, const Surface& s) {
  const TriMesh& m = s.mesh;
  std::vector<uint8_t> in(m.n_edges(), 0);
  bool any = false;
  for (auto e : m.edges()) {
    auto h = m.halfedge_handle(e, 0);
    int a = m.from_vertex_handle(h).idx(), b = m.to_vertex_handle(h).idx();
    bool hit = false;
    switch (r.kind) {
      case ResolvedRegion::Kind::Vertices:
        hit = (a < static_cast<int>(r.vertex_in.size()) && r.vertex_in[a]) ||
              (b < static_cast<int>(r.vertex_in.size()) && r.vertex_in[b]);
        break;
      case ResolvedRegion::Kind::Faces:
        for (int side = 0; side < 2 && !hit; ++side) {
          auto hh = m.halfedge_handle(e, side);
          if (m.is_boundary(hh)) continue;
          int inf = s.input_face_of[m.face_handle(hh).idx()];
          hit = inf >= 0 && inf < static_cast<int>(r.input_face_in.size()) && r.input_face_in[inf];
        }
        break;
      case ResolvedRegion::Kind::Box:
        hit = segment_meets_box(point(m, a), point(m, b), r.lo, r.hi);
        break;
      case ResolvedRegion::Kind::Sphere:
        hit = (closest_point_on_segment(r.center, point(m, a), point(m, b)) - r.center).norm() <= r.radius;
        break;
    }
    in[e.idx()] = hit;
    any |= hit;
  }
  if (!any) in.clear();
  return in;
}

ResolvedConstraints resolve_constraints(const v1::Constraints& c, const Surface& s,
                                        const FieldOptions& options) {
  ResolvedConstraints rc;
  rc.options = options;
  FieldOptions& opt = rc.options;
  const double unit = s.to_unit.scale * opt.subdivision;  // quad size (input) -> chart size (unit)
  check_positive(opt.subdivision, "subdivision");

  // Global weights.
  const auto& t = c.targets();
  if (t.has_w_size()) check_weight(t.w_size(), "constraints.targets.w_size"), opt.w_size = t.w_size();
  if (t.has_w_smooth())
    check_weight(t.w_smooth(), "constraints.targets.w_smooth"), opt.w_smooth = t.w_smooth();
  if (t.has_w_aniso()) check_weight(t.w_aniso(), "constraints.targets.w_aniso"), opt.w_aniso = t.w_aniso();

  // Features.
  const auto& fsp = c.features();
  if (fsp.has_angle_deg()) {
    if (!(fsp.angle_deg() > 0 && fsp.angle_deg() < 180))
      throw InvalidInput("constraints.features.angle_deg = " + num(fsp.angle_deg()) +
                         " must be in (0, 180)");
    opt.feature_angle_deg = fsp.angle_deg();
  }
  if (fsp.has_corner_angle_deg()) {
    if (!(fsp.corner_angle_deg() > 0 && fsp.corner_angle_deg() < 180))
      throw InvalidInput("constraints.features.corner_angle_deg = " + num(fsp.corner_angle_deg()) +
                         " must be in (0, 180)");
    opt.corner_angle_deg = fsp.corner_angle_deg();
  }
  rc.features.auto_detect = !fsp.disable_auto();
  std::map<int, int> forced;
  for (int i = 0; i < fsp.edges_size(); ++i) {
    int e = find_edge(s, fsp.edges(i), "constraints.features.edges[" + std::to_string(i) + "]");
    forced[e] = i;
    rc.features.forced_edges.push_back(e);
  }
  for (int i = 0; i < fsp.exclude_edges_size(); ++i) {
    std::string what = "constraints.features.exclude_edges[" + std::to_string(i) + "]";
    int e = find_edge(s, fsp.exclude_edges(i), what);
    auto it = forced.find(e);
    if (it != forced.end())
      throw InvalidInput(what + " is also constraints.features.edges[" + std::to_string(it->second) +
                         "]: an edge cannot be both forced and excluded");
    rc.features.excluded_edges.push_back(e);
  }
  for (int i = 0; i < fsp.corners_size(); ++i)
    rc.features.forced_corners.push_back(
        map_vertex(s, fsp.corners(i), "constraints.features.corners[" + std::to_string(i) + "]"));

  // Strokes.
  for (int i = 0; i < c.strokes_size(); ++i) {
    const auto& st = c.strokes(i);
    std::string name = "constraints.strokes[" + std::to_string(i) + "]";
    if (st.points_size() == 0) throw InvalidInput(name + " has no points");
    if (st.points_size() != st.directions_size())
      throw InvalidInput(name + " has " + std::to_string(st.points_size()) + " points but " +
                         std::to_string(st.directions_size()) + " directions (one per point)");
    ResolvedStroke rs;
    rs.name = name;
    rs.weight = st.has_weight() ? st.weight() : 1.0;
    check_positive(rs.weight, name + ".weight");
    for (int k = 0; k < st.points_size(); ++k) {
      Eigen::Vector3d p = to_vec(st.points(k)), d = to_vec(st.directions(k));
      if (!p.allFinite()) throw InvalidInput(name + ".points[" + std::to_string(k) + "] is not finite");
      if (!d.allFinite() || d.norm() == 0)
        throw InvalidInput(name + ".directions[" + std::to_string(k) + "] is zero or not finite");
      rs.points.push_back(s.to_unit.to_unit(p));
      rs.directions.push_back(d.normalized());
    }
    rc.strokes.push_back(std::move(rs));
  }

  // Sizes.
  for (int i = 0; i < c.sizes_size(); ++i) {
    const auto& sc = c.sizes(i);
    std::string name = "constraints.sizes[" + std::to_string(i) + "]";
    ResolvedSize rs;
    if (sc.has_size() && (sc.has_size_x() || sc.has_size_y()))
      throw InvalidInput(name + " sets both size and size_x/size_y; give one isotropic size or the two lengths");
    if (!sc.has_size() && !sc.has_size_x() && !sc.has_size_y())
      throw InvalidInput(name + " sets no size (size, or size_x and/or size_y)");
    if (sc.has_size()) {
      check_positive(sc.size(), name + ".size");
      rs.has_x = rs.has_y = true;
      rs.log_x = rs.log_y = std::log(sc.size() * unit);
    }
    if (sc.has_size_x()) {
      check_positive(sc.size_x(), name + ".size_x");
      rs.has_x = true;
      rs.log_x = std::log(sc.size_x() * unit);
    }
    if (sc.has_size_y()) {
      check_positive(sc.size_y(), name + ".size_y");
      rs.has_y = true;
      rs.log_y = std::log(sc.size_y() * unit);
    }
    rs.weight = sc.has_weight() ? sc.weight() : opt.w_size;
    check_weight(rs.weight, name + ".weight");
    if (!sc.has_region()) throw InvalidInput(name + " has no region");
    rs.region = resolve_region(sc.region(), s, name + ".region");
    rc.sizes.push_back(std::move(rs));
  }

  // Anisotropy.
  for (int i = 0; i < c.anisotropy_size(); ++i) {
    const auto& ac = c.anisotropy(i);
    std::string name = "constraints.anisotropy[" + std::to_string(i) + "]";
    ResolvedAnisotropy ra;
    switch (ac.ratio_source_case()) {
      case v1::AnisotropyConstraint::kRatio:
        check_positive(ac.ratio(), name + ".ratio");
        ra.log_ratio = std::log(ac.ratio());
        break;
      case v1::AnisotropyConstraint::kCurvatureRatio:
        if (!ac.curvature_ratio()) throw InvalidInput(name + ".curvature_ratio is false: give a ratio instead");
        ra.from_curvature = true;
        break;
      default:
        throw InvalidInput(name + " gives neither ratio nor curvature_ratio");
    }
    ra.max_ratio = ac.has_max_ratio() ? ac.max_ratio() : opt.max_curvature_ratio;
    if (!(ra.max_ratio >= 1) || !std::isfinite(ra.max_ratio))
      throw InvalidInput(name + ".max_ratio = " + num(ra.max_ratio) + " must be at least 1");
    ra.weight = ac.has_weight() ? ac.weight() : opt.w_aniso;
    check_weight(ra.weight, name + ".weight");
    if (!ac.has_region()) throw InvalidInput(name + " has no region");
    ra.region = resolve_region(ac.region(), s, name + ".region");
    rc.anisotropy.push_back(std::move(ra));
  }
  return rc;
}

std::vector<DirectionTarget> stroke_targets(const std::vector<ResolvedStroke>& strokes,
                                            const Surface& s, const TangentSpaces& ts,
                                            double max_distance) {
  std::vector<DirectionTarget> out;
  if (strokes.empty()) return out;
  const TriMesh& m = s.mesh;
  const double h = mean_edge_length(m);
  const double reach = max_distance + 2 * h;
  VertexGrid grid(m, 2 * h);
  // Per vertex: the sum of the wanted crosses e^{4ia} (several samples may
  // land on one vertex) and of their weights.
  std::map<int, std::pair<std::complex<double>, double>> acc;
  for (const auto& st : strokes) {
    auto sample = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& d, const std::string& what) {
      double dist = 0;
      int v = grid.nearest(p, reach, &dist);
      if (v < 0)
        throw InvalidInput(what + " is farther than " + num(s.to_unit.length_to_input(reach)) +
                           " from the surface");
      auto& a = acc[v];
      a.first += st.weight * std::polar(1.0, 4 * tangent_angle(m, ts, v, d));
      a.second += st.weight;
    };
    for (size_t k = 0; k < st.points.size(); ++k) {
      sample(st.points[k], st.directions[k], st.name + ".points[" + std::to_string(k) + "]");
      if (k + 1 == st.points.size()) break;
      // Samples every half edge length along the segment.
      Eigen::Vector3d a = st.points[k], b = st.points[k + 1];
      int n = static_cast<int>(std::ceil((b - a).norm() / (0.5 * h)));
      for (int j = 1; j < n; ++j) {
        double t = static_cast<double>(j) / n;
        Eigen::Vector3d d = (1 - t) * st.directions[k] + t * st.directions[k + 1];
        if (d.norm() == 0) d = st.directions[k];
        sample((1 - t) * a + t * b, d.normalized(),
               st.name + " between points " + std::to_string(k) + " and " + std::to_string(k + 1));
      }
    }
  }
  for (const auto& [v, a] : acc) {
    if (std::abs(a.first) == 0) continue;  // samples cancel: no preferred cross
    out.push_back({v, std::arg(a.first) / 4, a.second});
  }
  return out;
}

SizeProblem build_size_problem(const ResolvedConstraints& rc, const Surface& s,
                               const TangentSpaces& ts, const EdgeFrames& fr,
                               const CurvatureField& k) {
  const TriMesh& m = s.mesh;
  const FieldOptions& opt = rc.options;
  SizeProblem p = default_size_problem(m, fr, opt);
  for (const auto& sz : rc.sizes) {
    auto in = region_edges(sz.region, s);
    if (in.empty()) continue;
    auto parity = consistent_parity(m, fr, in);
    for (auto e : m.edges()) {
      if (!in[e.idx()]) continue;
      int first = parity[e.idx()];
      if (sz.has_x) p.sizes.push_back({e.idx(), first, sz.log_x, sz.weight});
      if (sz.has_y) p.sizes.push_back({e.idx(), first ^ 1, sz.log_y, sz.weight});
    }
  }
  if (!rc.anisotropy.empty()) {
    // Region rows replace the default ratio row of their edges.
    std::vector<int> row_of(m.n_edges(), -1);
    for (size_t i = 0; i < p.ratios.size(); ++i) row_of[p.ratios[i].edge] = static_cast<int>(i);
    for (const auto& an : rc.anisotropy) {
      auto in = region_edges(an.region, s);
      if (in.empty()) continue;
      auto parity = consistent_parity(m, fr, in);
      for (auto e : m.edges()) {
        if (!in[e.idx()]) continue;
        double lr;
        if (an.from_curvature) {
          // gamma = (|k_Y|+eps)/(|k_X|+eps): the size along X goes as 1/|k_X|.
          double kx = 0, ky = 0;
          for (int side = 0; side < 2; ++side) {
            auto h = m.halfedge_handle(e, side);
            int v = m.from_vertex_handle(h).idx();
            double a = ts.halfedge_angle[h.idx()] + (side ? kPi : 0.0) + fr.angle[e.idx()];
            kx += 0.5 * std::abs(normal_curvature(k, v, a));
            ky += 0.5 * std::abs(normal_curvature(k, v, a + kPi / 2));
          }
          const double eps = opt.curvature_confidence_eps;
          double g = (ky + eps) / (kx + eps);
          g = std::min(std::max(g, 1.0 / an.max_ratio), an.max_ratio);
          lr = std::log(g);
        } else {
          lr = parity[e.idx()] ? -an.log_ratio : an.log_ratio;
        }
        EdgeRatioTarget t{e.idx(), lr, an.weight};
        if (row_of[e.idx()] >= 0) {
          p.ratios[row_of[e.idx()]] = t;
        } else {
          row_of[e.idx()] = static_cast<int>(p.ratios.size());
          p.ratios.push_back(t);
        }
      }
    }
  }
  return p;
}

}  // namespace wq
