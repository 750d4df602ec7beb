#include "core/report/pictures.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <Eigen/Geometry>

#include "core/common/errors.h"
#include "core/report/quad_metrics.h"

namespace wq {

Scene quad_mesh_scene(const QuadMesh& mesh, const PictureStyle& style) {
  Scene s;
  s.positions.reserve(mesh.n_vertices());
  for (auto v : mesh.vertices()) s.positions.push_back(to_eigen(mesh.point(v)));
  for (auto f : mesh.faces()) {
    std::vector<int> ids;
    for (auto v : f.vertices()) ids.push_back(v.idx());
    if (ids.size() < 3) continue;
    // Newell normal: one normal for the whole polygon, so a non-planar quad
    // shades as one face.
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < ids.size(); ++k)
      n += s.positions[ids[k]].cross(s.positions[ids[(k + 1) % ids.size()]]);
    for (size_t k = 1; k + 1 < ids.size(); ++k) {
      Scene::Triangle t;
      t.v = {ids[0], ids[k], ids[k + 1]};
      t.normal = n;
      t.color = {style.surface, style.surface, style.surface};
      s.triangles.push_back(t);
    }
  }
  if (style.draw_edges)
    for (auto e : mesh.edges())
      s.lines.push_back({s.positions[e.v0().idx()], s.positions[e.v1().idx()], style.edges, style.edge_width_px});
  if (style.mark_singularities)
    for (const auto& sv : find_singularities(mesh)) {
      const Eigen::Vector3f c =
          sv.valence == 3 ? style.valence3 : sv.valence == 5 ? style.valence5 : style.valence_other;
      s.markers.push_back({sv.position, c, style.marker_radius_px});
    }
  return s;
}

namespace {

Eigen::Vector3f wave_color(double cc, const PictureStyle& style) {
  const float t = float(std::clamp(cc, -1.0, 1.0));
  return t < 0 ? Eigen::Vector3f(style.wave_mid + (-t) * (style.wave_low - style.wave_mid))
               : Eigen::Vector3f(style.wave_mid + t * (style.wave_high - style.wave_mid));
}

}  // namespace

Scene wave_scene(const Surface& surface, const WaveResult& wave, const QuasiDualComplex* complex,
                 const PictureStyle& style) {
  const TriMesh& m = surface.mesh;
  if (wave.f.size() != m.n_vertices())
    throw InvalidInput("wave picture: the wave has " + std::to_string(wave.f.size()) + " values for " +
                       std::to_string(m.n_vertices()) + " surface vertices");
  Scene s;
  s.positions.reserve(m.n_vertices());
  for (auto v : m.vertices()) s.positions.push_back(surface.to_unit.to_input(to_eigen(m.point(v))));
  for (auto f : m.faces()) {
    Scene::Triangle t;
    int k = 0;
    for (auto v : f.vertices()) {
      t.v[k] = v.idx();
      t.color[k] = wave_color(wave.cc(v.idx()), style);
      ++k;
    }
    s.triangles.push_back(t);
  }
  if (!complex) return s;
  const int nv = int(m.n_vertices());
  auto valid = [&](int v) { return v >= 0 && v < nv; };
  for (const auto& e : complex->edges)
    for (size_t k = 0; k + 1 < e.vertices.size(); ++k)
      if (valid(e.vertices[k]) && valid(e.vertices[k + 1]))
        s.lines.push_back({s.positions[e.vertices[k]], s.positions[e.vertices[k + 1]], style.quasi_dual_edge,
                           style.quasi_dual_width_px});
  if (!complex->nodes.empty()) {
    for (const auto& n : complex->nodes)
      if (valid(n.vertex))
        s.markers.push_back({s.positions[n.vertex], n.is_maximum ? style.maximum : style.minimum,
                             style.extremum_radius_px});
  } else {
    for (const auto& c : complex->critical_points)
      if (c.kind != CriticalKind::Saddle && valid(c.vertex))
        s.markers.push_back({s.positions[c.vertex], c.kind == CriticalKind::Maximum ? style.maximum : style.minimum,
                             style.extremum_radius_px});
  }
  return s;
}

Image render_quad_mesh(const QuadMesh& mesh, const View& view, const PictureStyle& style) {
  return render(quad_mesh_scene(mesh, style), view);
}

Image render_wave(const Surface& surface, const WaveResult& wave, const QuasiDualComplex* complex,
                  const View& view, const PictureStyle& style) {
  return render(wave_scene(surface, wave, complex, style), view);
}

UpAxis parse_up_axis(const std::string& name) {
  std::string n = name;
  std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return std::tolower(c); });
  if (n == "x" || n == "+x") return UpAxis::X;
  if (n == "y" || n == "+y") return UpAxis::Y;
  if (n == "z" || n == "+z") return UpAxis::Z;
  throw InvalidInput("up axis '" + name + "' is not x, y or z");
}

}  // namespace wq
