#include "server/server.h"

#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server.h>
#include <grpcpp/server_builder.h>

#include "core/pipeline.h"
#include "server/logging.h"
#include "server/memory_store.h"
#include "server/redis_job_store.h"
#include "server/service.h"
#include "server/worker_pool.h"

namespace wq::server {

namespace {

struct Flag {
  std::string name, value_name, help;
  std::function<std::string(const ServerOptions&)> show;
  std::function<void(ServerOptions&, const std::string&)> set;  // null: a flag without value
};

uint64_t to_u64(const std::string& flag, const std::string& v, uint64_t min) {
  char* end = nullptr;
  errno = 0;
  unsigned long long x = std::strtoull(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0 || v[0] == '-' || x < min)
    throw std::invalid_argument("--" + flag + " wants an integer >= " + std::to_string(min) + ", got '" + v + "'");
  return x;
}

const std::vector<Flag>& flags() {
  using O = ServerOptions;
  static const std::vector<Flag> f = {
      {"listen", "ADDR", "address to serve on (host:port; port 0 picks a free one)",
       [](const O& o) { return o.listen; }, [](O& o, const std::string& v) { o.listen = v; }},
      {"workers", "N", "worker threads that run the pipeline (jobs at the same time)",
       [](const O& o) { return std::to_string(o.workers); },
       [](O& o, const std::string& v) { o.workers = int(to_u64("workers", v, 0)); }},
      {"queue-depth", "N", "jobs that may wait for a worker; beyond, CreateJob answers RESOURCE_EXHAUSTED",
       [](const O& o) { return std::to_string(o.queue_depth); },
       [](O& o, const std::string& v) { o.queue_depth = to_u64("queue-depth", v, 1); }},
      {"max-request-mb", "N", "largest request message in MiB (larger: RESOURCE_EXHAUSTED)",
       [](const O& o) { return std::to_string(o.max_request_mb); },
       [](O& o, const std::string& v) { o.max_request_mb = to_u64("max-request-mb", v, 1); }},
      {"max-vertices", "N", "largest input mesh in vertices (larger: INVALID_ARGUMENT)",
       [](const O& o) { return std::to_string(o.max_vertices); },
       [](O& o, const std::string& v) { o.max_vertices = to_u64("max-vertices", v, 3); }},
      {"job-timeout", "SEC", "time limit of a running job (FAILED with DEADLINE_EXCEEDED past it)",
       [](const O& o) { return std::to_string(o.job_timeout_s); },
       [](O& o, const std::string& v) { o.job_timeout_s = to_u64("job-timeout", v, 1); }},
      {"result-ttl", "SEC", "how long a finished job and its result are kept",
       [](const O& o) { return std::to_string(o.result_ttl_s); },
       [](O& o, const std::string& v) { o.result_ttl_s = to_u64("result-ttl", v, 1); }},
      {"max-finished-jobs", "N", "finished jobs kept at most (oldest dropped first, even within the TTL)",
       [](const O& o) { return std::to_string(o.max_finished_jobs); },
       [](O& o, const std::string& v) { o.max_finished_jobs = to_u64("max-finished-jobs", v, 1); }},
      {"shutdown-grace", "SEC", "on SIGTERM/SIGINT, how long running jobs may still finish",
       [](const O& o) { return std::to_string(o.shutdown_grace_s); },
       [](O& o, const std::string& v) { o.shutdown_grace_s = to_u64("shutdown-grace", v, 0); }},
      {"heartbeat-ms", "MS", "watch streams send a heartbeat after this long without an event",
       [](const O& o) { return std::to_string(o.heartbeat_ms); },
       [](O& o, const std::string& v) { o.heartbeat_ms = to_u64("heartbeat-ms", v, 10); }},
      {"validators", "N", "threads that validate new requests (decode and repair check)",
       [](const O& o) { return std::to_string(o.validators); },
       [](O& o, const std::string& v) { o.validators = int(to_u64("validators", v, 1)); }},
      {"tls-cert", "FILE", "PEM certificate chain of the server (enables TLS, with --tls-key)",
       [](const O& o) { return o.tls_cert; }, [](O& o, const std::string& v) { o.tls_cert = v; }},
      {"tls-key", "FILE", "PEM private key of the server", [](const O& o) { return o.tls_key; },
       [](O& o, const std::string& v) { o.tls_key = v; }},
      {"tls-client-ca", "FILE", "PEM CA bundle; clients must present a certificate it signed (mutual TLS)",
       [](const O& o) { return o.tls_client_ca; }, [](O& o, const std::string& v) { o.tls_client_ca = v; }},
      {"log-format", "text|json", "log lines as text or as one JSON object per line",
       [](const O& o) { return o.log_format; },
       [](O& o, const std::string& v) {
         if (v != "text" && v != "json") throw std::invalid_argument("--log-format wants text or json, got '" + v + "'");
         o.log_format = v;
       }},
      {"log-level", "LEVEL", "trace, debug, info, warn, error", [](const O& o) { return o.log_level; },
       [](O& o, const std::string& v) { o.log_level = v; }},
      {"queue", "URL", "shared queue engine (e.g. redis://HOST:PORT/DB); empty = in-process queue",
       [](const O& o) { return o.queue; }, [](O& o, const std::string& v) { o.queue = v; }},
      {"queue-claim-timeout", "SEC",
       "shared queue: a job whose worker stopped renewing its claim this long is rerun by another worker",
       [](const O& o) { return std::to_string(o.queue_claim_timeout_s); },
       [](O& o, const std::string& v) { o.queue_claim_timeout_s = to_u64("queue-claim-timeout", v, 1); }},
      {"queue-max-deliveries", "N",
       "shared queue: a job handed out more often than this (it crashed or hung every worker) ends FAILED",
       [](const O& o) { return std::to_string(o.queue_max_deliveries); },
       [](O& o, const std::string& v) { o.queue_max_deliveries = uint32_t(to_u64("queue-max-deliveries", v, 1)); }},
      {"role", "all|api|worker", "what this process runs: API and workers, the API only, or workers only",
       [](const O& o) { return o.role; },
       [](O& o, const std::string& v) {
         if (v != "all" && v != "api" && v != "worker")
           throw std::invalid_argument("--role wants all, api or worker, got '" + v + "'");
         o.role = v;
       }},
  };
  return f;
}

std::string read_file(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(std::string("cannot read ") + what + " '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

std::string server_help() {
  std::ostringstream o;
  o << "usage: wavequad-server [options]\n\n"
       "Serves the wavequad.v1.Remesher gRPC service (with grpc.health.v1 and server\n"
       "reflection). SIGTERM/SIGINT: health NOT_SERVING, new jobs UNAVAILABLE, running\n"
       "jobs get --shutdown-grace seconds, then an ordered shutdown and exit 0.\n\noptions:\n";
  ServerOptions defaults;
  for (const Flag& f : flags()) {
    std::string d = f.show(defaults);
    o << "  --" << f.name << " " << f.value_name << "  (default: " << (d.empty() ? "none" : d) << ")\n      " << f.help
      << "\n";
  }
  o << "  --help\n      print this help and exit\n";
  return o.str();
}

bool parse_server_options(int argc, char** argv, ServerOptions* out) {
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::cout << server_help();
      return false;
    }
    if (a.rfind("--", 0) != 0) throw std::invalid_argument("unexpected argument '" + a + "' (see --help)");
    std::string name = a.substr(2), value;
    bool inline_value = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      inline_value = true;
    }
    const Flag* flag = nullptr;
    for (const Flag& f : flags())
      if (f.name == name) flag = &f;
    if (!flag) throw std::invalid_argument("unknown option --" + name + " (see --help)");
    if (!inline_value) {
      if (i + 1 >= argc) throw std::invalid_argument("option --" + name + " needs a value");
      value = argv[++i];
    }
    flag->set(*out, value);
  }
  if (out->tls_cert.empty() != out->tls_key.empty())
    throw std::invalid_argument("--tls-cert and --tls-key go together");
  if (!out->tls_client_ca.empty() && out->tls_cert.empty())
    throw std::invalid_argument("--tls-client-ca needs --tls-cert and --tls-key");
  if (out->role != "all" && out->queue.empty())
    throw std::invalid_argument("--role " + out->role + " needs a shared --queue (the in-process queue serves one process)");
  return true;
}

RemesherServer::RemesherServer(ServerOptions options) : options_(std::move(options)) {
  if (!options_.queue.empty()) {
    auto redis = make_redis_backend(options_);
    store_ = redis;
    queue_ = redis;
    return;
  }
  MemoryStoreOptions mo;
  mo.result_ttl = std::chrono::seconds(options_.result_ttl_s);
  mo.max_finished_jobs = options_.max_finished_jobs;
  mo.stage_count = int(kStages.size());
  store_ = std::make_shared<MemoryJobStore>(mo);
  queue_ = std::make_shared<MemoryJobQueue>(options_.queue_depth);
}

RemesherServer::RemesherServer(ServerOptions options, std::shared_ptr<JobStore> store,
                               std::shared_ptr<JobQueue> queue)
    : options_(std::move(options)), store_(std::move(store)), queue_(std::move(queue)) {}

RemesherServer::~RemesherServer() { shutdown(); }

void RemesherServer::start() {
  if (started_) return;
  auto log = server_logger();
  const bool api = options_.role != "worker", work = options_.role != "api";

  std::shared_ptr<grpc::ServerCredentials> creds;
  if (!options_.tls_cert.empty()) {
    grpc::SslServerCredentialsOptions ssl(options_.tls_client_ca.empty()
                                              ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                                              : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
    ssl.pem_key_cert_pairs.push_back(
        {read_file(options_.tls_key, "--tls-key"), read_file(options_.tls_cert, "--tls-cert")});
    if (!options_.tls_client_ca.empty()) ssl.pem_root_certs = read_file(options_.tls_client_ca, "--tls-client-ca");
    creds = grpc::SslServerCredentials(ssl);
  } else {
    creds = grpc::InsecureServerCredentials();
  }

  ServiceOptions so;
  so.limits.max_vertices = options_.max_vertices;
  so.job_timeout = std::chrono::seconds(options_.job_timeout_s);
  so.queue_depth = options_.queue_depth;
  so.heartbeat_interval = std::chrono::milliseconds(options_.heartbeat_ms);
  so.validators = options_.validators;
  if (auto* mem = dynamic_cast<MemoryJobStore*>(store_.get())) so.housekeeping = [mem] { mem->sweep(); };
  service_ = std::make_unique<RemesherService>(store_, queue_, so);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options_.listen, creds, &port_);
  builder.SetMaxReceiveMessageSize(int(std::min<uint64_t>(options_.max_request_mb << 20, INT32_MAX)));
  builder.SetMaxSendMessageSize(INT32_MAX);
  if (api) builder.RegisterService(service_.get());
  server_ = builder.BuildAndStart();
  if (!server_ || port_ == 0) throw std::runtime_error("cannot listen on " + options_.listen);
  auto* health = server_->GetHealthCheckService();
  health->SetServingStatus(true);
  if (api) health->SetServingStatus("wavequad.v1.Remesher", true);

  if (work) {
    WorkerOptions wo;
    wo.workers = options_.workers;
    wo.job_timeout = std::chrono::seconds(options_.job_timeout_s);
    wo.limits = so.limits;
    if (auto* redis = dynamic_cast<RedisJobStore*>(queue_.get())) wo.keep_alive_interval = redis->keep_alive_interval();
    workers_ = std::make_unique<WorkerPool>(store_, queue_, wo);
    workers_->start();
  }
  started_ = true;
  log->info("serving on port {} ({}; {} workers, queue depth {}, role {})", port_,
            options_.tls_cert.empty() ? "plaintext" : (options_.tls_client_ca.empty() ? "TLS" : "mutual TLS"),
            work ? options_.workers : 0, options_.queue_depth, options_.role);
}

void RemesherServer::shutdown() {
  if (!started_ || stopped_) return;
  stopped_ = true;
  auto log = server_logger();
  log->info("shutting down: health NOT_SERVING, refusing new jobs");
  server_->GetHealthCheckService()->SetServingStatus(false);
  service_->start_draining();
  for (const std::string& id : queue_->close()) {
    wavequad::v1::JobError e;
    e.set_code(int(grpc::StatusCode::UNAVAILABLE));
    e.set_message("the server shut down before the job started; submit it again");
    if (store_->finish(id, wavequad::v1::JOB_STATE_FAILED, e, nullptr))
      job_logger(id)->info("dropped from the queue by the shutdown");
  }
  if (workers_) {
    log->info("waiting up to {} s for {} running job(s)", options_.shutdown_grace_s, workers_->running());
    workers_->stop(std::chrono::seconds(options_.shutdown_grace_s));
  }
  // Watchers of finished jobs get their last events; calls still open after
  // the deadline are cancelled.
  server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(5));
  service_->stop();
  log->info("shut down");
}

}  // namespace wq::server
