#include "core/msc/local_refinement.h"

#include <algorithm>
#include <array>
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
    throw InvalidInput(std::string("local refinement: ") + what + " has " + std::to_string(have) +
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

// What a local refinement must carry along. Created before the mesh
// changes; new_vertex/new_edge/new_face extend the per-element data as the
// mesh grows; finish() rebuilds the angle coordinates, the cross field in
// them and the frames, keeping the frames of every old edge whose endpoints
// did not change exactly (recomputed, an edge along a field direction may
// flip its representative, psi 0 <-> pi/2 by rounding, which would swap mu
// and eta on it).
class Carrier {
 public:
  Carrier(Surface& surface, FieldResult& fields, WaveResult& wave)
      : surface_(surface), fields_(fields), wave_(wave), mesh_(surface.mesh) {
    const size_t nv = mesh_.n_vertices(), ne = mesh_.n_edges();
    need(wave.f.size(), nv, "the wave");
    need(fields.cross.vertex_angle.size(), nv, "the cross field");
    need(fields.sizes.log_mu.size(), ne, "log mu");
    need(fields.sizes.log_eta.size(), ne, "log eta");
    need(fields.frames.angle.size(), ne, "edge frame angles");
    need(fields.frames.matching.size(), ne, "edge matchings");
    old_edges_ = ne;
    old_ends_.resize(ne);
    for (size_t e = 0; e < ne; ++e) old_ends_[e] = ends(static_cast<int>(e));
    cross_dir_.resize(nv);
    for (size_t v = 0; v < nv; ++v)
      cross_dir_[v] = tangent_vector(mesh_, fields.tangents, static_cast<int>(v), fields.cross.vertex_angle[v]);
  }

  const Eigen::Vector3d& cross_dir(int v) const { return cross_dir_[v]; }

  // A vertex just added to the mesh: its wave value, cross direction, and
  // whether it lies on a feature edge; `like` lends the curvature.
  void new_vertex(double cc, const Eigen::Vector3d& dir, bool on_feature, int like) {
    auto& feat = fields_.features;
    auto& curv = fields_.curvature;
    cross_dir_.push_back(dir);
    wave_.f.push_back(Eigen::Vector4d(cc, 0, 0, 0));
    if (!wave_.vertex_residual.empty()) wave_.vertex_residual.push_back(0.0);
    if (!feat.vertex_is_feature.empty()) feat.vertex_is_feature.push_back(on_feature ? 1 : 0);
    if (!feat.vertex_is_corner.empty()) feat.vertex_is_corner.push_back(0);
    if (!feat.vertex_tangent_angle.empty())
      feat.vertex_tangent_angle.push_back(std::numeric_limits<double>::quiet_NaN());
    if (!fields_.cross.vertex_is_constrained.empty())
      fields_.cross.vertex_is_constrained.push_back(on_feature ? 1 : 0);
    if (!curv.k_max.empty()) curv.k_max.push_back(curv.k_max[like]);
    if (!curv.k_min.empty()) curv.k_min.push_back(curv.k_min[like]);
    if (!curv.max_dir_angle.empty()) curv.max_dir_angle.push_back(0.0);
    if (!curv.confidence.empty()) curv.confidence.push_back(curv.confidence[like]);
    if (surface_.input_vertex_of.size() + 1 == mesh_.n_vertices()) surface_.input_vertex_of.push_back(-1);
  }
  // Per-edge data for the edges the mesh has beyond the data.
  void new_edges(double log_size, bool feature) {
    auto& sizes = fields_.sizes;
    auto& feat = fields_.features;
    while (sizes.log_mu.size() < mesh_.n_edges()) {
      sizes.log_mu.push_back(log_size);
      sizes.log_eta.push_back(log_size);
      if (!feat.edge_is_feature.empty()) feat.edge_is_feature.push_back(feature ? 1 : 0);
    }
  }
  void finish() {
    fields_.tangents = build_tangent_spaces(mesh_);
    fields_.cross.vertex_angle.resize(mesh_.n_vertices());
    for (size_t v = 0; v < mesh_.n_vertices(); ++v)
      fields_.cross.vertex_angle[v] = tangent_angle(mesh_, fields_.tangents, static_cast<int>(v), cross_dir_[v]);
    EdgeFrames frames = compute_edge_frames(mesh_, fields_.tangents, fields_.cross.vertex_angle, fields_.features);
    std::vector<uint8_t> kept(mesh_.n_edges(), 0);
    for (size_t e = 0; e < old_edges_; ++e)
      if (ends(static_cast<int>(e)) == old_ends_[e]) {
        kept[e] = 1;
        frames.angle[e] = fields_.frames.angle[e];
        frames.matching[e] = fields_.frames.matching[e];
      }
    // Sizes of the new and changed edges from the metric of the kept edges
    // at their ends, X X^T / mu^2 + Y Y^T / eta^2 in 3D, so neither the
    // frame representatives nor the matchings enter and anisotropy survives.
    // Inside a refined region no old edge is left: spread inwards, ring by
    // ring, adding each ring's metric once.
    auto& sizes = fields_.sizes;
    const size_t nv = mesh_.n_vertices(), ne = mesh_.n_edges();
    auto frame = [&](int e, Eigen::Vector3d& x, Eigen::Vector3d& y) {
      const auto eh = mesh_.edge_handle(e);
      auto h = mesh_.halfedge_handle(eh, 0);
      if (mesh_.is_boundary(h)) h = mesh_.halfedge_handle(eh, 1);
      const auto fh = mesh_.face_handle(h);
      x = edge_frame_x(mesh_, frames, e, fh.idx());
      y = face_normal(mesh_, fh).cross(x);
    };
    // Each vertex's metric lives in its tangent plane: an edge's frame is
    // turned from its face's plane into the vertex's before it is added or
    // read. Summed as they are, the frames of the two sides of a sharp
    // feature span planes at right angles, and an edge's Y could find no
    // metric along it (1/eta^2 = 0: eta = inf on fandisk at 5000 quads).
    const std::vector<Eigen::Vector3d> vertex_normal = vertex_normals(mesh_);
    auto to_vertex_plane = [&](int v, Eigen::Vector3d& x, Eigen::Vector3d& y) {
      const Eigen::Vector3d from = x.cross(y), to = vertex_normal[v];
      const double c = from.dot(to);
      if (c <= -0.99) return;  // no well-defined turn: keep the face's frame
      const Eigen::Vector3d w = from.cross(to);
      auto turn = [&](const Eigen::Vector3d& a) { return Eigen::Vector3d(a + w.cross(a) + w.cross(w.cross(a)) / (1 + c)); };
      x = turn(x);
      y = turn(y);
    };
    std::vector<Eigen::Matrix3d> metric(nv, Eigen::Matrix3d::Zero());
    std::vector<int> count(nv, 0);
    auto add_metric = [&](int e) {
      Eigen::Vector3d fx, fy;
      frame(e, fx, fy);
      for (int v : ends(e)) {
        Eigen::Vector3d x = fx, y = fy;
        to_vertex_plane(v, x, y);
        metric[v] += x * x.transpose() * std::exp(-2 * sizes.log_mu[e]) +
                     y * y.transpose() * std::exp(-2 * sizes.log_eta[e]);
        ++count[v];
      }
    };
    std::vector<int> unknown;
    for (size_t e = 0; e < ne; ++e) {
      if (kept[e])
        add_metric(static_cast<int>(e));
      else
        unknown.push_back(static_cast<int>(e));
    }
    // Each ring reads the metric of the rings before it only.
    while (!unknown.empty()) {
      std::vector<int> assigned, left;
      for (int e : unknown) {
        const auto end = ends(e);
        const int v = count[end[0]] >= count[end[1]] ? end[0] : end[1];
        if (count[v] == 0) {
          left.push_back(e);
          continue;
        }
        Eigen::Vector3d x, y;
        frame(e, x, y);
        to_vertex_plane(v, x, y);
        const Eigen::Matrix3d m = metric[v] / count[v];
        sizes.log_mu[e] = -0.5 * std::log(x.dot(m * x));
        sizes.log_eta[e] = -0.5 * std::log(y.dot(m * y));
        assigned.push_back(e);
      }
      if (assigned.empty()) break;  // a component without kept edges keeps its parent sizes
      for (int e : assigned) add_metric(e);
      unknown.swap(left);
    }
    fields_.frames = std::move(frames);
  }

 private:
  std::array<int, 2> ends(int e) const {
    const auto h = mesh_.halfedge_handle(mesh_.edge_handle(e), 0);
    return {mesh_.from_vertex_handle(h).idx(), mesh_.to_vertex_handle(h).idx()};
  }

  Surface& surface_;
  FieldResult& fields_;
  WaveResult& wave_;
  TriMesh& mesh_;
  size_t old_edges_ = 0;
  std::vector<std::array<int, 2>> old_ends_;
  std::vector<Eigen::Vector3d> cross_dir_;
};

double iso_log_size(const FieldResult& fields, int e) {
  return 0.5 * (fields.sizes.log_mu[e] + fields.sizes.log_eta[e]);
}

}  // namespace

namespace {

// Splits each of `edges` (distinct) at its midpoint, joining it to the
// apexes on both sides, and carries the data.
int split_edges(Surface& surface, FieldResult& fields, WaveResult& wave, const std::vector<int>& edges,
                StageContext& ctx) {
  TriMesh& mesh = surface.mesh;
  Carrier carry(surface, fields, wave);
  const bool has_features = !fields.features.edge_is_feature.empty();
  int split = 0;
  for (int e : edges) {
    if ((split & 0xff) == 0) ctx.check_cancelled();
    const auto eh = mesh.edge_handle(e);
    const auto h0 = mesh.halfedge_handle(eh, 0);
    const int a = mesh.from_vertex_handle(h0).idx(), b = mesh.to_vertex_handle(h0).idx();
    const bool feature = has_features && fields.features.edge_is_feature[e];
    // The faces on either side, to name the input face of the new ones.
    int side_face[2] = {-1, -1}, side_apex[2] = {-1, -1};
    for (int s = 0; s < 2; ++s) {
      const auto h = mesh.halfedge_handle(eh, s);
      if (mesh.is_boundary(h)) continue;
      side_face[s] = mesh.face_handle(h).idx();
      side_apex[s] = mesh.to_vertex_handle(mesh.next_halfedge_handle(h)).idx();
    }
    const double log_size = iso_log_size(fields, e);
    const Eigen::Vector3d mid =
        0.5 * (to_eigen(mesh.point(TriMesh::VertexHandle(a))) + to_eigen(mesh.point(TriMesh::VertexHandle(b))));
    const size_t faces_before = mesh.n_faces();
    const auto vh = mesh.add_vertex(to_om(mid));
    mesh.split_edge(eh, vh);
    ++split;
    carry.new_vertex(0.5 * (wave.f[a][0] + wave.f[b][0]), carry.cross_dir(a), feature, a);
    // The split edge keeps its index as one half: until finish() carries the
    // sizes through the matchings, both halves and the edges across hold the
    // parent's isotropic size; the new half is a feature where the parent
    // was, the edges across are not.
    fields.sizes.log_mu[e] = fields.sizes.log_eta[e] = log_size;
    const size_t first_new_edge = fields.sizes.log_mu.size();
    carry.new_edges(log_size, false);
    if (feature)
      for (auto h : mesh.voh_range(vh)) {
        const int ne = mesh.edge_handle(h).idx();
        const int w = mesh.to_vertex_handle(h).idx();
        if (static_cast<size_t>(ne) >= first_new_edge && (w == a || w == b)) fields.features.edge_is_feature[ne] = 1;
      }
    // New faces: on the side whose apex they hold.
    auto& of = surface.input_face_of;
    if (of.size() == faces_before) {
      for (size_t g = faces_before; g < mesh.n_faces(); ++g) {
        int parent = side_face[0] >= 0 ? side_face[0] : side_face[1];
        for (auto v : mesh.fv_range(TriMesh::FaceHandle(static_cast<int>(g))))
          if (side_apex[1] >= 0 && v.idx() == side_apex[1]) parent = side_face[1];
        of.push_back(parent >= 0 ? of[parent] : -1);
      }
    }
  }
  carry.finish();
  return split;
}

}  // namespace

int refine_faces(Surface& surface, FieldResult& fields, WaveResult& wave, const std::vector<int>& faces,
                 StageContext& ctx) {
  TriMesh& mesh = surface.mesh;
  for (int f : faces)
    if (f < 0 || f >= static_cast<int>(mesh.n_faces()))
      throw InvalidInput("local refinement: face " + std::to_string(f) + " is not in the mesh");
  std::vector<int> edges;
  std::vector<uint8_t> marked(mesh.n_edges(), 0);
  for (int f : faces)
    for (auto eh : mesh.fe_range(TriMesh::FaceHandle(f)))
      if (!marked[eh.idx()]) marked[eh.idx()] = 1, edges.push_back(eh.idx());
  const int split = split_edges(surface, fields, wave, edges, ctx);
  ctx.log().debug("msc: refined {} faces ({} edges split)", faces.size(), split);
  return split;
}

NodeStarResult split_node_stars(Surface& surface, FieldResult& fields, WaveResult& wave,
                                const NodeStarOptions& options, StageContext& ctx) {
  NodeStarResult result;
  if (options.rounds < 0) throw InvalidInput("local refinement: node star rounds must be >= 0");
  TriMesh& mesh = surface.mesh;
  for (int round = 0; round < options.rounds; ++round) {
    ctx.check_cancelled();
    const size_t nv = mesh.n_vertices();
    std::vector<double> F(nv);
    for (size_t v = 0; v < nv; ++v) F[v] = wave.f[v][0];
    const std::vector<int> nodes = extrema_of(mesh, fields, F);
    if (round == 0) result.extrema = static_cast<int>(nodes.size());

    // The edges opposite the extrema in their stars. Splitting one joins
    // its midpoint to the extremum and to the apex across, so each new
    // spoke opens a corridor out of the star.
    std::vector<uint8_t> edge_marked(mesh.n_edges(), 0);
    std::vector<int> link;
    for (int v : nodes)
      for (auto fh : mesh.vf_range(TriMesh::VertexHandle(v)))
        for (auto heh : mesh.fh_range(fh)) {
          const auto eh = mesh.edge_handle(heh);
          if (mesh.from_vertex_handle(heh).idx() == v || mesh.to_vertex_handle(heh).idx() == v) continue;
          if (!edge_marked[eh.idx()]) edge_marked[eh.idx()] = 1, link.push_back(eh.idx());
        }
    if (link.empty()) break;
    result.split_edges += split_edges(surface, fields, wave, link, ctx);
  }
  ctx.log().debug("msc: split the stars of {} extrema ({} edges)", result.extrema, result.split_edges);
  return result;
}

}  // namespace wq
