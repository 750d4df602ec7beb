#pragma once
// Where jobs live: their state, their stored events (progress in pipeline
// order), their request until it ran and their result until it expires; and
// the queue that hands job ids to workers. The service and the worker pool
// speak only to these two interfaces, so the standalone in-process backend
// (memory_store.h) and a shared backend (Redis Streams, for API and worker
// pods on many machines) are interchangeable.
//
// Contract for every implementation:
// - Thread-safe; any method may be called from any thread.
// - Methods never block on geometry; they may block on the backend's own I/O.
// - Job ids are short [0-9a-z] strings; resource names are "jobs/{id}".
// - Events of one job get consecutive sequence numbers 1, 2, 3, ... in the
//   order they were appended; Job.last_sequence is the newest.
// - A job's state only moves forward: QUEUED -> RUNNING -> terminal, or
//   QUEUED -> terminal. Once terminal it never changes again (a second
//   finish() returns false and changes nothing).
// - Backend failures (e.g. the shared engine is unreachable) throw
//   StoreUnavailable; the service answers UNAVAILABLE.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "wavequad/v1/remesher.pb.h"

namespace wq::server {

using wavequad::v1::Job;
using wavequad::v1::JobEvent;
using wavequad::v1::JobState;
using wavequad::v1::RemeshRequest;
using wavequad::v1::RemeshResult;

// The backend cannot be reached or answered nonsense; retry later.
class StoreUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A registration (event watch or cancel watch). Destroying it stops
// delivery; the destructor waits until a callback in progress returned, so
// the callback may capture objects that die right after the Subscription.
// A callback must not destroy its own Subscription.
class Subscription {
 public:
  virtual ~Subscription() = default;
};

// Outcome of JobStore::create.
struct CreateOutcome {
  Job job;
  // false when request_id named an existing job: `job` is that job and
  // nothing was stored (and nothing must be enqueued).
  bool created = true;
};

// Outcome of JobStore::cancel.
enum class CancelOutcome {
  kNotFound,
  // It was already terminal; nothing changed.
  kAlreadyFinished,
  // It was QUEUED and is CANCELLED now (its queue entry will be skipped).
  kCancelledQueued,
  // It is RUNNING; its cancel watchers were told, the worker ends it
  // CANCELLED shortly.
  kCancelRequested,
};

bool is_terminal(JobState s);
// "jobs/{id}" -> id; nullopt when the name is not of that form.
std::optional<std::string> job_id_from_name(const std::string& name);
std::string job_name(const std::string& id);

class JobStore {
 public:
  virtual ~JobStore() = default;

  // Stores a new QUEUED job with its request and returns it (create_time,
  // name, stage_index = -1 and stage_count filled in). With a non-empty
  // request_id that names a job still known, returns that job instead
  // (created = false).
  virtual CreateOutcome create(const RemeshRequest& request, const std::string& request_id,
                               std::chrono::seconds timeout) = 0;

  // Removes a job that create() just made but that could not be queued (queue
  // full), as if it never existed. No-op for unknown ids.
  virtual void discard(const std::string& id) = 0;

  virtual std::optional<Job> get(const std::string& id) = 0;

  // Jobs newest first, at most `limit`, continuing after the previous page
  // (page_token: an opaque string the backend put in *next_page_token; empty
  // = from the newest). state_filter UNSPECIFIED = all states. Sets
  // *next_page_token when more may follow, else empty.
  virtual std::vector<Job> list(size_t limit, const std::string& page_token, JobState state_filter,
                                std::string* next_page_token) = 0;

  // The request of a job that has not finished yet (workers call this);
  // nullopt when unknown or already dropped.
  virtual std::optional<RemeshRequest> request(const std::string& id) = 0;

  // The per-job time limit given at create() (0 = none).
  virtual std::chrono::seconds timeout(const std::string& id) = 0;

  // See CancelOutcome. `job` (if given) receives the job after the call.
  virtual CancelOutcome cancel(const std::string& id, Job* job) = 0;

  // Calls on_cancel once, from any thread (possibly before watch_cancel()
  // returns), when cancel() is (or already was) requested for the job.
  // Workers hold this while they run a job. nullptr when the job is unknown.
  virtual std::unique_ptr<Subscription> watch_cancel(const std::string& id,
                                                     std::function<void()> on_cancel) = 0;

  // QUEUED -> RUNNING (start_time set, a KIND_STATE event appended). Returns
  // false, changing nothing, when the job is not QUEUED (e.g. it was
  // cancelled while queued) or unknown; the worker then skips it.
  // `worker` names the worker for logs.
  virtual bool start(const std::string& id, const std::string& worker) = 0;

  // A running job's progress: sets stage, stage_index, stage_fraction and
  // message, and appends an event of `kind` (KIND_STAGE_STARTED or
  // KIND_PROGRESS). Ignored when the job is not RUNNING.
  virtual void progress(const std::string& id, JobEvent::Kind kind, const std::string& stage,
                        int stage_index, double fraction, const std::string& message) = 0;

  // Moves a job to a terminal state (SUCCEEDED with `result`, or FAILED /
  // CANCELLED with `error`), sets end_time and expire_time, drops the
  // request, stores the result, and appends KIND_FINISHED. Returns false and
  // changes nothing when the job is already terminal or unknown: a result is
  // written once.
  virtual bool finish(const std::string& id, JobState state, const wavequad::v1::JobError& error,
                      const RemeshResult* result) = 0;

  // The result of a SUCCEEDED job until it expires.
  virtual std::optional<RemeshResult> result(const std::string& id) = 0;

  // Delivers the job's stored events with sequence > after_sequence, oldest
  // first, without gaps (except events older than the backend keeps: then it
  // starts at the oldest it has), then each new one as it is appended, until
  // the Subscription is destroyed. on_event is called from one thread at a
  // time per subscription (possibly before watch() returns). Returns nullptr
  // when the job is unknown.
  virtual std::unique_ptr<Subscription> watch(const std::string& id, uint64_t after_sequence,
                                              std::function<void(const JobEvent&)> on_event) = 0;
};

// A job queue entry handed to a worker. The worker acks it when it is done
// with the job (whatever the outcome); until then the claim is its own.
struct Claim {
  std::string job_id;
  // Backend handle of the delivery (e.g. a stream entry id); opaque.
  std::string token;
  // How many times this entry has been delivered (1 = first time).
  uint32_t deliveries = 1;
};

class JobQueue {
 public:
  virtual ~JobQueue() = default;

  // Adds a job id; false when the queue is full (the service answers
  // RESOURCE_EXHAUSTED) or closed.
  virtual bool enqueue(const std::string& job_id) = 0;

  // Waits up to `wait` for an entry and claims it; nullopt on timeout or
  // after close().
  virtual std::optional<Claim> dequeue(std::chrono::milliseconds wait) = 0;

  // Renews a claim while the worker runs the job (a shared queue hands an
  // entry idle too long to another worker). Called every few seconds.
  virtual void keep_alive(const Claim& claim) = 0;

  // The worker is done with the entry.
  virtual void ack(const Claim& claim) = 0;

  // Entries waiting (not claimed).
  virtual size_t depth() = 0;

  // Stops handing out entries and wakes waiting dequeue() calls. Returns the
  // ids of entries that will now never run anywhere (the in-process queue:
  // all waiting ones; a shared queue: none, other workers take them).
  virtual std::vector<std::string> close() = 0;
};

}  // namespace wq::server
