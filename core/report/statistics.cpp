#include "core/report/statistics.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace wq {

wavequad::v1::Statistics to_statistics(const SampleStats& stats) {
  wavequad::v1::Statistics s;
  s.set_count(static_cast<uint64_t>(stats.count));
  s.set_min(stats.min);
  s.set_max(stats.max);
  s.set_mean(stats.mean);
  s.set_std(stats.std);
  s.set_median(stats.median);
  s.set_p90(stats.p90);
  return s;
}

wavequad::v1::Statistics summarize(std::vector<double> values) { return to_statistics(sample_stats(std::move(values))); }

wavequad::v1::Histogram make_histogram(const std::vector<double>& values, double lower, double width,
                                       int bins) {
  wavequad::v1::Histogram h;
  h.set_lower(lower);
  h.set_width(width);
  std::vector<uint64_t> counts(std::max(bins, 0), 0);
  uint64_t below = 0, above = 0;
  for (double v : values) {
    // A value a rounding error below a bin edge (60 degrees computed as
    // 59.99999999999999) belongs to the bin above it.
    const double x = (v - lower) / width + 1e-9;
    if (x < 0) {
      ++below;
      continue;
    }
    auto k = static_cast<long long>(std::floor(x));
    // The upper edge of the last bin belongs to it (180 degrees, SJ = 1).
    if (k == bins && v <= lower + bins * width) k = bins - 1;
    if (k >= bins) {
      ++above;
      continue;
    }
    ++counts[k];
  }
  for (auto c : counts) h.add_counts(c);
  h.set_below(below);
  h.set_above(above);
  return h;
}

}  // namespace wq
