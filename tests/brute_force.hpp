// O(N^2) references for the pair list, with their own pair logic (unordered pairs of ids; no ownership rule, no
// grid): what the engine's Verlet list must hold, checked from its exported pairs and a host snapshot.
#pragma once
#include <algorithm>
#include <set>
#include <utility>

#include "kernels/engine.hpp"

namespace rd::test {

struct ListCheck {
  long long missing = 0;     // pairs within r_i + r_j + skin at the build positions that the list lacks
  long long extra = 0;       // listed pairs beyond that cutoff
  long long duplicates = 0;  // pairs listed more than once (either orientation)
  long long bad() const { return missing + extra + duplicates; }
};

inline std::set<std::pair<long long, long long>> listed_pairs(const NeighborList& nl, long long* duplicates = nullptr) {
  std::set<std::pair<long long, long long>> s;
  for (std::size_t k = 0; k < nl.id_i.size(); ++k) {
    const auto key = std::minmax(nl.id_i[k], nl.id_j[k]);
    if (!s.insert(key).second && duplicates) ++*duplicates;
  }
  return s;
}

inline double distance2(const std::vector<double>& x, int dim, long long a, long long b) {
  double d2 = 0.0;
  for (int d = 0; d < dim; ++d) d2 += (x[a * dim + d] - x[b * dim + d]) * (x[a * dim + d] - x[b * dim + d]);
  return d2;
}

// The list against every pair at the positions of its last build.
inline ListCheck check_pair_list(IEngine& e) {
  const NeighborList nl = e.neighbor_list();
  const HostSnapshot h = e.snapshot();
  ListCheck c;
  const auto listed = listed_pairs(nl, &c.duplicates);
  const long long n = h.n;
  for (long long a = 0; a < n; ++a)
    for (long long b = a + 1; b < n; ++b) {
      const double cut = h.radius[a] + h.radius[b] + nl.skin;
      if (distance2(nl.x_build, h.dim, a, b) < cut * cut && !listed.count({a, b})) ++c.missing;
    }
  for (const auto& [a, b] : listed) {
    const double cut = h.radius[a] + h.radius[b] + nl.skin;
    if (!(distance2(nl.x_build, h.dim, a, b) < cut * cut)) ++c.extra;
  }
  return c;
}

// Overlapping pairs at the present positions that the list lacks (a contact the pair kernel would miss).
inline long long missing_contacts(IEngine& e) {
  const auto listed = listed_pairs(e.neighbor_list());
  const HostSnapshot h = e.snapshot();
  long long miss = 0;
  for (long long a = 0; a < h.n; ++a)
    for (long long b = a + 1; b < h.n; ++b) {
      const double cut = h.radius[a] + h.radius[b];
      if (distance2(h.x, h.dim, a, b) < cut * cut && !listed.count({a, b})) ++miss;
    }
  return miss;
}

}  // namespace rd::test
