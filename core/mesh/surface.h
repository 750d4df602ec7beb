#pragma once
// The mesh types every stage shares, and the Surface: the validated,
// repaired, normalized triangle mesh with the maps back to the input.
#include <cstdint>
#include <vector>

#include <Eigen/Core>
// GCC 12 warns -Wmaybe-uninitialized wherever a TriMesh is used: OpenMesh's
// property push_back copies a default-constructed VectorT, whose components
// are left unset on purpose (the slot is filled right after). GCC honours
// the pragma at the inlined header location, so silencing it around the
// OpenMesh headers keeps the warning on for our own code. This is the only
// place OpenMesh is included.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <OpenMesh/Core/Geometry/VectorT.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

namespace wq {

// Double-precision points: the fields and the wave difference nearby points.
struct MeshTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  VertexAttributes(OpenMesh::Attributes::Status);
  EdgeAttributes(OpenMesh::Attributes::Status);
  HalfedgeAttributes(OpenMesh::Attributes::PrevHalfedge | OpenMesh::Attributes::Status);
  FaceAttributes(OpenMesh::Attributes::Status);
};

using TriMesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;
using QuadMesh = OpenMesh::PolyMesh_ArrayKernelT<MeshTraits>;

inline Eigen::Vector3d to_eigen(const OpenMesh::Vec3d& p) { return {p[0], p[1], p[2]}; }
inline OpenMesh::Vec3d to_om(const Eigen::Vector3d& p) { return {p[0], p[1], p[2]}; }

// Maps input units to the unit frame (bounding-box diagonal 1, centred):
// unit = (input - center) * scale.
struct Similarity {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double scale = 1.0;
  Eigen::Vector3d to_unit(const Eigen::Vector3d& p) const { return (p - center) * scale; }
  Eigen::Vector3d to_input(const Eigen::Vector3d& p) const { return p / scale + center; }
  double length_to_unit(double l) const { return l * scale; }
  double length_to_input(double l) const { return l / scale; }
};

// The surface the stages work on. Vertex and face indices of `mesh` are
// OpenMesh handles' idx(). Refinement appends vertices and faces only, so an
// index valid before refinement stays valid after it.
struct Surface {
  TriMesh mesh;        // validated, repaired, in unit frame (see to_unit)
  Similarity to_unit;  // input units -> unit frame

  // Input vertex index -> mesh vertex index, -1 where the input vertex was
  // dropped (unreferenced). Welded duplicates map to the same mesh vertex.
  std::vector<int> vertex_of_input;
  // Mesh face index -> input face index (a polygon's triangles and the
  // pieces of a split face all name the input face they came from).
  std::vector<int> input_face_of;
  // Mesh vertex index -> input vertex index it came from, -1 for vertices
  // added by refinement.
  std::vector<int> input_vertex_of;
};

}  // namespace wq
