// The hiredis wrapper and the stream primitives against a real redis-server.
#include <gtest/gtest.h>

#include <thread>

#include "queue/redis_fixture.h"
#include "server/redis_client.h"
#include "server/redis_streams.h"

using namespace wq::server;
using wq::testing::RedisServerFixture;
using namespace std::chrono_literals;

TEST(RedisUrl, ParsesHostPortAndDatabase) {
  auto a = parse_redis_url("redis://queue.example:6380/3");
  EXPECT_EQ(a.host, "queue.example");
  EXPECT_EQ(a.port, 6380);
  EXPECT_EQ(a.db, 3);
  auto b = parse_redis_url("redis://redis");
  EXPECT_EQ(b.host, "redis");
  EXPECT_EQ(b.port, 6379);
  EXPECT_EQ(b.db, 0);
  auto c = parse_redis_url("redis://[::1]:7000/");
  EXPECT_EQ(c.host, "::1");
  EXPECT_EQ(c.port, 7000);
}

TEST(RedisUrl, RefusesMalformedUrlsWithAReason) {
  for (const char* bad : {"http://x:1", "redis://", "redis://h:0", "redis://h:99999",
                          "redis://h:12ab", "redis://h:1/x", "redis://h:1/16", "redis://u:p@h"}) {
    try {
      parse_redis_url(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
}

TEST(RedisClient, CommandsPipelinesAndErrorReplies) {
  RedisServerFixture redis;
  RedisClient c(redis.endpoint());
  EXPECT_EQ(c.command({"SET", "k", std::string("a\0b", 3)}).value().string(), "OK");
  EXPECT_EQ(c.command({"GET", "k"}).value().string(), std::string("a\0b", 3));  // binary safe
  EXPECT_TRUE(c.command({"GET", "missing"}).value().is_nil());
  auto replies = c.pipeline({{"INCR", "n"}, {"INCR", "n"}, {"LPUSH", "k", "x"}, {"INCR", "n"}});
  ASSERT_EQ(replies.size(), 4u);
  EXPECT_EQ(replies[0].value().integer(), 1);
  EXPECT_EQ(replies[1].value().integer(), 2);
  EXPECT_TRUE(replies[2].is_error());  // WRONGTYPE, in place
  EXPECT_EQ(replies[3].value().integer(), 3);
  EXPECT_THROW(c.command({"LPUSH", "k", "x"}), RedisCommandError);
  EXPECT_TRUE(c.connected());  // an error reply does not drop the connection
}

TEST(RedisClient, SelectsTheDatabaseOfTheUrl) {
  RedisServerFixture redis;
  RedisEndpoint ep = redis.endpoint();
  ep.db = 2;
  RedisClient c2(ep);
  c2.command({"SET", "only-in-2", "1"});
  RedisClient c0(redis.endpoint());
  EXPECT_TRUE(c0.command({"GET", "only-in-2"}).value().is_nil());
  EXPECT_EQ(c2.command({"GET", "only-in-2"}).value().string(), "1");
}

TEST(RedisClient, UnavailableWhileDownAndReconnectsAfterRestart) {
  RedisServerFixture redis;
  RedisClient c(redis.endpoint(), RedisClientOptions{200ms, 1000ms});
  c.command({"SET", "kept", "1"});
  redis.stop();
  EXPECT_THROW(c.command({"GET", "kept"}), RedisUnavailable);
  EXPECT_FALSE(c.connected());
  EXPECT_THROW(c.command({"GET", "kept"}), RedisUnavailable);  // refused, fast
  redis.start();
  EXPECT_EQ(c.command({"GET", "kept"}).value().string(), "1");  // AOF replayed
}

TEST(RedisClient, AConnectionClosedByARestartIsReplacedTransparently) {
  RedisServerFixture redis;
  RedisClient c(redis.endpoint(), RedisClientOptions{200ms, 1000ms});
  c.command({"SET", "kept", "1"});
  redis.restart();
  EXPECT_EQ(c.command({"GET", "kept"}).value().string(), "1");
  redis.restart();
  auto r = c.pipeline({{"INCR", "kept"}, {"INCR", "kept"}});
  EXPECT_EQ(r[1].value().integer(), 3);  // each command ran once
}

TEST(RedisClient, CommandTimeoutIsUnavailable) {
  RedisServerFixture redis;
  RedisClient c(redis.endpoint(), RedisClientOptions{200ms, 300ms});
  RedisClient other(redis.endpoint());
  // DEBUG SLEEP holds the single-threaded server longer than c's timeout.
  std::thread t([&] { other.command({"DEBUG", "SLEEP", "1"}); });
  std::this_thread::sleep_for(50ms);
  auto t0 = std::chrono::steady_clock::now();
  EXPECT_THROW(c.command({"PING"}), RedisUnavailable);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 900ms);
  t.join();
  EXPECT_EQ(c.command({"PING"}).value().string(), "PONG");
}

TEST(RedisClient, EvalReloadsScriptsAfterARestart) {
  RedisServerFixture redis;
  RedisClient c(redis.endpoint(), RedisClientOptions{200ms, 1000ms});
  const std::string script = "return redis.call('INCRBY', KEYS[1], ARGV[1])";
  EXPECT_EQ(c.eval(script, {"x"}, {"5"}).value().integer(), 5);
  redis.restart();  // the script cache is gone, the data is not
  EXPECT_EQ(c.eval(script, {"x"}, {"2"}).value().integer(), 7);
}

TEST(RedisPool, LeasesAreExclusiveAndReturned) {
  RedisServerFixture redis;
  RedisPool pool(redis.endpoint(), 2);
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i)
    threads.emplace_back([&] {
      for (int j = 0; j < 50; ++j) pool.lease()->command({"INCR", "counter"});
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(pool.lease()->command({"GET", "counter"}).value().integer(), 400);
}

TEST(Backoff, GrowsToTheCapWithJitter) {
  Backoff b(BackoffOptions{10ms, 200ms, 2.0});
  std::chrono::milliseconds last{0};
  for (int i = 0; i < 20; ++i) {
    auto d = b.next();
    EXPECT_LE(d, 200ms);
    if (i >= 6) {
      EXPECT_GE(d, 100ms);  // at the cap: between half and all of it
    }
    last = d;
  }
  EXPECT_EQ(b.attempts(), 20);
  b.reset();
  EXPECT_LE(b.next(), 10ms);
}

TEST(RedisStreams, GroupDeliversEachEntryOnceAndAckDeletes) {
  RedisServerFixture redis;
  RedisClient c(redis.endpoint());
  stream_add(c, "q", {{"job", "before-group"}});
  EXPECT_TRUE(stream_create_group(c, "q", "g"));
  EXPECT_FALSE(stream_create_group(c, "q", "g"));
  stream_add(c, "q", {{"job", "after-group"}});
  auto a = stream_read_group(c, "q", "g", "w1", 1, 100ms);
  auto b = stream_read_group(c, "q", "g", "w2", 5, 100ms);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(*a[0].field("job"), "before-group");  // group starts at 0
  EXPECT_EQ(*b[0].field("job"), "after-group");
  EXPECT_TRUE(stream_read_group(c, "q", "g", "w3", 5, 50ms).empty());
  EXPECT_EQ(stream_pending_count(c, "q", "g"), 2);
  auto p = stream_pending_entry(c, "q", "g", a[0].id);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->consumer, "w1");
  EXPECT_EQ(p->deliveries, 1u);
  EXPECT_EQ(stream_ack_delete(c, "q", "g", a[0].id), 1);
  EXPECT_EQ(stream_ack_delete(c, "q", "g", a[0].id), 0);
  EXPECT_FALSE(stream_pending_entry(c, "q", "g", a[0].id));
  EXPECT_EQ(stream_length(c, "q"), 1);
}

TEST(RedisStreams, AutoclaimTakesIdleEntriesAndCountsDeliveries) {
  RedisServerFixture redis;
  RedisClient c(redis.endpoint());
  stream_create_group(c, "q", "g");
  std::string id = stream_add(c, "q", {{"job", "j1"}});
  ASSERT_EQ(stream_read_group(c, "q", "g", "dead", 1, 0ms).size(), 1u);
  // Not idle long enough yet.
  EXPECT_TRUE(stream_autoclaim(c, "q", "g", "alive", 10s, "0-0", 10).entries.empty());
  std::this_thread::sleep_for(120ms);
  auto claim = stream_autoclaim(c, "q", "g", "alive", 100ms, "0-0", 10);
  ASSERT_EQ(claim.entries.size(), 1u);
  EXPECT_EQ(claim.entries[0].id, id);
  EXPECT_EQ(*claim.entries[0].field("job"), "j1");
  auto p = stream_pending_entry(c, "q", "g", id);
  EXPECT_EQ(p->consumer, "alive");
  EXPECT_EQ(p->deliveries, 2u);
}

TEST(RedisStreams, KeepClaimsRefreshesOnlyWhatTheConsumerStillOwns) {
  RedisServerFixture redis;
  RedisClient c(redis.endpoint());
  stream_create_group(c, "q", "g");
  std::string id1 = stream_add(c, "q", {{"job", "1"}});
  std::string id2 = stream_add(c, "q", {{"job", "2"}});
  ASSERT_EQ(stream_read_group(c, "q", "g", "w1", 2, 0ms).size(), 2u);
  std::this_thread::sleep_for(150ms);
  // w2 takes over entry 2 after w1 stalled.
  auto claim = stream_autoclaim(c, "q", "g", "w2", 100ms, id2, 1);
  ASSERT_EQ(claim.entries.size(), 1u);
  auto owned = stream_keep_claims(c, "q", "g", "w1", {id1, id2});
  ASSERT_EQ(owned.size(), 1u);
  EXPECT_EQ(owned[0], id1);
  auto p1 = stream_pending_entry(c, "q", "g", id1);
  EXPECT_LT(p1->idle, 100ms);        // refreshed
  EXPECT_EQ(p1->deliveries, 1u);     // without counting a delivery
  EXPECT_EQ(stream_pending_entry(c, "q", "g", id2)->consumer, "w2");  // not stolen back
}

TEST(RedisStreams, CappedStreamWithExplicitSequenceIdsReplaysAfterACursor) {
  RedisServerFixture redis;
  RedisClient c(redis.endpoint());
  for (int seq = 1; seq <= 5; ++seq)
    stream_add(c, "ev", {{"e", std::to_string(seq)}}, 0, "0-" + std::to_string(seq));
  auto after2 = stream_range(c, "ev", "(0-2", "+", 100);
  ASSERT_EQ(after2.size(), 3u);
  EXPECT_EQ(after2[0].id, "0-3");
  auto read = stream_read(c, {{"ev", "0-4"}, {"other", "0-0"}}, 10, 50ms);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].first, "ev");
  ASSERT_EQ(read[0].second.size(), 1u);
  EXPECT_EQ(*read[0].second[0].field("e"), "5");
  // Exact trimming to 2 keeps the newest.
  c.command({"XTRIM", "ev", "MAXLEN", "2"});
  auto all = stream_range(c, "ev", "-", "+", 100);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].id, "0-4");
  // A blocking read with nothing new returns empty after the block time.
  auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(stream_read(c, {{"ev", "0-5"}}, 10, 100ms).empty());
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 90ms);
}
