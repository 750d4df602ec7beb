// Readers and writers: every format and variant the issue lists, format by
// content, limits, and bad bytes refused with a message that says where.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "core/common/errors.h"
#include "core/mesh/io.h"
#include "core/mesh/readers.h"

using namespace wq;

namespace {

std::vector<std::vector<int64_t>> P(std::initializer_list<std::vector<int64_t>> l) { return l; }

template <class T>
void put(std::string& s, T v, bool big_endian = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  s.append(b, sizeof(T));
}

std::string message_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ReadOff, PlainWithCommentsAndColours) {
  const std::string off =
      "# a comment\nCOFF\n# counts next\n4 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n"
      "1 1 0 0 0 255 255\n0 1 0 9 9 9 9\n3 0 1 2  # trailing\n3 0 2 3 1 0 0\n";
  PolygonSoup s = read_mesh_bytes(off, "x.off");
  ASSERT_EQ(s.points.size(), 4u);
  EXPECT_EQ(s.points[2], Eigen::Vector3d(1, 1, 0));
  EXPECT_EQ(s.polygons, P({{0, 1, 2}, {0, 2, 3}}));
}

TEST(ReadOff, CountsOnHeaderLineAndPolygons) {
  PolygonSoup s = read_mesh_bytes("NOFF 4 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n4 0 1 2 3\n", "");
  EXPECT_EQ(s.polygons, P({{0, 1, 2, 3}}));
}

TEST(ReadOff, RefusesTruncatedAndOddVariants) {
  EXPECT_THROW(read_mesh_bytes("OFF\n3 1 0\n0 0 0\n1 0 0\n", "a.off"), InvalidInput);
  EXPECT_THROW(read_mesh_bytes("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "a.off"), InvalidInput);
  EXPECT_THROW(read_mesh_bytes("4OFF\n1 0 0\n0 0 0 0\n", "a.off"), Unsupported);
  EXPECT_THROW(read_mesh_bytes("OFF BINARY\n", "a.off"), Unsupported);
  const std::string msg = message_of([] { read_mesh_bytes("OFF\n2 0 0\n0 0 0\n1 x 0\n", "a.off"); });
  EXPECT_NE(msg.find("line 4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("vertex 1"), std::string::npos) << msg;
}

TEST(ReadOff, NonFiniteAndHugeIndicesSurviveToValidation) {
  PolygonSoup s = read_mesh_bytes("OFF\n3 1 0\nnan 0 0\n1 inf 0\n0 1 0\n3 0 1 99999999999\n", "a.off");
  EXPECT_TRUE(std::isnan(s.points[0][0]));
  EXPECT_TRUE(std::isinf(s.points[1][1]));
  EXPECT_EQ(s.polygons[0][2], 99999999999LL);
}

TEST(ReadObj, IndexFormsNegativeIndicesPolygonsAndMissingMtl) {
  const std::string obj =
      "mtllib missing.mtl\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
      "usemtl none\ns off\nf 1/1/1 2/1/1 3/1/1\nf 1//1 3//1 4//1\nf -4 -3 -2 -1\nf 1/1 2/1 3/1 # comment\n";
  PolygonSoup s = read_mesh_bytes(obj, "thing.obj");
  ASSERT_EQ(s.points.size(), 4u);
  EXPECT_EQ(s.polygons, P({{0, 1, 2}, {0, 2, 3}, {0, 1, 2, 3}, {0, 1, 2}}));
}

TEST(ReadObj, IndexZeroAndTooNegativeBecomeOutOfRange) {
  PolygonSoup s = read_mesh_bytes("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\nf -5 1 2\n", "a.obj");
  EXPECT_EQ(s.polygons[0][0], -1);
  EXPECT_EQ(s.polygons[1][0], -1);
  EXPECT_THROW(read_mesh_bytes("v 0 0\n", "a.obj"), InvalidInput);
  EXPECT_THROW(read_mesh_bytes("v 0 0 0\nf 1 a 2\n", "a.obj"), InvalidInput);
}

namespace {

// A quad and a triangle as binary PLY, with an extra element and extra
// properties, the given index type and endianness.
std::string binary_ply(bool big, const std::string& index_type, const std::string& count_type) {
  std::string h = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\ncomment test\nelement vertex 5\nproperty double x\nproperty float confidence\n"
                  "property double y\nproperty double z\nelement material 2\nproperty uchar r\nproperty list uchar "
                  "float coeffs\nelement face 2\nproperty list " +
                  count_type + " " + index_type + " vertex_indices\nproperty uchar flags\nend_header\n";
  std::string s = h;
  const double xyz[5][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.1, 0.2, 1e-300}};
  for (auto& p : xyz) {
    put(s, p[0], big);
    put(s, 0.5f, big);
    put(s, p[1], big);
    put(s, p[2], big);
  }
  for (int m = 0; m < 2; ++m) {
    put(s, uint8_t(7));
    put(s, uint8_t(2));
    put(s, 1.0f, big);
    put(s, 2.0f, big);
  }
  auto put_count = [&](int n) {
    if (count_type == "uchar") put(s, uint8_t(n));
    else if (count_type == "ushort") put(s, uint16_t(n), big);
    else put(s, int32_t(n), big);
  };
  auto put_index = [&](int i) {
    if (index_type == "uchar") put(s, uint8_t(i));
    else if (index_type == "ushort") put(s, uint16_t(i), big);
    else if (index_type == "short") put(s, int16_t(i), big);
    else if (index_type == "uint") put(s, uint32_t(i), big);
    else put(s, int32_t(i), big);
  };
  put_count(4);
  for (int i : {0, 1, 2, 3}) put_index(i);
  put(s, uint8_t(0));
  put_count(3);
  for (int i : {0, 2, 4}) put_index(i);
  put(s, uint8_t(1));
  return s;
}

}  // namespace

TEST(ReadPly, BinaryBothEndiansEveryIndexType) {
  for (bool big : {false, true})
    for (std::string it : {"uchar", "short", "ushort", "int", "uint"})
      for (std::string ct : {"uchar", "ushort", "int"}) {
        SCOPED_TRACE(std::string(big ? "BE " : "LE ") + it + " " + ct);
        PolygonSoup s = read_mesh_bytes(binary_ply(big, it, ct), "");
        ASSERT_EQ(s.points.size(), 5u);
        EXPECT_EQ(s.points[4], Eigen::Vector3d(0.1, 0.2, 1e-300));  // doubles kept exactly
        EXPECT_EQ(s.polygons, P({{0, 1, 2, 3}, {0, 2, 4}}));
      }
}

TEST(ReadPly, AsciiWithVertexIndexName) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nelement face 1\nproperty list uchar int vertex_index\nend_header\n"
      "0 0 0 1\n1 0 0 2\n0 1 0 3\n3 0 1 2\n";
  PolygonSoup s = read_mesh_bytes(ply, "");
  EXPECT_EQ(s.polygons, P({{0, 1, 2}}));
}

TEST(ReadPly, TriangleStripsWithRestarts) {
  // Strip 0 1 2 3 4 -> (0,1,2) (2,1,3) (2,3,4); restart; 5 6 7 -> (5,6,7);
  // a stitching triangle with a repeated index is skipped.
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
      "element tristrips 1\nproperty list int int vertex_indices\nend_header\n";
  for (int i = 0; i < 8; ++i) {
    put(s, float(i));
    put(s, float(i % 2));
    put(s, 0.0f);
  }
  const int strip[] = {0, 1, 2, 3, 4, -1, 5, 6, 7, 7};
  put(s, int32_t(10));
  for (int i : strip) put(s, int32_t(i));
  PolygonSoup m = read_mesh_bytes(s, "");
  EXPECT_EQ(m.polygons, P({{0, 1, 2}, {2, 1, 3}, {2, 3, 4}, {5, 6, 7}}));
}

TEST(ReadPly, RefusesLiesAndTruncation) {
  std::string good = binary_ply(false, "int", "uchar");
  EXPECT_THROW(read_mesh_bytes(good.substr(0, good.size() - 3), ""), InvalidInput);
  const std::string lie =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0000";
  EXPECT_THROW(read_mesh_bytes(lie, ""), InvalidInput);
  EXPECT_THROW(read_mesh_bytes("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n", ""),
               InvalidInput);  // no y, z
  EXPECT_THROW(read_mesh_bytes("ply\nformat ascii 1.0\nelement vertex 1\n", ""), InvalidInput);  // no end_header
  const std::string msg = message_of([&] { read_mesh_bytes(good.substr(0, good.size() - 3), ""); });
  EXPECT_NE(msg.find("PLY byte"), std::string::npos) << msg;
}

TEST(ReadStl, AsciiAndBinaryEvenWithSolidHeader) {
  const std::string ascii =
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
      "facet normal 0 0 1\n outer loop\n vertex 1 0 0\n vertex 1 1 0\n vertex 0 1 0\n endloop\n endfacet\nendsolid t\n";
  PolygonSoup a = read_mesh_bytes(ascii, "");
  EXPECT_EQ(a.points.size(), 6u);
  EXPECT_EQ(a.polygons, P({{0, 1, 2}, {3, 4, 5}}));

  std::string bin = "solid but binary";
  bin.resize(80, ' ');
  put(bin, uint32_t(2));
  for (int t = 0; t < 2; ++t) {
    for (int k = 0; k < 3; ++k) put(bin, 0.0f);
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) put(bin, float(t + c * (k == 0)));
    put(bin, uint16_t(0));
  }
  PolygonSoup b = read_mesh_bytes(bin, "x.stl");
  EXPECT_EQ(b.points.size(), 6u);
  EXPECT_EQ(b.points[3], Eigen::Vector3d(1, 1, 1));  // triangle 1, corner 0
  EXPECT_EQ(b.points[4], Eigen::Vector3d(2, 1, 1));
}

TEST(Formats, ByContentNotExtension) {
  EXPECT_EQ(format_from_content("ply\nformat ascii 1.0\n"), MeshFormat::Ply);
  EXPECT_EQ(format_from_content("# c\n\nOFF\n"), MeshFormat::Off);
  EXPECT_EQ(format_from_content("# blender\nv 1 2 3\n"), MeshFormat::Obj);
  EXPECT_EQ(format_from_content("DRACO\x02\x02"), MeshFormat::Draco);
  EXPECT_EQ(format_from_content("hello"), MeshFormat::Unknown);
  // An OBJ named .ply still reads as OBJ.
  PolygonSoup s = read_mesh_bytes("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "wrong.ply");
  EXPECT_EQ(s.polygons.size(), 1u);
  EXPECT_THROW(read_mesh_bytes("hello", "x.unknown"), InvalidInput);
}

TEST(Limits, EachLimitIsNamed) {
  ReadOptions o;
  o.max_vertices = 2;
  std::string msg = message_of([&] { read_mesh_bytes("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "", o); });
  EXPECT_NE(msg.find("max_vertices"), std::string::npos) << msg;
  EXPECT_THROW(read_mesh_bytes("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "", o), LimitExceeded);
  o = ReadOptions();
  o.max_faces = 1;
  EXPECT_THROW(read_mesh_bytes("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 2 1\n", "", o), LimitExceeded);
  o = ReadOptions();
  o.max_file_bytes = 10;
  msg = message_of([&] { read_mesh_bytes("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "", o); });
  EXPECT_NE(msg.find("max_file_bytes"), std::string::npos) << msg;
}

TEST(Writers, RoundTripEveryFormatBitExact) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  PolygonSoup s;
  for (int i = 0; i < 50; ++i) s.points.emplace_back(u(rng), u(rng) * 1e-9, u(rng) * 1e12);
  for (int f = 0; f < 30; ++f) {
    std::vector<int64_t> p;
    const int n = 3 + f % 4;
    for (int k = 0; k < n; ++k) p.push_back((f * 7 + k * 3) % 50);
    s.polygons.push_back(p);
  }
  for (MeshFormat f : {MeshFormat::Obj, MeshFormat::Ply, MeshFormat::Off, MeshFormat::Draco}) {
    SCOPED_TRACE(format_name(f));
    PolygonSoup r = read_mesh_bytes(write_mesh_bytes(s, f), "");
    ASSERT_EQ(r.points.size(), s.points.size());
    for (size_t i = 0; i < s.points.size(); ++i)
      EXPECT_EQ(std::memcmp(r.points[i].data(), s.points[i].data(), 24), 0) << i;
    EXPECT_EQ(r.polygons, s.polygons);
  }
  EXPECT_THROW(write_mesh_bytes(s, MeshFormat::Stl), Unsupported);
}

TEST(Writers, FilesAndMeshes) {
  const std::string dir = ::testing::TempDir();
  PolygonSoup s = read_mesh(WAVEQUAD_TEST_DATA "/cube_quads.obj");
  ASSERT_EQ(s.polygons.size(), 6u);
  for (const char* ext : {".obj", ".ply", ".off", ".drc"}) {
    const std::string path = dir + "/cube" + ext;
    write_mesh(path, s);
    EXPECT_EQ(read_mesh(path).polygons, s.polygons) << ext;
  }
  EXPECT_THROW(write_mesh(dir + "/cube.xyz", s), InvalidInput);
  EXPECT_THROW(write_mesh("/nonexistent-dir/x/cube.obj", s), InvalidInput);
  EXPECT_THROW(read_mesh(dir + "/does-not-exist.obj"), InvalidInput);
}

TEST(ToSoup, TriAndQuadMeshesSkipDeletedElements) {
  QuadMesh q;
  std::vector<QuadMesh::VertexHandle> v;
  for (int i = 0; i < 6; ++i) v.push_back(q.add_vertex(QuadMesh::Point(i % 3, i / 3, 0)));
  q.add_face(v[0], v[1], v[4], v[3]);
  q.add_face(v[1], v[2], v[5], v[4]);
  PolygonSoup s = to_soup(q);
  EXPECT_EQ(s.polygons, P({{0, 1, 4, 3}, {1, 2, 5, 4}}));
  q.delete_face(q.face_handle(0), true);  // drops vertices 0 and 3 too
  s = to_soup(q);
  ASSERT_EQ(s.points.size(), 4u);
  EXPECT_EQ(s.polygons, P({{0, 1, 3, 2}}));
  EXPECT_EQ(s.points[3], Eigen::Vector3d(2, 1, 0));

  TriMesh t;
  auto a = t.add_vertex({0, 0, 0}), b = t.add_vertex({1, 0, 0}), c = t.add_vertex({0, 1, 0});
  t.add_face(a, b, c);
  EXPECT_EQ(to_soup(t).polygons, P({{0, 1, 2}}));
}
