#pragma once
// Checks every wave test makes of a solve.
#include <gtest/gtest.h>

#include "core/wave/wave.h"

namespace wq::test {

// The energy falls at every accepted LM step.
inline void expect_monotone(const WaveResult& r) {
  ASSERT_FALSE(r.energy_history.empty());
  for (size_t k = 1; k < r.energy_history.size(); ++k)
    EXPECT_LT(r.energy_history[k], r.energy_history[k - 1]) << "accepted step " << k;
}

struct ConstrainedCounts {
  int features = 0, corners = 0;
};

// Eqs. 20-21 hold exactly: ss = 0 on feature vertices, cs = sc = ss = 0 on
// corners. Returns how many of each there were.
inline ConstrainedCounts expect_constraints_exact(const WaveProblem& p, const WaveResult& r) {
  ConstrainedCounts n;
  for (int v = 0; v < p.num_vertices; ++v) {
    if (p.kind[v] == WaveVertexKind::Free) continue;
    if (p.kind[v] == WaveVertexKind::Corner) {
      ++n.corners;
      EXPECT_EQ(r.f[v][1], 0.0) << "corner " << v;
      EXPECT_EQ(r.f[v][2], 0.0) << "corner " << v;
    } else {
      ++n.features;
    }
    EXPECT_EQ(r.f[v][3], 0.0) << "vertex " << v;
  }
  return n;
}

}  // namespace wq::test
