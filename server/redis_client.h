#pragma once
// A small synchronous Redis client over hiredis: connect with timeouts,
// reconnect on the next call after a broken connection, pipelining, and
// replies owned by RAII handles. One RedisClient is one connection and is not
// thread-safe; RedisPool hands connections to threads.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

struct redisContext;
struct redisReply;

namespace wq::server {

// Where the queue lives: redis://HOST[:PORT][/DB].
struct RedisEndpoint {
  std::string host = "127.0.0.1";
  int port = 6379;
  int db = 0;
  std::string url() const;
};

// Parses redis://HOST[:PORT][/DB]; throws std::invalid_argument saying what is
// wrong with the URL.
RedisEndpoint parse_redis_url(const std::string& url);

// Redis cannot be reached, or the connection broke mid-command (timeout,
// reset, refused). Callers answer UNAVAILABLE or retry with backoff.
class RedisUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Redis answered with an error reply (wrong type, unknown group, script error).
class RedisCommandError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A non-owning view of one reply or one element of an array reply.
class RedisValue {
 public:
  explicit RedisValue(const redisReply* r) : r_(r) {}
  bool is_nil() const;
  bool is_error() const;
  bool is_string() const;  // bulk or status string
  bool is_integer() const;
  bool is_array() const;
  // The string of a bulk/status/error reply; throws RedisCommandError otherwise.
  std::string_view str() const;
  std::string string() const { return std::string(str()); }
  // An integer reply, or a bulk string holding a decimal integer.
  long long integer() const;
  size_t size() const;  // elements of an array; 0 for nil
  RedisValue operator[](size_t i) const;
  // For an array of alternating field/value strings (HGETALL, stream
  // entries): the value after `field`, or nullopt.
  std::optional<std::string> field(std::string_view name) const;

 private:
  const redisReply* r_;
};

// Owns a reply tree; frees it on destruction.
class RedisReply {
 public:
  RedisReply() = default;
  explicit RedisReply(redisReply* r);
  RedisValue value() const { return RedisValue(r_.get()); }
  bool is_error() const { return value().is_error(); }
  // Throws RedisCommandError when this is an error reply (RedisUnavailable
  // for LOADING and other transient ones); returns *this.
  const RedisReply& check() const;

 private:
  struct Free {
    void operator()(redisReply* r) const;
  };
  std::unique_ptr<redisReply, Free> r_;
};

struct RedisClientOptions {
  std::chrono::milliseconds connect_timeout{2000};
  // Upper bound for one round trip; blocking reads (XREADGROUP BLOCK) add
  // their block time to it.
  std::chrono::milliseconds command_timeout{5000};
};

// One connection. Every call connects first when there is no live connection,
// and a call on a connection the server closed meanwhile (a Redis restart) is
// sent once more on a new one. An I/O failure throws RedisUnavailable and
// drops the connection.
class RedisClient {
 public:
  RedisClient(RedisEndpoint endpoint, RedisClientOptions options = {});
  ~RedisClient();
  RedisClient(const RedisClient&) = delete;
  RedisClient& operator=(const RedisClient&) = delete;

  // Runs one command. Throws RedisUnavailable on connection failure and
  // RedisCommandError on an error reply.
  RedisReply command(const std::vector<std::string_view>& args);
  // Like command() but returns error replies instead of throwing.
  RedisReply command_unchecked(const std::vector<std::string_view>& args);
  // Sends every command before reading any reply (one round trip). Error
  // replies are returned in place; only connection failures throw.
  std::vector<RedisReply> pipeline(const std::vector<std::vector<std::string_view>>& commands);

  // A command that may block on the server for up to `block` (XREADGROUP
  // BLOCK, XREAD BLOCK): the socket timeout is raised for this call.
  RedisReply blocking_command(const std::vector<std::string_view>& args,
                              std::chrono::milliseconds block);

  // Runs a Lua script by EVALSHA, loading it on NOSCRIPT (after a restart the
  // script cache is empty).
  RedisReply eval(const std::string& script, const std::vector<std::string_view>& keys,
                  const std::vector<std::string_view>& args);

  bool connected() const { return ctx_ != nullptr; }
  // Connects now (no-op when connected); throws RedisUnavailable.
  void connect();
  void disconnect();
  const RedisEndpoint& endpoint() const { return endpoint_; }

 private:
  void append(const std::vector<std::string_view>& args);
  RedisReply read_reply();
  void set_socket_timeout(std::chrono::milliseconds t);
  [[noreturn]] void fail(const std::string& what);
  template <class F>
  auto once_more_if_stale(F&& f);

  RedisEndpoint endpoint_;
  RedisClientOptions options_;
  redisContext* ctx_ = nullptr;
  bool stale_ = false;  // the last failure was a connection the server had closed
};

// A fixed number of connections shared by threads (the gRPC threads of an API
// pod). lease() blocks while all are in use.
class RedisPool {
 public:
  RedisPool(RedisEndpoint endpoint, size_t size, RedisClientOptions options = {});

  class Lease {
   public:
    Lease(RedisPool* pool, std::unique_ptr<RedisClient> c) : pool_(pool), c_(std::move(c)) {}
    Lease(Lease&&) = default;
    ~Lease();
    RedisClient* operator->() const { return c_.get(); }
    RedisClient& operator*() const { return *c_; }

   private:
    RedisPool* pool_;
    std::unique_ptr<RedisClient> c_;
  };
  Lease lease();
  const RedisEndpoint& endpoint() const { return endpoint_; }

 private:
  RedisEndpoint endpoint_;
  RedisClientOptions options_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<std::unique_ptr<RedisClient>> idle_;
};

// Exponential backoff with full jitter for retry loops (workers waiting for
// Redis to come back).
struct BackoffOptions {
  std::chrono::milliseconds initial{50};
  std::chrono::milliseconds max{5000};
  double multiplier = 2.0;
};

class Backoff {
 public:
  explicit Backoff(BackoffOptions options = {});
  // The delay to wait before the next attempt; grows until max.
  std::chrono::milliseconds next();
  void reset();
  int attempts() const { return attempts_; }

 private:
  BackoffOptions options_;
  double current_ms_;
  int attempts_ = 0;
  std::mt19937_64 rng_;
};

}  // namespace wq::server
