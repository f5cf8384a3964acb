// Bad scene input is refused before the run starts, with the file, the key and the allowed range named.
#include <catch2/catch.hpp>
#include <string>

#include "core/scene.hpp"
#include "core/simulation.hpp"

using namespace rd;

namespace {

const std::string kGood = R"(
[scene]
dimension = 2
seed = 3

[domain]
lo = [0.0, 0.0]
hi = [1.0, 1.0]

[[material]]
name = "sand"
density = 2650.0

[[contact]]
pair = ["sand", "sand"]
model = "linear"
kn = 1e6
ks = 1e6
mu = 0.5
beta_n = 0.1

[[wall]]
type = "plane"
point = [0.0, 0.0]
normal = [0.0, 1.0]
material = "sand"

[[particles]]
material = "sand"
region_lo = [0.1, 0.1]
region_hi = [0.9, 0.9]
radius_min = 0.01
radius_max = 0.02
count = 100

[run]
time = 0.01
dt = "auto"
)";

std::string replace(std::string s, const std::string& a, const std::string& b) {
  const auto p = s.find(a);
  REQUIRE(p != std::string::npos);
  return s.replace(p, a.size(), b);
}

std::string error_of(const std::string& text) {
  try {
    Scene s = parse_scene(text, "bad.toml");
    RunOptions o;
    o.quiet = true;
    o.write_output = false;
    Simulation sim(s, o);  // the time-step check happens here
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("a valid scene parses with the values given", "[scene]") {
  const Scene s = parse_scene(kGood, "good.toml");
  CHECK(s.engine.dim == 2);
  CHECK(s.engine.seed == 3);
  CHECK(s.engine.table[0].kn == 1e6);
  CHECK(s.engine.table[0].mu == 0.5);
  CHECK(s.engine.blocks.at(0).count == 100);
  CHECK(s.engine.walls.size() == 1);
  CHECK(s.engine.skin == Approx(0.2 * 0.01));
  CHECK(error_of(kGood).empty());
  CHECK_FALSE(s.deposition.friction);
  const Scene d = parse_scene(replace(kGood, "[run]", "[deposition]\nfriction = 0.1\ndashpot_mode = 2\n[run]"), "good.toml");
  CHECK(d.deposition.friction.value() == 0.1);
  CHECK(d.deposition.dashpot_mode.value() == 2);
}

TEST_CASE("bad scene input names the file, the key and the allowed range", "[scene]") {
  struct Case {
    std::string from, to, key, also;
  };
  const std::vector<Case> cases = {
      {"seed = 3", "seed = 3\ncolour = \"red\"", "scene.colour", "unknown key"},                     // unknown key
      {"density = 2650.0", "density = 0.0", "material[0].density", "(0, inf) kg/m^3"},              // zero density
      {"radius_min = 0.01", "radius_min = -0.01", "particles[0].radius_min", "(0, inf) m"},          // negative radius
      {"count = 100", "count = 0", "particles[0].count", "[1, "},                                     // no particles
      {"region_hi = [0.9, 0.9]", "region_hi = [0.9, 1.5]", "particles[0].region_hi", "outside the domain"},
      {"kn = 1e6", "kn = \"stiff\"", "contact[0].kn", "must be a number"},                          // wrong type
      {"dimension = 2", "dimension = 4", "scene.dimension", "[2, 3]"},                               // out of range
      {"mu = 0.5", "mu = -0.5", "contact[0].mu", "[0, 100]"},
      {"time = 0.01", "", "run.time", "missing"},                                                   // missing key
      {"dt = \"auto\"", "dt = 1.0", "run.dt", "hard stability limit"},                              // dt too large
      {"count = 100", "count = 100000", "particles[0].count", "do not fit"},
      {"material = \"sand\"\nregion_lo", "material = \"clay\"\nregion_lo", "particles[0].material", "unknown material"},
      {"beta_n = 0.1", "beta_n = 1.5", "contact[0].beta_n", "[0, 0.999]"},
      {"dt = \"auto\"", "dt = \"auto\"\n[[measure]]\ncentre = [0.5, 0.5]\nfrom = [0.1, 0.1]\nradius = 0.1", "measure[0].centre", "give centre"},
      {"dt = \"auto\"", "dt = \"auto\"\n[[measure]]\ncentre = [0.5, 3.0]\nradius = 0.1", "measure[0].centre", "inside the domain"},
      {"dt = \"auto\"", "dt = \"auto\"\n[[measure]]\ncentre = [0.5, 0.5]\nradius = 0.0", "measure[0].radius", "(0, inf) m"},
      {"dt = \"auto\"", "dt = \"auto\"\n[[measure]]\ncentre = [0.5, 0.5]\nradius = 0.1\ne_max = 0.8", "measure[0].e_min", "give both"},
      {"dt = \"auto\"", "dt = \"auto\"\n[[measure]]\ncentre = [0.5, 0.5]\nradius = 0.1\ne_max = 0.5\ne_min = 0.6", "measure[0].e_max",
       "(0.6, inf)"},
      {"[run]", "[deposition]\nfriction = -0.1\n[run]", "deposition.friction", "[0, 100]"},
      {"[run]", "[deposition]\ndashpot_mode = 4\n[run]", "deposition.dashpot_mode", "[0, 3]"},
  };
  for (const auto& c : cases) {
    const std::string msg = error_of(replace(kGood, c.from, c.to));
    INFO("replacing '" << c.from << "' by '" << c.to << "': " << msg);
    CHECK(msg.find("bad.toml") != std::string::npos);
    CHECK(msg.find(c.key) != std::string::npos);
    CHECK(msg.find(c.also) != std::string::npos);
  }
}

TEST_CASE("a scene with no particle block or a TOML syntax error is refused", "[scene]") {
  const auto p0 = kGood.find("[[particles]]");
  const auto p1 = kGood.find("[run]");
  const std::string no_particles = kGood.substr(0, p0) + kGood.substr(p1);
  const std::string msg = error_of(no_particles);
  CHECK(msg.find("'particles' is missing") != std::string::npos);
  const std::string syntax = error_of(replace(kGood, "[domain]", "[domain"));
  CHECK(syntax.find("not valid TOML") != std::string::npos);
}
