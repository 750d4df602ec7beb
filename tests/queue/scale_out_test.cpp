// Scale-out behind the Redis queue with the real wavequad-server binary:
// separate API and worker processes, real jobs through the real pipeline,
// crashes (kill -9), a Redis restart, a cross-pod watch and a poison job.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include "core/pipeline.h"
#include "queue/cluster.h"
#include "server/redis_streams.h"

using namespace wq::testing;
using namespace std::chrono_literals;
using wq::server::RedisClient;
using wavequad::v1::Job;
using wavequad::v1::JobEvent;

namespace {

class ScaleOut : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(server_binary())) GTEST_SKIP() << "no " << server_binary();
    logs_ = make_temp_dir("wq-scaleout-");
  }
  void TearDown() override {
    if (HasFailure())
      for (auto& s : servers_) std::cerr << "---- " << s->name() << " log:\n" << s->log() << "\n";
    servers_.clear();
    std::error_code ec;
    if (!HasFailure()) std::filesystem::remove_all(logs_, ec);
  }
  ServerProcess& api(const std::string& name) {
    servers_.push_back(std::make_unique<ServerProcess>(
        logs_, name, std::vector<std::string>{"--role", "api", "--queue", redis_.url(), "--queue-depth", "64"}));
    return *servers_.back();
  }
  ServerProcess& worker(const std::string& name, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"--role", "worker", "--queue", redis_.url(), "--workers", "1",
                                     "--queue-claim-timeout", "2"};
    args.insert(args.end(), extra.begin(), extra.end());
    servers_.push_back(std::make_unique<ServerProcess>(logs_, name, args));
    return *servers_.back();
  }

  // Every job ran to SUCCEEDED exactly once: one FINISHED event, the result
  // decodes to a pure quad mesh, the queue holds nothing.
  void expect_succeeded_once(RedisClient& c, wavequad::v1::Remesher::Stub& stub, const Job& job,
                             long long expected_attempts) {
    auto rec = job_record(c, job.name());
    ASSERT_TRUE(rec) << job.name();
    EXPECT_EQ(rec->attempt, expected_attempts) << job.name();
    std::string id = job.name().substr(5);
    auto events = wq::server::stream_range(c, "wavequad:job:{" + id + "}:events", "-", "+", 10000);
    int finished = 0, started = 0;
    for (auto& e : events) {
      JobEvent ev;
      ASSERT_TRUE(ev.ParseFromString(*e.field("e")));
      finished += ev.kind() == JobEvent::KIND_FINISHED;
      started += ev.kind() == JobEvent::KIND_STATE;
    }
    EXPECT_EQ(finished, 1) << job.name();
    EXPECT_EQ(started, expected_attempts) << job.name();
    wavequad::v1::GetResultRequest req;
    req.set_name(job.name());
    wavequad::v1::RemeshResult result;
    auto ctx = context_with_deadline(30s);
    auto st = stub.GetResult(ctx.get(), req, &result);
    ASSERT_TRUE(st.ok()) << st.error_message();
    auto quads = wq::decode_draco(result.mesh_draco());
    EXPECT_GT(quads.polygons.size(), 0u);
    for (const auto& p : quads.polygons) ASSERT_EQ(p.size(), 4u) << job.name() << ": not a quad";
  }

  RedisServerFixture redis_;
  std::string logs_;
  std::vector<std::unique_ptr<ServerProcess>> servers_;
};

void expect_queue_empty(RedisClient& c) {
  EXPECT_EQ(c.command({"XLEN", "wavequad:queue"}).value().integer(), 0);
  EXPECT_EQ(wq::server::stream_pending_count(c, "wavequad:queue", "workers"), 0);
}

}  // namespace

TEST_F(ScaleOut, TwoApisTwoWorkersRunTenJobsEachExactlyOnce) {
  auto& a = api("api-a");
  auto& b = api("api-b");
  worker("worker-1");
  worker("worker-2");
  auto sa = a.stub(), sb = b.stub();
  const std::string mesh = shared_mesh_draco("torus.obj");
  std::vector<Job> jobs(10);
  for (int i = 0; i < 10; ++i) {
    auto st = create_job(i % 2 ? *sb : *sa, mesh, &jobs[i]);
    ASSERT_TRUE(st.ok()) << st.error_message();
  }
  RedisClient c(redis_.endpoint());
  std::set<std::string> owners;
  for (int i = 0; i < 10; ++i) {
    auto done = wait_job(i % 2 ? *sa : *sb, jobs[i].name(), 600s);  // asked on the other API
    ASSERT_TRUE(done);
    ASSERT_EQ(done->state(), wavequad::v1::JOB_STATE_SUCCEEDED) << done->error().message();
    expect_succeeded_once(c, i % 2 ? *sa : *sb, jobs[i], 1);
    owners.insert(job_record(c, jobs[i].name())->owner.substr(0, job_record(c, jobs[i].name())->owner.find('/')));
  }
  EXPECT_EQ(owners.size(), 2u) << "both workers should have taken jobs";
  expect_queue_empty(c);
}

TEST_F(ScaleOut, AJobWhoseWorkerIsKilledMidRunCompletesOnTheOtherOnce) {
  auto& a = api("api-a");
  std::vector<ServerProcess*> workers = {&worker("worker-1"), &worker("worker-2")};
  auto stub = a.stub();
  Job job;
  ASSERT_TRUE(create_job(*stub, shared_mesh_draco("torus.obj"), &job).ok());
  RedisClient c(redis_.endpoint());
  // Kill whichever worker runs it, as soon as it runs.
  ServerProcess* victim = nullptr;
  for (int i = 0; i < 3000 && !victim; ++i) {
    auto rec = job_record(c, job.name());
    ASSERT_TRUE(rec);
    ASSERT_NE(rec->state, "3") << "the job finished before it could be interrupted";
    if (rec->state == "2")
      for (auto* w : workers)
        if (owned_by(rec->owner, w->pid())) victim = w;
    if (!victim) std::this_thread::sleep_for(5ms);
  }
  ASSERT_TRUE(victim);
  std::this_thread::sleep_for(100ms);  // into the pipeline
  victim->kill9();
  auto done = wait_job(*stub, job.name(), 600s);
  ASSERT_TRUE(done);
  ASSERT_EQ(done->state(), wavequad::v1::JOB_STATE_SUCCEEDED) << done->error().message();
  expect_succeeded_once(c, *stub, job, 2);
  ServerProcess* survivor = victim == workers[0] ? workers[1] : workers[0];
  EXPECT_TRUE(owned_by(job_record(c, job.name())->owner, survivor->pid()));
  expect_queue_empty(c);
}

TEST_F(ScaleOut, QueuedJobsSurviveARedisRestartAndTheApiIsUnavailableMeanwhile) {
  auto& a = api("api-a");
  auto stub = a.stub();
  const std::string mesh = shared_mesh_draco("torus.obj");
  std::vector<Job> jobs(4);
  for (auto& j : jobs) ASSERT_TRUE(create_job(*stub, mesh, &j).ok());
  redis_.kill9();  // a crash: only what was fsynced survives (appendfsync always)
  Job refused;
  auto st = create_job(*stub, mesh, &refused);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE) << st.error_message();
  redis_.start();
  worker("worker-1");
  RedisClient c(redis_.endpoint());
  for (auto& j : jobs) {
    auto done = wait_job(*stub, j.name(), 600s);
    ASSERT_TRUE(done);
    ASSERT_EQ(done->state(), wavequad::v1::JOB_STATE_SUCCEEDED) << done->error().message();
    expect_succeeded_once(c, *stub, j, 1);
  }
  expect_queue_empty(c);
}

TEST_F(ScaleOut, AWatcherOnOneApiFollowsAJobSubmittedThroughAnother) {
  auto& a = api("api-a");
  auto& b = api("api-b");
  worker("worker-1");
  auto sa = a.stub(), sb = b.stub();
  Job job;
  ASSERT_TRUE(create_job(*sb, shared_mesh_draco("torus.obj"), &job).ok());
  wavequad::v1::WatchJobRequest req;
  req.set_name(job.name());
  // From the first stored event: the worker may have started the job (and
  // its short prepare stage) before the watch attaches.
  req.set_after_sequence(0);
  auto ctx = context_with_deadline(600s);
  auto reader = sa->WatchJob(ctx.get(), req);
  JobEvent ev;
  std::vector<JobEvent> events;
  while (reader->Read(&ev)) {
    events.push_back(ev);
    if (ev.kind() == JobEvent::KIND_FINISHED) break;
  }
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().kind(), JobEvent::KIND_SNAPSHOT);
  ASSERT_EQ(events.back().kind(), JobEvent::KIND_FINISHED);
  EXPECT_EQ(events.back().job().state(), wavequad::v1::JOB_STATE_SUCCEEDED);
  // Every stage started, in pipeline order (the only step back is a chart
  // repair or quad-count round going from msc to fields again); stored
  // sequences never go back.
  auto index = [](const std::string& stage) {
    return int(std::find(wq::kStages.begin(), wq::kStages.end(), stage) - wq::kStages.begin());
  };
  std::vector<int> stages;
  uint64_t seq = 0;
  for (auto& e : events) {
    if (e.kind() == JobEvent::KIND_STAGE_STARTED) {
      ASSERT_LT(index(e.job().stage()), int(wq::kStages.size())) << "unknown stage " << e.job().stage();
      stages.push_back(index(e.job().stage()));
    }
    if (e.kind() != JobEvent::KIND_SNAPSHOT && e.kind() != JobEvent::KIND_HEARTBEAT) {
      EXPECT_GT(e.sequence(), seq);
      seq = e.sequence();
    }
  }
  ASSERT_FALSE(stages.empty());
  EXPECT_EQ(stages.front(), 0) << "the first stage started is " << wq::kStages[size_t(stages.front())];
  EXPECT_EQ(stages.back(), int(wq::kStages.size()) - 1);
  const int fields = index("fields"), msc = index("msc");
  for (size_t i = 1; i < stages.size(); ++i)
    EXPECT_TRUE(stages[i] == stages[i - 1] + 1 || (stages[i] == fields && stages[i - 1] == msc))
        << wq::kStages[size_t(stages[i - 1])] << " -> " << wq::kStages[size_t(stages[i])];
  ctx->TryCancel();
}

TEST_F(ScaleOut, APoisonJobEndsFailedAfterMaxDeliveriesAndWorkersGoOn) {
  auto& a = api("api-a");
  const std::vector<std::string> extra = {"--queue-max-deliveries", "2"};
  std::vector<ServerProcess*> workers = {&worker("worker-1", extra), &worker("worker-2", extra)};
  auto stub = a.stub();
  Job poison;
  ASSERT_TRUE(create_job(*stub, shared_mesh_draco("fandisk.off"), &poison).ok());
  RedisClient c(redis_.endpoint());
  // This job kills every worker that runs it: the test plays the crash.
  int kills = 0, spawned = 2;
  auto until = std::chrono::steady_clock::now() + 300s;
  while (std::chrono::steady_clock::now() < until) {
    auto rec = job_record(c, poison.name());
    ASSERT_TRUE(rec);
    if (rec->state == "4") break;  // FAILED
    ASSERT_NE(rec->state, "3") << "the job finished before it could be interrupted";
    for (auto*& w : workers) {
      if (rec->state == "2" && owned_by(rec->owner, w->pid()) && w->running()) {
        w->kill9();
        ++kills;
        w = &worker("worker-" + std::to_string(++spawned), extra);
      }
    }
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_EQ(kills, 2);
  auto done = wait_job(*stub, poison.name(), 30s);
  ASSERT_TRUE(done);
  EXPECT_EQ(done->state(), wavequad::v1::JOB_STATE_FAILED);
  EXPECT_NE(done->error().message().find("poison job"), std::string::npos) << done->error().message();
  // The workers go on with other jobs.
  Job next;
  ASSERT_TRUE(create_job(*stub, shared_mesh_draco("torus.obj"), &next).ok());
  auto ok = wait_job(*stub, next.name(), 600s);
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->state(), wavequad::v1::JOB_STATE_SUCCEEDED) << ok->error().message();
  expect_queue_empty(c);
}
