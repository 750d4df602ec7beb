// libFuzzer target: format detection by content and every reader behind it,
// then validation and repair.
#include "core/mesh/io.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return wq::fuzz::run(data, size, [](std::string_view b) { return wq::read_mesh_bytes(b, "", wq::fuzz::limits()); });
}
