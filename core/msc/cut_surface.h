#pragma once
// The surface cut open along its feature edges (boundary edges are cuts
// already): a vertex on a feature gets one copy per wedge of faces between
// consecutive cut edges, so every cut edge becomes two boundary edges. The
// Morse-Smale machinery runs on this complex, where the cuts are mirror
// lines that separatrices cannot cross.
#include <array>
#include <cstdint>
#include <vector>

#include "core/mesh/surface.h"

namespace wq {

struct CutSurface {
  // Per cut vertex: the mesh vertex it copies.
  std::vector<int> mesh_vertex;
  std::vector<uint8_t> on_boundary;  // incident to a boundary (cut) edge
  // Per face (mesh face ids): cut vertex of corner k (CCW) and the edge from
  // corner k to corner k+1.
  std::vector<std::array<int, 3>> face_vertices;
  std::vector<std::array<int, 3>> face_edges;
  // Per cut edge: its two cut vertices, its faces (second -1 on a cut), the
  // mesh edge it comes from.
  std::vector<std::array<int, 2>> edge_vertices;
  std::vector<std::array<int, 2>> edge_faces;
  std::vector<int> edge_mesh;
  // Incident edges and faces of each cut vertex (CSR).
  std::vector<int> vertex_edge_offset, vertex_edges;
  std::vector<int> vertex_face_offset, vertex_faces;

  int n_vertices() const { return static_cast<int>(mesh_vertex.size()); }
  int n_edges() const { return static_cast<int>(edge_vertices.size()); }
  int n_faces() const { return static_cast<int>(face_vertices.size()); }
  bool edge_on_boundary(int e) const { return edge_faces[e][1] < 0; }
  int other_vertex(int e, int v) const {
    return edge_vertices[e][0] == v ? edge_vertices[e][1] : edge_vertices[e][0];
  }
  int other_face(int e, int f) const { return edge_faces[e][0] == f ? edge_faces[e][1] : edge_faces[e][0]; }
  // Local index k of edge e in face f (edge from corner k to k+1), -1 if absent.
  int local_edge(int f, int e) const {
    for (int k = 0; k < 3; ++k)
      if (face_edges[f][k] == e) return k;
    return -1;
  }
};

// edge_is_cut: per mesh edge (may be empty: only the open boundary is cut).
CutSurface build_cut_surface(const TriMesh& mesh, const std::vector<uint8_t>& edge_is_cut);

}  // namespace wq
