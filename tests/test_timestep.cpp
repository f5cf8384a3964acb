// Time step: the estimates against hand values, seed 004's coarse 6.53e-6 s runs, the hard limit is real
// (a resting particle is stable just below it and blows up just above), and the stability table holds.
#include <catch2/catch.hpp>
#include <cmath>

#include <filesystem>

#include "core/scene_checks.hpp"
#include "core/simulation.hpp"
#include "core/stability_study.hpp"
#include "core/timestep.hpp"
#include "helpers.hpp"
#include "tests/h5_read.hpp"

using namespace rd;

namespace {
GenerationSpec block(double r0, double r1) {
  GenerationSpec g;
  g.class_lo = {r0};
  g.class_hi = {r1};
  g.cum = {1.0};
  g.count = 1;
  return g;
}
}  // namespace

TEST_CASE("hard limit: tangential-rotational mode sqrt(3) faster for discs, sqrt(3.5) for spheres", "[timestep]") {
  for (int dim : {2, 3}) {
    const double k = 1e6, r = 0.01, rho = 2000;
    EngineConfig c = test::config(dim, test::linear(k, k), rho);
    c.blocks = {block(r, r)};
    const TimestepReport t = estimate_timestep(c, 1.0);
    const double m = dim == 2 ? rho * M_PI * r * r : rho * 4.0 / 3.0 * M_PI * r * r * r;
    const double omega_n = std::sqrt(k / (m / 2));
    const double factor = dim == 2 ? std::sqrt(3.0) : std::sqrt(3.5);
    CHECK(t.hard_limit == Approx(2.0 / (factor * omega_n)).epsilon(1e-9));
    CHECK(t.limiting.find("tangential-rotational") != std::string::npos);
    // damping lowers it by sqrt(1 + beta^2) - beta, with the shear dashpot (2 beta_s sqrt(k_s m_c)) acting on a
    // mode of a third (discs) or 2/7 (spheres) of m_c: beta = factor * beta_s there. Without that correction
    // seed 002's beta 0.7 bed blew up below the "limit".
    EngineConfig d = c;
    d.table[0].beta_n = d.table[0].beta_s = 0.7;
    const double b = factor * 0.7;
    CHECK(estimate_timestep(d, 1.0).hard_limit / t.hard_limit == Approx(std::sqrt(1.0 + b * b) - b).epsilon(1e-9));
    // rotation locked: the normal mode limits
    EngineConfig l = c;
    l.rotation_locked = true;
    CHECK(estimate_timestep(l, 1.0).hard_limit == Approx(2.0 / omega_n).epsilon(1e-9));
  }
}

TEST_CASE("seed 004: eq. 8 gives 6.53e-6 s, which is below the hard limit and above the recommendation", "[timestep]") {
  // Table 2: spheres 6-10 mm, 2200 kg/m^3, k_n = k_s = 1.86e6 N/m, beta 0.1, rotation locked
  ContactParams p = test::linear(1.86e6, 1.86e6, 0.1, 0.306);
  EngineConfig c = test::config(3, p, 2200);
  c.rotation_locked = true;
  c.blocks = {block(0.003, 0.005)};
  c.walls = {test::plane({0, 0, 0}, {0, 0, 1})};
  const TimestepReport t = estimate_timestep(c, 1.0);
  CHECK(t.seed004 == Approx(6.53e-6).epsilon(0.01));
  CHECK(t.hard_limit > 6.53e-6);
  CHECK(t.recommended < 6.53e-6);
}

TEST_CASE("the hard limit is real: stable just below, unstable just above", "[timestep]") {
  // One disc resting on a wall (normal mode only, undamped): central differences are stable for
  // dt < 2 / omega with omega = sqrt(k / m).
  const double k = 1e6, r = 0.01;
  EngineConfig c = test::config(2, test::linear(k, 0.0));
  c.gravity = {0, -9.81, 0};
  c.walls = {test::plane({0, 0, 0}, {0, 1, 0})};
  const double m = 2500 * M_PI * r * r;
  const double limit = 2.0 / std::sqrt(k / m);
  auto largest_speed = [&](double dt) {
    EngineConfig cc = c;
    cc.dt = dt;
    auto e = test::engine(cc);
    ParticleInput in;
    in.radius = {r};
    in.x = {0.0, r - 1.5 * m * 9.81 / k};  // 1.5x the static overlap: oscillates without leaving the wall
    e->set_particles(in);
    double vmax = 0;
    for (int s = 0; s < 40; ++s) {
      e->run(50);
      vmax = std::max(vmax, e->diagnose().max_speed);
    }
    return vmax;
  };
  const double below = largest_speed(0.97 * limit), above = largest_speed(1.03 * limit);
  INFO("limit " << limit << " s; largest speed over 2000 steps: below " << below << " m/s, above " << above << " m/s");
  CHECK(below < 0.01);
  CHECK(above > 100 * below);
}

namespace {
// Every row of the table (`rollerdem verify stability`, docs/stability.md) at the dense-bed limit (the largest step a
// scene may set: no row may be unstable there) and at the automatic step (lasting contacts within 1 %; repeated
// impacts lose more, the contact's start within a step, and the table says so). 3D: pairs and impacts only in CI
// (the 3D beds' depositions take 2.5 minutes here); the hidden test runs the rest.
void stability_rows_hold(bool beds_3d) {
  for (const StabilityRow& row : stability_rows()) {
    // seed 002's contrast row deposits its bed at the drum contact's step (a minute here): with the 3D beds
    const bool slow = (row.dim == 3 && (row.scenario == "bed" || row.scenario == "drum")) || row.note.find("contrast") != std::string::npos;
    if (slow != beds_3d) continue;
    const StabilityResult r = stability_row(row, 0);
    INFO(row.name << ": hard limit " << r.hard_limit << " s, dense-bed limit " << r.bed_limit << " s (growth " << r.at_limit.drift << " " << r.at_limit.why
                  << "), automatic step " << r.auto_dt << " s (growth " << r.at_auto.drift << " " << r.at_auto.why << ") " << r.error);
    CHECK(r.error.empty());
    CHECK(r.at_limit.stable);
    if (row.scenario != "impact") CHECK(r.at_auto.accurate);
    CHECK(r.bed_limit <= r.hard_limit);
  }
}
}  // namespace

TEST_CASE("stability table: no row unstable at the dense-bed limit (2D, 3D pairs)", "[timestep][stability]") { stability_rows_hold(false); }
TEST_CASE("stability table: the 3D beds and drum, seed 002's contrast", "[.][stability]") { stability_rows_hold(true); }

TEST_CASE("stability bisection: a grain on a plane is stable up to sqrt(2) x the limit of two free grains", "[timestep][stability]") {
  // the estimate takes the pair of two free grains (reduced mass m / 2); the grain on the plane oscillates at
  // sqrt(k / m), with its damping ratio scaled alike: the critical step is sqrt(2) x the estimate, damped or not
  int rows = 0;
  for (const StabilityRow& row : stability_rows()) {
    if (row.scenario != "pair" || row.rotation || row.law != "linear") continue;
    const StabilityResult r = stability_row(row, 8);
    const double ratio = std::sqrt(r.stable_dt * r.unstable_dt) / r.hard_limit;
    INFO(row.name << ": critical " << r.stable_dt << " .. " << r.unstable_dt << " s, " << ratio << " x the hard limit " << r.hard_limit << " s");
    CHECK(ratio == Approx(std::sqrt(2.0)).epsilon(0.03));
    ++rows;
  }
  CHECK(rows == 4);
}

TEST_CASE("a bed run above its critical step stops with a diagnosis and a readable file", "[timestep][stability]") {
  // the table's 2D rotation-locked bed blows up from 0.88 x the hard limit: at 1.3 x it the run must stop (exit 3
  // in the program) instead of finishing, and the output written so far must say why
  StabilityRow row;
  for (const StabilityRow& r : stability_rows())
    if (r.name == "bed 2D linear locked beta 0") row = r;
  REQUIRE(!row.text.empty());
  Scene s = parse_scene(row.text, "unstable.toml");
  const TimestepChoice c = check_scene(s);
  s.dt_safety = 1.3 * c.report.hard_limit / std::min(c.report.recommended, c.report.bed_limit);
  s.deposition.enabled = false;  // from the generated (loose) bed, falling: contacts form at this step from the start
  s.run_time = 0.5;
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "rollerdem_test_unstable_bed";
  std::filesystem::remove_all(dir);
  RunOptions o;
  o.quiet = true;
  o.out_dir = dir.string();
  std::string msg;
  try {
    Simulation(s, o).run();
  } catch (const SimulationError& e) {
    msg = e.what();
  }
  INFO(msg);
  REQUIRE(!msg.empty());
  CHECK(msg.find("unstable.toml: run stopped at") != std::string::npos);
  std::filesystem::path h5;
  for (const auto& f : std::filesystem::directory_iterator(dir))
    if (f.path().extension() == ".h5") h5 = f.path();
  REQUIRE(!h5.empty());
  CHECK(test::read_string_attr(h5.string(), "/", "status").find("unstable: ") == 0);
  std::filesystem::remove_all(dir);
}
