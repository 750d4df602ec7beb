#include "server/worker_pool.h"

#include <condition_variable>

#include "core/mesh/draco_codec.h"
#include "core/mesh/io.h"
#include "core/pipeline.h"
#include "server/logging.h"
#include "server/status.h"

namespace wq::server {

using Clock = std::chrono::steady_clock;

WorkerPool::WorkerPool(std::shared_ptr<JobStore> store, std::shared_ptr<JobQueue> queue, WorkerOptions options)
    : store_(std::move(store)), queue_(std::move(queue)), options_(std::move(options)) {}

WorkerPool::~WorkerPool() { stop(std::chrono::milliseconds(0)); }

void WorkerPool::start() {
  for (int i = 0; i < options_.workers; ++i) threads_.emplace_back([this, i] { work(i); });
  keeper_ = std::thread([this] { keep_claims_alive(); });
}

void WorkerPool::stop(std::chrono::milliseconds grace) {
  stopping_ = true;
  {
    std::unique_lock<std::mutex> lock(mu_);
    if (!changed_.wait_for(lock, grace, [&] { return running_.empty(); })) {
      shutdown_cancel_ = true;
      for (auto& [id, r] : running_) {
        job_logger(id)->warn("shutdown grace period over: cancelling the running job");
        r.token->cancel();
      }
    }
  }
  changed_.notify_all();
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
  if (keeper_.joinable()) keeper_.join();
}

size_t WorkerPool::running() {
  std::lock_guard<std::mutex> g(mu_);
  return running_.size();
}

void WorkerPool::work(int index) {
  const std::string worker = options_.name + "-" + std::to_string(index);
  while (!stopping_) {
    std::optional<Claim> claim;
    try {
      claim = queue_->dequeue(std::chrono::milliseconds(200));
    } catch (const std::exception& e) {
      server_logger()->warn("{}: queue unavailable: {}", worker, e.what());
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      continue;
    }
    if (!claim) continue;
    if (stopping_) break;  // not started and not acked: a shared queue hands it to another worker
    try {
      run_job(*claim, worker);
    } catch (const std::exception& e) {
      // Only the store or the queue can throw out of run_job.
      job_logger(claim->job_id)->error("{}: job store failure: {}", worker, e.what());
    }
  }
}

void WorkerPool::keep_claims_alive() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_ || !running_.empty()) {
    changed_.wait_for(lock, options_.keep_alive_interval);
    std::vector<Claim> claims;
    for (auto& [id, r] : running_) claims.push_back(r.claim);
    lock.unlock();
    for (const Claim& c : claims) {
      try {
        queue_->keep_alive(c);
      } catch (const std::exception& e) {
        job_logger(c.job_id)->warn("could not renew the queue claim: {}", e.what());
      }
    }
    lock.lock();
  }
}

namespace {

int stage_index_of(const std::string& stage) {
  for (size_t i = 0; i < kStages.size(); ++i)
    if (stage == kStages[i]) return static_cast<int>(i);
  return -1;
}

}  // namespace

void WorkerPool::run_job(const Claim& claim, const std::string& worker) {
  const std::string& id = claim.job_id;
  auto log = job_logger(id);
  if (!store_->start(id, worker)) {
    log->info("{}: skipped (no longer queued)", worker);
    queue_->ack(claim);
    return;
  }
  auto token = std::make_shared<CancelToken>();
  auto limit = store_->timeout(id);
  if (limit.count() <= 0 || limit > options_.job_timeout) limit = options_.job_timeout;
  auto started = Clock::now();
  token->set_deadline(started + limit);
  {
    std::lock_guard<std::mutex> g(mu_);
    running_[id] = Running{claim, token};
    if (shutdown_cancel_) token->cancel();
  }
  auto cancel_sub = store_->watch_cancel(id, [token, log] {
    log->info("cancel requested");
    token->cancel();
  });
  log->info("{}: started (time limit {} s)", worker, limit.count());

  std::string last_stage;
  Clock::time_point last_report{};
  std::mutex sink_mu;  // the pipeline may report from its own threads
  auto sink = [&](const Progress& p) {
    std::lock_guard<std::mutex> g(sink_mu);
    auto now = Clock::now();
    if (p.stage != last_stage) {
      last_stage = p.stage;
      last_report = now;
      log->info("stage {} started", p.stage);
      store_->progress(id, JobEvent::KIND_STAGE_STARTED, p.stage, stage_index_of(p.stage), p.fraction, p.message);
      return;
    }
    if (now - last_report < options_.progress_interval && p.fraction < 1.0) return;
    last_report = now;
    store_->progress(id, JobEvent::KIND_PROGRESS, p.stage, stage_index_of(p.stage), p.fraction, p.message);
  };

  grpc::Status status;
  RemeshResult result;
  try {
    auto request = store_->request(id);
    if (!request) throw std::runtime_error("the job's request is gone from the store");
    PolygonSoup soup = decode_draco(request->mesh_draco());
    StageContext ctx(sink, token, log);
    RemeshOutput out = remesh(soup, request->constraints(), request->options(), ctx);
    *result.mutable_mesh_draco() = encode_draco(to_soup(out.mesh));
    *result.mutable_report() = std::move(out.report);
  } catch (...) {
    status = status_from_exception(std::current_exception());
  }
  cancel_sub.reset();

  JobState state = terminal_state_for(status);
  if (shutdown_cancel_ && !status.ok() && token->cancelled()) {
    status = grpc::Status(grpc::StatusCode::UNAVAILABLE,
                          "the server shut down while the job ran (" + status.error_message() + "); submit it again");
    state = wavequad::v1::JOB_STATE_FAILED;
  }
  double seconds = std::chrono::duration<double>(Clock::now() - started).count();
  bool stored = store_->finish(id, state, job_error(status), status.ok() ? &result : nullptr);
  if (status.ok())
    log->info("{}: succeeded in {:.2f} s", worker, seconds);
  else
    log->warn("{}: {} after {:.2f} s: {}", worker, wavequad::v1::JobState_Name(state), seconds, status.error_message());
  if (!stored) log->warn("{}: the job had already finished elsewhere; result not stored again", worker);
  queue_->ack(claim);
  {
    std::lock_guard<std::mutex> g(mu_);
    running_.erase(id);
  }
  changed_.notify_all();
}

}  // namespace wq::server
