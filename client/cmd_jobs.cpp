// wavequad jobs: list a server's jobs.
#include <cstdio>
#include <iostream>

#include <google/protobuf/util/time_util.h>

#include "client/remote.h"

namespace wq::cli {
namespace {

namespace v1 = wavequad::v1;

int run_jobs(int argc, char** argv) {
  Args args("jobs", "jobs [--state STATE] [--limit N]",
            "Lists the jobs a server knows (queued, running, and finished ones until their\n"
            "results expire), newest first: name, state, stage and progress, creation time.");
  args.option("state", "", "only jobs in this state: queued, running, succeeded, failed, cancelled");
  args.option("limit", "100", "list at most this many jobs");
  add_remote_flags(args);
  if (!args.parse(argc, argv)) return kOk;
  v1::JobState filter = v1::JOB_STATE_UNSPECIFIED;
  if (args.has("state")) {
    std::string s = "JOB_STATE_" + args.get("state");
    for (auto& c : s) c = char(std::toupper(static_cast<unsigned char>(c)));
    if (!v1::JobState_Parse(s, &filter) || filter == v1::JOB_STATE_UNSPECIFIED)
      throw UsageError("jobs: --state wants queued, running, succeeded, failed or cancelled");
  }
  long long limit = args.integer("limit");
  if (limit < 1) throw UsageError("jobs: --limit must be positive");
  return run_remote([&] {
    Remote remote = connect_remote(args);
    v1::ListJobsRequest req;
    req.set_state(filter);
    req.set_page_size(int(std::min<long long>(limit, 1000)));
    long long shown = 0;
    std::printf("%-20s %-10s %-8s %5s  %s\n", "NAME", "STATE", "STAGE", "DONE", "CREATED");
    for (;;) {
      v1::ListJobsResponse resp;
      auto ctx = remote.context();
      grpc::Status st = remote.stub->ListJobs(ctx.get(), req, &resp);
      if (!st.ok()) throw RemoteError("jobs on " + remote.server, st);
      for (const auto& j : resp.jobs()) {
        if (shown++ == limit) return int(kOk);
        std::string stage = j.stage().empty() ? "-" : j.stage();
        std::printf("%-20s %-10s %-8s %4d%%  %s\n", j.name().c_str(), v1::JobState_Name(j.state()).substr(10).c_str(),
                    stage.c_str(), int(j.stage_fraction() * 100 + 0.5),
                    google::protobuf::util::TimeUtil::ToString(j.create_time()).c_str());
      }
      if (resp.next_page_token().empty()) break;
      req.set_page_token(resp.next_page_token());
    }
    return int(kOk);
  });
}

const bool registered = register_command({"jobs", "list a server's jobs", run_jobs});

}  // namespace
}  // namespace wq::cli
