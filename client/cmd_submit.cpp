// wavequad submit: remesh on a server (see `wavequad submit --help`).
#include <iostream>
#include <random>
#include <thread>

#include "client/remesh_flags.h"
#include "client/remote.h"
#include "core/mesh/draco_codec.h"
#include "core/mesh/io.h"

namespace wq::cli {
namespace {

namespace v1 = wavequad::v1;

std::string random_request_id() {
  std::random_device rd;
  std::mt19937_64 rng((uint64_t(rd()) << 32) ^ rd());
  static const char hex[] = "0123456789abcdef";
  std::string id = "wq-";
  for (int i = 0; i < 24; ++i) id += hex[rng() % 16];
  return id;
}

int run_submit(int argc, char** argv) {
  Args args("submit", "submit IN -o OUT [options]",
            "Sends IN to a wavequad server as a job, shows its progress per stage and writes the\n"
            "quad mesh to OUT (and the report to --report). With --detach it prints the job name\n"
            "and returns at once; `wavequad watch` and `wavequad get` pick the job up later.\n"
            "Exit codes: 0 done, 65 input refused, 69 server unavailable, 75 busy or cancelled.");
  args.positional("IN", "input triangle mesh (obj, ply, off, stl, drc)");
  args.option("o", "", "output quad mesh (obj, ply, off, drc); required unless --detach");
  args.option("report", "", "write the report as JSON to this file");
  args.flag("detach", "print the job name and exit once the server accepted the job");
  args.option("request-id", "", "idempotency key (default: a random one, so retries never start a second job)");
  args.option("job-timeout", "0", "time limit of the job in seconds; 0 = the server's limit");
  args.flag("quiet", "no progress output");
  add_remesh_flags(args);
  add_remote_flags(args);
  if (!args.parse(argc, argv)) return kOk;
  if (!args.has("detach") && args.get("o").empty()) throw UsageError("submit: -o OUT is required (or --detach)");
  long long timeout = args.integer("job-timeout");
  if (timeout < 0 || timeout > 7 * 24 * 3600) throw UsageError("submit: --job-timeout must be in [0, 604800]");

  RemeshRequestSpec spec = remesh_spec_from_flags(args);
  PolygonSoup soup = read_mesh(args.pos(0), spec.read);
  v1::CreateJobRequest req;
  req.mutable_request()->set_mesh_draco(encode_draco(soup));
  *req.mutable_request()->mutable_constraints() = spec.constraints;
  *req.mutable_request()->mutable_options() = spec.options;
  req.set_request_id(args.has("request-id") ? args.get("request-id") : random_request_id());
  req.set_timeout_seconds(uint32_t(timeout));

  return run_remote([&] {
    Remote remote = connect_remote(args);
    v1::Job job;
    // CreateJob is idempotent by request_id, so an UNAVAILABLE answer is
    // retried a few times before giving up.
    grpc::Status st;
    for (int attempt = 0; attempt < 3; ++attempt) {
      auto ctx = remote.context();
      st = remote.stub->CreateJob(ctx.get(), req, &job);
      if (st.error_code() != grpc::StatusCode::UNAVAILABLE) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(300 * (attempt + 1)));
    }
    if (!st.ok()) throw RemoteError("submit to " + remote.server, st);
    if (args.has("detach")) {
      std::cout << job.name() << "\n";
      return int(kOk);
    }
    v1::JobEvent end = follow_job(remote, job.name(), true, args.has("quiet"), /*from_start=*/true);
    if (end.job().state() != v1::JOB_STATE_SUCCEEDED) return exit_code_for_job(end.job());
    if (!end.has_result()) {  // expired between the end and the event
      v1::GetResultRequest g;
      g.set_name(job.name());
      auto ctx = remote.context();
      grpc::Status s = remote.stub->GetResult(ctx.get(), g, end.mutable_result());
      if (!s.ok()) throw RemoteError("get " + job.name(), s);
    }
    write_result(end.result(), args.get("o"), args.get("report"));
    return int(kOk);
  });
}

const bool registered = register_command({"submit", "remesh on a server: send a mesh, follow the job, write the result", run_submit});

}  // namespace
}  // namespace wq::cli
