// The roller users run on a bed (core/roller.cpp: drum + frame, stepped in lockstep with the engine) resting on a
// spring-dashpot soil (k_ds, c_ds), against the lumped Yoo-Selig 2-DOF solution (seed 000 eq. 4-6) for the
// Sakai SV510D of seed 000 Table 1, over the transient (first 2 s, Fig. 9-10) and in steady state; the
// drum-alone model of earlier studies is visibly off; the machine's energy balance closes.
#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/machine.hpp"
#include "core/scene.hpp"
#include "core/simulation.hpp"
#include "h5_read.hpp"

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


TEST_CASE("one machine model: the wall scene through the run loop and through verify two-dof, series bitwise equal", "[machine][roller]") {
  // The drum + frame of seed 000 on its soil (a [[roller.support]] with k_ds, c_ds), vibrating in place, as a
  // scene run by Simulation (one far-away particle keeps the bed non-empty; it never meets the drum), and as
  // verify two-dof's two_dof_machine: the same Roller in the same lockstep, so drum, frame and soil force agree
  // to the bit at every series row.
  const TwoDofParams p;
  const double R = 0.75, dt = 1e-5, t_end = 0.3;
  const double start = R - (p.m_d + p.m_f) * p.g / p.k_ds;
  const double zeta = p.c_ds / (2.0 * std::sqrt(p.k_ds * p.m_d));
  const std::string text = fmt::format(R"([scene]
name = "two_dof_wall"
dimension = 2
[domain]
lo = [-2.0, -2.0]
hi = [4.0, 2.0]
[[material]]
name = "soil"
density = 2000.0
[[material]]
name = "steel"
density = 7800.0
[[contact]]
pair = ["soil", "soil"]
model = "linear"
kn = 1e6
ks = 1e6
beta_n = 0.2
[[contact]]
pair = ["soil", "steel"]
model = "linear"
kn = 1e6
ks = 1e6
beta_n = 0.2
[[wall]]
type = "plane"
point = [0.0, -1.9]
normal = [0.0, 1.0]
material = "steel"
[[particles]]
material = "soil"
region_lo = [3.0, -1.9]
region_hi = [3.5, -1.5]
radius_min = 0.05
radius_max = 0.05
count = 1
[run]
time = {t_end}
dt = {dt:.17g}
[roller]
diameter = 1.5
mass = {m_d:.17g}
frame_mass = {m_f:.17g}
coupling_stiffness = {k_df:.17g}
coupling_damping = {c_df:.17g}
force_amplitude = {f:.17g}
frequency = {freq:.17g}
material = "steel"
x_start = 0.0
x_end = 0.0
velocity = 1.0
settle_time = {t_end}
vibrate_while_settling = true
start_height = {start:.17g}
[[roller.support]]
x_min = -1.0
x_max = 1.0
height = 0.0
stiffness = {k_ds:.17g}
damping_ratio = {zeta:.17g}
friction = 0.0
[output]
file = "two_dof.h5"
series_interval = 1e-3
)",
                                       fmt::arg("t_end", t_end), fmt::arg("dt", dt), fmt::arg("m_d", p.m_d), fmt::arg("m_f", p.m_f),
                                       fmt::arg("k_df", p.k_df), fmt::arg("c_df", p.c_df), fmt::arg("f", p.f_max), fmt::arg("freq", p.freq),
                                       fmt::arg("start", start), fmt::arg("k_ds", p.k_ds), fmt::arg("zeta", zeta));
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "rollerdem_test_two_dof_wall";
  std::filesystem::remove_all(dir);
  RunOptions o;
  o.out_dir = dir.string();
  o.quiet = true;
  Simulation sim(parse_scene(text, (dir / "two_dof_wall.toml").string()), o);
  const RunSummary s = sim.run();
  const auto t = test::read_series(s.h5_path, "/series/machine/time");
  const auto z = test::read_series(s.h5_path, "/series/machine/z");
  const auto zf = test::read_series(s.h5_path, "/series/machine/z_frame");
  const auto fc = test::read_series(s.h5_path, "/series/machine/support_force_z");
  const auto v = two_dof_machine(p, t_end, dt, 100).samples;  // one sample per series row (1e-3 s), and t = 0
  REQUIRE(t.size() >= 290);
  long long rows = 0, equal = 0;
  for (std::size_t k = 0; k < t.size() && k + 1 < v.size(); ++k) {
    const TwoDofSample& m = v[k + 1];
    if (t[k] != m.t) break;  // the run's last row repeats its end state
    ++rows;
    if (R - z[k] == m.x_d && 2.0 * R - zf[k] == m.x_f && fc[k] == m.f_c) ++equal;
  }
  INFO("rows compared " << rows << ", bitwise equal " << equal << "; first row t " << t[0] << " z " << z[0] << " vs " << R - v[1].x_d);
  CHECK(rows >= 290);
  CHECK(equal == rows);
  // and the motion is the vibration, not a resting drum
  double lo = 1e300, hi = -1e300;
  for (double x : z) lo = std::min(lo, x), hi = std::max(hi, x);
  CHECK(hi - lo > 1e-4);
  std::filesystem::remove_all(dir);
}
