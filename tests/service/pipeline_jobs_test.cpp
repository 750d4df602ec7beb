// Jobs that run the real pipeline: the result equals an in-process remesh,
// progress arrives for every stage in order, a second watcher sees the same
// end, cancel mid-wave, deadlines, and many concurrent clients.
#include <algorithm>
#include <atomic>

#include <google/protobuf/util/message_differencer.h>
#include <google/protobuf/util/time_util.h>

#include "core/common/errors.h"
#include "core/pipeline.h"
#include "service_fixture.h"

namespace wq::test {
namespace {

// The in-process remesh of a shared mesh (what `wavequad remesh` runs), or
// why it failed. These tests run meshes the pipeline remeshes (fandisk at
// 2000 quads, the torus): a failure there is a failure of the test, not a
// reason to skip it.
struct InProcess {
  std::optional<RemeshOutput> out;
  std::string error;
  std::vector<std::string> stage_starts;  // in order, repeats included (repair rounds)
};

InProcess remesh_in_process(const std::string& mesh, const v1::RemeshRequest& req) {
  InProcess r;
  StageContext ctx(
      [&](const Progress& p) {
        if (r.stage_starts.empty() || r.stage_starts.back() != p.stage) r.stage_starts.push_back(p.stage);
      },
      nullptr, nullptr);
  try {
    r.out = remesh(decode_draco(req.mesh_draco()), req.constraints(), req.options(), ctx);
  } catch (const std::exception& e) {
    r.error = "the in-process remesh of " + mesh + " failed: " + e.what();
  }
  return r;
}

// The differences between two reports of the same request, empty when they
// agree. Compared field by field (map fields as maps: their serialized order
// is not defined). Ignored: StageReport.seconds only, the one wall-clock
// figure in a Report; job ids and timestamps live in Job, not in the Report,
// and everything else (counts, energies, distances, histograms, effective
// options, version) is computed deterministically from the request, so it
// must be identical, doubles included.
std::string report_differences(const v1::Report& a, const v1::Report& b) {
  google::protobuf::util::MessageDifferencer d;
  d.IgnoreField(v1::StageReport::descriptor()->FindFieldByName("seconds"));
  std::string diff;
  d.ReportDifferencesToString(&diff);
  return d.Compare(a, b) ? std::string() : diff;
}

// Stored events (everything but SNAPSHOT and HEARTBEAT) come with
// consecutive sequence numbers; returns the stages in the order they started.
// A watcher that attached mid-run (no replay) learns the stage already
// running from its SNAPSHOT: progress events before the next STAGE_STARTED
// belong to it.
std::vector<std::string> stage_starts(const std::vector<v1::JobEvent>& events, uint64_t first_sequence,
                                      bool attached_mid_run = false) {
  uint64_t next = first_sequence;
  std::vector<std::string> stages;
  if (attached_mid_run && !events.empty() && events.front().kind() == v1::JobEvent::KIND_SNAPSHOT &&
      !events.front().job().stage().empty())
    stages.push_back(events.front().job().stage());
  for (const auto& e : events) {
    if (e.kind() == v1::JobEvent::KIND_SNAPSHOT || e.kind() == v1::JobEvent::KIND_HEARTBEAT) continue;
    EXPECT_EQ(e.sequence(), next) << "event kind " << v1::JobEvent::Kind_Name(e.kind());
    next = e.sequence() + 1;
    if (e.kind() == v1::JobEvent::KIND_STAGE_STARTED) {
      stages.push_back(e.job().stage());
      EXPECT_EQ(e.job().stage(), kStages.at(size_t(e.job().stage_index())));
    }
    if (e.kind() == v1::JobEvent::KIND_PROGRESS) {
      EXPECT_FALSE(stages.empty());
      if (!stages.empty()) {
        EXPECT_EQ(e.job().stage(), stages.back());
      }
      EXPECT_GE(e.job().stage_fraction(), 0.0);
      EXPECT_LE(e.job().stage_fraction(), 1.0);
    }
  }
  return stages;
}

// Stages start in pipeline order; the only step back is a chart repair
// round going from msc back to fields. Every pipeline stage appears.
void expect_pipeline_order(const std::vector<std::string>& stages) {
  auto index = [](const std::string& s) {
    return int(std::find(kStages.begin(), kStages.end(), s) - kStages.begin());
  };
  for (size_t i = 1; i < stages.size(); ++i) {
    bool forward = index(stages[i]) == index(stages[i - 1]) + 1;
    bool repair = stages[i] == "fields" && stages[i - 1] == "msc";
    EXPECT_TRUE(forward || repair) << stages[i - 1] << " -> " << stages[i];
  }
  for (const char* s : kStages)
    EXPECT_NE(std::find(stages.begin(), stages.end(), s), stages.end()) << "no progress for stage " << s;
}

// fandisk at 2000 quads, about 50 s. The in-process run goes beside the
// server's job on purpose: a result must not depend on what else the process
// runs (the solver's ordering once made this job 2057 quads on the server
// and 2027 in-process). The watches get 10 minutes.
TEST(PipelineJobs, FandiskResultEqualsInProcessRemeshAndWatchersAgree) {
  auto o = loopback_options();
  o.workers = 2;
  TestServer s(o);
  v1::CreateJobRequest cr = create_request(draco_of("fandisk.off"));
  cr.mutable_request()->mutable_constraints()->mutable_targets()->set_quads(2000);
  v1::Job job;
  auto ctx = context();
  ASSERT_TRUE(s.stub->CreateJob(ctx.get(), cr, &job).ok());

  std::vector<v1::JobEvent> first, second;
  grpc::Status st1, st2;
  std::thread a([&] { first = watch_all(*s.stub, job.name(), true, &st1, 600, 0); });
  // The second watcher attaches once the job is past its first stage.
  std::thread b([&] {
    for (int i = 0; i < 3000; ++i) {
      v1::GetJobRequest g;
      g.set_name(job.name());
      v1::Job now;
      auto c = context();
      if (s.stub->GetJob(c.get(), g, &now).ok() && (now.stage_index() >= 1 || server::is_terminal(now.state())))
        break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    second = watch_all(*s.stub, job.name(), false, &st2, 600);
  });
  InProcess local = remesh_in_process("fandisk.off", cr.request());
  a.join();
  b.join();
  ASSERT_TRUE(local.out) << local.error;

  ASSERT_TRUE(st1.ok()) << st1.error_message();
  ASSERT_TRUE(st2.ok()) << st2.error_message();
  ASSERT_FALSE(first.empty());
  ASSERT_FALSE(second.empty());
  EXPECT_EQ(first.front().kind(), v1::JobEvent::KIND_SNAPSHOT);
  EXPECT_EQ(second.front().kind(), v1::JobEvent::KIND_SNAPSHOT);
  const auto& end1 = first.back();
  const auto& end2 = second.back();
  ASSERT_EQ(end1.kind(), v1::JobEvent::KIND_FINISHED);
  ASSERT_EQ(end2.kind(), v1::JobEvent::KIND_FINISHED);
  ASSERT_EQ(end1.job().state(), v1::JOB_STATE_SUCCEEDED) << end1.job().error().message();
  EXPECT_EQ(end1.sequence(), end2.sequence());
  EXPECT_EQ(end2.job().state(), v1::JOB_STATE_SUCCEEDED);
  // Every stage in pipeline order, exactly as the in-process run went; the
  // late watcher sees the same tail.
  auto stages1 = stage_starts(first, 1);
  EXPECT_EQ(stages1, local.stage_starts);
  expect_pipeline_order(stages1);
  auto stages2 = stage_starts(second, second.front().sequence() + 1, true);
  ASSERT_LE(stages2.size(), stages1.size());
  EXPECT_EQ(stages2, std::vector<std::string>(stages1.end() - stages2.size(), stages1.end()));

  // The watch's result and GetResult's agree, and equal the in-process run.
  v1::RemeshResult result;
  v1::GetResultRequest gr;
  gr.set_name(job.name());
  ctx = context();
  ASSERT_TRUE(s.stub->GetResult(ctx.get(), gr, &result).ok());
  EXPECT_EQ(end1.result().mesh_draco(), result.mesh_draco());
  PolygonSoup remote = decode_draco(result.mesh_draco());
  PolygonSoup mine = to_soup(local.out->mesh);
  EXPECT_EQ(remote.points.size(), mine.points.size());
  EXPECT_EQ(remote.polygons, mine.polygons);
  EXPECT_TRUE(remote.points == mine.points);
  for (const auto& p : remote.polygons) EXPECT_EQ(p.size(), 4u);
  EXPECT_EQ(report_differences(result.report(), local.out->report), "");
}

TEST(PipelineJobs, CancelMidWaveEndsWithinASecondAndTheWorkerTakesTheNextJob) {
  auto o = loopback_options();
  o.workers = 1;
  TestServer s(o);
  v1::Job job, next;
  // The torus at kCancelQuads quads spends several seconds in its wave solve
  // (far more than a watch event and a cancel take, even on a loaded
  // machine); the default target's wave is under 2 s. The next job is the
  // default torus, a few seconds.
  constexpr uint32_t kCancelQuads = 2000;
  v1::CreateJobRequest slow = create_request(draco_of("torus.obj"));
  slow.mutable_request()->mutable_constraints()->mutable_targets()->set_quads(kCancelQuads);
  auto ctx = context();
  ASSERT_TRUE(s.stub->CreateJob(ctx.get(), slow, &job).ok());
  ctx = context();
  ASSERT_TRUE(s.stub->CreateJob(ctx.get(), create_request(draco_of("torus.obj")), &next).ok());

  auto wctx = context(300);
  v1::WatchJobRequest wr;
  wr.set_name(job.name());
  auto reader = s.stub->WatchJob(wctx.get(), wr);
  v1::JobEvent ev;
  bool in_wave = false;
  while (reader->Read(&ev)) {
    if (server::is_terminal(ev.job().state())) break;
    if (ev.job().stage() == "wave") {
      in_wave = true;
      break;
    }
  }
  ASSERT_TRUE(in_wave) << "the job ended before its wave stage: " << v1::JobState_Name(ev.job().state()) << " "
                       << ev.job().error().message();
  auto t0 = std::chrono::steady_clock::now();
  v1::CancelJobRequest c;
  c.set_name(job.name());
  v1::Job after;
  ctx = context();
  ASSERT_TRUE(s.stub->CancelJob(ctx.get(), c, &after).ok());
  while (reader->Read(&ev) && ev.kind() != v1::JobEvent::KIND_FINISHED) {
  }
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(ev.kind(), v1::JobEvent::KIND_FINISHED);
  EXPECT_EQ(ev.job().state(), v1::JOB_STATE_CANCELLED) << ev.job().error().message();
  EXPECT_EQ(ev.job().stage(), "wave") << "the cancel did not land in the wave stage";
  EXPECT_LT(seconds, 1.0) << "cancel took " << seconds << " s (stage " << ev.job().stage() << ")";
  std::cerr << "cancel mid-wave took " << seconds << " s\n";
  reader->Finish();

  v1::Job n = wait_terminal(*s.stub, next.name());
  EXPECT_TRUE(n.has_start_time()) << "the worker did not take the next job";
  EXPECT_EQ(n.state(), v1::JOB_STATE_SUCCEEDED) << n.error().message();
}

TEST(PipelineJobs, PastItsDeadlineAJobFailsWithDeadlineExceeded) {
  auto o = loopback_options();
  o.workers = 1;
  o.job_timeout_s = 1;
  TestServer s(o);
  v1::Job job;
  auto ctx = context();
  // fandisk takes well over a second (its fields stage alone).
  ASSERT_TRUE(s.stub->CreateJob(ctx.get(), create_request(draco_of("fandisk.off")), &job).ok());
  v1::Job end = wait_terminal(*s.stub, job.name(), 120);
  ASSERT_TRUE(server::is_terminal(end.state()));
  EXPECT_EQ(end.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(end.error().code(), int(grpc::StatusCode::DEADLINE_EXCEEDED)) << end.error().message();
  auto ran = google::protobuf::util::TimeUtil::DurationToMilliseconds(end.end_time() - end.start_time());
  std::cerr << "deadline 1 s, the job ended after " << ran << " ms (stage " << end.stage() << ")\n";
  EXPECT_LT(ran, 5000) << "the deadline was noticed late";
}

TEST(PipelineJobs, SixteenConcurrentRemeshCallsOnTwoWorkersAllSucceed) {
  auto o = loopback_options();
  o.workers = 2;
  o.queue_depth = 16;
  TestServer s(o);
  v1::RemeshRequest req;
  req.set_mesh_draco(draco_of("torus.obj"));
  InProcess local = remesh_in_process("torus.obj", req);
  ASSERT_TRUE(local.out) << local.error;
  const std::string expected = encode_draco(to_soup(local.out->mesh));

  std::atomic<int> succeeded{0};
  std::vector<std::string> failures(16);
  std::vector<std::thread> clients;
  for (int i = 0; i < 16; ++i)
    clients.emplace_back([&, i] {
      auto ctx = context(600);
      auto reader = s.stub->Remesh(ctx.get(), req);
      v1::RemeshResponse resp;
      std::string mesh;
      bool first_names_job = false;
      int n = 0;
      while (reader->Read(&resp)) {
        if (n++ == 0) first_names_job = resp.has_event() && !resp.event().job().name().empty();
        if (resp.has_result()) mesh = resp.result().mesh_draco();
      }
      auto st = reader->Finish();
      if (!st.ok()) failures[i] = st.error_message();
      else if (!first_names_job) failures[i] = "first message does not name the job";
      else if (mesh != expected) failures[i] = "result differs from the in-process remesh";
      else ++succeeded;
    });
  for (auto& t : clients) t.join();
  for (int i = 0; i < 16; ++i) EXPECT_TRUE(failures[i].empty()) << "client " << i << ": " << failures[i];
  EXPECT_EQ(succeeded, 16);
}

}  // namespace
}  // namespace wq::test
