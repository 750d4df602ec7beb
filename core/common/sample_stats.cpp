#include "core/common/sample_stats.h"

#include <algorithm>
#include <cmath>

namespace wq {

SampleStats sample_stats(std::vector<double> values) {
  SampleStats s;
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  double sum = 0;
  for (double v : values) sum += v;
  s.count = static_cast<int64_t>(n);
  s.min = values.front();
  s.max = values.back();
  s.mean = sum / static_cast<double>(n);
  double var = 0;
  for (double v : values) var += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(var / static_cast<double>(n));
  s.median = n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  const size_t rank90 = static_cast<size_t>(std::ceil(0.9 * static_cast<double>(n)));
  s.p90 = values[rank90 == 0 ? 0 : rank90 - 1];
  return s;
}

}  // namespace wq
