#include "server/service.h"

#include <deque>
#include <optional>

#include <google/protobuf/util/time_util.h>

#include "server/logging.h"
#include "server/status.h"

namespace wq::server {

namespace v1 = wavequad::v1;
using google::protobuf::util::TimeUtil;
using grpc::Status;
using grpc::StatusCode;
using Clock = std::chrono::steady_clock;

namespace {

Status unavailable_draining() {
  return Status(StatusCode::UNAVAILABLE, "the server is shutting down and takes no new jobs; use another server");
}

// Runs fn, turning a store failure (or any other exception) into a status.
template <class Fn>
Status guarded(Fn&& fn) {
  try {
    return fn();
  } catch (...) {
    return status_from_exception(std::current_exception());
  }
}

std::optional<std::string> parse_name(const std::string& name, Status* error) {
  auto id = job_id_from_name(name);
  if (!id) *error = Status(StatusCode::INVALID_ARGUMENT, "name must be \"jobs/{id}\", got \"" + name + "\"");
  return id;
}

JobEvent event_of(JobEvent::Kind kind, const Job& job) {
  JobEvent ev;
  ev.set_kind(kind);
  *ev.mutable_job() = job;
  ev.set_sequence(job.last_sequence());
  *ev.mutable_time() = TimeUtil::GetCurrentTime();
  return ev;
}

// The write side of a server stream: messages are queued and written one at
// a time; end() finishes the call after what is queued. Writes and Finish
// are started outside the lock (gRPC may run reactions inline). OnDone
// unregisters from heartbeats and drops the store subscription before the
// reactor deletes itself.
template <class Msg>
class EventStream : public grpc::ServerWriteReactor<Msg>, public Heartbeating {
 public:
  explicit EventStream(RemesherService* svc) : svc_(svc) { svc_->add_stream(this); }

  void OnWriteDone(bool ok) override {
    {
      std::lock_guard<std::mutex> g(mu_);
      writing_ = false;
      if (!ok) {
        queue_.clear();
        if (!end_with_) end_with_ = Status(StatusCode::CANCELLED, "the client went away");
      }
    }
    pump();
  }

  void OnCancel() override {
    {
      std::lock_guard<std::mutex> g(mu_);
      queue_.clear();
      if (!end_with_) end_with_ = Status(StatusCode::CANCELLED, "the call was cancelled");
    }
    on_client_cancel();
    pump();
  }

  void OnDone() override {
    svc_->remove_stream(this);
    std::unique_ptr<Subscription> sub;
    {
      std::lock_guard<std::mutex> g(mu_);
      sub = std::move(sub_);
    }
    sub.reset();  // waits for a delivery in progress
    delete this;
  }

  void tick(Clock::time_point now) override {
    {
      std::lock_guard<std::mutex> g(mu_);
      if (end_with_ || finished_ || writing_ || !queue_.empty() || !have_job_) return;
      if (now - last_write_ < svc_->options().heartbeat_interval) return;
      queue_.push_back(wrap(event_of(JobEvent::KIND_HEARTBEAT, job_)));
    }
    pump();
  }

 protected:
  virtual Msg wrap(JobEvent ev) = 0;
  virtual void on_client_cancel() {}

  // Queues a message; with `end`, the call finishes with it after that.
  void send(Msg m, std::optional<Status> end = std::nullopt) {
    {
      std::lock_guard<std::mutex> g(mu_);
      if (end_with_) return;
      queue_.push_back(std::move(m));
      if (end) end_with_ = std::move(end);
    }
    pump();
  }
  void end(Status s) {
    {
      std::lock_guard<std::mutex> g(mu_);
      if (!end_with_) end_with_ = std::move(s);
    }
    pump();
  }
  // The job the heartbeats repeat.
  void remember(const Job& job) {
    std::lock_guard<std::mutex> g(mu_);
    job_ = job;
    have_job_ = true;
  }
  void set_subscription(std::unique_ptr<Subscription> s) {
    std::lock_guard<std::mutex> g(mu_);
    sub_ = std::move(s);
  }
  // While true the call is not finished (a validation task still uses it).
  void hold(bool on) {
    {
      std::lock_guard<std::mutex> g(mu_);
      held_ = on;
    }
    if (!on) pump();
  }
  bool ending() {
    std::lock_guard<std::mutex> g(mu_);
    return end_with_.has_value();
  }

  RemesherService* svc_;

 private:
  // Nothing may touch members after StartWrite/Finish returned: the call can
  // complete (and delete this) on another thread at once.
  void pump() {
    enum { kNone, kWrite, kFinish } act = kNone;
    Status status;
    {
      std::lock_guard<std::mutex> g(mu_);
      if (finished_ || writing_) return;
      if (!queue_.empty()) {
        current_ = std::move(queue_.front());
        queue_.pop_front();
        writing_ = true;
        last_write_ = Clock::now();
        act = kWrite;
      } else if (end_with_ && !held_) {
        finished_ = true;
        status = *end_with_;
        act = kFinish;
      }
    }
    if (act == kWrite) this->StartWrite(&current_);
    if (act == kFinish) this->Finish(status);
  }

  std::mutex mu_;
  std::deque<Msg> queue_;
  Msg current_;
  bool writing_ = false, finished_ = false, held_ = false, have_job_ = false;
  std::optional<Status> end_with_;
  Clock::time_point last_write_ = Clock::now();
  Job job_;
  std::unique_ptr<Subscription> sub_;
};

class WatchStream : public EventStream<JobEvent> {
 public:
  WatchStream(RemesherService* svc, const v1::WatchJobRequest& req) : EventStream(svc) {
    include_result_ = req.include_result();
    Status error;
    auto id = parse_name(req.name(), &error);
    if (!id) {
      end(error);
      return;
    }
    id_ = *id;
    Status s = guarded([&] {
      auto job = svc_->store().get(id_);
      if (!job) return Status(StatusCode::NOT_FOUND, "no job " + req.name() + " (it never existed or expired)");
      remember(*job);
      const bool replay = req.has_after_sequence() && req.after_sequence() < job->last_sequence();
      if (is_terminal(job->state()) && !replay) {
        send(event_of(JobEvent::KIND_SNAPSHOT, *job));
        JobEvent fin = event_of(JobEvent::KIND_FINISHED, *job);
        attach_result(fin);
        send(std::move(fin), Status::OK);
        return Status::OK;
      }
      send(event_of(JobEvent::KIND_SNAPSHOT, *job));
      const uint64_t after = replay ? req.after_sequence() : job->last_sequence();
      auto sub = svc_->store().watch(id_, after, [this](const JobEvent& ev) { on_event(ev); });
      if (!sub) return Status(StatusCode::NOT_FOUND, "job " + req.name() + " expired");
      set_subscription(std::move(sub));
      return Status::OK;
    });
    if (!s.ok()) end(s);
  }

 protected:
  JobEvent wrap(JobEvent ev) override { return ev; }

 private:
  void attach_result(JobEvent& ev) {
    if (!include_result_ || ev.job().state() != v1::JOB_STATE_SUCCEEDED) return;
    auto r = svc_->store().result(id_);
    if (r) *ev.mutable_result() = std::move(*r);
  }
  void on_event(const JobEvent& ev) {
    remember(ev.job());
    if (ev.kind() == JobEvent::KIND_FINISHED) {
      JobEvent fin = ev;
      try {
        attach_result(fin);
      } catch (...) {
        end(status_from_exception(std::current_exception()));
        return;
      }
      send(std::move(fin), Status::OK);
    } else {
      send(ev);
    }
  }

  std::string id_;
  bool include_result_ = false;
};

class RemeshStream : public EventStream<v1::RemeshResponse> {
 public:
  RemeshStream(RemesherService* svc, const v1::RemeshRequest* req) : EventStream(svc) {
    if (svc_->draining()) {
      end(unavailable_draining());
      return;
    }
    hold(true);
    bool queued = svc_->validate_async([this, req] { run(*req); });
    if (!queued) {
      end(Status(StatusCode::RESOURCE_EXHAUSTED, "the server is validating too many requests; retry later"));
      hold(false);
    }
  }

 protected:
  v1::RemeshResponse wrap(JobEvent ev) override {
    v1::RemeshResponse r;
    *r.mutable_event() = std::move(ev);
    return r;
  }
  void on_client_cancel() override {
    std::string id;
    {
      std::lock_guard<std::mutex> g(id_mu_);
      id = id_;
    }
    if (id.empty()) return;
    try {
      if (svc_->store().cancel(id, nullptr) != CancelOutcome::kAlreadyFinished)
        job_logger(id)->info("the Remesh call was cancelled: cancelling its job");
    } catch (const std::exception& e) {
      job_logger(id)->warn("could not cancel after the Remesh call ended: {}", e.what());
    }
  }

 private:
  void run(const v1::RemeshRequest& req) {
    if (!ending()) {
      Job job;
      Status s = svc_->create_job(req, "", 0, &job);
      if (!s.ok()) {
        end(s);
      } else {
        std::string id = job.name().substr(5);
        {
          std::lock_guard<std::mutex> g(id_mu_);
          id_ = id;
        }
        remember(job);
        send(wrap(event_of(JobEvent::KIND_SNAPSHOT, job)));
        s = guarded([&] {
          auto sub = svc_->store().watch(id, job.last_sequence(), [this, id](const JobEvent& ev) { on_event(id, ev); });
          if (!sub) return Status(StatusCode::INTERNAL, "the job vanished from the store");
          set_subscription(std::move(sub));
          return Status::OK;
        });
        if (!s.ok()) end(s);
        if (ending()) on_client_cancel();  // cancelled while validating
      }
    }
    hold(false);  // last: the call may finish and delete this right after
  }

  void on_event(const std::string& id, const JobEvent& ev) {
    remember(ev.job());
    if (ev.kind() != JobEvent::KIND_FINISHED) {
      send(wrap(ev));
      return;
    }
    if (ev.job().state() != v1::JOB_STATE_SUCCEEDED) {
      send(wrap(ev), status_of(ev.job().error()));
      return;
    }
    send(wrap(ev));
    try {
      auto r = svc_->store().result(id);
      if (!r) {
        end(Status(StatusCode::NOT_FOUND, "the result of jobs/" + id + " expired"));
        return;
      }
      v1::RemeshResponse resp;
      *resp.mutable_result() = std::move(*r);
      send(std::move(resp), Status::OK);
    } catch (...) {
      end(status_from_exception(std::current_exception()));
    }
  }

  std::mutex id_mu_;
  std::string id_;
};

}  // namespace

RemesherService::RemesherService(std::shared_ptr<JobStore> store, std::shared_ptr<JobQueue> queue,
                                 ServiceOptions options)
    : store_(std::move(store)),
      queue_(std::move(queue)),
      options_(std::move(options)),
      validation_(std::max(1, options_.validators), options_.validation_backlog) {
  heartbeat_ = std::thread([this] { heartbeat_loop(); });
}

RemesherService::~RemesherService() { stop(); }

void RemesherService::stop() {
  {
    std::lock_guard<std::mutex> g(stop_mu_);
    stop_ = true;
  }
  stop_cv_.notify_all();
  if (heartbeat_.joinable()) heartbeat_.join();
  validation_.stop();
}

void RemesherService::add_stream(Heartbeating* s) {
  std::lock_guard<std::mutex> g(streams_mu_);
  streams_.insert(s);
}

void RemesherService::remove_stream(Heartbeating* s) {
  std::lock_guard<std::mutex> g(streams_mu_);
  streams_.erase(s);
}

void RemesherService::heartbeat_loop() {
  auto period = std::max(std::chrono::milliseconds(20), options_.heartbeat_interval / 4);
  std::unique_lock<std::mutex> lock(stop_mu_);
  while (!stop_cv_.wait_for(lock, period, [&] { return stop_.load(); })) {
    lock.unlock();
    {
      auto now = Clock::now();
      std::lock_guard<std::mutex> g(streams_mu_);
      for (Heartbeating* s : streams_) s->tick(now);
    }
    if (options_.housekeeping) {
      try {
        options_.housekeeping();
      } catch (const std::exception& e) {
        server_logger()->warn("housekeeping failed: {}", e.what());
      }
    }
    lock.lock();
  }
}

Status RemesherService::create_job(const v1::RemeshRequest& request, const std::string& request_id,
                                   uint32_t timeout_seconds, Job* job) {
  if (draining_) return unavailable_draining();
  if (request_id.size() > 128)
    return Status(StatusCode::INVALID_ARGUMENT, "request_id is longer than 128 characters");
  return guarded([&] {
    if (queue_->depth() >= options_.queue_depth)
      return Status(StatusCode::RESOURCE_EXHAUSTED, "the job queue is full (" + std::to_string(options_.queue_depth) +
                                                        " jobs waiting, --queue-depth); retry later");
    validate_request(request, options_.limits);
    auto timeout = options_.job_timeout;
    if (timeout_seconds > 0 && std::chrono::seconds(timeout_seconds) < timeout)
      timeout = std::chrono::seconds(timeout_seconds);
    CreateOutcome out = store_->create(request, request_id, timeout);
    *job = out.job;
    const std::string id = out.job.name().substr(5);
    if (!out.created) {
      job_logger(id)->info("CreateJob repeated with request_id '{}': same job", request_id);
      return Status::OK;
    }
    if (draining_) {  // drain began while we validated
      store_->discard(id);
      return unavailable_draining();
    }
    if (!queue_->enqueue(id)) {
      store_->discard(id);
      return Status(StatusCode::RESOURCE_EXHAUSTED, "the job queue is full (" + std::to_string(options_.queue_depth) +
                                                        " jobs waiting, --queue-depth); retry later");
    }
    job_logger(id)->info("queued ({} bytes of mesh)", request.mesh_draco().size());
    return Status::OK;
  });
}

grpc::ServerUnaryReactor* RemesherService::CreateJob(grpc::CallbackServerContext* ctx,
                                                     const v1::CreateJobRequest* req, Job* resp) {
  auto* reactor = ctx->DefaultReactor();
  if (draining_) {
    reactor->Finish(unavailable_draining());
    return reactor;
  }
  bool queued = validation_.submit([this, reactor, req, resp] {
    Status s = create_job(req->request(), req->request_id(), req->timeout_seconds(), resp);
    if (!s.ok()) server_logger()->info("CreateJob refused: {}: {}", int(s.error_code()), s.error_message());
    reactor->Finish(s);
  });
  if (!queued)
    reactor->Finish(Status(StatusCode::RESOURCE_EXHAUSTED, "the server is validating too many requests; retry later"));
  return reactor;
}

grpc::ServerUnaryReactor* RemesherService::GetJob(grpc::CallbackServerContext* ctx, const v1::GetJobRequest* req,
                                                  Job* resp) {
  auto* reactor = ctx->DefaultReactor();
  Status error;
  auto id = parse_name(req->name(), &error);
  if (!id) {
    reactor->Finish(error);
    return reactor;
  }
  reactor->Finish(guarded([&] {
    auto job = store_->get(*id);
    if (!job) return Status(StatusCode::NOT_FOUND, "no job " + req->name() + " (it never existed or expired)");
    *resp = std::move(*job);
    return Status::OK;
  }));
  return reactor;
}

grpc::ServerUnaryReactor* RemesherService::ListJobs(grpc::CallbackServerContext* ctx,
                                                    const v1::ListJobsRequest* req, v1::ListJobsResponse* resp) {
  auto* reactor = ctx->DefaultReactor();
  if (req->page_size() < 0) {
    reactor->Finish(Status(StatusCode::INVALID_ARGUMENT, "page_size must not be negative"));
    return reactor;
  }
  size_t limit = req->page_size() == 0 ? 100 : std::min<size_t>(req->page_size(), 1000);
  reactor->Finish(guarded([&] {
    std::string next;
    for (auto& j : store_->list(limit, req->page_token(), req->state(), &next)) *resp->add_jobs() = std::move(j);
    resp->set_next_page_token(next);
    return Status::OK;
  }));
  return reactor;
}

grpc::ServerUnaryReactor* RemesherService::CancelJob(grpc::CallbackServerContext* ctx,
                                                     const v1::CancelJobRequest* req, Job* resp) {
  auto* reactor = ctx->DefaultReactor();
  Status error;
  auto id = parse_name(req->name(), &error);
  if (!id) {
    reactor->Finish(error);
    return reactor;
  }
  reactor->Finish(guarded([&] {
    switch (store_->cancel(*id, resp)) {
      case CancelOutcome::kNotFound:
        return Status(StatusCode::NOT_FOUND, "no job " + req->name() + " (it never existed or expired)");
      case CancelOutcome::kAlreadyFinished:
        return Status(StatusCode::FAILED_PRECONDITION,
                      "job " + req->name() + " already finished (" + v1::JobState_Name(resp->state()) + ")");
      case CancelOutcome::kCancelledQueued:
        job_logger(*id)->info("cancelled while queued");
        return Status::OK;
      case CancelOutcome::kCancelRequested:
        job_logger(*id)->info("cancel requested while running");
        return Status::OK;
    }
    return Status(StatusCode::INTERNAL, "unknown cancel outcome");
  }));
  return reactor;
}

grpc::ServerWriteReactor<JobEvent>* RemesherService::WatchJob(grpc::CallbackServerContext*,
                                                              const v1::WatchJobRequest* req) {
  return new WatchStream(this, *req);
}

grpc::ServerUnaryReactor* RemesherService::GetResult(grpc::CallbackServerContext* ctx,
                                                     const v1::GetResultRequest* req, v1::RemeshResult* resp) {
  auto* reactor = ctx->DefaultReactor();
  Status error;
  auto id = parse_name(req->name(), &error);
  if (!id) {
    reactor->Finish(error);
    return reactor;
  }
  reactor->Finish(guarded([&] {
    auto job = store_->get(*id);
    if (!job) return Status(StatusCode::NOT_FOUND, "no job " + req->name() + " (it never existed or expired)");
    if (job->state() != v1::JOB_STATE_SUCCEEDED) {
      std::string why = "job " + req->name() + " is " + v1::JobState_Name(job->state());
      if (job->has_error()) why += ": " + job->error().message();
      return Status(StatusCode::FAILED_PRECONDITION, why + "; it has no result");
    }
    auto r = store_->result(*id);
    if (!r) return Status(StatusCode::NOT_FOUND, "the result of " + req->name() + " expired");
    *resp = std::move(*r);
    return Status::OK;
  }));
  return reactor;
}

grpc::ServerWriteReactor<v1::RemeshResponse>* RemesherService::Remesh(grpc::CallbackServerContext*,
                                                                     const v1::RemeshRequest* req) {
  return new RemeshStream(this, req);
}

}  // namespace wq::server
