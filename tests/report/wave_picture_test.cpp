// The wave picture, from memory and from a --dump directory written by the
// wave and msc stages' own dump functions.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <unistd.h>

#include "core/mesh/primitives.h"
#include "core/msc/dump.h"
#include "core/report/dump_scene.h"
#include "core/report/pictures.h"
#include "core/wave/dump.h"

namespace wq {
namespace {

// A flat grid with cc = cos(pi x / 0.5) cos(pi y / 0.5) on [0,1]^2: a
// maximum at the centre (0.5, 0.5), minima at (0, 0.5), (1, 0.5), (0.5, 0), (0.5, 1).
struct WaveFixture {
  Surface surface = surface_as_is(make_grid(20, 20, 1.0, 1.0));
  WaveResult wave;
  QuasiDualComplex complex;
  int centre = -1, left = -1;
  WaveFixture() {
    for (auto v : surface.mesh.vertices()) {
      const auto p = surface.mesh.point(v);
      const double cc = std::cos(2 * M_PI * p[0]) * std::cos(2 * M_PI * p[1]);
      wave.f.emplace_back(cc, 0, 0, 0);
      wave.vertex_residual.push_back(1e-6);
      if (std::abs(p[0] - 0.5) < 1e-9 && std::abs(p[1] - 0.5) < 1e-9) centre = v.idx();
      if (std::abs(p[0]) < 1e-9 && std::abs(p[1] - 0.5) < 1e-9) left = v.idx();
    }
    complex.nodes = {{centre, true}, {left, false}};
    complex.critical_points = {{centre, CriticalKind::Maximum, 1, false}, {left, CriticalKind::Minimum, 1, true}};
    // A quasi-dual edge along y = 0.5 from the minimum to the maximum.
    QuasiDualEdge e;
    e.from = 1;
    e.to = 0;
    for (auto v : surface.mesh.vertices()) {
      const auto p = surface.mesh.point(v);
      if (std::abs(p[1] - 0.5) < 1e-9 && p[0] <= 0.5 + 1e-9) e.vertices.push_back(v.idx());
    }
    std::sort(e.vertices.begin(), e.vertices.end(), [&](int a, int b) {
      return surface.mesh.point(TriMesh::VertexHandle(a))[0] < surface.mesh.point(TriMesh::VertexHandle(b))[0];
    });
    complex.edges.push_back(e);
    complex.face_chart.assign(surface.mesh.n_faces(), 0);
  }
};

TEST(WavePicture, MarksExtremaAndEdges) {
  WaveFixture fx;
  ASSERT_GE(fx.centre, 0);
  ASSERT_GE(fx.left, 0);
  const Scene s = wave_scene(fx.surface, fx.wave, &fx.complex);
  EXPECT_EQ(s.triangles.size(), fx.surface.mesh.n_faces());
  ASSERT_EQ(s.markers.size(), 2u);
  EXPECT_EQ(s.lines.size(), 10u);  // 11 vertices from x = 0 to 0.5

  // Looking straight down: the centre of the picture is the maximum's red marker.
  View view;
  view.width = view.height = 101;
  view.up = UpAxis::Z;
  view.elevation_deg = 90;
  view.fov_deg = 0;
  PictureStyle style;
  const Image img = render(s, view);
  const Rgb c = img.at(50, 50);
  EXPECT_GT(c.r, 180);
  EXPECT_LT(c.g, 80);
  EXPECT_LT(c.b, 80);
  // Without the complex: the wave's own colour at the maximum (cc = 1).
  const Image bare = render_wave(fx.surface, fx.wave, nullptr, view);
  const Rgb w = bare.at(50, 50);
  EXPECT_GT(w.r, w.b);  // wave_high is orange, not blue

  WaveResult short_wave = fx.wave;
  short_wave.f.pop_back();
  EXPECT_ANY_THROW(wave_scene(fx.surface, short_wave, nullptr));
}

TEST(WavePicture, DumpDirectoryGivesTheSameScene) {
  WaveFixture fx;
  const auto dir = std::filesystem::temp_directory_path() / ("wavequad_dump_" + std::to_string(::getpid()));
  dump_wave(dir.string(), fx.surface, fx.wave);
  dump_msc(dir.string(), fx.surface, fx.complex);
  const Scene from_dump = wave_scene_from_dump(dir.string());
  const Scene direct = wave_scene(fx.surface, fx.wave, &fx.complex);
  std::filesystem::remove_all(dir);

  ASSERT_EQ(from_dump.positions.size(), direct.positions.size());
  for (size_t i = 0; i < direct.positions.size(); ++i)
    EXPECT_NEAR((from_dump.positions[i] - direct.positions[i]).norm(), 0.0, 1e-6);  // float in the dump
  ASSERT_EQ(from_dump.triangles.size(), direct.triangles.size());
  for (size_t i = 0; i < direct.triangles.size(); ++i) {
    EXPECT_EQ(from_dump.triangles[i].v, direct.triangles[i].v);
    EXPECT_NEAR((from_dump.triangles[i].color[0] - direct.triangles[i].color[0]).norm(), 0.0, 1e-6);
  }
  EXPECT_EQ(from_dump.lines.size(), direct.lines.size());
  ASSERT_EQ(from_dump.markers.size(), 2u);  // the critical points: one maximum, one minimum
  EXPECT_NEAR((from_dump.markers[0].position - direct.markers[0].position).norm(), 0.0, 1e-5);

  EXPECT_ANY_THROW(wave_scene_from_dump((dir / "missing").string()));
}

}  // namespace
}  // namespace wq
