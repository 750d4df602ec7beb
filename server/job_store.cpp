#include "server/job_store.h"

namespace wq::server {

bool is_terminal(JobState s) {
  return s == wavequad::v1::JOB_STATE_SUCCEEDED || s == wavequad::v1::JOB_STATE_FAILED ||
         s == wavequad::v1::JOB_STATE_CANCELLED;
}

std::optional<std::string> job_id_from_name(const std::string& name) {
  static const std::string prefix = "jobs/";
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
  std::string id = name.substr(prefix.size());
  if (id.size() > 64) return std::nullopt;
  for (char c : id)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || c == '-' || c == '_')) return std::nullopt;
  return id;
}

std::string job_name(const std::string& id) { return "jobs/" + id; }

}  // namespace wq::server
