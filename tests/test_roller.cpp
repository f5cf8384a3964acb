// A vibratory drum on a particle bed: it comes to rest carrying its weight, the energy balance of machine
// and bed closes, and bad roller input is refused naming the key.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/energy_study.hpp"
#include "core/roller.hpp"
#include "core/scene.hpp"
#include "core/simulation.hpp"

using namespace rd;

namespace {

std::string scene(const std::string& roller_extra, const std::string& run_dt = "\"auto\"") {
  return R"(
[scene]
dimension = 2
seed = 11
[domain]
lo = [0.0, 0.0]
hi = [0.8, 0.8]
[[material]]
name = "sand"
density = 2650.0
[[material]]
name = "steel"
density = 7800.0
[[contact]]
pair = ["sand", "sand"]
model = "rolling"
kn = 2e6
ks = 2e6
mu = 0.5
mu_r = 0.1
beta_n = 0.3
[[contact]]
pair = ["sand", "steel"]
model = "linear"
kn = 2e6
ks = 2e6
mu = 0.5
beta_n = 0.3
[[wall]]
type = "plane"
point = [0.0, 0.0]
normal = [0.0, 1.0]
material = "steel"
[[wall]]
type = "plane"
point = [0.0, 0.0]
normal = [1.0, 0.0]
material = "steel"
[[wall]]
type = "plane"
point = [0.8, 0.0]
normal = [-1.0, 0.0]
material = "steel"
[[particles]]
material = "sand"
region_lo = [0.0, 0.0]
region_hi = [0.8, 0.4]
radius_min = 0.006
radius_max = 0.01
count = 600
[deposition]
max_time = 3.0
min_time = 0.2
ke_per_particle = 1e-7
local_damping = 0.7
[run]
time = 0.0
dt = )" + run_dt + R"(
[roller]
diameter = 0.2
mass = 40.0
material = "steel"
)" + roller_extra;
}

// Deposits the bed, then runs the roller in lockstep with the particles for `duration` seconds.
struct Run {
  std::unique_ptr<Simulation> sim;
  std::unique_ptr<Roller> roller;
  EnergyReport before, after;
};

Run roll(const std::string& text, double duration, double alpha = 0.0) {
  Run r;
  Scene s = parse_scene(text, "roller.toml");
  s.roller.reset();  // this test drives the roller itself
  RunOptions o;
  o.write_output = false;
  o.quiet = true;
  r.sim = std::make_unique<Simulation>(s, o);
  r.sim->run();  // deposition (the drum wall waits out of reach)
  IEngine& e = r.sim->engine();
  e.set_local_damping(alpha);
  e.set_record_wall_forces(true);
  const Scene full = parse_scene(text, "roller.toml");
  r.roller = std::make_unique<Roller>(*full.roller, 2, 9.81);
  r.roller->place(e, "roller.toml");  // touching the bed, no overlap: zero load
  r.before = e.energies();
  const long long n = std::llround(duration / e.config().dt);
  for (long long k = 0; k < n; ++k) {
    e.step_begin();
    r.roller->pre_force(e);
    e.step_forces();
    r.roller->post_force(e);
    e.step_end();
  }
  r.after = e.energies();
  return r;
}

// The same scene with a square module (no support, no start height) in place of the drum.
std::string polygon(const std::string& roller_extra) {
  std::string t = scene(roller_extra);
  t.replace(t.find("diameter = 0.2"), 14, "shape = \"polygon\"\nsize = 0.2");
  return t;
}

std::string error_of(const std::string& text) {
  try {
    Scene s = parse_scene(text, "roller.toml");
    RunOptions o;
    o.write_output = false;
    o.quiet = true;
    Simulation sim(s, o);
    sim.run();
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("a static drum comes to rest on the bed carrying the drum and frame weight", "[roller]") {
  // frame weight as a static load (frame_inertia = false): the contact force must carry (m_d + m_f) g
  // (local damping on the particles only: at rest it carries nothing)
  Run r = roll(scene("x_start = 0.4\nx_end = 0.4\nframe_mass = 20.0\nframe_inertia = false\nsettle_time = 1.5\n"), 1.5, 0.5);
  const RollerRecord& m = r.roller->record();
  INFO("contact force " << m.f_contact_z << " N, sinkage " << m.sinkage << " m, vz " << m.vz);
  CHECK(m.f_contact_z == Approx(60.0 * 9.81).epsilon(0.01));
  CHECK(m.sinkage > 0.0);
  CHECK(std::fabs(m.vz) < 1e-3);
}

TEST_CASE("vibrating drum + frame rolling over the bed: the energy balance closes for every member of an ensemble, error ~ dt^2",
          "[roller][energy]") {
  // the auto step (8 % of the smallest pair's contact duration) and half of it; four realizations of one bed
  const std::string extra =
      "x_start = 0.25\nx_end = 0.55\nvelocity = 1.0\npasses = 2\nframe_mass = 20.0\ncoupling_stiffness = 2e5\ncoupling_damping_ratio = 0.1\n"
      "force_amplitude = 300.0\nfrequency = 25.0\nramp_time = 0.02\nsettle_time = 0.05\n";
  const Scene s = parse_scene(scene(extra), "roller.toml");
  std::vector<EnergyStudyMember> members;
  for (int k = 0; k < 4; ++k) members.push_back({11, k});
  const std::vector<EnergyStudyRun> runs = energy_study(s, {1.0, 0.5}, members, "", true);
  std::vector<double> inputs;  // at dt: each member's energy put in
  for (const EnergyStudyRun& r : runs) {
    INFO("dt x " << r.dt_scale << ", perturbation " << r.member.perturbation << (r.failed.empty() ? "" : ": " + r.failed));
    REQUIRE(r.failed.empty());
    const EnergyLedger& l = r.run;
    INFO("put in " << l.input() << " J (excitation " << l.machine.work_excitation << ", drive " << l.machine.work_drive << ", machine gravity "
                   << l.machine.work_gravity << ", bed gravity " << l.bed_gravity << "); error " << l.error() << " J: bed " << l.bed_error() << ", machine "
                   << l.machine_error() << ", interface " << l.interface_error());
    CHECK(l.has_machine);
    CHECK(std::fabs(l.machine.work_excitation) > 0.0);
    CHECK(l.machine.work_drive != 0.0);
    // 0.034 % measured at the auto step (verify energy on this scene, 4 members); the old test's comment gave
    // 2.5 % for this bed at the auto step with the half-step bookkeeping
    CHECK(std::fabs(l.relative_error()) < 0.001);
    // each part closes on its own, so that no term can cancel another: the machine to its integrator's error, the
    // drum-bed interface (the drum's work on the bed as the engine books it, the bed's on the drum as the machine
    // does) to rounding
    CHECK(std::fabs(l.machine_error()) < 1e-5 * l.input());
    CHECK(std::fabs(l.interface_error()) < 1e-9 * l.input());
    if (r.dt_scale == 1.0) inputs.push_back(l.input());
  }
  // the perturbations are other realizations, not the same run
  REQUIRE(inputs.size() == 4);
  CHECK(inputs[0] != inputs[1]);
  // the error is the integrator's: it shrinks with the step (measured order 1.7 from dt to dt/2, with a
  // realization spread at dt/2 of a third of the mean)
  const auto levels = energy_levels(runs);
  REQUIRE(levels.size() == 2);
  INFO("mean error " << levels[0].mean_error << " J at dt, " << levels[1].mean_error << " J at dt/2; order " << levels[1].order);
  CHECK(std::fabs(levels[1].mean_error) < 0.5 * std::fabs(levels[0].mean_error));
}

TEST_CASE("bad roller input is refused naming the key", "[roller][scene]") {
  const std::string ok = "x_start = 0.3\nx_end = 0.5\n";
  struct Case {
    std::string text, key, also;
  };
  std::string neg_mass = scene(ok);
  neg_mass.replace(neg_mass.find("mass = 40.0"), 11, "mass = -40.0");
  const std::vector<Case> cases = {
      {scene(ok + "start_height = 0.05\n"), "roller.start_height", "overlap"},
      {scene("x_start = 0.3\nx_end = 0.75\n"), "roller.x_end", "inside the domain"},
      {neg_mass, "roller.mass", "(0, inf) kg"},
      {scene(ok + "frequency = -5.0\n"), "roller.frequency", "[0, 10000] Hz"},
      {scene(ok + "frame_mass = 20.0\ncoupling_stiffness = 1e13\n"), "roller.coupling_stiffness", "dt <="},
      {scene(ok + "speed = 2.0\n"), "roller.speed", "unknown key"},
      {polygon(ok), "roller.start_height", "needs roller.start_height or a [[roller.support]]"},
      {polygon(ok + "[[roller.support]]\nx_min = 0.0\nx_max = 0.8\nheight = 0.5\nstiffness = 1e13\n"), "roller.support[0].stiffness", "dt <="},
      {polygon(ok + "corner_radius = 0.1\n"), "roller.corner_radius", "out of range"},
      {polygon(ok + [] {
         std::string five;
         for (int k = 0; k < 5; ++k) five += "[[roller.support]]\nx_min = 0.0\nx_max = 0.8\nheight = 0.5\nstiffness = 1e5\n";
         return five;
       }()),
       "roller.support", "at most 4"},
      {polygon(ok + "sides = 9\n"), "roller.sides", "[3, 8]"},
  };
  for (const auto& c : cases) {
    const std::string msg = error_of(c.text);
    INFO(msg);
    CHECK(msg.find("roller.toml") != std::string::npos);
    CHECK(msg.find(c.key) != std::string::npos);
    CHECK(msg.find(c.also) != std::string::npos);
  }
}

TEST_CASE("single-point vibration schedule: static rolling, roll to the point, vibrate there", "[roller]") {
  RollerSpec r;
  r.x_start = 0.0;
  r.x_end = 1.0;
  r.velocity = 1.0;
  r.passes = 1;
  r.settle_time = 0.1;
  r.vibration_x = 0.5;
  r.vibration_time = 0.3;
  r.frequency = 29.0;
  CHECK(r.schedule_end() == Approx(0.1 + 1.0 + 0.5 + 0.3));
  Roller roller(r, 2, 9.81);
  const auto a = roller.schedule(0.05), b = roller.schedule(0.6), c = roller.schedule(1.3), d = roller.schedule(1.7),
             e = roller.schedule(1.95);
  CHECK(a.x == 0.0);
  CHECK(!a.vibrating);
  CHECK(b.x == Approx(0.5));
  CHECK(b.vx == 1.0);
  CHECK(!b.vibrating);  // static rolling
  CHECK(c.x == Approx(0.8));
  CHECK(c.vx == -1.0);
  CHECK(!c.vibrating);
  CHECK(d.x == 0.5);
  CHECK(d.vx == 0.0);
  CHECK(d.vibrating);
  CHECK(!e.vibrating);  // done
  // plain roundtrip: vibrating while moving, back at the start after two legs
  RollerSpec t = r;
  t.vibration_time = 0.0;
  t.passes = 2;
  Roller rt(t, 2, 9.81);
  CHECK(rt.schedule(0.5).vibrating);
  CHECK(rt.schedule(1.6).x == Approx(0.5));
  CHECK(rt.schedule(1.6).pass == 1);
  CHECK(rt.schedule(2.5).x == Approx(0.0));
  CHECK(rt.schedule(2.5).pass == 2);
  CHECK(!rt.schedule(2.5).vibrating);
  // one-way legs start again at x_start, and the last one ends at x_end: no jump back once the legs are done
  t.roundtrip = false;
  Roller ow(t, 2, 9.81);
  CHECK(ow.schedule(1.6).x == Approx(0.5));
  CHECK(ow.schedule(1.6).vx == 1.0);
  CHECK(ow.schedule(2.5).x == Approx(1.0));
  CHECK(ow.schedule(2.5).pass == 2);
  RollerSpec v = r;  // and the single point is reached from there
  v.roundtrip = false;
  CHECK(v.schedule_end() == Approx(0.1 + 1.0 + 0.5 + 0.3));
  CHECK(Roller(v, 2, 9.81).schedule(1.3).x == Approx(0.8));
}
