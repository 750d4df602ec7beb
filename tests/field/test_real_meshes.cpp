// The field stage on the shared real meshes (small ones, refinement off).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/field/features.h"
#include "core/field/fields.h"
#include "core/field/geometry.h"
#include "core/field/tangent_space.h"
#include "core/mesh/closest_point.h"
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

// Block at a 0.1717 chart size, unrefined: a CAD part whose size field varies
// by a factor of 6 and sits at its clamp on a tenth of the edges. A small
// region near the digon of a corner, (3.81, 6.69, -10.0) in input units.
struct BlockRegion {
  Surface surface = load("block.off");
  FieldOptions options;
  Eigen::Vector3d center;  // unit frame
  double radius = 0.1;     // unit frame
  BlockRegion() {
    options.refine = false;
    options.target_mu = options.target_eta = 0.1717;
    center = surface.to_unit.to_unit(Eigen::Vector3d(3.81, 6.69, -10.0));
  }
  wavequad::v1::Region region() const {
    wavequad::v1::Region r;
    auto* sphere = r.mutable_sphere();
    const Eigen::Vector3d c = surface.to_unit.to_input(center);
    sphere->mutable_center()->set_x(c.x());
    sphere->mutable_center()->set_y(c.y());
    sphere->mutable_center()->set_z(c.z());
    sphere->set_radius(surface.to_unit.length_to_input(radius));
    return r;
  }
  FieldResult fields(const wavequad::v1::Constraints& c) {
    Surface s = surface;
    StageContext ctx;
    return compute_fields(s, c, options, ctx);
  }
  // Per edge its distance from the centre (the sphere holds the edges it meets).
  std::vector<double> distances() const {
    std::vector<double> d;
    const TriMesh& m = surface.mesh;
    for (auto e : m.edges()) {
      auto h = m.halfedge_handle(e, 0);
      const Eigen::Vector3d q =
          closest_point_on_segment(center, point(m, m.from_vertex_handle(h)), point(m, m.to_vertex_handle(h)));
      d.push_back((q - center).norm());
    }
    return d;
  }
};

double percentile(std::vector<double> v, double f) {
  std::sort(v.begin(), v.end());
  return v[size_t(f * double(v.size() - 1))];
}

TEST(RealMeshes, ASmallSizeConstraintLeavesTheSizesFarFromItAsTheyWere) {
  BlockRegion block;
  const FieldResult free = block.fields({});
  wavequad::v1::Constraints c;
  auto* sz = c.add_sizes();
  sz->set_size(block.surface.to_unit.length_to_input(0.1));
  *sz->mutable_region() = block.region();
  const FieldResult constrained = block.fields(c);
  // Far from the region: the same chart density (the normalization is not
  // dropped for user sizes) and the same smallest sizes (the clamp there
  // still follows the targets, not the region's size).
  const std::vector<double> d = block.distances();
  double density_free = 0, density_constrained = 0;
  std::vector<double> smallest_free, smallest_constrained;
  for (size_t e = 0; e < d.size(); ++e) {
    if (d[e] < 3 * block.radius) continue;
    density_free += std::exp(-free.sizes.log_mu[e] - free.sizes.log_eta[e]);
    density_constrained += std::exp(-constrained.sizes.log_mu[e] - constrained.sizes.log_eta[e]);
    smallest_free.push_back(std::min(free.sizes.log_mu[e], free.sizes.log_eta[e]));
    smallest_constrained.push_back(std::min(constrained.sizes.log_mu[e], constrained.sizes.log_eta[e]));
  }
  EXPECT_NEAR(density_constrained / density_free, 1.0, 0.05);
  EXPECT_NEAR(percentile(smallest_constrained, 0.1), percentile(smallest_free, 0.1), 0.05);
  EXPECT_NEAR(percentile(smallest_constrained, 0.5), percentile(smallest_free, 0.5), 0.05);
}

}  // namespace
}  // namespace wq
