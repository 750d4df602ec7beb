#pragma once
// The individual format readers behind read_mesh_bytes (internal to
// core/mesh; the fuzz targets call them directly).
#include <string_view>

#include "core/mesh/io.h"

namespace wq::detail {

PolygonSoup read_off(std::string_view bytes, const ReadOptions& opt);
PolygonSoup read_obj(std::string_view bytes, const ReadOptions& opt);
PolygonSoup read_ply(std::string_view bytes, const ReadOptions& opt);
PolygonSoup read_stl(std::string_view bytes, const ReadOptions& opt);

// Throws LimitExceeded when n exceeds the limit called name.
void check_limit(uint64_t n, uint64_t limit, const char* what, const char* name);

}  // namespace wq::detail
