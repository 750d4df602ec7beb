#include "core/msc/dump.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/common/errors.h"

namespace wq {

namespace {

std::ofstream open_for_writing(const std::filesystem::path& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InvalidInput("msc dump: cannot write " + path.string());
  out.precision(10);
  return out;
}

void check_written(const std::ofstream& out, const std::filesystem::path& path) {
  if (!out) throw InvalidInput("msc dump: writing " + path.string() + " failed");
}

template <typename T>
void put(std::ofstream& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.write(bytes, sizeof(T));
}

// A well-spread colour per chart id (golden-ratio hue steps).
std::array<uint8_t, 3> chart_colour(int id) {
  if (id < 0) return {90, 90, 90};
  const double h = std::fmod(0.618033988749895 * id, 1.0) * 6.0;
  const double x = 1.0 - std::abs(std::fmod(h, 2.0) - 1.0);
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(h)) {
    case 0: r = 1, g = x; break;
    case 1: r = x, g = 1; break;
    case 2: g = 1, b = x; break;
    case 3: g = x, b = 1; break;
    case 4: r = x, b = 1; break;
    default: r = 1, b = x; break;
  }
  auto c = [](double t) { return static_cast<uint8_t>(60 + 195 * t); };
  return {c(r), c(g), c(b)};
}

}  // namespace

void dump_msc(const std::string& dir, const Surface& surface, const QuasiDualComplex& complex) {
  const TriMesh& mesh = surface.mesh;
  if (complex.face_chart.size() != mesh.n_faces())
    throw InvalidInput("msc dump: the complex has " + std::to_string(complex.face_chart.size()) +
                       " face labels for a surface of " + std::to_string(mesh.n_faces()) + " faces");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InvalidInput("msc dump: cannot create directory " + dir + ": " + ec.message());
  const std::filesystem::path base(dir);
  auto input_point = [&](const Eigen::Vector3d& p) { return surface.to_unit.to_input(p); };
  auto vertex_point = [&](int v) { return input_point(to_eigen(mesh.point(mesh.vertex_handle(v)))); };

  {
    const auto path = base / "msc_critical_points.ply";
    auto out = open_for_writing(path);
    out << "ply\nformat ascii 1.0\ncomment wavequad critical points: kind 0 min, 1 saddle, 2 max\n"
        << "element vertex " << complex.critical_points.size() << "\n"
        << "property float x\nproperty float y\nproperty float z\nproperty uchar kind\n"
        << "property uchar multiplicity\nproperty uchar on_boundary\n"
        << "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
    for (const CriticalPoint& cp : complex.critical_points) {
      const Eigen::Vector3d p = vertex_point(cp.vertex);
      const int kind = cp.kind == CriticalKind::Minimum ? 0 : cp.kind == CriticalKind::Saddle ? 1 : 2;
      static const int colour[3][3] = {{40, 80, 255}, {40, 200, 40}, {255, 50, 40}};
      out << p[0] << ' ' << p[1] << ' ' << p[2] << ' ' << kind << ' ' << cp.multiplicity << ' '
          << int(cp.on_boundary) << ' ' << colour[kind][0] << ' ' << colour[kind][1] << ' '
          << colour[kind][2] << '\n';
    }
    check_written(out, path);
  }
  {
    const auto path = base / "msc_separatrices.obj";
    auto out = open_for_writing(path);
    out << "# wavequad Morse-Smale separatrices (ascending: saddle to maximum; descending: to minimum)\n";
    size_t next = 1;
    for (int pass = 0; pass < 2; ++pass) {
      const bool ascending = pass == 0;
      out << "g " << (ascending ? "ascending" : "descending") << "\n";
      for (const Separatrix& sep : complex.separatrices) {
        if (sep.ascending != ascending || sep.points.size() < 2) continue;
        for (const auto& q : sep.points) {
          const Eigen::Vector3d p = input_point(q);
          out << "v " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
        }
        out << 'l';
        for (size_t i = 0; i < sep.points.size(); ++i) out << ' ' << next + i;
        out << '\n';
        next += sep.points.size();
      }
    }
    check_written(out, path);
  }
  {
    const auto path = base / "quasi_dual_edges.obj";
    auto out = open_for_writing(path);
    out << "# wavequad quasi-dual edges (chart sides), one polyline per edge id\n";
    size_t next = 1;
    for (size_t i = 0; i < complex.edges.size(); ++i) {
      const QuasiDualEdge& e = complex.edges[i];
      if (e.vertices.size() < 2) continue;
      out << "o edge_" << i << (e.on_feature ? "_feature" : "") << '\n';
      for (int v : e.vertices) {
        const Eigen::Vector3d p = vertex_point(v);
        out << "v " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
      }
      out << 'l';
      for (size_t k = 0; k < e.vertices.size(); ++k) out << ' ' << next + k;
      out << '\n';
      next += e.vertices.size();
    }
    check_written(out, path);
  }
  {
    const auto path = base / "charts.ply";
    auto out = open_for_writing(path);
    out << "ply\nformat binary_little_endian 1.0\ncomment wavequad quasi-dual charts (-1: invalid region)\n"
        << "element vertex " << mesh.n_vertices() << "\n"
        << "property float x\nproperty float y\nproperty float z\n"
        << "element face " << mesh.n_faces() << "\n"
        << "property list uchar int vertex_indices\nproperty int chart\n"
        << "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
    for (auto vh : mesh.vertices()) {
      const Eigen::Vector3d p = vertex_point(vh.idx());
      for (int k = 0; k < 3; ++k) put<float>(out, static_cast<float>(p[k]));
    }
    for (auto fh : mesh.faces()) {
      std::vector<int> ids;
      for (auto vh : mesh.fv_range(fh)) ids.push_back(vh.idx());
      put<uint8_t>(out, static_cast<uint8_t>(ids.size()));
      for (int id : ids) put<int32_t>(out, id);
      const int chart = complex.face_chart[fh.idx()];
      put<int32_t>(out, chart);
      for (uint8_t c : chart_colour(chart)) put<uint8_t>(out, c);
    }
    check_written(out, path);
  }
}

}  // namespace wq
