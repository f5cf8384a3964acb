#include "core/energy_ledger.hpp"

#include <algorithm>
#include <cmath>

namespace rd {

double EnergyLedger::relative_error() const {
  const double scale = std::max(std::fabs(input()), std::fabs(held()));
  return scale > 0.0 ? error() / scale : 0.0;
}

std::vector<std::pair<std::string, double>> EnergyLedger::terms() const {
  std::vector<std::pair<std::string, double>> t = {
      {"bed_gravity", bed_gravity}, {"wall_work", wall_work}, {"bed_kinetic", bed_kinetic}, {"bed_elastic", bed_elastic}, {"bed_dissipated", bed_dissipated}};
  if (has_machine) {
    const std::vector<std::pair<std::string, double>> m = {{"excitation", excitation},
                                                           {"drive", drive},
                                                           {"machine_gravity", machine_gravity},
                                                           {"reposition", reposition},
                                                           {"contact_on_machine", contact_on_machine},
                                                           {"machine_kinetic", machine_kinetic},
                                                           {"coupling", coupling},
                                                           {"coupling_dissipated", coupling_dissipated},
                                                           {"support", support},
                                                           {"support_dissipated", support_dissipated},
                                                           {"reposition_released", reposition_released}};
    t.insert(t.end(), m.begin(), m.end());
  }
  t.insert(t.end(), {{"input", input()}, {"held", held()}, {"error", error()}, {"bed_error", bed_error()}});
  if (has_machine) t.insert(t.end(), {{"machine_error", machine_error()}, {"interface_error", interface_error()}});
  return t;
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
    l.excitation = m1->work_excitation - m0->work_excitation;
    l.drive = m1->work_drive - m0->work_drive;
    l.machine_gravity = m1->work_gravity - m0->work_gravity;
    l.reposition = m1->work_reposition - m0->work_reposition;
    l.contact_on_machine = m1->work_contact - m0->work_contact;
    l.reposition_released = m1->reposition_released - m0->reposition_released;
    l.machine_kinetic = m1->kinetic - m0->kinetic;
    l.coupling = m1->coupling_energy - m0->coupling_energy;
    l.coupling_dissipated = m1->coupling_dissipated - m0->coupling_dissipated;
    l.support = m1->support_energy - m0->support_energy;
    l.support_dissipated = m1->support_dissipated - m0->support_dissipated;
  }
  return l;
}

}  // namespace rd
