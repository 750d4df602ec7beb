#pragma once
// The report in protobuf's JSON mapping (field names as in the .proto,
// zeros printed so that "0 singularities" is visible).
#include <string>

#include "wavequad/v1/report.pb.h"

namespace wq {

std::string report_to_json(const wavequad::v1::Report& report, bool pretty = true);
// Throws InvalidInput naming the parse error.
wavequad::v1::Report report_from_json(const std::string& json);

}  // namespace wq
