// Host-side helpers of the engine interface that need no Kokkos.
#include <algorithm>
#include <cmath>

#include "kernels/engine.hpp"

namespace rd {

double GenerationSpec::rmax() const {
  double r = 0.0;
  for (int c = 0; c < nclasses; ++c) r = std::max(r, class_hi[c]);
  return r;
}

double GenerationSpec::rmin() const {
  double r = class_lo[0];
  for (int c = 0; c < nclasses; ++c) r = std::min(r, class_lo[c]);
  return r;
}

long long GenerationSpec::capacity(int dim) const {
  const double cell = 2.0 * rmax() * (1.0 + gap);
  long long cap = 1;
  for (int d = 0; d < dim; ++d) cap *= std::max(0LL, static_cast<long long>(std::floor((hi[d] - lo[d]) / cell)));
  return cap;
}

// Whether table entry k = a * nmat + b can be read: particle-particle or particle-wall.
bool entry_used(const EngineConfig& cfg, int k) {
  std::vector<char> particle(cfg.nmat, 0), wall(cfg.nmat, 0);
  for (const auto& g : cfg.blocks) particle[g.material] = 1;
  for (const auto& w : cfg.walls) wall[w.material] = 1;
  if (cfg.blocks.empty()) std::fill(particle.begin(), particle.end(), 1);  // explicit particles: any material
  const int a = k / cfg.nmat, b = k % cfg.nmat;
  return (particle[a] && (particle[b] || wall[b])) || (particle[b] && (particle[a] || wall[a]));
}

int representative_entry(const EngineConfig& cfg) {
  for (int k = 0; k < static_cast<int>(cfg.table.size()); ++k)
    if (entry_used(cfg, k)) return k;
  return 0;
}

FeatureNeeds needs_of(const EngineConfig& cfg) {
  FeatureNeeds n;
  n.rotation = !cfg.rotation_locked;
  n.rolling = false;
  n.history = false;
  for (const auto& p : cfg.table) {
    if (p.mu_r > 0.0 && n.rotation) n.rolling = true;
    const bool has_shear_spring = p.model == NormalModel::hertz_mindlin ? p.g_eff > 0.0 : (p.stiffness_from_modulus || p.ks > 0.0);
    if (has_shear_spring && p.mu > 0.0) n.history = true;
  }
  // Only pairs that can meet count: particle-particle and particle-wall (a wall-wall entry is never read).
  const int first = representative_entry(cfg);
  n.pair_table = false;
  for (std::size_t k = 0; k < cfg.table.size() && first >= 0; ++k) {
    if (!entry_used(cfg, static_cast<int>(k))) continue;
    if (cfg.table[k] != cfg.table[first]) n.pair_table = true;  // identical entries need no table
  }
  return n;
}

}  // namespace rd
