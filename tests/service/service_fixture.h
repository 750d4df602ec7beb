#pragma once
// Shared pieces of the service tests: a real server on a loopback port
// (in-process, or the wavequad-server binary), stubs, and request builders
// from the real meshes.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "core/mesh/draco_codec.h"
#include "core/mesh/io.h"
#include "server/server.h"
#include "wavequad/v1/remesher.grpc.pb.h"

namespace wq::test {

namespace v1 = wavequad::v1;

inline std::string shared_mesh(const std::string& name) { return std::string(WAVEQUAD_SHARED_MESHES) + "/" + name; }

inline std::string draco_of(const std::string& mesh_name) {
  return encode_draco(read_mesh(shared_mesh(mesh_name)));
}

inline v1::CreateJobRequest create_request(const std::string& draco) {
  v1::CreateJobRequest r;
  r.mutable_request()->set_mesh_draco(draco);
  return r;
}

inline server::ServerOptions loopback_options() {
  server::ServerOptions o;
  o.listen = "127.0.0.1:0";
  o.heartbeat_ms = 200;
  o.shutdown_grace_s = 5;
  return o;
}

struct TestServer {
  std::unique_ptr<server::RemesherServer> server;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::Remesher::Stub> stub;

  explicit TestServer(server::ServerOptions o = loopback_options()) {
    server = std::make_unique<server::RemesherServer>(o);
    server->start();
    channel = grpc::CreateChannel(address(), grpc::InsecureChannelCredentials());
    stub = v1::Remesher::NewStub(channel);
  }
  std::string address() const { return "127.0.0.1:" + std::to_string(server->port()); }
};

inline std::unique_ptr<grpc::ClientContext> context(int seconds = 60) {
  auto ctx = std::make_unique<grpc::ClientContext>();
  ctx->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(seconds));
  return ctx;
}

// Every event of a watch until the stream ends.
inline std::vector<v1::JobEvent> watch_all(v1::Remesher::Stub& stub, const std::string& name,
                                           bool include_result = false, grpc::Status* status = nullptr,
                                           int seconds = 300, std::optional<uint64_t> after_sequence = {}) {
  auto ctx = context(seconds);
  v1::WatchJobRequest req;
  req.set_name(name);
  req.set_include_result(include_result);
  if (after_sequence) req.set_after_sequence(*after_sequence);
  auto reader = stub.WatchJob(ctx.get(), req);
  std::vector<v1::JobEvent> events;
  v1::JobEvent ev;
  while (reader->Read(&ev)) events.push_back(ev);
  grpc::Status s = reader->Finish();
  if (status) *status = s;
  return events;
}

inline v1::Job wait_terminal(v1::Remesher::Stub& stub, const std::string& name, int seconds = 300) {
  auto until = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  v1::Job job;
  while (std::chrono::steady_clock::now() < until) {
    auto ctx = context();
    v1::GetJobRequest req;
    req.set_name(name);
    if (!stub.GetJob(ctx.get(), req, &job).ok()) break;
    if (server::is_terminal(job.state())) return job;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return job;
}

}  // namespace wq::test
