// CreateJob refuses bad input at once with INVALID_ARGUMENT and a reason,
// answers limits with the limit in the message, and keeps serving.
#include <draco/compression/encode.h>
#include <draco/point_cloud/point_cloud_builder.h>

#include "service_fixture.h"

namespace wq::test {
namespace {

class Validation : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto o = loopback_options();
    o.workers = 0;  // nothing here needs to run
    o.max_request_mb = 1;
    o.max_vertices = 5000;
    server_ = new TestServer(o);
  }
  static void TearDownTestSuite() { delete server_; }

  grpc::Status create(const v1::CreateJobRequest& r, v1::Job* job = nullptr) {
    v1::Job j;
    auto ctx = context();
    return server_->stub->CreateJob(ctx.get(), r, job ? job : &j);
  }
  // The server still answers: a fresh valid job is accepted.
  void expect_still_serving() {
    v1::Job job;
    ASSERT_TRUE(create(create_request(draco_of("torus.obj")), &job).ok());
    EXPECT_EQ(job.state(), v1::JOB_STATE_QUEUED);
  }
  static TestServer* server_;
};
TestServer* Validation::server_ = nullptr;

TEST_F(Validation, GarbageBytesAreInvalidArgument) {
  auto s = create(create_request("this is not a draco buffer at all"));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("mesh_draco"), std::string::npos) << s.error_message();
  expect_still_serving();
}

TEST_F(Validation, EmptyMeshIsInvalidArgument) {
  auto s = create(create_request(""));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("empty"), std::string::npos) << s.error_message();
}

TEST_F(Validation, DracoPointCloudIsInvalidArgument) {
  draco::PointCloudBuilder b;
  b.Start(4);
  int att = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const float pts[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int i = 0; i < 4; ++i) b.SetAttributeValueForPoint(att, draco::PointIndex(i), pts[i]);
  auto pc = b.Finalize(false);
  ASSERT_TRUE(pc);
  draco::Encoder enc;
  draco::EncoderBuffer buf;
  ASSERT_TRUE(enc.EncodePointCloudToBuffer(*pc, &buf).ok());
  auto s = create(create_request(std::string(buf.data(), buf.size())));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_FALSE(s.error_message().empty());
  expect_still_serving();
}

TEST_F(Validation, UnrepairableNonManifoldMeshIsInvalidArgument) {
  // beetle.obj has 47 edges shared by more than two faces: refused under
  // the default policy.
  auto s = create(create_request(draco_of("beetle.obj")));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("manifold"), std::string::npos) << s.error_message();
  expect_still_serving();
}

TEST_F(Validation, OutOfRangeConstraintIndicesAreInvalidArgument) {
  const std::string torus = draco_of("torus.obj");  // 576 vertices, 1152 faces
  {
    auto r = create_request(torus);
    r.mutable_request()->mutable_constraints()->mutable_features()->add_corners(576);
    auto s = create(r);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(s.error_message().find("constraints.features.corners[0]"), std::string::npos) << s.error_message();
    EXPECT_NE(s.error_message().find("576"), std::string::npos) << s.error_message();
  }
  {
    auto r = create_request(torus);
    auto* e = r.mutable_request()->mutable_constraints()->mutable_features()->add_edges();
    e->set_a(3);
    e->set_b(100000);
    auto s = create(r);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(s.error_message().find("constraints.features.edges[0].b"), std::string::npos) << s.error_message();
  }
  {
    auto r = create_request(torus);
    auto* sz = r.mutable_request()->mutable_constraints()->add_sizes();
    sz->mutable_region()->mutable_faces()->add_indices(1152);
    sz->set_size(0.1);
    auto s = create(r);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(s.error_message().find("constraints.sizes[0].region.faces[0]"), std::string::npos) << s.error_message();
  }
  {  // in range: accepted
    auto r = create_request(torus);
    r.mutable_request()->mutable_constraints()->mutable_features()->add_corners(575);
    EXPECT_TRUE(create(r).ok());
  }
  expect_still_serving();
}

TEST_F(Validation, TooManyVerticesNamesTheLimit) {
  auto s = create(create_request(draco_of("fandisk.off")));  // 7,229 > 5,000
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("5000"), std::string::npos) << s.error_message();
  EXPECT_NE(s.error_message().find("--max-vertices"), std::string::npos) << s.error_message();
  expect_still_serving();
}

TEST_F(Validation, OversizeRequestIsResourceExhausted) {
  auto s = create(create_request(std::string(2 << 20, 'x')));  // 2 MiB > --max-request-mb 1
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(s.error_message().find("1048576"), std::string::npos) << s.error_message();
  expect_still_serving();
}

TEST_F(Validation, BadNamesAndUnknownJobs) {
  v1::Job job;
  v1::GetJobRequest g;
  g.set_name("nonsense");
  auto ctx = context();
  EXPECT_EQ(server_->stub->GetJob(ctx.get(), g, &job).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  g.set_name("jobs/doesnotexist");
  ctx = context();
  EXPECT_EQ(server_->stub->GetJob(ctx.get(), g, &job).error_code(), grpc::StatusCode::NOT_FOUND);
  grpc::Status st;
  watch_all(*server_->stub, "jobs/doesnotexist", false, &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  v1::RemeshResult res;
  v1::GetResultRequest gr;
  gr.set_name("jobs/doesnotexist");
  ctx = context();
  EXPECT_EQ(server_->stub->GetResult(ctx.get(), gr, &res).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(Validation, RemeshStreamRefusesBadInputToo) {
  v1::RemeshRequest r;
  r.set_mesh_draco("garbage");
  auto ctx = context();
  auto reader = server_->stub->Remesh(ctx.get(), r);
  v1::RemeshResponse resp;
  EXPECT_FALSE(reader->Read(&resp));
  auto s = reader->Finish();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  expect_still_serving();
}

}  // namespace
}  // namespace wq::test
