// The roller users run on a bed (core/roller.cpp: drum + frame, stepped in lockstep with the engine) resting on a
// spring-dashpot soil (k_ds, c_ds), against the lumped Yoo-Selig 2-DOF solution (seed 000 eq. 4-6) for the
// Sakai SV510D of seed 000 Table 1, over the transient (first 2 s, Fig. 9-10) and in steady state; the
// drum-alone model of earlier studies is visibly off; the machine's energy balance closes.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/machine.hpp"

using namespace rd;

TEST_CASE("seed 000 eq. 7 corrected: drum-frame damping ratio of the Sakai roller is 0.020", "[machine]") {
  CHECK(drum_frame_damping_ratio(TwoDofParams{}) == Approx(0.020).epsilon(0.03));
}

TEST_CASE("the roller (drum + frame) on the soil matches the 2-DOF reference within 1 % (transient and steady state)", "[machine]") {
  const TwoDofParams p;
  const double dt = 1e-5, t_end = 42.0;
  const auto ref = two_dof_reference(p, t_end, dt, 10);
  const auto dem = two_dof_machine(p, t_end, dt, 10).samples;
  const TwoDofError tr = two_dof_error(ref, dem, 0.0, 2.0);
  const TwoDofError ss = two_dof_error(ref, dem, 40.0, 42.0);
  INFO("transient: drum " << tr.drum << ", frame " << tr.frame << ", force " << tr.force << "; steady: drum " << ss.drum << ", frame "
                          << ss.frame << ", force " << ss.force);
  CHECK(tr.drum <= 0.01);
  CHECK(tr.frame <= 0.01);
  CHECK(tr.force <= 0.01);
  CHECK(ss.drum <= 0.01);
  CHECK(ss.frame <= 0.01);
  CHECK(ss.force <= 0.01);
  // the reference itself: static equilibrium at start and a response at the excitation frequency
  CHECK(ref.front().x_d == Approx((p.m_d + p.m_f) * p.g / p.k_ds));
  const AmplitudePhase self = compare_harmonic(ref, ref, p.freq, 40.0, 42.0, 0);
  CHECK(self.amplitude_ratio == Approx(1.0));
}

TEST_CASE("drum-alone model (frame weight as a static load) is off in amplitude and phase", "[machine]") {
  const TwoDofParams p;
  TwoDofParams alone = p;
  alone.frame_inertia = false;
  const double dt = 1e-5, t_end = 42.0;
  const auto ref = two_dof_reference(p, t_end, dt, 10);
  const auto dem = two_dof_machine(alone, t_end, dt, 10).samples;
  const TwoDofError tr = two_dof_error(ref, dem, 0.0, 2.0);
  const TwoDofError ss = two_dof_error(ref, dem, 40.0, 42.0);
  const AmplitudePhase drum = compare_harmonic(ref, dem, p.freq, 40.0, 42.0, 0);
  const AmplitudePhase force = compare_harmonic(ref, dem, p.freq, 40.0, 42.0, 2);
  INFO("drum-alone: transient drum error " << tr.drum << ", force error " << tr.force << "; steady state: drum error " << ss.drum << ", force error " << ss.force << "; drum amplitude ratio "
                                              << drum.amplitude_ratio << ", phase " << drum.phase << " rad; force amplitude ratio "
                                              << force.amplitude_ratio << ", phase " << force.phase << " rad");
  CHECK(tr.drum > 0.2);   // the frame's slow mode is missing from the transient (seed 000 Fig. 9-10)
  CHECK(tr.force > 0.2);
  CHECK(ss.force > 0.01);  // and the steady amplitude is off
  CHECK(std::fabs(force.amplitude_ratio - 1.0) > 0.02);
  CHECK(std::fabs(drum.amplitude_ratio - 1.0) > 0.02);
}

TEST_CASE("machine energy: excitation + gravity work = kinetic + elastic + dissipated", "[machine][energy]") {
  const TwoDofParams p;
  const auto r = two_dof_machine(p, 3.0, 1e-5, 1000);
  INFO("excitation " << r.excitation_work << " J, gravity " << r.gravity_work << " J, kinetic " << r.kinetic << ", elastic " << r.elastic
                     << ", dissipated " << r.dissipated);
  CHECK(r.dissipated > 0);
  CHECK(r.excitation_work + r.gravity_work == Approx(r.kinetic + r.elastic + r.dissipated).epsilon(0.01));
}
