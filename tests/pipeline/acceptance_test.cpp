// End-to-end acceptance: every good shared mesh at 2000 and 5000 quads comes
// out as a valid pure-quad mesh with the input's topology, close to the input,
// with the requested quad count, and (fandisk) its features kept.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "core/field/fields.h"
#include "core/mesh/io.h"
#include "core/pipeline.h"
#include "core/report/distances.h"
#include "core/report/quad_metrics.h"

namespace wq {
namespace {

struct QuadTopology {
  int64_t non_quads = 0;
  int64_t non_manifold_edges = 0;  // used by > 2 faces
  int64_t misoriented_edges = 0;   // a directed edge used twice
  int64_t non_manifold_vertices = 0;
  int64_t components = 0;
  int64_t boundary_loops = 0;
  int64_t euler = 0;
};

// An independent recount from the quad mesh as faces of vertex indices.
QuadTopology recount(const QuadMesh& m) {
  QuadTopology t;
  std::map<std::pair<int, int>, int> directed;
  std::map<std::pair<int, int>, int> undirected;
  std::vector<std::vector<int>> faces;
  for (auto f : m.faces()) {
    std::vector<int> vs;
    for (auto v : m.fv_range(f)) vs.push_back(v.idx());
    if (vs.size() != 4) ++t.non_quads;
    for (size_t i = 0; i < vs.size(); ++i) {
      int a = vs[i], b = vs[(i + 1) % vs.size()];
      if (++directed[{a, b}] == 2) ++t.misoriented_edges;
      if (++undirected[{std::min(a, b), std::max(a, b)}] == 3) ++t.non_manifold_edges;
    }
    faces.push_back(vs);
  }
  // Components by union-find over face corners.
  std::vector<int> parent(m.n_vertices());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = int(i);
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  std::set<int> used;
  for (auto& f : faces)
    for (size_t i = 0; i < f.size(); ++i) {
      used.insert(f[i]);
      parent[find(f[i])] = find(f[(i + 1) % f.size()]);
    }
  std::set<int> roots;
  for (int v : used) roots.insert(find(v));
  t.components = int64_t(roots.size());
  // Boundary loops: components of the boundary-edge graph.
  std::vector<int> bparent(m.n_vertices());
  for (size_t i = 0; i < bparent.size(); ++i) bparent[i] = int(i);
  std::function<int(int)> bfind = [&](int x) { return bparent[x] == x ? x : bparent[x] = bfind(bparent[x]); };
  std::set<int> bverts;
  for (auto& [e, n] : undirected)
    if (n == 1) {
      bverts.insert(e.first);
      bverts.insert(e.second);
      bparent[bfind(e.first)] = bfind(e.second);
    }
  std::set<int> broots;
  for (int v : bverts) broots.insert(bfind(v));
  t.boundary_loops = int64_t(broots.size());
  t.euler = int64_t(used.size()) - int64_t(undirected.size()) + int64_t(faces.size());
  // Vertex manifoldness: the faces around each vertex form one fan (their
  // corner edges at the vertex are connected through shared edges).
  std::map<int, std::vector<std::pair<int, int>>> wedges;  // v -> (prev, next) per face
  for (auto& f : faces)
    for (size_t i = 0; i < f.size(); ++i)
      wedges[f[i]].push_back({f[(i + f.size() - 1) % f.size()], f[(i + 1) % f.size()]});
  for (auto& [v, ws] : wedges) {
    std::map<int, int> p;
    std::function<int(int)> pf = [&](int x) {
      auto it = p.find(x);
      if (it == p.end()) return p[x] = x;
      return it->second == x ? x : it->second = pf(it->second);
    };
    for (auto& [a, b] : ws) p[pf(a)] = pf(b);
    std::set<int> r;
    for (auto& [a, b] : ws) r.insert(pf(a));
    if (r.size() != 1) ++t.non_manifold_vertices;
  }
  return t;
}

struct Case {
  std::string file;
  int quads;
};

// Stable test names for ctest (the default printer shows the object's bytes).
void PrintTo(const Case& c, std::ostream* os) { *os << c.file << " at " << c.quads << " quads"; }

std::string case_name(const testing::TestParamInfo<Case>& info) {
  std::string n = info.param.file.substr(0, info.param.file.find('.'));
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n + "_" + std::to_string(info.param.quads);
}

class Acceptance : public testing::TestWithParam<Case> {};

TEST_P(Acceptance, CleanQuadsCloseToInput) {
  const Case& c = GetParam();
  PolygonSoup soup = read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/" + c.file);
  wavequad::v1::Constraints constraints;
  constraints.mutable_targets()->set_quads(c.quads);
  wavequad::v1::RemeshOptions options;
  StageContext ctx;
  PipelineArtifacts art;
  RemeshOutput out = remesh(soup, constraints, options, ctx, PipelineOptions{}, &art);

  const QuadTopology t = recount(out.mesh);
  EXPECT_EQ(t.non_quads, 0);
  EXPECT_EQ(t.non_manifold_edges, 0);
  EXPECT_EQ(t.misoriented_edges, 0);
  EXPECT_EQ(t.non_manifold_vertices, 0);
  EXPECT_EQ(t.components, art.findings.result.components);
  EXPECT_EQ(t.boundary_loops, art.findings.result.boundary_loops);
  EXPECT_EQ(t.euler, art.findings.result.euler_characteristic);

  const double n = double(out.mesh.n_faces());
  EXPECT_NEAR(n, c.quads, 0.1 * c.quads) << "quad count " << n;

  auto quad_report = measure_quads(out.mesh);
  EXPECT_EQ(quad_report.inverted_quads(), 0u);
  EXPECT_GT(quad_report.scaled_jacobian().min(), 0.0);

  // Input in input units, as the output.
  TriMesh input = art.surface.mesh;
  for (auto v : input.vertices())
    input.set_point(v, to_om(art.surface.to_unit.to_input(to_eigen(input.point(v)))));
  const double diagonal = art.findings.bbox_diagonal;
  auto d = measure_distances(out.mesh, input, DistanceOptions{}, diagonal);
  EXPECT_LE(d.quads_to_input_max(), 0.01 * diagonal);
  EXPECT_LE(d.input_to_quads_max(), 0.01 * diagonal);

  if (c.file == "fandisk.off") {
    // Every input feature edge (dihedral > 45°) lies within 0.5 % of the
    // diagonal of an output edge path.
    std::vector<SegmentTree::Primitive> features;
    for (auto e : input.edges()) {
      if (input.is_boundary(e)) continue;
      auto h = input.halfedge_handle(e, 0);
      auto n0 = input.calc_face_normal(input.face_handle(h));
      auto n1 = input.calc_face_normal(input.face_handle(input.opposite_halfedge_handle(h)));
      double cosang = std::clamp(double(dot(n0, n1)), -1.0, 1.0);
      if (std::acos(cosang) > 45.0 * M_PI / 180.0)
        features.push_back({to_eigen(input.point(input.from_vertex_handle(h))),
                            to_eigen(input.point(input.to_vertex_handle(h)))});
    }
    ASSERT_FALSE(features.empty());
    auto fa = measure_feature_alignment(out.mesh, features, diagonal);
    EXPECT_LE(fa.max_distance(), 0.005 * diagonal);
  }
}

const std::vector<Case> kCases = [] {
  std::vector<Case> cs;
  for (const char* f : {"fandisk.off", "bunny_decimated_libigl.off", "bunny_pmp.off", "eight.off", "torus.obj",
                        "3holes.off", "block.off", "casting.off", "Chassis_-_upright_f_l-1_front_upright-1_B9-1.off",
                        "modular_universal_joint.off", "fixed_top.ply", "60745__sf.obj", "camelhead.off",
                        "hemisphere.off", "nefertiti.obj", "igea.ply"})
    for (int q : {2000, 5000}) cs.push_back({f, q});
  return cs;
}();

INSTANTIATE_TEST_SUITE_P(SharedMeshes, Acceptance, testing::ValuesIn(kCases), case_name);

}  // namespace
}  // namespace wq
