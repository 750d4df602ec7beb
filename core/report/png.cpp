#include "core/report/png.h"

#include <png.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "core/common/errors.h"

namespace wq {

namespace {

struct ReadCursor {
  const std::string* bytes;
  size_t offset = 0;
};

// libpng's errors must not return: keep the message and jump back to the
// setjmp in encode/decode, which throws from C++ code.
void png_error_jump(png_structp png, png_const_charp message) {
  auto* text = static_cast<std::string*>(png_get_error_ptr(png));
  if (text) *text = message ? message : "unknown error";
  png_longjmp(png, 1);
}
void png_warning_ignore(png_structp, png_const_charp) {}

void write_to_string(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), length);
}
void flush_nothing(png_structp) {}

void read_from_string(png_structp png, png_bytep data, png_size_t length) {
  auto* cur = static_cast<ReadCursor*>(png_get_io_ptr(png));
  if (cur->offset + length > cur->bytes->size()) png_error(png, "truncated data");
  std::memcpy(data, cur->bytes->data() + cur->offset, length);
  cur->offset += length;
}

}  // namespace

std::string encode_png(const Image& image) {
  if (image.width <= 0 || image.height <= 0 || image.rgb.size() != size_t(image.width) * image.height * 3)
    throw InvalidInput("PNG: image of " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                       " has " + std::to_string(image.rgb.size()) + " bytes");
  std::string out, error;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &error, png_error_jump, png_warning_ignore);
  if (!png) throw InvalidInput("PNG: cannot create the encoder");
  png_infop info = png_create_info_struct(png);
  struct Guard {
    png_structp* p;
    png_infop* i;
    ~Guard() { png_destroy_write_struct(p, i); }
  } guard{&png, &info};
  if (!info) throw InvalidInput("PNG: cannot create the encoder");
  if (setjmp(png_jmpbuf(png))) throw InvalidInput("PNG: encoding failed: " + error);
  png_set_write_fn(png, &out, write_to_string, flush_nothing);
  png_set_IHDR(png, info, image.width, image.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 6);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y)
    png_write_row(png, const_cast<png_bytep>(image.rgb.data() + size_t(y) * image.width * 3));
  png_write_end(png, nullptr);
  return out;
}

Image decode_png(const std::string& bytes) {
  if (bytes.size() < 8 || png_sig_cmp(reinterpret_cast<png_const_bytep>(bytes.data()), 0, 8) != 0)
    throw InvalidInput("PNG: no PNG signature in the first 8 bytes");
  std::string error;
  Image img;
  std::vector<png_bytep> rows;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &error, png_error_jump, png_warning_ignore);
  if (!png) throw InvalidInput("PNG: cannot create the decoder");
  png_infop info = png_create_info_struct(png);
  struct Guard {
    png_structp* p;
    png_infop* i;
    ~Guard() { png_destroy_read_struct(p, i, nullptr); }
  } guard{&png, &info};
  if (!info) throw InvalidInput("PNG: cannot create the decoder");
  if (setjmp(png_jmpbuf(png))) throw InvalidInput("PNG: decoding failed: " + error);
  ReadCursor cur{&bytes, 0};
  png_set_read_fn(png, &cur, read_from_string);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  if (w == 0 || h == 0 || w > 65535 || h > 65535) png_error(png, "image size out of range");
  // Normalize to 8-bit RGB.
  png_set_strip_16(png);
  png_set_palette_to_rgb(png);
  png_set_expand_gray_1_2_4_to_8(png);
  png_set_tRNS_to_alpha(png);
  png_set_gray_to_rgb(png);
  png_color_16 white{0, 255, 255, 255, 255};
  png_set_background(png, &white, PNG_BACKGROUND_GAMMA_SCREEN, 0, 1.0);
  png_read_update_info(png, info);
  if (png_get_channels(png, info) != 3) png_error(png, "could not convert to RGB");
  img = Image(int(w), int(h), Rgb{});
  rows.resize(h);
  for (png_uint_32 y = 0; y < h; ++y) rows[y] = img.rgb.data() + size_t(y) * w * 3;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  return img;
}

void write_png(const std::string& path, const Image& image) {
  const std::string bytes = encode_png(image);
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InvalidInput("cannot create " + path);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out) throw InvalidInput("cannot write " + path);
}

Image read_png(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInput("cannot open " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return decode_png(ss.str());
}

}  // namespace wq
