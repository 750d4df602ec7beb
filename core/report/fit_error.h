#pragma once
// Paper §7 / ALGORITHM.md §9: how well the quads' edge-length ratios fit the
// ratio the size field asked for. Per quad (A_q - B_q) / B_q with A_q the
// mean length of its two edges along the chart's s direction over the mean
// of the two along t, and B_q the target size along s over the target size
// along t, averaged over samples of the quad.
#include <vector>

#include "core/field/fields.h"
#include "core/mesh/surface.h"
#include "core/param/chart_param.h"
#include "core/mesh/closest_point.h"
#include "wavequad/v1/report.pb.h"

namespace wq {

struct FitErrorOptions {
  int samples_per_side = 3;  // k x k samples per quad where B_q is taken
  double hist_lower = -1.0;  // histogram of the error on [-1, 1]
  double hist_bin = 0.05;
  int hist_bins = 40;
};

struct FitErrorInputs {
  const QuadMesh* quads = nullptr;  // input units
  const Surface* surface = nullptr;  // unit frame; its to_unit maps the quads there
  const FieldResult* fields = nullptr;  // frames and sizes on the surface's edges
  // Optional: the chart of every quad and the parameterization, which tell
  // the chart's s direction. Without them s is the quad's first edge (v0 v1).
  const ChartParameterization* param = nullptr;
  const std::vector<int>* quad_chart = nullptr;
  // Optional: the surface's triangles (unit frame), built when null.
  const TriangleTree* surface_tree = nullptr;
};

// The target size along unit tangent direction d at face f: the length of one
// chart along d in the metric X X^T / mu^2 + Y Y^T / eta^2 of the face's
// edges (so mu along X, eta along Y, whatever representative X[e] is).
double target_size_along(const Surface& surface, const FieldResult& fields, int face,
                         const Eigen::Vector3d& d);

// Per quad fit error; NaN for faces that are not quads or have a zero edge.
// Throws InvalidInput when the field's arrays do not match the surface.
std::vector<double> quad_fit_errors(const FitErrorInputs& in, const FitErrorOptions& options = {});

wavequad::v1::FitErrorReport summarize_fit_errors(const std::vector<double>& errors,
                                                  const FitErrorOptions& options = {});

}  // namespace wq
