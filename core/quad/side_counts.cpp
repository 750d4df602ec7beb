#include "core/quad/side_counts.h"

#include <cmath>
#include <numeric>

#include "core/common/errors.h"

namespace wq {

namespace {

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// The classes of edges tied by opposite chart sides and, per class, the mean
// of side length / domain extent over its occurrences.
struct SideClasses {
  std::vector<int> class_of_edge;
  std::vector<double> mean_ratio;
};

SideClasses side_classes(const TriMesh& mesh, const ChartParameterization& param) {
  const QuasiDualComplex& qd = param.complex;
  const int ne = static_cast<int>(qd.edges.size());
  if (param.domains.size() != qd.charts.size())
    throw InvalidInput("quads: the parameterization has " + std::to_string(param.domains.size()) +
                       " domains for " + std::to_string(qd.charts.size()) + " charts");
  std::vector<int> parent(ne);
  std::iota(parent.begin(), parent.end(), 0);
  for (const Chart& ch : qd.charts)
    for (int k = 0; k < 2; ++k) {
      const int a = find_root(parent, ch.sides[k]), b = find_root(parent, ch.sides[k + 2]);
      if (a != b) parent[a] = b;
    }
  std::vector<double> length(ne);
  for (int e = 0; e < ne; ++e) length[e] = path_length(mesh, qd.edges[e]);
  SideClasses out;
  out.class_of_edge.assign(ne, -1);
  std::vector<int> class_of_root(ne, -1);
  for (int e = 0; e < ne; ++e) {
    const int r = find_root(parent, e);
    if (class_of_root[r] < 0) class_of_root[r] = static_cast<int>(out.mean_ratio.size()), out.mean_ratio.push_back(0);
    out.class_of_edge[e] = class_of_root[r];
  }
  std::vector<int> occurrences(out.mean_ratio.size(), 0);
  for (size_t c = 0; c < qd.charts.size(); ++c)
    for (int k = 0; k < 4; ++k) {
      const double extent = (k % 2 == 0) ? param.domains[c].width : param.domains[c].height;
      if (!(extent > 0)) continue;
      const int cl = out.class_of_edge[qd.charts[c].sides[k]];
      out.mean_ratio[cl] += length[qd.charts[c].sides[k]] / extent;
      ++occurrences[cl];
    }
  for (size_t cl = 0; cl < out.mean_ratio.size(); ++cl)
    out.mean_ratio[cl] = occurrences[cl] ? out.mean_ratio[cl] / occurrences[cl] : 1.0;
  return out;
}

std::vector<int> class_counts_at(const SideClasses& sc, double scale) {
  std::vector<int> class_count(sc.mean_ratio.size());
  for (size_t cl = 0; cl < class_count.size(); ++cl)
    class_count[cl] = std::max(1, static_cast<int>(std::lround(std::min(scale * sc.mean_ratio[cl], 1e6))));
  return class_count;
}

SideCounts counts_of(const ChartParameterization& param, const SideClasses& sc, const std::vector<int>& class_count) {
  SideCounts out;
  out.edge_count.resize(sc.class_of_edge.size());
  for (size_t e = 0; e < sc.class_of_edge.size(); ++e) out.edge_count[e] = class_count[sc.class_of_edge[e]];
  for (const Chart& ch : param.complex.charts)
    out.quads += int64_t(out.edge_count[ch.sides[0]]) * out.edge_count[ch.sides[1]];
  return out;
}

SideCounts counts_at(const ChartParameterization& param, const SideClasses& sc, double scale) {
  return counts_of(param, sc, class_counts_at(sc, scale));
}

}  // namespace

SideCounts side_counts(const TriMesh& mesh, const ChartParameterization& param, double scale) {
  if (!(scale > 0) || !std::isfinite(scale))
    throw InvalidInput("quads: the side-count scale must be positive, got " + std::to_string(scale));
  return counts_at(param, side_classes(mesh, param), scale);
}

SideCounts fit_side_counts(const TriMesh& mesh, const ChartParameterization& param, int64_t target_quads) {
  if (target_quads < 1) throw InvalidInput("quads: the quad-count target must be at least 1");
  const SideClasses sc = side_classes(mesh, param);
  // Bracket: at lo the total is below the target (or every count is 1).
  double lo = 0, hi = 1;
  while (counts_at(param, sc, hi).quads < target_quads && hi < 1e6) hi *= 2;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (counts_at(param, sc, mid).quads < target_quads ? lo : hi) = mid;
  }
  // One scale rounds every class at once, and a class whose strip crosses
  // many charts moves the total by hundreds of quads where it flips (fandisk
  // at 2000 quads: 1649 or more than 2350). From below, round up one class
  // at a time, those nearest to rounding up first, while that brings the
  // total closer to the target.
  std::vector<int> count = class_counts_at(sc, lo);
  const auto& charts = param.complex.charts;
  std::vector<std::vector<int>> charts_of_class(count.size());
  for (size_t c = 0; c < charts.size(); ++c)
    for (int k = 0; k < 2; ++k)
      if (k == 0 || sc.class_of_edge[charts[c].sides[1]] != sc.class_of_edge[charts[c].sides[0]])
        charts_of_class[sc.class_of_edge[charts[c].sides[k]]].push_back(int(c));
  int64_t total = counts_of(param, sc, count).quads;
  auto chart_quads = [&](const Chart& ch) {
    return int64_t(count[sc.class_of_edge[ch.sides[0]]]) * count[sc.class_of_edge[ch.sides[1]]];
  };
  std::vector<int> order(count.size());
  std::iota(order.begin(), order.end(), 0);
  auto shortfall = [&](int cl) { return double(count[cl]) + 0.5 - hi * sc.mean_ratio[cl]; };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return shortfall(a) < shortfall(b); });
  for (int cl : order) {
    if (total >= target_quads) break;
    int64_t before = 0, after = 0;
    for (int c : charts_of_class[cl]) before += chart_quads(charts[c]);
    ++count[cl];
    for (int c : charts_of_class[cl]) after += chart_quads(charts[c]);
    const int64_t next = total + after - before;
    if (std::llabs(next - target_quads) < std::llabs(total - target_quads))
      total = next;
    else
      --count[cl];
  }
  return counts_of(param, sc, count);
}

SideCounts uniform_side_counts(const ChartParameterization& param, int s) {
  if (s < 1) throw InvalidInput("quads: subdivision must be at least 1, got " + std::to_string(s));
  SideCounts out;
  out.edge_count.assign(param.complex.edges.size(), s);
  out.quads = int64_t(param.complex.charts.size()) * s * s;
  return out;
}

}  // namespace wq
