#include "server/redis_client.h"

#include <hiredis/hiredis.h>
#include <sys/time.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>

namespace wq::server {

namespace {

timeval to_timeval(std::chrono::milliseconds ms) {
  timeval tv{};
  tv.tv_sec = static_cast<time_t>(ms.count() / 1000);
  tv.tv_usec = static_cast<suseconds_t>((ms.count() % 1000) * 1000);
  return tv;
}

bool parse_int(std::string_view s, long long& out) {
  if (s.empty()) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size();
}

// SHA1 of a script is what EVALSHA needs; Redis computes it for us on SCRIPT
// LOAD, so the client caches the answer per script text.
struct ScriptCacheEntry {
  std::string text;
  std::string sha;
};

}  // namespace

std::string RedisEndpoint::url() const {
  return "redis://" + host + ":" + std::to_string(port) + "/" + std::to_string(db);
}

RedisEndpoint parse_redis_url(const std::string& url) {
  const std::string scheme = "redis://";
  if (url.compare(0, scheme.size(), scheme) != 0)
    throw std::invalid_argument("queue URL '" + url + "' must start with redis://");
  std::string rest = url.substr(scheme.size());
  RedisEndpoint ep;
  std::string hostport = rest;
  if (auto slash = rest.find('/'); slash != std::string::npos) {
    hostport = rest.substr(0, slash);
    std::string db = rest.substr(slash + 1);
    if (!db.empty()) {
      long long v = 0;
      if (!parse_int(db, v) || v < 0 || v > 15)
        throw std::invalid_argument("queue URL '" + url + "': database '" + db +
                                    "' is not a number in 0..15");
      ep.db = static_cast<int>(v);
    }
  }
  if (hostport.find('@') != std::string::npos)
    throw std::invalid_argument("queue URL '" + url +
                                "': credentials in the URL are not supported");
  std::string port;
  if (!hostport.empty() && hostport.front() == '[') {  // [ipv6]:port
    auto close = hostport.find(']');
    if (close == std::string::npos)
      throw std::invalid_argument("queue URL '" + url + "': unterminated [IPv6] host");
    ep.host = hostport.substr(1, close - 1);
    if (close + 1 < hostport.size()) {
      if (hostport[close + 1] != ':')
        throw std::invalid_argument("queue URL '" + url + "': expected ':' after ']'");
      port = hostport.substr(close + 2);
    }
  } else if (auto colon = hostport.rfind(':'); colon != std::string::npos) {
    ep.host = hostport.substr(0, colon);
    port = hostport.substr(colon + 1);
  } else {
    ep.host = hostport;
  }
  if (ep.host.empty()) throw std::invalid_argument("queue URL '" + url + "' has no host");
  if (!port.empty()) {
    long long v = 0;
    if (!parse_int(port, v) || v < 1 || v > 65535)
      throw std::invalid_argument("queue URL '" + url + "': port '" + port +
                                  "' is not a number in 1..65535");
    ep.port = static_cast<int>(v);
  }
  return ep;
}

// ---- replies ---------------------------------------------------------------

bool RedisValue::is_nil() const { return !r_ || r_->type == REDIS_REPLY_NIL; }
bool RedisValue::is_error() const { return r_ && r_->type == REDIS_REPLY_ERROR; }
bool RedisValue::is_string() const {
  return r_ && (r_->type == REDIS_REPLY_STRING || r_->type == REDIS_REPLY_STATUS);
}
bool RedisValue::is_integer() const { return r_ && r_->type == REDIS_REPLY_INTEGER; }
bool RedisValue::is_array() const { return r_ && r_->type == REDIS_REPLY_ARRAY; }

std::string_view RedisValue::str() const {
  if (!r_ || (r_->type != REDIS_REPLY_STRING && r_->type != REDIS_REPLY_STATUS &&
              r_->type != REDIS_REPLY_ERROR))
    throw RedisCommandError("expected a string reply from Redis, got reply type " +
                            std::to_string(r_ ? r_->type : REDIS_REPLY_NIL));
  return std::string_view(r_->str, r_->len);
}

long long RedisValue::integer() const {
  if (r_ && r_->type == REDIS_REPLY_INTEGER) return r_->integer;
  if (r_ && r_->type == REDIS_REPLY_STRING) {
    long long v = 0;
    if (parse_int(std::string_view(r_->str, r_->len), v)) return v;
  }
  throw RedisCommandError("expected an integer reply from Redis, got reply type " +
                          std::to_string(r_ ? r_->type : REDIS_REPLY_NIL));
}

size_t RedisValue::size() const { return is_array() ? r_->elements : 0; }

RedisValue RedisValue::operator[](size_t i) const {
  if (!is_array() || i >= r_->elements)
    throw RedisCommandError("Redis reply has no element " + std::to_string(i));
  return RedisValue(r_->element[i]);
}

std::optional<std::string> RedisValue::field(std::string_view name) const {
  for (size_t i = 0; i + 1 < size(); i += 2) {
    RedisValue k = (*this)[i];
    if (k.is_string() && k.str() == name) {
      RedisValue v = (*this)[i + 1];
      if (v.is_nil()) return std::nullopt;
      return v.string();
    }
  }
  return std::nullopt;
}

RedisReply::RedisReply(redisReply* r) : r_(r) {}
void RedisReply::Free::operator()(redisReply* r) const { freeReplyObject(r); }

const RedisReply& RedisReply::check() const {
  if (!is_error()) return *this;
  std::string msg = value().string();
  // A restarting server answers LOADING until its AOF is replayed: that is
  // an outage to wait out, not a refused command.
  for (const char* transient : {"LOADING", "MASTERDOWN", "TRYAGAIN"})
    if (msg.rfind(transient, 0) == 0) throw RedisUnavailable("Redis: " + msg);
  throw RedisCommandError("Redis: " + msg);
  return *this;
}

// ---- client ----------------------------------------------------------------

RedisClient::RedisClient(RedisEndpoint endpoint, RedisClientOptions options)
    : endpoint_(std::move(endpoint)), options_(options) {}

RedisClient::~RedisClient() { disconnect(); }

void RedisClient::disconnect() {
  if (ctx_) redisFree(ctx_);
  ctx_ = nullptr;
}

void RedisClient::fail(const std::string& what) {
  // A connection the server closed (it restarted, or dropped idle clients)
  // fails with EOF or a reset; a timeout or a refused connect does not.
  stale_ = ctx_ && (ctx_->err == REDIS_ERR_EOF ||
                    (ctx_->err == REDIS_ERR_IO && (errno == ECONNRESET || errno == EPIPE)));
  std::string msg = "Redis at " + endpoint_.host + ":" + std::to_string(endpoint_.port) +
                    " unavailable: " + what;
  if (ctx_ && ctx_->err) msg += std::string(" (") + ctx_->errstr + ")";
  disconnect();
  throw RedisUnavailable(msg);
}

void RedisClient::connect() {
  if (ctx_) return;
  ctx_ = redisConnectWithTimeout(endpoint_.host.c_str(), endpoint_.port,
                                 to_timeval(options_.connect_timeout));
  if (!ctx_) fail("cannot allocate a connection");
  if (ctx_->err) fail("connect failed");
  redisEnableKeepAlive(ctx_);
  set_socket_timeout(options_.command_timeout);
  if (endpoint_.db != 0) {
    std::string db = std::to_string(endpoint_.db);
    append({"SELECT", db});
    RedisReply r = read_reply();
    if (r.is_error()) {
      std::string msg = "SELECT " + db + " refused: " + r.value().string();
      disconnect();
      throw RedisCommandError(msg);
    }
  }
}

void RedisClient::set_socket_timeout(std::chrono::milliseconds t) {
  if (redisSetTimeout(ctx_, to_timeval(t)) != REDIS_OK) fail("cannot set the socket timeout");
}

void RedisClient::append(const std::vector<std::string_view>& args) {
  std::vector<const char*> argv(args.size());
  std::vector<size_t> argvlen(args.size());
  for (size_t i = 0; i < args.size(); ++i) {
    argv[i] = args[i].data();
    argvlen[i] = args[i].size();
  }
  if (redisAppendCommandArgv(ctx_, static_cast<int>(args.size()), argv.data(),
                             argvlen.data()) != REDIS_OK)
    fail("cannot queue a command");
}

RedisReply RedisClient::read_reply() {
  void* raw = nullptr;
  if (redisGetReply(ctx_, &raw) != REDIS_OK || !raw) {
    if (raw) freeReplyObject(raw);
    fail("connection lost while waiting for a reply");
  }
  return RedisReply(static_cast<redisReply*>(raw));
}

template <class F>
auto RedisClient::once_more_if_stale(F&& f) {
  const bool reused = ctx_ != nullptr;
  try {
    return f();
  } catch (const RedisUnavailable&) {
    // A pooled connection that died while idle (Redis restarted) never got
    // the command to a live server: one more try on a new connection.
    if (!reused || !stale_) throw;
    return f();
  }
}

RedisReply RedisClient::command_unchecked(const std::vector<std::string_view>& args) {
  return once_more_if_stale([&] {
    connect();
    append(args);
    return read_reply();
  });
}

RedisReply RedisClient::command(const std::vector<std::string_view>& args) {
  RedisReply r = command_unchecked(args);
  r.check();
  return r;
}

RedisReply RedisClient::blocking_command(const std::vector<std::string_view>& args,
                                         std::chrono::milliseconds block) {
  RedisReply r = once_more_if_stale([&] {
    connect();
    set_socket_timeout(options_.command_timeout + block);
    append(args);
    RedisReply reply = read_reply();
    set_socket_timeout(options_.command_timeout);
    return reply;
  });
  r.check();
  return r;
}

std::vector<RedisReply> RedisClient::pipeline(
    const std::vector<std::vector<std::string_view>>& commands) {
  return once_more_if_stale([&] {
    connect();
    for (const auto& c : commands) append(c);
    std::vector<RedisReply> out;
    out.reserve(commands.size());
    for (size_t i = 0; i < commands.size(); ++i) out.push_back(read_reply());
    return out;
  });
}

RedisReply RedisClient::eval(const std::string& script,
                             const std::vector<std::string_view>& keys,
                             const std::vector<std::string_view>& args) {
  // The SHA is computed by Redis once per script and remembered for the life
  // of the process; EVALSHA sends 40 bytes instead of the script text.
  static std::mutex mu;
  static std::vector<ScriptCacheEntry> cache;
  std::string sha;
  {
    std::lock_guard<std::mutex> lock(mu);
    for (const auto& e : cache)
      if (e.text == script) sha = e.sha;
  }
  if (sha.empty()) {
    RedisReply r = command({"SCRIPT", "LOAD", script});
    sha = r.value().string();
    std::lock_guard<std::mutex> lock(mu);
    cache.push_back({script, sha});
  }
  std::string nkeys = std::to_string(keys.size());
  std::vector<std::string_view> argv = {"EVALSHA", sha, nkeys};
  argv.insert(argv.end(), keys.begin(), keys.end());
  argv.insert(argv.end(), args.begin(), args.end());
  RedisReply r = command_unchecked(argv);
  if (r.is_error() && r.value().str().substr(0, 8) == "NOSCRIPT") {
    // Redis restarted (scripts are not persisted): load again and retry.
    command({"SCRIPT", "LOAD", script});
    r = command_unchecked(argv);
  }
  r.check();
  return r;
}

// ---- pool ------------------------------------------------------------------

RedisPool::RedisPool(RedisEndpoint endpoint, size_t size, RedisClientOptions options)
    : endpoint_(std::move(endpoint)), options_(options) {
  for (size_t i = 0; i < std::max<size_t>(size, 1); ++i)
    idle_.push_back(std::make_unique<RedisClient>(endpoint_, options_));
}

RedisPool::Lease RedisPool::lease() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] { return !idle_.empty(); });
  auto c = std::move(idle_.back());
  idle_.pop_back();
  return Lease(this, std::move(c));
}

RedisPool::Lease::~Lease() {
  if (!c_ || !pool_) return;
  std::lock_guard<std::mutex> lock(pool_->mu_);
  pool_->idle_.push_back(std::move(c_));
  pool_->cv_.notify_one();
}

// ---- backoff ---------------------------------------------------------------

Backoff::Backoff(BackoffOptions options)
    : options_(options),
      current_ms_(static_cast<double>(options.initial.count())),
      rng_(std::random_device{}()) {}

std::chrono::milliseconds Backoff::next() {
  ++attempts_;
  double cap = std::min(current_ms_, static_cast<double>(options_.max.count()));
  current_ms_ = std::min(current_ms_ * options_.multiplier,
                         static_cast<double>(options_.max.count()));
  // Full jitter keeps many workers from reconnecting in lockstep; the floor of
  // half the cap keeps the wait meaningful.
  std::uniform_real_distribution<double> d(cap / 2, cap);
  return std::chrono::milliseconds(static_cast<long long>(d(rng_)));
}

void Backoff::reset() {
  attempts_ = 0;
  current_ms_ = static_cast<double>(options_.initial.count());
}

}  // namespace wq::server
