// The job resource without running the pipeline (no workers): queue limits,
// request_id, cancel of queued jobs, watch snapshots, heartbeats, listing,
// health checking and reflection.
#include <condition_variable>
#include <mutex>

#include <grpcpp/generic/generic_stub.h>

#include "service_fixture.h"

namespace wq::test {
namespace {

server::ServerOptions idle_options(size_t queue_depth) {
  auto o = loopback_options();
  o.workers = 0;
  o.queue_depth = queue_depth;
  return o;
}

grpc::Status create(TestServer& s, const v1::CreateJobRequest& r, v1::Job* job) {
  auto ctx = context();
  return s.stub->CreateJob(ctx.get(), r, job);
}

TEST(Jobs, FullQueueIsResourceExhausted) {
  TestServer s(idle_options(2));
  const auto r = create_request(draco_of("torus.obj"));
  v1::Job a, b, c;
  ASSERT_TRUE(create(s, r, &a).ok());
  ASSERT_TRUE(create(s, r, &b).ok());
  auto st = create(s, r, &c);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(st.error_message().find("queue"), std::string::npos) << st.error_message();
  EXPECT_NE(a.name(), b.name());
  // The refused job was not kept.
  v1::ListJobsResponse list;
  auto ctx = context();
  ASSERT_TRUE(s.stub->ListJobs(ctx.get(), v1::ListJobsRequest(), &list).ok());
  EXPECT_EQ(list.jobs_size(), 2);
}

TEST(Jobs, RepeatedRequestIdReturnsTheSameJob) {
  TestServer s(idle_options(4));
  auto r = create_request(draco_of("torus.obj"));
  r.set_request_id("client-retry-7f3a");
  v1::Job first, second, other;
  ASSERT_TRUE(create(s, r, &first).ok());
  ASSERT_TRUE(create(s, r, &second).ok());
  EXPECT_EQ(first.name(), second.name());
  EXPECT_EQ(second.request_id(), "client-retry-7f3a");
  r.set_request_id("client-retry-other");
  ASSERT_TRUE(create(s, r, &other).ok());
  EXPECT_NE(other.name(), first.name());
  v1::ListJobsResponse list;
  auto ctx = context();
  ASSERT_TRUE(s.stub->ListJobs(ctx.get(), v1::ListJobsRequest(), &list).ok());
  EXPECT_EQ(list.jobs_size(), 2);
}

TEST(Jobs, CancelQueuedJobThenCancelAgainIsFailedPrecondition) {
  TestServer s(idle_options(4));
  v1::Job job;
  ASSERT_TRUE(create(s, create_request(draco_of("torus.obj")), &job).ok());
  v1::CancelJobRequest c;
  c.set_name(job.name());
  v1::Job after;
  auto ctx = context();
  ASSERT_TRUE(s.stub->CancelJob(ctx.get(), c, &after).ok());
  EXPECT_EQ(after.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_TRUE(after.has_end_time());
  ctx = context();
  auto st = s.stub->CancelJob(ctx.get(), c, &after);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  // No result for a cancelled job.
  v1::GetResultRequest g;
  g.set_name(job.name());
  v1::RemeshResult res;
  ctx = context();
  EXPECT_EQ(s.stub->GetResult(ctx.get(), g, &res).error_code(), grpc::StatusCode::FAILED_PRECONDITION);
}

TEST(Jobs, WatchSendsSnapshotHeartbeatsAndTheTerminalState) {
  TestServer s(idle_options(4));
  v1::Job job;
  ASSERT_TRUE(create(s, create_request(draco_of("torus.obj")), &job).ok());
  std::vector<v1::JobEvent> events;
  grpc::Status st;
  std::thread watcher([&] { events = watch_all(*s.stub, job.name(), false, &st, 30); });
  std::this_thread::sleep_for(std::chrono::milliseconds(700));  // heartbeat every 200 ms
  v1::CancelJobRequest c;
  c.set_name(job.name());
  v1::Job after;
  auto ctx = context();
  ASSERT_TRUE(s.stub->CancelJob(ctx.get(), c, &after).ok());
  watcher.join();
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_GE(events.size(), 3u);
  EXPECT_EQ(events.front().kind(), v1::JobEvent::KIND_SNAPSHOT);
  EXPECT_EQ(events.front().job().state(), v1::JOB_STATE_QUEUED);
  int heartbeats = 0;
  for (auto& e : events) heartbeats += e.kind() == v1::JobEvent::KIND_HEARTBEAT;
  EXPECT_GE(heartbeats, 1);
  EXPECT_EQ(events.back().kind(), v1::JobEvent::KIND_FINISHED);
  EXPECT_EQ(events.back().job().state(), v1::JOB_STATE_CANCELLED);

  // Reattaching to a finished job: snapshot, then the terminal state.
  auto again = watch_all(*s.stub, job.name(), false, &st, 30);
  ASSERT_TRUE(st.ok());
  ASSERT_EQ(again.size(), 2u);
  EXPECT_EQ(again[0].kind(), v1::JobEvent::KIND_SNAPSHOT);
  EXPECT_EQ(again[1].kind(), v1::JobEvent::KIND_FINISHED);
  EXPECT_EQ(again[1].job().state(), v1::JOB_STATE_CANCELLED);
}

TEST(Jobs, ClosingAWatchDoesNotCancelTheJob) {
  TestServer s(idle_options(4));
  v1::Job job;
  ASSERT_TRUE(create(s, create_request(draco_of("torus.obj")), &job).ok());
  {
    grpc::ClientContext ctx;
    v1::WatchJobRequest req;
    req.set_name(job.name());
    auto reader = s.stub->WatchJob(&ctx, req);
    v1::JobEvent ev;
    ASSERT_TRUE(reader->Read(&ev));
    EXPECT_EQ(ev.kind(), v1::JobEvent::KIND_SNAPSHOT);
    ctx.TryCancel();
    while (reader->Read(&ev)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  v1::GetJobRequest g;
  g.set_name(job.name());
  v1::Job now;
  auto ctx = context();
  ASSERT_TRUE(s.stub->GetJob(ctx.get(), g, &now).ok());
  EXPECT_EQ(now.state(), v1::JOB_STATE_QUEUED);
}

TEST(Jobs, ListPagesNewestFirstAndFiltersByState) {
  TestServer s(idle_options(8));
  const auto r = create_request(draco_of("torus.obj"));
  std::vector<std::string> names;
  for (int i = 0; i < 5; ++i) {
    v1::Job j;
    ASSERT_TRUE(create(s, r, &j).ok());
    names.push_back(j.name());
  }
  v1::CancelJobRequest c;
  c.set_name(names[1]);
  v1::Job after;
  auto ctx = context();
  ASSERT_TRUE(s.stub->CancelJob(ctx.get(), c, &after).ok());

  std::vector<std::string> seen;
  v1::ListJobsRequest lr;
  lr.set_page_size(2);
  for (int page = 0; page < 10; ++page) {
    v1::ListJobsResponse resp;
    ctx = context();
    ASSERT_TRUE(s.stub->ListJobs(ctx.get(), lr, &resp).ok());
    EXPECT_LE(resp.jobs_size(), 2);
    for (auto& j : resp.jobs()) seen.push_back(j.name());
    if (resp.next_page_token().empty()) break;
    lr.set_page_token(resp.next_page_token());
  }
  ASSERT_EQ(seen, std::vector<std::string>(names.rbegin(), names.rend()));

  v1::ListJobsRequest only_cancelled;
  only_cancelled.set_state(v1::JOB_STATE_CANCELLED);
  v1::ListJobsResponse resp;
  ctx = context();
  ASSERT_TRUE(s.stub->ListJobs(ctx.get(), only_cancelled, &resp).ok());
  ASSERT_EQ(resp.jobs_size(), 1);
  EXPECT_EQ(resp.jobs(0).name(), names[1]);
}

// grpc.health.v1.Health/Check with the messages written out by hand (the
// health proto is not installed): request {service = ""} is empty, the
// response is field 1 (varint) = 1 SERVING / 2 NOT_SERVING.
int health_status(std::shared_ptr<grpc::Channel> ch, const std::string& service) {
  grpc::GenericStub generic(ch);
  std::string req;
  if (!service.empty()) {
    req.push_back(0x0a);
    req.push_back(char(service.size()));
    req += service;
  }
  grpc::Slice slice(req);
  grpc::ByteBuffer in(&slice, 1), out;
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  std::mutex mu;
  std::condition_variable cv;
  bool done = false;
  grpc::Status status;
  generic.UnaryCall(&ctx, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &in, &out, [&](grpc::Status s) {
    std::lock_guard<std::mutex> g(mu);
    status = s;
    done = true;
    cv.notify_one();
  });
  std::unique_lock<std::mutex> lock(mu);
  cv.wait(lock, [&] { return done; });
  if (!status.ok()) return -int(status.error_code());
  std::vector<grpc::Slice> slices;
  out.Dump(&slices);
  std::string bytes;
  for (auto& s : slices) bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  if (bytes.size() == 2 && bytes[0] == 0x08) return bytes[1];
  return bytes.empty() ? 0 : 100;
}

TEST(Jobs, HealthIsServing) {
  TestServer s(idle_options(4));
  EXPECT_EQ(health_status(s.channel, ""), 1);
  EXPECT_EQ(health_status(s.channel, "wavequad.v1.Remesher"), 1);
  EXPECT_EQ(health_status(s.channel, "no.such.Service"), -int(grpc::StatusCode::NOT_FOUND));
}

TEST(Jobs, ReflectionListsTheService) {
  TestServer s(idle_options(4));
  grpc::GenericStub generic(s.channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  grpc::CompletionQueue cq;
  auto call = generic.PrepareCall(&ctx, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  void* tag;
  bool ok;
  call->StartCall(reinterpret_cast<void*>(1));
  ASSERT_TRUE(cq.Next(&tag, &ok) && ok);
  // ServerReflectionRequest { list_services = "" } : field 7, length 0.
  std::string req("\x3a\x00", 2);
  grpc::Slice slice(req);
  grpc::ByteBuffer in(&slice, 1);
  call->Write(in, reinterpret_cast<void*>(2));
  ASSERT_TRUE(cq.Next(&tag, &ok) && ok);
  grpc::ByteBuffer out;
  call->Read(&out, reinterpret_cast<void*>(3));
  ASSERT_TRUE(cq.Next(&tag, &ok) && ok);
  std::vector<grpc::Slice> slices;
  out.Dump(&slices);
  std::string bytes;
  for (auto& sl : slices) bytes.append(reinterpret_cast<const char*>(sl.begin()), sl.size());
  EXPECT_NE(bytes.find("wavequad.v1.Remesher"), std::string::npos);
  EXPECT_NE(bytes.find("grpc.health.v1.Health"), std::string::npos);
  ctx.TryCancel();
  grpc::Status st;
  call->Finish(&st, reinterpret_cast<void*>(4));
  while (cq.Next(&tag, &ok) && tag != reinterpret_cast<void*>(4)) {
  }
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
}

TEST(Jobs, ShutdownFailsQueuedJobsWatchersSeeItAndNewJobsAreRefused) {
  auto s = std::make_unique<TestServer>(idle_options(4));
  v1::Job job;
  ASSERT_TRUE(create(*s, create_request(draco_of("torus.obj")), &job).ok());
  std::vector<v1::JobEvent> events;
  grpc::Status st;
  std::thread watcher([&] { events = watch_all(*s->stub, job.name(), false, &st, 30); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  s->server->shutdown();
  watcher.join();
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().kind(), v1::JobEvent::KIND_FINISHED);
  EXPECT_EQ(events.back().job().state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(events.back().job().error().code(), int(grpc::StatusCode::UNAVAILABLE));
  v1::Job j;
  EXPECT_EQ(create(*s, create_request(draco_of("torus.obj")), &j).error_code(), grpc::StatusCode::UNAVAILABLE);
}

}  // namespace
}  // namespace wq::test
