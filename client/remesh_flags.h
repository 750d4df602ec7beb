#pragma once
// The remesh options shared by `remesh` (in-process) and `submit` (remote):
// one set of flags, turned into the protobuf Constraints and RemeshOptions
// the pipeline and the service both read; and the warning both print about
// the mesh they write.
#include "client/cli.h"
#include "core/mesh/io.h"
#include "core/pipeline.h"
#include "wavequad/v1/constraints.pb.h"
#include "wavequad/v1/options.pb.h"

namespace wq::cli {

struct RemeshRequestSpec {
  wavequad::v1::Constraints constraints;
  wavequad::v1::RemeshOptions options;
  ReadOptions read;
  PipelineOptions pipeline;
};

// Declares --quads, --size, --size-x, --size-y, --feature-angle,
// --subdivision, --constraints, --threads, --non-manifold and the limits.
void add_remesh_flags(Args& args);

// Reads the flags (and the --constraints JSON file, whose targets the flags
// override). Throws UsageError for contradictory flags, InvalidInput for a
// bad constraints file.
RemeshRequestSpec remesh_spec_from_flags(const Args& args);

// A result with inverted quads, farther from the input than the product
// promises (1 % of the bounding-box diagonal, both ways), or with a quad
// count more than 10 % off --quads, is written, but never silently: prints
// to stderr how many quads of out_path are inverted, how far and where the
// quads leave the input, and how far the count is off.
constexpr double kFarFromInputRelative = 0.01;
constexpr double kQuadCountTolerance = 0.1;
void warn_about_quality(const wavequad::v1::Report& report, const std::string& out_path);

// Parses a Constraints message from protobuf JSON; `where` names the source.
wavequad::v1::Constraints constraints_from_json(const std::string& json, const std::string& where);

}  // namespace wq::cli
