#pragma once
// Validation and repair of a raw polygon soup (ALGORITHM.md section 1), and
// the Surface the stages work on. OpenMesh's add_face silently drops faces
// around non-manifold vertices and edges, so it only ever sees input that
// passed these checks.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/common/sample_stats.h"
#include "core/mesh/io.h"
#include "core/mesh/soup.h"
#include "core/mesh/surface.h"

namespace wq {

// One kind of finding: how many, and the first few indices (vertex, face or
// edge as the kind says; edges are vertex pairs a < b).
struct Finding {
  int64_t count = 0;
  std::vector<int64_t> first;  // at most RepairOptions::max_listed entries
  void add(int64_t index, size_t max_listed) {
    ++count;
    if (first.size() < max_listed) first.push_back(index);
  }
};
struct EdgeFinding {
  int64_t count = 0;
  std::vector<std::array<int64_t, 2>> first;
  void add(int64_t a, int64_t b, size_t max_listed, int64_t times = 1) {
    count += times;
    if (first.size() < max_listed) first.push_back({a, b});
  }
};

enum class NonManifoldEdgePolicy {
  Refuse,     // default: InvalidInput naming the edges
  DropFaces,  // keep the two faces with the most consistent normals, drop the rest
};

struct RepairOptions {
  // Tolerances relative to B, the bounding-box diagonal (ALGORITHM.md §1).
  double weld_tolerance = 1e-9;        // weld vertices closer than this * B
  double zero_area_tolerance = 1e-12;  // drop faces with area < this * B^2
  double sliver_min_angle = 1e-6;      // radians; drop faces with a smaller angle
  double sharp_angle_degrees = 45.0;   // dihedral angle that counts as sharp (report only)
  NonManifoldEdgePolicy non_manifold_edges = NonManifoldEdgePolicy::Refuse;
  bool split_non_manifold_vertices = true;  // else refuse them
  bool reorient = true;                     // else refuse inconsistent orientation
  size_t max_listed = 8;                    // indices listed per finding
  ReadOptions limits;                       // vertex/face limits also apply here
};

// V, F, E and the rest of the topology of one face set.
struct Topology {
  int64_t vertices = 0;       // declared (all points)
  int64_t used_vertices = 0;  // referenced by some face
  int64_t faces = 0;
  int64_t edges = 0;  // unique undirected edges (self-edges of repeated indices excluded)
  int64_t boundary_edges = 0;
  int64_t boundary_loops = 0;  // connected pieces of the boundary-edge graph
  int64_t components = 0;      // vertex-connected pieces of the used vertices
  int64_t euler_characteristic = 0;  // used_vertices - edges + faces
  bool manifold = false;             // no non-manifold edge or vertex
  std::optional<int64_t> genus;      // sum over components; manifold only
};

struct MeshFindings {
  // The input as read.
  Topology input;
  int64_t polygons_not_triangles = 0;
  int64_t triangles_after_triangulation = 0;
  Eigen::Vector3d bbox_min = Eigen::Vector3d::Zero(), bbox_max = Eigen::Vector3d::Zero();
  double bbox_diagonal = 0;
  SampleStats edge_lengths;
  int64_t sharp_edges = 0;  // interior manifold edges with dihedral > sharp_angle_degrees
  double sharp_angle_degrees = 45.0;

  // Findings on the input (indices are input indices).
  Finding nonfinite_vertices;        // NaN/Inf coordinate
  Finding out_of_range_faces;        // a corner index < 0 or >= V
  Finding too_few_corner_faces;      // fewer than 3 corners
  Finding repeated_index_faces;      // a corner repeated
  Finding zero_area_faces;           // area < zero_area_tolerance * B^2
  Finding sliver_faces;              // not zero-area but an angle < sliver_min_angle
  Finding duplicate_faces;           // same vertex set as an earlier face
  Finding duplicate_positions;       // same coordinates as an earlier vertex
  Finding near_duplicate_vertices;   // within weld tolerance of an earlier vertex (includes exact)
  Finding unreferenced_vertices;
  EdgeFinding non_manifold_edges;    // used by more than 2 faces
  Finding non_manifold_vertices;     // incident faces are not one edge-connected fan
  EdgeFinding duplicated_halfedges;  // a directed edge used k > 1 times: k - 1 each
  EdgeFinding inconsistent_orientation_edges;  // 2 faces traversing the edge the same way
  Finding non_orientable_components;  // component index (by lowest vertex)

  // What prepare_surface did (zero when only validate() ran).
  bool repaired = false;
  int64_t welded_vertices = 0;
  int64_t dropped_degenerate_faces = 0;  // repeated index, zero-area, sliver, < 3 corners
  int64_t dropped_duplicate_faces = 0;
  int64_t dropped_unreferenced_vertices = 0;
  int64_t dropped_non_manifold_faces = 0;
  int64_t split_vertices = 0;      // copies added by splitting non-manifold vertices
  int64_t reoriented_faces = 0;    // triangles flipped to make components consistent
  Topology result;                 // topology of the repaired triangle mesh
  struct Repair {
    std::string action;  // snake_case: weld_duplicates, drop_degenerate_faces, ...
    int64_t count = 0;
    std::string detail;  // one sentence
  };
  std::vector<Repair> repairs;  // in the order they were done

  // Every finding kind in one list (zero counts included), for reports:
  // kind is a snake_case name, what a phrase; edge findings list their
  // examples as flattened vertex pairs.
  struct Item {
    std::string kind, what;
    int64_t count = 0;
    std::vector<int64_t> examples;
    bool edges = false;
  };
  std::vector<Item> items() const;

  // True when nothing at all was found (a clean closed or open manifold).
  bool clean() const;
  // Several lines: the figures, then every non-empty finding and repair.
  std::string summary() const;
};

// Reports on the soup as it is; changes nothing.
MeshFindings validate(const PolygonSoup& soup, const RepairOptions& opt = {});

// Validates, repairs what can be repaired without changing the surface
// (weld, drop degenerate/duplicate/unreferenced, split non-manifold vertices,
// re-orient components), refuses the rest with InvalidInput saying what and
// where, builds the TriMesh in the unit frame and fills the index maps.
Surface prepare_surface(const PolygonSoup& soup, const RepairOptions& opt = {},
                        MeshFindings* findings = nullptr);

}  // namespace wq
