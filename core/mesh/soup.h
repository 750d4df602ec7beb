#pragma once
// The raw polygon soup every reader produces and every writer consumes:
// nothing is validated here, so out-of-range or negative indices, NaN
// coordinates and degenerate polygons survive until validate() reports them.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace wq {

struct PolygonSoup {
  std::vector<Eigen::Vector3d> points;
  // Corner indices into points, 0-based, in the file's order. int64 so that
  // any index a file can hold reaches validation unchanged.
  std::vector<std::vector<int64_t>> polygons;
};

}  // namespace wq
