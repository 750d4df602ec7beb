#pragma once
// ALGORITHM.md §8, "per-edge counts n_e with opposite-side equality": the
// number of quads along every quasi-dual edge, equal on opposite sides of
// each chart so the charts' grids meet. Edges tied by opposite sides form
// classes (the strips of charts a row of quads crosses); each class gets one
// count. A long thin chart then gets few quads across and many along instead
// of s x s slivers, and the total can be fitted to a quad-count target
// without recomputing the charts.
//
// A chart with a flat corner (a node on a feature line or boundary from
// which no diagonal enters the chart, so two of its sides meet at a straight
// angle) is a triangle on the surface; gridded as a rectangle, its quads at
// that corner have a 180-degree corner that no smoothing opens. Such a chart
// is cut into three blocks around a centre instead: with P quads on the side
// a-v before the flat corner v and R on the side v-b after it, the two
// sides opposite get P + Q and R + Q, where Q (its corner rows) is the width
// of the two blocks at v. Its opposite sides are then not tied, and the
// counts of the classes meeting at it solve the two equations with integers
// (least squares against the classes' targets, then rounded along the
// equations). A triangle the equations cannot give Q >= 1 stays a grid.
//
// A chart with two flat corners is a digon on the surface: two real corners
// r0, r1 and two sides, A from r0 to r1 and B back, each through a flat
// corner. Gridded, its flat corners become quad corners of 180 degrees (two
// digons sharing a side through both make output vertices of valence 2). It
// is cut into two triangles instead, by a cut from the point x1 quads along
// A to the point y1 quads back along B (both from r0), each triangle three
// blocks as above: the digon gets two centres of valence 3, which its two
// real corners ask for. Each triangle's sides are P + R, P + Q and R + Q;
// the six P, R, Q >= 1 solve the digon's three equations (A and B their
// sums, the cut shared) together with the classes'.
#include <array>
#include <cstdint>
#include <vector>

#include "core/mesh/surface.h"
#include "core/param/chart_param.h"

namespace wq {

struct SideCountOptions {
  // A chart corner whose angle on the surface is at least this is flat; a
  // chart with exactly one flat corner is cut into three blocks, one with
  // two into two triangles. Over 360: every chart is a grid.
  double flat_corner_degrees = 165;
  // Cuts along a strip add up their corner rows. A strip's count strays
  // when it is more than max_strip_deviation of its target (at least one
  // quad) from it. With s given, the cuts at which a strip strays are
  // gridded again. The fit keeps every cut unless that leaves its total
  // more than max_total_deviation (relative) from the target; then it
  // grids the cuts where strips strayed, and if still off, all.
  double max_strip_deviation = 0.5;
  double max_total_deviation = 0.1;
};

struct SideCounts {
  std::vector<int> edge_count;   // per quasi-dual edge, >= 1
  std::vector<int> flat_corner;  // per chart: the corner cut as a triangle's, or -1
  std::vector<int> corner_rows;  // per chart with a flat corner: Q >= 1; else 0
  // Per chart cut as a digon: its real corners r0, r1 (r1 after r0 CCW);
  // else {-1, -1}.
  std::vector<std::array<int, 2>> digon_corners;
  // Per digon: the quads along A from r0 to the cut (x1), along B from the
  // cut to r0 (y1), and along the cut.
  std::vector<std::array<int, 3>> digon_cut;
  int64_t quads = 0;  // over the charts: n0 * n1, P Q + R Q + P R per triangle
};

// A digon's two triangles (r0, the cut's end on A, its end on B) and (the
// cut's end on A, r1, its end on B), each as {P, R, Q}: sides P + R (the
// first), P + Q (the second) and R + Q (the third). From the counts of A
// and B and the cut; a P, R or Q below 1 means the cut does not fit.
std::array<std::array<int, 3>, 2> digon_triangles(int a_quads, int b_quads, const std::array<int, 3>& cut);

// Per chart, the corner whose angle (the chart's triangle angles at the node
// summed) is at least min_degrees when it is the only one; else -1.
std::vector<int> flat_corners(const TriMesh& mesh, const ChartParameterization& param, double min_degrees);

// A digon's per-edge values (quads, lengths) summed over A (r0 to r1) and B.
template <class T>
std::array<T, 2> digon_side_sums(const Chart& ch, const std::array<int, 2>& real_corners,
                                 const std::vector<T>& per_edge) {
  std::array<T, 2> sums{};
  for (int k = real_corners[0]; k != real_corners[1]; k = (k + 1) & 3) sums[0] += per_edge[ch.sides[k]];
  for (int k = real_corners[1]; k != real_corners[0]; k = (k + 1) & 3) sums[1] += per_edge[ch.sides[k]];
  return sums;
}

// Per chart, its two real corners {r0, r1} when exactly two of its corners
// are at least min_degrees; else {-1, -1}.
std::vector<std::array<int, 2>> digon_corners(const TriMesh& mesh, const ChartParameterization& param,
                                              double min_degrees);

// Quads in chart c under counts.
int64_t chart_quads(const ChartParameterization& param, const SideCounts& counts, int c);

// Per class the rounded mean, over its (chart, side) occurrences, of
// scale * (side length / the chart's domain extent along the side); at least
// 1. With scale = s a chart as large as its domain gets s x s quads.
SideCounts side_counts(const TriMesh& mesh, const ChartParameterization& param, double scale,
                       const SideCountOptions& options = {});

// The counts whose total is closest to target_quads: the scale bisected on
// the grid layout (its total only grows with the scale), then stepped so the
// cut layout's total comes closest (with fewer cuts when it stays more than
// max_total_deviation off), then single strips rounded up.
SideCounts fit_side_counts(const TriMesh& mesh, const ChartParameterization& param, int64_t target_quads,
                           const SideCountOptions& options = {});

// Every edge s: the uniform subdivision of the paper; the classes at a
// triangle chart as near s as its equations allow, and a triangle at which
// a strip strays from s gridded.
SideCounts uniform_side_counts(const TriMesh& mesh, const ChartParameterization& param, int s,
                               const SideCountOptions& options = {});

}  // namespace wq
