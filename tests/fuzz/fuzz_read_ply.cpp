// libFuzzer target: the PLY reader, then validation and repair.
#include "core/mesh/readers.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return wq::fuzz::run(data, size, [](std::string_view b) { return wq::detail::read_ply(b, wq::fuzz::limits()); });
}
