// Format detection, read/write dispatch, the writers, and mesh -> soup.
#include "core/mesh/io.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/common/errors.h"
#include "core/mesh/readers.h"

namespace wq {

namespace {

std::string lower_extension(const std::string& path) {
  size_t slash = path.find_last_of("/\\");
  size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }

// First token of the first line that is neither blank nor a '#' comment.
std::string_view first_token(std::string_view s) {
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    if (i < s.size() && s[i] == '#') {
      while (i < s.size() && s[i] != '\n') ++i;
      continue;
    }
    size_t b = i;
    while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    return s.substr(b, i - b);
  }
  return {};
}

void append_double(std::string& out, double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back to v
  out.append(buf, r.ptr);
}

void append_int(std::string& out, int64_t v) {
  char buf[24];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

std::string write_obj(const PolygonSoup& s) {
  std::string out = "# wavequad\n";
  out.reserve(s.points.size() * 40 + s.polygons.size() * 24);
  for (const auto& p : s.points) {
    out += "v ";
    append_double(out, p[0]);
    out += ' ';
    append_double(out, p[1]);
    out += ' ';
    append_double(out, p[2]);
    out += '\n';
  }
  for (const auto& f : s.polygons) {
    out += 'f';
    for (int64_t i : f) {
      out += ' ';
      append_int(out, i + 1);
    }
    out += '\n';
  }
  return out;
}

std::string write_off(const PolygonSoup& s) {
  std::string out = "OFF\n";
  append_int(out, int64_t(s.points.size()));
  out += ' ';
  append_int(out, int64_t(s.polygons.size()));
  out += " 0\n";
  for (const auto& p : s.points) {
    append_double(out, p[0]);
    out += ' ';
    append_double(out, p[1]);
    out += ' ';
    append_double(out, p[2]);
    out += '\n';
  }
  for (const auto& f : s.polygons) {
    append_int(out, int64_t(f.size()));
    for (int64_t i : f) {
      out += ' ';
      append_int(out, i);
    }
    out += '\n';
  }
  return out;
}

std::string write_ply(const PolygonSoup& s) {
  size_t max_corners = 0;
  for (const auto& f : s.polygons) max_corners = std::max(max_corners, f.size());
  const bool wide_count = max_corners > 255;
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\ncomment wavequad\nelement vertex " << s.points.size()
    << "\nproperty double x\nproperty double y\nproperty double z\nelement face " << s.polygons.size()
    << "\nproperty list " << (wide_count ? "uint" : "uchar") << " int vertex_indices\nend_header\n";
  std::string out = h.str();
  auto put = [&](const void* p, size_t n) { out.append(static_cast<const char*>(p), n); };
  static_assert(sizeof(double) == 8, "PLY doubles are 8 bytes");
  for (const auto& p : s.points) put(p.data(), 24);  // little-endian host (x86-64, aarch64)
  for (const auto& f : s.polygons) {
    if (wide_count) {
      uint32_t n = static_cast<uint32_t>(f.size());
      put(&n, 4);
    } else {
      uint8_t n = static_cast<uint8_t>(f.size());
      put(&n, 1);
    }
    for (int64_t i : f) {
      if (i < 0 || i > INT32_MAX) throw InvalidInput("PLY writer: vertex index " + std::to_string(i) + " does not fit");
      int32_t v = static_cast<int32_t>(i);
      put(&v, 4);
    }
  }
  return out;
}

// Skips deleted elements (a mesh need not be garbage-collected first).
template <class Mesh>
PolygonSoup mesh_to_soup(const Mesh& m) {
  PolygonSoup s;
  s.points.reserve(m.n_vertices());
  std::vector<int64_t> index(m.n_vertices(), -1);
  for (auto v : m.vertices()) {
    index[size_t(v.idx())] = int64_t(s.points.size());
    s.points.push_back(to_eigen(m.point(v)));
  }
  s.polygons.reserve(m.n_faces());
  for (auto f : m.faces()) {
    std::vector<int64_t> poly;
    for (auto v : m.fv_range(f)) poly.push_back(index[size_t(v.idx())]);
    s.polygons.push_back(std::move(poly));
  }
  return s;
}

}  // namespace

MeshFormat format_from_name(const std::string& path) {
  std::string ext = lower_extension(path);
  if (ext == "obj") return MeshFormat::Obj;
  if (ext == "ply") return MeshFormat::Ply;
  if (ext == "off" || ext == "coff" || ext == "noff") return MeshFormat::Off;
  if (ext == "stl") return MeshFormat::Stl;
  if (ext == "drc" || ext == "draco") return MeshFormat::Draco;
  return MeshFormat::Unknown;
}

MeshFormat format_from_content(std::string_view b) {
  if (starts_with(b, "DRACO")) return MeshFormat::Draco;
  if (starts_with(b, "ply\n") || starts_with(b, "ply\r")) return MeshFormat::Ply;
  if (b.size() >= 84) {
    uint32_t n;
    std::memcpy(&n, b.data() + 80, 4);
    if (84 + 50 * uint64_t(n) == b.size()) return MeshFormat::Stl;  // binary STL, whatever its header says
  }
  if (starts_with(b, "solid") && b.substr(0, 4096).find("facet") != std::string_view::npos) return MeshFormat::Stl;
  std::string_view t = first_token(b.substr(0, 1 << 16));
  if (t.size() >= 3 && t.substr(t.size() - 3) == "OFF" && t.size() <= 8) return MeshFormat::Off;
  static const char* obj_words[] = {"v", "vt", "vn", "f", "o", "g", "s", "mtllib", "usemtl", "vp", "l"};
  for (const char* w : obj_words)
    if (t == w) return MeshFormat::Obj;
  return MeshFormat::Unknown;
}

const char* format_name(MeshFormat f) {
  switch (f) {
    case MeshFormat::Obj: return "OBJ";
    case MeshFormat::Ply: return "PLY";
    case MeshFormat::Off: return "OFF";
    case MeshFormat::Stl: return "STL";
    case MeshFormat::Draco: return "Draco";
    case MeshFormat::Unknown: break;
  }
  return "unknown";
}

PolygonSoup read_mesh_bytes(std::string_view bytes, const std::string& name_hint, const ReadOptions& opt) {
  detail::check_limit(bytes.size(), opt.max_file_bytes, "mesh bytes", "max_file_bytes");
  MeshFormat f = format_from_content(bytes);
  if (f == MeshFormat::Unknown) f = format_from_name(name_hint);
  PolygonSoup soup;
  switch (f) {
    case MeshFormat::Obj: soup = detail::read_obj(bytes, opt); break;
    case MeshFormat::Ply: soup = detail::read_ply(bytes, opt); break;
    case MeshFormat::Off: soup = detail::read_off(bytes, opt); break;
    case MeshFormat::Stl: soup = detail::read_stl(bytes, opt); break;
    case MeshFormat::Draco:
      soup = decode_draco(bytes);
      detail::check_limit(soup.points.size(), opt.max_vertices, "Draco vertices", "max_vertices");
      detail::check_limit(soup.polygons.size(), opt.max_faces, "Draco faces", "max_faces");
      break;
    case MeshFormat::Unknown:
      throw InvalidInput("'" + name_hint + "': not a mesh format this reads (OBJ, PLY, OFF, STL, Draco)");
  }
  return soup;
}

PolygonSoup read_mesh(const std::string& path, const ReadOptions& opt) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw InvalidInput("cannot open '" + path + "': " + std::strerror(errno));
  std::streamoff size = in.tellg();
  if (size < 0) throw InvalidInput("cannot read '" + path + "'");
  detail::check_limit(static_cast<uint64_t>(size), opt.max_file_bytes, ("file '" + path + "' bytes").c_str(),
                      "max_file_bytes");
  std::string bytes(static_cast<size_t>(size), '\0');
  in.seekg(0);
  if (!in.read(bytes.data(), size)) throw InvalidInput("cannot read '" + path + "'");
  try {
    return read_mesh_bytes(bytes, path, opt);
  } catch (const LimitExceeded& e) {
    throw LimitExceeded("'" + path + "': " + e.what());
  } catch (const Unsupported& e) {
    throw Unsupported("'" + path + "': " + e.what());
  } catch (const InvalidInput& e) {
    throw InvalidInput("'" + path + "': " + e.what());
  }
}

std::string write_mesh_bytes(const PolygonSoup& soup, MeshFormat format, const DracoOptions& draco) {
  switch (format) {
    case MeshFormat::Obj: return write_obj(soup);
    case MeshFormat::Ply: return write_ply(soup);
    case MeshFormat::Off: return write_off(soup);
    case MeshFormat::Draco: return encode_draco(soup, draco);
    case MeshFormat::Stl: throw Unsupported("writing STL (write OBJ, PLY, OFF or .drc)");
    case MeshFormat::Unknown: break;
  }
  throw InvalidInput("no output format (use a .obj, .ply, .off or .drc name)");
}

void write_mesh(const std::string& path, const PolygonSoup& soup, const DracoOptions& draco) {
  MeshFormat f = format_from_name(path);
  if (f == MeshFormat::Unknown) throw InvalidInput("'" + path + "': unknown output extension (.obj, .ply, .off, .drc)");
  std::string bytes = write_mesh_bytes(soup, f, draco);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InvalidInput("cannot create '" + path + "': " + std::strerror(errno));
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw InvalidInput("cannot write '" + path + "': " + std::strerror(errno));
}

void write_mesh(const std::string& path, const TriMesh& mesh, const DracoOptions& draco) {
  write_mesh(path, to_soup(mesh), draco);
}
void write_mesh(const std::string& path, const QuadMesh& mesh, const DracoOptions& draco) {
  write_mesh(path, to_soup(mesh), draco);
}

PolygonSoup to_soup(const TriMesh& mesh) { return mesh_to_soup(mesh); }
PolygonSoup to_soup(const QuadMesh& mesh) { return mesh_to_soup(mesh); }

}  // namespace wq
