#pragma once
// What the remote subcommands (submit, watch, get, cancel, jobs) share: the
// --server and TLS flags, the channel, gRPC status -> exit code, per-stage
// progress display, and writing a result.
#include <memory>
#include <stdexcept>
#include <string>

#include <grpcpp/grpcpp.h>

#include "client/cli.h"
#include "wavequad/v1/remesher.grpc.pb.h"

namespace wq::cli {

// A failed call; run_remote maps it to an exit code.
class RemoteError : public std::runtime_error {
 public:
  RemoteError(const std::string& what, grpc::Status status)
      : std::runtime_error(what + ": " + status.error_message()), status_(std::move(status)) {}
  const grpc::Status& status() const { return status_; }

 private:
  grpc::Status status_;
};

// --server (default $WAVEQUAD_SERVER, else localhost:50051), --tls,
// --tls-ca, --tls-cert, --tls-key, --tls-server-name, --call-timeout.
void add_remote_flags(Args& args);

struct Remote {
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<wavequad::v1::Remesher::Stub> stub;
  double call_timeout_s = 30;
  std::string server;
  // A context with the call timeout (streams: none).
  std::unique_ptr<grpc::ClientContext> context(bool stream = false) const;
};
Remote connect_remote(const Args& args);

// sysexits for a gRPC status: UNAVAILABLE 69, RESOURCE_EXHAUSTED and
// DEADLINE_EXCEEDED and CANCELLED 75 (try again), INVALID_ARGUMENT and
// FAILED_PRECONDITION 65 (refused input), NOT_FOUND 66, UNAUTHENTICATED and
// PERMISSION_DENIED 77, anything else 70.
int exit_code_for(grpc::StatusCode code);

// Runs fn; a RemoteError prints "wavequad: ..." and returns its exit code.
int run_remote(const std::function<int()>& fn);

// "jobs/ID" or "ID" -> "jobs/ID".
std::string job_name_arg(const std::string& arg);

// Shows job events: on a terminal one progress bar per stage, redrawn in
// place; otherwise one line per stage and one at the end.
class ProgressView {
 public:
  explicit ProgressView(bool quiet = false);
  void show(const wavequad::v1::JobEvent& ev);
  ~ProgressView();

 private:
  void close_line();
  bool tty_, quiet_;
  std::string stage_;
  bool open_line_ = false;
  int last_percent_ = -1;
  std::string announced_;
};

// Follows a job to its end (reattaching when the stream breaks with
// UNAVAILABLE), showing progress. Returns the FINISHED event. With
// from_start, every event the server keeps is shown, so a job that started
// before the watch attached still shows all its stages.
wavequad::v1::JobEvent follow_job(const Remote& remote, const std::string& name, bool include_result,
                                  bool quiet = false, bool from_start = false);

// Writes the result's mesh (format by extension) and, if report_path is not
// empty, the report as JSON.
void write_result(const wavequad::v1::RemeshResult& result, const std::string& out_path,
                  const std::string& report_path);

// Exit code for a finished job: 0 SUCCEEDED, else from its error code (after
// printing the error).
int exit_code_for_job(const wavequad::v1::Job& job);

}  // namespace wq::cli
