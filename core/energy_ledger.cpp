#include "core/energy_ledger.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace rd {

double EnergyLedger::relative_error() const {
  const double scale = std::max(std::fabs(input()), std::fabs(held()));
  return scale > 0.0 ? error() / scale : 0.0;
}

EnergyLedger make_ledger(const EnergyReport& start, const EnergyReport& now, const RollerRecord* m0, const RollerRecord* m1) {
  EnergyLedger l;
  l.bed_gravity = start.gravity_potential - now.gravity_potential;
  l.wall_work = now.wall_work - start.wall_work;
  l.bed_kinetic = now.kinetic() - start.kinetic();
  // a bed loaded with overlaps starts with stored energy; a generated one reports none before its first step
  l.bed_elastic = now.elastic - (std::isfinite(start.elastic) ? start.elastic : 0.0);
  l.bed_dissipated = now.dissipated() - start.dissipated();
  if (m0 && m1) {
    l.has_machine = true;
    RollerRecord before = *m0, after = *m1;
    std::vector<double> v0, v1;
    visit_ledger_fields(before, [&](const char*, double& v) { v0.push_back(v); });
    visit_ledger_fields(after, [&](const char*, double& v) { v1.push_back(v); });
    std::size_t k = 0;
    visit_ledger_fields(l.machine, [&](const char*, double& v) {
      v = v1[k] - v0[k];
      ++k;
    });
  }
  return l;
}

}  // namespace rd
