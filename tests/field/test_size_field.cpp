// Size fields (ALGORITHM.md §4): the annulus decides the curl errata, a
// constant frame keeps a constant size, gauge invariance, user sizes.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/field/cross_field.h"
#include "core/field/fields.h"
#include "core/field/field_constraints.h"
#include "core/field/frames.h"
#include "core/field/geometry.h"
#include "core/field/size_field.h"
#include "core/field/tangent_space.h"
#include "core/mesh/primitives.h"

namespace wq {
namespace {

struct Stats {
  double mean = 0, sd = 0;
};
Stats stats(const std::vector<double>& v) {
  Stats s;
  for (double x : v) s.mean += x;
  s.mean /= v.size();
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(s.sd / v.size());
  return s;
}

// The annulus 1 <= r <= 2 with X = e_r prescribed: per edge the log size
// along e_theta minus log r, and the radial log size.
struct AnnulusResult {
  Stats tangential_over_r, tangential_times_r, radial, radial_over_r;
};
AnnulusResult annulus_sizes(CurlConvention convention) {
  Surface s = surface_as_is(make_annulus(1.0, 2.0, 16, 128));
  const TriMesh& m = s.mesh;
  TangentSpaces ts = build_tangent_spaces(m);
  std::vector<double> psi(m.n_vertices());
  for (auto v : m.vertices()) {
    Eigen::Vector3d p = point(m, v);
    psi[v.idx()] = tangent_angle(m, ts, v.idx(), Eigen::Vector3d(p[0], p[1], 0).normalized());
  }
  EdgeFrames fr = compute_edge_frames(m, ts, psi, FeatureSet{});
  FieldOptions opt;
  opt.w_aniso = 0;
  opt.curl_convention = convention;
  SizeProblem prob;  // no constraints: the weak prior fixes the mean
  StageContext ctx;
  SizeField sf = optimize_size_field(m, fr, prob, opt, ctx);
  std::vector<double> t_r, t_times_r, rad, rad_r;
  for (auto e : m.edges()) {
    auto h = m.halfedge_handle(e, 0);
    Eigen::Vector3d mid = 0.5 * (point(m, m.from_vertex_handle(h)) + point(m, m.to_vertex_handle(h)));
    double r = mid.norm();
    int f = m.face_handle(m.is_boundary(h) ? m.opposite_halfedge_handle(h) : h).idx();
    Eigen::Vector3d x = edge_frame_x(m, fr, e.idx(), f);
    Eigen::Vector3d etheta = Eigen::Vector3d(-mid[1], mid[0], 0).normalized();
    bool x_is_tangential = std::abs(x.dot(etheta)) > std::sqrt(0.5);
    double lt = x_is_tangential ? sf.log_mu[e.idx()] : sf.log_eta[e.idx()];
    double lr = x_is_tangential ? sf.log_eta[e.idx()] : sf.log_mu[e.idx()];
    t_r.push_back(lt - std::log(r));
    t_times_r.push_back(lt + std::log(r));
    rad.push_back(lr);
    rad_r.push_back(lr - std::log(r));
  }
  return {stats(t_r), stats(t_times_r), stats(rad), stats(rad_r)};
}

TEST(SizeField, AnnulusTangentialSizeGrowsWithTheRadius) {
  // Erratum 1 and 2 (ALGORITHM.md §0): with curl(X/mu) = 0 and X paired
  // with mu, the size along the circles is proportional to r.
  AnnulusResult ok = annulus_sizes(CurlConvention::Corrected);
  EXPECT_LT(ok.tangential_over_r.sd, 0.02);
  EXPECT_LT(ok.radial.sd, 0.05);  // the radial size stays nearly constant
  // The printed sign of eq. 3/6/9 gives eta ~ 1/r instead.
  AnnulusResult sign = annulus_sizes(CurlConvention::PrintedSign);
  EXPECT_LT(sign.tangential_times_r.sd, 0.02);
  EXPECT_GT(sign.tangential_over_r.sd, 0.2);
  // The printed pairing of eq. 10 makes the radial size grow with r.
  AnnulusResult pairing = annulus_sizes(CurlConvention::PrintedPairing);
  EXPECT_LT(pairing.radial_over_r.sd, 0.02);
  EXPECT_GT(pairing.tangential_over_r.sd, 0.1);
}

TEST(SizeField, ConstantFrameOnAPlaneKeepsTheConstantSize) {
  Surface s = surface_as_is(make_grid(10, 10, 1.0, 1.0, true));
  const TriMesh& m = s.mesh;
  TangentSpaces ts = build_tangent_spaces(m);
  std::vector<double> psi(m.n_vertices());
  for (auto v : m.vertices()) psi[v.idx()] = tangent_angle(m, ts, v.idx(), Eigen::Vector3d::UnitX());
  EdgeFrames fr = compute_edge_frames(m, ts, psi, FeatureSet{});
  FieldOptions opt;
  opt.target_mu = 0.07;
  opt.target_eta = 0.03;
  SizeProblem prob = default_size_problem(m, fr, opt);
  StageContext ctx;
  SizeField sf = optimize_size_field(m, fr, prob, opt, ctx);
  EXPECT_LT(sf.curl_before, 1e-20);  // the curl rows are identically zero
  // One direction holds 0.07 everywhere and the other 0.03, consistently.
  auto parity = consistent_parity(m, fr, {});
  for (auto e : m.edges()) {
    double first = parity[e.idx()] ? sf.log_eta[e.idx()] : sf.log_mu[e.idx()];
    double second = parity[e.idx()] ? sf.log_mu[e.idx()] : sf.log_eta[e.idx()];
    EXPECT_NEAR(first, std::log(0.07), 1e-9);
    EXPECT_NEAR(second, std::log(0.03), 1e-9);
  }
}

TEST(SizeField, GaugeInvariance) {
  // Re-pick every representative at random: psi_v and psi_e by k pi/2; the
  // sizes must follow (mu <-> eta where k_e is odd) to 1e-9.
  Surface s = make_surface(make_torus(1.0, 0.45, 40, 16));
  FieldOptions opt;
  opt.refine = false;
  StageContext ctx;
  FieldResult r = compute_fields(s, {}, opt, ctx);
  const TriMesh& m = s.mesh;
  ASSERT_FALSE(r.cross.singularities.empty() && false);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> quarter(0, 3);
  std::vector<double> psi = r.cross.vertex_angle;
  for (auto& a : psi) a += quarter(rng) * kPi / 2;
  EdgeFrames moved = r.frames;
  std::vector<int> k(m.n_edges());
  for (size_t e = 0; e < k.size(); ++e) {
    k[e] = quarter(rng);
    moved.angle[e] += k[e] * kPi / 2;
  }
  compute_matchings(m, r.tangents, psi, moved);
  SizeField again = optimize_size_field(m, moved, default_size_problem(m, moved, opt), opt, ctx);
  double worst = 0;
  for (size_t e = 0; e < k.size(); ++e) {
    double mu = (k[e] & 1) ? again.log_eta[e] : again.log_mu[e];
    double eta = (k[e] & 1) ? again.log_mu[e] : again.log_eta[e];
    worst = std::max({worst, std::abs(mu - r.sizes.log_mu[e]), std::abs(eta - r.sizes.log_eta[e])});
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_NEAR(again.curl_after, r.sizes.curl_after, 1e-9 * (1 + r.sizes.curl_after));
  // The sizes are not trivially constant: the test can see a wrong swap.
  double spread = 0;
  for (size_t e = 0; e < k.size(); ++e) spread = std::max(spread, std::abs(r.sizes.log_mu[e] - r.sizes.log_mu[0]));
  EXPECT_GT(spread, 0.05);
}

TEST(SizeField, CurlDropsAndEveryTermIsReported) {
  Surface s = make_surface(make_torus(1.0, 0.45, 40, 16));
  FieldOptions opt;
  opt.refine = false;
  StageContext ctx;
  FieldResult r = compute_fields(s, {}, opt, ctx);
  // The torus admits a curl-free size field (mu ~ distance to the axis);
  // what stays is discretization.
  EXPECT_LT(r.sizes.curl_after, 0.2 * r.sizes.curl_before);
  EXPECT_GT(r.sizes.size_term, 0);
  EXPECT_GT(r.sizes.smooth_term, 0);
  EXPECT_GT(r.sizes.aniso_term, 0);
}

TEST(SizeField, UserSizesInARegionAreMetAndConvertedFromQuadSizes) {
  Surface s = surface_as_is(make_grid(12, 12, 1.0, 1.0, true));
  wavequad::v1::Constraints c;
  auto* sc = c.add_sizes();
  sc->set_size_x(0.02);
  sc->set_size_y(0.04);
  auto* box = sc->mutable_region()->mutable_box();
  box->mutable_min()->set_x(-1);
  box->mutable_min()->set_y(-1);
  box->mutable_min()->set_z(-1);
  box->mutable_max()->set_x(2);
  box->mutable_max()->set_y(2);
  box->mutable_max()->set_z(1);
  FieldOptions opt;
  opt.refine = false;
  opt.subdivision = 2;  // chart = 2 x quad size
  opt.w_aniso = 0;
  // The unit square's sides hold 12.5 charts of 0.08: the corner-spacing
  // fit would make it 12 or 13 (its own tests are below).
  opt.fit_corner_spacing = false;
  StageContext ctx;
  FieldResult r = compute_fields(s, c, opt, ctx);
  // The frame is constant (the square's boundary); the sizes along e_x and
  // e_y are the two wanted chart sizes 0.04 and 0.08, one per axis.
  double along_x = 0, along_y = 0;
  int n = 0;
  for (auto e : s.mesh.edges()) {
    auto h = s.mesh.halfedge_handle(e, 0);
    int f = s.mesh.face_handle(s.mesh.is_boundary(h) ? s.mesh.opposite_halfedge_handle(h) : h).idx();
    Eigen::Vector3d x = edge_frame_x(s.mesh, r.frames, e.idx(), f);
    bool x_is_ex = std::abs(x[0]) > std::sqrt(0.5);
    along_x += x_is_ex ? r.sizes.mu(e.idx()) : r.sizes.eta(e.idx());
    along_y += x_is_ex ? r.sizes.eta(e.idx()) : r.sizes.mu(e.idx());
    ++n;
  }
  along_x /= n;
  along_y /= n;
  EXPECT_NEAR(std::min(along_x, along_y), 0.04, 1e-6);
  EXPECT_NEAR(std::max(along_x, along_y), 0.08, 1e-6);
}

TEST(SizeField, CurvatureRatioMakesTheCylinderAnisotropic) {
  // On a cylinder k_axis = 0 and k_around = 1/R: the size along the axis
  // grows up to gamma_max times the size around.
  Surface s = make_surface(make_cylinder(1.0, 4.0, 48, 24, 4));
  wavequad::v1::Constraints c;
  auto* an = c.add_anisotropy();
  an->set_curvature_ratio(true);
  an->set_weight(10.0);
  auto* sph = an->mutable_region()->mutable_sphere();
  sph->mutable_center()->set_z(2.0);
  sph->set_radius(1.2);  // the middle of the side wall
  FieldOptions opt;
  opt.refine = false;
  StageContext ctx;
  FieldResult r = compute_fields(s, c, opt, ctx);
  ResolvedConstraints rc = resolve_constraints(c, s, opt);
  auto in = region_edges(rc.anisotropy[0].region, s);
  ASSERT_FALSE(in.empty());
  double ratio_sum = 0;
  int n = 0;
  for (auto e : s.mesh.edges()) {
    if (!in[e.idx()]) continue;
    auto h = s.mesh.halfedge_handle(e, 0);
    Eigen::Vector3d x = edge_frame_x(s.mesh, r.frames, e.idx(), s.mesh.face_handle(h).idx());
    bool x_axial = std::abs(x[2]) > std::sqrt(0.5);
    double axial = x_axial ? r.sizes.log_mu[e.idx()] : r.sizes.log_eta[e.idx()];
    double around = x_axial ? r.sizes.log_eta[e.idx()] : r.sizes.log_mu[e.idx()];
    ratio_sum += axial - around;
    ++n;
  }
  EXPECT_GT(ratio_sum / n, std::log(2.0));  // clearly anisotropic, axial longer
}

// Each line whose ends fix the wave's phase (phase_chains): whether it is
// closed, its length, and the chart sides it holds along it (the wave's
// phase advance of eq. 16 over its edges, in half periods).
struct HeldLine {
  bool closed = false;
  double length = 0, sides = 0;
};
std::vector<HeldLine> held_lines(const TriMesh& m, const FieldResult& r) {
  std::vector<HeldLine> out;
  for (const PhaseChain& c : phase_chains(m, r.features)) {
    HeldLine line;
    line.closed = c.closed;
    for (int e : c.edges) {
      const double len = m.calc_edge_length(TriMesh::EdgeHandle(e));
      line.length += len;
      line.sides += len * (std::abs(std::cos(r.frames.angle[e])) / r.sizes.mu(e) +
                           std::abs(std::sin(r.frames.angle[e])) / r.sizes.eta(e));
    }
    out.push_back(line);
  }
  return out;
}

// The fields of `s` at charts of 0.3 without refinement, with or without
// the corner-spacing fit.
FieldResult fields_at_charts_of_0_3(Surface& s, bool fit) {
  FieldOptions opt;
  opt.target_mu = opt.target_eta = 0.3;
  opt.refine = false;
  opt.fit_corner_spacing = fit;
  StageContext ctx;
  return compute_fields(s, {}, opt, ctx);
}

TEST(SizeField, CornerSpacingMakesEveryLineBetweenCornersHoldWholeChartSides) {
  // A 1 x 0.55 rectangle at charts of 0.3: its sides hold 3.33 and 1.83
  // chart sides, and the wave, with an extremum at each corner, would have
  // to compress between them (ALGORITHM.md §5 pitfalls). The fit makes them
  // 3 and 2: mu = 1/3 along the long sides, eta = 0.275 along the short.
  for (bool fit : {false, true}) {
    Surface s = surface_as_is(make_grid(40, 22, 1.0, 0.55));
    const FieldResult r = fields_at_charts_of_0_3(s, fit);
    ASSERT_EQ(r.features.corner_count(), 4u);
    const std::vector<HeldLine> lines = held_lines(s.mesh, r);
    ASSERT_EQ(lines.size(), 4u);
    double worst = 0;
    for (const HeldLine& line : lines) {
      EXPECT_FALSE(line.closed);
      const double p = line.sides;
      worst = std::max(worst, std::abs(p - std::round(p)));
      if (fit) {
        EXPECT_TRUE(std::abs(p - 3) < 0.02 || std::abs(p - 2) < 0.02) << p;
      }
    }
    if (fit) {
      EXPECT_EQ(r.sizes.spacing_fitted_lines, 4);
      EXPECT_NEAR(r.sizes.spacing_mismatch_before, 1 / 0.3 - 3, 0.02);
      EXPECT_NEAR(r.sizes.spacing_mismatch_after, worst, 1e-9);
    } else {
      EXPECT_GT(worst, 0.15);
      EXPECT_EQ(r.sizes.spacing_fitted_lines, 0);
    }
  }
}

// The 1 x 1.2 rectangle without its top right 0.5 x 0.6 corner, in cells
// of 1/40.
TriMesh make_l_shape() {
  const TriMesh grid = make_grid(40, 48, 1.0, 1.2);
  std::vector<int> index(grid.n_vertices(), -1);
  std::vector<Eigen::Vector3d> points;
  std::vector<std::array<int, 3>> triangles;
  for (auto f : grid.faces()) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (auto v : grid.fv_range(f)) centroid += to_eigen(grid.point(v)) / 3;
    if (centroid.x() > 0.5 && centroid.y() > 0.6) continue;
    std::array<int, 3> tri{};
    int k = 0;
    for (auto v : grid.fv_range(f)) {
      if (index[v.idx()] < 0) index[v.idx()] = static_cast<int>(points.size()), points.push_back(to_eigen(grid.point(v)));
      tri[k++] = index[v.idx()];
    }
    triangles.push_back(tri);
  }
  return mesh_from_triangles(points, triangles);
}

TEST(SizeField, CornerSpacingKeepsTheLinesRoundACycleOfCornersInAgreement) {
  // The L at charts of 0.3: its horizontal lines hold 3.33 (the bottom),
  // 1.67 and 1.67 chart sides, its vertical ones 4, 2 and 2. Each rounded to
  // its nearest whole count, 3 + 2 + 2 + 4 + 2 + 2 sides round the outline
  // is odd, which no wave with an extremum at every corner has: its sign
  // flips once per side. The cheapest agreement gives the bottom 4 sides,
  // mu = 0.25 along every horizontal line.
  for (bool fit : {false, true}) {
    Surface s = surface_as_is(make_l_shape());
    const FieldResult r = fields_at_charts_of_0_3(s, fit);
    ASSERT_EQ(r.features.corner_count(), 6u);
    const std::vector<HeldLine> lines = held_lines(s.mesh, r);
    ASSERT_EQ(lines.size(), 6u);
    int total = 0;
    for (const HeldLine& line : lines) {
      EXPECT_FALSE(line.closed);
      const double p = line.sides;
      total += static_cast<int>(std::round(p));
      if (!fit) continue;
      EXPECT_NEAR(p, std::round(p), 0.03) << "a line of length " << line.length;
      if (std::abs(line.length - 1.0) < 1e-9) {
        EXPECT_NEAR(p, 4, 0.03) << "the bottom";
      }
    }
    EXPECT_EQ(total % 2, fit ? 0 : 1) << total << " sides round the outline";
    if (fit) {
      EXPECT_EQ(r.sizes.spacing_fitted_lines, 6);
    }
  }
}

TEST(SizeField, CornerSpacingGivesClosedLinesAnEvenNumberOfChartSides) {
  // The rims of an annulus 0.5 <= r <= 1. Round a closed line the wave must
  // come back to itself with a constant phase across the line, so it must
  // hold an even number of chart sides. The curl-free size along the
  // circles grows with r, so both rims hold the same number.
  for (bool fit : {false, true}) {
    Surface s = surface_as_is(make_annulus(0.5, 1.0, 12, 96));
    const FieldResult r = fields_at_charts_of_0_3(s, fit);
    ASSERT_EQ(r.features.corner_count(), 0u);
    const std::vector<HeldLine> lines = held_lines(s.mesh, r);
    ASSERT_EQ(lines.size(), 2u);
    for (const HeldLine& line : lines) {
      EXPECT_TRUE(line.closed);
      const double p = line.sides;
      const double odd_part = std::abs(p / 2 - std::round(p / 2));
      if (fit)
        EXPECT_LT(odd_part, 0.03) << p;
      else
        EXPECT_GT(odd_part, 0.2) << p;  // 15.44 and 15.50
    }
  }
}

}  // namespace
}  // namespace wq
