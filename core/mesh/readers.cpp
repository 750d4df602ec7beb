// Readers for the text and binary mesh formats. Each parses straight from the
// file's bytes into a PolygonSoup and checks every count against the limits
// before it allocates, so hostile headers cannot make it reserve gigabytes.
#include "core/mesh/readers.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <string>

#include "core/common/errors.h"

namespace wq::detail {

void check_limit(uint64_t n, uint64_t limit, const char* what, const char* name) {
  if (n > limit)
    throw LimitExceeded(std::string(what) + ": " + std::to_string(n) + " exceeds the limit " + name + "=" +
                        std::to_string(limit));
}

namespace {

// --- text scanning --------------------------------------------------------

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

class Lines {
 public:
  explicit Lines(std::string_view s) : s_(s) {}
  bool next(std::string_view& line) {
    if (pos_ >= s_.size()) return false;
    size_t e = s_.find('\n', pos_);
    if (e == std::string_view::npos) e = s_.size();
    line = s_.substr(pos_, e - pos_);
    pos_ = e + 1;
    ++number_;
    return true;
  }
  size_t number() const { return number_; }
  size_t offset() const { return pos_; }

 private:
  std::string_view s_;
  size_t pos_ = 0;
  size_t number_ = 0;
};

class Tokens {
 public:
  explicit Tokens(std::string_view s) : s_(s) {}
  bool next(std::string_view& tok) {
    while (pos_ < s_.size() && is_space(s_[pos_])) ++pos_;
    if (pos_ >= s_.size()) return false;
    size_t b = pos_;
    while (pos_ < s_.size() && !is_space(s_[pos_])) ++pos_;
    tok = s_.substr(b, pos_ - b);
    return true;
  }
  size_t offset() const { return pos_; }

 private:
  std::string_view s_;
  size_t pos_ = 0;
};

bool parse_double(std::string_view t, double& out) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  auto r = std::from_chars(t.data(), t.data() + t.size(), out, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range) {
    // Overflowing literals become +-inf, underflowing ones 0; validation flags inf.
    out = (t[0] == '-') ? -HUGE_VAL : HUGE_VAL;
    bool underflow = t.find_first_of("eE") != std::string_view::npos && t.find("e-") != std::string_view::npos;
    if (underflow) out = 0.0;
    return true;
  }
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

bool parse_int(std::string_view t, int64_t& out) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  auto r = std::from_chars(t.data(), t.data() + t.size(), out);
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

std::string_view strip_comment(std::string_view line) {
  size_t h = line.find('#');
  if (h != std::string_view::npos) line = line.substr(0, h);
  while (!line.empty() && is_space(line.back())) line.remove_suffix(1);
  while (!line.empty() && is_space(line.front())) line.remove_prefix(1);
  return line;
}

std::string quoted(std::string_view t) {
  std::string s(t.substr(0, 32));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return "'" + s + (t.size() > 32 ? "...'" : "'");
}

}  // namespace

// --- OFF ------------------------------------------------------------------

PolygonSoup read_off(std::string_view bytes, const ReadOptions& opt) {
  Lines lines(bytes);
  std::string_view line;
  auto next_content = [&]() {
    while (lines.next(line)) {
      line = strip_comment(line);
      if (!line.empty()) return true;
    }
    return false;
  };
  auto where = [&]() { return "OFF line " + std::to_string(lines.number()); };
  if (!next_content()) throw InvalidInput("OFF: the file is empty");

  Tokens header(line);
  std::string_view tok;
  header.next(tok);
  std::vector<int64_t> counts;
  if (tok.size() >= 3 && tok.substr(tok.size() - 3) == "OFF") {
    std::string_view prefix = tok.substr(0, tok.size() - 3);
    if (prefix.find_first_not_of("STCN") != std::string_view::npos)
      throw Unsupported(where() + ": OFF variant " + quoted(tok) + " (only 3-D OFF/COFF/NOFF/STOFF)");
  } else {
    // Headerless OFF: the first line holds the counts.
    header = Tokens(line);
  }
  while (header.next(tok)) {
    int64_t v;
    if (tok == "BINARY") throw Unsupported(where() + ": binary OFF");
    if (!parse_int(tok, v)) throw InvalidInput(where() + ": expected the vertex and face counts, got " + quoted(tok));
    counts.push_back(v);
  }
  if (counts.empty()) {
    if (!next_content()) throw InvalidInput("OFF: the file ends before the vertex and face counts");
    Tokens t(line);
    while (t.next(tok)) {
      int64_t v;
      if (!parse_int(tok, v)) throw InvalidInput(where() + ": expected the vertex and face counts, got " + quoted(tok));
      counts.push_back(v);
    }
  }
  if (counts.size() < 2 || counts.size() > 3 || counts[0] < 0 || counts[1] < 0)
    throw InvalidInput(where() + ": expected 'vertices faces [edges]' with non-negative counts");
  const auto nv = static_cast<uint64_t>(counts[0]), nf = static_cast<uint64_t>(counts[1]);
  check_limit(nv, opt.max_vertices, "OFF vertex count", "max_vertices");
  check_limit(nf, opt.max_faces, "OFF face count", "max_faces");

  PolygonSoup soup;
  soup.points.reserve(std::min<uint64_t>(nv, bytes.size() / 6 + 1));
  soup.polygons.reserve(std::min<uint64_t>(nf, bytes.size() / 8 + 1));
  for (uint64_t i = 0; i < nv; ++i) {
    if (!next_content())
      throw InvalidInput("OFF: the file ends after " + std::to_string(i) + " of " + std::to_string(nv) + " vertices");
    Tokens t(line);
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) {
      if (!t.next(tok) || !parse_double(tok, p[k]))
        throw InvalidInput(where() + ": vertex " + std::to_string(i) + " needs 3 coordinates" +
                           (tok.empty() ? std::string() : ", got " + quoted(tok)));
    }
    soup.points.push_back(p);
  }
  for (uint64_t f = 0; f < nf; ++f) {
    if (!next_content())
      throw InvalidInput("OFF: the file ends after " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
    Tokens t(line);
    int64_t n;
    if (!t.next(tok) || !parse_int(tok, n) || n < 0)
      throw InvalidInput(where() + ": face " + std::to_string(f) + " must start with its corner count, got " + quoted(tok));
    std::vector<int64_t> poly;
    poly.reserve(static_cast<size_t>(std::min<int64_t>(n, 64)));
    for (int64_t k = 0; k < n; ++k) {
      int64_t idx;
      if (!t.next(tok) || !parse_int(tok, idx))
        throw InvalidInput(where() + ": face " + std::to_string(f) + " declares " + std::to_string(n) +
                           " corners but corner " + std::to_string(k) + " is missing or not an integer");
      poly.push_back(idx);
    }
    soup.polygons.push_back(std::move(poly));
  }
  return soup;
}

// --- OBJ ------------------------------------------------------------------

PolygonSoup read_obj(std::string_view bytes, const ReadOptions& opt) {
  Lines lines(bytes);
  std::string_view line, tok;
  PolygonSoup soup;
  auto where = [&]() { return "OBJ line " + std::to_string(lines.number()); };
  while (lines.next(line)) {
    Tokens t(line);
    if (!t.next(tok) || tok[0] == '#') continue;
    if (tok == "v") {
      Eigen::Vector3d p;
      for (int k = 0; k < 3; ++k) {
        if (!t.next(tok) || !parse_double(tok, p[k]))
          throw InvalidInput(where() + ": vertex " + std::to_string(soup.points.size()) + " needs 3 coordinates");
      }
      soup.points.push_back(p);
      check_limit(soup.points.size(), opt.max_vertices, "OBJ vertices", "max_vertices");
    } else if (tok == "f" || tok == "fo") {
      std::vector<int64_t> poly;
      const auto nv = static_cast<int64_t>(soup.points.size());
      while (t.next(tok)) {
        if (tok[0] == '#') break;
        std::string_view idx_text = tok.substr(0, tok.find('/'));
        int64_t idx;
        if (!parse_int(idx_text, idx))
          throw InvalidInput(where() + ": face corner " + quoted(tok) + " does not start with a vertex index");
        // 1-based; negative counts back from the last vertex read so far.
        // Index 0 and indices before the first vertex stay out of range.
        if (idx > 0)
          poly.push_back(idx - 1);
        else if (idx < 0)
          poly.push_back(idx >= -nv ? nv + idx : -1);
        else
          poly.push_back(-1);
      }
      soup.polygons.push_back(std::move(poly));
      check_limit(soup.polygons.size(), opt.max_faces, "OBJ faces", "max_faces");
    }
    // vt, vn, g, o, s, usemtl, mtllib (missing .mtl files are fine), l, p: ignored.
  }
  return soup;
}

// --- PLY ------------------------------------------------------------------

namespace {

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

bool ply_type(std::string_view s, PlyType& t) {
  static const std::pair<const char*, PlyType> names[] = {
      {"char", PlyType::Int8},     {"int8", PlyType::Int8},       {"uchar", PlyType::UInt8},
      {"uint8", PlyType::UInt8},   {"short", PlyType::Int16},     {"int16", PlyType::Int16},
      {"ushort", PlyType::UInt16}, {"uint16", PlyType::UInt16},   {"int", PlyType::Int32},
      {"int32", PlyType::Int32},   {"uint", PlyType::UInt32},     {"uint32", PlyType::UInt32},
      {"float", PlyType::Float32}, {"float32", PlyType::Float32}, {"double", PlyType::Float64},
      {"float64", PlyType::Float64}};
  for (auto& [n, ty] : names)
    if (s == n) {
      t = ty;
      return true;
    }
  return false;
}

size_t ply_size(PlyType t) {
  switch (t) {
    case PlyType::Int8:
    case PlyType::UInt8: return 1;
    case PlyType::Int16:
    case PlyType::UInt16: return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32: return 4;
    case PlyType::Float64: return 8;
  }
  return 1;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::Float32;
  bool is_list = false;
  PlyType count_type = PlyType::UInt8;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> props;
};

enum class PlyFormat { Ascii, BinaryLE, BinaryBE };

// Reads scalars from the body, ASCII or binary, with bounds checks.
class PlyBody {
 public:
  PlyBody(std::string_view body, size_t body_offset, PlyFormat f)
      : s_(body), base_(body_offset), fmt_(f), tokens_(body) {}

  double scalar(PlyType t) {
    if (fmt_ == PlyFormat::Ascii) {
      std::string_view tok = token();
      double d;
      if (!parse_double(tok, d)) throw InvalidInput(where() + ": expected a number, got " + quoted(tok));
      return d;
    }
    switch (t) {
      case PlyType::Int8: return static_cast<int8_t>(raw<uint8_t>());
      case PlyType::UInt8: return raw<uint8_t>();
      case PlyType::Int16: return static_cast<int16_t>(raw<uint16_t>());
      case PlyType::UInt16: return raw<uint16_t>();
      case PlyType::Int32: return static_cast<int32_t>(raw<uint32_t>());
      case PlyType::UInt32: return raw<uint32_t>();
      case PlyType::Float32: {
        uint32_t b = raw<uint32_t>();
        float f;
        std::memcpy(&f, &b, 4);
        return f;
      }
      case PlyType::Float64: {
        uint64_t b = raw<uint64_t>();
        double d;
        std::memcpy(&d, &b, 8);
        return d;
      }
    }
    return 0;
  }

  int64_t integer(PlyType t) {
    if (fmt_ == PlyFormat::Ascii) {
      std::string_view tok = token();
      int64_t v;
      if (parse_int(tok, v)) return v;
      double d;
      if (parse_double(tok, d) && std::isfinite(d) && d == std::floor(d) && std::fabs(d) < 9e18)
        return static_cast<int64_t>(d);
      throw InvalidInput(where() + ": expected an integer, got " + quoted(tok));
    }
    switch (t) {
      case PlyType::Int8: return static_cast<int8_t>(raw<uint8_t>());
      case PlyType::UInt8: return raw<uint8_t>();
      case PlyType::Int16: return static_cast<int16_t>(raw<uint16_t>());
      case PlyType::UInt16: return raw<uint16_t>();
      case PlyType::Int32: return static_cast<int32_t>(raw<uint32_t>());
      case PlyType::UInt32: return raw<uint32_t>();
      default: {
        double d = scalar(t);
        if (std::isfinite(d) && d == std::floor(d) && std::fabs(d) < 9e18) return static_cast<int64_t>(d);
        throw InvalidInput(where() + ": a list count or index is not an integer");
      }
    }
  }

  void skip_bytes(uint64_t n) {
    if (n > s_.size() - pos_) throw truncated();
    pos_ += n;
  }
  bool ascii() const { return fmt_ == PlyFormat::Ascii; }
  uint64_t remaining() const { return fmt_ == PlyFormat::Ascii ? s_.size() - tokens_.offset() : s_.size() - pos_; }
  std::string where() const {
    return "PLY byte " + std::to_string(base_ + (fmt_ == PlyFormat::Ascii ? tokens_.offset() : pos_));
  }

 private:
  template <class T>
  T raw() {
    if (sizeof(T) > s_.size() - pos_) throw truncated();
    T v;
    std::memcpy(&v, s_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    if (fmt_ == PlyFormat::BinaryBE) {
      if constexpr (sizeof(T) == 2) v = static_cast<T>(__builtin_bswap16(v));
      if constexpr (sizeof(T) == 4) v = static_cast<T>(__builtin_bswap32(v));
      if constexpr (sizeof(T) == 8) v = static_cast<T>(__builtin_bswap64(v));
    }
    return v;
  }
  std::string_view token() {
    std::string_view tok;
    if (!tokens_.next(tok)) throw truncated();
    return tok;
  }
  InvalidInput truncated() const { return InvalidInput(where() + ": the file ends inside the data the header declares"); }

  std::string_view s_;
  size_t base_;
  PlyFormat fmt_;
  Tokens tokens_;
  size_t pos_ = 0;
};

}  // namespace

PolygonSoup read_ply(std::string_view bytes, const ReadOptions& opt) {
  Lines lines(bytes);
  std::string_view line, tok;
  if (!lines.next(line) || strip_comment(line) != "ply") throw InvalidInput("PLY: the file does not start with 'ply'");
  auto where = [&]() { return "PLY header line " + std::to_string(lines.number()); };
  std::vector<PlyElement> elements;
  bool have_format = false, ended = false;
  PlyFormat fmt = PlyFormat::Ascii;
  while (lines.next(line)) {
    Tokens t(line);
    if (!t.next(tok)) continue;
    if (tok == "comment" || tok == "obj_info") continue;
    if (tok == "end_header") {
      ended = true;
      break;
    }
    if (tok == "format") {
      std::string_view f;
      t.next(f);
      if (f == "ascii") fmt = PlyFormat::Ascii;
      else if (f == "binary_little_endian") fmt = PlyFormat::BinaryLE;
      else if (f == "binary_big_endian") fmt = PlyFormat::BinaryBE;
      else throw InvalidInput(where() + ": unknown format " + quoted(f));
      have_format = true;
    } else if (tok == "element") {
      PlyElement e;
      std::string_view name, count;
      int64_t n;
      if (!t.next(name) || !t.next(count) || !parse_int(count, n) || n < 0)
        throw InvalidInput(where() + ": expected 'element NAME COUNT'");
      e.name = std::string(name);
      e.count = static_cast<uint64_t>(n);
      elements.push_back(std::move(e));
    } else if (tok == "property") {
      if (elements.empty()) throw InvalidInput(where() + ": a property before any element");
      PlyProperty p;
      std::string_view ty, name;
      if (!t.next(ty)) throw InvalidInput(where() + ": property without a type");
      if (ty == "list") {
        std::string_view ct, it;
        p.is_list = true;
        if (!t.next(ct) || !t.next(it) || !t.next(name) || !ply_type(ct, p.count_type) || !ply_type(it, p.type))
          throw InvalidInput(where() + ": expected 'property list COUNT_TYPE ITEM_TYPE NAME'");
      } else {
        if (!ply_type(ty, p.type) || !t.next(name)) throw InvalidInput(where() + ": unknown property type " + quoted(ty));
      }
      p.name = std::string(name);
      elements.back().props.push_back(std::move(p));
    } else {
      throw InvalidInput(where() + ": unexpected header keyword " + quoted(tok));
    }
  }
  if (!ended) throw InvalidInput("PLY: the header has no end_header line");
  if (!have_format) throw InvalidInput("PLY: the header has no format line");

  PolygonSoup soup;
  const size_t body_offset = lines.offset() > bytes.size() ? bytes.size() : lines.offset();
  PlyBody body(bytes.substr(body_offset), body_offset, fmt);
  bool have_vertices = false;
  for (const PlyElement& e : elements) {
    const bool is_vertex = e.name == "vertex";
    const bool is_face = e.name == "face";
    const bool is_strips = e.name == "tristrips";
    int xyz[3] = {-1, -1, -1};
    int list_prop = -1;
    bool fixed_size = true;
    uint64_t record_bytes = 0;
    for (size_t k = 0; k < e.props.size(); ++k) {
      const PlyProperty& p = e.props[k];
      if (p.is_list) {
        fixed_size = false;
        record_bytes += ply_size(p.count_type);
      } else {
        record_bytes += ply_size(p.type);
      }
      if (is_vertex && !p.is_list) {
        if (p.name == "x") xyz[0] = int(k);
        if (p.name == "y") xyz[1] = int(k);
        if (p.name == "z") xyz[2] = int(k);
      }
      if ((is_face || is_strips) && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index"))
        list_prop = int(k);
    }
    // Every record takes at least one byte (binary) or one token (ASCII), so a
    // count larger than the bytes left is a lie; refuse it before allocating.
    const uint64_t min_record = body.ascii() ? 2 : std::max<uint64_t>(record_bytes, 1);
    if (e.count > body.remaining() / min_record + 1 && !e.props.empty())
      throw InvalidInput("PLY element '" + e.name + "' declares " + std::to_string(e.count) +
                         " records but only " + std::to_string(body.remaining()) + " bytes follow the header");
    if (is_vertex) {
      if (have_vertices) throw InvalidInput("PLY: more than one vertex element");
      have_vertices = true;
      check_limit(e.count, opt.max_vertices, "PLY vertex count", "max_vertices");
      if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)
        throw InvalidInput("PLY: the vertex element lacks an x, y or z property");
      soup.points.reserve(e.count);
    } else if (is_face) {
      check_limit(e.count, opt.max_faces, "PLY face count", "max_faces");
      if (list_prop < 0) throw InvalidInput("PLY: the face element has no vertex_indices list");
      soup.polygons.reserve(soup.polygons.size() + e.count);
    } else if (is_strips) {
      if (list_prop < 0) throw InvalidInput("PLY: the tristrips element has no vertex_indices list");
    } else if (e.props.empty()) {
      continue;  // records without properties occupy no bytes
    } else if (fixed_size && !body.ascii()) {
      body.skip_bytes(e.count * record_bytes);  // count * record_bytes <= remaining, checked above
      continue;
    }
    std::vector<int64_t> list;
    for (uint64_t r = 0; r < e.count; ++r) {
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      for (size_t k = 0; k < e.props.size(); ++k) {
        const PlyProperty& pr = e.props[k];
        if (pr.is_list) {
          int64_t n = body.integer(pr.count_type);
          if (n < 0) throw InvalidInput(body.where() + ": negative list length in element '" + e.name + "'");
          const uint64_t item = body.ascii() ? 2 : ply_size(pr.type);
          if (static_cast<uint64_t>(n) > body.remaining() / item + 1)
            throw InvalidInput(body.where() + ": a list of " + std::to_string(n) + " items runs past the end of the file");
          if (int(k) == list_prop) {
            list.clear();
            list.reserve(static_cast<size_t>(n));
            for (int64_t i = 0; i < n; ++i) list.push_back(body.integer(pr.type));
          } else {
            for (int64_t i = 0; i < n; ++i) body.scalar(pr.type);
          }
        } else {
          double v = body.scalar(pr.type);
          if (is_vertex)
            for (int c = 0; c < 3; ++c)
              if (xyz[c] == int(k)) p[c] = v;
        }
      }
      if (is_vertex) {
        soup.points.push_back(p);
      } else if (is_face) {
        soup.polygons.push_back(list);
      } else if (is_strips) {
        // Runs separated by -1; triangle j of a run alternates orientation.
        // Triangles with a repeated index are the strip's stitching, not faces.
        size_t start = 0;
        for (size_t i = 0; i <= list.size(); ++i) {
          if (i < list.size() && list[i] != -1) continue;
          for (size_t j = start; j + 2 < i; ++j) {
            int64_t a = list[j], b = list[j + 1], c = list[j + 2];
            if ((j - start) % 2 == 1) std::swap(a, b);
            if (a == b || b == c || a == c) continue;
            soup.polygons.push_back({a, b, c});
          }
          start = i + 1;
        }
        check_limit(soup.polygons.size(), opt.max_faces, "PLY strip triangles", "max_faces");
      }
    }
  }
  if (!have_vertices) throw InvalidInput("PLY: no vertex element");
  return soup;
}

// --- STL ------------------------------------------------------------------

PolygonSoup read_stl(std::string_view bytes, const ReadOptions& opt) {
  PolygonSoup soup;
  bool binary = true;
  uint32_t n = 0;
  if (bytes.size() >= 84) {
    std::memcpy(&n, bytes.data() + 80, 4);
    binary = 84 + 50 * uint64_t(n) == bytes.size();
  } else {
    binary = false;
  }
  if (!binary && bytes.substr(0, 5) != "solid") {
    if (bytes.size() >= 84 && 84 + 50 * uint64_t(n) <= bytes.size())
      binary = true;  // a binary file with trailing bytes
    else
      throw InvalidInput("STL: neither ascii ('solid ...') nor a binary file of 84 + 50*N bytes");
  }
  if (binary) {
    check_limit(n, opt.max_faces, "STL triangle count", "max_faces");
    check_limit(3 * uint64_t(n), opt.max_vertices, "STL vertex count (3 per triangle)", "max_vertices");
    soup.points.reserve(3 * size_t(n));
    soup.polygons.reserve(n);
    const char* p = bytes.data() + 84;
    for (uint32_t t = 0; t < n; ++t, p += 50) {
      std::vector<int64_t> tri;
      for (int c = 0; c < 3; ++c) {
        float xyz[3];
        std::memcpy(xyz, p + 12 + 12 * c, 12);
        tri.push_back(static_cast<int64_t>(soup.points.size()));
        soup.points.emplace_back(xyz[0], xyz[1], xyz[2]);
      }
      soup.polygons.push_back(std::move(tri));
    }
    return soup;
  }
  Tokens t(bytes);
  std::string_view tok;
  std::vector<int64_t> loop;
  bool in_loop = false;
  while (t.next(tok)) {
    if (tok == "vertex") {
      if (!in_loop) throw InvalidInput("STL byte " + std::to_string(t.offset()) + ": a vertex outside 'outer loop'");
      Eigen::Vector3d p;
      for (int k = 0; k < 3; ++k)
        if (!t.next(tok) || !parse_double(tok, p[k]))
          throw InvalidInput("STL byte " + std::to_string(t.offset()) + ": a vertex needs 3 coordinates");
      loop.push_back(static_cast<int64_t>(soup.points.size()));
      soup.points.push_back(p);
      check_limit(soup.points.size(), opt.max_vertices, "STL vertices", "max_vertices");
    } else if (tok == "loop") {
      in_loop = true;
      loop.clear();
    } else if (tok == "endloop") {
      if (!in_loop) throw InvalidInput("STL byte " + std::to_string(t.offset()) + ": 'endloop' without 'outer loop'");
      in_loop = false;
      soup.polygons.push_back(loop);
      check_limit(soup.polygons.size(), opt.max_faces, "STL facets", "max_faces");
    }
    // solid/facet/normal (and its 3 numbers)/outer/endfacet/endsolid: structure only.
  }
  if (in_loop) throw InvalidInput("STL: the file ends inside a facet");
  return soup;
}

}  // namespace wq::detail
