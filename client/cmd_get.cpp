// wavequad get: fetch a finished job's result from a server.
#include "client/remote.h"

namespace wq::cli {
namespace {

namespace v1 = wavequad::v1;

int run_get(int argc, char** argv) {
  Args args("get", "get JOB -o OUT [--report FILE]",
            "Writes the quad mesh (and the report) of a job that succeeded. Exit codes: 65 the job\n"
            "has no result (still running, failed or cancelled), 66 no such job or it expired.");
  args.positional("JOB", "job name (jobs/ID) or id");
  args.option("o", "", "output quad mesh (obj, ply, off, drc)");
  args.option("report", "", "write the report as JSON to this file");
  add_remote_flags(args);
  if (!args.parse(argc, argv)) return kOk;
  if (args.get("o").empty() && args.get("report").empty()) throw UsageError("get: give -o OUT and/or --report FILE");
  return run_remote([&] {
    Remote remote = connect_remote(args);
    v1::GetResultRequest req;
    req.set_name(job_name_arg(args.pos(0)));
    v1::RemeshResult result;
    auto ctx = remote.context();
    grpc::Status st = remote.stub->GetResult(ctx.get(), req, &result);
    if (!st.ok()) throw RemoteError("get " + req.name(), st);
    write_result(result, args.get("o"), args.get("report"));
    return int(kOk);
  });
}

const bool registered = register_command({"get", "write a finished server job's quad mesh and report", run_get});

}  // namespace
}  // namespace wq::cli
