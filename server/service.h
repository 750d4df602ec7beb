#pragma once
// The Remesher gRPC service on the callback API. Handlers never run geometry:
// request validation goes to a small validation pool, the pipeline to the
// worker pool (worker_pool.h); handlers only talk to the JobStore/JobQueue.
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "server/job_store.h"
#include "server/thread_pool.h"
#include "server/validate_request.h"
#include "wavequad/v1/remesher.grpc.pb.h"

namespace wq::server {

struct ServiceOptions {
  RequestLimits limits;
  // The per-job time limit a request may ask for at most (and gets by default).
  std::chrono::seconds job_timeout{600};
  // The queue's capacity, for the message of a full queue and an early check.
  size_t queue_depth = 64;
  // Heartbeat interval of WatchJob/Remesh streams while nothing else happens.
  std::chrono::milliseconds heartbeat_interval{2000};
  // Threads and backlog of the validation pool.
  int validators = 2;
  size_t validation_backlog = 64;
  // Called periodically from the heartbeat thread (e.g. expiring results).
  std::function<void()> housekeeping;
};

// A stream the heartbeat thread pokes.
class Heartbeating {
 public:
  virtual ~Heartbeating() = default;
  virtual void tick(std::chrono::steady_clock::time_point now) = 0;
};

class RemesherService final : public wavequad::v1::Remesher::CallbackService {
 public:
  RemesherService(std::shared_ptr<JobStore> store, std::shared_ptr<JobQueue> queue, ServiceOptions options);
  ~RemesherService() override;

  // From now on CreateJob and Remesh answer UNAVAILABLE.
  void start_draining() { draining_ = true; }
  bool draining() const { return draining_; }
  // Stops the heartbeat thread and the validation pool. Call after the gRPC
  // server shut down (pending validations must be able to finish their calls).
  void stop();

  grpc::ServerUnaryReactor* CreateJob(grpc::CallbackServerContext* ctx, const wavequad::v1::CreateJobRequest* req,
                                      wavequad::v1::Job* resp) override;
  grpc::ServerUnaryReactor* GetJob(grpc::CallbackServerContext* ctx, const wavequad::v1::GetJobRequest* req,
                                   wavequad::v1::Job* resp) override;
  grpc::ServerUnaryReactor* ListJobs(grpc::CallbackServerContext* ctx, const wavequad::v1::ListJobsRequest* req,
                                     wavequad::v1::ListJobsResponse* resp) override;
  grpc::ServerUnaryReactor* CancelJob(grpc::CallbackServerContext* ctx, const wavequad::v1::CancelJobRequest* req,
                                      wavequad::v1::Job* resp) override;
  grpc::ServerWriteReactor<wavequad::v1::JobEvent>* WatchJob(grpc::CallbackServerContext* ctx,
                                                             const wavequad::v1::WatchJobRequest* req) override;
  grpc::ServerUnaryReactor* GetResult(grpc::CallbackServerContext* ctx, const wavequad::v1::GetResultRequest* req,
                                      wavequad::v1::RemeshResult* resp) override;
  grpc::ServerWriteReactor<wavequad::v1::RemeshResponse>* Remesh(grpc::CallbackServerContext* ctx,
                                                                 const wavequad::v1::RemeshRequest* req) override;

  // For the stream reactors (service.cpp).
  JobStore& store() { return *store_; }
  const ServiceOptions& options() const { return options_; }
  void add_stream(Heartbeating* s);
  void remove_stream(Heartbeating* s);
  // Validates and queues; the job on success. Runs on the validation pool.
  grpc::Status create_job(const wavequad::v1::RemeshRequest& request, const std::string& request_id,
                          uint32_t timeout_seconds, wavequad::v1::Job* job);
  // Runs task on the validation pool; false when it is full (the caller
  // answers RESOURCE_EXHAUSTED).
  bool validate_async(std::function<void()> task) { return validation_.submit(std::move(task)); }

 private:
  void heartbeat_loop();

  std::shared_ptr<JobStore> store_;
  std::shared_ptr<JobQueue> queue_;
  ServiceOptions options_;
  std::atomic<bool> draining_{false};
  ThreadPool validation_;
  std::mutex streams_mu_;
  std::set<Heartbeating*> streams_;
  std::atomic<bool> stop_{false};
  std::mutex stop_mu_;
  std::condition_variable stop_cv_;
  std::thread heartbeat_;
};

}  // namespace wq::server
