#include "core/field/dump.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/common/errors.h"
#include "core/field/geometry.h"
#include "core/field/tangent_space.h"

namespace wq {

namespace {

std::ofstream open_out(const std::filesystem::path& p) {
  std::ofstream out(p);
  if (!out) throw InvalidInput("cannot write " + p.string());
  out.precision(9);
  return out;
}

void write_segments(const std::filesystem::path& p, const std::vector<Eigen::Vector3d>& ends) {
  auto out = open_out(p);
  out << "ply\nformat ascii 1.0\nelement vertex " << ends.size() << "\nproperty float x\n"
      << "property float y\nproperty float z\nelement edge " << ends.size() / 2
      << "\nproperty int vertex1\nproperty int vertex2\nend_header\n";
  for (const auto& q : ends) out << q[0] << ' ' << q[1] << ' ' << q[2] << '\n';
  for (size_t i = 0; i + 1 < ends.size(); i += 2) out << i << ' ' << i + 1 << '\n';
  if (!out) throw InvalidInput("cannot write " + p.string());
}

}  // namespace

void dump_fields(const std::string& dir, const Surface& s, const FieldResult& r) {
  const TriMesh& m = s.mesh;
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InvalidInput("cannot create dump directory " + dir + ": " + ec.message());
  const int nv = static_cast<int>(m.n_vertices());
  if (r.cross.vertex_angle.size() != static_cast<size_t>(nv) ||
      r.sizes.log_mu.size() != m.n_edges() || r.frames.matching.size() != m.n_edges())
    throw InvalidInput("dump_fields: the fields do not belong to this surface");
  const double to_input = s.to_unit.length_to_input(1.0);

  // Per-vertex cross direction (3D) and the sizes along X_v and Y_v: the
  // mean over incident edges with the matching's parity swap.
  std::vector<Eigen::Vector3d> dir_x(nv, Eigen::Vector3d::Zero());
  std::vector<double> mu(nv, 0), eta(nv, 0), local_h(nv, 0);
  for (auto v : m.vertices()) {
    if (m.is_isolated(v)) continue;
    double a = r.cross.vertex_angle[v.idx()];
    a = std::fmod(a, kPi / 2);
    if (a < 0) a += kPi / 2;  // representative inside the wedge, also at boundaries
    dir_x[v.idx()] = tangent_vector(m, r.tangents, v.idx(), a);
    double lm = 0, le = 0, h = 0;
    int deg = 0;
    for (auto oh : m.voh_range(v)) {
      auto e = m.edge_handle(oh);
      int side = m.halfedge_handle(e, 0) == oh ? 0 : 1;
      bool odd = r.frames.matching[e.idx()][side] & 1;
      lm += odd ? r.sizes.log_eta[e.idx()] : r.sizes.log_mu[e.idx()];
      le += odd ? r.sizes.log_mu[e.idx()] : r.sizes.log_eta[e.idx()];
      h += m.calc_edge_length(e);
      ++deg;
    }
    // dir_x is the representative reduced to [0, pi/2); it is X_v rotated by
    // k quarter turns, which swaps the sizes when k is odd.
    int k = static_cast<int>(std::lround((r.cross.vertex_angle[v.idx()] - a) / (kPi / 2)));
    if (k & 1) std::swap(lm, le);
    mu[v.idx()] = std::exp(lm / deg) * to_input;
    eta[v.idx()] = std::exp(le / deg) * to_input;
    local_h[v.idx()] = h / deg;
  }
  std::vector<double> face_index(m.n_faces(), 0.0);
  for (const auto& sg : r.cross.singularities) face_index[sg.face] = sg.index;

  {
    auto p = fs::path(dir) / "fields.ply";
    auto out = open_out(p);
    out << "ply\nformat ascii 1.0\ncomment wavequad fields: cross direction, sizes in input units\n"
        << "element vertex " << nv << "\nproperty float x\nproperty float y\nproperty float z\n"
        << "property float cx\nproperty float cy\nproperty float cz\n"
        << "property float mu\nproperty float eta\n"
        << "property uchar feature\nproperty uchar corner\n"
        << "element face " << m.n_faces() << "\nproperty list uchar int vertex_indices\n"
        << "property float singularity\nend_header\n";
    for (int v = 0; v < nv; ++v) {
      Eigen::Vector3d q = s.to_unit.to_input(point(m, v));
      const auto& d = dir_x[v];
      out << q[0] << ' ' << q[1] << ' ' << q[2] << ' ' << d[0] << ' ' << d[1] << ' ' << d[2] << ' '
          << mu[v] << ' ' << eta[v] << ' ' << int(r.features.vertex_is_feature.empty() ? 0 : r.features.vertex_is_feature[v])
          << ' ' << int(r.features.vertex_is_corner.empty() ? 0 : r.features.vertex_is_corner[v]) << '\n';
    }
    for (auto f : m.faces()) {
      int c[3];
      face_corners(m, f, c);
      out << "3 " << c[0] << ' ' << c[1] << ' ' << c[2] << ' ' << face_index[f.idx()] << '\n';
    }
    if (!out) throw InvalidInput("cannot write " + p.string());
  }
  {
    std::vector<Eigen::Vector3d> ends;
    const auto normals = vertex_normals(m);
    for (int v = 0; v < nv; ++v) {
      if (dir_x[v].squaredNorm() == 0) continue;
      Eigen::Vector3d c = point(m, v);
      double len = 0.4 * local_h[v];
      Eigen::Vector3d x = dir_x[v], y = normals[v].cross(x).normalized();
      for (const auto& d : {x, y}) {
        ends.push_back(s.to_unit.to_input(c - len * d));
        ends.push_back(s.to_unit.to_input(c + len * d));
      }
    }
    write_segments(fs::path(dir) / "cross.ply", ends);
  }
  {
    std::vector<Eigen::Vector3d> ends;
    for (auto e : m.edges()) {
      if (r.features.edge_is_feature.empty() || !r.features.edge_is_feature[e.idx()]) continue;
      auto h = m.halfedge_handle(e, 0);
      ends.push_back(s.to_unit.to_input(point(m, m.from_vertex_handle(h))));
      ends.push_back(s.to_unit.to_input(point(m, m.to_vertex_handle(h))));
    }
    write_segments(fs::path(dir) / "features.ply", ends);
  }
}

}  // namespace wq
