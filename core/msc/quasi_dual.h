#pragma once
// Paper §6 / ALGORITHM.md §6: the quasi-dual Morse-Smale complex of the wave
// F = cc. Its nodes are the extrema, its edges the min-max diagonals, its
// faces (one per simple saddle) the quad charts.
//
// Features and open boundaries: the surface is cut along every feature edge
// (boundary edges included), and each cut behaves as a mirror line. The
// extrema along a feature come from the 1D restriction of F to it (so both
// sides agree), the discrete gradient never pairs a cut edge with a triangle
// (separatrices cannot cross it), and the chart sides along a cut are the
// feature polyline segments between consecutive extrema.
#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/common/context.h"
#include "core/field/fields.h"
#include "core/mesh/surface.h"
#include "core/wave/wave.h"

namespace wq {

struct MscOptions {
  double persistence = 0.3;  // tau_p: cancel saddle-extremum pairs below it
  // Wave sanity filter: an extremum with |F| below this, or a saddle with
  // |F| above it, is suspicious (counted and logged).
  double sanity_threshold = 0.5;
  // Diagonals (Dijkstra, cost = length x factor) prefer edges between
  // vertices inside their MS cell (factor 1); edges of the cell touching its
  // border cost cell_border_factor; edges outside the cell but inside the
  // ascending manifold of its minimum outside_cell_factor (they bridge cells
  // pinched by merged separatrices); anywhere else outside_cell_penalty.
  double cell_border_factor = 2.0;
  double outside_cell_factor = 10.0;
  double outside_cell_penalty = 1000.0;
  // The fallback search of a diagonal settles at most this many vertices
  // per face corner of its cell.
  double fallback_search_factor = 4.0;
  // A cell whose diagonal other diagonals wall in crosses them at this
  // factor times the cost, and they are routed again; each cell is ripped
  // up at most max_rip_ups_per_cell times (0: plain greedy routing).
  double rip_up_penalty = 20.0;
  int max_rip_ups_per_cell = 2;
  // Extrema on a feature are lifted this far above (below) every neighbour
  // so that each side of the feature sees a strict extremum there.
  double feature_extremum_lift = 1e-6;
  // Cancel spurious pairs at most this many times per input vertex (a guard
  // against pathological inputs; never reached on a sane wave).
  double max_cancellations_per_vertex = 1.0;
  // Rounds of splitting regions with 2m > 4 alternating corners by interior
  // diagonals (multi-saddles, unroutable diagonals); each round cuts one quad
  // off every such region.
  int max_split_passes = 8;
  // A 2m-gon without an interior max-min path, m up to this, is split into
  // m quads at a new node inside it; the nodes nearest to the corners are
  // tried, at most this many.
  int max_center_split_valence = 4;
  int center_split_candidates = 8;
  // A feature line that stops inside the surface (a free end) is a node of
  // the cut where it stops, whatever the wave does there: the cut turns
  // back. Off the wave's grid, that node is a chart corner no side leaves
  // straight on (180-degree corners, doublets in the quads) or a slit into
  // a chart (a chart touching both sides of one feature node). With this
  // on, the line's last stretch, from the free end back to its nearest
  // extremum of the wave that passes the sanity filter (or its junction), is
  // not cut: the line ends at a node of the wave's grid. A line free at both
  // ends with fewer than two such extrema is not cut at all.
  bool trim_free_ends = true;
  // A region that is an annulus (a tube thinner than the charts round a
  // hole or a handle) is cut into two disks by two seams from rim to rim.
  bool cut_annuli = true;
  // A node in the middle of a feature line or an open boundary that no
  // diagonal leaves on one side is a 180-degree corner of the chart there:
  // the wave has a 1D extremum that its grid lines do not cross (a
  // compressed stretch of the line). So is an inner node between only two
  // diagonals (two charts sharing two sides). The quads at such a corner
  // have a flat angle, which no smoothing opens. With this on, the line node
  // stops being a node together with its nearest neighbour along the line
  // of the other kind such that one diagonal leaves the two on each side
  // (dropped, it merges the two charts at them there into one), and the
  // inner node with its two diagonals. A change after which a merged region
  // is no chart is undone.
  bool dissolve_flat_nodes = true;
  // The last resort when charts stay invalid (the pipeline asks for it after
  // its repair rounds): the sides of every disk that is no chart, and a few
  // more for parity, split at their middle, and the regions with more than
  // 4 nodes then cut into quads (a k-gon fanned into k around a new node).
  bool subdivide_layout = false;
};

enum class CriticalKind { Minimum, Saddle, Maximum };

struct CriticalPoint {
  int vertex = -1;  // for a maximum, the highest vertex of its cell
  CriticalKind kind = CriticalKind::Minimum;
  int multiplicity = 1;
  bool on_boundary = false;  // on a feature line or an open boundary
};

struct QuasiDualNode {
  int vertex = -1;  // mesh vertex
  bool is_maximum = false;
};

// A chart side: a path of mesh vertices along mesh edges from node `from` to
// node `to`.
struct QuasiDualEdge {
  int from = -1, to = -1;     // node ids
  std::vector<int> vertices;  // mesh vertices, first = node from, last = node to
  bool on_feature = false;    // a feature polyline (or open boundary) segment
};

// Length of a quasi-dual edge's mesh path (unit frame).
inline double path_length(const TriMesh& mesh, const QuasiDualEdge& edge) {
  double length = 0;
  for (size_t i = 1; i < edge.vertices.size(); ++i)
    length += (mesh.point(mesh.vertex_handle(edge.vertices[i])) -
               mesh.point(mesh.vertex_handle(edge.vertices[i - 1]))).norm();
  return length;
}

struct Chart {
  std::array<int, 4> corners{};      // node ids, CCW seen from the normal
  std::array<int, 4> sides{};        // edge ids; side k joins corners k and k+1
  std::array<bool, 4> reversed{};    // side k runs to -> from
  std::vector<int> faces;            // mesh faces inside
};

// PL classification of the vertices by their links (ALGORITHM.md §6.2).
// Boundary vertices (on open-boundary edges) use the reflection-doubling
// view: their link path, mirrored, closes into a cycle.
struct PlCriticalCounts {
  int minima = 0, maxima = 0;       // interior
  int saddles = 0;                  // interior saddle vertices
  int saddle_multiplicity = 0;      // sum of their multiplicities
  int boundary_minima = 0, boundary_maxima = 0;
  int boundary_saddles = 0, boundary_saddle_multiplicity = 0;
  // The Morse relation on the double (the surface glued to its mirror image
  // along the boundary): interior points count twice, boundary points once,
  // and the sum is chi(double) = 2 chi. For a closed surface it is 2 chi.
  int doubled_morse_sum() const {
    return 2 * (minima - saddle_multiplicity + maxima) +
           (boundary_minima - boundary_saddle_multiplicity + boundary_maxima);
  }
};

// A separatrix as a polyline (unit frame), for the dump.
struct Separatrix {
  bool ascending = false;  // saddle -> maximum (through triangles) or saddle -> minimum (along edges)
  std::vector<Eigen::Vector3d> points;
};

struct QuasiDualComplex {
  std::vector<CriticalPoint> critical_points;
  std::vector<QuasiDualNode> nodes;
  std::vector<QuasiDualEdge> edges;
  std::vector<Chart> charts;
  std::vector<int> face_chart;  // per mesh face; -1 for faces in invalid_regions
  int cancelled_pairs = 0;
  // Regions (mesh faces) where no valid chart could be formed: not a disk,
  // not 4 sides, repeated corners. Empty when every chart is valid. The
  // pipeline shrinks the size field there, refines and recomputes.
  std::vector<std::vector<int>> invalid_regions;
  // Why each invalid region failed (parallel to invalid_regions).
  std::vector<std::string> invalid_reasons;

  // Diagnostics.
  PlCriticalCounts pl_counts;     // of F itself, before simplification
  int minima = 0, saddles = 0, maxima = 0;  // discrete, after simplification
  int suspicious_extrema = 0;     // |F| < sanity_threshold
  int suspicious_saddles = 0;     // |F| > sanity_threshold
  int cells = 0;                  // MS cells
  int failed_diagonals = 0;       // cells whose diagonal could not be routed
  int ripped_up_diagonals = 0;    // diagonals routed again around a walled-in cell
  int split_diagonals = 0;        // diagonals added to split 2m-gons into quads
  int dropped_slits = 0;          // diagonals with one region on both sides, dropped
  int merged_digons = 0;          // 2-corner regions merged by dropping a diagonal side
  int center_splits = 0;          // 2m-gons split into m quads at a new node inside
  int annuli_cut = 0;             // annuli cut into two disks by two max-min seams
  int trimmed_free_ends = 0;      // feature lines cut back to a node of the wave
  int trimmed_edges = 0;          // feature edges left uncut by that
  int uncut_lines = 0;            // of those, lines not cut at all (no node of the wave to end at)
  int dissolved_line_nodes = 0;   // flat nodes on lines, and their partners, no longer nodes
  int dissolved_inner_nodes = 0;  // inner nodes between two diagonals, no longer nodes
  int split_sides = 0;            // subdivide_layout: sides split at their middle
  int fanned_regions = 0;         // subdivide_layout: regions fanned from a new node
  std::vector<Separatrix> separatrices;
};

// What kind of failure an invalid_reasons entry is, without the vertex ids
// it names: "a repeated corner", "6 corners instead of 4", "not a disk
// (Euler characteristic 0)", ...
std::string invalid_reason_kind(const std::string& reason);

// What usually causes a failure of that kind, in the user's terms, for the
// message that names the region.
std::string invalid_region_cause(const std::string& kind);

QuasiDualComplex build_quasi_dual(const Surface& surface, const FieldResult& fields,
                                  const WaveResult& wave, const MscOptions& options,
                                  StageContext& ctx);

// PL classification of F (ALGORITHM.md §6.2) under the total order
// (F_i, i). per_vertex (optional) gets -1 for a minimum, +1 for a maximum,
// 1 + multiplicity for a saddle, 0 for a regular vertex.
PlCriticalCounts classify_pl_critical_points(const TriMesh& mesh, const std::vector<double>& F,
                                             std::vector<int>* per_vertex = nullptr);

}  // namespace wq
