#include "server/redis_job_store.h"

#include <unistd.h>

#include <algorithm>

#include <google/protobuf/util/time_util.h>

#include "core/pipeline.h"
#include "server/logging.h"
#include "server/redis_streams.h"
#include "server/server.h"

namespace wq::server {

using google::protobuf::util::TimeUtil;
using wavequad::v1::JobError;
using Clock = std::chrono::steady_clock;

namespace {

// A new job: refuses an id collision, answers an existing job for a repeated
// request_id, stores hash + request + index entry in one step.
const char* kCreateScript = R"lua(
if ARGV[6] == '1' then
  local existing = redis.call('GET', KEYS[3])
  if existing then
    local j = redis.call('HGET', ARGV[9] .. ':job:{' .. existing .. '}', 'job')
    if j then return {0, existing, j} end
  end
end
if redis.call('EXISTS', KEYS[1]) == 1 then return {-1} end
redis.call('HSET', KEYS[1], 'job', ARGV[2], 'v', '1', 'state', ARGV[8], 'attempt', '0',
           'cancel', '0', 'timeout', ARGV[7], 'owner', '')
redis.call('EXPIRE', KEYS[1], ARGV[4])
redis.call('SET', KEYS[2], ARGV[3], 'EX', ARGV[4])
if ARGV[6] == '1' then redis.call('SET', KEYS[3], ARGV[1], 'EX', ARGV[4]) end
redis.call('ZREMRANGEBYSCORE', KEYS[4], '-inf', '(' .. ARGV[10])
redis.call('ZADD', KEYS[4], ARGV[5], ARGV[1])
return {1, ARGV[1]}
)lua";

// Compare-and-set of a job: the C++ side computed the next Job from the
// version it read; this applies it only if nobody wrote in between and, with
// a fence entry, only while this consumer still owns the job's queue entry.
// Nothing here can fail after the first write (scripts do not roll back).
const char* kCommitScript = R"lua(
local v = redis.call('HGET', KEYS[1], 'v')
if not v then return -1 end
if v ~= ARGV[1] then return 0 end
if ARGV[14] ~= '' then
  local p = redis.call('XPENDING', KEYS[5], ARGV[12], ARGV[14], ARGV[14], 1)
  if #p == 1 and p[1][2] ~= ARGV[13] then return -2 end
end
redis.call('HSET', KEYS[1], 'job', ARGV[2], 'state', ARGV[3], 'v', tostring(tonumber(v) + 1))
if ARGV[7] == 'start' then redis.call('HSET', KEYS[1], 'owner', ARGV[8], 'attempt', ARGV[9]) end
if ARGV[4] ~= '' then
  redis.call('XADD', KEYS[2], 'MAXLEN', '~', ARGV[6], '0-' .. ARGV[5], 'e', ARGV[4])
end
if ARGV[7] == 'finish' then
  if ARGV[10] ~= '' then redis.call('SET', KEYS[3], ARGV[10], 'EX', ARGV[11]) end
  redis.call('DEL', KEYS[4])
  redis.call('EXPIRE', KEYS[1], ARGV[11])
  redis.call('EXPIRE', KEYS[2], ARGV[11])
  if redis.call('EXISTS', KEYS[6]) == 1 then redis.call('EXPIRE', KEYS[6], ARGV[11]) end
else
  local ttl = redis.call('PTTL', KEYS[1])
  if ttl > 0 then redis.call('PEXPIRE', KEYS[2], ttl) end
end
return 1
)lua";

// Setting the flag on a key that just expired would recreate it without TTL.
const char* kCancelFlagScript = R"lua(
if redis.call('EXISTS', KEYS[1]) == 0 then return 0 end
redis.call('HSET', KEYS[1], 'cancel', '1')
return 1
)lua";

// The queue bound counts entries not yet handed out: the stream holds
// waiting + delivered-unacked entries (acked ones are deleted).
const char* kEnqueueScript = R"lua(
local pending = redis.call('XPENDING', KEYS[1], ARGV[1])[1]
local waiting = redis.call('XLEN', KEYS[1]) - pending
if waiting >= tonumber(ARGV[3]) then return 0 end
redis.call('XADD', KEYS[1], '*', 'job', ARGV[2])
return 1
)lua";

// Ack only an entry this consumer still owns: acking one another worker
// reclaimed would lose it if that worker crashed too.
const char* kAckScript = R"lua(
local p = redis.call('XPENDING', KEYS[1], ARGV[1], ARGV[2], ARGV[2], 1)
if #p == 1 and p[1][2] ~= ARGV[3] then return 0 end
redis.call('XACK', KEYS[1], ARGV[1], ARGV[2])
redis.call('XDEL', KEYS[1], ARGV[2])
return 1
)lua";

std::string default_consumer() {
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  std::random_device rd;
  static const char digits[] = "0123456789abcdefghijklmnopqrstuvwxyz";
  std::string suffix;
  for (int i = 0; i < 4; ++i) suffix += digits[rd() % 36];
  return std::string(host) + "-" + std::to_string(getpid()) + "-" + suffix;
}

long long now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

uint64_t sequence_of(const std::string& entry_id) {
  auto dash = entry_id.find('-');
  return dash == std::string::npos ? 0 : std::stoull(entry_id.substr(dash + 1));
}

// Log at most once per period per call site, so an outage does not flood.
class RateLimited {
 public:
  explicit RateLimited(std::chrono::seconds period) : period_(period) {}
  bool due() {
    std::lock_guard<std::mutex> g(mu_);
    auto now = Clock::now();
    if (now - last_ < period_) return false;
    last_ = now;
    return true;
  }

 private:
  std::mutex mu_;
  std::chrono::seconds period_;
  Clock::time_point last_{};
};

}  // namespace

// ---- subscriptions ---------------------------------------------------------

struct RedisJobStore::Watcher {
  std::string stream;
  uint64_t after = 0;  // last sequence delivered
  std::function<void(const JobEvent&)> on_event;
  std::mutex mu;  // held while on_event runs: the destructor waits on it
  bool dead = false;
};

struct RedisJobStore::CancelWatcher {
  std::string job_id;
  std::function<void()> on_cancel;
  std::mutex mu;
  bool fired = false;
  bool dead = false;
  void fire() {
    std::lock_guard<std::mutex> g(mu);
    if (dead || fired) return;
    fired = true;
    on_cancel();
  }
};

namespace {

template <class W>
class SetSubscription : public Subscription {
 public:
  SetSubscription(std::shared_ptr<W> w, std::mutex* set_mu, std::set<std::shared_ptr<W>>* set)
      : w_(std::move(w)), set_mu_(set_mu), set_(set) {}
  ~SetSubscription() override {
    {
      std::lock_guard<std::mutex> g(*set_mu_);
      set_->erase(w_);
    }
    std::lock_guard<std::mutex> g(w_->mu);  // waits for a callback in progress
    w_->dead = true;
  }

 private:
  std::shared_ptr<W> w_;
  std::mutex* set_mu_;
  std::set<std::shared_ptr<W>>* set_;
};

}  // namespace

// ---- plumbing --------------------------------------------------------------

RedisJobStore::RedisJobStore(RedisEndpoint endpoint, RedisQueueOptions options)
    : endpoint_(std::move(endpoint)),
      options_(std::move(options)),
      pool_(endpoint_, options_.connections, options_.client),
      rng_(std::random_device{}()) {
  if (options_.consumer.empty()) options_.consumer = default_consumer();
}

RedisJobStore::~RedisJobStore() {
  // The flags are set under each loop's mutex: a loop that has just found
  // them clear is then already waiting when the notification comes. Set
  // outside, the notification could fall between its test and its wait, and
  // the watch loop, which waits without a timeout, never woke (a test's
  // store hung in its destructor).
  {
    std::lock_guard<std::mutex> g(watch_mu_);
    stopping_ = true;
    closed_ = true;
  }
  { std::lock_guard<std::mutex> g(cancel_mu_); }
  watch_cv_.notify_all();
  cancel_cv_.notify_all();
  if (watch_thread_.joinable()) watch_thread_.join();
  if (cancel_thread_.joinable()) cancel_thread_.join();
}

std::string RedisJobStore::job_key(const std::string& id) const {
  // The braces make every key of one job hash to one slot should the keys
  // ever move to a cluster.
  return options_.key_prefix + ":job:{" + id + "}";
}

std::string RedisJobStore::key(const std::string& id, const char* suffix) const {
  return job_key(id) + ":" + suffix;
}

std::string RedisJobStore::new_id() {
  static const char digits[] = "0123456789abcdefghijklmnopqrstuvwxyz";
  std::lock_guard<std::mutex> g(rng_mu_);
  std::string id;
  for (int i = 0; i < 16; ++i) id += digits[rng_() % 36];
  return id;
}

template <class F>
auto RedisJobStore::api(F&& f) {
  try {
    auto c = pool_.lease();
    return f(*c);
  } catch (const RedisUnavailable& e) {
    throw StoreUnavailable(e.what());
  } catch (const RedisCommandError& e) {
    throw StoreUnavailable(std::string("the job store refused a command: ") + e.what());
  }
}

template <class F>
auto RedisJobStore::retrying(const char* what, F&& f) {
  static RateLimited rate(std::chrono::seconds(5));
  Backoff backoff(options_.backoff);
  auto until = Clock::now() + options_.worker_retry_limit;
  for (;;) {
    try {
      auto c = pool_.lease();
      return f(*c);
    } catch (const RedisUnavailable& e) {
      if (Clock::now() >= until || stopping_)
        throw StoreUnavailable(std::string(what) + ": " + e.what() + " (gave up retrying)");
      if (rate.due()) server_logger()->warn("{}: {}; retrying", what, e.what());
    }
    std::this_thread::sleep_for(backoff.next());
  }
}

std::optional<RedisJobStore::Snapshot> RedisJobStore::read(RedisClient& c, const std::string& id) {
  RedisReply r = c.command({"HMGET", job_key(id), "job", "v", "owner", "attempt"});
  RedisValue v = r.value();
  if (v.size() < 4 || v[0].is_nil() || v[1].is_nil()) return std::nullopt;
  Snapshot s;
  if (!s.job.ParseFromString(v[0].string()))
    throw RedisCommandError("job " + id + " holds bytes that are not a Job");
  s.version = v[1].string();
  if (!v[2].is_nil()) s.owner = v[2].string();
  if (!v[3].is_nil()) s.attempt = v[3].integer();
  return s;
}

int RedisJobStore::commit(RedisClient& c, const std::string& id, const Snapshot& snap, Job next,
                          const Change& change) {
  std::string event_bytes;
  uint64_t seq = snap.job.last_sequence();
  if (change.kind != JobEvent::KIND_UNSPECIFIED) {
    seq += 1;
    next.set_last_sequence(seq);
    JobEvent ev;
    ev.set_kind(change.kind);
    ev.set_sequence(seq);
    *ev.mutable_time() = TimeUtil::GetCurrentTime();
    *ev.mutable_job() = next;
    event_bytes = ev.SerializeAsString();
  }
  std::string job_bytes = next.SerializeAsString();
  std::string state = std::to_string(static_cast<int>(next.state()));
  std::string seq_s = std::to_string(seq);
  std::string maxlen = std::to_string(options_.events_kept);
  const char* mode = change.mode == Mode::kStart ? "start" : change.mode == Mode::kFinish ? "finish" : "update";
  std::string attempt = std::to_string(change.attempt);
  std::string result_bytes = change.result ? change.result->SerializeAsString() : std::string();
  std::string ttl = std::to_string(options_.result_ttl.count());
  std::string reqid_key = options_.key_prefix + ":request-id:" + next.request_id();
  RedisReply r = c.eval(kCommitScript,
                        {job_key(id), key(id, "events"), key(id, "result"), key(id, "request"),
                         queue_key(), reqid_key},
                        {snap.version, job_bytes, state, event_bytes, seq_s, maxlen, mode,
                         change.owner, attempt, result_bytes, ttl, options_.group,
                         options_.consumer, change.fence_entry});
  return static_cast<int>(r.value().integer());
}

std::optional<RedisJobStore::Held> RedisJobStore::held(const std::string& id) {
  std::lock_guard<std::mutex> g(held_mu_);
  auto it = held_.find(id);
  if (it == held_.end()) return std::nullopt;
  return it->second;
}

void RedisJobStore::ensure_group(RedisClient& c) {
  if (group_ready_) return;
  stream_create_group(c, queue_key(), options_.group);
  group_ready_ = true;
}

bool RedisJobStore::reachable() {
  try {
    auto c = pool_.lease();
    return c->command_unchecked({"PING"}).value().is_string();
  } catch (const std::exception&) {
    return false;
  }
}

// ---- JobStore: API side ----------------------------------------------------

CreateOutcome RedisJobStore::create(const RemeshRequest& request, const std::string& request_id,
                                    std::chrono::seconds timeout) {
  return api([&](RedisClient& c) {
    const std::string request_bytes = request.SerializeAsString();
    for (int attempt = 0; attempt < 8; ++attempt) {
      std::string id = new_id();
      Job job;
      job.set_name(job_name(id));
      job.set_state(wavequad::v1::JOB_STATE_QUEUED);
      job.set_stage_index(-1);
      job.set_stage_count(options_.stage_count);
      *job.mutable_create_time() = TimeUtil::GetCurrentTime();
      job.set_request_id(request_id);
      long long created = now_ms();
      long long oldest_kept =
          created - 1000LL * (options_.pending_ttl.count() + options_.result_ttl.count());
      std::string job_bytes = job.SerializeAsString();
      std::string ttl = std::to_string(options_.pending_ttl.count());
      std::string created_s = std::to_string(created);
      std::string timeout_s = std::to_string(timeout.count());
      std::string state = std::to_string(static_cast<int>(job.state()));
      std::string oldest_s = std::to_string(oldest_kept);
      RedisReply r = c.eval(
          kCreateScript,
          {job_key(id), key(id, "request"), options_.key_prefix + ":request-id:" + request_id,
           options_.key_prefix + ":jobs"},
          {id, job_bytes, request_bytes, ttl, created_s, request_id.empty() ? "0" : "1", timeout_s,
           state, options_.key_prefix, oldest_s});
      RedisValue v = r.value();
      long long code = v[0].integer();
      if (code == 1) return CreateOutcome{job, true};
      if (code == 0) {
        Job existing;
        if (!existing.ParseFromString(v[2].string()))
          throw RedisCommandError("job " + v[1].string() + " holds bytes that are not a Job");
        return CreateOutcome{existing, false};
      }
      // -1: an id collision; draw another.
    }
    throw RedisCommandError("could not draw an unused job id");
  });
}

void RedisJobStore::discard(const std::string& id) {
  api([&](RedisClient& c) {
    auto snap = read(c, id);
    std::vector<std::vector<std::string_view>> cmds;
    std::string jk = job_key(id), rk = key(id, "request"), ek = key(id, "events"),
                sk = key(id, "result"), index = options_.key_prefix + ":jobs";
    cmds.push_back({"DEL", jk, rk, ek, sk});
    cmds.push_back({"ZREM", index, id});
    std::string rid;
    if (snap && !snap->job.request_id().empty()) {
      rid = options_.key_prefix + ":request-id:" + snap->job.request_id();
      // Only if it still names this job (a later create may have reused it).
      auto cur = c.command({"GET", rid});
      if (!cur.value().is_nil() && cur.value().str() == id) cmds.push_back({"DEL", rid});
    }
    for (auto& r : c.pipeline(cmds)) r.check();
    return 0;
  });
}

std::optional<Job> RedisJobStore::get(const std::string& id) {
  return api([&](RedisClient& c) -> std::optional<Job> {
    auto s = read(c, id);
    if (!s) return std::nullopt;
    return s->job;
  });
}

std::vector<Job> RedisJobStore::list(size_t limit, const std::string& page_token_in,
                                     JobState state_filter, std::string* next_page_token) {
  const std::string page_token = page_token_in;  // the caller may pass next_page_token's string
  return api([&](RedisClient& c) {
    const std::string index = options_.key_prefix + ":jobs";
    if (next_page_token) next_page_token->clear();
    long long start = 0;
    if (!page_token.empty()) {
      RedisReply rank = c.command({"ZREVRANK", index, page_token});
      if (rank.value().is_nil()) return std::vector<Job>{};  // unknown or expired token
      start = rank.value().integer() + 1;
    }
    std::vector<Job> out;
    const long long chunk = 200;
    for (;;) {
      std::string a = std::to_string(start), b = std::to_string(start + chunk - 1);
      RedisReply ids = c.command({"ZREVRANGE", index, a, b});
      RedisValue idv = ids.value();
      if (idv.size() == 0) return out;
      std::vector<std::string> keys;
      std::vector<std::vector<std::string_view>> cmds;
      for (size_t i = 0; i < idv.size(); ++i) keys.push_back(job_key(idv[i].string()));
      for (const auto& k : keys) cmds.push_back({"HGET", k, "job"});
      auto jobs = c.pipeline(cmds);
      for (size_t i = 0; i < jobs.size(); ++i) {
        std::string id = idv[i].string();
        RedisValue jv = jobs[i].value();
        if (jv.is_nil()) {
          c.command({"ZREM", index, id});  // expired: forget it
          continue;
        }
        Job j;
        if (!j.ParseFromString(jv.string())) continue;
        if (state_filter != wavequad::v1::JOB_STATE_UNSPECIFIED && j.state() != state_filter) continue;
        if (out.size() == limit) {
          if (next_page_token && !out.empty()) *next_page_token = job_id_from_name(out.back().name()).value_or("");
          return out;
        }
        out.push_back(std::move(j));
      }
      start += static_cast<long long>(idv.size());
      // Removed expired ids shift ranks; re-reading a few is harmless since
      // the page boundary is always found by the token's rank.
    }
  });
}

std::optional<RemeshResult> RedisJobStore::result(const std::string& id) {
  return api([&](RedisClient& c) -> std::optional<RemeshResult> {
    RedisReply r = c.command({"GET", key(id, "result")});
    if (r.value().is_nil()) return std::nullopt;
    RemeshResult out;
    if (!out.ParseFromString(r.value().string()))
      throw RedisCommandError("the result of job " + id + " is not a RemeshResult");
    return out;
  });
}

CancelOutcome RedisJobStore::cancel(const std::string& id, Job* job) {
  return api([&](RedisClient& c) {
    for (;;) {
      auto snap = read(c, id);
      if (!snap) return CancelOutcome::kNotFound;
      JobState st = snap->job.state();
      if (is_terminal(st)) {
        if (job) *job = snap->job;
        return CancelOutcome::kAlreadyFinished;
      }
      if (st == wavequad::v1::JOB_STATE_QUEUED) {
        Job next = snap->job;
        next.set_state(wavequad::v1::JOB_STATE_CANCELLED);
        auto wall = TimeUtil::GetCurrentTime();
        *next.mutable_end_time() = wall;
        *next.mutable_expire_time() = wall + TimeUtil::SecondsToDuration(options_.result_ttl.count());
        next.mutable_error()->set_code(1);  // CANCELLED
        next.mutable_error()->set_message("cancelled while queued");
        Change ch;
        ch.mode = Mode::kFinish;
        ch.kind = JobEvent::KIND_FINISHED;
        int r = commit(c, id, *snap, next, ch);
        if (r == -1) return CancelOutcome::kNotFound;
        if (r != 1) continue;  // a worker just started it: cancel the running job
        if (job) {
          next.set_last_sequence(snap->job.last_sequence() + 1);
          *job = next;
        }
        return CancelOutcome::kCancelledQueued;
      }
      c.eval(kCancelFlagScript, {job_key(id)}, {});
      if (job) *job = snap->job;
      return CancelOutcome::kCancelRequested;
    }
  });
}

std::unique_ptr<Subscription> RedisJobStore::watch(const std::string& id, uint64_t after_sequence,
                                                   std::function<void(const JobEvent&)> on_event) {
  bool exists = api([&](RedisClient& c) { return c.command({"EXISTS", job_key(id)}).value().integer() == 1; });
  if (!exists) return nullptr;
  auto w = std::make_shared<Watcher>();
  w->stream = key(id, "events");
  w->after = after_sequence;
  w->on_event = std::move(on_event);
  {
    std::lock_guard<std::mutex> g(watch_mu_);
    watchers_.insert(w);
    if (!watch_thread_.joinable()) watch_thread_ = std::thread([this] { watch_loop(); });
  }
  watch_cv_.notify_all();
  return std::make_unique<SetSubscription<Watcher>>(w, &watch_mu_, &watchers_);
}

// One thread and one connection follow every watched job of this process
// with a multi-stream XREAD, so watchers cost no connection each.
void RedisJobStore::watch_loop() {
  RedisClient c(endpoint_, options_.client);
  Backoff backoff(options_.backoff);
  static RateLimited rate(std::chrono::seconds(5));
  while (!stopping_) {
    std::vector<std::shared_ptr<Watcher>> ws;
    {
      std::unique_lock<std::mutex> lock(watch_mu_);
      watch_cv_.wait(lock, [&] { return stopping_ || !watchers_.empty(); });
      if (stopping_) return;
      ws.assign(watchers_.begin(), watchers_.end());
    }
    std::map<std::string, uint64_t> from;  // stream -> lowest cursor
    for (auto& w : ws) {
      std::lock_guard<std::mutex> g(w->mu);
      auto [it, fresh] = from.emplace(w->stream, w->after);
      if (!fresh) it->second = std::min(it->second, w->after);
    }
    std::vector<std::pair<std::string, std::string>> args;
    for (auto& [s, after] : from) args.emplace_back(s, "0-" + std::to_string(after));
    std::vector<std::pair<std::string, std::vector<StreamEntry>>> got;
    try {
      got = stream_read(c, args, 512, options_.watch_block);
      backoff.reset();
    } catch (const std::exception& e) {
      if (rate.due()) server_logger()->warn("watching job events: {}; retrying", e.what());
      std::unique_lock<std::mutex> lock(watch_mu_);
      watch_cv_.wait_for(lock, backoff.next(), [&] { return stopping_.load(); });
      continue;
    }
    for (auto& [stream, entries] : got) {
      std::vector<std::pair<uint64_t, JobEvent>> events;
      for (auto& e : entries) {
        JobEvent ev;
        auto bytes = e.field("e");
        if (!bytes || !ev.ParseFromString(*bytes)) continue;
        uint64_t seq = sequence_of(e.id);
        ev.set_sequence(seq);
        events.emplace_back(seq, std::move(ev));
      }
      for (auto& w : ws) {
        if (w->stream != stream) continue;
        std::lock_guard<std::mutex> g(w->mu);
        for (auto& [seq, ev] : events) {
          if (w->dead) break;
          if (seq <= w->after) continue;
          w->on_event(ev);
          w->after = seq;
        }
      }
    }
  }
}

// ---- JobStore: worker side -------------------------------------------------

std::optional<RemeshRequest> RedisJobStore::request(const std::string& id) {
  return retrying("reading a job's request", [&](RedisClient& c) -> std::optional<RemeshRequest> {
    RedisReply r = c.command({"GET", key(id, "request")});
    if (r.value().is_nil()) return std::nullopt;
    RemeshRequest out;
    if (!out.ParseFromString(r.value().string())) {
      job_logger(id)->error("the stored request is not a RemeshRequest");
      return std::nullopt;
    }
    return out;
  });
}

std::chrono::seconds RedisJobStore::timeout(const std::string& id) {
  return retrying("reading a job's time limit", [&](RedisClient& c) {
    RedisReply r = c.command({"HGET", job_key(id), "timeout"});
    return std::chrono::seconds(r.value().is_nil() ? 0 : r.value().integer());
  });
}

bool RedisJobStore::start(const std::string& id, const std::string& worker) {
  auto h = held(id);
  return retrying("starting a job", [&](RedisClient& c) {
    for (int round = 0; round < 16; ++round) {
      auto snap = read(c, id);
      if (!snap || is_terminal(snap->job.state())) return false;
      bool rerun = snap->job.state() == wavequad::v1::JOB_STATE_RUNNING;
      // A RUNNING job restarts only on a redelivery of its entry (its first
      // worker stopped renewing the claim); otherwise someone runs it now.
      if (rerun && !(h && h->claim.deliveries > 1)) return false;
      Job next = snap->job;
      next.set_state(wavequad::v1::JOB_STATE_RUNNING);
      *next.mutable_start_time() = TimeUtil::GetCurrentTime();
      next.set_stage("");
      next.set_stage_index(-1);
      next.set_stage_fraction(0);
      next.set_message(rerun ? "restarted: worker " + snap->owner + " stopped renewing its claim" : "");
      Change ch;
      ch.mode = Mode::kStart;
      ch.kind = JobEvent::KIND_STATE;
      ch.owner = options_.consumer + "/" + worker;
      ch.attempt = snap->attempt + 1;
      if (h) ch.fence_entry = h->claim.token;
      int r = commit(c, id, *snap, next, ch);
      if (r == 1) {
        if (rerun) job_logger(id)->warn("{}: rerunning (delivery {}) after {} stopped", ch.owner,
                                        h->claim.deliveries, snap->owner);
        return true;
      }
      if (r != 0) return false;
    }
    return false;
  });
}

void RedisJobStore::progress(const std::string& id, JobEvent::Kind kind, const std::string& stage,
                             int stage_index, double fraction, const std::string& message) {
  static RateLimited rate(std::chrono::seconds(5));
  auto h = held(id);
  try {
    auto c = pool_.lease();
    for (int round = 0; round < 4; ++round) {
      auto snap = read(*c, id);
      if (!snap || snap->job.state() != wavequad::v1::JOB_STATE_RUNNING) return;
      Job next = snap->job;
      next.set_stage(stage);
      next.set_stage_index(stage_index);
      next.set_stage_fraction(fraction);
      next.set_message(message);
      Change ch;
      ch.kind = kind;
      if (h) ch.fence_entry = h->claim.token;
      if (commit(*c, id, *snap, next, ch) != 0) return;
    }
  } catch (const std::exception& e) {
    // Progress is advisory: a job keeps running through a Redis outage.
    if (rate.due()) job_logger(id)->warn("progress not stored: {}", e.what());
  }
}

bool RedisJobStore::finish_job(RedisClient& c, const std::string& id, JobState state,
                               const JobError& error, const RemeshResult* result,
                               const std::string& fence_entry) {
  for (int round = 0; round < 16; ++round) {
    auto snap = read(c, id);
    if (!snap || is_terminal(snap->job.state())) return false;
    Job next = snap->job;
    next.set_state(state);
    auto wall = TimeUtil::GetCurrentTime();
    *next.mutable_end_time() = wall;
    *next.mutable_expire_time() = wall + TimeUtil::SecondsToDuration(options_.result_ttl.count());
    if (state == wavequad::v1::JOB_STATE_SUCCEEDED)
      next.clear_error();
    else
      *next.mutable_error() = error;
    Change ch;
    ch.mode = Mode::kFinish;
    ch.kind = JobEvent::KIND_FINISHED;
    ch.result = state == wavequad::v1::JOB_STATE_SUCCEEDED ? result : nullptr;
    ch.fence_entry = fence_entry;
    int r = commit(c, id, *snap, next, ch);
    if (r == 1) return true;
    if (r != 0) return false;
  }
  return false;
}

bool RedisJobStore::finish(const std::string& id, JobState state, const JobError& error,
                           const RemeshResult* result) {
  auto h = held(id);
  std::string fence = h ? h->claim.token : std::string();
  return retrying("storing a job's outcome", [&](RedisClient& c) {
    return finish_job(c, id, state, error, result, fence);
  });
}

std::unique_ptr<Subscription> RedisJobStore::watch_cancel(const std::string& id,
                                                          std::function<void()> on_cancel) {
  auto w = std::make_shared<CancelWatcher>();
  w->job_id = id;
  w->on_cancel = std::move(on_cancel);
  {
    std::lock_guard<std::mutex> g(cancel_mu_);
    cancel_watchers_.insert(w);
    if (!cancel_thread_.joinable()) cancel_thread_ = std::thread([this] { cancel_loop(); });
  }
  cancel_cv_.notify_all();
  return std::make_unique<SetSubscription<CancelWatcher>>(w, &cancel_mu_, &cancel_watchers_);
}

// Polls the cancel flags of the jobs this process runs, in one pipelined
// round trip, and fires the watchers of flagged jobs and of jobs whose queue
// entry another worker took over.
void RedisJobStore::cancel_loop() {
  RedisClient c(endpoint_, options_.client);
  while (!stopping_) {
    std::vector<std::shared_ptr<CancelWatcher>> ws;
    {
      std::unique_lock<std::mutex> lock(cancel_mu_);
      cancel_cv_.wait_for(lock, options_.cancel_poll_interval, [&] { return stopping_.load(); });
      if (stopping_) return;
      ws.assign(cancel_watchers_.begin(), cancel_watchers_.end());
    }
    if (ws.empty()) continue;
    std::vector<std::string> keys;
    for (auto& w : ws) keys.push_back(job_key(w->job_id));
    std::vector<std::vector<std::string_view>> cmds;
    for (auto& k : keys) cmds.push_back({"HGET", k, "cancel"});
    std::vector<RedisReply> flags;
    try {
      flags = c.pipeline(cmds);
    } catch (const RedisUnavailable&) {
      continue;  // the job keeps running; the next poll retries
    }
    for (size_t i = 0; i < ws.size(); ++i) {
      RedisValue v = flags[i].value();
      bool cancel = v.is_string() && v.str() == "1";
      auto h = held(ws[i]->job_id);
      if (h && h->lost) cancel = true;
      if (cancel) ws[i]->fire();
    }
  }
}

// ---- JobQueue --------------------------------------------------------------

bool RedisJobStore::enqueue(const std::string& job_id) {
  if (closed_) return false;
  return api([&](RedisClient& c) {
    ensure_group(c);
    std::string depth = std::to_string(options_.queue_depth);
    try {
      return c.eval(kEnqueueScript, {queue_key()}, {options_.group, job_id, depth}).value().integer() == 1;
    } catch (const RedisCommandError& e) {
      if (std::string(e.what()).find("NOGROUP") == std::string::npos) throw;
      group_ready_ = false;  // Redis lost its data: make the group again
      ensure_group(c);
      return c.eval(kEnqueueScript, {queue_key()}, {options_.group, job_id, depth}).value().integer() == 1;
    }
  });
}

std::optional<Claim> RedisJobStore::take(RedisClient& c, const std::string& entry_id,
                                         const std::string& job_id, uint32_t deliveries) {
  auto drop = [&] { c.eval(kAckScript, {queue_key()}, {options_.group, entry_id, options_.consumer}); };
  if (job_id.empty()) {
    drop();
    return std::nullopt;
  }
  auto snap = read(c, job_id);
  if (!snap || is_terminal(snap->job.state())) {
    drop();  // finished (or expired) already: a late redelivery
    return std::nullopt;
  }
  if (deliveries > options_.max_deliveries) {
    JobError err;
    err.set_code(13);  // INTERNAL
    err.set_message("poison job: delivered " + std::to_string(deliveries) + " times, and each of the " +
                    std::to_string(options_.max_deliveries) +
                    " workers that ran it crashed or stopped renewing its claim (last: " +
                    (snap->owner.empty() ? std::string("unknown") : snap->owner) +
                    "); not retried (limit: max deliveries " + std::to_string(options_.max_deliveries) + ")");
    bool failed = finish_job(c, job_id, wavequad::v1::JOB_STATE_FAILED, err, nullptr, entry_id);
    job_logger(job_id)->error("{}", failed ? err.message() : "poison job already finished elsewhere");
    drop();
    return std::nullopt;
  }
  Claim claim;
  claim.job_id = job_id;
  claim.token = entry_id;
  claim.deliveries = deliveries;
  std::lock_guard<std::mutex> g(held_mu_);
  held_[job_id] = Held{claim, Clock::now(), false};
  return claim;
}

std::optional<Claim> RedisJobStore::dequeue(std::chrono::milliseconds wait) {
  static RateLimited rate(std::chrono::seconds(5));
  auto until = Clock::now() + wait;
  Backoff backoff(options_.backoff);
  while (!closed_) {
    try {
      auto c = pool_.lease();
      ensure_group(*c);
      // Entries other workers left idle first: they are the oldest work.
      bool reclaim = false;
      std::string cursor;
      {
        std::lock_guard<std::mutex> g(held_mu_);
        if (Clock::now() - last_reclaim_ >= options_.reclaim_interval) {
          last_reclaim_ = Clock::now();
          reclaim = true;
          cursor = reclaim_cursor_;
        }
      }
      if (reclaim) {
        AutoClaim ac = stream_autoclaim(*c, queue_key(), options_.group, options_.consumer,
                                        options_.claim_idle_timeout, cursor, 1);
        {
          std::lock_guard<std::mutex> g(held_mu_);
          reclaim_cursor_ = ac.next_cursor;
          // A scan that found something goes on from there at once.
          if (!ac.entries.empty()) last_reclaim_ = {};
        }
        for (const auto& gone : ac.deleted_ids)
          c->eval(kAckScript, {queue_key()}, {options_.group, gone, options_.consumer});
        for (const auto& e : ac.entries) {
          auto p = stream_pending_entry(*c, queue_key(), options_.group, e.id);
          uint32_t deliveries = p ? p->deliveries : 2;
          job_logger(e.field("job").value_or("-"))
              ->warn("reclaimed queue entry {} (delivery {})", e.id, deliveries);
          if (auto claim = take(*c, e.id, e.field("job").value_or(""), deliveries)) return claim;
        }
      }
      auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now());
      if (left.count() <= 0) return std::nullopt;
      auto block = std::min(left, std::chrono::milliseconds(1000));
      for (const auto& e : stream_read_group(*c, queue_key(), options_.group, options_.consumer, 1, block))
        if (auto claim = take(*c, e.id, e.field("job").value_or(""), 1)) return claim;
      if (Clock::now() >= until) return std::nullopt;
    } catch (const RedisUnavailable& e) {
      if (rate.due()) server_logger()->warn("queue unavailable: {}; retrying", e.what());
      auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now());
      if (left.count() <= 0) return std::nullopt;
      std::this_thread::sleep_for(std::min(left, backoff.next()));
    } catch (const RedisCommandError& e) {
      if (std::string(e.what()).find("NOGROUP") != std::string::npos) {
        group_ready_ = false;
        continue;
      }
      throw StoreUnavailable(std::string("the queue refused a command: ") + e.what());
    }
  }
  return std::nullopt;
}

void RedisJobStore::keep_alive(const Claim& claim) {
  auto h = held(claim.job_id);
  if (!h || h->lost) return;
  if (options_.max_claim_hold.count() > 0 && Clock::now() - h->since > options_.max_claim_hold) {
    static RateLimited rate(std::chrono::seconds(30));
    if (rate.due())
      job_logger(claim.job_id)->error("held past the claim limit ({} ms): no longer renewing its claim",
                                      options_.max_claim_hold.count());
    return;
  }
  api([&](RedisClient& c) {
    auto owned = stream_keep_claims(c, queue_key(), options_.group, options_.consumer, {claim.token});
    if (!owned.empty()) return 0;
    auto p = stream_pending_entry(c, queue_key(), options_.group, claim.token);
    if (p && p->consumer != options_.consumer) {
      job_logger(claim.job_id)->warn("{} took the job over; stopping this run", p->consumer);
      std::lock_guard<std::mutex> g(held_mu_);
      auto it = held_.find(claim.job_id);
      if (it != held_.end()) it->second.lost = true;
    }
    return 0;
  });
}

void RedisJobStore::ack(const Claim& claim) {
  retrying("acknowledging a queue entry", [&](RedisClient& c) {
    c.eval(kAckScript, {queue_key()}, {options_.group, claim.token, options_.consumer});
    return 0;
  });
  std::lock_guard<std::mutex> g(held_mu_);
  auto it = held_.find(claim.job_id);
  if (it != held_.end() && it->second.claim.token == claim.token) held_.erase(it);
}

size_t RedisJobStore::depth() {
  return api([&](RedisClient& c) {
    ensure_group(c);
    long long len = stream_length(c, queue_key());
    long long pending = stream_pending_count(c, queue_key(), options_.group);
    return static_cast<size_t>(std::max(0LL, len - pending));
  });
}

std::vector<std::string> RedisJobStore::close() {
  closed_ = true;
  return {};  // entries stay in the stream: other workers take them
}

std::shared_ptr<RedisJobStore> make_redis_backend(const ServerOptions& o) {
  RedisQueueOptions ro;
  ro.queue_depth = o.queue_depth;
  ro.result_ttl = std::chrono::seconds(o.result_ttl_s);
  ro.claim_idle_timeout = std::chrono::seconds(o.queue_claim_timeout_s);
  ro.max_deliveries = o.queue_max_deliveries;
  // A job the pipeline could not stop at its deadline stops being renewed a
  // grace period later, so it reruns elsewhere and, hanging every time, ends
  // as a poison job instead of holding a worker forever.
  if (o.job_timeout_s > 0) ro.max_claim_hold = std::chrono::seconds(o.job_timeout_s + o.shutdown_grace_s + 60);
  ro.stage_count = static_cast<int>(kStages.size());
  // gRPC threads and workers each hold a connection while they talk to Redis.
  ro.connections = static_cast<size_t>(std::max(8, 2 * o.workers + 8));
  return std::make_shared<RedisJobStore>(parse_redis_url(o.queue), ro);
}

}  // namespace wq::server
