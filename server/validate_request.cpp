#include "server/validate_request.h"

#include <cmath>
#include <string>

#include "core/common/errors.h"
#include "core/mesh/draco_codec.h"

namespace wq::server {

namespace {

using wavequad::v1::Point3;
using wavequad::v1::Region;

void check_vertex(uint64_t v, uint64_t nv, const std::string& where) {
  if (v >= nv)
    throw InvalidInput(where + ": vertex index " + std::to_string(v) + " is out of range (the mesh has " +
                       std::to_string(nv) + " vertices)");
}

void check_finite(const Point3& p, const std::string& where) {
  if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z()))
    throw InvalidInput(where + ": coordinates must be finite");
}

void check_positive(double v, const std::string& where) {
  if (!(std::isfinite(v) && v > 0)) throw InvalidInput(where + " must be a positive number, got " + std::to_string(v));
}

void check_region(const Region& r, uint64_t nv, uint64_t nf, const std::string& where) {
  switch (r.shape_case()) {
    case Region::kVertices:
      for (int i = 0; i < r.vertices().indices_size(); ++i)
        check_vertex(r.vertices().indices(i), nv, where + ".vertices[" + std::to_string(i) + "]");
      break;
    case Region::kFaces:
      for (int i = 0; i < r.faces().indices_size(); ++i)
        if (r.faces().indices(i) >= nf)
          throw InvalidInput(where + ".faces[" + std::to_string(i) + "]: face index " +
                             std::to_string(r.faces().indices(i)) + " is out of range (the mesh has " +
                             std::to_string(nf) + " faces)");
      break;
    case Region::kBox: {
      check_finite(r.box().min(), where + ".box.min");
      check_finite(r.box().max(), where + ".box.max");
      const auto &a = r.box().min(), &b = r.box().max();
      if (a.x() > b.x() || a.y() > b.y() || a.z() > b.z())
        throw InvalidInput(where + ".box: min must not exceed max in any coordinate");
      break;
    }
    case Region::kSphere:
      check_finite(r.sphere().center(), where + ".sphere.center");
      check_positive(r.sphere().radius(), where + ".sphere.radius");
      break;
    case Region::SHAPE_NOT_SET:
      throw InvalidInput(where + ": a region needs vertices, faces, a box or a sphere");
  }
}

}  // namespace

RepairOptions repair_options_for(const wavequad::v1::RemeshOptions& options, const RequestLimits& limits) {
  RepairOptions r;
  if (options.non_manifold() == wavequad::v1::NON_MANIFOLD_POLICY_DROP_FACES)
    r.non_manifold_edges = NonManifoldEdgePolicy::DropFaces;
  r.limits.max_vertices = limits.max_vertices;
  return r;
}

void validate_constraints(const wavequad::v1::Constraints& c, const PolygonSoup& soup) {
  const uint64_t nv = soup.points.size(), nf = soup.polygons.size();
  const auto& f = c.features();
  auto check_pair = [&](const wavequad::v1::VertexPair& e, const std::string& where) {
    check_vertex(e.a(), nv, where + ".a");
    check_vertex(e.b(), nv, where + ".b");
    if (e.a() == e.b()) throw InvalidInput(where + ": an edge needs two different vertices, got " + std::to_string(e.a()) + " twice");
  };
  if (f.has_angle_deg() && !(f.angle_deg() >= 0 && f.angle_deg() <= 180))
    throw InvalidInput("constraints.features.angle_deg must be in [0, 180]");
  if (f.has_corner_angle_deg() && !(f.corner_angle_deg() >= 0 && f.corner_angle_deg() <= 180))
    throw InvalidInput("constraints.features.corner_angle_deg must be in [0, 180]");
  for (int i = 0; i < f.edges_size(); ++i) check_pair(f.edges(i), "constraints.features.edges[" + std::to_string(i) + "]");
  for (int i = 0; i < f.exclude_edges_size(); ++i)
    check_pair(f.exclude_edges(i), "constraints.features.exclude_edges[" + std::to_string(i) + "]");
  for (int i = 0; i < f.corners_size(); ++i)
    check_vertex(f.corners(i), nv, "constraints.features.corners[" + std::to_string(i) + "]");

  for (int i = 0; i < c.strokes_size(); ++i) {
    const auto& s = c.strokes(i);
    std::string where = "constraints.strokes[" + std::to_string(i) + "]";
    if (s.points_size() == 0) throw InvalidInput(where + ": a stroke needs at least one point");
    if (s.points_size() != s.directions_size())
      throw InvalidInput(where + ": " + std::to_string(s.points_size()) + " points but " +
                         std::to_string(s.directions_size()) + " directions (one per point)");
    for (int k = 0; k < s.points_size(); ++k) {
      check_finite(s.points(k), where + ".points[" + std::to_string(k) + "]");
      const auto& d = s.directions(k);
      check_finite(d, where + ".directions[" + std::to_string(k) + "]");
      if (d.x() == 0 && d.y() == 0 && d.z() == 0)
        throw InvalidInput(where + ".directions[" + std::to_string(k) + "] is zero");
    }
    if (s.has_weight()) check_positive(s.weight(), where + ".weight");
  }
  for (int i = 0; i < c.sizes_size(); ++i) {
    const auto& s = c.sizes(i);
    std::string where = "constraints.sizes[" + std::to_string(i) + "]";
    check_region(s.region(), nv, nf, where + ".region");
    if (!s.has_size() && !s.has_size_x() && !s.has_size_y())
      throw InvalidInput(where + ": give size, or size_x and/or size_y");
    if (s.has_size()) check_positive(s.size(), where + ".size");
    if (s.has_size_x()) check_positive(s.size_x(), where + ".size_x");
    if (s.has_size_y()) check_positive(s.size_y(), where + ".size_y");
    if (s.has_weight()) check_positive(s.weight(), where + ".weight");
  }
  for (int i = 0; i < c.anisotropy_size(); ++i) {
    const auto& a = c.anisotropy(i);
    std::string where = "constraints.anisotropy[" + std::to_string(i) + "]";
    check_region(a.region(), nv, nf, where + ".region");
    if (a.ratio_source_case() == wavequad::v1::AnisotropyConstraint::kRatio) check_positive(a.ratio(), where + ".ratio");
    if (a.has_weight()) check_positive(a.weight(), where + ".weight");
    if (a.has_max_ratio()) check_positive(a.max_ratio(), where + ".max_ratio");
  }
  const auto& t = c.targets();
  switch (t.target_case()) {
    case wavequad::v1::Targets::kSize: check_positive(t.size(), "constraints.targets.size"); break;
    case wavequad::v1::Targets::kQuads:
      if (t.quads() == 0) throw InvalidInput("constraints.targets.quads must be positive");
      break;
    case wavequad::v1::Targets::kSizeXy:
      check_positive(t.size_xy().size_x(), "constraints.targets.size_xy.size_x");
      check_positive(t.size_xy().size_y(), "constraints.targets.size_xy.size_y");
      break;
    case wavequad::v1::Targets::TARGET_NOT_SET: break;
  }
  if (t.has_w_size() && !(t.w_size() >= 0)) throw InvalidInput("constraints.targets.w_size must be >= 0");
  if (t.has_w_smooth() && !(t.w_smooth() >= 0)) throw InvalidInput("constraints.targets.w_smooth must be >= 0");
  if (t.has_w_aniso() && !(t.w_aniso() >= 0)) throw InvalidInput("constraints.targets.w_aniso must be >= 0");
}

PolygonSoup validate_request(const wavequad::v1::RemeshRequest& request, const RequestLimits& limits) {
  if (request.mesh_draco().empty()) throw InvalidInput("mesh_draco is empty: send the input mesh as Draco bytes");
  PolygonSoup soup;
  try {
    soup = decode_draco(request.mesh_draco());
  } catch (const LimitExceeded&) {
    throw;
  } catch (const InvalidInput& e) {
    throw InvalidInput(std::string("mesh_draco: ") + e.what());
  }
  if (soup.points.size() > limits.max_vertices)
    throw LimitExceeded("the mesh has " + std::to_string(soup.points.size()) +
                        " vertices; this server accepts at most " + std::to_string(limits.max_vertices) +
                        " (--max-vertices)");
  try {
    prepare_surface(soup, repair_options_for(request.options(), limits));
  } catch (const LimitExceeded&) {
    throw;
  } catch (const InvalidInput& e) {
    throw InvalidInput(std::string("mesh: ") + e.what());
  }
  validate_constraints(request.constraints(), soup);
  return soup;
}

}  // namespace wq::server
