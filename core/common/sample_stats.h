#pragma once
// Summary statistics of a sample, shared by the input validation and the
// report so that both define the median and the 90th percentile alike.
#include <cstdint>
#include <vector>

namespace wq {

struct SampleStats {
  int64_t count = 0;
  double min = 0, max = 0, mean = 0;
  double std = 0;     // population standard deviation
  double median = 0;  // the middle value, or the mean of the two middle ones
  double p90 = 0;     // nearest rank
};

// All zero for an empty sample.
SampleStats sample_stats(std::vector<double> values);

}  // namespace wq
