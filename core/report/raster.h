#pragma once
// A headless software rasterizer for the report's pictures (no GPU, no
// display): z-buffered triangles with Lambert shading from a head light,
// depth-tested lines and marker discs, supersampled for smooth edges.
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace wq {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
  bool operator!=(const Rgb& o) const { return !(*this == o); }
};

// 8-bit RGB, rows top to bottom.
struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
  Image() = default;
  Image(int w, int h, Rgb fill);
  Rgb at(int x, int y) const {
    const size_t i = 3 * (size_t(y) * width + x);
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
  void set(int x, int y, Rgb c) {
    const size_t i = 3 * (size_t(y) * width + x);
    rgb[i] = c.r;
    rgb[i + 1] = c.g;
    rgb[i + 2] = c.b;
  }
};

enum class UpAxis { X, Y, Z };

// Where the camera looks from. The default frames the whole object: the
// camera looks at the bounding-box centre from outside its bounding sphere.
struct View {
  int width = 1200, height = 900;
  double azimuth_deg = 35.0;    // around the up axis, from the +front axis
  double elevation_deg = 25.0;  // above the horizontal plane
  UpAxis up = UpAxis::Y;
  double fov_deg = 30.0;  // vertical field of view; <= 0 = orthographic
  double zoom = 1.0;      // > 1 moves closer
  // The point the camera looks at; NaN = the bounding-box centre. Zoom is
  // still relative to the whole object, so a region can be looked at closely.
  Eigen::Vector3d look_at = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  double margin = 0.04;   // empty border, fraction of the smaller side
  int supersample = 2;    // rendered at this factor, box-filtered down
  Rgb background{255, 255, 255};
};

// What to draw, in one coordinate frame.
struct Scene {
  std::vector<Eigen::Vector3d> positions;
  struct Triangle {
    std::array<int, 3> v{};
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // flat-shading normal; zero = from the corners
    std::array<Eigen::Vector3f, 3> color{};             // per corner, linear 0..1
  };
  std::vector<Triangle> triangles;
  struct Line {
    Eigen::Vector3d a, b;
    Eigen::Vector3f color;
    double width_px = 1.0;
  };
  std::vector<Line> lines;
  struct Marker {
    Eigen::Vector3d position;
    Eigen::Vector3f color;
    double radius_px = 4.0;
  };
  std::vector<Marker> markers;
};

struct Shading {
  double ambient = 0.35;
  double diffuse = 0.65;
  // Lines and markers pass the depth test this far behind the surface,
  // relative to the scene's bounding radius (they lie on it).
  double depth_bias = 0.004;
};

// Throws InvalidInput for a size that is not positive or above 16384, or a
// scene index out of range.
Image render(const Scene& scene, const View& view, const Shading& shading = {});

Eigen::Vector3f rgb_color(int r, int g, int b);

}  // namespace wq
