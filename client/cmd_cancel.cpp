// wavequad cancel: cancel a job on a server.
#include <iostream>

#include "client/remote.h"

namespace wq::cli {
namespace {

namespace v1 = wavequad::v1;

int run_cancel(int argc, char** argv) {
  Args args("cancel", "cancel JOB",
            "Cancels a queued or running job (a running one stops within about a second).\n"
            "Exit codes: 65 the job already finished, 66 no such job.");
  args.positional("JOB", "job name (jobs/ID) or id");
  add_remote_flags(args);
  if (!args.parse(argc, argv)) return kOk;
  return run_remote([&] {
    Remote remote = connect_remote(args);
    v1::CancelJobRequest req;
    req.set_name(job_name_arg(args.pos(0)));
    v1::Job job;
    auto ctx = remote.context();
    grpc::Status st = remote.stub->CancelJob(ctx.get(), req, &job);
    if (!st.ok()) throw RemoteError("cancel " + req.name(), st);
    std::cout << job.name() << ": "
              << (job.state() == v1::JOB_STATE_CANCELLED ? "CANCELLED" : "cancel requested (it stops shortly)")
              << "\n";
    return int(kOk);
  });
}

const bool registered = register_command({"cancel", "cancel a queued or running server job", run_cancel});

}  // namespace
}  // namespace wq::cli
