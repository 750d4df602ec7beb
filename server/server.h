#pragma once
// wavequad-server: its flags, and the server object that ties the gRPC
// service, the worker pool and the job store together, with the ordered
// shutdown (health NOT_SERVING, refuse new jobs, let running jobs finish
// within the grace period, then shut the gRPC server down).
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "server/job_store.h"

namespace grpc {
class Server;
}

namespace wq::server {

class RemesherService;
class WorkerPool;

struct ServerOptions {
  std::string listen = "0.0.0.0:50051";
  int workers = 2;
  size_t queue_depth = 64;
  uint64_t max_request_mb = 64;
  uint64_t max_vertices = 2'000'000;
  uint64_t job_timeout_s = 600;
  uint64_t result_ttl_s = 3600;
  size_t max_finished_jobs = 1000;
  uint64_t shutdown_grace_s = 30;
  uint64_t heartbeat_ms = 2000;
  int validators = 2;
  std::string tls_cert, tls_key, tls_client_ca;
  std::string log_format = "text";
  std::string log_level = "info";
  // Shared backends (queue engine URL; empty = in-process) and the pod role:
  // all = API and workers, api = API only, worker = workers (and health) only.
  std::string queue;
  std::string role = "all";
  // Shared queue only: a job whose worker stopped renewing its claim for this
  // long is rerun elsewhere; one delivered more often than this fails.
  uint64_t queue_claim_timeout_s = 30;
  uint32_t queue_max_deliveries = 3;
};

// Parses wavequad-server's flags into *out. Returns false after printing
// --help. Throws std::invalid_argument naming a bad flag or value.
bool parse_server_options(int argc, char** argv, ServerOptions* out);
std::string server_help();

class RemesherServer {
 public:
  // In-process backends (memory_store.h) unless options.queue names one.
  explicit RemesherServer(ServerOptions options);
  // Explicit backends (the shared-queue backends, tests).
  RemesherServer(ServerOptions options, std::shared_ptr<JobStore> store, std::shared_ptr<JobQueue> queue);
  ~RemesherServer();

  // Binds and starts serving; throws std::runtime_error when it cannot bind
  // or a TLS file cannot be read.
  void start();
  // The bound port (the chosen one when listening on port 0).
  int port() const { return port_; }
  // The ordered shutdown; idempotent.
  void shutdown();

  JobStore& store() { return *store_; }

 private:
  ServerOptions options_;
  std::shared_ptr<JobStore> store_;
  std::shared_ptr<JobQueue> queue_;
  std::unique_ptr<RemesherService> service_;
  std::unique_ptr<WorkerPool> workers_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  bool started_ = false, stopped_ = false;
};

}  // namespace wq::server
