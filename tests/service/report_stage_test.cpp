// The report stage seen through the service, on the flat square that runs
// end to end today (0.2 x 0.125, s = 1): the watch streams every stage of
// kStages in order with "report" last, and the result's report holds the
// report stage's figures for the mesh returned.
#include <algorithm>

#include "core/pipeline.h"
#include "service_fixture.h"

namespace wq::test {
namespace {

TEST(ReportStage, StreamedLastAndFilledInTheResult) {
  TestServer s;
  v1::CreateJobRequest cr =
      create_request(encode_draco(read_mesh(std::string(WAVEQUAD_TEST_DATA) + "/square.off")));
  auto* targets = cr.mutable_request()->mutable_constraints()->mutable_targets();
  targets->mutable_size_xy()->set_size_x(0.2);
  targets->mutable_size_xy()->set_size_y(0.125);
  cr.mutable_request()->mutable_options()->set_subdivision(1);
  v1::Job job;
  auto ctx = context();
  ASSERT_TRUE(s.stub->CreateJob(ctx.get(), cr, &job).ok());

  grpc::Status st;
  const auto events = watch_all(*s.stub, job.name(), true, &st, 300, 0);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_FALSE(events.empty());
  const auto& end = events.back();
  ASSERT_EQ(end.kind(), v1::JobEvent::KIND_FINISHED);
  ASSERT_EQ(end.job().state(), v1::JOB_STATE_SUCCEEDED) << end.job().error().message();

  std::vector<std::string> started;
  bool report_progress = false;
  for (const auto& e : events) {
    if (e.kind() == v1::JobEvent::KIND_STAGE_STARTED) {
      started.push_back(e.job().stage());
      EXPECT_EQ(e.job().stage(), kStages.at(size_t(e.job().stage_index())));
    }
    if (e.kind() == v1::JobEvent::KIND_PROGRESS && e.job().stage() == "report") report_progress = true;
  }
  // No chart repair on the square: each stage once, in order.
  EXPECT_EQ(started, std::vector<std::string>(kStages.begin(), kStages.end()));
  EXPECT_TRUE(report_progress);

  const v1::Report& rep = end.result().report();
  ASSERT_EQ(rep.stages_size(), int(kStages.size()));
  EXPECT_EQ(rep.stages(rep.stages_size() - 1).name(), "report");
  const PolygonSoup mesh = decode_draco(end.result().mesh_draco());
  EXPECT_EQ(rep.quads().quads(), mesh.polygons.size());
  EXPECT_EQ(rep.fit_error().quads(), mesh.polygons.size());
  EXPECT_GT(rep.distances().samples_on_input(), 0u);
  EXPECT_TRUE(rep.has_singularities());
}

}  // namespace
}  // namespace wq::test
