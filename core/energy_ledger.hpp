// The energy balance of a run: the project's one closure check (tests, `rollerdem verify energy`, the energy
// series). Energy put in (gravity on the bed, moving walls, the machine's excitation, drive, gravity and
// repositioning) against energy held or dissipated (the bed's kinetic, elastic and dissipated energy, the
// machine's kinetic, coupling and support energies), each as the change since the ledger's start.
//
// It closes in three parts, so that an error can be placed:
//  - the bed: its held change against bed gravity + the walls' work on it (the drum's included), as the
//    engine books them;
//  - the machine: its held change against its inputs + the work of the particles on it, as the machine books
//    them (trapezoid rule over its velocity Verlet step);
//  - the whole system, which uses neither interface work: only what enters from outside.
// The whole system's error is the bed's + the machine's + the interface mismatch (the drum's work on the bed as
// the engine books it plus the bed's work on the drum as the machine books it).
#pragma once
#include "core/roller.hpp"
#include "kernels/engine.hpp"

namespace rd {

struct EnergyLedger {
  // the bed, change since the start (J): put in by gravity and every wall (the drum included); held or dissipated
  double bed_gravity = 0, wall_work = 0;
  double bed_kinetic = 0, bed_elastic = 0, bed_dissipated = 0;
  // the machine: the change since the start of each field visit_ledger_fields(RollerRecord&) lists (the others
  // zero), J. Its works are put in; work_contact is the particles' (the interface); reposition_released is the
  // bed's (energy stored in its contacts with the machine when the machine was set back)
  RollerRecord machine;
  bool has_machine = false;

  double bed_held() const { return bed_kinetic + bed_elastic + bed_dissipated + machine.reposition_released; }
  double machine_held() const {
    return machine.kinetic + machine.coupling_energy + machine.coupling_dissipated + machine.support_energy + machine.support_dissipated;
  }
  double machine_input() const { return machine.work_excitation + machine.work_drive + machine.work_gravity + machine.work_reposition; }
  // held - put in (J) of each part
  double bed_error() const { return bed_held() - (bed_gravity + wall_work); }
  double machine_error() const { return has_machine ? machine_held() - (machine_input() + machine.work_contact) : 0.0; }
  // The whole system; without a machine it is the bed's.
  double input() const { return has_machine ? bed_gravity + machine_input() : bed_gravity + wall_work; }
  double held() const { return bed_held() + (has_machine ? machine_held() : 0.0); }
  double error() const { return held() - input(); }
  double interface_error() const { return has_machine ? error() - bed_error() - machine_error() : 0.0; }
  // error relative to the energy that went through the system: the larger of what was put in and what is held
  double relative_error() const;
};

// Ledger between two engine energy reports, with the machine's record now and at the ledger's start (both
// nullptr: no machine). The machine's works are cumulative since its placement, so its start record is the one
// at placement or later.
EnergyLedger make_ledger(const EnergyReport& start, const EnergyReport& now, const RollerRecord* machine_start, const RollerRecord* machine_now);

// The fields a ledger's start needs, by name (restarts and prepared specimens carry them).
template <class Fn> void visit_ledger_fields(EnergyReport& e, Fn&& fn) {
  fn("kinetic_translation", e.kinetic_translation);
  fn("kinetic_rotation", e.kinetic_rotation);
  fn("elastic", e.elastic);
  fn("gravity_potential", e.gravity_potential);
  fn("diss_normal", e.diss_normal);
  fn("diss_shear", e.diss_shear);
  fn("diss_friction", e.diss_friction);
  fn("diss_rolling", e.diss_rolling);
  fn("diss_local", e.diss_local);
  fn("wall_work", e.wall_work);
}
template <class Fn> void visit_ledger_fields(RollerRecord& m, Fn&& fn) {
  fn("work_excitation", m.work_excitation);
  fn("work_drive", m.work_drive);
  fn("work_gravity", m.work_gravity);
  fn("work_reposition", m.work_reposition);
  fn("work_contact", m.work_contact);
  fn("reposition_released", m.reposition_released);
  fn("kinetic", m.kinetic);
  fn("coupling_energy", m.coupling_energy);
  fn("coupling_dissipated", m.coupling_dissipated);
  fn("support_energy", m.support_energy);
  fn("support_dissipated", m.support_dissipated);
}

}  // namespace rd
