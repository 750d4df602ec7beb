#include "server/status.h"

#include <new>

#include "core/common/errors.h"
#include "server/job_store.h"

namespace wq::server {

grpc::Status status_from_exception(std::exception_ptr e) {
  using grpc::Status;
  using grpc::StatusCode;
  try {
    std::rethrow_exception(e);
  } catch (const DeadlineExceeded& x) {  // before Cancelled: it derives from it
    return Status(StatusCode::DEADLINE_EXCEEDED, x.what());
  } catch (const Cancelled& x) {
    return Status(StatusCode::CANCELLED, x.what());
  } catch (const InvalidInput& x) {  // LimitExceeded too: the message names the limit
    return Status(StatusCode::INVALID_ARGUMENT, x.what());
  } catch (const Unsupported& x) {
    return Status(StatusCode::INVALID_ARGUMENT, std::string("unsupported: ") + x.what());
  } catch (const NumericalFailure& x) {
    return Status(StatusCode::INTERNAL, std::string("numerical failure: ") + x.what());
  } catch (const StoreUnavailable& x) {
    return Status(StatusCode::UNAVAILABLE, std::string("job store unavailable: ") + x.what());
  } catch (const std::bad_alloc&) {
    return Status(StatusCode::RESOURCE_EXHAUSTED, "out of memory");
  } catch (const std::exception& x) {
    return Status(StatusCode::INTERNAL, std::string("internal error: ") + x.what());
  } catch (...) {
    return Status(StatusCode::INTERNAL, "internal error: unknown exception");
  }
}

wavequad::v1::JobState terminal_state_for(const grpc::Status& s) {
  if (s.ok()) return wavequad::v1::JOB_STATE_SUCCEEDED;
  if (s.error_code() == grpc::StatusCode::CANCELLED) return wavequad::v1::JOB_STATE_CANCELLED;
  return wavequad::v1::JOB_STATE_FAILED;
}

wavequad::v1::JobError job_error(const grpc::Status& s) {
  wavequad::v1::JobError e;
  e.set_code(static_cast<int>(s.error_code()));
  e.set_message(s.error_message());
  return e;
}

grpc::Status status_of(const wavequad::v1::JobError& e) {
  return grpc::Status(static_cast<grpc::StatusCode>(e.code()), e.message());
}

}  // namespace wq::server
