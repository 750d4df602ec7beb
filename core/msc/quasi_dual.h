#pragma once
// Paper §6 / ALGORITHM.md §6: the quasi-dual Morse-Smale complex of the wave
// F = cc. Its nodes are the extrema, its edges the min-max diagonals, its
// faces (one per simple saddle) the quad charts.
#include <array>
#include <vector>

#include "core/common/context.h"
#include "core/field/fields.h"
#include "core/mesh/surface.h"
#include "core/wave/wave.h"

namespace wq {

struct MscOptions {
  double persistence = 0.3;  // tau_p
};

enum class CriticalKind { Minimum, Saddle, Maximum };

struct CriticalPoint {
  int vertex = -1;  // for a maximum, the highest vertex of its cell
  CriticalKind kind = CriticalKind::Minimum;
  int multiplicity = 1;
  bool on_boundary = false;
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
  bool on_feature = false;
};

struct Chart {
  std::array<int, 4> corners{};      // node ids, CCW seen from the normal
  std::array<int, 4> sides{};        // edge ids; side k joins corners k and k+1
  std::array<bool, 4> reversed{};    // side k runs to -> from
  std::vector<int> faces;            // mesh faces inside
};

struct QuasiDualComplex {
  std::vector<CriticalPoint> critical_points;
  std::vector<QuasiDualNode> nodes;
  std::vector<QuasiDualEdge> edges;
  std::vector<Chart> charts;
  std::vector<int> face_chart;  // per mesh face
  int cancelled_pairs = 0;
  // Regions (mesh faces) where no valid chart could be formed: not a disk,
  // not 4 sides, repeated corners. Empty when every chart is valid. The
  // pipeline shrinks the size field there, refines and recomputes.
  std::vector<std::vector<int>> invalid_regions;
};

QuasiDualComplex build_quasi_dual(const Surface& surface, const FieldResult& fields,
                                  const WaveResult& wave, const MscOptions& options,
                                  StageContext& ctx);

}  // namespace wq
