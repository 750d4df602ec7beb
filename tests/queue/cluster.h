#pragma once
// A wavequad deployment on loopback for the queue tests and the benchmark:
// real wavequad-server processes (API and worker roles) sharing one real
// redis-server, and a gRPC client for them.
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <fstream>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "core/mesh/draco_codec.h"
#include "core/mesh/io.h"
#include "process.h"
#include "redis_fixture.h"
#include "server/redis_client.h"
#include "wavequad/v1/remesher.grpc.pb.h"

namespace wq::testing {

inline std::string server_binary() { return std::string(WAVEQUAD_BINARY_DIR) + "/server/wavequad-server"; }

// One wavequad-server process; its stdout+stderr go to a log file.
class ServerProcess {
 public:
  ServerProcess(const std::string& log_dir, const std::string& name, const std::vector<std::string>& args)
      : name_(name), log_path_(log_dir + "/" + name + ".log") {
    std::vector<std::string> all = {"--listen", "127.0.0.1:0"};
    all.insert(all.end(), args.begin(), args.end());
    proc_ = ChildProcess(server_binary(), all, log_path_);
    auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    static const std::regex listening("listening on port ([0-9]+)");
    while (std::chrono::steady_clock::now() < until) {
      std::smatch m;
      std::string log = proc_.log();
      if (std::regex_search(log, m, listening)) {
        port_ = std::stoi(m[1]);
        return;
      }
      if (!proc_.running()) throw std::runtime_error(name + " exited at startup:\n" + log);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    throw std::runtime_error(name + " did not start listening:\n" + proc_.log());
  }
  int port() const { return port_; }
  pid_t pid() const { return proc_.pid(); }
  const std::string& name() const { return name_; }
  std::string log() const { return proc_.log(); }
  bool running() { return proc_.running(); }
  void kill9() { proc_.kill_and_wait(); }
  void signal(int sig) { proc_.signal(sig); }
  int wait(std::chrono::milliseconds t) { return proc_.wait(t); }
  std::unique_ptr<wavequad::v1::Remesher::Stub> stub() const {
    return wavequad::v1::Remesher::NewStub(
        grpc::CreateChannel("127.0.0.1:" + std::to_string(port_), grpc::InsecureChannelCredentials()));
  }

 private:
  std::string name_, log_path_;
  ChildProcess proc_;
  int port_ = 0;
};

// The Draco bytes of a mesh file of the shared test set.
inline std::string shared_mesh_draco(const std::string& file) {
  return encode_draco(read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/" + file));
}

inline std::unique_ptr<grpc::ClientContext> context_with_deadline(std::chrono::seconds s) {
  auto ctx = std::make_unique<grpc::ClientContext>();
  ctx->set_deadline(std::chrono::system_clock::now() + s);
  return ctx;
}

inline grpc::Status create_job(wavequad::v1::Remesher::Stub& stub, const std::string& draco,
                               wavequad::v1::Job* job, const std::string& request_id = "") {
  wavequad::v1::CreateJobRequest req;
  req.mutable_request()->set_mesh_draco(draco);
  req.set_request_id(request_id);
  auto ctx = context_with_deadline(std::chrono::seconds(30));
  return stub.CreateJob(ctx.get(), req, job);
}

inline std::optional<wavequad::v1::Job> get_job(wavequad::v1::Remesher::Stub& stub, const std::string& name) {
  wavequad::v1::GetJobRequest req;
  req.set_name(name);
  wavequad::v1::Job job;
  auto ctx = context_with_deadline(std::chrono::seconds(10));
  if (!stub.GetJob(ctx.get(), req, &job).ok()) return std::nullopt;
  return job;
}

inline bool terminal(wavequad::v1::JobState s) {
  return s == wavequad::v1::JOB_STATE_SUCCEEDED || s == wavequad::v1::JOB_STATE_FAILED ||
         s == wavequad::v1::JOB_STATE_CANCELLED;
}

// Polls until the job is terminal (or the time is up: returns the last seen).
inline std::optional<wavequad::v1::Job> wait_job(wavequad::v1::Remesher::Stub& stub, const std::string& name,
                                                 std::chrono::seconds limit) {
  auto until = std::chrono::steady_clock::now() + limit;
  std::optional<wavequad::v1::Job> last;
  while (std::chrono::steady_clock::now() < until) {
    last = get_job(stub, name);
    if (last && terminal(last->state())) return last;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return last;
}

// The job's worker-side record in Redis (owner, attempts).
struct JobRecord {
  std::string state, owner;
  long long attempt = 0;
};
inline std::optional<JobRecord> job_record(server::RedisClient& c, const std::string& job_name,
                                           const std::string& prefix = "wavequad") {
  std::string id = job_name.substr(5);
  auto r = c.command({"HMGET", prefix + ":job:{" + id + "}", "state", "owner", "attempt"});
  auto v = r.value();
  if (v[0].is_nil()) return std::nullopt;
  JobRecord rec;
  rec.state = v[0].string();
  rec.owner = v[1].is_nil() ? "" : v[1].string();
  rec.attempt = v[2].is_nil() ? 0 : v[2].integer();
  return rec;
}

// Does a consumer name ("host-PID-xxxx/worker-0") belong to process pid?
inline bool owned_by(const std::string& owner, pid_t pid) {
  return owner.find("-" + std::to_string(pid) + "-") != std::string::npos;
}

}  // namespace wq::testing
