#include "core/quad/side_counts.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>

#include <Eigen/Dense>

#include "core/common/errors.h"
#include "core/field/geometry.h"

namespace wq {

namespace {

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// The sides of a chart cut at its flat corner f: a-v and v-b meet at v = f,
// b-x and x-a are opposite them.
struct TriangleSides {
  int av, vb, bx, xa;
};
TriangleSides triangle_sides(const Chart& ch, int f) {
  return {ch.sides[(f + 3) & 3], ch.sides[f], ch.sides[(f + 1) & 3], ch.sides[(f + 2) & 3]};
}

// The classes of edges tied by opposite sides of the grid charts, and per
// class the mean of side length / domain extent over its occurrences.
struct Layout {
  std::vector<int> flat;                   // per chart: the corner cut, or -1
  std::vector<std::array<int, 2>> digon;   // per chart cut as a digon: its real corners, or {-1, -1}
  std::vector<int> class_of_edge;
  std::vector<double> mean_ratio;  // per class
  std::vector<double> weight;      // per class: its (chart, side) occurrences
  // Per digon: the distance between the middles of A and B over their
  // lengths' sum, so its cut's count is that share of A's and B's.
  std::vector<double> digon_cut_share;
};

Layout layout_of(const ChartParameterization& param, const std::vector<double>& length, std::vector<int> flat,
                 std::vector<std::array<int, 2>> digon) {
  const QuasiDualComplex& qd = param.complex;
  const int ne = static_cast<int>(qd.edges.size());
  std::vector<int> parent(ne);
  std::iota(parent.begin(), parent.end(), 0);
  for (size_t c = 0; c < qd.charts.size(); ++c) {
    if (flat[c] >= 0 || digon[c][0] >= 0) continue;
    for (int k = 0; k < 2; ++k) {
      const int a = find_root(parent, qd.charts[c].sides[k]), b = find_root(parent, qd.charts[c].sides[k + 2]);
      if (a != b) parent[a] = b;
    }
  }
  Layout out;
  out.flat = std::move(flat);
  out.digon = std::move(digon);
  out.class_of_edge.assign(ne, -1);
  std::vector<int> class_of_root(ne, -1);
  for (int e = 0; e < ne; ++e) {
    const int r = find_root(parent, e);
    if (class_of_root[r] < 0) {
      class_of_root[r] = static_cast<int>(out.mean_ratio.size());
      out.mean_ratio.push_back(0);
    }
    out.class_of_edge[e] = class_of_root[r];
  }
  out.weight.assign(out.mean_ratio.size(), 0);
  for (size_t c = 0; c < qd.charts.size(); ++c)
    for (int k = 0; k < 4; ++k) {
      const double extent = (k % 2 == 0) ? param.domains[c].width : param.domains[c].height;
      if (!(extent > 0)) continue;
      const int cl = out.class_of_edge[qd.charts[c].sides[k]];
      out.mean_ratio[cl] += length[qd.charts[c].sides[k]] / extent;
      out.weight[cl] += 1;
    }
  for (size_t cl = 0; cl < out.mean_ratio.size(); ++cl) {
    if (out.weight[cl] > 0) out.mean_ratio[cl] /= out.weight[cl];
    else out.mean_ratio[cl] = 1.0, out.weight[cl] = 1;
  }
  return out;
}

struct Solution {
  std::vector<int> class_count;
  std::vector<int> corner_rows;                 // per chart
  std::vector<std::array<int, 3>> digon_cut;    // per chart
  std::vector<int> failed_charts;  // cut charts whose equations gave no P, R, Q >= 1
};

// The sides of a digon with real corners r0, r1: A from r0 to r1, B back.
void digon_sides(const Chart& ch, const std::array<int, 2>& r, std::vector<int>& a, std::vector<int>& b) {
  a.clear(), b.clear();
  for (int k = r[0]; k != r[1]; k = (k + 1) & 3) a.push_back(ch.sides[k]);
  for (int k = r[1]; k != r[0]; k = (k + 1) & 3) b.push_back(ch.sides[k]);
}

// Integer counts near the targets: each class on its own is its rounded
// target; the classes at triangle charts solve x_bx = x_av + Q and
// x_xa = x_vb + Q per triangle, those at a digon its three equations (A and
// B the sums of its triangles' sides along them, the cut the same in both).
// Their least squares (weights: occurrences; Q's target: half the excess of
// the opposite sides over the straight one, a digon's P, R, Q from its cut
// through the middles of A and B, all at least 1) is solved in the nullspace
// of the equations, eliminated with unit pivots so integer free counts give
// integer dependent ones; the free ones are rounded, then moved one at a time
// while that lowers the squares.
Solution solve_counts(const ChartParameterization& param, const Layout& layout, const std::vector<double>& target) {
  const auto& charts = param.complex.charts;
  Solution out;
  out.class_count.resize(target.size());
  for (size_t cl = 0; cl < target.size(); ++cl)
    out.class_count[cl] = std::max(1, static_cast<int>(std::lround(std::min(target[cl], 1e6))));
  out.corner_rows.assign(charts.size(), 0);
  out.digon_cut.assign(charts.size(), {0, 0, 0});

  std::vector<int> cut_charts;
  for (size_t c = 0; c < charts.size(); ++c) {
    if (layout.digon[c][0] >= 0) {
      cut_charts.push_back(static_cast<int>(c));
      continue;
    }
    if (layout.flat[c] < 0) continue;
    const TriangleSides t = triangle_sides(charts[c], layout.flat[c]);
    const auto& cls = layout.class_of_edge;
    if (cls[t.bx] == cls[t.av] || cls[t.xa] == cls[t.vb])
      out.failed_charts.push_back(static_cast<int>(c));  // Q would be 0
    else
      cut_charts.push_back(static_cast<int>(c));
  }
  if (!out.failed_charts.empty() || cut_charts.empty()) return out;

  // Variables: the classes at cut charts (registered in the order of the
  // charts' sides: pivots break ties by it), then per triangle its Q, per
  // digon its triangles' P, R, Q.
  std::vector<int> local(target.size(), -1), classes;
  auto var_of = [&](int edge) {
    const int cl = layout.class_of_edge[edge];
    if (local[cl] < 0) local[cl] = static_cast<int>(classes.size()), classes.push_back(cl);
    return local[cl];
  };
  std::vector<int> a_sides, b_sides;
  for (int c : cut_charts) {
    if (layout.digon[c][0] >= 0) {
      digon_sides(charts[c], layout.digon[c], a_sides, b_sides);
      for (int e : a_sides) var_of(e);
      for (int e : b_sides) var_of(e);
      continue;
    }
    const TriangleSides t = triangle_sides(charts[c], layout.flat[c]);
    for (int e : {t.av, t.vb, t.bx, t.xa}) var_of(e);
  }
  const int nk = static_cast<int>(classes.size());
  std::vector<int> first_var;  // per cut chart
  int n = nk;
  for (int c : cut_charts) first_var.push_back(n), n += layout.digon[c][0] >= 0 ? 6 : 1;
  Eigen::VectorXd w = Eigen::VectorXd::Ones(n), z0(n);
  for (int i = 0; i < nk; ++i) w[i] = layout.weight[classes[i]], z0[i] = target[classes[i]];
  std::vector<std::vector<long long>> rows;
  std::vector<int> row_chart;  // per equation row: its cut chart
  auto add_row = [&](int c, const std::vector<std::pair<int, int>>& terms) {
    rows.emplace_back(n, 0);
    for (auto [j, a] : terms) rows.back()[j] += a;
    row_chart.push_back(c);
  };
  for (size_t i = 0; i < cut_charts.size(); ++i) {
    const int c = cut_charts[i], v = first_var[i];
    if (layout.digon[c][0] < 0) {
      const TriangleSides t = triangle_sides(charts[c], layout.flat[c]);
      const int av = var_of(t.av), vb = var_of(t.vb), bx = var_of(t.bx), xa = var_of(t.xa);
      z0[v] = std::max(1.0, 0.5 * (z0[bx] + z0[xa] - z0[av] - z0[vb]));
      add_row(c, {{bx, 1}, {av, -1}, {v, -1}});
      add_row(c, {{xa, 1}, {vb, -1}, {v, -1}});
      continue;
    }
    // P1, R1, Q1, P2, R2, Q2 at v .. v + 5.
    digon_sides(charts[c], layout.digon[c], a_sides, b_sides);
    std::vector<std::pair<int, int>> a_row, b_row;
    double ta = 0, tb = 0;
    for (int e : a_sides) a_row.push_back({var_of(e), 1}), ta += z0[var_of(e)];
    for (int e : b_sides) b_row.push_back({var_of(e), 1}), tb += z0[var_of(e)];
    const double cut = std::max(1.0, layout.digon_cut_share[c] * (ta + tb));
    const double x1 = 0.5 * ta, y1 = 0.5 * tb, x2 = ta - x1, y2 = tb - y1;
    const std::array<double, 6> t0{0.5 * (x1 + cut - y1), 0.5 * (x1 + y1 - cut), 0.5 * (cut + y1 - x1),
                                   0.5 * (x2 + y2 - cut), 0.5 * (x2 + cut - y2), 0.5 * (y2 + cut - x2)};
    for (int k = 0; k < 6; ++k) z0[v + k] = std::max(1.0, t0[k]);
    for (int k : {0, 1, 3, 4}) a_row.push_back({v + k, -1});  // A = (P1 + R1) + (P2 + R2)
    for (int k : {1, 2, 3, 5}) b_row.push_back({v + k, -1});  // B = (R1 + Q1) + (P2 + Q2)
    add_row(c, a_row);
    add_row(c, b_row);
    add_row(c, {{v, 1}, {v + 2, 1}, {v + 4, -1}, {v + 5, -1}});  // the cut: P1 + Q1 = R2 + Q2
  }
  const int m = static_cast<int>(rows.size());
  std::vector<long long> rhs(m, 0);
  // Continuous least squares with the bounds z >= 1 held by an active set:
  // the variable lowest below 1 is pinned to 1 (a row z_j = 1) and the rest
  // solved again. z = z0 - W^-1 C^T (C W^-1 C^T)^+ (C z0 - d).
  Eigen::VectorXd z_real = z0;
  for (int round = 0; round <= n; ++round) {
    const int mr = static_cast<int>(rows.size());
    Eigen::MatrixXd C(mr, n);
    Eigen::VectorXd d(mr);
    for (int r = 0; r < mr; ++r) {
      d[r] = static_cast<double>(rhs[r]);
      for (int j = 0; j < n; ++j) C(r, j) = static_cast<double>(rows[r][j]);
    }
    const Eigen::MatrixXd CW = C * w.cwiseInverse().asDiagonal();
    const Eigen::VectorXd lambda = (CW * C.transpose()).completeOrthogonalDecomposition().solve(C * z0 - d);
    z_real = z0 - CW.transpose() * lambda;
    int lowest = -1;
    for (int j = 0; j < n; ++j)
      if (z_real[j] < 1 - 1e-9 && (lowest < 0 || z_real[j] < z_real[lowest])) lowest = j;
    if (lowest < 0) break;
    rows.emplace_back(n, 0);
    rows.back()[lowest] = 1;
    rhs.push_back(1);
  }

  // Reduced row echelon form with unit pivots, the lightest variable first:
  // z_pivot = rhs - (the row's other terms). A pin that no unit pivot can
  // hold is left out (it only helps the rounding).
  const int mr = static_cast<int>(rows.size());
  std::vector<int> pivot_of_row(mr, -1);
  std::vector<char> is_pivot(n, 0);
  for (int r = 0; r < mr; ++r) {
    // A row's common factor (2 where a chain of triangles asks for an even
    // sum) can go when it divides the right-hand side.
    long long g = 0;
    for (long long x : rows[r]) g = std::gcd(g, std::llabs(x));
    if (g > 1 && rhs[r] % g == 0) {
      for (auto& x : rows[r]) x /= g;
      rhs[r] /= g;
    }
    int best = -1;
    bool nonzero = false;
    for (int j = 0; j < n; ++j) {
      if (rows[r][j] != 0) nonzero = true;
      if (is_pivot[j] || std::llabs(rows[r][j]) != 1) continue;
      if (best < 0 || w[j] < w[best]) best = j;
    }
    if (best < 0) {
      if (r < m && (nonzero || rhs[r] != 0)) out.failed_charts.push_back(row_chart[r]);
      continue;
    }
    if (rows[r][best] < 0) {
      for (auto& x : rows[r]) x = -x;
      rhs[r] = -rhs[r];
    }
    for (int r2 = 0; r2 < mr; ++r2) {
      if (r2 == r || rows[r2][best] == 0) continue;
      const long long f = rows[r2][best];
      for (int j = 0; j < n; ++j) rows[r2][j] -= f * rows[r][j];
      rhs[r2] -= f * rhs[r];
    }
    pivot_of_row[r] = best;
    is_pivot[best] = 1;
  }
  if (!out.failed_charts.empty()) return out;

  // Each free variable's effect on the pivots: z_pivot -= coefficient * z_free.
  std::vector<std::vector<std::pair<int, long long>>> effect(n);
  for (int r = 0; r < mr; ++r)
    if (pivot_of_row[r] >= 0)
      for (int j = 0; j < n; ++j)
        if (j != pivot_of_row[r] && rows[r][j] != 0) effect[j].emplace_back(pivot_of_row[r], rows[r][j]);
  std::vector<long long> z(n, 0);
  for (int r = 0; r < mr; ++r)
    if (pivot_of_row[r] >= 0) z[pivot_of_row[r]] = rhs[r];
  for (int j = 0; j < n; ++j)
    if (!is_pivot[j]) z[j] = std::max(1LL, std::llround(z_real[j]));
  for (int j = 0; j < n; ++j)
    for (const auto& [p, a] : effect[j]) z[p] -= a * z[j];
  auto term = [&](int j, long long v) {
    const double d = static_cast<double>(v) - z0[j];
    return w[j] * d * d + (v < 1 ? 1e9 * static_cast<double>(1 - v) : 0.0);
  };
  for (int round = 0; round < 4 * n; ++round) {
    int best_j = -1, best_step = 0;
    double best = -1e-12;
    for (int j = 0; j < n; ++j) {
      if (is_pivot[j]) continue;
      for (int step : {-1, 1}) {
        if (z[j] + step < 1) continue;
        double delta = term(j, z[j] + step) - term(j, z[j]);
        for (const auto& [p, a] : effect[j]) delta += term(p, z[p] - a * step) - term(p, z[p]);
        if (delta < best) best = delta, best_j = j, best_step = step;
      }
    }
    if (best_j < 0) break;
    z[best_j] += best_step;
    for (const auto& [p, a] : effect[best_j]) z[p] -= a * best_step;
  }
  for (size_t i = 0; i < cut_charts.size(); ++i) {
    const int c = cut_charts[i], v = first_var[i], nv = layout.digon[c][0] >= 0 ? 6 : 1;
    bool ok = true;
    for (int k = 0; k < nv; ++k) ok = ok && z[v + k] >= 1;
    for (int e : charts[c].sides) ok = ok && z[local[layout.class_of_edge[e]]] >= 1;
    if (!ok) out.failed_charts.push_back(c);
  }
  if (!out.failed_charts.empty()) return out;
  for (int i = 0; i < nk; ++i) out.class_count[classes[i]] = static_cast<int>(std::min<long long>(z[i], 1000000));
  for (size_t i = 0; i < cut_charts.size(); ++i) {
    const int c = cut_charts[i], v = first_var[i];
    if (layout.digon[c][0] < 0) {
      out.corner_rows[c] = static_cast<int>(z[v]);
      continue;
    }
    // x1 = P1 + R1, y1 = R1 + Q1, the cut P1 + Q1.
    out.digon_cut[c] = {static_cast<int>(z[v] + z[v + 1]), static_cast<int>(z[v + 1] + z[v + 2]),
                        static_cast<int>(z[v] + z[v + 2])};
  }
  return out;
}

std::vector<double> scaled_targets(const Layout& layout, double scale) {
  std::vector<double> t(layout.mean_ratio.size());
  for (size_t cl = 0; cl < t.size(); ++cl) t[cl] = std::min(scale * layout.mean_ratio[cl], 1e6);
  return t;
}

// The point at `at` (a length) along a digon's sides from corner `from` to
// corner `to` of chart ch.
Eigen::Vector3d point_along(const TriMesh& mesh, const QuasiDualComplex& qd, const Chart& ch, int from, int to,
                            double at) {
  Eigen::Vector3d last = point(mesh, qd.nodes[ch.corners[from]].vertex);
  for (int k = from; k != to; k = (k + 1) & 3) {
    std::vector<int> vs = qd.edges[ch.sides[k]].vertices;
    if (ch.reversed[k]) std::reverse(vs.begin(), vs.end());
    for (size_t i = 1; i < vs.size(); ++i) {
      const Eigen::Vector3d a = point(mesh, vs[i - 1]), b = point(mesh, vs[i]);
      const double l = (b - a).norm();
      if (l >= at && l > 0) return a + (at / l) * (b - a);
      at -= l;
      last = b;
    }
  }
  return last;
}

// Which flat-corner charts are cut: all whose equations have a solution;
// of those, only the ones at which no strip strays far from its target; none.
enum class Cuts { All, NearTargets, None };

// Counts from per-class targets; a triangle whose equations fail is gridded
// again (its opposite sides tied) and the rest solved anew.
struct Counted {
  Layout layout;
  Solution solution;
  SideCounts counts;
};

class CountProblem {
 public:
  CountProblem(const TriMesh& mesh, const ChartParameterization& param, const SideCountOptions& options)
      : param_(param) {
    const QuasiDualComplex& qd = param.complex;
    if (param.domains.size() != qd.charts.size())
      throw InvalidInput("quads: the parameterization has " + std::to_string(param.domains.size()) +
                         " domains for " + std::to_string(qd.charts.size()) + " charts");
    length_.resize(qd.edges.size());
    for (size_t e = 0; e < qd.edges.size(); ++e) length_[e] = path_length(mesh, qd.edges[e]);
    flat_ = flat_corners(mesh, param, options.flat_corner_degrees);
    digon_ = digon_corners(mesh, param, options.flat_corner_degrees);
    cut_share_.assign(qd.charts.size(), 0.0);
    for (size_t c = 0; c < qd.charts.size(); ++c) {
      const auto [r0, r1] = digon_[c];
      if (r0 < 0) continue;
      const Chart& ch = qd.charts[c];
      const auto [la, lb] = digon_side_sums(ch, digon_[c], length_);
      if (la + lb > 0)
        cut_share_[c] = (point_along(mesh, qd, ch, r0, r1, 0.5 * la) - point_along(mesh, qd, ch, r1, r0, 0.5 * lb))
                            .norm() /
                        (la + lb);
    }
    max_deviation_ = options.max_strip_deviation;
    grid_ = layout_of(param, length_, std::vector<int>(qd.charts.size(), -1), no_digons());
  }

  // Quads of the grid layout (no chart cut) at per-class counts round(scale
  // * mean ratio): what the fit bisects.
  int64_t grid_quads_at(double scale) const {
    const std::vector<double> target = scaled_targets(grid_, scale);
    std::vector<int> count(target.size());
    for (size_t cl = 0; cl < target.size(); ++cl) count[cl] = std::max(1, static_cast<int>(std::lround(target[cl])));
    int64_t quads = 0;
    for (const Chart& ch : param_.complex.charts)
      quads += int64_t(count[grid_.class_of_edge[ch.sides[0]]]) * count[grid_.class_of_edge[ch.sides[1]]];
    return quads;
  }

  Counted counts(const std::function<std::vector<double>(const Layout&)>& targets, Cuts cuts) const {
    std::vector<int> flat = cuts == Cuts::None ? std::vector<int>(flat_.size(), -1) : flat_;
    std::vector<std::array<int, 2>> digon = cuts == Cuts::None ? no_digons() : digon_;
    for (;;) {
      Counted out;
      out.layout = layout_of(param_, length_, flat, digon);
      out.layout.digon_cut_share = cut_share_;
      const std::vector<double> target = targets(out.layout);
      out.solution = solve_counts(param_, out.layout, target);
      if (out.solution.failed_charts.empty() && cuts == Cuts::NearTargets)
        out.solution.failed_charts = strayed_cuts(out, target);
      if (out.solution.failed_charts.empty()) {
        out.counts = counts_of(out.layout, out.solution.class_count, out.solution.corner_rows,
                               out.solution.digon_cut);
        return out;
      }
      for (int c : out.solution.failed_charts) flat[c] = -1, digon[c] = {-1, -1};
    }
  }

  // The cut charts at which a strip's count strayed from its target by more
  // than max_strip_deviation of it (at least one quad). Cuts in a row along
  // a strip each add their corner rows to it, and closed strips through
  // several of them push their counts far from the sizes (igea at 2000
  // quads: 56 cuts took the solved total from 1864 to 4472).
  std::vector<int> strayed_cuts(const Counted& c, const std::vector<double>& target) const {
    std::vector<int> strayed;
    const auto& charts = param_.complex.charts;
    for (size_t ch = 0; ch < charts.size(); ++ch) {
      if (c.layout.flat[ch] < 0 && c.layout.digon[ch][0] < 0) continue;
      for (int e : charts[ch].sides) {
        const int cl = c.layout.class_of_edge[e];
        if (std::abs(c.solution.class_count[cl] - target[cl]) > std::max(1.0, max_deviation_ * target[cl])) {
          strayed.push_back(static_cast<int>(ch));
          break;
        }
      }
    }
    return strayed;
  }

  SideCounts counts_of(const Layout& layout, const std::vector<int>& class_count, const std::vector<int>& corner_rows,
                       const std::vector<std::array<int, 3>>& digon_cut) const {
    SideCounts out;
    out.edge_count.resize(layout.class_of_edge.size());
    for (size_t e = 0; e < layout.class_of_edge.size(); ++e) out.edge_count[e] = class_count[layout.class_of_edge[e]];
    out.flat_corner = layout.flat;
    out.corner_rows = corner_rows;
    out.digon_corners = layout.digon;
    out.digon_cut = digon_cut;
    for (size_t c = 0; c < param_.complex.charts.size(); ++c) out.quads += chart_quads(param_, out, int(c));
    return out;
  }

 private:
  const ChartParameterization& param_;
  std::vector<double> length_;
  std::vector<std::array<int, 2>> no_digons() const {
    return std::vector<std::array<int, 2>>(param_.complex.charts.size(), {-1, -1});
  }
  std::vector<int> flat_;
  std::vector<std::array<int, 2>> digon_;
  std::vector<double> cut_share_;  // per digon, Layout::digon_cut_share
  double max_deviation_ = 0.5;
  Layout grid_;
};

}  // namespace

namespace {

// Per chart, which of its corners are at least min_degrees (the chart's
// triangle angles at the node summed).
std::vector<std::array<bool, 4>> flat_corner_flags(const TriMesh& mesh, const ChartParameterization& param,
                                                   double min_degrees) {
  const auto& charts = param.complex.charts;
  std::vector<std::array<double, 4>> angle(charts.size(), {0, 0, 0, 0});
  for (auto f : mesh.faces()) {
    const int c = f.idx() < static_cast<int>(param.face_chart.size()) ? param.face_chart[f.idx()] : -1;
    if (c < 0 || c >= static_cast<int>(charts.size())) continue;
    for (auto h : mesh.fh_range(f)) {
      const int v = mesh.from_vertex_handle(h).idx();
      for (int k = 0; k < 4; ++k)
        if (param.complex.nodes[charts[c].corners[k]].vertex == v) angle[c][k] += tip_angle(mesh, h);
    }
  }
  const double limit = min_degrees * kPi / 180.0;
  std::vector<std::array<bool, 4>> flat(charts.size());
  for (size_t c = 0; c < charts.size(); ++c)
    for (int k = 0; k < 4; ++k) flat[c][k] = angle[c][k] >= limit;
  return flat;
}

}  // namespace

std::vector<int> flat_corners(const TriMesh& mesh, const ChartParameterization& param, double min_degrees) {
  const auto flags = flat_corner_flags(mesh, param, min_degrees);
  std::vector<int> flat(flags.size(), -1);
  for (size_t c = 0; c < flags.size(); ++c) {
    int found = -1, n = 0;
    for (int k = 0; k < 4; ++k)
      if (flags[c][k]) found = k, ++n;
    if (n == 1) flat[c] = found;
  }
  return flat;
}

std::vector<std::array<int, 2>> digon_corners(const TriMesh& mesh, const ChartParameterization& param,
                                              double min_degrees) {
  const auto flags = flat_corner_flags(mesh, param, min_degrees);
  std::vector<std::array<int, 2>> out(flags.size(), {-1, -1});
  for (size_t c = 0; c < flags.size(); ++c) {
    std::vector<int> real;
    for (int k = 0; k < 4; ++k)
      if (!flags[c][k]) real.push_back(k);
    if (real.size() == 2) out[c] = {real[0], real[1]};
  }
  return out;
}

std::array<std::array<int, 3>, 2> digon_triangles(int a_quads, int b_quads, const std::array<int, 3>& cut) {
  // Sides (P + R, P + Q, R + Q) -> P, R, Q; 0 where the sum is odd.
  auto split = [](int pr, int pq, int rq) -> std::array<int, 3> {
    if ((pr + pq + rq) % 2 != 0) return {0, 0, 0};
    return {(pr + pq - rq) / 2, (pr + rq - pq) / 2, (pq + rq - pr) / 2};
  };
  const auto [x1, y1, c] = cut;
  return {split(x1, c, y1), split(a_quads - x1, b_quads - y1, c)};
}

int64_t chart_quads(const ChartParameterization& param, const SideCounts& counts, int c) {
  const Chart& ch = param.complex.charts[c];
  const auto& n = counts.edge_count;
  if (c < static_cast<int>(counts.digon_corners.size()) && counts.digon_corners[c][0] >= 0) {
    const auto [a, b] = digon_side_sums(ch, counts.digon_corners[c], n);
    int64_t quads = 0;
    for (const auto& [p, r, q] : digon_triangles(a, b, counts.digon_cut[c]))
      quads += int64_t(p) * q + int64_t(r) * q + int64_t(p) * r;
    return quads;
  }
  const int f = c < static_cast<int>(counts.flat_corner.size()) ? counts.flat_corner[c] : -1;
  if (f < 0) return int64_t(n[ch.sides[0]]) * n[ch.sides[1]];
  const TriangleSides t = triangle_sides(ch, f);
  const int64_t p = n[t.av], r = n[t.vb], q = counts.corner_rows[c];
  return p * q + r * q + p * r;
}

SideCounts side_counts(const TriMesh& mesh, const ChartParameterization& param, double scale,
                       const SideCountOptions& options) {
  if (!(scale > 0) || !std::isfinite(scale))
    throw InvalidInput("quads: the side-count scale must be positive, got " + std::to_string(scale));
  const CountProblem problem(mesh, param, options);
  return problem.counts([&](const Layout& l) { return scaled_targets(l, scale); }, Cuts::All).counts;
}

SideCounts fit_side_counts(const TriMesh& mesh, const ChartParameterization& param, int64_t target_quads,
                           const SideCountOptions& options) {
  if (target_quads < 1) throw InvalidInput("quads: the quad-count target must be at least 1");
  // The scale is bisected on the grid layout (no chart cut, one rounding
  // per class: fast); the cut charts then change the total, mostly by a few
  // quads each.
  const CountProblem problem(mesh, param, options);
  // Bracket: at lo the total is below the target (or every count is 1).
  double lo = 0, hi = 1;
  while (problem.grid_quads_at(hi) < target_quads && hi < 1e6) hi *= 2;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (problem.grid_quads_at(mid) < target_quads ? lo : hi) = mid;
  }
  // A few steps scale the cut layout's total onto the target (quads grow
  // with the square of the scale); the closest total is kept.
  struct Fit {
    Counted counted;
    double scale;
  };
  auto miss = [&](const Fit& f) { return std::llabs(f.counted.counts.quads - target_quads); };
  auto fitted = [&](Cuts cuts) {
    auto at = [&](double scale) {
      return Fit{problem.counts([&](const Layout& l) { return scaled_targets(l, scale); }, cuts), scale};
    };
    Fit best = at(lo);
    for (int step = 0; step < 4 && best.scale > 0; ++step) {
      const int64_t total = best.counted.counts.quads;
      if (total <= 0 || miss(best) * 50 <= target_quads) break;
      Fit tried = at(best.scale * std::sqrt(static_cast<double>(target_quads) / static_cast<double>(total)));
      if (miss(tried) >= miss(best)) break;
      best = std::move(tried);
    }
    return best;
  };
  // Cuts along a strip add up, and no scale may bring the total back (igea
  // at 2000 quads: 56 cuts gave 4026 at best): then the cuts at strips that
  // strayed are gridded again, and last all.
  Fit fit = fitted(Cuts::All);
  for (Cuts fewer : {Cuts::NearTargets, Cuts::None}) {
    if (double(miss(fit)) <= options.max_total_deviation * double(target_quads)) break;
    Fit tried = fitted(fewer);
    if (miss(tried) < miss(fit)) fit = std::move(tried);
  }
  const Counted& base = fit.counted;
  // One scale rounds every class at once, and a class whose strip crosses
  // many charts moves the total by hundreds of quads where it flips (fandisk
  // at 2000 quads: 1649 or more than 2350). From below, round up one class
  // at a time, those nearest to rounding up first, while that brings the
  // total closer to the target. Classes at triangle charts keep their
  // solved counts (their equations tie them).
  const Layout& layout = base.layout;
  std::vector<int> count = base.solution.class_count;
  const auto& charts = param.complex.charts;
  std::vector<char> tied(count.size(), 0);
  std::vector<std::vector<int>> charts_of_class(count.size());
  for (size_t c = 0; c < charts.size(); ++c) {
    if (layout.flat[c] >= 0 || layout.digon[c][0] >= 0) {
      for (int e : charts[c].sides) tied[layout.class_of_edge[e]] = 1;
      continue;
    }
    for (int k = 0; k < 2; ++k)
      if (k == 0 || layout.class_of_edge[charts[c].sides[1]] != layout.class_of_edge[charts[c].sides[0]])
        charts_of_class[layout.class_of_edge[charts[c].sides[k]]].push_back(int(c));
  }
  int64_t total = base.counts.quads;
  auto grid_quads = [&](const Chart& ch) {
    return int64_t(count[layout.class_of_edge[ch.sides[0]]]) * count[layout.class_of_edge[ch.sides[1]]];
  };
  std::vector<int> order(count.size());
  std::iota(order.begin(), order.end(), 0);
  auto shortfall = [&](int cl) { return double(count[cl]) + 0.5 - fit.scale * layout.mean_ratio[cl]; };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return shortfall(a) < shortfall(b); });
  for (int cl : order) {
    if (total >= target_quads) break;
    if (tied[cl]) continue;
    int64_t before = 0, after = 0;
    for (int c : charts_of_class[cl]) before += grid_quads(charts[c]);
    ++count[cl];
    for (int c : charts_of_class[cl]) after += grid_quads(charts[c]);
    const int64_t next = total + after - before;
    if (std::llabs(next - target_quads) < std::llabs(total - target_quads))
      total = next;
    else
      --count[cl];
  }
  return problem.counts_of(layout, count, base.solution.corner_rows, base.solution.digon_cut);
}

SideCounts uniform_side_counts(const TriMesh& mesh, const ChartParameterization& param, int s,
                               const SideCountOptions& options) {
  if (s < 1) throw InvalidInput("quads: subdivision must be at least 1, got " + std::to_string(s));
  const CountProblem problem(mesh, param, options);
  // The user's s is per chart side: a cut that pushes a strip past it is
  // gridded again.
  return problem.counts([&](const Layout& l) { return std::vector<double>(l.mean_ratio.size(), double(s)); },
                        Cuts::NearTargets)
      .counts;
}

}  // namespace wq
