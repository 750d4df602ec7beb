// The in-process job store and queue: the state machine, events in order
// without gaps, TTL expiry and bounded memory, cancel watchers, the bounded
// queue.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "server/memory_store.h"

namespace wq::server {
namespace {

namespace v1 = wavequad::v1;

RemeshRequest some_request() {
  RemeshRequest r;
  r.set_mesh_draco(std::string(1000, 'm'));
  return r;
}

TEST(MemoryStore, StateMachineAndResultWrittenOnce) {
  MemoryJobStore store;
  auto out = store.create(some_request(), "", std::chrono::seconds(5));
  ASSERT_TRUE(out.created);
  const std::string id = job_id_from_name(out.job.name()).value();
  EXPECT_EQ(out.job.state(), v1::JOB_STATE_QUEUED);
  EXPECT_EQ(store.timeout(id), std::chrono::seconds(5));
  ASSERT_TRUE(store.request(id));
  EXPECT_TRUE(store.start(id, "w"));
  EXPECT_FALSE(store.start(id, "w")) << "a running job cannot start again";
  store.progress(id, JobEvent::KIND_STAGE_STARTED, "prepare", 0, 0.0, "start");
  RemeshResult r;
  r.set_mesh_draco("quads");
  EXPECT_TRUE(store.finish(id, v1::JOB_STATE_SUCCEEDED, v1::JobError(), &r));
  RemeshResult other;
  other.set_mesh_draco("other");
  EXPECT_FALSE(store.finish(id, v1::JOB_STATE_SUCCEEDED, v1::JobError(), &other));
  EXPECT_EQ(store.result(id)->mesh_draco(), "quads");
  EXPECT_FALSE(store.request(id)) << "the request is dropped once the job finished";
  auto job = store.get(id);
  EXPECT_EQ(job->state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(job->last_sequence(), 3u);  // STATE, STAGE_STARTED, FINISHED
  // Progress after the end changes nothing.
  store.progress(id, JobEvent::KIND_PROGRESS, "prepare", 0, 0.5, "late");
  EXPECT_EQ(store.get(id)->last_sequence(), 3u);
}

TEST(MemoryStore, WatchReplaysThenFollowsWithoutGapsFromConcurrentWriters) {
  MemoryStoreOptions o;
  o.max_events_per_job = 100000;
  MemoryJobStore store(o);
  const std::string id = job_id_from_name(store.create(some_request(), "", {}).job.name()).value();
  ASSERT_TRUE(store.start(id, "w"));
  for (int i = 0; i < 10; ++i) store.progress(id, JobEvent::KIND_PROGRESS, "wave", 2, i / 10.0, "");
  std::mutex mu;
  std::vector<uint64_t> seen;
  auto sub = store.watch(id, 4, [&](const JobEvent& ev) {
    std::lock_guard<std::mutex> g(mu);
    seen.push_back(ev.sequence());
  });
  ASSERT_TRUE(sub);
  std::vector<std::thread> writers;
  for (int t = 0; t < 4; ++t)
    writers.emplace_back([&] {
      for (int i = 0; i < 500; ++i) store.progress(id, JobEvent::KIND_PROGRESS, "wave", 2, 0.5, "");
    });
  for (auto& t : writers) t.join();
  store.finish(id, v1::JOB_STATE_FAILED, v1::JobError(), nullptr);
  sub.reset();
  ASSERT_EQ(seen.size(), 11u + 2000u + 1u - 4u);
  for (size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], 5 + i);
  EXPECT_EQ(store.watch("nosuchjob", 0, [](const JobEvent&) {}), nullptr);
}

TEST(MemoryStore, FinishedJobsExpireAfterTheTtlAndTheirNumberIsCapped) {
  MemoryStoreOptions o;
  o.result_ttl = std::chrono::seconds(1);
  o.max_finished_jobs = 10;
  o.max_events_per_job = 5;
  MemoryJobStore store(o);
  for (int i = 0; i < 50; ++i) {
    const std::string id = job_id_from_name(store.create(some_request(), "rid" + std::to_string(i), {}).job.name()).value();
    store.start(id, "w");
    for (int k = 0; k < 20; ++k) store.progress(id, JobEvent::KIND_PROGRESS, "wave", 2, 0.1, "");
    RemeshResult r;
    r.set_mesh_draco(std::string(10000, 'q'));
    store.finish(id, v1::JOB_STATE_SUCCEEDED, v1::JobError(), &r);
  }
  EXPECT_EQ(store.size(), 10u);
  // The request_id of a dropped job no longer maps to it.
  EXPECT_TRUE(store.create(some_request(), "rid0", {}).created);
  // A watcher replays at most max_events_per_job events.
  std::string next;
  auto jobs = store.list(100, "", v1::JOB_STATE_SUCCEEDED, &next);
  ASSERT_FALSE(jobs.empty());
  int replayed = 0;
  {
    auto sub = store.watch(job_id_from_name(jobs[0].name()).value(), 0, [&](const JobEvent&) { ++replayed; });
  }
  EXPECT_EQ(replayed, 5);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  store.sweep();
  EXPECT_EQ(store.size(), 1u) << "only the queued job is left";
}

TEST(MemoryStore, CancelQueuedAndRunningJobs) {
  MemoryJobStore store;
  const std::string a = job_id_from_name(store.create(some_request(), "", {}).job.name()).value();
  const std::string b = job_id_from_name(store.create(some_request(), "", {}).job.name()).value();
  Job job;
  EXPECT_EQ(store.cancel(a, &job), CancelOutcome::kCancelledQueued);
  EXPECT_EQ(job.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_FALSE(store.start(a, "w")) << "a cancelled job is skipped by the worker";
  EXPECT_EQ(store.cancel(a, &job), CancelOutcome::kAlreadyFinished);
  EXPECT_EQ(store.cancel("nosuchjob", &job), CancelOutcome::kNotFound);

  ASSERT_TRUE(store.start(b, "w"));
  std::atomic<int> fired{0};
  auto sub = store.watch_cancel(b, [&] { ++fired; });
  EXPECT_EQ(store.cancel(b, &job), CancelOutcome::kCancelRequested);
  EXPECT_EQ(store.cancel(b, &job), CancelOutcome::kCancelRequested);
  EXPECT_EQ(fired, 1);
  // A watcher registered after the request fires at once.
  std::atomic<int> late{0};
  auto sub2 = store.watch_cancel(b, [&] { ++late; });
  EXPECT_EQ(late, 1);
  EXPECT_EQ(store.get(b)->state(), v1::JOB_STATE_RUNNING) << "the worker ends it";
}

TEST(MemoryStore, ListPagesNewestFirst) {
  MemoryJobStore store;
  std::vector<std::string> names;
  for (int i = 0; i < 7; ++i) names.push_back(store.create(some_request(), "", {}).job.name());
  std::vector<std::string> seen;
  std::string token;
  do {
    std::string next;
    for (auto& j : store.list(3, token, v1::JOB_STATE_UNSPECIFIED, &next)) seen.push_back(j.name());
    token = next;
  } while (!token.empty());
  EXPECT_EQ(seen, std::vector<std::string>(names.rbegin(), names.rend()));
}

TEST(MemoryQueue, BoundedAndClosable) {
  MemoryJobQueue q(2);
  EXPECT_TRUE(q.enqueue("a"));
  EXPECT_TRUE(q.enqueue("b"));
  EXPECT_FALSE(q.enqueue("c"));
  EXPECT_EQ(q.depth(), 2u);
  auto c = q.dequeue(std::chrono::milliseconds(10));
  ASSERT_TRUE(c);
  EXPECT_EQ(c->job_id, "a");
  EXPECT_TRUE(q.enqueue("c"));
  EXPECT_EQ(q.dequeue(std::chrono::milliseconds(10))->job_id, "b");
  EXPECT_EQ(q.close(), std::vector<std::string>{"c"}) << "close returns what will not run";
  // A waiting dequeue wakes up on close.
  MemoryJobQueue q2(1);
  std::thread waiter([&] { EXPECT_FALSE(q2.dequeue(std::chrono::seconds(30))); });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(q2.close().empty());
  waiter.join();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
  EXPECT_FALSE(q.enqueue("d"));
}

}  // namespace
}  // namespace wq::server
