// The 2-DOF verification of the vibratory roller (seed 000 sec. 3.3, Yoo-Selig): the reference ODE of eq. 4-5,
// and the machine users run on a bed (core/roller.cpp's Roller, the one implementation of drum, frame,
// excitation and schedule) resting on a rigid support whose linear spring-dashpot contact has k = k_ds and
// c = c_ds (Fig. 8(a)), stepped with the engine in lockstep exactly as the run loop steps it.
//
// Sign convention of seed 000 for its outputs: displacements, velocities and forces downward positive, zero
// displacement where the masses sit before any force (gravity included) is applied. The excitation is the
// roller's, F(t) = F_e sin(2 pi f t) upward, in both models. Internally z is up.
#pragma once
#include <string>
#include <vector>

#include "kernels/contact/params.hpp"

namespace rd {

struct TwoDofParams {
  double m_d = 4466, m_f = 2534;       // kg (seed 000 Table 1, Sakai SV510D)
  double k_df = 6.02e6, c_df = 4000;   // N/m, kg/s: drum-frame coupling
  double k_ds = 8.0e6, c_ds = 2000;    // N/m, kg/s: drum-soil ("viscoelastic soil")
  double f_max = 108e3, freq = 30;     // N, Hz
  double g = 9.81;                     // m/s^2
  bool frame_inertia = true;           // false: the frame's weight is a static load on the drum (earlier studies)
};

// One sample in seed 000's convention (downward positive).
struct TwoDofSample {
  double t, x_d, v_d, x_f, v_f, f_c;  // s, m, m/s, m, m/s, N (drum-soil contact force)
};

// Reference: seed 000 eq. 4-6, always in contact, integrated by classical RK4 with step h, starting from
// static equilibrium at rest; one sample every `every` steps.
std::vector<TwoDofSample> two_dof_reference(const TwoDofParams& p, double t_end, double h, int every);

// The roller on a viscoelastic soil: a Roller (drum of radius 0.75 m, the frame coupled by its linear contact
// bond k_df, c_df, or the frame's weight as a static load) on one [[roller.support]] at height 0 with stiffness
// k_ds and damping ratio c_ds / (2 sqrt(k_ds m_d)) (so c = c_ds), placed at static equilibrium and vibrating from
// t = 0, with a particle-free engine (Serial space) in lockstep. The support pushes but does not pull: the
// reference's permanent contact and this one agree while the soil force stays positive (for seed 000's machine
// it stays between 43.0 and 91.9 kN over 42 s, `rollerdem verify two-dof --csv`, column fc_dem). dt must satisfy the run loop's checks (check_scene's machine limits).
// tests/test_machine.cpp runs the same wall scene through Simulation and finds these samples bitwise equal to its
// /series/machine rows.
struct DemRollerResult {
  std::vector<TwoDofSample> samples;
  double excitation_work = 0, gravity_work = 0;  // J, from the start
  double dissipated = 0;                         // J, soil and coupling dashpots
  double kinetic = 0, elastic = 0;               // J, at the end, relative to the start
};
DemRollerResult two_dof_machine(const TwoDofParams& p, double t_end, double dt, int every);

// Largest |a - b| over [t0, t1] divided by the reference's peak-to-peak range there, for x_d, x_f and f_c.
struct TwoDofError {
  double drum = 0, frame = 0, force = 0;
};
TwoDofError two_dof_error(const std::vector<TwoDofSample>& ref, const std::vector<TwoDofSample>& dem, double t0, double t1);

// Steady-state amplitude ratio and phase lag (rad) of a signal against the reference, fitted to
// sin/cos at the excitation frequency over [t0, t1].
struct AmplitudePhase {
  double amplitude_ratio = 1, phase = 0;
};
AmplitudePhase compare_harmonic(const std::vector<TwoDofSample>& ref, const std::vector<TwoDofSample>& dem, double freq, double t0, double t1,
                                int which /*0 drum, 1 frame, 2 force*/);

// Critical damping ratio of the drum-frame bond for seed 000's coupling (eq. 7 with the dimensions right).
double drum_frame_damping_ratio(const TwoDofParams& p);

}  // namespace rd
