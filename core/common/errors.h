#pragma once
// The one exception hierarchy of core. Every message says what was wrong and
// where (vertex/face index, file offset). server/status.cpp maps these to gRPC
// codes, client/ maps them to exit codes; nothing else does.
#include <stdexcept>
#include <string>

namespace wq {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The input (mesh bytes, constraints, options) is wrong; the user can fix it.
class InvalidInput : public Error {
 public:
  using Error::Error;
};

// The input is valid but asks for something the product does not do.
class Unsupported : public Error {
 public:
  using Error::Error;
};

// A stage could not produce a valid result (solver failure, invalid charts
// after the repair rounds). The message names the stage and the region.
class NumericalFailure : public Error {
 public:
  using Error::Error;
};

// The caller's cancellation token fired or its deadline passed.
class Cancelled : public Error {
 public:
  using Error::Error;
};

// The job's deadline passed.
class DeadlineExceeded : public Cancelled {
 public:
  using Cancelled::Cancelled;
};

// A limit (size, vertex count, deadline) was exceeded.
class LimitExceeded : public InvalidInput {
 public:
  using InvalidInput::InvalidInput;
};

}  // namespace wq
