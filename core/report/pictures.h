#pragma once
// The report's pictures: the quad mesh shaded with its edges and its
// singularities marked by valence, and the wave on the input mesh with its
// maxima, minima and quasi-dual edges (like the paper's figures).
#include <string>

#include "core/mesh/surface.h"
#include "core/msc/quasi_dual.h"
#include "core/report/raster.h"
#include "core/wave/wave.h"

namespace wq {

struct PictureStyle {
  Eigen::Vector3f surface = rgb_color(196, 208, 226);
  Eigen::Vector3f edges = rgb_color(40, 44, 52);
  double edge_width_px = 1.0;
  bool draw_edges = true;
  bool mark_singularities = true;
  Eigen::Vector3f valence3 = rgb_color(30, 90, 230);
  Eigen::Vector3f valence5 = rgb_color(225, 30, 30);
  Eigen::Vector3f valence_other = rgb_color(0, 0, 0);
  double marker_radius_px = 4.5;
  // The wave picture.
  Eigen::Vector3f wave_low = rgb_color(70, 120, 200);    // cc = -1
  Eigen::Vector3f wave_mid = rgb_color(245, 245, 240);   // cc = 0
  Eigen::Vector3f wave_high = rgb_color(235, 170, 80);   // cc = +1
  Eigen::Vector3f maximum = rgb_color(230, 20, 20);
  Eigen::Vector3f minimum = rgb_color(20, 40, 230);
  Eigen::Vector3f quasi_dual_edge = rgb_color(200, 0, 0);
  double quasi_dual_width_px = 2.0;
  double extremum_radius_px = 4.0;
};

// The quad mesh's faces (flat-shaded by their own normals), edges and
// singular vertices (find_singularities) as a scene.
Scene quad_mesh_scene(const QuadMesh& mesh, const PictureStyle& style = {});

// The input surface coloured by the wave cc (per vertex), its extrema (the
// quasi-dual nodes, or the critical points when the complex has no nodes)
// and the quasi-dual edges. Positions in input units. complex may be null.
Scene wave_scene(const Surface& surface, const WaveResult& wave, const QuasiDualComplex* complex,
                 const PictureStyle& style = {});

Image render_quad_mesh(const QuadMesh& mesh, const View& view = {}, const PictureStyle& style = {});
Image render_wave(const Surface& surface, const WaveResult& wave, const QuasiDualComplex* complex,
                  const View& view = {}, const PictureStyle& style = {});

// "x", "y", "z" (any case) -> axis; throws InvalidInput otherwise.
UpAxis parse_up_axis(const std::string& name);

}  // namespace wq
