#pragma once
// Server logs: spdlog with the job id on every line (the logger's name is the
// job id, "-" for lines about no job), as text for terminals or one JSON
// object per line for containers.
#include <memory>
#include <string>

#include <spdlog/logger.h>

namespace wq::server {

enum class LogFormat { Text, Json };

// Sets the shared sink (stderr) and its format. Call once before serving;
// later calls change the format of every logger made since.
void setup_logging(LogFormat format, const std::string& level = "info");

// The logger for lines about no particular job.
std::shared_ptr<spdlog::logger> server_logger();
// A logger whose every line carries the job id. Cheap; not registered.
std::shared_ptr<spdlog::logger> job_logger(const std::string& job_id);

}  // namespace wq::server
