// Shipped scenes: every scene in apps/scenes validates, and the CI-sized variants run and show their result.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>

#include "core/scene.hpp"
#include "core/simulation.hpp"

using namespace rd;

namespace {
std::string scene_path(const std::string& name) { return std::string(ROLLERDEM_SOURCE_DIR) + "/apps/scenes/" + name; }
}  // namespace

TEST_CASE("every shipped scene parses and passes the time-step check", "[scenes]") {
  int n = 0;
  for (const auto& f : std::filesystem::directory_iterator(std::string(ROLLERDEM_SOURCE_DIR) + "/apps/scenes")) {
    if (f.path().extension() != ".toml") continue;
    INFO(f.path());
    RunOptions o;
    o.quiet = true;
    o.write_output = false;
    const Scene s = load_scene(f.path().string());
    CHECK_NOTHROW(Simulation(s, o));
    ++n;
  }
  CHECK(n >= 3);
}

TEST_CASE("seed 001 roundtrip (CI size): the drum sinks into the bed, completes its roundtrip, energy closes", "[scenes][roller]") {
  const Scene s = load_scene(scene_path("seed001_roundtrip_ci.toml"));
  RunOptions o;
  o.quiet = true;
  o.write_output = false;
  Simulation sim(s, o);
  const RunSummary sum = sim.run();
  const RollerRecord& m = sim.roller()->record();
  // the bed's energy at t = 0: the same generation, before any step (generation is deterministic)
  EngineConfig c = s.engine;
  c.dt = sim.dt();
  auto fresh = make_engine(c, needs_of(c));
  fresh->generate();
  const EnergyReport e0 = fresh->energies();
  const EnergyReport e1 = sum.energy;
  const double input = m.work_excitation + m.work_drive + m.work_gravity + (e0.gravity_potential - e1.gravity_potential);
  const double stored = m.kinetic + e1.kinetic() + e1.elastic + e1.dissipated() - e0.kinetic();
  INFO("sinkage " << m.sinkage << " m, passes " << m.pass << ", x " << m.x << "; input " << input << " J (excitation " << m.work_excitation
                  << ", drive " << m.work_drive << ", machine gravity " << m.work_gravity << "), stored + dissipated " << stored << " J");
  CHECK(m.sinkage > 0.005);
  CHECK(m.pass == 2);
  CHECK(m.x == Approx(0.6).margin(1e-9));
  CHECK(m.work_excitation > 0.0);
  // auto time step at 8 % of the smallest contact's duration: closure to 3 % (tests/test_roller.cpp checks 1 % at a finer step)
  CHECK(stored == Approx(input).epsilon(0.03));
}
