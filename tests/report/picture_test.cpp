// The pictures: PNG round trip, size, and pixels where the mesh is.
#include <gtest/gtest.h>

#include <png.h>

#include <cstring>

#include "core/common/errors.h"
#include "core/report/pictures.h"
#include "core/report/png.h"
#include "report_test_meshes.h"

namespace wq {
namespace {

// Decodes with libpng's simplified API, independently of decode_png.
Image decode_with_libpng(const std::string& bytes) {
  png_image img;
  std::memset(&img, 0, sizeof img);
  img.version = PNG_IMAGE_VERSION;
  EXPECT_NE(png_image_begin_read_from_memory(&img, bytes.data(), bytes.size()), 0) << img.message;
  img.format = PNG_FORMAT_RGB;
  Image out(int(img.width), int(img.height), Rgb{});
  EXPECT_NE(png_image_finish_read(&img, nullptr, out.rgb.data(), 0, nullptr), 0) << img.message;
  png_image_free(&img);
  return out;
}

TEST(Png, RoundTripKeepsEveryPixel) {
  Image img(37, 21, Rgb{1, 2, 3});
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) img.set(x, y, Rgb{uint8_t(x * 7), uint8_t(y * 11), uint8_t(x ^ y)});
  const std::string bytes = encode_png(img);
  const Image back = decode_png(bytes);
  ASSERT_EQ(back.width, 37);
  ASSERT_EQ(back.height, 21);
  EXPECT_EQ(back.rgb, img.rgb);
  EXPECT_EQ(decode_with_libpng(bytes).rgb, img.rgb);
}

TEST(Png, RejectsWhatIsNotAPng) {
  EXPECT_THROW(decode_png("not a png at all"), InvalidInput);
  Image img(8, 8, Rgb{9, 9, 9});
  std::string bytes = encode_png(img);
  bytes.resize(bytes.size() / 2);
  EXPECT_THROW(decode_png(bytes), InvalidInput);
}

TEST(Picture, QuadCubeRendersAtTheRequestedSizeAndIsNotBlank) {
  const QuadMesh cube = make_quad_cube(4);
  View view;
  view.width = 320;
  view.height = 240;
  const Image img = render_quad_mesh(cube, view);
  const std::string bytes = encode_png(img);
  const Image png = decode_with_libpng(bytes);
  ASSERT_EQ(png.width, 320);
  ASSERT_EQ(png.height, 240);
  EXPECT_EQ(png.rgb, img.rgb);
  // The centre of the picture is on the cube, the corners are background.
  EXPECT_NE(png.at(160, 120), view.background);
  EXPECT_EQ(png.at(0, 0), view.background);
  EXPECT_EQ(png.at(319, 239), view.background);
  // The object fills a good part of the picture but stays inside the margin.
  int covered = 0, min_x = 320, max_x = -1;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x)
      if (png.at(x, y) != view.background) {
        ++covered;
        min_x = std::min(min_x, x);
        max_x = std::max(max_x, x);
      }
  EXPECT_GT(covered, 240 * 240 / 5);
  EXPECT_GT(min_x, 0);
  EXPECT_LT(max_x, 319);
  // Edges are drawn: dark pixels exist; the 8 valence-3 corners are blue markers.
  int dark = 0, blue = 0;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) {
      const Rgb c = png.at(x, y);
      if (c.r < 90 && c.g < 90 && c.b < 90) ++dark;
      if (c.b > 180 && c.r < 80) ++blue;
    }
  EXPECT_GT(dark, 200);
  EXPECT_GT(blue, 10);
}

TEST(Picture, ViewsFromOppositeSidesDiffer) {
  const QuadMesh grid = make_quad_grid(3, 3, 1.0, 1.0);
  View a, b;
  a.width = b.width = 64;
  a.height = b.height = 64;
  a.up = b.up = UpAxis::Z;
  a.elevation_deg = 60;
  b.elevation_deg = -60;
  b.azimuth_deg = 200;
  const Image ia = render_quad_mesh(grid, a), ib = render_quad_mesh(grid, b);
  EXPECT_NE(ia.rgb, ib.rgb);
  EXPECT_NE(ia.at(32, 32), a.background);
  EXPECT_NE(ib.at(32, 32), b.background);
  // Straight down the up axis still works (the camera picks another up).
  View top = a;
  top.elevation_deg = 90;
  EXPECT_NE(render_quad_mesh(grid, top).at(32, 32), top.background);
}

TEST(Picture, LookAtMovesTheCentreOfThePicture) {
  // A 3 x 3 grid on [0,3]^2 seen from above, 4x closer than the whole view.
  const QuadMesh grid = make_quad_grid(3, 3, 3.0, 3.0);
  View view;
  view.width = view.height = 64;
  view.up = UpAxis::Z;
  view.elevation_deg = 90;
  view.fov_deg = 0;
  view.zoom = 4;
  const Image centred = render_quad_mesh(grid, view);
  EXPECT_NE(centred.at(32, 32), view.background);
  // Looking at the bounding-box centre is the default view.
  view.look_at = Eigen::Vector3d(1.5, 1.5, 0);
  EXPECT_EQ(render_quad_mesh(grid, view).rgb, centred.rgb);
  // Looking at a point beside the grid: the centre of the picture is empty,
  // and the grid's corner (0,0) is still in the picture.
  view.look_at = Eigen::Vector3d(-0.4, -0.4, 0);
  const Image beside = render_quad_mesh(grid, view);
  EXPECT_EQ(beside.at(32, 32), view.background);
  auto covered = [&](const Image& img) {
    int n = 0;
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x) n += img.at(x, y) != view.background;
    return n;
  };
  EXPECT_GT(covered(beside), 50);
  EXPECT_LT(covered(beside), covered(centred) / 2);
}

TEST(Picture, RejectsBadSizes) {
  View v;
  v.width = 0;
  EXPECT_THROW(render_quad_mesh(make_quad_grid(1, 1, 1, 1), v), InvalidInput);
  EXPECT_THROW(parse_up_axis("w"), InvalidInput);
  EXPECT_EQ(parse_up_axis("Z"), UpAxis::Z);
}

}  // namespace
}  // namespace wq
