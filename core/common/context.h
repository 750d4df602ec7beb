#pragma once
// What every stage receives besides its data: where to report progress, the
// cancellation token it checks inside its loops, and the logger.
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <spdlog/logger.h>

namespace wq {

// Cancellation shared between the caller and the pipeline. Cheap to poll.
class CancelToken {
 public:
  void cancel() { cancelled_.store(true, std::memory_order_relaxed); }
  bool cancelled() const { return cancelled_.load(std::memory_order_relaxed); }
  void set_deadline(std::chrono::steady_clock::time_point d) { deadline_ = d; }
  bool expired() const {
    return deadline_ && std::chrono::steady_clock::now() > *deadline_;
  }

 private:
  std::atomic<bool> cancelled_{false};
  std::optional<std::chrono::steady_clock::time_point> deadline_;
};

// One progress event: the stage, the fraction done inside it, a short message.
struct Progress {
  std::string stage;
  double fraction = 0.0;
  std::string message;
};

using ProgressSink = std::function<void(const Progress&)>;

class StageContext {
 public:
  StageContext();
  StageContext(ProgressSink sink, std::shared_ptr<CancelToken> token,
               std::shared_ptr<spdlog::logger> logger);

  // Sets the current stage name; later progress() calls report under it.
  void begin_stage(const std::string& stage);
  const std::string& stage() const { return stage_; }
  void progress(double fraction, const std::string& message = {});

  // Throws Cancelled when the token fired or the deadline passed. Call it
  // inside every solver loop.
  void check_cancelled() const;

  spdlog::logger& log() const { return *logger_; }
  const std::shared_ptr<CancelToken>& token() const { return token_; }

 private:
  ProgressSink sink_;
  std::shared_ptr<CancelToken> token_;
  std::shared_ptr<spdlog::logger> logger_;
  std::string stage_;
};

}  // namespace wq
