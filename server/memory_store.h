#pragma once
// The standalone backend: jobs, events and results in this process's memory,
// and a bounded in-process queue. Memory stays bounded: a job's request is
// dropped when it finishes, a finished job and its result are dropped after
// the TTL (or earlier, oldest first, beyond max_finished_jobs), and each job
// keeps at most max_events_per_job events.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <random>
#include <unordered_map>

#include "server/job_store.h"

namespace wq::server {

struct MemoryStoreOptions {
  std::chrono::seconds result_ttl{3600};
  size_t max_finished_jobs = 1000;
  size_t max_events_per_job = 2000;
  int stage_count = 7;
};

class MemoryJobStore : public JobStore {
 public:
  explicit MemoryJobStore(MemoryStoreOptions options = {});
  ~MemoryJobStore() override;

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

  // Drops finished jobs past their TTL. Also done on every create().
  void sweep();
  // Jobs held (any state), for tests and the benchmark.
  size_t size();

  struct Delivery;  // one subscriber's pending events (memory_store.cpp)

 private:
  struct Entry {
    uint64_t order = 0;  // creation counter, for newest-first listing
    Job job;
    std::optional<RemeshRequest> request;
    std::optional<RemeshResult> result;
    std::chrono::seconds timeout{0};
    std::chrono::steady_clock::time_point expire_at{};
    std::deque<JobEvent> events;
    std::vector<std::shared_ptr<Delivery>> watchers;
    std::vector<std::shared_ptr<Delivery>> cancel_watchers;
    bool cancel_requested = false;
  };
  using Lock = std::unique_lock<std::mutex>;

  std::string new_id();
  // Appends an event built from the entry's job; returns the deliveries to
  // drain after the lock is released.
  std::vector<std::shared_ptr<Delivery>> append(Entry& e, JobEvent::Kind kind);
  bool finish_locked(Entry& e, JobState state, const wavequad::v1::JobError& error,
                     const RemeshResult* result, std::vector<std::shared_ptr<Delivery>>* drain);
  void erase_locked(const std::string& id);
  void sweep_locked();

  MemoryStoreOptions options_;
  std::mutex mu_;
  std::unordered_map<std::string, Entry> jobs_;
  std::map<uint64_t, std::string> by_order_;
  std::unordered_map<std::string, std::string> by_request_id_;
  std::deque<std::pair<std::chrono::steady_clock::time_point, std::string>> finished_;  // by end time
  uint64_t next_order_ = 1;
  std::mt19937_64 rng_;
};

class MemoryJobQueue : public JobQueue {
 public:
  explicit MemoryJobQueue(size_t capacity);

  bool enqueue(const std::string& job_id) override;
  std::optional<Claim> dequeue(std::chrono::milliseconds wait) override;
  void keep_alive(const Claim&) override {}
  void ack(const Claim&) override {}
  size_t depth() override;
  std::vector<std::string> close() override;

 private:
  size_t capacity_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::string> ids_;
  bool closed_ = false;
};

}  // namespace wq::server
