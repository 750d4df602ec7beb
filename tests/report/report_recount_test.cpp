// The report remesh() returns, checked against an independent recount from
// the output mesh: quad count, corner angles, singularities, distances to the
// input and the edge-length ratio fit error. The flat unit square at
// 0.2 x 0.125 with s = 1 runs end to end; its analytic answers (area 1, the
// quad-mesh Poincare-Hopf sum 4 chi = 4, the target ratio mu / eta) pin the
// recount itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>

#include <Eigen/Dense>

#include "core/mesh/io.h"
#include "core/pipeline.h"

namespace wq {
namespace {

namespace v1 = wavequad::v1;

constexpr double kPi = 3.14159265358979323846;

// Closest point on triangle abc to p (Voronoi regions of the vertices, the
// edges and the face), written here so the recount shares no code with
// core/report.
Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

using Tri = std::array<Eigen::Vector3d, 3>;

double distance_to(const Eigen::Vector3d& p, const std::vector<Tri>& tris) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : tris) best = std::min(best, (p - closest_on_triangle(p, t[0], t[1], t[2])).norm());
  return best;
}

// Points of triangle abc on the barycentric grid of `level`.
void sample(const Tri& t, int level, std::vector<Eigen::Vector3d>& out) {
  for (int i = 0; i <= level; ++i)
    for (int j = 0; i + j <= level; ++j) {
      const double u = double(i) / level, v = double(j) / level;
      out.push_back((1 - u - v) * t[0] + u * t[1] + v * t[2]);
    }
}

std::vector<Eigen::Vector3d> corners(const QuadMesh& m, QuadMesh::FaceHandle f) {
  std::vector<Eigen::Vector3d> p;
  for (auto v : m.fv_range(f)) p.push_back(to_eigen(m.point(v)));
  return p;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = a.dot(b) / (a.norm() * b.norm());
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / kPi;
}

struct SquareRun {
  PolygonSoup input;
  PipelineArtifacts art;
  RemeshOutput out;
};

const SquareRun& square_run() {
  static const SquareRun run = [] {
    SquareRun r;
    r.input = read_mesh(std::string(WAVEQUAD_TEST_DATA) + "/square.off");
    v1::Constraints c;
    c.mutable_targets()->mutable_size_xy()->set_size_x(0.2);
    c.mutable_targets()->mutable_size_xy()->set_size_y(0.125);
    v1::RemeshOptions o;
    o.set_subdivision(1);
    StageContext ctx;
    r.out = remesh(r.input, c, o, ctx, PipelineOptions{}, &r.art);
    return r;
  }();
  return run;
}

TEST(ReportRecount, StagesInPipelineOrderEndingWithTheReport) {
  const v1::Report& rep = square_run().out.report;
  ASSERT_EQ(rep.stages_size(), int(kStages.size()));  // no chart repair on the square
  for (size_t i = 0; i < kStages.size(); ++i) {
    EXPECT_EQ(rep.stages(int(i)).name(), kStages[i]);
    EXPECT_GE(rep.stages(int(i)).seconds(), 0.0);
  }
  EXPECT_EQ(rep.version(), WAVEQUAD_VERSION);  // the project's version, from CMake
  const auto& figs = rep.stages(int(kStages.size()) - 1).figures();
  ASSERT_TRUE(figs.count("singularities"));
  EXPECT_EQ(figs.at("singularities"), double(rep.singularities().count()));
  EXPECT_EQ(rep.effective().subdivision(), 1u);
  EXPECT_NEAR(rep.effective().quad_size_x(), 0.2, 1e-12);
  EXPECT_NEAR(rep.effective().quad_size_y(), 0.125, 1e-12);
  EXPECT_EQ(rep.input().vertices(), 2601u);
  EXPECT_EQ(rep.input().faces(), 5000u);
  EXPECT_TRUE(rep.constraints().targets().has_size_xy());
}

TEST(ReportRecount, QuadCountAndArea) {
  const SquareRun& r = square_run();
  const QuadMesh& m = r.out.mesh;
  size_t quads = 0;
  double area = 0;
  for (auto f : m.faces()) {
    const auto p = corners(m, f);
    if (p.size() != 4) continue;
    ++quads;
    area += 0.5 * ((p[2] - p[0]).cross(p[3] - p[1])).norm();  // planar quad: half the diagonals' cross
  }
  EXPECT_EQ(r.out.report.quads().quads(), quads);
  EXPECT_EQ(r.out.report.quads().vertices(), m.n_vertices());
  EXPECT_EQ(r.out.report.quads().non_quad_faces(), m.n_faces() - quads);
  EXPECT_EQ(quads, m.n_faces());
  // The quads tile the unit square; about 1 / (0.2 * 0.125) = 40 of them.
  EXPECT_NEAR(area, 1.0, 1e-9);
  EXPECT_GE(quads, 30u);
  EXPECT_LE(quads, 50u);
}

TEST(ReportRecount, CornerAngles) {
  const SquareRun& r = square_run();
  const QuadMesh& m = r.out.mesh;
  std::vector<double> angles;
  for (auto f : m.faces()) {
    const auto p = corners(m, f);
    const size_t n = p.size();
    for (size_t i = 0; i < n; ++i) angles.push_back(angle_deg(p[(i + 1) % n] - p[i], p[(i + n - 1) % n] - p[i]));
  }
  const v1::QuadReport& q = r.out.report.quads();
  const v1::Histogram& h = q.corner_angle_hist();
  EXPECT_EQ(h.lower(), 0.0);
  EXPECT_EQ(h.width(), 5.0);
  ASSERT_EQ(h.counts_size(), 36);
  uint64_t total = h.below() + h.above();
  for (auto c : h.counts()) total += c;
  EXPECT_EQ(total, angles.size());

  // Right angles sit on a bin edge (90 = 18 * 5): an angle within eps of an
  // edge may fall on either side, so the cumulative count at every edge must
  // lie between the recount's sure and possible counts.
  const double eps = 1e-7;
  uint64_t cumulative = h.below();
  for (int k = 1; k <= 36; ++k) {
    cumulative += h.counts(k - 1);
    const double edge = 5.0 * k;
    const auto lo = std::count_if(angles.begin(), angles.end(), [&](double a) { return a < edge - eps; });
    const auto hi = std::count_if(angles.begin(), angles.end(), [&](double a) { return a < edge + eps; });
    if (k == 36) {  // the last bin holds 180
      EXPECT_EQ(cumulative, angles.size());
      continue;
    }
    EXPECT_GE(cumulative, uint64_t(lo)) << "below " << edge << " degrees";
    EXPECT_LE(cumulative, uint64_t(hi)) << "below " << edge << " degrees";
  }

  double dev = 0, min_a = 180, max_a = 0;
  size_t within = 0;
  for (double a : angles) {
    dev += std::abs(a - 90.0);
    within += std::abs(a - 90.0) <= 10.0 ? 1 : 0;
    min_a = std::min(min_a, a);
    max_a = std::max(max_a, a);
  }
  EXPECT_NEAR(q.mean_abs_deviation_from_90(), dev / angles.size(), 1e-9);
  EXPECT_NEAR(q.share_within_10_of_90(), double(within) / angles.size(), 1e-12);
  EXPECT_NEAR(q.corner_angle().min(), min_a, 1e-9);
  EXPECT_NEAR(q.corner_angle().max(), max_a, 1e-9);
  EXPECT_EQ(q.corner_angle().count(), angles.size());
}

TEST(ReportRecount, Singularities) {
  const SquareRun& r = square_run();
  const QuadMesh& m = r.out.mesh;
  // Interior: valence 4 is regular. Boundary: 1 + the corner angles summed
  // in right angles (3 on a straight side, 2 at the square's corners).
  std::map<int, int> singular;  // vertex -> valence
  int index_sum = 0, boundary_corners = 0;
  for (auto v : m.vertices()) {
    int valence = 0;
    for (auto e : m.ve_range(v)) {
      (void)e;
      ++valence;
    }
    if (valence == 0) continue;
    int regular = 4;
    if (m.is_boundary(v)) {
      double sum = 0;
      for (auto h : m.vih_range(v)) {
        if (m.is_boundary(h)) continue;  // the outside has no corner
        const Eigen::Vector3d pv = to_eigen(m.point(v));
        const Eigen::Vector3d prev = to_eigen(m.point(m.from_vertex_handle(h)));
        const Eigen::Vector3d next = to_eigen(m.point(m.to_vertex_handle(m.next_halfedge_handle(h))));
        sum += angle_deg(prev - pv, next - pv);
      }
      regular = 1 + int(std::lround(sum / 90.0));
      index_sum += 3 - valence;
      boundary_corners += regular == 2 ? 1 : 0;
    } else {
      index_sum += 4 - valence;
    }
    if (valence != regular) singular[v.idx()] = valence;
  }
  // Poincare-Hopf for quad meshes: sum of (4 - valence) inside and
  // (3 - valence) on the boundary is 4 chi, 4 for the disk.
  EXPECT_EQ(index_sum, 4);
  EXPECT_EQ(boundary_corners, 4);

  const v1::SingularityReport& s = r.out.report.singularities();
  EXPECT_EQ(s.count(), singular.size());
  ASSERT_EQ(size_t(s.singularities_size()), singular.size());
  for (const auto& x : s.singularities()) {
    ASSERT_TRUE(singular.count(int(x.vertex()))) << "vertex " << x.vertex();
    EXPECT_EQ(int(x.valence()), singular.at(int(x.vertex())));
    const Eigen::Vector3d p = to_eigen(m.point(QuadMesh::VertexHandle(int(x.vertex()))));
    EXPECT_NEAR(x.position().x(), p.x(), 1e-12);
    EXPECT_NEAR(x.position().y(), p.y(), 1e-12);
    // The nearest input vertex: brute force over the input points.
    size_t best = 0;
    for (size_t i = 1; i < r.input.points.size(); ++i)
      if ((r.input.points[i] - p).norm() < (r.input.points[best] - p).norm()) best = i;
    EXPECT_NEAR(x.distance_to_input_vertex(), (r.input.points[best] - p).norm(), 1e-12);
  }
}

TEST(ReportRecount, HausdorffDistances) {
  const SquareRun& r = square_run();
  const QuadMesh& m = r.out.mesh;
  std::vector<Tri> input_tris, quad_tris;
  for (const auto& poly : r.input.polygons)
    input_tris.push_back({r.input.points[poly[0]], r.input.points[poly[1]], r.input.points[poly[2]]});
  for (auto f : m.faces()) {
    const auto p = corners(m, f);
    for (size_t i = 1; i + 1 < p.size(); ++i) quad_tris.push_back({p[0], p[i], p[i + 1]});
  }
  // Dense samples of each side (finer than the report's level 3), distance
  // to the other side's triangles by brute force.
  double q2i_max = 0, q2i_sum = 0, i2q_max = 0, i2q_sum = 0;
  std::vector<Eigen::Vector3d> pts;
  for (const auto& t : quad_tris) sample(t, 6, pts);
  for (const auto& p : pts) {
    const double d = distance_to(p, input_tris);
    q2i_max = std::max(q2i_max, d);
    q2i_sum += d;
  }
  const size_t nq = pts.size();
  pts.clear();
  for (const auto& t : input_tris) sample(t, 2, pts);
  for (const auto& p : pts) {
    const double d = distance_to(p, quad_tris);
    i2q_max = std::max(i2q_max, d);
    i2q_sum += d;
  }
  const size_t ni = pts.size();

  const v1::DistanceReport& d = r.out.report.distances();
  const double diag = std::sqrt(2.0);  // the unit square
  EXPECT_NEAR(d.bbox_diagonal(), diag, 1e-12);
  // Sampled maxima differ by at most the sampling: here, a flat output lying
  // in the square, both are zero to rounding.
  const double tol = 1e-9;
  EXPECT_NEAR(d.quads_to_input_max(), q2i_max, tol);
  EXPECT_NEAR(d.input_to_quads_max(), i2q_max, tol);
  EXPECT_NEAR(d.hausdorff(), std::max(q2i_max, i2q_max), tol);
  EXPECT_NEAR(d.quads_to_input_mean(), q2i_sum / nq, tol);
  EXPECT_NEAR(d.input_to_quads_mean(), i2q_sum / ni, tol);
  EXPECT_NEAR(d.hausdorff_relative(), d.hausdorff() / diag, 1e-15);
  EXPECT_LT(q2i_max, 1e-9);
  EXPECT_LT(i2q_max, 1e-9);
  EXPECT_GT(d.samples_on_quads(), 0u);
  EXPECT_GT(d.samples_on_input(), 0u);
}

TEST(ReportRecount, EdgeLengthRatioFitError) {
  const SquareRun& r = square_run();
  const QuadMesh& m = r.out.mesh;
  const Surface& surface = r.art.surface;
  const TriMesh& tm = surface.mesh;
  const FieldResult& fields = r.art.fields;
  const ChartParameterization& param = r.art.param;
  const std::vector<int>& quad_chart = r.art.quads.quad_chart;
  ASSERT_EQ(quad_chart.size(), m.n_faces());
  ASSERT_EQ(fields.sizes.log_mu.size(), tm.n_edges());
  ASSERT_EQ(param.face_chart.size(), tm.n_faces());

  // Per face, the size field's metric: the mean over its edges of
  // X X^T / mu^2 + Y Y^T / eta^2 (ALGORITHM.md 0: X at angle psi from the
  // edge in this face, Y = n x X). The target size along d is 1 / sqrt(d M d).
  // Also whether each edge carries the request: 0.2 along one axis and
  // 0.125 along the other (unit frame), the field's choice which.
  const Eigen::Vector3d ex(1, 0, 0), ey(0, 1, 0);
  const double big = surface.to_unit.length_to_unit(0.2), small = surface.to_unit.length_to_unit(0.125);
  std::vector<Eigen::Matrix3d> metric(tm.n_faces(), Eigen::Matrix3d::Zero());
  std::vector<char> face_as_requested(tm.n_faces(), 1);
  double sx = 0, sy = 0;  // the request's size along x and y, from the first edge that carries it
  size_t edges_as_requested = 0, edge_visits = 0;
  for (auto fh : tm.faces()) {
    std::array<Eigen::Vector3d, 3> t;
    int k = 0;
    for (auto v : tm.fv_range(fh)) t[k++] = to_eigen(tm.point(v));
    const Eigen::Vector3d n = (t[1] - t[0]).cross(t[2] - t[0]).normalized();
    for (auto e : tm.fe_range(fh)) {
      const auto h = tm.halfedge_handle(e, 0);
      const Eigen::Vector3d ehat =
          (to_eigen(tm.point(tm.to_vertex_handle(h))) - to_eigen(tm.point(tm.from_vertex_handle(h)))).normalized();
      const double psi = fields.frames.angle[e.idx()];
      const Eigen::Vector3d X = std::cos(psi) * ehat + std::sin(psi) * n.cross(ehat), Y = n.cross(X);
      const double mu = std::exp(fields.sizes.log_mu[e.idx()]), eta = std::exp(fields.sizes.log_eta[e.idx()]);
      metric[fh.idx()] += (X * X.transpose() / (mu * mu) + Y * Y.transpose() / (eta * eta)) / 3.0;
      const double along_x = 1.0 / std::sqrt(std::pow(ex.dot(X) / mu, 2) + std::pow(ex.dot(Y) / eta, 2));
      const double along_y = 1.0 / std::sqrt(std::pow(ey.dot(X) / mu, 2) + std::pow(ey.dot(Y) / eta, 2));
      const bool requested = (std::abs(along_x - big) < 1e-6 * big && std::abs(along_y - small) < 1e-6 * small) ||
                             (std::abs(along_x - small) < 1e-6 * small && std::abs(along_y - big) < 1e-6 * big);
      ++edge_visits;
      if (requested) {
        ++edges_as_requested;
        if (sx == 0) {
          sx = along_x;
          sy = along_y;
        }
        // The cross field is the same everywhere on the flat square: one
        // choice of which axis is 0.2.
        EXPECT_NEAR(along_x, sx, 1e-6 * sx) << "edge " << e.idx();
      } else {
        face_as_requested[fh.idx()] = 0;
      }
    }
  }
  ASSERT_GT(sx, 0) << "no edge of the size field carries the requested 0.2 x 0.125";
  // The whole field is the request, on the edges the msc's local refinement
  // added too (core/msc/local_refinement.cpp carries the size metric).
  EXPECT_EQ(edges_as_requested, edge_visits);
  std::cerr << "size field as requested on " << edges_as_requested << " of " << edge_visits
            << " face edges\n";
  auto size_along = [](const Eigen::Matrix3d& M, const Eigen::Vector3d& d) {
    const Eigen::Vector3d u = d.normalized();
    return 1.0 / std::sqrt(u.dot(M * u));
  };

  // The surface face under a point (unit frame), by brute force.
  auto face_at = [&](const Eigen::Vector3d& x) {
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (auto fh : tm.faces()) {
      std::array<Eigen::Vector3d, 3> t;
      int k = 0;
      for (auto v : tm.fv_range(fh)) t[k++] = to_eigen(tm.point(v));
      const double d = (x - closest_on_triangle(x, t[0], t[1], t[2])).norm();
      if (d < best_d) {
        best_d = d;
        best = fh.idx();
      }
    }
    return best;
  };
  // The chart's u axis on face f: d x / d u of its (u, v) -> 3D map.
  auto chart_u = [&](int f) {
    std::array<Eigen::Vector3d, 3> t;
    int k = 0;
    for (auto v : tm.fv_range(tm.face_handle(f))) t[k++] = to_eigen(tm.point(v));
    const auto& uv = param.face_uv[f];
    Eigen::Matrix2d duv;
    duv << uv[1] - uv[0], uv[2] - uv[0];
    Eigen::Matrix<double, 3, 2> dx;
    dx << t[1] - t[0], t[2] - t[0];
    return Eigen::Vector3d((dx * duv.inverse()).col(0));
  };

  // Per quad: A = mean length of its s edges over that of its t edges, s the
  // pair along the chart's u axis; B = the target's s / t ratio averaged over
  // 3 x 3 samples; error (A - B) / B.
  const int k = 3;
  std::vector<double> errors;
  size_t analytic_quads = 0;
  for (auto f : m.faces()) {
    std::vector<Eigen::Vector3d> p;
    for (const auto& x : corners(m, f)) p.push_back(surface.to_unit.to_unit(x));
    ASSERT_EQ(p.size(), 4u);
    const Eigen::Vector3d a = (p[1] - p[0]) + (p[2] - p[3]), b = (p[2] - p[1]) + (p[3] - p[0]);
    const double la = 0.5 * ((p[1] - p[0]).norm() + (p[2] - p[3]).norm());
    const double lb = 0.5 * ((p[2] - p[1]).norm() + (p[3] - p[0]).norm());
    double ratio_ab = 0, along_a = 0, along_b = 0;
    bool as_requested = true;
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k; ++j) {
        const double u = (i + 0.5) / k, v = (j + 0.5) / k;
        const Eigen::Vector3d x = (1 - u) * (1 - v) * p[0] + u * (1 - v) * p[1] + u * v * p[2] + (1 - u) * v * p[3];
        const int tf = face_at(x);
        ratio_ab += size_along(metric[tf], a) / size_along(metric[tf], b) / (k * k);
        as_requested = as_requested && face_as_requested[tf];
        if (param.face_chart[tf] == quad_chart[f.idx()]) {
          const Eigen::Vector3d su = chart_u(tf).normalized();
          along_a += std::abs(a.normalized().dot(su));
          along_b += std::abs(b.normalized().dot(su));
        }
      }
    const bool s_is_a = !(along_b > along_a);
    const double A = s_is_a ? la / lb : lb / la;
    const double B = s_is_a ? ratio_ab : 1.0 / ratio_ab;
    errors.push_back((A - B) / B);
    // Where the field is the request, the target is analytic: the ratio of
    // the requested sizes along the quad's two directions.
    if (as_requested) {
      ++analytic_quads;
      auto requested_along = [&](const Eigen::Vector3d& d) {
        const Eigen::Vector3d w = d.normalized();
        return 1.0 / std::sqrt(std::pow(w.dot(ex) / sx, 2) + std::pow(w.dot(ey) / sy, 2));
      };
      const double ab = requested_along(a) / requested_along(b);
      EXPECT_NEAR(B, s_is_a ? ab : 1.0 / ab, 1e-6) << "quad " << f.idx();
    }
  }
  std::cerr << analytic_quads << " of " << errors.size() << " quads lie where the field is the request\n";
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  auto rank = [&](double q) { return sorted[size_t(std::max(0.0, std::ceil(q * sorted.size()) - 1))]; };
  double mean = 0, abs_max = 0;
  for (double e : errors) {
    mean += e / errors.size();
    abs_max = std::max(abs_max, std::abs(e));
  }

  const v1::FitErrorReport& fe = r.out.report.fit_error();
  EXPECT_EQ(fe.quads(), errors.size());
  const double tol = 1e-6;
  EXPECT_NEAR(fe.error().mean(), mean, tol);
  EXPECT_NEAR(fe.error().min(), sorted.front(), tol);
  EXPECT_NEAR(fe.error().max(), sorted.back(), tol);
  const size_t half = sorted.size() / 2;
  const double median = sorted.size() % 2 ? sorted[half] : 0.5 * (sorted[half - 1] + sorted[half]);
  EXPECT_NEAR(fe.error().median(), median, tol);
  EXPECT_NEAR(fe.error().p90(), rank(0.9), tol);
  EXPECT_NEAR(fe.abs_error().max(), abs_max, tol);
  EXPECT_EQ(fe.hist().lower(), -1.0);
  EXPECT_EQ(fe.hist().counts_size(), 40);
  uint64_t hist_total = fe.hist().below() + fe.hist().above();
  for (auto c : fe.hist().counts()) hist_total += c;
  EXPECT_EQ(hist_total, errors.size());
}

}  // namespace
}  // namespace wq
