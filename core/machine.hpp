// Vibratory roller machine: a rigid drum, optionally with a frame coupled by a spring-dashpot (seed 000
// sec. 3, Yoo-Selig 2-DOF), excited by F(t) = F_e sin(2 pi f t). Host-side rigid-body dynamics,
// integrated by velocity Verlet in lockstep with the particles; contacts with particles come from the
// engine, contacts with walls use the same contact-law functions as the kernels.
//
// Sign convention of seed 000 for its outputs: displacements, velocities and forces downward positive, zero
// displacement where the masses sit before any force (gravity included) is applied. Internally z is up.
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

// The DEM roller model on a viscoelastic soil wall: the drum is a rigid disc resting on a plane wall whose
// linear spring-dashpot contact (k_ds, c_ds, no clipping: the drum never lifts off in seed 000's check) is
// evaluated by the engine's contact law; the frame is a rigid body coupled to the drum by a linear contact
// bond (k_n = k_df, beta_n = c_df / (2 sqrt(k_df m_d m_f / (m_d + m_f))), force but no moment).
struct DemRollerResult {
  std::vector<TwoDofSample> samples;
  double excitation_work = 0, gravity_work = 0;  // J, from the start
  double dissipated = 0;                         // J, soil and coupling dashpots
  double kinetic = 0, elastic = 0;               // J, at the end, relative to the start
};
DemRollerResult two_dof_dem(const TwoDofParams& p, double t_end, double dt, int every);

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
