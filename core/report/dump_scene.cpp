#include "core/report/dump_scene.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/common/errors.h"

namespace wq {

namespace {

// The PLY subset the dumps use: one vertex element of scalar properties and
// an optional face element whose first property is the index list, ascii or
// binary little endian.
struct PlyProperty {
  std::string name, type;
  bool list = false;
  std::string count_type;
};
struct PlyElement {
  std::string name;
  size_t count = 0;
  std::vector<PlyProperty> props;
};
struct PlyData {
  std::vector<std::vector<double>> vertex;  // per vertex, per property
  std::vector<std::string> vertex_props;
  std::vector<std::vector<int>> faces;
};

size_t type_size(const std::string& t, const std::string& file) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  throw InvalidInput(file + ": unknown PLY type '" + t + "'");
}

double read_binary(std::istream& in, const std::string& t, const std::string& file) {
  char b[8];
  const size_t n = type_size(t, file);
  if (!in.read(b, std::streamsize(n))) throw InvalidInput(file + ": truncated PLY data");
  auto get = [&](auto v) {
    std::memcpy(&v, b, sizeof v);
    return double(v);
  };
  if (t == "char" || t == "int8") return get(int8_t{});
  if (t == "uchar" || t == "uint8") return get(uint8_t{});
  if (t == "short" || t == "int16") return get(int16_t{});
  if (t == "ushort" || t == "uint16") return get(uint16_t{});
  if (t == "int" || t == "int32") return get(int32_t{});
  if (t == "uint" || t == "uint32") return get(uint32_t{});
  if (t == "float" || t == "float32") return get(float{});
  return get(double{});
}

PlyData read_ply(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InvalidInput("cannot open " + file);
  std::string line, format;
  std::getline(in, line);
  if (line.rfind("ply", 0) != 0) throw InvalidInput(file + ": not a PLY file");
  std::vector<PlyElement> elements;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      ls >> format;
    } else if (word == "element") {
      PlyElement e;
      ls >> e.name >> e.count;
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) throw InvalidInput(file + ": property before any element");
      PlyProperty p;
      ls >> p.type;
      if (p.type == "list") {
        p.list = true;
        ls >> p.count_type >> p.type;
      }
      ls >> p.name;
      elements.back().props.push_back(p);
    } else if (word == "end_header") {
      break;
    }
  }
  const bool ascii = format == "ascii";
  if (!ascii && format != "binary_little_endian")
    throw InvalidInput(file + ": PLY format '" + format + "' is not ascii or binary_little_endian");
  PlyData d;
  for (const auto& e : elements) {
    const bool is_vertex = e.name == "vertex";
    if (is_vertex)
      for (const auto& p : e.props) d.vertex_props.push_back(p.name);
    for (size_t i = 0; i < e.count; ++i) {
      std::vector<double> values;
      std::vector<int> list;
      std::istringstream ls;
      if (ascii) {
        if (!std::getline(in, line)) throw InvalidInput(file + ": truncated PLY data in element " + e.name);
        ls.str(line);
      }
      for (size_t k = 0; k < e.props.size(); ++k) {
        const auto& p = e.props[k];
        auto scalar = [&](const std::string& t) {
          if (!ascii) return read_binary(in, t, file);
          double v;
          if (!(ls >> v)) throw InvalidInput(file + ": bad value in element " + e.name + " " + std::to_string(i));
          return v;
        };
        if (p.list) {
          const double n = scalar(p.count_type);
          if (n < 0 || n > 1024) throw InvalidInput(file + ": list of " + std::to_string(n) + " entries");
          std::vector<int> items;
          for (int j = 0; j < int(n); ++j) items.push_back(int(scalar(p.type)));
          if (k == 0) list = items;
        } else {
          values.push_back(scalar(p.type));
        }
      }
      if (is_vertex)
        d.vertex.push_back(std::move(values));
      else if (e.name == "face")
        d.faces.push_back(std::move(list));
    }
  }
  return d;
}

int column(const PlyData& d, const std::string& name, const std::string& file) {
  auto it = std::find(d.vertex_props.begin(), d.vertex_props.end(), name);
  if (it == d.vertex_props.end()) throw InvalidInput(file + ": no vertex property '" + name + "'");
  return int(it - d.vertex_props.begin());
}

Eigen::Vector3f wave_color(double cc, const PictureStyle& style) {
  const float t = float(std::clamp(cc, -1.0, 1.0));
  return t < 0 ? Eigen::Vector3f(style.wave_mid + (-t) * (style.wave_low - style.wave_mid))
               : Eigen::Vector3f(style.wave_mid + t * (style.wave_high - style.wave_mid));
}

}  // namespace

Scene wave_scene_from_dump(const std::string& dir, const PictureStyle& style) {
  namespace fs = std::filesystem;
  const std::string wave_file = (fs::path(dir) / "wave_cc.ply").string();
  const PlyData wave = read_ply(wave_file);
  const int cx = column(wave, "x", wave_file), cy = column(wave, "y", wave_file), cz = column(wave, "z", wave_file);
  const int ccc = column(wave, "cc", wave_file);
  Scene s;
  std::vector<double> cc;
  for (const auto& v : wave.vertex) {
    s.positions.emplace_back(v[cx], v[cy], v[cz]);
    cc.push_back(v[ccc]);
  }
  const int nv = int(s.positions.size());
  for (size_t f = 0; f < wave.faces.size(); ++f) {
    const auto& ids = wave.faces[f];
    for (int id : ids)
      if (id < 0 || id >= nv)
        throw InvalidInput(wave_file + ": face " + std::to_string(f) + " names vertex " + std::to_string(id));
    for (size_t k = 1; k + 1 < ids.size(); ++k) {
      Scene::Triangle t;
      t.v = {ids[0], ids[k], ids[k + 1]};
      for (int j = 0; j < 3; ++j) t.color[j] = wave_color(cc[t.v[j]], style);
      s.triangles.push_back(t);
    }
  }

  const std::string edges_file = (fs::path(dir) / "quasi_dual_edges.obj").string();
  if (fs::exists(edges_file)) {
    std::ifstream in(edges_file);
    std::vector<Eigen::Vector3d> pts;
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::string tag;
      ls >> tag;
      if (tag == "v") {
        Eigen::Vector3d p;
        ls >> p.x() >> p.y() >> p.z();
        pts.push_back(p);
      } else if (tag == "l") {
        std::vector<long> ids;
        long id;
        while (ls >> id) ids.push_back(id > 0 ? id - 1 : long(pts.size()) + id);
        for (size_t k = 0; k + 1 < ids.size(); ++k) {
          if (ids[k] < 0 || ids[k + 1] < 0 || ids[k] >= long(pts.size()) || ids[k + 1] >= long(pts.size()))
            throw InvalidInput(edges_file + ": a line names a vertex that is not there");
          s.lines.push_back({pts[ids[k]], pts[ids[k + 1]], style.quasi_dual_edge, style.quasi_dual_width_px});
        }
      }
    }
  }

  const std::string crit_file = (fs::path(dir) / "msc_critical_points.ply").string();
  if (fs::exists(crit_file)) {
    const PlyData crit = read_ply(crit_file);
    const int x = column(crit, "x", crit_file), y = column(crit, "y", crit_file), z = column(crit, "z", crit_file);
    const int kind = column(crit, "kind", crit_file);
    for (const auto& v : crit.vertex) {
      const int k = int(v[kind]);
      if (k == 1) continue;  // saddles: the paper's figures show the extrema only
      s.markers.push_back({Eigen::Vector3d(v[x], v[y], v[z]), k == 2 ? style.maximum : style.minimum,
                           style.extremum_radius_px});
    }
  }
  return s;
}

}  // namespace wq
