// The field stage on the shared real meshes (small ones, refinement off).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/field/features.h"
#include "core/field/fields.h"
#include "core/field/tangent_space.h"
#include "core/mesh/io.h"
#include "core/mesh/validate.h"

namespace wq {
namespace {

Surface load(const std::string& name) {
  return prepare_surface(read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/" + name));
}

FieldResult fields_of(Surface& s) {
  FieldOptions opt;
  opt.refine = false;
  StageContext ctx;
  return compute_fields(s, {}, opt, ctx);
}

TEST(RealMeshes, FandiskFeaturesAreStableBetween40And50Degrees) {
  Surface s = load("fandisk.off");
  TangentSpaces ts = build_tangent_spaces(s.mesh);
  std::vector<size_t> edges, corners;
  for (double a : {40.0, 45.0, 50.0}) {
    FieldOptions opt;
    opt.feature_angle_deg = a;
    FeatureSet fs = detect_features(s.mesh, ts, {}, opt);
    edges.push_back(fs.feature_edge_count());
    corners.push_back(fs.corner_count());
  }
  EXPECT_GT(edges[1], 300u);
  for (int i : {0, 2}) {
    EXPECT_LE(std::abs(double(edges[i]) - double(edges[1])), 0.02 * edges[1]) << i;
    EXPECT_LE(std::abs(double(corners[i]) - double(corners[1])), 2.0) << i;
  }
}

TEST(RealMeshes, PoincareHopfOnHandles) {
  for (auto [name, chi] : {std::pair<const char*, double>{"eight.off", -2.0}, {"3holes.off", -4.0}}) {
    Surface s = load(name);
    FieldResult r = fields_of(s);
    EXPECT_DOUBLE_EQ(r.cross.index_sum(), chi) << name;
  }
}

TEST(RealMeshes, CurlDropsOnFandiskAndBunny) {
  for (const char* name : {"fandisk.off", "bunny_decimated_libigl.off"}) {
    Surface s = load(name);
    FieldResult r = fields_of(s);
    EXPECT_LT(r.sizes.curl_after, r.sizes.curl_before) << name;
    EXPECT_GT(r.sizes.smooth_term, 0) << name;
    EXPECT_GT(r.sizes.aniso_term, 0) << name;
    EXPECT_GT(r.sizes.size_term, 0) << name;
    RecordProperty(std::string(name) + " curl before", std::to_string(r.sizes.curl_before));
    RecordProperty(std::string(name) + " curl after", std::to_string(r.sizes.curl_after));
    std::printf("%s: curl %.4g -> %.4g, size %.4g, smooth %.4g, aniso %.4g, %zu singularities\n",
                name, r.sizes.curl_before, r.sizes.curl_after, r.sizes.size_term,
                r.sizes.smooth_term, r.sizes.aniso_term, r.cross.singularities.size());
  }
}

}  // namespace
}  // namespace wq
