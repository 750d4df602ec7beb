#include "core/report/json.h"

#include <google/protobuf/util/json_util.h>

#include "core/common/errors.h"

namespace wq {

std::string report_to_json(const wavequad::v1::Report& report, bool pretty) {
  google::protobuf::util::JsonPrintOptions opt;
  opt.add_whitespace = pretty;
  opt.always_print_primitive_fields = true;
  opt.preserve_proto_field_names = true;
  std::string out;
  const auto status = google::protobuf::util::MessageToJsonString(report, &out, opt);
  if (!status.ok()) throw InvalidInput("report to JSON: " + std::string(status.message()));
  return out;
}

wavequad::v1::Report report_from_json(const std::string& json) {
  wavequad::v1::Report report;
  google::protobuf::util::JsonParseOptions opt;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &report, opt);
  if (!status.ok()) throw InvalidInput("report JSON: " + std::string(status.message()));
  return report;
}

}  // namespace wq
