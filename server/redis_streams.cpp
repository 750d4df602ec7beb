#include "server/redis_streams.h"

namespace wq::server {

std::optional<std::string> StreamEntry::field(const std::string& name) const {
  for (const auto& [k, v] : fields)
    if (k == name) return v;
  return std::nullopt;
}

std::vector<StreamEntry> parse_stream_entries(RedisValue v) {
  std::vector<StreamEntry> out;
  for (size_t i = 0; i < v.size(); ++i) {
    RedisValue e = v[i];
    if (!e.is_array() || e.size() < 1) continue;
    StreamEntry entry;
    entry.id = e[0].string();
    if (e.size() > 1 && e[1].is_array()) {
      RedisValue f = e[1];
      for (size_t j = 0; j + 1 < f.size(); j += 2) entry.fields.emplace_back(f[j].string(), f[j + 1].string());
    }
    out.push_back(std::move(entry));
  }
  return out;
}

std::string stream_add(RedisClient& c, const std::string& stream,
                       const std::vector<std::pair<std::string, std::string>>& fields,
                       size_t approx_maxlen, const std::string& id) {
  std::string maxlen = std::to_string(approx_maxlen);
  std::vector<std::string_view> args = {"XADD", stream};
  if (approx_maxlen > 0) {
    args.push_back("MAXLEN");
    args.push_back("~");
    args.push_back(maxlen);
  }
  args.push_back(id);
  for (const auto& [k, v] : fields) {
    args.push_back(k);
    args.push_back(v);
  }
  return c.command(args).value().string();
}

bool stream_create_group(RedisClient& c, const std::string& stream, const std::string& group) {
  RedisReply r = c.command_unchecked({"XGROUP", "CREATE", stream, group, "0", "MKSTREAM"});
  if (r.is_error()) {
    if (r.value().str().substr(0, 9) == "BUSYGROUP") return false;
    r.check();
  }
  return true;
}

std::vector<StreamEntry> stream_read_group(RedisClient& c, const std::string& stream,
                                           const std::string& group, const std::string& consumer,
                                           size_t count, std::chrono::milliseconds block) {
  std::string n = std::to_string(count);
  std::string b = std::to_string(block.count());
  std::vector<std::string_view> args = {"XREADGROUP", "GROUP", group, consumer, "COUNT", n};
  // BLOCK 0 would wait forever; no BLOCK returns at once.
  if (block.count() > 0) {
    args.push_back("BLOCK");
    args.push_back(b);
  }
  args.insert(args.end(), {"STREAMS", stream, ">"});
  RedisReply r = c.blocking_command(args, block);
  RedisValue v = r.value();
  if (v.is_nil() || v.size() == 0) return {};
  return parse_stream_entries(v[0][1]);
}

long long stream_ack_delete(RedisClient& c, const std::string& stream, const std::string& group,
                            const std::string& id) {
  auto replies = c.pipeline({{"XACK", stream, group, id}, {"XDEL", stream, id}});
  replies[0].check();
  replies[1].check();
  return replies[0].value().integer();
}

AutoClaim stream_autoclaim(RedisClient& c, const std::string& stream, const std::string& group,
                           const std::string& consumer, std::chrono::milliseconds min_idle,
                           const std::string& cursor, size_t count) {
  std::string idle = std::to_string(min_idle.count());
  std::string n = std::to_string(count);
  RedisReply r =
      c.command({"XAUTOCLAIM", stream, group, consumer, idle, cursor, "COUNT", n});
  RedisValue v = r.value();
  AutoClaim out;
  out.next_cursor = v[0].string();
  out.entries = parse_stream_entries(v[1]);
  if (v.size() > 2)
    for (size_t i = 0; i < v[2].size(); ++i) out.deleted_ids.push_back(v[2][i].string());
  return out;
}

std::optional<PendingEntry> stream_pending_entry(RedisClient& c, const std::string& stream,
                                                 const std::string& group, const std::string& id) {
  RedisReply r = c.command({"XPENDING", stream, group, id, id, "1"});
  RedisValue v = r.value();
  if (v.size() == 0) return std::nullopt;
  RedisValue e = v[0];
  PendingEntry p;
  p.id = e[0].string();
  p.consumer = e[1].string();
  p.idle = std::chrono::milliseconds(e[2].integer());
  p.deliveries = static_cast<uint32_t>(e[3].integer());
  return p;
}

long long stream_pending_count(RedisClient& c, const std::string& stream, const std::string& group) {
  RedisReply r = c.command_unchecked({"XPENDING", stream, group});
  if (r.is_error()) return 0;  // no group yet: nothing pending
  RedisValue v = r.value();
  return v.size() > 0 ? v[0].integer() : 0;
}

namespace {
// Only refresh what this consumer still owns: a plain XCLAIM would take an
// entry back from the worker that legitimately reclaimed it.
const char* kKeepClaimsScript = R"lua(
local owned = {}
for i, id in ipairs(ARGV) do
  if i > 1 then
    local p = redis.call('XPENDING', KEYS[1], KEYS[2], id, id, 1)
    if #p == 1 and p[1][2] == ARGV[1] then
      redis.call('XCLAIM', KEYS[1], KEYS[2], ARGV[1], 0, id, 'JUSTID')
      owned[#owned + 1] = id
    end
  end
end
return owned
)lua";
}  // namespace

std::vector<std::string> stream_keep_claims(RedisClient& c, const std::string& stream,
                                            const std::string& group, const std::string& consumer,
                                            const std::vector<std::string>& ids) {
  if (ids.empty()) return {};
  std::vector<std::string_view> args = {consumer};
  for (const auto& id : ids) args.push_back(id);
  RedisReply r = c.eval(kKeepClaimsScript, {stream, group}, args);
  std::vector<std::string> owned;
  for (size_t i = 0; i < r.value().size(); ++i) owned.push_back(r.value()[i].string());
  return owned;
}

std::vector<StreamEntry> stream_range(RedisClient& c, const std::string& stream,
                                      const std::string& start, const std::string& end,
                                      size_t count) {
  std::string n = std::to_string(count);
  RedisReply r = c.command({"XRANGE", stream, start, end, "COUNT", n});
  return parse_stream_entries(r.value());
}

std::vector<std::pair<std::string, std::vector<StreamEntry>>> stream_read(
    RedisClient& c, const std::vector<std::pair<std::string, std::string>>& streams_after,
    size_t count, std::chrono::milliseconds block) {
  std::vector<std::pair<std::string, std::vector<StreamEntry>>> out;
  if (streams_after.empty()) return out;
  std::string n = std::to_string(count);
  std::string b = std::to_string(block.count());
  std::vector<std::string_view> args = {"XREAD", "COUNT", n};
  if (block.count() > 0) {
    args.push_back("BLOCK");
    args.push_back(b);
  }
  args.push_back("STREAMS");
  for (const auto& s : streams_after) args.push_back(s.first);
  for (const auto& s : streams_after) args.push_back(s.second);
  RedisReply r = c.blocking_command(args, block);
  RedisValue v = r.value();
  for (size_t i = 0; i < v.size(); ++i)
    out.emplace_back(v[i][0].string(), parse_stream_entries(v[i][1]));
  return out;
}

long long stream_length(RedisClient& c, const std::string& stream) {
  return c.command({"XLEN", stream}).value().integer();
}

}  // namespace wq::server
