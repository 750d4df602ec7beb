#pragma once
// What CreateJob checks before it queues a job, so bad input answers
// INVALID_ARGUMENT at once instead of failing later on a worker: the Draco
// bytes decode to a triangle mesh within the server's limits, the mesh can be
// repaired into a Surface, and every index in the constraints names an input
// vertex or face that exists. Runs on the validation pool, never on a gRPC
// thread.
#include <cstdint>

#include "core/mesh/soup.h"
#include "core/mesh/validate.h"
#include "wavequad/v1/remesher.pb.h"

namespace wq::server {

struct RequestLimits {
  uint64_t max_vertices = 2'000'000;  // --max-vertices
};

// The repair options a remesh with these options will use.
RepairOptions repair_options_for(const wavequad::v1::RemeshOptions& options,
                                 const RequestLimits& limits);

// Throws InvalidInput (LimitExceeded for a limit) saying what and where.
void validate_constraints(const wavequad::v1::Constraints& c, const PolygonSoup& soup);

// Decodes, checks limits, prepares the surface, checks the constraints.
// Returns the decoded soup.
PolygonSoup validate_request(const wavequad::v1::RemeshRequest& request, const RequestLimits& limits);

}  // namespace wq::server
