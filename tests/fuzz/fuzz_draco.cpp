// libFuzzer target: Draco decode, then validation and repair; a decoded
// mesh must also encode again in both modes (or be refused cleanly).
#include "core/mesh/draco_codec.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return wq::fuzz::run(data, size, [](std::string_view b) {
    wq::PolygonSoup s = wq::decode_draco(b);
    if (s.points.size() > wq::fuzz::limits().max_vertices || s.polygons.size() > wq::fuzz::limits().max_faces)
      throw wq::LimitExceeded("fuzz limits");
    for (auto mode : {wq::DracoOptions::Exact, wq::DracoOptions::Compact}) {
      wq::DracoOptions o;
      o.mode = mode;
      try {
        const wq::PolygonSoup r = wq::decode_draco(wq::encode_draco(s, o));
        if (mode == wq::DracoOptions::Exact && r.polygons != s.polygons) __builtin_trap();
      } catch (const wq::Error&) {
      }
    }
    return s;
  });
}
