// wavequad watch: follow a job on a server.
#include <iostream>

#include "client/remote.h"

namespace wq::cli {
namespace {

namespace v1 = wavequad::v1;

int run_watch(int argc, char** argv) {
  Args args("watch", "watch JOB [-o OUT] [--report FILE]",
            "Shows a job's progress per stage until it ends (reattaching when the connection\n"
            "drops). With -o, writes the quad mesh when it succeeded. Stopping the watch does not\n"
            "cancel the job. Exit codes: 0 succeeded, 65 refused input, 69 unavailable, 75 cancelled.");
  args.positional("JOB", "job name (jobs/ID) or id");
  args.option("o", "", "write the quad mesh here when the job succeeds");
  args.option("report", "", "write the report as JSON here when the job succeeds");
  add_remote_flags(args);
  if (!args.parse(argc, argv)) return kOk;
  return run_remote([&] {
    Remote remote = connect_remote(args);
    const bool want = !args.get("o").empty() || !args.get("report").empty();
    v1::JobEvent end = follow_job(remote, job_name_arg(args.pos(0)), want);
    if (end.job().state() != v1::JOB_STATE_SUCCEEDED) return exit_code_for_job(end.job());
    if (want) write_result(end.result(), args.get("o"), args.get("report"));
    return int(kOk);
  });
}

const bool registered = register_command({"watch", "follow a server job's progress until it ends", run_watch});

}  // namespace
}  // namespace wq::cli
