#include "client/remote.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

#include <google/protobuf/util/json_util.h>

#include "client/remesh_flags.h"
#include "core/common/errors.h"
#include "core/mesh/draco_codec.h"
#include "core/mesh/io.h"

namespace wq::cli {

namespace v1 = wavequad::v1;

namespace {

std::string read_text(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UsageError(std::string("cannot read ") + what + " '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

void add_remote_flags(Args& args) {
  const char* env = std::getenv("WAVEQUAD_SERVER");
  args.option("server", env && *env ? env : "localhost:50051",
              "server address host:port (default from $WAVEQUAD_SERVER)");
  args.flag("tls", "use TLS (implied by any --tls-* option); the system roots verify the server");
  args.option("tls-ca", "", "PEM CA bundle that verifies the server instead of the system roots");
  args.option("tls-cert", "", "PEM client certificate, for servers that require mutual TLS");
  args.option("tls-key", "", "PEM private key of --tls-cert");
  args.option("tls-server-name", "", "name to verify the server certificate against (default: the host)");
  args.option("call-timeout", "60", "seconds a single request may take (streams have no limit)");
}

Remote connect_remote(const Args& args) {
  Remote r;
  r.server = args.get("server");
  if (r.server.empty()) throw UsageError("--server is empty (and $WAVEQUAD_SERVER is not set)");
  r.call_timeout_s = args.number("call-timeout");
  if (!(r.call_timeout_s > 0)) throw UsageError("--call-timeout must be positive");
  const bool tls = args.has("tls") || args.has("tls-ca") || args.has("tls-cert") || args.has("tls-key") ||
                   args.has("tls-server-name");
  grpc::ChannelArguments ch;
  ch.SetMaxReceiveMessageSize(-1);
  ch.SetMaxSendMessageSize(-1);
  std::shared_ptr<grpc::ChannelCredentials> creds;
  if (tls) {
    if (args.has("tls-cert") != args.has("tls-key")) throw UsageError("--tls-cert and --tls-key go together");
    grpc::SslCredentialsOptions ssl;
    if (args.has("tls-ca")) ssl.pem_root_certs = read_text(args.get("tls-ca"), "--tls-ca");
    if (args.has("tls-cert")) {
      ssl.pem_cert_chain = read_text(args.get("tls-cert"), "--tls-cert");
      ssl.pem_private_key = read_text(args.get("tls-key"), "--tls-key");
    }
    if (args.has("tls-server-name")) ch.SetSslTargetNameOverride(args.get("tls-server-name"));
    creds = grpc::SslCredentials(ssl);
  } else {
    creds = grpc::InsecureChannelCredentials();
  }
  r.channel = grpc::CreateCustomChannel(r.server, creds, ch);
  r.stub = v1::Remesher::NewStub(r.channel);
  return r;
}

std::unique_ptr<grpc::ClientContext> Remote::context(bool stream) const {
  auto ctx = std::make_unique<grpc::ClientContext>();
  if (!stream)
    ctx->set_deadline(std::chrono::system_clock::now() +
                      std::chrono::milliseconds(static_cast<long long>(call_timeout_s * 1000)));
  return ctx;
}

int exit_code_for(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return kOk;
    case grpc::StatusCode::UNAVAILABLE: return kUnavailable;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
    case grpc::StatusCode::CANCELLED:
    case grpc::StatusCode::ABORTED: return kTempFail;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::OUT_OF_RANGE: return kDataErr;
    case grpc::StatusCode::NOT_FOUND: return kNoInput;
    case grpc::StatusCode::UNAUTHENTICATED:
    case grpc::StatusCode::PERMISSION_DENIED: return 77;  // EX_NOPERM
    default: return kSoftware;
  }
}

int run_remote(const std::function<int()>& fn) {
  try {
    return fn();
  } catch (const RemoteError& e) {
    std::cerr << "wavequad: " << e.what() << "\n";
    return exit_code_for(e.status().error_code());
  }
}

std::string job_name_arg(const std::string& arg) {
  if (arg.rfind("jobs/", 0) == 0) return arg;
  return "jobs/" + arg;
}

ProgressView::ProgressView(bool quiet) : tty_(isatty(2) == 1), quiet_(quiet) {}

ProgressView::~ProgressView() { close_line(); }

void ProgressView::close_line() {
  if (open_line_) std::cerr << "\n";
  open_line_ = false;
}

void ProgressView::show(const v1::JobEvent& ev) {
  if (quiet_) return;
  const v1::Job& job = ev.job();
  if (announced_ != job.name()) {
    announced_ = job.name();
    std::cerr << job.name() << ": " << v1::JobState_Name(job.state()).substr(10) << "\n";
  }
  if (ev.kind() == v1::JobEvent::KIND_FINISHED) {
    if (tty_ && open_line_ && job.state() == v1::JOB_STATE_SUCCEEDED) {
      // Complete the last bar.
      std::fprintf(stderr, "\r  %-8s [%s] 100%%\033[K", stage_.c_str(), std::string(30, '#').c_str());
    }
    close_line();
    std::cerr << job.name() << ": " << v1::JobState_Name(job.state()).substr(10);
    if (job.has_error() && !job.error().message().empty()) std::cerr << ": " << job.error().message();
    std::cerr << "\n";
    return;
  }
  if (job.stage().empty() || job.stage_index() < 0) return;
  const int percent = int(job.stage_fraction() * 100 + 0.5);
  if (job.stage() != stage_) {
    if (tty_ && open_line_)
      std::fprintf(stderr, "\r  %-8s [%s] 100%%\033[K", stage_.c_str(), std::string(30, '#').c_str());
    close_line();
    stage_ = job.stage();
    last_percent_ = -1;
    if (!tty_)
      std::cerr << "  stage " << job.stage_index() + 1 << "/" << job.stage_count() << " " << job.stage() << "\n";
  }
  if (tty_ && (percent != last_percent_ || ev.kind() == v1::JobEvent::KIND_HEARTBEAT)) {
    last_percent_ = percent;
    int filled = std::min(30, std::max(0, percent * 30 / 100));
    std::string bar = std::string(filled, '#') + std::string(30 - filled, '-');
    std::string msg = job.message().substr(0, 40);
    std::fprintf(stderr, "\r  %-8s [%s] %3d%%  %s\033[K", job.stage().c_str(), bar.c_str(), percent, msg.c_str());
    open_line_ = true;
  }
}

v1::JobEvent follow_job(const Remote& remote, const std::string& name, bool include_result, bool quiet,
                        bool from_start) {
  ProgressView view(quiet);
  int attempts = 0;
  std::optional<uint64_t> last_sequence;  // a reattach resumes after it
  if (from_start) last_sequence = 0;
  for (;;) {
    auto ctx = remote.context(true);
    v1::WatchJobRequest req;
    req.set_name(name);
    req.set_include_result(include_result);
    if (last_sequence) req.set_after_sequence(*last_sequence);
    auto reader = remote.stub->WatchJob(ctx.get(), req);
    v1::JobEvent ev;
    bool got_any = false;
    const bool replaying = last_sequence.has_value();
    while (reader->Read(&ev)) {
      got_any = true;
      // On a replay the snapshot is ahead of the replayed events: they are
      // shown instead, and the snapshot's sequence must not skip them.
      if (replaying && ev.kind() == v1::JobEvent::KIND_SNAPSHOT) continue;
      last_sequence = ev.sequence();
      view.show(ev);
      if (ev.kind() == v1::JobEvent::KIND_FINISHED) {
        reader->Finish();
        return ev;
      }
    }
    grpc::Status st = reader->Finish();
    if (st.ok()) throw RemoteError("watch " + name, grpc::Status(grpc::StatusCode::INTERNAL, "the stream ended early"));
    // A dropped connection: reattach a few times; the snapshot resumes.
    if (st.error_code() == grpc::StatusCode::UNAVAILABLE && attempts < 5) {
      attempts = got_any ? 1 : attempts + 1;
      std::this_thread::sleep_for(std::chrono::milliseconds(200 * attempts));
      continue;
    }
    throw RemoteError("watch " + name, st);
  }
}

void write_result(const v1::RemeshResult& result, const std::string& out_path, const std::string& report_path) {
  if (!out_path.empty()) {
    write_mesh(out_path, decode_draco(result.mesh_draco()));
    warn_about_quality(result.report(), out_path);
  }
  if (!report_path.empty()) {
    std::string json;
    google::protobuf::util::JsonPrintOptions opt;
    opt.add_whitespace = true;  // the same JSON as `wavequad remesh --report`
    opt.always_print_primitive_fields = true;
    auto st = google::protobuf::util::MessageToJsonString(result.report(), &json, opt);
    if (!st.ok()) throw std::runtime_error("cannot write the report as JSON: " + std::string(st.message()));
    std::ofstream f(report_path, std::ios::binary);
    if (!f) throw InvalidInput("cannot create report file '" + report_path + "'");
    f << json << "\n";
    if (!f) throw InvalidInput("cannot write report file '" + report_path + "'");
  }
}

int exit_code_for_job(const v1::Job& job) {
  if (job.state() == v1::JOB_STATE_SUCCEEDED) return kOk;
  if (job.state() == v1::JOB_STATE_CANCELLED) return kTempFail;
  return exit_code_for(static_cast<grpc::StatusCode>(job.error().code()));
}

}  // namespace wq::cli
