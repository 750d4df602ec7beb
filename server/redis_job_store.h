#pragma once
// The shared backend: jobs, their events and results in Redis, and the queue
// as a Redis stream read by one consumer group, so API pods and worker pods on
// many machines serve the same jobs.
//
// Keys (P = key_prefix, per job the id in braces):
//   P:job:{id}          hash: job (Job bytes), v (version), state, owner,
//                       attempt, cancel, timeout
//   P:job:{id}:request  the RemeshRequest until the job finishes
//   P:job:{id}:result   the RemeshResult of a SUCCEEDED job
//   P:job:{id}:events   stream of JobEvent bytes, entry id 0-<sequence>,
//                       capped at events_kept
//   P:request-id:<rid>  the job id a client request_id made
//   P:jobs              sorted set of job ids by creation time (ListJobs)
//   P:queue             the work stream, consumer group `group`
// Every job key has a TTL: pending_ttl while the job waits or runs,
// result_ttl once it finished.
//
// Delivery is at least once; in effect exactly once because
// - every write a worker makes about a job is fenced by its ownership of the
//   job's stream entry (checked atomically in the same script), so a worker
//   whose entry another worker reclaimed can no longer change the job;
// - a finished job never changes again, and a redelivered entry of a finished
//   job is acknowledged and skipped;
// - an entry delivered more than max_deliveries times ends its job FAILED.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "server/job_store.h"
#include "server/redis_client.h"

namespace wq::server {

struct RedisQueueOptions {
  std::string key_prefix = "wavequad";
  std::string group = "workers";
  // This process's consumer name in the group; empty = hostname-pid-random.
  std::string consumer;
  // Connections shared by the calling threads (gRPC threads, workers).
  size_t connections = 16;
  RedisClientOptions client;
  // Jobs waiting (not yet handed to a worker) beyond which enqueue() refuses.
  size_t queue_depth = 64;
  // How long a finished job and its result stay (the server's --result-ttl).
  std::chrono::seconds result_ttl{3600};
  // How long a job may wait and run before Redis drops it unfinished.
  std::chrono::seconds pending_ttl{7 * 24 * 3600};
  // A queue entry whose worker has not renewed its claim for this long is
  // handed to another worker (the first one crashed or hangs).
  std::chrono::milliseconds claim_idle_timeout{30000};
  // How often a worker looks for such entries.
  std::chrono::milliseconds reclaim_interval{1000};
  // A job delivered more than this many times ends FAILED (a poison job that
  // kills or hangs every worker that runs it).
  uint32_t max_deliveries = 3;
  // A claim is no longer renewed once held this long (0 = no limit), so a job
  // hung past its deadline goes to another worker and, if it hangs every
  // time, ends as a poison job. The server sets it to job timeout + grace.
  std::chrono::milliseconds max_claim_hold{0};
  // Events kept per job (older ones are trimmed; a late watcher starts at
  // the oldest kept).
  size_t events_kept = 2000;
  // How often running jobs' cancel flags are polled on a worker.
  std::chrono::milliseconds cancel_poll_interval{100};
  // How long one watch read waits on Redis before new watchers are added.
  std::chrono::milliseconds watch_block{100};
  // Writes a worker needs (start, request, finish, ack) retry with backoff for
  // this long while Redis is unreachable before giving up; API calls fail at
  // once with StoreUnavailable.
  std::chrono::milliseconds worker_retry_limit{120000};
  BackoffOptions backoff;
  int stage_count = 7;
};

class RedisJobStore : public JobStore, public JobQueue {
 public:
  // Connects lazily: constructing never fails because Redis is down.
  RedisJobStore(RedisEndpoint endpoint, RedisQueueOptions options = {});
  ~RedisJobStore() override;

  // JobStore
  CreateOutcome create(const RemeshRequest& request, const std::string& request_id,
                       std::chrono::seconds timeout) override;
  void discard(const std::string& id) override;
  std::optional<Job> get(const std::string& id) override;
  std::vector<Job> list(size_t limit, const std::string& page_token, JobState state_filter,
                        std::string* next_page_token) override;
  std::optional<RemeshRequest> request(const std::string& id) override;
  std::chrono::seconds timeout(const std::string& id) override;
  CancelOutcome cancel(const std::string& id, Job* job) override;
  std::unique_ptr<Subscription> watch_cancel(const std::string& id,
                                             std::function<void()> on_cancel) override;
  bool start(const std::string& id, const std::string& worker) override;
  void progress(const std::string& id, JobEvent::Kind kind, const std::string& stage,
                int stage_index, double fraction, const std::string& message) override;
  bool finish(const std::string& id, JobState state, const wavequad::v1::JobError& error,
              const RemeshResult* result) override;
  std::optional<RemeshResult> result(const std::string& id) override;
  std::unique_ptr<Subscription> watch(const std::string& id, uint64_t after_sequence,
                                      std::function<void(const JobEvent&)> on_event) override;

  // JobQueue
  bool enqueue(const std::string& job_id) override;
  std::optional<Claim> dequeue(std::chrono::milliseconds wait) override;
  void keep_alive(const Claim& claim) override;
  void ack(const Claim& claim) override;
  size_t depth() override;
  std::vector<std::string> close() override;

  // How often a worker should renew its claims: a third of the idle timeout,
  // so two renewals may be lost before another worker takes the job.
  std::chrono::milliseconds keep_alive_interval() const { return options_.claim_idle_timeout / 3; }
  // Pings Redis; false when unreachable (health checks).
  bool reachable();
  const std::string& consumer() const { return options_.consumer; }
  const RedisQueueOptions& options() const { return options_; }
  std::string queue_key() const { return options_.key_prefix + ":queue"; }
  std::string job_key(const std::string& id) const;

  struct Watcher;        // one watch() subscriber (redis_job_store.cpp)
  struct CancelWatcher;  // one watch_cancel() subscriber

 private:
  struct Held {  // a queue entry this process holds
    Claim claim;
    std::chrono::steady_clock::time_point since;
    bool lost = false;
  };
  struct Snapshot {  // a job as read for a compare-and-set
    Job job;
    std::string version;
    std::string owner;
    long long attempt = 0;
  };
  enum class Mode { kUpdate, kStart, kFinish };
  struct Change {
    Mode mode = Mode::kUpdate;
    JobEvent::Kind kind = JobEvent::KIND_UNSPECIFIED;  // UNSPECIFIED = no event
    std::string owner;
    long long attempt = 0;
    const RemeshResult* result = nullptr;
    std::string fence_entry;  // queue entry this process must own, or empty
  };

  std::string key(const std::string& id, const char* suffix) const;
  std::string new_id();
  std::optional<Snapshot> read(RedisClient& c, const std::string& id);
  // Writes `next` if the job is still at `snap.version` (and, with a fence,
  // the entry is still ours). 1 written, 0 version moved, -1 job gone,
  // -2 fence lost.
  int commit(RedisClient& c, const std::string& id, const Snapshot& snap, Job next,
             const Change& change);
  bool finish_job(RedisClient& c, const std::string& id, JobState state,
                  const wavequad::v1::JobError& error, const RemeshResult* result,
                  const std::string& fence_entry);
  std::optional<Held> held(const std::string& id);
  void ensure_group(RedisClient& c);
  std::optional<Claim> take(RedisClient& c, const std::string& entry_id, const std::string& job_id,
                            uint32_t deliveries);
  // Runs f with a pooled connection; maps RedisUnavailable to StoreUnavailable.
  template <class F>
  auto api(F&& f);
  // Runs f with a pooled connection, retrying with backoff while Redis is
  // unreachable (worker side).
  template <class F>
  auto retrying(const char* what, F&& f);

  void watch_loop();
  void cancel_loop();
  void start_cancel_thread();
  void start_watch_thread();

  RedisEndpoint endpoint_;
  RedisQueueOptions options_;
  RedisPool pool_;
  std::atomic<bool> closed_{false};
  std::atomic<bool> stopping_{false};
  std::atomic<bool> group_ready_{false};

  std::mutex rng_mu_;
  std::mt19937_64 rng_;

  std::mutex held_mu_;
  std::map<std::string, Held> held_;  // by job id
  std::chrono::steady_clock::time_point last_reclaim_{};
  std::string reclaim_cursor_ = "0-0";

  std::mutex watch_mu_;
  std::condition_variable watch_cv_;
  std::set<std::shared_ptr<Watcher>> watchers_;
  std::thread watch_thread_;

  std::mutex cancel_mu_;
  std::condition_variable cancel_cv_;
  std::set<std::shared_ptr<CancelWatcher>> cancel_watchers_;
  std::thread cancel_thread_;
};

struct ServerOptions;
// The backend wavequad-server runs with --queue redis://...: one object is both
// the server's JobStore and its JobQueue. Throws std::invalid_argument for a
// bad URL.
std::shared_ptr<RedisJobStore> make_redis_backend(const ServerOptions& options);

}  // namespace wq::server
