#include "server/memory_store.h"

#include <atomic>

#include <google/protobuf/util/time_util.h>

namespace wq::server {

using google::protobuf::util::TimeUtil;
using wavequad::v1::JobError;

// One subscriber. Events are pushed under the store's lock (so `pending` is
// in sequence order) and delivered outside it by whichever thread finds the
// subscriber idle, which keeps callbacks one at a time and in order.
struct MemoryJobStore::Delivery {
  std::mutex mu;
  std::condition_variable idle;
  std::deque<JobEvent> pending;
  bool delivering = false;
  bool fired = false;  // cancel watchers fire once
  std::atomic<bool> dead{false};
  std::function<void(const JobEvent&)> on_event;
  std::function<void()> on_cancel;

  void drain() {
    std::unique_lock<std::mutex> lock(mu);
    if (delivering) return;  // the delivering thread picks up what we pushed
    delivering = true;
    while (!dead && !pending.empty()) {
      JobEvent ev = std::move(pending.front());
      pending.pop_front();
      lock.unlock();
      on_event(ev);
      lock.lock();
    }
    delivering = false;
    idle.notify_all();
  }

  void fire() {
    std::unique_lock<std::mutex> lock(mu);
    if (dead || fired) return;
    fired = true;
    delivering = true;
    lock.unlock();
    on_cancel();
    lock.lock();
    delivering = false;
    idle.notify_all();
  }

  void stop() {
    std::unique_lock<std::mutex> lock(mu);
    dead = true;
    idle.wait(lock, [&] { return !delivering; });
  }
};

namespace {

class MemorySubscription : public Subscription {
 public:
  explicit MemorySubscription(std::shared_ptr<MemoryJobStore::Delivery> d) : d_(std::move(d)) {}
  ~MemorySubscription() override { d_->stop(); }

 private:
  std::shared_ptr<MemoryJobStore::Delivery> d_;
};

void prune_dead(std::vector<std::shared_ptr<MemoryJobStore::Delivery>>& v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](const auto& d) { return d->dead.load(); }), v.end());
}

}  // namespace

MemoryJobStore::MemoryJobStore(MemoryStoreOptions options)
    : options_(options), rng_(std::random_device{}()) {}

MemoryJobStore::~MemoryJobStore() = default;

std::string MemoryJobStore::new_id() {
  static const char digits[] = "0123456789abcdefghijklmnopqrstuvwxyz";
  for (;;) {
    uint64_t r = rng_();
    std::string id;
    for (int i = 0; i < 12; ++i, r /= 36) id += digits[r % 36];
    if (!jobs_.count(id)) return id;
  }
}

CreateOutcome MemoryJobStore::create(const RemeshRequest& request, const std::string& request_id,
                                     std::chrono::seconds timeout) {
  Lock lock(mu_);
  sweep_locked();
  if (!request_id.empty()) {
    auto it = by_request_id_.find(request_id);
    if (it != by_request_id_.end()) {
      auto j = jobs_.find(it->second);
      if (j != jobs_.end()) return {j->second.job, false};
    }
  }
  std::string id = new_id();
  Entry& e = jobs_[id];
  e.order = next_order_++;
  e.job.set_name(job_name(id));
  e.job.set_state(wavequad::v1::JOB_STATE_QUEUED);
  e.job.set_stage_index(-1);
  e.job.set_stage_count(options_.stage_count);
  *e.job.mutable_create_time() = TimeUtil::GetCurrentTime();
  e.job.set_request_id(request_id);
  e.request = request;
  e.timeout = timeout;
  by_order_[e.order] = id;
  if (!request_id.empty()) by_request_id_[request_id] = id;
  return {e.job, true};
}

void MemoryJobStore::discard(const std::string& id) {
  Lock lock(mu_);
  erase_locked(id);
}

std::optional<Job> MemoryJobStore::get(const std::string& id) {
  Lock lock(mu_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return it->second.job;
}

std::vector<Job> MemoryJobStore::list(size_t limit, const std::string& page_token,
                                      JobState state_filter, std::string* next_page_token) {
  Lock lock(mu_);
  uint64_t below = UINT64_MAX;
  if (!page_token.empty()) {
    try {
      below = std::stoull(page_token);
    } catch (const std::exception&) {
      below = 0;  // a token we never made: an empty page
    }
  }
  std::vector<Job> out;
  if (next_page_token) next_page_token->clear();
  for (auto it = std::make_reverse_iterator(by_order_.lower_bound(below)); it != by_order_.rend(); ++it) {
    const Entry& e = jobs_.at(it->second);
    if (state_filter != wavequad::v1::JOB_STATE_UNSPECIFIED && e.job.state() != state_filter) continue;
    if (out.size() == limit) {
      if (next_page_token) *next_page_token = std::to_string(out.empty() ? it->first : below);
      break;
    }
    out.push_back(e.job);
    below = it->first;
  }
  return out;
}

std::optional<RemeshRequest> MemoryJobStore::request(const std::string& id) {
  Lock lock(mu_);
  auto it = jobs_.find(id);
  if (it == jobs_.end() || !it->second.request) return std::nullopt;
  return it->second.request;
}

std::chrono::seconds MemoryJobStore::timeout(const std::string& id) {
  Lock lock(mu_);
  auto it = jobs_.find(id);
  return it == jobs_.end() ? std::chrono::seconds(0) : it->second.timeout;
}

std::vector<std::shared_ptr<MemoryJobStore::Delivery>> MemoryJobStore::append(Entry& e,
                                                                              JobEvent::Kind kind) {
  uint64_t seq = e.job.last_sequence() + 1;
  e.job.set_last_sequence(seq);
  JobEvent ev;
  ev.set_kind(kind);
  ev.set_sequence(seq);
  *ev.mutable_time() = TimeUtil::GetCurrentTime();
  *ev.mutable_job() = e.job;
  prune_dead(e.watchers);
  for (auto& d : e.watchers) {
    std::lock_guard<std::mutex> g(d->mu);
    d->pending.push_back(ev);
  }
  e.events.push_back(std::move(ev));
  while (e.events.size() > options_.max_events_per_job) e.events.pop_front();
  return e.watchers;
}

CancelOutcome MemoryJobStore::cancel(const std::string& id, Job* job) {
  std::vector<std::shared_ptr<Delivery>> drain, fire;
  CancelOutcome outcome;
  {
    Lock lock(mu_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) return CancelOutcome::kNotFound;
    Entry& e = it->second;
    if (is_terminal(e.job.state())) {
      outcome = CancelOutcome::kAlreadyFinished;
    } else if (e.job.state() == wavequad::v1::JOB_STATE_QUEUED) {
      JobError err;
      err.set_code(1);  // CANCELLED
      err.set_message("cancelled while queued");
      finish_locked(e, wavequad::v1::JOB_STATE_CANCELLED, err, nullptr, &drain);
      outcome = CancelOutcome::kCancelledQueued;
    } else {
      e.cancel_requested = true;
      prune_dead(e.cancel_watchers);
      fire = e.cancel_watchers;
      outcome = CancelOutcome::kCancelRequested;
    }
    if (job) *job = e.job;
  }
  for (auto& d : fire) d->fire();
  for (auto& d : drain) d->drain();
  return outcome;
}

std::unique_ptr<Subscription> MemoryJobStore::watch_cancel(const std::string& id,
                                                           std::function<void()> on_cancel) {
  auto d = std::make_shared<Delivery>();
  d->on_cancel = std::move(on_cancel);
  bool fire_now = false;
  {
    Lock lock(mu_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) return nullptr;
    prune_dead(it->second.cancel_watchers);
    it->second.cancel_watchers.push_back(d);
    fire_now = it->second.cancel_requested;
  }
  if (fire_now) d->fire();
  return std::make_unique<MemorySubscription>(d);
}

bool MemoryJobStore::start(const std::string& id, const std::string& /*worker*/) {
  std::vector<std::shared_ptr<Delivery>> drain;
  {
    Lock lock(mu_);
    auto it = jobs_.find(id);
    if (it == jobs_.end() || it->second.job.state() != wavequad::v1::JOB_STATE_QUEUED) return false;
    Entry& e = it->second;
    e.job.set_state(wavequad::v1::JOB_STATE_RUNNING);
    *e.job.mutable_start_time() = TimeUtil::GetCurrentTime();
    drain = append(e, JobEvent::KIND_STATE);
  }
  for (auto& d : drain) d->drain();
  return true;
}

void MemoryJobStore::progress(const std::string& id, JobEvent::Kind kind, const std::string& stage,
                              int stage_index, double fraction, const std::string& message) {
  std::vector<std::shared_ptr<Delivery>> drain;
  {
    Lock lock(mu_);
    auto it = jobs_.find(id);
    if (it == jobs_.end() || it->second.job.state() != wavequad::v1::JOB_STATE_RUNNING) return;
    Job& j = it->second.job;
    j.set_stage(stage);
    j.set_stage_index(stage_index);
    j.set_stage_fraction(fraction);
    j.set_message(message);
    drain = append(it->second, kind);
  }
  for (auto& d : drain) d->drain();
}

bool MemoryJobStore::finish_locked(Entry& e, JobState state, const JobError& error,
                                   const RemeshResult* result,
                                   std::vector<std::shared_ptr<Delivery>>* drain) {
  if (is_terminal(e.job.state())) return false;
  auto now = std::chrono::steady_clock::now();
  e.job.set_state(state);
  auto wall = TimeUtil::GetCurrentTime();
  *e.job.mutable_end_time() = wall;
  *e.job.mutable_expire_time() =
      wall + TimeUtil::SecondsToDuration(options_.result_ttl.count());
  if (state == wavequad::v1::JOB_STATE_SUCCEEDED) {
    e.job.clear_error();
    if (result) e.result = *result;
  } else {
    *e.job.mutable_error() = error;
  }
  e.request.reset();
  e.cancel_watchers.clear();
  e.expire_at = now + options_.result_ttl;
  finished_.emplace_back(e.expire_at, e.job.name().substr(5));
  *drain = append(e, JobEvent::KIND_FINISHED);
  return true;
}

bool MemoryJobStore::finish(const std::string& id, JobState state, const JobError& error,
                            const RemeshResult* result) {
  std::vector<std::shared_ptr<Delivery>> drain;
  bool done;
  {
    Lock lock(mu_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) return false;
    done = finish_locked(it->second, state, error, result, &drain);
    // Beyond the cap the oldest finished jobs go first, but never the one
    // that just finished: its watchers still need its result.
    while (finished_.size() > options_.max_finished_jobs && finished_.front().second != id) {
      erase_locked(finished_.front().second);
      finished_.pop_front();
    }
  }
  for (auto& d : drain) d->drain();
  return done;
}

std::optional<RemeshResult> MemoryJobStore::result(const std::string& id) {
  Lock lock(mu_);
  auto it = jobs_.find(id);
  if (it == jobs_.end() || !it->second.result) return std::nullopt;
  return it->second.result;
}

std::unique_ptr<Subscription> MemoryJobStore::watch(const std::string& id, uint64_t after_sequence,
                                                    std::function<void(const JobEvent&)> on_event) {
  auto d = std::make_shared<Delivery>();
  d->on_event = std::move(on_event);
  {
    Lock lock(mu_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) return nullptr;
    for (const JobEvent& ev : it->second.events)
      if (ev.sequence() > after_sequence) d->pending.push_back(ev);
    prune_dead(it->second.watchers);
    it->second.watchers.push_back(d);
  }
  d->drain();
  return std::make_unique<MemorySubscription>(d);
}

void MemoryJobStore::erase_locked(const std::string& id) {
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return;
  by_order_.erase(it->second.order);
  const std::string& rid = it->second.job.request_id();
  if (!rid.empty()) {
    auto r = by_request_id_.find(rid);
    if (r != by_request_id_.end() && r->second == id) by_request_id_.erase(r);
  }
  jobs_.erase(it);
}

void MemoryJobStore::sweep_locked() {
  auto now = std::chrono::steady_clock::now();
  while (!finished_.empty() && finished_.front().first <= now) {
    erase_locked(finished_.front().second);
    finished_.pop_front();
  }
}

void MemoryJobStore::sweep() {
  Lock lock(mu_);
  sweep_locked();
}

size_t MemoryJobStore::size() {
  Lock lock(mu_);
  return jobs_.size();
}

MemoryJobQueue::MemoryJobQueue(size_t capacity) : capacity_(capacity) {}

bool MemoryJobQueue::enqueue(const std::string& job_id) {
  {
    std::lock_guard<std::mutex> g(mu_);
    if (closed_ || ids_.size() >= capacity_) return false;
    ids_.push_back(job_id);
  }
  cv_.notify_one();
  return true;
}

std::optional<Claim> MemoryJobQueue::dequeue(std::chrono::milliseconds wait) {
  std::unique_lock<std::mutex> lock(mu_);
  if (!cv_.wait_for(lock, wait, [&] { return closed_ || !ids_.empty(); })) return std::nullopt;
  if (closed_) return std::nullopt;
  Claim c;
  c.job_id = std::move(ids_.front());
  ids_.pop_front();
  return c;
}

size_t MemoryJobQueue::depth() {
  std::lock_guard<std::mutex> g(mu_);
  return ids_.size();
}

std::vector<std::string> MemoryJobQueue::close() {
  std::vector<std::string> left;
  {
    std::lock_guard<std::mutex> g(mu_);
    closed_ = true;
    left.assign(ids_.begin(), ids_.end());
    ids_.clear();
  }
  cv_.notify_all();
  return left;
}

}  // namespace wq::server
