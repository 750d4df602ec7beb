#include "core/report/raster.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Geometry>

#include "core/common/errors.h"

namespace wq {

Image::Image(int w, int h, Rgb fill) : width(w), height(h), rgb(size_t(w) * h * 3) {
  for (size_t i = 0; i < rgb.size(); i += 3) {
    rgb[i] = fill.r;
    rgb[i + 1] = fill.g;
    rgb[i + 2] = fill.b;
  }
}

Eigen::Vector3f rgb_color(int r, int g, int b) { return Eigen::Vector3f(r, g, b) / 255.0f; }

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxSide = 16384;

// The camera: a right-handed view basis, and the map to pixel coordinates.
struct Camera {
  Eigen::Vector3d eye, right, up, forward;  // forward points into the scene
  bool ortho = false;
  double focal = 1;        // pixels per unit at depth 1 (perspective) or per unit (ortho)
  double cx = 0, cy = 0;   // principal point in pixels
  double near = 1e-9;

  // x, y in pixels, z = depth along forward.
  Eigen::Vector3d project(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - eye;
    const double z = d.dot(forward);
    const double s = ortho ? focal : focal / std::max(z, near);
    return {cx + s * d.dot(right), cy - s * d.dot(up), z};
  }
};

Eigen::Vector3d axis(UpAxis a) {
  switch (a) {
    case UpAxis::X: return Eigen::Vector3d::UnitX();
    case UpAxis::Z: return Eigen::Vector3d::UnitZ();
    default: return Eigen::Vector3d::UnitY();
  }
}

Camera make_camera(const Scene& scene, const View& view, int w, int h, double& radius) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  auto grow = [&](const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  for (const auto& p : scene.positions) grow(p);
  for (const auto& l : scene.lines) {
    grow(l.a);
    grow(l.b);
  }
  for (const auto& m : scene.markers) grow(m.position);
  if (!lo.allFinite()) lo = hi = Eigen::Vector3d::Zero();
  const Eigen::Vector3d center = view.look_at.allFinite() ? view.look_at : Eigen::Vector3d(0.5 * (lo + hi));
  radius = std::max(0.5 * (hi - lo).norm(), 1e-12);

  // Up axis u, front axis f (the next axis), side s = u x f.
  const Eigen::Vector3d u = axis(view.up);
  const Eigen::Vector3d f = view.up == UpAxis::X   ? Eigen::Vector3d(0, 1, 0)
                            : view.up == UpAxis::Y ? Eigen::Vector3d(0, 0, 1)
                                                   : Eigen::Vector3d(0, -1, 0);
  const Eigen::Vector3d s = u.cross(f);
  const double az = view.azimuth_deg * kPi / 180, el = view.elevation_deg * kPi / 180;
  const Eigen::Vector3d to_eye =
      (std::cos(el) * (std::cos(az) * f + std::sin(az) * s) + std::sin(el) * u).normalized();

  Camera cam;
  cam.ortho = view.fov_deg <= 0;
  const double usable = (1.0 - 2.0 * view.margin) * std::min(w, h);
  const double zoom = view.zoom > 0 ? view.zoom : 1.0;
  if (cam.ortho) {
    cam.eye = center + to_eye * 3.0 * radius;
    cam.focal = zoom * 0.5 * usable / radius;
  } else {
    // The bounding sphere fits the smaller side's field of view.
    const double half = std::clamp(view.fov_deg, 1.0, 170.0) * kPi / 360;
    const double dist = radius / std::sin(half) / zoom;
    cam.eye = center + to_eye * dist;
    cam.focal = 0.5 * usable / std::tan(half);
    cam.near = 1e-6 * radius;
  }
  cam.forward = -to_eye;
  // Looking straight along the up axis: take the front axis as up instead.
  Eigen::Vector3d up_hint = std::abs(to_eye.dot(u)) > 0.999 ? f : u;
  cam.right = cam.forward.cross(up_hint).normalized();
  cam.up = cam.right.cross(cam.forward).normalized();
  cam.cx = 0.5 * w;
  cam.cy = 0.5 * h;
  return cam;
}

struct Target {
  int w, h;
  std::vector<float> depth;
  std::vector<Eigen::Vector3f> color;
  Target(int w_, int h_, const Eigen::Vector3f& bg)
      : w(w_), h(h_), depth(size_t(w_) * h_, std::numeric_limits<float>::infinity()), color(size_t(w_) * h_, bg) {}
};

double edge_fn(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double x, double y) {
  return (b.x() - a.x()) * (y - a.y()) - (b.y() - a.y()) * (x - a.x());
}

void draw_triangle(Target& t, const Camera& cam, const Scene& scene, const Scene::Triangle& tri,
                   const Shading& shading) {
  std::array<Eigen::Vector3d, 3> p3;
  for (int k = 0; k < 3; ++k) p3[k] = scene.positions[tri.v[k]];
  Eigen::Vector3d n = tri.normal.squaredNorm() > 0 ? tri.normal : (p3[1] - p3[0]).cross(p3[2] - p3[0]);
  if (n.squaredNorm() <= 0) return;
  n.normalize();
  // Head light, two-sided: the view ray towards the triangle's centre.
  const Eigen::Vector3d centroid = (p3[0] + p3[1] + p3[2]) / 3.0;
  const Eigen::Vector3d ray = cam.ortho ? cam.forward : (centroid - cam.eye).normalized();
  const float light = float(shading.ambient + shading.diffuse * std::abs(n.dot(ray)));

  std::array<Eigen::Vector3d, 3> s;
  for (int k = 0; k < 3; ++k) {
    s[k] = cam.project(p3[k]);
    if (!cam.ortho && s[k].z() <= cam.near) return;  // behind the camera: skip (the default view never clips)
  }
  const double area = edge_fn(s[0], s[1], s[2].x(), s[2].y());
  if (std::abs(area) < 1e-12) return;
  const int x0 = std::max(0, int(std::floor(std::min({s[0].x(), s[1].x(), s[2].x()}))));
  const int x1 = std::min(t.w - 1, int(std::ceil(std::max({s[0].x(), s[1].x(), s[2].x()}))));
  const int y0 = std::max(0, int(std::floor(std::min({s[0].y(), s[1].y(), s[2].y()}))));
  const int y1 = std::min(t.h - 1, int(std::ceil(std::max({s[0].y(), s[1].y(), s[2].y()}))));
  // Perspective-correct interpolation: 1/z and attribute/z are affine on screen.
  std::array<double, 3> inv_z;
  for (int k = 0; k < 3; ++k) inv_z[k] = cam.ortho ? 1.0 : 1.0 / s[k].z();
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double px = x + 0.5, py = y + 0.5;
      double w0 = edge_fn(s[1], s[2], px, py) / area;
      double w1 = edge_fn(s[2], s[0], px, py) / area;
      double w2 = edge_fn(s[0], s[1], px, py) / area;
      if (w0 < 0 || w1 < 0 || w2 < 0) continue;
      double depth;
      if (cam.ortho) {
        depth = w0 * s[0].z() + w1 * s[1].z() + w2 * s[2].z();
      } else {
        const double iz = w0 * inv_z[0] + w1 * inv_z[1] + w2 * inv_z[2];
        depth = 1.0 / iz;
        w0 *= inv_z[0] * depth;
        w1 *= inv_z[1] * depth;
        w2 *= inv_z[2] * depth;
      }
      const size_t i = size_t(y) * t.w + x;
      if (depth >= t.depth[i]) continue;
      t.depth[i] = float(depth);
      const Eigen::Vector3f c = float(w0) * tri.color[0] + float(w1) * tri.color[1] + float(w2) * tri.color[2];
      t.color[i] = (c * light).cwiseMin(1.0f);
    }
}

// A thick depth-tested segment: discs of the line's width along it, every
// half pixel; each covered pixel passes if the line is not behind the surface.
void draw_line(Target& t, const Camera& cam, const Scene::Line& line, double width, double bias) {
  const Eigen::Vector3d a = cam.project(line.a), b = cam.project(line.b);
  if (!cam.ortho && (a.z() <= cam.near || b.z() <= cam.near)) return;
  const double len = std::hypot(b.x() - a.x(), b.y() - a.y());
  const int steps = std::max(1, int(std::ceil(len * 2.0)));
  const double r = 0.5 * width;
  const int ir = int(std::ceil(r));
  for (int k = 0; k <= steps; ++k) {
    const double f = double(k) / steps;
    const double x = a.x() + f * (b.x() - a.x()), y = a.y() + f * (b.y() - a.y());
    // Depth along the segment: 1/z is affine on screen under perspective.
    const double depth = cam.ortho ? a.z() + f * (b.z() - a.z()) : 1.0 / ((1 - f) / a.z() + f / b.z());
    for (int dy = -ir; dy <= ir; ++dy)
      for (int dx = -ir; dx <= ir; ++dx) {
        const int px = int(std::floor(x)) + dx, py = int(std::floor(y)) + dy;
        if (px < 0 || py < 0 || px >= t.w || py >= t.h) continue;
        const double ddx = px + 0.5 - x, ddy = py + 0.5 - y;
        if (ddx * ddx + ddy * ddy > r * r + 0.25) continue;
        const size_t i = size_t(py) * t.w + px;
        if (depth > double(t.depth[i]) + bias) continue;
        t.color[i] = line.color;
      }
  }
}

// A disc with a dark rim, drawn when its centre is not hidden by the surface.
void draw_marker(Target& t, const Camera& cam, const Scene::Marker& m, double radius, double bias) {
  const Eigen::Vector3d c = cam.project(m.position);
  if (!cam.ortho && c.z() <= cam.near) return;
  const int cx = int(std::floor(c.x())), cy = int(std::floor(c.y()));
  // Hidden if the surface around the centre is in front of it.
  double front = std::numeric_limits<double>::infinity();
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const int px = cx + dx, py = cy + dy;
      if (px < 0 || py < 0 || px >= t.w || py >= t.h) continue;
      front = std::min(front, double(t.depth[size_t(py) * t.w + px]));
    }
  if (c.z() > front + bias) return;
  const int ir = int(std::ceil(radius)) + 1;
  const double rim = std::max(1.0, 0.25 * radius);
  const Eigen::Vector3f dark(0.1f, 0.1f, 0.1f);
  for (int dy = -ir; dy <= ir; ++dy)
    for (int dx = -ir; dx <= ir; ++dx) {
      const int px = cx + dx, py = cy + dy;
      if (px < 0 || py < 0 || px >= t.w || py >= t.h) continue;
      const double d = std::hypot(px + 0.5 - c.x(), py + 0.5 - c.y());
      if (d > radius) continue;
      t.color[size_t(py) * t.w + px] = d > radius - rim ? dark : m.color;
    }
}

uint8_t to_byte(float v) { return uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

}  // namespace

Image render(const Scene& scene, const View& view, const Shading& shading) {
  if (view.width <= 0 || view.height <= 0 || view.width > kMaxSide || view.height > kMaxSide)
    throw InvalidInput("picture size " + std::to_string(view.width) + "x" + std::to_string(view.height) +
                       " is outside 1.." + std::to_string(kMaxSide));
  const int ss = std::clamp(view.supersample, 1, 4);
  const int w = view.width * ss, h = view.height * ss;
  const int nv = int(scene.positions.size());
  for (size_t i = 0; i < scene.triangles.size(); ++i)
    for (int v : scene.triangles[i].v)
      if (v < 0 || v >= nv)
        throw InvalidInput("picture: triangle " + std::to_string(i) + " names vertex " + std::to_string(v) +
                           " of " + std::to_string(nv));

  double radius = 1;
  const Camera cam = make_camera(scene, view, w, h, radius);
  const Eigen::Vector3f bg(view.background.r / 255.0f, view.background.g / 255.0f, view.background.b / 255.0f);
  Target t(w, h, bg);
  for (const auto& tri : scene.triangles) draw_triangle(t, cam, scene, tri, shading);
  const double bias = shading.depth_bias * radius;
  for (const auto& l : scene.lines) draw_line(t, cam, l, l.width_px * ss, bias);
  for (const auto& m : scene.markers) draw_marker(t, cam, m, m.radius_px * ss, 4 * bias);

  Image img(view.width, view.height, view.background);
  const float norm = 1.0f / float(ss * ss);
  for (int y = 0; y < view.height; ++y)
    for (int x = 0; x < view.width; ++x) {
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      for (int j = 0; j < ss; ++j)
        for (int i = 0; i < ss; ++i) sum += t.color[size_t(y * ss + j) * w + (x * ss + i)];
      sum *= norm;
      img.set(x, y, {to_byte(sum.x()), to_byte(sum.y()), to_byte(sum.z())});
    }
  return img;
}

}  // namespace wq
