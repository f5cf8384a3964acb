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
  n.pair_table = false;
  for (std::size_t k = 1; k < cfg.table.size(); ++k) {
    const ContactParams& a = cfg.table[0];
    const ContactParams& b = cfg.table[k];
    // Identical entries need no table; compare field by field (the struct has padding).
    const bool same = a.model == b.model && a.stiffness_from_modulus == b.stiffness_from_modulus && a.kn == b.kn && a.ks == b.ks &&
                      a.emod == b.emod && a.kappa == b.kappa && a.e_eff == b.e_eff && a.g_eff == b.g_eff && a.mu == b.mu &&
                      a.mu_r == b.mu_r && a.damping == b.damping && a.beta_n == b.beta_n && a.beta_s == b.beta_s &&
                      a.gamma_n == b.gamma_n && a.gamma_t == b.gamma_t && a.dashpot_mode == b.dashpot_mode &&
                      a.friction_on_total_normal == b.friction_on_total_normal;
    if (!same) n.pair_table = true;
  }
  return n;
}

}  // namespace rd
