// The Redis backend of JobStore/JobQueue against a real redis-server. Two
// RedisJobStore objects stand for two pods: everything one writes, the other
// must see.
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "queue/redis_fixture.h"
#include "server/redis_job_store.h"

using namespace wq::server;
using wq::testing::RedisServerFixture;
using namespace std::chrono_literals;
using wavequad::v1::JobError;

namespace {

RemeshRequest some_request(const std::string& tag) {
  RemeshRequest r;
  r.set_mesh_draco("mesh bytes of " + tag);
  return r;
}

RedisQueueOptions fast_options(const std::string& consumer) {
  RedisQueueOptions o;
  o.consumer = consumer;
  o.connections = 4;
  o.claim_idle_timeout = 300ms;
  o.reclaim_interval = 50ms;
  o.worker_retry_limit = 3000ms;
  o.client.connect_timeout = 200ms;
  o.client.command_timeout = 1000ms;
  o.backoff = BackoffOptions{20ms, 200ms, 2.0};
  return o;
}

// Collects watch events from the store's delivery thread.
struct EventLog {
  std::mutex mu;
  std::condition_variable cv;
  std::vector<JobEvent> events;
  std::function<void(const JobEvent&)> sink() {
    return [this](const JobEvent& e) {
      std::lock_guard<std::mutex> g(mu);
      events.push_back(e);
      cv.notify_all();
    };
  }
  bool wait_for_kind(JobEvent::Kind k, std::chrono::milliseconds t) {
    std::unique_lock<std::mutex> lock(mu);
    return cv.wait_for(lock, t, [&] {
      for (auto& e : events)
        if (e.kind() == k) return true;
      return false;
    });
  }
};

std::string id_of(const Job& j) { return *job_id_from_name(j.name()); }

}  // namespace

TEST(RedisJobStore, CreateGetListAndRequestIdAcrossPods) {
  RedisServerFixture redis;
  RedisJobStore a(redis.endpoint(), fast_options("a"));
  RedisJobStore b(redis.endpoint(), fast_options("b"));
  auto first = a.create(some_request("1"), "", 0s);
  ASSERT_TRUE(first.created);
  EXPECT_EQ(first.job.state(), wavequad::v1::JOB_STATE_QUEUED);
  EXPECT_EQ(first.job.stage_index(), -1);
  EXPECT_EQ(first.job.stage_count(), 7);
  std::string id = id_of(first.job);
  for (char ch : id) EXPECT_TRUE((ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'z'));
  auto seen = b.get(id);
  ASSERT_TRUE(seen);
  EXPECT_EQ(seen->name(), first.job.name());
  EXPECT_EQ(b.request(id)->mesh_draco(), "mesh bytes of 1");

  auto with_rid = a.create(some_request("2"), "client-42", 30s);
  auto again = b.create(some_request("2"), "client-42", 30s);  // retried on the other pod
  EXPECT_TRUE(with_rid.created);
  EXPECT_FALSE(again.created);
  EXPECT_EQ(again.job.name(), with_rid.job.name());
  EXPECT_EQ(b.timeout(id_of(with_rid.job)), 30s);

  for (int i = 0; i < 3; ++i) a.create(some_request("x"), "", 0s);
  std::string token;
  auto page1 = b.list(2, "", wavequad::v1::JOB_STATE_UNSPECIFIED, &token);
  ASSERT_EQ(page1.size(), 2u);
  EXPECT_FALSE(token.empty());
  auto page2 = b.list(10, token, wavequad::v1::JOB_STATE_UNSPECIFIED, &token);
  EXPECT_EQ(page2.size(), 3u);  // 5 jobs in all
  EXPECT_TRUE(token.empty());
  EXPECT_EQ(page2.back().name(), first.job.name());  // newest first: the first is last

  b.discard(id);
  EXPECT_FALSE(a.get(id));
  EXPECT_EQ(a.list(100, "", wavequad::v1::JOB_STATE_UNSPECIFIED, nullptr).size(), 4u);
}

TEST(RedisJobStore, QueueDepthBoundsWaitingEntries) {
  RedisServerFixture redis;
  auto opt = fast_options("api");
  opt.queue_depth = 2;
  RedisJobStore api(redis.endpoint(), opt);
  RedisJobStore worker(redis.endpoint(), fast_options("w"));
  std::vector<std::string> ids;
  for (int i = 0; i < 3; ++i) ids.push_back(id_of(api.create(some_request("d"), "", 0s).job));
  EXPECT_TRUE(api.enqueue(ids[0]));
  EXPECT_TRUE(api.enqueue(ids[1]));
  EXPECT_FALSE(api.enqueue(ids[2]));  // full
  EXPECT_EQ(api.depth(), 2u);
  auto claim = worker.dequeue(500ms);
  ASSERT_TRUE(claim);
  EXPECT_EQ(claim->job_id, ids[0]);  // FIFO
  EXPECT_EQ(api.depth(), 1u);        // a claimed entry no longer waits
  EXPECT_TRUE(api.enqueue(ids[2]));
}

TEST(RedisJobStore, WorkerLifecycleWithEventsWatchedFromAnotherPod) {
  RedisServerFixture redis;
  RedisJobStore api(redis.endpoint(), fast_options("api"));
  RedisJobStore worker(redis.endpoint(), fast_options("w"));
  auto job = api.create(some_request("life"), "", 0s).job;
  std::string id = id_of(job);
  ASSERT_TRUE(api.enqueue(id));

  EventLog log;
  auto sub = api.watch(id, 0, log.sink());
  ASSERT_TRUE(sub);
  EXPECT_FALSE(api.watch("nosuchjob", 0, log.sink()));

  auto claim = worker.dequeue(1000ms);
  ASSERT_TRUE(claim);
  EXPECT_EQ(claim->deliveries, 1u);
  ASSERT_TRUE(worker.start(id, "worker-0"));
  EXPECT_FALSE(worker.start(id, "worker-1"));  // not QUEUED any more
  worker.progress(id, JobEvent::KIND_STAGE_STARTED, "prepare", 0, 0.0, "");
  worker.progress(id, JobEvent::KIND_PROGRESS, "prepare", 0, 0.5, "half");
  worker.progress(id, JobEvent::KIND_STAGE_STARTED, "fields", 1, 0.0, "");
  RemeshResult result;
  result.set_mesh_draco("quads");
  ASSERT_TRUE(worker.finish(id, wavequad::v1::JOB_STATE_SUCCEEDED, JobError(), &result));
  RemeshResult other;
  other.set_mesh_draco("a second result");
  EXPECT_FALSE(worker.finish(id, wavequad::v1::JOB_STATE_SUCCEEDED, JobError(), &other));
  worker.ack(*claim);

  ASSERT_TRUE(log.wait_for_kind(JobEvent::KIND_FINISHED, 3000ms));
  std::vector<JobEvent> events;
  {
    std::lock_guard<std::mutex> g(log.mu);
    events = log.events;
  }
  ASSERT_EQ(events.size(), 5u);
  std::vector<JobEvent::Kind> kinds = {JobEvent::KIND_STATE, JobEvent::KIND_STAGE_STARTED,
                                       JobEvent::KIND_PROGRESS, JobEvent::KIND_STAGE_STARTED,
                                       JobEvent::KIND_FINISHED};
  for (size_t i = 0; i < events.size(); ++i) {
    EXPECT_EQ(events[i].kind(), kinds[i]);
    EXPECT_EQ(events[i].sequence(), i + 1);
    EXPECT_EQ(events[i].job().last_sequence(), i + 1);
  }
  EXPECT_EQ(events[2].job().stage_fraction(), 0.5);
  EXPECT_EQ(events[2].job().message(), "half");
  EXPECT_EQ(events[4].job().state(), wavequad::v1::JOB_STATE_SUCCEEDED);

  auto done = api.get(id);
  EXPECT_EQ(done->state(), wavequad::v1::JOB_STATE_SUCCEEDED);
  EXPECT_TRUE(done->has_end_time());
  EXPECT_TRUE(done->has_expire_time());
  EXPECT_EQ(api.result(id)->mesh_draco(), "quads");  // written once
  EXPECT_FALSE(api.request(id));                     // dropped when finished

  // A watcher reattaching after sequence 3 gets exactly 4 and 5.
  EventLog late;
  auto sub2 = worker.watch(id, 3, late.sink());
  ASSERT_TRUE(late.wait_for_kind(JobEvent::KIND_FINISHED, 3000ms));
  std::this_thread::sleep_for(200ms);
  std::lock_guard<std::mutex> g(late.mu);
  ASSERT_EQ(late.events.size(), 2u);
  EXPECT_EQ(late.events[0].sequence(), 4u);

  // Finished job keys carry the result TTL.
  RedisClient c(redis.endpoint());
  long long ttl = c.command({"TTL", api.job_key(id)}).value().integer();
  EXPECT_GT(ttl, 3500);
  EXPECT_LE(ttl, 3600);
  EXPECT_GT(c.command({"TTL", api.job_key(id) + ":events"}).value().integer(), 3500);
  EXPECT_GT(c.command({"TTL", api.job_key(id) + ":result"}).value().integer(), 3500);
  EXPECT_EQ(c.command({"XLEN", api.queue_key()}).value().integer(), 0);  // acked entries are deleted
}

TEST(RedisJobStore, CancelQueuedSkipsTheEntryAndCancelRunningReachesTheWorker) {
  RedisServerFixture redis;
  RedisJobStore api(redis.endpoint(), fast_options("api"));
  RedisJobStore worker(redis.endpoint(), fast_options("w"));
  std::string queued = id_of(api.create(some_request("q"), "", 0s).job);
  std::string running = id_of(api.create(some_request("r"), "", 0s).job);
  api.enqueue(queued);
  api.enqueue(running);

  Job j;
  EXPECT_EQ(api.cancel(queued, &j), CancelOutcome::kCancelledQueued);
  EXPECT_EQ(j.state(), wavequad::v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(api.cancel(queued, &j), CancelOutcome::kAlreadyFinished);
  EXPECT_EQ(api.cancel("nosuchjob", &j), CancelOutcome::kNotFound);

  auto claim = worker.dequeue(1000ms);
  ASSERT_TRUE(claim);
  EXPECT_EQ(claim->job_id, running);  // the cancelled one was skipped and acked
  ASSERT_TRUE(worker.start(running, "w0"));
  std::atomic<bool> fired{false};
  auto t_fired = std::chrono::steady_clock::now();
  auto sub = worker.watch_cancel(running, [&] {
    t_fired = std::chrono::steady_clock::now();
    fired = true;
  });
  std::this_thread::sleep_for(200ms);
  EXPECT_FALSE(fired);
  auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(api.cancel(running, &j), CancelOutcome::kCancelRequested);
  for (int i = 0; i < 100 && !fired; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_TRUE(fired);
  EXPECT_LT(t_fired - t0, 1000ms);
  JobError err;
  err.set_code(1);
  err.set_message("cancelled");
  EXPECT_TRUE(worker.finish(running, wavequad::v1::JOB_STATE_CANCELLED, err, nullptr));
  worker.ack(*claim);
  EXPECT_EQ(api.get(running)->state(), wavequad::v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(api.depth(), 0u);
}

TEST(RedisJobStore, AStalledWorkersJobIsReclaimedAndItsLateWritesAreRefused) {
  RedisServerFixture redis;
  RedisJobStore api(redis.endpoint(), fast_options("api"));
  RedisJobStore stalled(redis.endpoint(), fast_options("stalled"));
  RedisJobStore healthy(redis.endpoint(), fast_options("healthy"));
  std::string id = id_of(api.create(some_request("s"), "", 0s).job);
  api.enqueue(id);

  auto first = stalled.dequeue(1000ms);
  ASSERT_TRUE(first);
  ASSERT_TRUE(stalled.start(id, "w0"));
  stalled.progress(id, JobEvent::KIND_STAGE_STARTED, "prepare", 0, 0, "");
  // While the claim is renewed nobody takes it.
  for (int i = 0; i < 4; ++i) {
    stalled.keep_alive(*first);
    EXPECT_FALSE(healthy.dequeue(150ms));
  }
  // The stalled worker stops renewing; after the idle timeout the entry moves.
  std::optional<Claim> second;
  for (int i = 0; i < 20 && !second; ++i) second = healthy.dequeue(100ms);
  ASSERT_TRUE(second);
  EXPECT_EQ(second->job_id, id);
  EXPECT_EQ(second->deliveries, 2u);
  ASSERT_TRUE(healthy.start(id, "w0"));  // rerun of a RUNNING job on redelivery
  EXPECT_EQ(api.get(id)->stage_index(), -1);

  // The stalled worker wakes up: its keep-alive learns it lost the job, its
  // progress and its result are refused, and its ack leaves the entry alone.
  std::atomic<bool> told{false};
  auto sub = stalled.watch_cancel(id, [&] { told = true; });
  stalled.keep_alive(*first);
  for (int i = 0; i < 100 && !told; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_TRUE(told);
  stalled.progress(id, JobEvent::KIND_STAGE_STARTED, "wave", 2, 0, "");
  EXPECT_EQ(api.get(id)->stage_index(), -1);
  RemeshResult stale;
  stale.set_mesh_draco("stale");
  EXPECT_FALSE(stalled.finish(id, wavequad::v1::JOB_STATE_SUCCEEDED, JobError(), &stale));
  stalled.ack(*first);
  RedisClient c(redis.endpoint());
  EXPECT_EQ(c.command({"XLEN", api.queue_key()}).value().integer(), 1);

  RemeshResult fresh;
  fresh.set_mesh_draco("fresh");
  EXPECT_TRUE(healthy.finish(id, wavequad::v1::JOB_STATE_SUCCEEDED, JobError(), &fresh));
  healthy.ack(*second);
  EXPECT_EQ(api.result(id)->mesh_draco(), "fresh");
  EXPECT_EQ(c.command({"XLEN", api.queue_key()}).value().integer(), 0);
  // The events show one run restarting, never a state going backwards.
  EventLog log;
  auto w = api.watch(id, 0, log.sink());
  ASSERT_TRUE(log.wait_for_kind(JobEvent::KIND_FINISHED, 3000ms));
  std::lock_guard<std::mutex> g(log.mu);
  int finished = 0;
  for (auto& e : log.events) finished += e.kind() == JobEvent::KIND_FINISHED;
  EXPECT_EQ(finished, 1);
}

TEST(RedisJobStore, APoisonJobFailsAfterMaxDeliveries) {
  RedisServerFixture redis;
  RedisJobStore api(redis.endpoint(), fast_options("api"));
  std::string poison = id_of(api.create(some_request("poison"), "", 0s).job);
  api.enqueue(poison);
  uint32_t max = fast_options("x").max_deliveries;
  for (uint32_t run = 1; run <= max; ++run) {
    // Each worker takes the job and dies without a word.
    RedisJobStore w(redis.endpoint(), fast_options("doomed-" + std::to_string(run)));
    std::optional<Claim> c;
    for (int i = 0; i < 30 && !c; ++i) c = w.dequeue(100ms);
    ASSERT_TRUE(c) << "run " << run;
    EXPECT_EQ(c->deliveries, run);
    ASSERT_TRUE(w.start(poison, "w0"));
  }
  std::string next = id_of(api.create(some_request("next"), "", 0s).job);
  api.enqueue(next);
  // The survivor gets the next job, and on its way drops the poison entry
  // once its last worker's claim went idle.
  RedisJobStore survivor(redis.endpoint(), fast_options("survivor"));
  std::vector<std::string> claimed;
  for (int i = 0; i < 40; ++i) {
    if (auto c = survivor.dequeue(100ms)) {
      claimed.push_back(c->job_id);
      survivor.ack(*c);
    }
    if (api.get(poison)->state() == wavequad::v1::JOB_STATE_FAILED && !claimed.empty()) break;
  }
  EXPECT_EQ(claimed, std::vector<std::string>{next});
  RedisClient redis_client(redis.endpoint());
  EXPECT_EQ(redis_client.command({"XLEN", api.queue_key()}).value().integer(), 0);
  auto p = api.get(poison);
  EXPECT_EQ(p->state(), wavequad::v1::JOB_STATE_FAILED);
  EXPECT_EQ(p->error().code(), 13);
  EXPECT_NE(p->error().message().find("poison job"), std::string::npos) << p->error().message();
  EXPECT_NE(p->error().message().find("delivered " + std::to_string(max + 1) + " times"), std::string::npos);
}

TEST(RedisJobStore, RedisDownMeansUnavailableForApiAndNothingLostAfterRestart) {
  RedisServerFixture redis;
  RedisJobStore api(redis.endpoint(), fast_options("api"));
  std::vector<std::string> ids;
  for (int i = 0; i < 3; ++i) {
    ids.push_back(id_of(api.create(some_request(std::to_string(i)), "", 0s).job));
    ASSERT_TRUE(api.enqueue(ids.back()));
  }
  redis.stop();
  EXPECT_THROW(api.create(some_request("down"), "", 0s), StoreUnavailable);
  EXPECT_THROW(api.get(ids[0]), StoreUnavailable);
  EXPECT_THROW(api.enqueue(ids[0]), StoreUnavailable);
  RedisJobStore worker(redis.endpoint(), fast_options("w"));
  auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(worker.dequeue(300ms));  // waits it out, does not throw
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1500ms);
  EXPECT_FALSE(worker.reachable());
  // A worker write started during the outage goes through once Redis is back.
  std::thread back([&] {
    std::this_thread::sleep_for(500ms);
    redis.start();
  });
  std::vector<std::string> got;
  for (int i = 0; i < 50 && got.size() < ids.size(); ++i) {
    auto c = worker.dequeue(200ms);
    if (!c) continue;
    ASSERT_TRUE(worker.start(c->job_id, "w0"));
    ASSERT_TRUE(worker.finish(c->job_id, wavequad::v1::JOB_STATE_SUCCEEDED, JobError(), nullptr));
    worker.ack(*c);
    got.push_back(c->job_id);
  }
  back.join();
  EXPECT_EQ(got, ids);
}
