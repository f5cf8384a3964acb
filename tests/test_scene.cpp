// Bad scene input is refused before the run starts, with the file, the key and the allowed range named.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/scene.hpp"
#include "tests/helpers.hpp"
#include "core/simulation.hpp"

using namespace rd;

namespace {

const std::string& kGood = test::kSmallScene;
using test::replaced;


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
  const Scene d = parse_scene(replaced(kGood, "[run]", "[deposition]\nfriction = 0.1\ndashpot_mode = 2\n[run]"), "good.toml");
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
    const std::string msg = error_of(replaced(kGood, c.from, c.to));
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
  const std::string syntax = error_of(replaced(kGood, "[domain]", "[domain"));
  CHECK(syntax.find("not valid TOML") != std::string::npos);
}

namespace {
// kGood with its generation block replaced by a packing file holding `lines`.
std::string with_packing(const std::string& lines, const std::string& name = "packing.xyr") {
  const std::string file = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(file) << lines;
  const auto p0 = kGood.find("[[particles]]"), p1 = kGood.find("[run]");
  return kGood.substr(0, p0) + "[[particles]]\nmaterial = \"sand\"\nfile = \"" + file + "\"\n\n" + kGood.substr(p1);
}
}  // namespace

TEST_CASE("a packing file gives the particles, their radius range and count, bad lines are named", "[scene]") {
  const Scene s = parse_scene(with_packing("# x y r\n0.2 0.1 0.01\n\n0.4 0.1 0.02  # big\n0.6 0.1 0.015\n"), "good.toml");
  REQUIRE(s.packing);
  CHECK(s.packing->radius == std::vector<double>{0.01, 0.02, 0.015});
  CHECK(s.packing->x == std::vector<double>{0.2, 0.1, 0.4, 0.1, 0.6, 0.1});
  CHECK(s.engine.blocks.at(0).count == 3);
  CHECK(s.engine.blocks[0].rmin() == 0.01);
  CHECK(s.engine.blocks[0].rmax() == 0.02);
  CHECK(s.engine.skin == Approx(0.2 * 0.01));  // from the file's smallest radius
  // the run starts from the file's positions
  RunOptions o;
  o.quiet = true;
  o.write_output = false;
  Simulation sim(s, o);
  sim.run();
  CHECK(sim.engine().num_particles() == 3);

  CHECK(error_of(with_packing("0.2 0.1\n")).find("packing.xyr:1: expected 3 numbers") != std::string::npos);
  CHECK(error_of(with_packing("0.2 0.1 0.01\n0.2 0.1 -0.01\n")).find("packing.xyr:2: radius") != std::string::npos);
  CHECK(error_of(with_packing("0.2 1.5 0.01\n")).find("outside the domain") != std::string::npos);
  CHECK(error_of(with_packing("0.2 0.1 0.01 7\n")).find("unknown material '7'") != std::string::npos);  // a fourth column names the material
  CHECK(error_of(with_packing("# nothing\n")).find("holds no particles") != std::string::npos);
  const std::string two = replaced(with_packing("0.2 0.1 0.01\n"), "[run]", std::string(kGood.substr(kGood.find("[[particles]]"), kGood.find("[run]") - kGood.find("[[particles]]"))) + "[run]");
  CHECK(error_of(two).find("do not mix") != std::string::npos);
}

TEST_CASE("oscillating wall keys are checked", "[scene]") {
  const std::string plate = "[[wall]]\ntype = \"plane\"\npoint = [0.0, 0.95]\nnormal = [0.0, -1.0]\nmaterial = \"sand\"\n";
  const Scene s = parse_scene(replaced(kGood, "[[particles]]", plate + "amplitude = 0.002\nfrequency = 25.0\nat_bed_top = true\n[[particles]]"), "good.toml");
  REQUIRE(s.wall_motions.size() == 1);
  CHECK(s.wall_motions[0].wall == 1);
  CHECK(s.wall_motions[0].direction[1] == -1.0);  // along the normal by default
  CHECK(s.wall_motions[0].at_bed_top);
  CHECK(error_of(replaced(kGood, "[[particles]]", plate + "amplitude = 0.002\n[[particles]]")).find("wall[1].frequency") != std::string::npos);
  CHECK(error_of(replaced(kGood, "[[particles]]", plate + "amplitude = -1\nfrequency = 25.0\n[[particles]]")).find("wall[1].amplitude") !=
        std::string::npos);
  const std::string side = "[[wall]]\ntype = \"plane\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\nmaterial = \"sand\"\n";
  CHECK(error_of(replaced(kGood, "[[particles]]", side + "amplitude = 0.002\nfrequency = 25.0\nat_bed_top = true\n[[particles]]"))
            .find("must face down") != std::string::npos);
}

TEST_CASE("set_scene_key with an empty value removes the key", "[scene]") {
  const std::string t = set_scene_key(kGood, "good.toml", "contact[0].beta_n", "");
  CHECK(parse_scene(t, "good.toml").engine.table[0].beta_n == 0.0);
  CHECK(parse_scene(kGood, "good.toml").engine.table[0].beta_n == 0.1);
}

TEST_CASE("a plate placed at the bed's top oscillates as A sin(2 pi f t), a profiled run times its phases", "[scene]") {
  const std::string plate =
      "[[wall]]\ntype = \"plane\"\npoint = [0.0, 0.95]\nnormal = [0.0, -1.0]\nmaterial = \"sand\"\namplitude = 0.002\nfrequency = 25.0\n"
      "at_bed_top = true\n";
  const std::string text = replaced(with_packing("0.2 0.1 0.01\n0.4 0.1 0.02\n0.6 0.1 0.015\n", "plate.xyr"), "[[particles]]", plate + "[[particles]]");
  RunOptions o;
  o.quiet = true;
  o.write_output = false;
  o.profile = true;
  Simulation sim(parse_scene(text, "plate.toml"), o);
  const RunSummary s = sim.run();
  const double t = sim.engine().time();
  CHECK(sim.engine().wall_position(1)[1] == Approx(0.12 - 0.002 * std::sin(2 * M_PI * 25.0 * t)).margin(1e-12));
  CHECK(s.run_steps == sim.engine().steps_done());
  const PhaseSeconds& p = s.run_phases;
  CHECK(p.pair > 0.0);
  CHECK(p.integrate > 0.0);
  CHECK(p.machine > 0.0);  // the plate is moved every step
  CHECK(p.neighbor + p.pair + p.gather + p.integrate + p.machine + p.measure + p.output <= s.run_wall_seconds);

  // LAMMPS's wiggle, lo + A (1 - cos(omega t)) downwards: phase -pi/2, starting at the top
  Simulation lmp(parse_scene(replaced(text, "frequency = 25.0", "frequency = 25.0\nphase = -1.5707963267948966"), "plate.toml"), o);
  lmp.run();
  const double t2 = lmp.engine().time();
  CHECK(lmp.engine().wall_position(1)[1] == Approx(0.12 - 0.002 * (1.0 - std::cos(2 * M_PI * 25.0 * t2))).margin(1e-12));
}
