// Draco codec: exact mode is bit-exact and keeps order; compact mode keeps
// the quantization error bound and recovers order and polygons; anything
// that is not a Draco mesh is refused.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include <draco/compression/encode.h>
#include <draco/point_cloud/point_cloud.h>

#include "core/common/errors.h"
#include "core/mesh/draco_codec.h"
#include "core/mesh/io.h"

using namespace wq;

namespace {

// A quad-dominant grid with a few triangles and a pentagon, and an
// unreferenced vertex at the end; irrational coordinates.
PolygonSoup mixed_soup(int n) {
  PolygonSoup s;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) s.points.emplace_back(i * 0.1 + std::sin(j) * 1e-3, j / 3.0, std::sqrt(2.0 + i * j));
  auto id = [&](int i, int j) { return int64_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      if ((i + j) % 5 == 0) {
        s.polygons.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        s.polygons.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      } else {
        s.polygons.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
      }
    }
  return s;
}

void expect_bit_exact(const PolygonSoup& a, const PolygonSoup& b) {
  ASSERT_EQ(a.points.size(), b.points.size());
  for (size_t i = 0; i < a.points.size(); ++i)
    ASSERT_EQ(std::memcmp(a.points[i].data(), b.points[i].data(), 24), 0) << "vertex " << i;
  EXPECT_EQ(a.polygons, b.polygons);
}

}  // namespace

TEST(DracoExact, RoundTripsBitForBitKeepingOrder) {
  PolygonSoup s = mixed_soup(12);
  s.points.emplace_back(1.0 / 3.0, M_PI, -0.0);  // unreferenced
  expect_bit_exact(s, decode_draco(encode_draco(s)));
}

TEST(DracoExact, RealMeshRoundTrips) {
  PolygonSoup s = read_mesh(WAVEQUAD_TEST_DATA "/fandisk.off");
  expect_bit_exact(s, decode_draco(encode_draco(s)));
}

TEST(DracoExact, QuadCubeComesBackAsTheSameQuads) {
  PolygonSoup s = read_mesh(WAVEQUAD_TEST_DATA "/cube_quads.obj");
  PolygonSoup r = decode_draco(encode_draco(s));
  EXPECT_EQ(r.polygons, s.polygons);
}

TEST(DracoCompact, ErrorBoundOrderAndPolygonsRecovered) {
  PolygonSoup s = mixed_soup(20);
  Eigen::Vector3d lo = s.points[0], hi = s.points[0];
  for (auto& p : s.points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const double diag = (hi - lo).norm();
  // Up to ~16 bits; beyond that the float32 positions Draco quantizes add
  // rounding of the same order as the quantization step.
  for (int bits : {8, 11, 14, 16}) {
    SCOPED_TRACE(bits);
    DracoOptions o;
    o.mode = DracoOptions::Compact;
    o.quantization_bits = bits;
    const std::string bytes = encode_draco(s, o);
    PolygonSoup r = decode_draco(bytes);
    ASSERT_EQ(r.points.size(), s.points.size());
    EXPECT_EQ(r.polygons, s.polygons);
    double worst = 0;
    for (size_t i = 0; i < s.points.size(); ++i)
      worst = std::max(worst, (r.points[i] - s.points[i]).cwiseAbs().maxCoeff());
    EXPECT_LE(worst, diag / std::ldexp(1.0, bits + 1)) << "per-coordinate error";
    EXPECT_GT(worst, 0.0);  // it really was quantized
  }
}

TEST(DracoCompact, SmallerThanExactOnARealMesh) {
  PolygonSoup s = read_mesh(WAVEQUAD_TEST_DATA "/fandisk.off");
  DracoOptions o;
  o.mode = DracoOptions::Compact;
  const std::string c = encode_draco(s, o), e = encode_draco(s);
  EXPECT_LT(c.size(), e.size() / 2);
  PolygonSoup r = decode_draco(c);
  EXPECT_EQ(r.polygons, s.polygons);
}

TEST(DracoCompact, UnreferencedVerticesAreDroppedKeepingOrder) {
  PolygonSoup s;
  s.points = {{9, 9, 9}, {0, 0, 0}, {1, 0, 0}, {5, 5, 5}, {0, 1, 0}};
  s.polygons = {{1, 2, 4}};
  DracoOptions o;
  o.mode = DracoOptions::Compact;
  o.quantization_bits = 20;
  PolygonSoup r = decode_draco(encode_draco(s, o));
  ASSERT_EQ(r.points.size(), 3u);
  EXPECT_NEAR(r.points[1][0], 1.0, 1e-5);
  EXPECT_EQ(r.polygons, (std::vector<std::vector<int64_t>>{{0, 1, 2}}));
}

TEST(DracoDecode, RefusesPointCloudsGarbageAndTruncation) {
  draco::PointCloud pc;
  pc.set_num_points(3);
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, 12, 0);
  int id = pc.AddAttribute(ga, true, 3);
  for (uint32_t i = 0; i < 3; ++i) {
    float p[3] = {float(i), 0, 0};
    pc.attribute(id)->SetAttributeValue(draco::AttributeValueIndex(i), p);
  }
  draco::Encoder enc;
  draco::EncoderBuffer buf;
  ASSERT_TRUE(enc.EncodePointCloudToBuffer(pc, &buf).ok());
  try {
    decode_draco(std::string_view(buf.data(), buf.size()));
    FAIL() << "a point cloud was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("point cloud"), std::string::npos) << e.what();
  }
  EXPECT_THROW(decode_draco("not draco at all"), InvalidInput);
  EXPECT_THROW(decode_draco(""), InvalidInput);
  const std::string good = encode_draco(mixed_soup(4));
  for (size_t cut : {size_t(5), size_t(12), good.size() / 2, good.size() - 1})
    EXPECT_THROW(decode_draco(std::string_view(good).substr(0, cut)), InvalidInput) << cut;
}

TEST(DracoEncode, RefusesWhatItCannotCarry) {
  PolygonSoup s;
  s.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  s.polygons = {{0, 1, 7}};
  EXPECT_THROW(encode_draco(s), InvalidInput);
  s.polygons = {{0, 1}};
  EXPECT_THROW(encode_draco(s), InvalidInput);
  s.polygons = {{0, 1, 2}};
  s.points[0][0] = NAN;
  EXPECT_THROW(encode_draco(s), InvalidInput);
  s.points[0][0] = 0;
  DracoOptions o;
  o.mode = DracoOptions::Compact;
  o.quantization_bits = 0;
  EXPECT_THROW(encode_draco(s, o), InvalidInput);
}

TEST(DracoExact, KeepsDegenerateAndDuplicateFaces) {
  // Exact mode carries whatever the soup holds; validation happens later.
  PolygonSoup s;
  s.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  s.polygons = {{0, 1, 2}, {0, 1, 2}, {0, 0, 1}, {2, 1, 3, 3}, {1, 1, 1}};
  expect_bit_exact(s, decode_draco(encode_draco(s)));
}

TEST(DracoEncode, RefusesAMeshWithoutFaces) {
  PolygonSoup s;
  s.points = {{1, 2, 3}};
  EXPECT_THROW(encode_draco(s), InvalidInput);
}
