#pragma once
// The threads that run the pipeline. Each worker takes a job id from the
// queue, runs wq::remesh on it with a cancellation token (fired by CancelJob,
// by the job's deadline, or by a shutdown past its grace period), reports
// per-stage progress to the store, stores the result and acks the entry.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/common/context.h"
#include "server/job_store.h"
#include "server/validate_request.h"

namespace wq::server {

struct WorkerOptions {
  int workers = 2;
  // Per-job limit when the request gives none (or a larger one).
  std::chrono::seconds job_timeout{600};
  // Progress inside a stage is stored at most this often (stage starts and
  // the end of a stage always are).
  std::chrono::milliseconds progress_interval{100};
  // How often a running job's queue claim is renewed.
  std::chrono::milliseconds keep_alive_interval{5000};
  RequestLimits limits;
  std::string name = "worker";  // worker names are name-0, name-1, ...
};

class WorkerPool {
 public:
  WorkerPool(std::shared_ptr<JobStore> store, std::shared_ptr<JobQueue> queue, WorkerOptions options);
  ~WorkerPool();

  void start();
  // Stops taking new jobs, lets running ones finish for up to `grace`, then
  // cancels them (they end FAILED with UNAVAILABLE) and joins the threads.
  void stop(std::chrono::milliseconds grace);
  // Jobs running now.
  size_t running();

 private:
  struct Running {
    Claim claim;
    std::shared_ptr<CancelToken> token;
  };
  void work(int index);
  void run_job(const Claim& claim, const std::string& worker);
  void keep_claims_alive();

  std::shared_ptr<JobStore> store_;
  std::shared_ptr<JobQueue> queue_;
  WorkerOptions options_;
  std::vector<std::thread> threads_;
  std::thread keeper_;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> shutdown_cancel_{false};
  std::mutex mu_;
  std::condition_variable changed_;
  std::map<std::string, Running> running_;
};

}  // namespace wq::server
