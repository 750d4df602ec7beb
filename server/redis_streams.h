#pragma once
// Redis Streams and consumer-group primitives the queue backend is made of,
// typed: entries come back as (id, fields), claims as entry ids with their
// delivery counts.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "server/redis_client.h"

namespace wq::server {

struct StreamEntry {
  std::string id;
  std::vector<std::pair<std::string, std::string>> fields;
  std::optional<std::string> field(const std::string& name) const;
};

// Parses an array of [id, [field, value, ...]] (XRANGE, XREADGROUP's per-stream
// list, XAUTOCLAIM's claimed list). Entries whose fields are nil (deleted
// while pending) come back with no fields.
std::vector<StreamEntry> parse_stream_entries(RedisValue v);

// XADD stream [MAXLEN ~ maxlen] id field value ...; returns the entry id.
std::string stream_add(RedisClient& c, const std::string& stream,
                       const std::vector<std::pair<std::string, std::string>>& fields,
                       size_t approx_maxlen = 0, const std::string& id = "*");

// XGROUP CREATE stream group 0 MKSTREAM. Starts at 0 so entries added before
// the group existed are delivered too. Returns false when the group existed.
bool stream_create_group(RedisClient& c, const std::string& stream, const std::string& group);

// XREADGROUP GROUP group consumer COUNT count BLOCK block STREAMS stream >:
// new entries for this consumer, delivered once each. Empty on timeout.
std::vector<StreamEntry> stream_read_group(RedisClient& c, const std::string& stream,
                                           const std::string& group, const std::string& consumer,
                                           size_t count, std::chrono::milliseconds block);

// XACK then XDEL in one round trip: the entry is done, and deleting it keeps
// the stream as long as the work still waiting or running. Returns the number
// acknowledged.
long long stream_ack_delete(RedisClient& c, const std::string& stream, const std::string& group,
                            const std::string& id);

struct AutoClaim {
  std::string next_cursor;  // "0-0" when the scan wrapped around
  std::vector<StreamEntry> entries;
  std::vector<std::string> deleted_ids;  // pending entries whose data was deleted
};
// XAUTOCLAIM stream group consumer min_idle cursor COUNT count: takes over
// entries another consumer held idle for min_idle (it crashed or hangs).
// Each claim adds one to the entry's delivery count.
AutoClaim stream_autoclaim(RedisClient& c, const std::string& stream, const std::string& group,
                           const std::string& consumer, std::chrono::milliseconds min_idle,
                           const std::string& cursor, size_t count);

struct PendingEntry {
  std::string id;
  std::string consumer;
  std::chrono::milliseconds idle{0};
  uint32_t deliveries = 0;
};
// XPENDING stream group id id 1: the entry's owner, idle time and delivery
// count; nullopt when it is not pending (acked, or never delivered).
std::optional<PendingEntry> stream_pending_entry(RedisClient& c, const std::string& stream,
                                                 const std::string& group, const std::string& id);

// Number of entries delivered and not yet acknowledged (XPENDING summary).
long long stream_pending_count(RedisClient& c, const std::string& stream, const std::string& group);

// Resets the idle time of the entries `consumer` still owns, without counting
// a delivery (XCLAIM ... 0 id JUSTID, guarded so an entry another consumer
// took over is not stolen back). Returns the ids still owned; the others were
// claimed by someone else.
std::vector<std::string> stream_keep_claims(RedisClient& c, const std::string& stream,
                                            const std::string& group, const std::string& consumer,
                                            const std::vector<std::string>& ids);

// XRANGE stream start end COUNT count.
std::vector<StreamEntry> stream_range(RedisClient& c, const std::string& stream,
                                      const std::string& start, const std::string& end,
                                      size_t count);

// XREAD COUNT count BLOCK block STREAMS s1 s2 ... id1 id2 ...: entries after the
// given ids, per stream (streams with nothing new are left out).
std::vector<std::pair<std::string, std::vector<StreamEntry>>> stream_read(
    RedisClient& c, const std::vector<std::pair<std::string, std::string>>& streams_after,
    size_t count, std::chrono::milliseconds block);

// XLEN.
long long stream_length(RedisClient& c, const std::string& stream);

}  // namespace wq::server
