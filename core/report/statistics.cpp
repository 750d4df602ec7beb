#include "core/report/statistics.h"

#include <algorithm>
#include <cmath>

namespace wq {

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  q = std::clamp(q, 0.0, 1.0);
  // Nearest rank: the smallest value with at least q of the sample at or below it.
  size_t rank = static_cast<size_t>(std::ceil(q * static_cast<double>(values.size())));
  size_t k = rank == 0 ? 0 : rank - 1;
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

wavequad::v1::Statistics summarize(std::vector<double> values) {
  wavequad::v1::Statistics s;
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  double sum = 0;
  for (double v : values) sum += v;
  const double mean = sum / static_cast<double>(n);
  double var = 0;
  for (double v : values) var += (v - mean) * (v - mean);
  s.set_count(n);
  s.set_min(values.front());
  s.set_max(values.back());
  s.set_mean(mean);
  s.set_std(std::sqrt(var / static_cast<double>(n)));
  // Median: the middle value, or the mean of the two middle ones.
  s.set_median(n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]));
  const size_t rank90 = static_cast<size_t>(std::ceil(0.9 * static_cast<double>(n)));
  s.set_p90(values[rank90 == 0 ? 0 : rank90 - 1]);
  return s;
}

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
