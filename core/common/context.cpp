#include "core/common/context.h"

#include <spdlog/sinks/null_sink.h>

#include "core/common/errors.h"

namespace wq {

namespace {
std::shared_ptr<spdlog::logger> null_logger() {
  static auto logger = std::make_shared<spdlog::logger>(
      "wavequad-null", std::make_shared<spdlog::sinks::null_sink_mt>());
  return logger;
}
}  // namespace

StageContext::StageContext()
    : token_(std::make_shared<CancelToken>()), logger_(null_logger()) {}

StageContext::StageContext(ProgressSink sink, std::shared_ptr<CancelToken> token,
                           std::shared_ptr<spdlog::logger> logger)
    : sink_(std::move(sink)),
      token_(token ? std::move(token) : std::make_shared<CancelToken>()),
      logger_(logger ? std::move(logger) : null_logger()) {}

void StageContext::begin_stage(const std::string& stage) {
  stage_ = stage;
  progress(0.0, "start");
}

void StageContext::progress(double fraction, const std::string& message) {
  if (sink_) sink_(Progress{stage_, fraction, message});
}

void StageContext::check_cancelled() const {
  if (token_->cancelled()) throw Cancelled("cancelled during stage '" + stage_ + "'");
  if (token_->expired()) throw DeadlineExceeded("deadline exceeded during stage '" + stage_ + "'");
}

}  // namespace wq
