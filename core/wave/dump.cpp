#include "core/wave/dump.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/common/errors.h"

namespace wq {

namespace {

using Rgb = std::array<uint8_t, 3>;

uint8_t channel(double x) { return static_cast<uint8_t>(std::lround(255.0 * std::clamp(x, 0.0, 1.0))); }

// Diverging map for a value in [-1, 1].
Rgb diverging(double t) {
  t = std::clamp(t, -1.0, 1.0);
  if (t < 0) return {channel(1 + t), channel(1 + t), 255};
  return {255, channel(1 - t), channel(1 - t)};
}

// Blue -> green -> red for t in [0, 1].
Rgb heat(double t) {
  t = std::clamp(t, 0.0, 1.0);
  if (t < 0.5) return {0, channel(2 * t), channel(1 - 2 * t)};
  return {channel(2 * t - 1), channel(2 - 2 * t), 0};
}

template <typename T>
void put(std::ofstream& out, T value) {
  // PLY binary_little_endian; the targets we build for are little-endian.
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.write(bytes, sizeof(T));
}

void write_ply(const std::filesystem::path& path, const Surface& surface, const WaveResult& wave,
               const std::vector<Rgb>& colour) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InvalidInput("wave dump: cannot write " + path.string());
  const TriMesh& mesh = surface.mesh;
  out << "ply\nformat binary_little_endian 1.0\ncomment wavequad wave (cc) and eq. 19 residual\n"
      << "element vertex " << mesh.n_vertices() << "\n"
      << "property float x\nproperty float y\nproperty float z\n"
      << "property float cc\nproperty float residual\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      << "element face " << mesh.n_faces() << "\n"
      << "property list uchar int vertex_indices\nend_header\n";
  for (auto vh : mesh.vertices()) {
    const int v = vh.idx();
    const Eigen::Vector3d p = surface.to_unit.to_input(to_eigen(mesh.point(vh)));
    for (int k = 0; k < 3; ++k) put<float>(out, static_cast<float>(p[k]));
    put<float>(out, static_cast<float>(wave.f[v][0]));
    put<float>(out, static_cast<float>(wave.vertex_residual[v]));
    for (uint8_t c : colour[v]) put<uint8_t>(out, c);
  }
  for (auto fh : mesh.faces()) {
    std::vector<int> ids;
    for (auto vh : mesh.fv_range(fh)) ids.push_back(vh.idx());
    put<uint8_t>(out, static_cast<uint8_t>(ids.size()));
    for (int id : ids) put<int32_t>(out, id);
  }
  if (!out) throw InvalidInput("wave dump: writing " + path.string() + " failed");
}

}  // namespace

void dump_wave(const std::string& dir, const Surface& surface, const WaveResult& wave) {
  const size_t nv = surface.mesh.n_vertices();
  if (wave.f.size() != nv || wave.vertex_residual.size() != nv)
    throw InvalidInput("wave dump: the wave has " + std::to_string(wave.f.size()) +
                       " values for a surface of " + std::to_string(nv) + " vertices");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InvalidInput("wave dump: cannot create directory " + dir + ": " + ec.message());

  std::vector<Rgb> by_cc(nv), by_residual(nv);
  // Residual colours over [max - 6, max] decades, so the worst places stand out.
  double max_log = -30;
  for (double r : wave.vertex_residual) max_log = std::max(max_log, std::log10(std::max(r, 1e-30)));
  for (size_t v = 0; v < nv; ++v) {
    by_cc[v] = diverging(wave.f[v][0]);
    const double l = std::log10(std::max(wave.vertex_residual[v], 1e-30));
    by_residual[v] = heat((l - (max_log - 6.0)) / 6.0);
  }
  const std::filesystem::path base(dir);
  write_ply(base / "wave_cc.ply", surface, wave, by_cc);
  write_ply(base / "wave_residual.ply", surface, wave, by_residual);
}

}  // namespace wq
