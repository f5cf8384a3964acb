// Small builders for tests: an EngineConfig with one material and given contact parameters, engines on
// a chosen execution space, and a small scene text to edit.
#pragma once
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "core/scene.hpp"
#include "kernels/engine.hpp"

namespace rd::test {

inline EngineConfig config(int dim, const ContactParams& p, double density = 2500.0) {
  EngineConfig c;
  c.dim = dim;
  c.thickness = 1.0;
  c.gravity = {0, 0, 0};
  c.domain_lo = {-1, -1, -1};
  c.domain_hi = {1, 1, 1};
  c.dt = 1e-6;
  c.skin = 1e-3;
  c.nmat = 1;
  c.table = {p};
  c.density = {density};
  c.track_energy = true;
  return c;
}

inline ContactParams linear(double kn, double ks, double beta = 0.0, double mu = 0.0) {
  ContactParams p;
  p.kn = kn;
  p.ks = ks;
  p.beta_n = p.beta_s = beta;
  p.mu = mu;
  return p;
}

// The execution space the physics tests run on: ROLLERDEM_TEST_SPACE (tests/CMakeLists.txt registers every
// physics test once per enabled space), else the default.
inline std::string test_space() {
  const char* s = std::getenv("ROLLERDEM_TEST_SPACE");
  return s && *s ? s : "default";
}

// The spaces of this build that can run here (a device space needs a device).
inline std::vector<std::string> spaces() {
  std::vector<std::string> out;
  for (const std::string& s : available_spaces())
    if ((s != "cuda" && s != "hip") || device_count() > 0) out.push_back(s);
  return out;
}

// An engine for c on c.space, or on test_space() when c leaves the space at "default".
inline std::unique_ptr<IEngine> engine(const EngineConfig& c, const std::string& kernel = "auto") {
  EngineConfig cc = c;
  cc.kernel = kernel;
  if (cc.space == "default") cc.space = test_space();
  return make_engine(cc, needs_of(cc));
}

inline WallSpec plane(std::array<double, 3> point, std::array<double, 3> normal, int material = 0) {
  WallSpec w;
  w.type = WallSpec::Type::plane;
  w.point = point;
  w.normal = normal;
  w.material = material;
  return w;
}

// A small valid 2D scene (100 discs of 1-2 cm over a floor in a 1 m box, one material) that tests edit with
// `replaced` to make the case they need.
inline const std::string kSmallScene = R"(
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


// kSmallScene's two side walls (x = 0 and x = 1 m), to go before its [[particles]]: discs stay in the domain
inline const std::string kSideWalls = R"([[wall]]
type = "plane"
point = [0.0, 0.0]
normal = [1.0, 0.0]
material = "sand"
[[wall]]
type = "plane"
point = [1.0, 0.0]
normal = [-1.0, 0.0]
material = "sand"
)";

// text with the first `from` replaced by `to` (the test fails if `from` is not there)
inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

// The SceneError a scene text gets (named "bad.toml"), or "" when it parses.
inline std::string error_of(const std::string& text) {
  try {
    parse_scene(text, "bad.toml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

}  // namespace rd::test
