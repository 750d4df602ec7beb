#pragma once
// The one place that maps core's exceptions (core/common/errors.h) and the
// store's failures to gRPC status codes. Everything the service answers with
// an error, and every failed job's Job.error, goes through here.
#include <exception>

#include <grpcpp/support/status.h>

#include "wavequad/v1/remesher.pb.h"

namespace wq::server {

// InvalidInput (and LimitExceeded) -> INVALID_ARGUMENT, Unsupported ->
// INVALID_ARGUMENT ("unsupported: ..."), NumericalFailure -> INTERNAL
// ("numerical failure: ..."), DeadlineExceeded -> DEADLINE_EXCEEDED,
// Cancelled -> CANCELLED, StoreUnavailable -> UNAVAILABLE, std::bad_alloc ->
// RESOURCE_EXHAUSTED, anything else -> INTERNAL.
grpc::Status status_from_exception(std::exception_ptr e);

// The job state a pipeline exception ends a job in: CANCELLED for Cancelled
// (not DeadlineExceeded), FAILED otherwise.
wavequad::v1::JobState terminal_state_for(const grpc::Status& s);

wavequad::v1::JobError job_error(const grpc::Status& s);
grpc::Status status_of(const wavequad::v1::JobError& e);

}  // namespace wq::server
