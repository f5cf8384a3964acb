// Small builders for tests: an EngineConfig with one material and given contact parameters, and engines on
// a chosen execution space.
#pragma once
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
