// Explicit particles in scenes (issue 17 item 1): positions, radii, velocities, angular velocities and the fixed and
// rotation-locked flags listed in the scene or read from a packing file, as LAMMPS, LIGGGHTS and YADE users write
// benchmark cases; bad input named with its key.
#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/scene.hpp"
#include "core/simulation.hpp"
#include "helpers.hpp"

using namespace rd;

namespace {

// Two discs of radius 5 mm, 2500 kg/m^3, undamped frictionless linear springs, no gravity, and `block` as the
// [[particles]] text; run.time t.
std::string two_discs(const std::string& block, double t, double mu = 0.0) {
  return fmt::format(R"([scene]
dimension = 2
[domain]
lo = [-0.1, -0.1]
hi = [0.1, 0.1]
[[material]]
name = "glass"
density = 2500.0
[[contact]]
pair = ["glass", "glass"]
model = "linear"
kn = 1e5
ks = 1e5
mu = {}
beta_n = 0.0
beta_s = 0.0
{}
[run]
time = {}
dt = 1e-6
)",
                     mu, block, t);
}

std::unique_ptr<Simulation> run(const std::string& text) {
  RunOptions opt;
  opt.quiet = true;
  opt.write_output = false;
  auto sim = std::make_unique<Simulation>(parse_scene(text, "explicit.toml"), opt);
  sim->run();
  return sim;
}

using rd::test::error_of;

}  // namespace

TEST_CASE("explicit particles: a head-on elastic collision exchanges the listed velocities, fixed and locked flags hold", "[scene][explicit]") {
  // 1 m/s against -0.5 m/s, 2 mm apart: they meet, and equal masses on an undamped spring exchange velocities
  auto sim = run(two_discs(R"([[particles]]
material = "glass"
positions = [[-0.006, 0.0], [0.006, 0.0]]
radius = 0.005
velocities = [[1.0, 0.0], [-0.5, 0.0]]
angular_velocities = [[3.0], [0.0]]
)",
                          0.01));
  HostSnapshot s = sim->engine().snapshot();
  CHECK(s.v[0] == Approx(-0.5).epsilon(1e-6));
  CHECK(s.v[2] == Approx(1.0).epsilon(1e-6));
  CHECK(s.w[0] == 3.0);  // frictionless: the spin is untouched
  // fixed: it keeps its listed velocity through the contact; rotation-locked: no spin from a rough contact
  sim = run(two_discs(R"([[particles]]
material = "glass"
positions = [[-0.006, 0.0], [0.006, 0.0]]
radii = [0.005, 0.004]
velocities = [[0.2, 0.05], [0.0, 0.0]]
fixed = [true, false]
rotation_locked = [false, true]
)",
                      0.03, 0.5));
  s = sim->engine().snapshot();
  CHECK(s.v[0] == 0.2);
  CHECK(s.v[1] == 0.05);
  CHECK(s.x[0] == Approx(-0.006 + 0.2 * 0.03).margin(1e-12));
  // the free one was struck (contact from t = 15 ms) and is moving away from the prescribed one, faster than it
  CHECK(sim->engine().count_contacts() == 0);
  CHECK((s.v[2] - s.v[0]) * (s.x[2] - s.x[0]) + (s.v[3] - s.v[1]) * (s.x[3] - s.x[1]) > 0.0);
  CHECK(s.v[2] > 0.2);
  CHECK(s.w[1] == 0.0);  // rotation locked through a sliding, rough contact
}

TEST_CASE("explicit particles from a file with velocities, spins and flags give the run of the same particles listed in the scene",
          "[scene][explicit]") {
  const auto dir = std::filesystem::temp_directory_path() / "rollerdem_test_explicit";
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "two.txt");
    f << "# x y r material vx vy w flags\n-0.006 0.0 0.005 glass 1.0 0.0 3.0 0\n0.006 0.001 0.005 glass -0.5 0.0 0.0 2\n";
  }
  const std::string listed = R"([[particles]]
material = "glass"
positions = [[-0.006, 0.0], [0.006, 0.001]]
radius = 0.005
velocities = [[1.0, 0.0], [-0.5, 0.0]]
angular_velocities = [[3.0], [0.0]]
rotation_locked = [false, true]
)";
  std::string from_file = two_discs("[[particles]]\nmaterial = \"glass\"\nfile = \"" + (dir / "two.txt").string() + "\"\n", 0.01);
  RunOptions opt;
  opt.quiet = true;
  opt.write_output = false;
  Simulation a(parse_scene(two_discs(listed, 0.01), "listed.toml"), opt), b(parse_scene(from_file, "file.toml"), opt);
  a.run();
  b.run();
  CHECK(a.engine().state_hash() == b.engine().state_hash());
  std::filesystem::remove_all(dir);
}

TEST_CASE("bad explicit particles are named with the key and what is allowed", "[scene][explicit]") {
  struct Case {
    std::string block, key, also;
  };
  const std::string head = "[[particles]]\nmaterial = \"glass\"\n";
  const std::vector<Case> cases = {
      {head + "positions = [[0.0, 0.0, 0.0]]\nradius = 0.005\n", "particles[0].positions", "rows of 2 numbers"},
      {head + "positions = [[0.0, 0.0], [0.5, 0.0]]\nradius = 0.005\n", "particles[0].positions", "particle 1"},
      {head + "positions = [[0.0, 0.0]]\n", "particles[0].radius", "radius"},
      {head + "positions = [[0.0, 0.0], [0.02, 0.0]]\nradii = [0.005]\n", "particles[0].radii", "2 to 2 numbers"},
      {head + "positions = [[0.0, 0.0]]\nradius = 0.005\nvelocities = [[1.0, 0.0], [0.0, 0.0]]\n", "particles[0].velocities", "one row per particle"},
      {head + "positions = [[0.0, 0.0]]\nradius = 0.005\nfixed = [1]\n", "particles[0].fixed", "booleans"},
      {head + "positions = [[0.0, 0.0]]\nradius = 0.005\n[[particles]]\nmaterial = \"glass\"\nregion_lo = [0.0, 0.0]\nregion_hi = [0.05, 0.05]\ncount = "
                  "3\nradius_min = 0.001\nradius_max = 0.002\n",
       "particles[0].positions", "do not mix"},
  };
  for (const auto& c : cases) {
    const std::string m = error_of(two_discs(c.block, 0.0));
    INFO(c.block << " -> " << m);
    CHECK(m.find("bad.toml") != std::string::npos);
    CHECK(m.find(c.key) != std::string::npos);
    CHECK(m.find(c.also) != std::string::npos);
  }
  // a file line with velocities but a wrong count of numbers, or flags beyond 0-3
  const auto dir = std::filesystem::temp_directory_path() / "rollerdem_test_explicit_bad";
  std::filesystem::create_directories(dir);
  for (const std::string& line : {std::string("0.0 0.0 0.005 glass 1.0 0.0\n"), std::string("0.0 0.0 0.005 glass 1.0 0.0 0.0 7\n")}) {
    std::ofstream(dir / "p.txt") << line;
    const std::string m = error_of(two_discs(head + "file = \"" + (dir / "p.txt").string() + "\"\n", 0.0));
    INFO(line << " -> " << m);
    CHECK(m.find("particles[0].file") != std::string::npos);
    CHECK((m.find("flags") != std::string::npos));
  }
  std::filesystem::remove_all(dir);
}
