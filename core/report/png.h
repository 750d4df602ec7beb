#pragma once
// PNG encoding and decoding of 8-bit RGB images (libpng), in memory and to files.
#include <string>
#include <vector>

#include "core/report/raster.h"

namespace wq {

std::string encode_png(const Image& image);
// Any PNG libpng reads (palette, grey, alpha, 16-bit) comes back as 8-bit
// RGB (alpha composited on white). Throws InvalidInput when the bytes are
// not a PNG.
Image decode_png(const std::string& bytes);

// Throws InvalidInput when the file cannot be written or read.
void write_png(const std::string& path, const Image& image);
Image read_png(const std::string& path);

}  // namespace wq
