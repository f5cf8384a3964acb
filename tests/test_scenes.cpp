// Shipped scenes: every scene in apps/scenes validates, and the CI-sized variants run and show their result.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <hdf5.h>
#include <vector>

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
  o.out_dir = (std::filesystem::temp_directory_path() / "rollerdem_test_seed001_ci").string();
  Simulation sim(s, o);
  const RunSummary sum = sim.run();
  // per-pass summary in the HDF5 file: one row per leg, positive power
  CHECK(sim.passes_done() == 2);
  {
    const hid_t f = H5Fopen(sum.h5_path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    REQUIRE(f >= 0);
    const hid_t d = H5Dopen2(f, "/series/passes/power", H5P_DEFAULT);
    REQUIRE(d >= 0);
    const hid_t sp = H5Dget_space(d);
    hsize_t n = 0;
    H5Sget_simple_extent_dims(sp, &n, nullptr);
    std::vector<double> power(n);
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, power.data());
    H5Sclose(sp);
    H5Dclose(d);
    H5Fclose(f);
    CHECK(n == 2);
    for (double p : power) CHECK(p > 0.0);
  }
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

TEST_CASE("seed 004 impact roller (CI size): the module rolls over the bed, displacement decreases with depth, energy closes",
          "[scenes][roller][body]") {
  const Scene s = load_scene(scene_path("seed004_impact_roller_ci.toml"));
  RunOptions o;
  o.quiet = true;
  o.write_output = false;
  Simulation sim(s, o);
  const RunSummary sum = sim.run();
  REQUIRE(sum.settlement.size() == 3);
  const RollerRecord& m = sim.roller()->record();
  INFO("settlement " << 1e3 * sum.settlement[0] << " / " << 1e3 * sum.settlement[1] << " / " << 1e3 * sum.settlement[2]
                     << " mm at 0 / 25 / 50 mm; module rotation " << m.angle << " rad over " << m.pass << " passes");
  CHECK(sum.passes == 2);
  // seed 004 Table 3: the surface settles most and the displacement falls with depth
  CHECK(sum.settlement[0] > 0.002);
  CHECK(sum.settlement[0] > sum.settlement[1]);
  CHECK(sum.settlement[1] > sum.settlement[2]);
  // the module turned over its corners (more than two sides per pass) rather than sliding
  CHECK(std::fabs(m.angle) > 2 * 2 * M_PI / 4);
  // energy: drive + gravity on module and bed = kinetic + elastic + supports + dissipated (bed and supports)
  EngineConfig c = s.engine;
  c.dt = sim.dt();
  auto fresh = make_engine(c, needs_of(c));
  fresh->generate();
  const EnergyReport e0 = fresh->energies(), e1 = sum.energy;
  const double input = m.work_drive + m.work_gravity + (e0.gravity_potential - e1.gravity_potential);
  const double stored = m.kinetic + m.support_energy + m.support_dissipated + e1.kinetic() + e1.elastic + e1.dissipated() - e0.kinetic();
  INFO("input " << input << " J (drive " << m.work_drive << ", module gravity " << m.work_gravity << "), stored + dissipated " << stored);
  CHECK(stored == Approx(input).epsilon(0.03));
}
