#include "server/logging.h"

#include <mutex>

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

namespace wq::server {

namespace {

// %Q: the message as a JSON string body (quotes, backslashes and control
// characters escaped), so a message can never break the JSON line.
class JsonEscapedMessage : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&, spdlog::memory_buf_t& dest) override {
    static const char hex[] = "0123456789abcdef";
    for (char c : msg.payload) {
      switch (c) {
        case '"': dest.append(std::string_view("\\\"")); break;
        case '\\': dest.append(std::string_view("\\\\")); break;
        case '\n': dest.append(std::string_view("\\n")); break;
        case '\r': dest.append(std::string_view("\\r")); break;
        case '\t': dest.append(std::string_view("\\t")); break;
        default:
          if (static_cast<unsigned char>(c) < 0x20) {
            const char esc[] = {'\\', 'u', '0', '0', hex[(c >> 4) & 0xf], hex[c & 0xf]};
            dest.append(esc, esc + 6);
          } else {
            dest.push_back(c);
          }
      }
    }
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<JsonEscapedMessage>();
  }
};

struct Logging {
  std::mutex mu;
  spdlog::sink_ptr sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  spdlog::level::level_enum level = spdlog::level::info;
  std::shared_ptr<spdlog::logger> server;
  Logging() {
    apply(LogFormat::Text);
    server = std::make_shared<spdlog::logger>("-", sink);
  }
  void apply(LogFormat f) {
    auto formatter = std::make_unique<spdlog::pattern_formatter>(
        f == LogFormat::Json ? spdlog::pattern_time_type::utc : spdlog::pattern_time_type::local);
    if (f == LogFormat::Json) {
      formatter->add_flag<JsonEscapedMessage>('Q').set_pattern(
          R"({"time":"%Y-%m-%dT%H:%M:%S.%fZ","level":"%l","job":"%n","msg":"%Q"})");
    } else {
      formatter->set_pattern("%Y-%m-%d %H:%M:%S.%e %l [job %n] %v");
    }
    sink->set_formatter(std::move(formatter));
  }
};

Logging& logging() {
  static Logging l;
  return l;
}

}  // namespace

void setup_logging(LogFormat format, const std::string& level) {
  Logging& l = logging();
  std::lock_guard<std::mutex> g(l.mu);
  l.apply(format);
  l.level = spdlog::level::from_str(level);
  l.server->set_level(l.level);
}

std::shared_ptr<spdlog::logger> server_logger() { return logging().server; }

std::shared_ptr<spdlog::logger> job_logger(const std::string& job_id) {
  Logging& l = logging();
  auto logger = std::make_shared<spdlog::logger>(job_id, l.sink);
  logger->set_level(l.level);
  return logger;
}

}  // namespace wq::server
