// Every mesh of ../shared/meshes: the counts of SOURCES.md exactly, the
// defects it lists, and the repair or refusal prepare_surface answers with.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/common/errors.h"
#include "core/mesh/validate.h"

using namespace wq;

namespace {

struct Expected {
  const char* file;
  int64_t V, F, E, chi, loops, comps, genus;  // genus -1: n/a (non-manifold)
  int64_t sharp40;
  // Defects (SOURCES.md "Defects found").
  int64_t dup_positions = 0, nm_vertices = 0, nm_edges = 0, zero_area = 0, dup_halfedges = 0, repeated = 0,
          unreferenced = 0;
  bool refused = false;  // prepare_surface refuses with the default options
};

const Expected kMeshes[] = {
    {"3holes.off", 3596, 7200, 10800, -4, 0, 1, 3, 34},
    {"60745__sf.obj", 11973, 23942, 35913, 2, 0, 1, 0, 5144},
    {"Chassis_-_upright_f_l-1_front_upright-1_B9-1.off", 1396, 2796, 4194, -2, 0, 1, 2, 1408},
    {"all_degen.off", 7, 7, 14, 0, 1, 1, -1, 0, 3, 1, 0, 7, 0, 0, 0, true},
    {"beetle.obj", 1148, 2053, 3204, -3, 23, 2, -1, 500, 0, 0, 47, 0, 48, 0, 0, true},
    {"block.off", 2132, 4272, 6408, -4, 0, 1, 3, 668},
    {"bunny_decimated_libigl.off", 3485, 6966, 10449, 2, 0, 1, 0, 367},
    {"bunny_pmp.off", 34835, 69666, 104499, 2, 0, 1, 0, 660},
    {"bunny_stanford_original.ply", 35947, 69451, 104288, -3, 5, 1, 0, 550, 0, 0, 0, 0, 0, 0, 1113},
    {"camelhead.off", 11381, 22704, 34084, 1, 1, 1, 0, 72},
    {"casting.off", 5096, 10224, 15336, -16, 0, 1, 9, 952},
    {"cycloidal.ply", 21384, 43368, 64810, -58, 0, 100, -1, 16845, 0, 26, 242, 0, 484, 0, 0, true},
    {"degtri_four.off", 5, 4, 8, 1, 1, 1, 0, 0, 0, 0, 0, 1},
    {"eight.off", 5544, 11092, 16638, -2, 0, 1, 2, 0},
    {"fandisk.off", 7229, 14454, 21681, 2, 0, 1, 0, 697},
    {"featuretype.ply", 5096, 3476, 7751, 821, 883, 852, 0, 0, 3374},
    {"fixed_top.ply", 2374, 4772, 7158, -12, 0, 1, 7, 2366},
    {"fused_vertices.off", 40, 45, 91, -6, 2, 1, -1, 3, 6, 5, 0, 7},
    {"hemisphere.off", 1861, 3600, 5460, 1, 1, 1, 0, 0},
    {"igea.ply", 134345, 268686, 403029, 2, 0, 1, 0, 449},
    {"many_small_holes.ply", 2004, 3524, 5564, -36, 32, 1, -1, 98, 0, 6},
    {"modular_universal_joint.off", 5299, 10602, 15903, -2, 0, 1, 2, 963},
    {"nefertiti.obj", 49971, 99938, 149907, 2, 0, 1, 0, 4140},
    {"non_manif_hole.ply", 432, 755, 1192, -5, 2, 1, -1, 40, 0, 5},
    {"non_manifold.off", 7, 8, 12, 3, 0, 1, -1, 12, 0, 1},
    {"tetrahedron_degenerencies.off", 4, 6, 6, 4, 0, 1, -1, 5, 0, 1, 1, 0, 2, 2},
    {"tetrahedron_duplicates.off", 8, 8, 12, 4, 0, 2, 0, 12, 4},
    {"torus.obj", 576, 1152, 1728, 0, 0, 1, 1, 0},
};

std::string path_of(const char* f) { return std::string(WAVEQUAD_SHARED_MESHES) + "/" + f; }

class SharedMesh : public ::testing::TestWithParam<Expected> {};

}  // namespace

TEST_P(SharedMesh, CountsFindingsAndRepair) {
  const Expected& x = GetParam();
  if (!std::filesystem::exists(path_of(x.file))) GTEST_SKIP() << "no " << path_of(x.file);
  const PolygonSoup soup = read_mesh(path_of(x.file));
  RepairOptions opt;
  opt.sharp_angle_degrees = 40;  // SOURCES.md counts sharp edges at 40 deg
  const MeshFindings f = validate(soup, opt);
  const Topology& t = f.input;
  EXPECT_EQ(t.vertices, x.V);
  EXPECT_EQ(t.faces, x.F);
  EXPECT_EQ(t.edges, x.E);
  EXPECT_EQ(t.euler_characteristic, x.chi);
  EXPECT_EQ(t.boundary_loops, x.loops);
  EXPECT_EQ(t.components, x.comps);
  if (x.genus < 0) {
    EXPECT_FALSE(t.genus.has_value());
    EXPECT_FALSE(t.manifold);
  } else {
    EXPECT_EQ(t.genus, x.genus);
  }
  EXPECT_EQ(f.sharp_edges, x.sharp40);
  EXPECT_EQ(f.duplicate_positions.count, x.dup_positions);
  EXPECT_EQ(f.non_manifold_vertices.count, x.nm_vertices);
  EXPECT_EQ(f.non_manifold_edges.count, x.nm_edges);
  EXPECT_EQ(f.zero_area_faces.count, x.zero_area);
  EXPECT_EQ(f.duplicated_halfedges.count, x.dup_halfedges);
  EXPECT_EQ(f.repeated_index_faces.count, x.repeated);
  EXPECT_EQ(f.unreferenced_vertices.count, x.unreferenced);
  EXPECT_EQ(f.nonfinite_vertices.count, 0);
  EXPECT_EQ(f.out_of_range_faces.count, 0);

  MeshFindings r;
  if (x.refused) {
    EXPECT_THROW(prepare_surface(soup, opt, &r), InvalidInput);
    return;
  }
  const Surface s = prepare_surface(soup, opt, &r);
  EXPECT_TRUE(r.result.manifold);
  ASSERT_TRUE(r.result.genus.has_value());
  EXPECT_EQ(int64_t(s.mesh.n_faces()), r.result.faces);
  EXPECT_EQ(int64_t(s.mesh.n_vertices()), r.result.used_vertices);
  EXPECT_EQ(s.input_face_of.size(), s.mesh.n_faces());
  if (f.clean()) {
    // Nothing to repair: the surface is the input, vertex for vertex.
    EXPECT_TRUE(r.repairs.empty());
    EXPECT_EQ(r.result.faces, x.F);
    EXPECT_EQ(r.result.used_vertices, x.V);
    EXPECT_EQ(r.result.euler_characteristic, x.chi);
    EXPECT_EQ(r.result.genus, x.genus);
    EXPECT_EQ(r.result.boundary_loops, x.loops);
  } else {
    EXPECT_FALSE(r.repairs.empty());
  }
}

INSTANTIATE_TEST_SUITE_P(All, SharedMesh, ::testing::ValuesIn(kMeshes), [](const auto& info) {
  std::string n = info.param.file;
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
});

// The repairs SOURCES.md implies, checked on their results.
TEST(SharedMeshRepairs, WhatEachBadMeshBecomes) {
  if (!std::filesystem::exists(path_of("featuretype.ply"))) GTEST_SKIP();
  MeshFindings r;
  // featuretype: an unwelded STL soup that is a closed solid once welded.
  Surface s = prepare_surface(read_mesh(path_of("featuretype.ply")), {}, &r);
  EXPECT_EQ(r.welded_vertices, 3374);
  EXPECT_EQ(r.result.components, 1);
  EXPECT_EQ(r.result.boundary_loops, 0);
  // tetrahedron_duplicates: one tetrahedron.
  s = prepare_surface(read_mesh(path_of("tetrahedron_duplicates.off")), {}, &r);
  EXPECT_EQ(s.mesh.n_vertices(), 4u);
  EXPECT_EQ(s.mesh.n_faces(), 4u);
  // tetrahedron_degenerencies: the two repeated-index faces go, a tetrahedron stays.
  s = prepare_surface(read_mesh(path_of("tetrahedron_degenerencies.off")), {}, &r);
  EXPECT_EQ(s.mesh.n_faces(), 4u);
  EXPECT_EQ(r.result.genus, 0);
  // non_manifold: two spheres after the split.
  s = prepare_surface(read_mesh(path_of("non_manifold.off")), {}, &r);
  EXPECT_EQ(r.result.components, 2);
  EXPECT_EQ(r.result.euler_characteristic, 4);
  // bunny: the 1113 unreferenced vertices are dropped.
  s = prepare_surface(read_mesh(path_of("bunny_stanford_original.ply")), {}, &r);
  EXPECT_EQ(r.dropped_unreferenced_vertices, 1113);
  EXPECT_EQ(s.mesh.n_vertices(), 35947u - 1113u);
  EXPECT_EQ(s.vertex_of_input[8], -1);
  // degtri_four: the collinear triangle goes.
  s = prepare_surface(read_mesh(path_of("degtri_four.off")), {}, &r);
  EXPECT_EQ(s.mesh.n_faces(), 3u);
  // beetle and cycloidal: refused by default, repaired by the drop policy.
  RepairOptions drop;
  drop.non_manifold_edges = NonManifoldEdgePolicy::DropFaces;
  for (const char* f : {"beetle.obj", "cycloidal.ply"}) {
    SCOPED_TRACE(f);
    s = prepare_surface(read_mesh(path_of(f)), drop, &r);
    EXPECT_GT(r.dropped_non_manifold_faces, 0);
    EXPECT_TRUE(r.result.manifold);
  }
}
