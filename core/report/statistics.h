#pragma once
// Summaries and fixed-width histograms of samples, written straight into the
// report's messages.
#include <vector>

#include "core/common/sample_stats.h"
#include "wavequad/v1/report.pb.h"

namespace wq {

// Count, min, max, mean, standard deviation, median and 90th percentile
// (nearest-rank; sample_stats). All zero for an empty sample.
wavequad::v1::Statistics summarize(std::vector<double> values);
wavequad::v1::Statistics to_statistics(const SampleStats& stats);

// `bins` bins of `width` from `lower`; values outside go to below/above.
wavequad::v1::Histogram make_histogram(const std::vector<double>& values, double lower, double width,
                                       int bins);

}  // namespace wq
