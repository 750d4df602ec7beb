#include "core/msc/node_stars.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/common/errors.h"
#include "core/field/frames.h"
#include "core/field/geometry.h"
#include "core/field/tangent_space.h"
#include "core/msc/quasi_dual.h"

namespace wq {

namespace {

void need(size_t have, size_t want, const char* what) {
  if (have != want)
    throw InvalidInput(std::string("node stars: ") + what + " has " + std::to_string(have) +
                       " entries for " + std::to_string(want) + " mesh elements");
}

// Interior PL extrema, and feature vertices above or below all their
// feature neighbours (a superset of the extrema the complex takes along
// feature lines), and corners.
std::vector<int> extrema_of(const TriMesh& mesh, const FieldResult& fields, const std::vector<double>& F) {
  std::vector<int> kind;
  classify_pl_critical_points(mesh, F, &kind);
  const auto& feat = fields.features;
  const bool has_features = !feat.edge_is_feature.empty();
  std::vector<int> out;
  for (auto vh : mesh.vertices()) {
    const int v = vh.idx();
    if (kind[v] == -1 || kind[v] == 1 ||
        (!feat.vertex_is_corner.empty() && feat.vertex_is_corner[v])) {
      out.push_back(v);
      continue;
    }
    if (!has_features || feat.vertex_is_feature.empty() || !feat.vertex_is_feature[v]) continue;
    int above = 0, below = 0;
    for (auto h : mesh.voh_range(vh)) {
      if (!feat.edge_is_feature[mesh.edge_handle(h).idx()]) continue;
      const int w = mesh.to_vertex_handle(h).idx();
      (F[w] != F[v] ? F[w] > F[v] : w > v) ? ++above : ++below;
    }
    if (above + below > 0 && (above == 0 || below == 0)) out.push_back(v);
  }
  return out;
}

}  // namespace

NodeStarResult split_node_stars(Surface& surface, FieldResult& fields, WaveResult& wave,
                                const NodeStarOptions& options, StageContext& ctx) {
  NodeStarResult result;
  if (options.rounds < 0) throw InvalidInput("node stars: rounds must be >= 0");
  TriMesh& mesh = surface.mesh;
  for (int round = 0; round < options.rounds; ++round) {
    ctx.check_cancelled();
    const size_t nv = mesh.n_vertices(), ne = mesh.n_edges(), nf = mesh.n_faces();
    need(wave.f.size(), nv, "the wave");
    need(fields.cross.vertex_angle.size(), nv, "the cross field");
    need(fields.sizes.log_mu.size(), ne, "log mu");
    need(fields.sizes.log_eta.size(), ne, "log eta");
    need(fields.frames.angle.size(), ne, "edge frame angles");
    need(fields.frames.matching.size(), ne, "edge matchings");
    std::vector<double> F(nv);
    for (size_t v = 0; v < nv; ++v) F[v] = wave.f[v][0];
    const std::vector<int> nodes = extrema_of(mesh, fields, F);
    if (round == 0) result.extrema = static_cast<int>(nodes.size());

    std::vector<uint8_t> face_marked(nf, 0);
    std::vector<int> faces;
    for (int v : nodes)
      for (auto fh : mesh.vf_range(TriMesh::VertexHandle(v)))
        if (!face_marked[fh.idx()]) face_marked[fh.idx()] = 1, faces.push_back(fh.idx());
    if (faces.empty()) break;

    // Cross directions as 3D vectors: the tangent angle coordinates of every
    // vertex whose star changes are rebuilt below.
    std::vector<Eigen::Vector3d> cross_dir(nv);
    for (size_t v = 0; v < nv; ++v)
      cross_dir[v] = tangent_vector(mesh, fields.tangents, static_cast<int>(v), fields.cross.vertex_angle[v]);

    auto& sizes = fields.sizes;
    auto& feat = fields.features;
    auto& curv = fields.curvature;
    for (int f : faces) {
      const auto fh = TriMesh::FaceHandle(f);
      int corner[3], k = 0;
      double log_size = 0;
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      double cc = 0;
      for (auto heh : mesh.fh_range(fh)) {
        corner[k++] = mesh.to_vertex_handle(heh).idx();
        const int e = mesh.edge_handle(heh).idx();
        log_size += 0.5 * (sizes.log_mu[e] + sizes.log_eta[e]) / 3.0;
      }
      for (int c : corner) {
        centroid += to_eigen(mesh.point(TriMesh::VertexHandle(c))) / 3.0;
        cc += wave.f[c][0] / 3.0;
      }
      const Eigen::Vector3d n = face_normal(mesh, fh);
      Eigen::Vector3d dir = cross_dir[corner[0]] - cross_dir[corner[0]].dot(n) * n;
      if (dir.squaredNorm() < 1e-24) dir = to_eigen(mesh.point(TriMesh::VertexHandle(corner[1]))) - centroid;
      dir.normalize();

      const size_t edges_before = mesh.n_edges(), faces_before = mesh.n_faces();
      const auto vh = mesh.add_vertex(to_om(centroid));
      mesh.split(fh, vh);
      if (mesh.n_edges() != edges_before + 3 || mesh.n_faces() != faces_before + 2)
        throw NumericalFailure("node stars: splitting face " + std::to_string(f) + " did not add 3 edges and 2 faces");
      ++result.split_faces;

      cross_dir.push_back(dir);
      wave.f.push_back(Eigen::Vector4d(cc, 0, 0, 0));
      if (!wave.vertex_residual.empty()) wave.vertex_residual.push_back(0.0);
      for (int i = 0; i < 3; ++i) {
        sizes.log_mu.push_back(log_size);
        sizes.log_eta.push_back(log_size);
        if (!feat.edge_is_feature.empty()) feat.edge_is_feature.push_back(0);
      }
      if (!feat.vertex_is_feature.empty()) feat.vertex_is_feature.push_back(0);
      if (!feat.vertex_is_corner.empty()) feat.vertex_is_corner.push_back(0);
      if (!feat.vertex_tangent_angle.empty())
        feat.vertex_tangent_angle.push_back(std::numeric_limits<double>::quiet_NaN());
      if (!fields.cross.vertex_is_constrained.empty()) fields.cross.vertex_is_constrained.push_back(0);
      if (!curv.k_max.empty()) curv.k_max.push_back(curv.k_max[corner[0]]);
      if (!curv.k_min.empty()) curv.k_min.push_back(curv.k_min[corner[0]]);
      if (!curv.max_dir_angle.empty()) curv.max_dir_angle.push_back(0.0);
      if (!curv.confidence.empty()) curv.confidence.push_back(curv.confidence[corner[0]]);
      if (surface.input_face_of.size() == faces_before) {
        const int parent = surface.input_face_of[f];
        surface.input_face_of.push_back(parent);
        surface.input_face_of.push_back(parent);
      }
      if (surface.input_vertex_of.size() + 1 == mesh.n_vertices()) surface.input_vertex_of.push_back(-1);
    }

    // Angle coordinates, the cross field in them, frames and matchings.
    fields.tangents = build_tangent_spaces(mesh);
    fields.cross.vertex_angle.resize(mesh.n_vertices());
    for (size_t v = 0; v < mesh.n_vertices(); ++v)
      fields.cross.vertex_angle[v] = tangent_angle(mesh, fields.tangents, static_cast<int>(v), cross_dir[v]);
    // Old edges keep their frames exactly: recomputed, an edge along a field
    // direction may flip its representative (psi 0 <-> pi/2 by rounding),
    // which would swap mu and eta on it.
    EdgeFrames frames = compute_edge_frames(mesh, fields.tangents, fields.cross.vertex_angle, feat);
    std::copy(fields.frames.angle.begin(), fields.frames.angle.begin() + ne, frames.angle.begin());
    std::copy(fields.frames.matching.begin(), fields.frames.matching.begin() + ne, frames.matching.begin());
    fields.frames = std::move(frames);
  }
  ctx.log().debug("msc: split the stars of {} extrema ({} faces)", result.extrema, result.split_faces);
  return result;
}

}  // namespace wq
