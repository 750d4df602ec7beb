// fill_report on hand-made stage results, its JSON and its HTML page.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/mesh/primitives.h"
#include "core/report/fill_report.h"
#include "core/report/html.h"
#include "core/report/json.h"
#include "core/report/pictures.h"
#include "core/report/png.h"
#include "report_test_meshes.h"

namespace wq {
namespace {

// The cube's 12 edges as features: the triangle edges whose faces' normals differ.
FieldResult cube_features(const TriMesh& m) {
  FieldResult f;
  f.features.edge_is_feature.assign(m.n_edges(), 0);
  TriMesh copy = m;
  copy.request_face_normals();
  copy.update_face_normals();
  for (auto e : copy.edges()) {
    if (e.is_boundary()) continue;
    const auto n0 = copy.normal(e.h0().face()), n1 = copy.normal(e.h1().face());
    if (OpenMesh::dot(n0, n1) < 0.5) f.features.edge_is_feature[e.idx()] = 1;
  }
  f.sizes.spacing_lines = 12;  // the cube's edges, between its corners
  f.sizes.spacing_mismatch_after = 0.25;
  return f;
}

TEST(FillReport, CubeOfQuadsOnTheCube) {
  // A Similarity that is not the identity: the quads are in input units
  // (cube of side 1 at the origin), the surface in a unit frame.
  Surface surface = make_surface(make_cube(6, 1.0));
  const QuadMesh quads = make_quad_cube(3);
  // The features in the surface's own edges.
  const FieldResult fields = cube_features(surface.mesh);
  wavequad::v1::Constraints constraints;
  constraints.mutable_targets()->set_quads(54);
  wavequad::v1::RemeshOptions options;
  options.set_subdivision(3);
  FieldOptions fopt;
  WaveOptions wopt;

  ReportInputs in;
  in.surface = &surface;
  in.fields = &fields;
  in.quad_mesh = &quads;
  in.constraints = &constraints;
  in.options = &options;
  in.field_options = &fopt;
  in.wave_options = &wopt;
  in.version = "test";
  wavequad::v1::Report report;
  report.add_stages()->set_name("prepare");
  StageContext ctx;
  fill_report(in, report, ctx);

  EXPECT_EQ(report.stages_size(), 1);  // left alone
  const auto& sing = report.singularities();
  EXPECT_EQ(sing.count(), 8u);
  ASSERT_EQ(sing.interior_valences_size(), 1);
  EXPECT_EQ(sing.interior_valences(0).valence(), 3u);
  EXPECT_EQ(sing.interior_valences(0).count(), 8u);
  for (const auto& s : sing.singularities()) {
    // Every cube corner is an input vertex.
    EXPECT_GE(s.nearest_input_vertex(), 0);
    EXPECT_NEAR(s.distance_to_input_vertex(), 0.0, 1e-12);
    const auto& p = surface.mesh.point(TriMesh::VertexHandle(int(s.nearest_input_vertex())));
    EXPECT_NEAR((surface.to_unit.to_input(to_eigen(p)) -
                 Eigen::Vector3d(s.position().x(), s.position().y(), s.position().z()))
                    .norm(),
                0.0, 1e-12);
  }
  EXPECT_EQ(report.quads().quads(), 54u);
  EXPECT_NEAR(report.quads().corner_angle().min(), 90.0, 1e-9);
  EXPECT_NEAR(report.distances().hausdorff(), 0.0, 1e-12);
  EXPECT_NEAR(report.distances().bbox_diagonal(), std::sqrt(3.0), 1e-12);
  EXPECT_EQ(report.feature_alignment().feature_edges(), 12u * 6u);
  EXPECT_NEAR(report.feature_alignment().feature_length(), 12.0, 1e-12);
  EXPECT_NEAR(report.feature_alignment().max_distance(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(report.feature_alignment().covered_share(), 1.0);
  EXPECT_EQ(report.fields().feature_edges(), 72u);
  EXPECT_EQ(report.fields().corner_spaced_lines(), 12u);
  EXPECT_DOUBLE_EQ(report.fields().corner_spacing_mismatch(), 0.25);
  EXPECT_EQ(report.constraints().targets().quads(), 54u);
  EXPECT_EQ(report.options().subdivision(), 3u);
  EXPECT_DOUBLE_EQ(report.effective().feature_angle_deg(), 45.0);
  EXPECT_EQ(report.effective().wave_method(), "direct");
  EXPECT_FALSE(report.has_fit_error());  // no size field given

  // JSON round trip in the proto's field names, zeros included.
  const std::string json = report_to_json(report);
  EXPECT_NE(json.find("\"singularities\""), std::string::npos);
  EXPECT_NE(json.find("\"share_within_10_of_90\""), std::string::npos);
  EXPECT_NE(json.find("\"inverted_quads\": \"0\""), std::string::npos);
  const auto back = report_from_json(json);
  EXPECT_EQ(back.SerializeAsString(), report.SerializeAsString());

  // The page holds the picture, three histograms and the figures.
  View view;
  view.width = 200;
  view.height = 150;
  const std::string png = encode_png(render_quad_mesh(quads, view));
  const std::string html = report_html(report, {{"quads", png}});
  EXPECT_NE(html.find("data:image/png;base64," + base64_encode(png)), std::string::npos);
  size_t svgs = 0;
  for (size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1)) ++svgs;
  EXPECT_EQ(svgs, 3u);
  EXPECT_NE(html.find("singularities N_sp</th><td>8<"), std::string::npos);
}

TEST(FillReport, Base64) {
  EXPECT_EQ(base64_encode(""), "");
  EXPECT_EQ(base64_encode("f"), "Zg==");
  EXPECT_EQ(base64_encode("fo"), "Zm8=");
  EXPECT_EQ(base64_encode("foo"), "Zm9v");
  EXPECT_EQ(base64_encode("foobar"), "Zm9vYmFy");
}

TEST(FillReport, InputFindingsAndRepairs) {
  // Two triangles sharing an edge plus a duplicate vertex and an unused one.
  PolygonSoup soup;
  soup.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}, {5, 5, 5}};
  soup.polygons = {{0, 1, 2}, {2, 4, 3}};
  MeshFindings findings;
  const Surface s = prepare_surface(soup, RepairOptions{}, &findings);
  const auto r = input_report(findings);
  EXPECT_EQ(r.vertices(), 6u);
  EXPECT_EQ(r.faces(), 2u);
  bool unreferenced = false, weld = false;
  for (const auto& f : r.findings())
    if (f.kind() == "unreferenced_vertex") {
      unreferenced = true;
      EXPECT_EQ(f.count(), 1u);
      ASSERT_EQ(f.examples_size(), 1);
      EXPECT_EQ(f.examples(0), 5);
    }
  for (const auto& rep : r.repairs())
    if (rep.action() == "weld_duplicates") weld = rep.count() == 1;
  EXPECT_TRUE(unreferenced);
  EXPECT_TRUE(weld);
  EXPECT_EQ(r.repaired_vertices(), 4u);
  EXPECT_EQ(r.repaired_faces(), 2u);
  EXPECT_EQ(r.repaired_boundary_loops(), 1u);
  EXPECT_EQ(s.mesh.n_faces(), 2u);
}

}  // namespace
}  // namespace wq
