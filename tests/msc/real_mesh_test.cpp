// The quasi-dual complex on the real meshes, from the real fields and wave:
// every chart is valid or reported, never a silently broken one.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "core/mesh/io.h"
#include "core/mesh/validate.h"
#include "msc_test_util.h"

namespace wq::test {
namespace {

struct RealRun {
  Surface surface;
  FieldResult fields;
  WaveResult wave;
  QuasiDualComplex complex;
  double msc_seconds = 0;
  int subdivision = 1;
};

double area_of(const TriMesh& m) {
  double a = 0;
  for (auto fh : m.faces()) {
    std::array<Eigen::Vector3d, 3> p;
    int k = 0;
    for (auto v : m.fv_range(fh)) p[k++] = to_eigen(m.point(v));
    a += 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
  }
  return a;
}

double median_edge(const TriMesh& m) {
  std::vector<double> l;
  for (auto eh : m.edges()) l.push_back(m.calc_edge_length(eh));
  std::nth_element(l.begin(), l.begin() + l.size() / 2, l.end());
  return l[l.size() / 2];
}

// The pipeline's sizing rule for a quad-count target (ALGORITHM.md 8a).
RealRun run_mesh(const std::string& name, int quads) {
  RealRun r;
  r.surface = prepare_surface(read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/" + name));
  const double size = std::sqrt(area_of(r.surface.mesh) / quads);
  r.subdivision = std::clamp(int(std::ceil(8.0 * median_edge(r.surface.mesh) / (size * 1.5) - 1e-9)), 1, 6);
  FieldOptions fopt;
  fopt.subdivision = r.subdivision;
  fopt.target_mu = fopt.target_eta = r.subdivision * size;
  StageContext& ctx = quiet_context();
  r.fields = compute_fields(r.surface, wavequad::v1::Constraints{}, fopt, ctx);
  r.wave = solve_wave(r.surface, r.fields, WaveOptions{}, ctx);
  const auto t0 = std::chrono::steady_clock::now();
  r.complex = build_quasi_dual(r.surface, r.fields, r.wave, MscOptions{}, ctx);
  r.msc_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const QuasiDualComplex& q = r.complex;
  std::printf("%s: %zu vertices, s=%d, min %d saddles %d max %d (cancelled %d, suspicious %d+%d), "
              "%d cells, %zu charts, %zu invalid (%s), %d failed diagonals, msc %.3f s\n",
              name.c_str(), r.surface.mesh.n_vertices(), r.subdivision, q.minima, q.saddles, q.maxima,
              q.cancelled_pairs, q.suspicious_extrema, q.suspicious_saddles, q.cells, q.charts.size(),
              q.invalid_regions.size(), q.invalid_reasons.empty() ? "-" : q.invalid_reasons[0].c_str(),
              q.failed_diagonals, r.msc_seconds);
  return r;
}

class RealMesh : public testing::TestWithParam<const char*> {};

TEST_P(RealMesh, EveryChartValidOrReported) {
  RealRun r = run_mesh(GetParam(), 2000);
  const QuasiDualComplex& q = r.complex;
  expect_consistent(r.surface.mesh, q);
  EXPECT_GT(q.charts.size(), 0u);
  // Discrete Morse relation on the cut surface's double is implied by the
  // gradient; here: the charts cover most of the surface.
  size_t covered = 0;
  for (const Chart& c : q.charts) covered += c.faces.size();
  EXPECT_GT(double(covered), 0.5 * double(r.surface.mesh.n_faces()));
}

// Greedy routing walls some cells in on eight.off at 2000 quads; rip-up and
// reroute gives them a diagonal, and the complex stays consistent (vertex-
// disjoint diagonals, every chart a valid quad or reported).
TEST(RealMeshRouting, RipUpRoutesWalledInCellsOnEight) {
  RealRun r = run_mesh("eight.off", 2000);
  MscOptions greedy;
  greedy.max_rip_ups_per_cell = 0;
  const QuasiDualComplex g = build_quasi_dual(r.surface, r.fields, r.wave, greedy, quiet_context());
  const QuasiDualComplex& q = r.complex;
  std::printf("eight: greedy %d failed diagonals, %zu invalid; rip-up %d failed (%d routed again), %zu invalid\n",
              g.failed_diagonals, g.invalid_regions.size(), q.failed_diagonals, q.ripped_up_diagonals,
              q.invalid_regions.size());
  EXPECT_EQ(g.ripped_up_diagonals, 0);
  EXPECT_GT(q.ripped_up_diagonals, 0);
  EXPECT_LT(q.failed_diagonals, g.failed_diagonals);
  EXPECT_LE(q.invalid_regions.size(), g.invalid_regions.size());
  expect_consistent(r.surface.mesh, q);
  std::vector<int> inner_uses(r.surface.mesh.n_vertices(), 0);
  for (const QuasiDualEdge& e : q.edges)
    if (!e.on_feature)
      for (size_t k = 1; k + 1 < e.vertices.size(); ++k) ++inner_uses[e.vertices[k]];
  EXPECT_LE(*std::max_element(inner_uses.begin(), inner_uses.end()), 1);
}

// modular_universal_joint's creases fade out inside its fillets: at 2000
// quads every chart is valid once those lines are cut back from their free
// ends to nodes of the wave (at both ends where both are free, or not cut
// where no chart side lies between). Cut up to their ends, the charts they
// end in get those ends as extra corners (3 charts with 6).
TEST(RealMeshFeatures, LinesFreeAtBothEndsLeaveValidChartsOnTheUniversalJoint) {
  RealRun r = run_mesh("modular_universal_joint.off", 2000);
  const QuasiDualComplex& q = r.complex;
  expect_consistent(r.surface.mesh, q);
  EXPECT_GT(q.trimmed_free_ends, 0);
  EXPECT_TRUE(q.invalid_regions.empty()) << q.invalid_regions.size() << " invalid, the first "
                                         << (q.invalid_reasons.empty() ? "" : q.invalid_reasons[0]);
  MscOptions keep;
  keep.trim_free_ends = false;
  const QuasiDualComplex whole = build_quasi_dual(r.surface, r.fields, r.wave, keep, quiet_context());
  std::printf("universal joint: %d lines trimmed (%d not cut), %zu charts, %zu invalid; untrimmed %zu invalid\n",
              q.trimmed_free_ends, q.uncut_lines, q.charts.size(), q.invalid_regions.size(),
              whole.invalid_regions.size());
  for (const std::string& reason : whole.invalid_reasons) std::printf("  untrimmed: %s\n", reason.c_str());
  ASSERT_FALSE(whole.invalid_regions.empty());
}

// fandisk and eight run in bench_msc: their fields and wave stages are too
// slow for this label today.
// Chart corners that are flat: at a node in the middle of a feature line
// (two feature edges, no corner), both of the chart's sides there run along
// the line; at an inner node, two edges meet there.
int flat_corners(const RealRun& r, const QuasiDualComplex& q) {
  const TriMesh& m = r.surface.mesh;
  const auto& feat = r.fields.features;
  std::vector<int> degree(q.nodes.size(), 0);
  for (const QuasiDualEdge& e : q.edges) ++degree[e.from], ++degree[e.to];
  int flat = 0;
  for (const Chart& c : q.charts)
    for (int k = 0; k < 4; ++k) {
      const auto v = m.vertex_handle(q.nodes[c.corners[k]].vertex);
      int feature_edges = 0;
      for (auto e : m.ve_range(v)) feature_edges += m.is_boundary(e) || feat.edge_is_feature[e.idx()];
      const bool along_line = q.edges[c.sides[k]].on_feature && q.edges[c.sides[(k + 3) % 4]].on_feature;
      if (feature_edges == 0) flat += degree[c.corners[k]] == 2;
      else if (feature_edges == 2 && !feat.vertex_is_corner[v.idx()]) flat += along_line;
    }
  return flat;
}

TEST(RealMeshFeatures, FlatNodesAreDissolvedOnFandisk) {
  RealRun r = run_mesh("fandisk.off", 2000);
  const QuasiDualComplex& q = r.complex;
  expect_consistent(r.surface.mesh, q);
  MscOptions keep;
  keep.dissolve_flat_nodes = false;
  const QuasiDualComplex kept = build_quasi_dual(r.surface, r.fields, r.wave, keep, quiet_context());
  const int before = flat_corners(r, kept), after = flat_corners(r, q);
  std::printf("fandisk: %d flat chart corners kept, %d left after dissolving %d nodes on lines and %d inside; "
              "%zu -> %zu charts, "
              "%zu -> %zu invalid\n",
              before, after, q.dissolved_line_nodes, q.dissolved_inner_nodes, kept.charts.size(), q.charts.size(),
              kept.invalid_regions.size(), q.invalid_regions.size());
  ASSERT_GT(before, 0);
  EXPECT_GT(q.dissolved_line_nodes + q.dissolved_inner_nodes, 0);
  EXPECT_LT(after, before);
  // Each line pair merges two charts into one on each side of the line, each inner node two into one.
  EXPECT_EQ(q.charts.size(), kept.charts.size() - q.dissolved_line_nodes - q.dissolved_inner_nodes);
  EXPECT_LE(q.invalid_regions.size(), kept.invalid_regions.size());
}

INSTANTIATE_TEST_SUITE_P(Shared, RealMesh, testing::Values("torus.obj"),
                         [](const testing::TestParamInfo<const char*>& info) {
                           std::string n = info.param;
                           return n.substr(0, n.find('.'));
                         });

}  // namespace
}  // namespace wq::test
