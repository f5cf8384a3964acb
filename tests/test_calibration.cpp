// Calibration tests (core/calibration.hpp) on the shipped seed scenes, reduced by scene keys to CI size: the servo
// walls hold the confining pressure (within 1 % at the end of consolidation, 2 % on average while loading), the
// walls' stress agrees with a measurement circle's on the same specimen, the peak deviator rises with confinement,
// random specimens at one pressure agree, and bad input is named before anything runs.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "core/calibration.hpp"
#include "core/scene.hpp"
#include "core/simulation.hpp"
#include "h5_read.hpp"

using namespace rd;

namespace {

std::string scene_file(const std::string& name) { return std::string(ROLLERDEM_SOURCE_DIR) + "/apps/scenes/" + name; }

// The shipped scene with some keys set (set_scene_key: TOML values).
std::string scene_text(const std::string& name, const std::vector<std::pair<std::string, std::string>>& keys) {
  std::ifstream in(scene_file(name), std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& [k, v] : keys) text = set_scene_key(text, scene_file(name), k, v);
  return text;
}
Scene scene(const std::string& name, const std::vector<std::pair<std::string, std::string>>& keys) {
  return parse_scene(scene_text(name, keys), scene_file(name));
}

std::string temp_dir(const std::string& tag) {
  const auto d = std::filesystem::temp_directory_path() / ("rd_calibration_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d.string();
}

// The mean of |a / b - 1| over the rows with axial strain >= from.
template <class A, class B> double mean_relative(const CalibrationTest& t, double from, A a, B b) {
  double s = 0;
  int n = 0;
  for (const auto& r : t.rows)
    if (r.axial_strain >= from) {
      s += std::abs(a(r) / b(r) - 1.0);
      ++n;
    }
  REQUIRE(n > 0);
  return s / n;
}

// Seed 002's biaxial test with grains of 2-5 mm only (Table 2's coarsest interval: about 350 discs).
const std::vector<std::pair<std::string, std::string>> kBiaxialCI = {
    {"particles[0].gradation.sieves", "[5.0e-3, 2.0e-3]"},
    {"particles[0].gradation.passing", "[100.0, 0.0]"},
    {"particles[0].gradation.drop_below", ""},
    {"calibration.pressures", "[0.25e6, 0.5e6, 1.0e6]"},
    {"calibration.strain_rate", "1.0"},
    {"calibration.max_axial_strain", "0.04"},
};

}  // namespace

TEST_CASE("biaxial test (seed 002 Table 3): the servo holds the pressure, the walls' stress is the circle's, the peak rises with confinement",
          "[calibration]") {
  const Scene s = scene("seed002_biaxial.toml", kBiaxialCI);
  CalibrationOptions opt;
  opt.quiet = true;
  opt.out_dir = temp_dir("biaxial");
  const CalibrationResult r = run_calibration(s, opt);
  REQUIRE(r.tests.size() == 3);
  std::size_t rows = 0;
  for (const auto& t : r.tests) {
    INFO("pressure " << t.pressure << " Pa");
    rows += t.rows.size();
    // end of consolidation: every wall within 1 %, and the first loading row (measured anew) too
    for (int w = 0; w < 4; ++w) CHECK(std::abs(t.consolidated_stress[w] / t.pressure - 1.0) <= 0.01);
    CHECK(std::abs(t.rows.front().sigma_1 / t.pressure - 1.0) <= 0.01);
    CHECK(std::abs(t.rows.front().sigma_3 / t.pressure - 1.0) <= 0.01);
    CHECK(t.lateral_error_mean <= 0.02);
    CHECK(t.rows.back().axial_strain >= 0.04);
    // the walls' stress against a measurement circle of radius 0.4 x 50 mm at the centre, once loaded
    const double ax = mean_relative(t, 0.01, [](const CalibrationRow& x) { return x.region_sigma_1; }, [](const CalibrationRow& x) { return x.sigma_1; });
    const double lat = mean_relative(t, 0.01, [](const CalibrationRow& x) { return x.region_sigma_3; }, [](const CalibrationRow& x) { return x.sigma_3; });
    INFO("circle against walls: axial " << ax << ", lateral " << lat);
    CHECK(ax <= 0.10);
    CHECK(lat <= 0.10);
    CHECK(t.phi_peak > 0.0);
  }
  CHECK(r.tests[0].peak_deviator < r.tests[1].peak_deviator);
  CHECK(r.tests[1].peak_deviator < r.tests[2].peak_deviator);
  // at 1 MPa these soft contacts (k_n = 0.5e8 N/m) only contract: the peak dilatancy and its angle are negative
  CHECK(r.tests[2].rows.back().volumetric_strain > 0.01);
  CHECK(r.tests[2].dilatancy_peak < 0.0);
  CHECK(r.tests[2].psi_peak < 0.0);
  // the files: every row in calibration.h5 and curves.csv, one test per line of tests.csv
  CHECK(test::read_series(r.h5_path, "/series/curves/deviator").size() == rows);
  const std::string backend = test::read_string_attr(r.h5_path, "/meta", "backend");  // the space the tests ran on
  const auto spaces = available_spaces();
  INFO("/meta backend: " << backend);
  CHECK(std::find(spaces.begin(), spaces.end(), backend) != spaces.end());
  std::ifstream csv(opt.out_dir + "/curves.csv");
  CHECK(static_cast<std::size_t>(std::count(std::istreambuf_iterator<char>(csv), std::istreambuf_iterator<char>(), '\n')) == rows + 1);
  std::filesystem::remove_all(opt.out_dir);
}

TEST_CASE("triaxial test (seed 004 Table 1, reduced specimen): three random specimens per pressure agree, the peak rises with confinement",
          "[calibration]") {
  // a third of the seed's specimen volume (31.4 x 31.4 x 70.7 mm, about 1,100 spheres), to 3 % axial strain at 40 mm/s
  // placed dense instead of pluviated and tamped (the next test case tamps)
  const Scene s = scene("seed004_triaxial.toml", {{"particles[0].region_hi", "[0.0314, 0.0314, 0.0707]"},
                                                  {"particles[0].fill", "0.58"},
                                                  {"tamping", ""},
                                                  {"domain.hi", "[0.06, 0.06, 0.10]"},
                                                  {"calibration.max_axial_strain", "0.03"},
                                                  {"calibration.platen_velocity", "0.04"}});
  CalibrationOptions opt;
  opt.quiet = true;
  const CalibrationResult r = run_calibration(s, opt);
  REQUIRE(r.tests.size() == 9);
  std::vector<double> mean;
  for (double p : s.calibration->pressures) {
    std::vector<double> q;
    for (const auto& t : r.tests)
      if (t.pressure == p) {
        q.push_back(t.peak_deviator);
        CHECK(t.consolidation_error <= 0.01);
        CHECK(t.lateral_error_mean <= 0.02);
        CHECK(t.max_inertial_number < 1e-3);
        CHECK(t.dilatancy_peak > 0.0);  // a dense specimen of rotation-locked spheres dilates
        CHECK(std::abs(std::sin(t.psi_peak * M_PI / 180.0) - t.dilatancy_peak / (2.0 + t.dilatancy_peak)) < 1e-12);
      }
    REQUIRE(q.size() == 3);
    double m = 0;
    for (double x : q) m += x / 3;
    for (double x : q) {
      INFO("pressure " << p << " Pa: peak deviator " << x << " Pa against the mean " << m);
      CHECK(std::abs(x / m - 1.0) <= 0.10);
    }
    mean.push_back(m);
  }
  CHECK(mean[0] < mean[1]);
  CHECK(mean[1] < mean[2]);
}

TEST_CASE("triaxial specimen pluviated and tamped by the cap (seed 004 sec. 2.2): every stroke reaches the cap pressure, the cap compacts it",
          "[calibration]") {
  // the reduced specimen above (about 1,100 spheres), pluviated from a box 117 mm tall; one cap stroke (0.2 s) instead
  // of the seed's ten (2 s), one pressure, to 1 % axial strain
  const Scene s = scene("seed004_triaxial.toml", {{"particles[0].region_hi", "[0.0314, 0.0314, 0.117]"},
                                                  {"domain.hi", "[0.06, 0.06, 0.15]"},
                                                  {"tamping.duration", "0.2"},
                                                  {"deposition.min_time", "0.15"},
                                                  {"run.dt", "2e-6"},
                                                  {"calibration.pressures", "[100e3]"},
                                                  {"calibration.specimens", "1"},
                                                  {"calibration.max_axial_strain", "0.01"},
                                                  {"calibration.platen_velocity", "0.04"}});
  CalibrationOptions opt;
  opt.quiet = true;
  const CalibrationResult r = run_calibration(s, opt);
  REQUIRE(r.tests.size() == 1);
  const CalibrationTest& t = r.tests[0];
  WARN(describe_calibration(s, r));
  REQUIRE(t.tamped);
  CHECK(t.tamping.strokes >= 1);
  CHECK(t.tamping.min_peak_pressure >= 9.02e5);         // the stroke reached the cap pressure ...
  CHECK(t.tamping.max_peak_pressure <= 1.05 * 9.02e5);  // ... and turned there
  CHECK(t.tamping.max_inertial_number < 1e-3);          // quasi-static (the seed: 3.57e-4)
  CHECK(t.tamping.porosity < t.tamping.porosity_before - 0.03);
  // the box's top wall closed on the tamped specimen: the walls start in contact, consolidation holds the pressure
  CHECK(std::abs(t.porosity_placed - t.tamping.porosity) < 0.03);
  CHECK(t.consolidation_error <= 0.01);
  CHECK(t.lateral_error_mean <= 0.02);
}

TEST_CASE("calibration: bad input is named before anything runs, a pressure the walls cannot reach in time stops with a diagnosis, the tests done kept",
          "[calibration]") {
  auto refused = [](const std::string& name, const std::vector<std::pair<std::string, std::string>>& keys, const std::string& key) {
    try {
      (void)scene(name, keys);
      FAIL("accepted: " << key);
    } catch (const SceneError& e) {
      const std::string m = e.what();
      INFO(m);
      CHECK(m.find(key) != std::string::npos);
      CHECK(m.find("seed00") != std::string::npos);  // names the file
    }
  };
  refused("seed002_biaxial.toml", {{"calibration.test", "\"triaxial\""}}, "calibration.test");
  refused("seed002_biaxial.toml", {{"calibration.platen_velocity", "0.01"}}, "calibration.platen_velocity");
  refused("seed002_biaxial.toml", {{"calibration.pressures", "[1e6, -5.0]"}}, "calibration.pressures");
  refused("seed002_biaxial.toml", {{"calibration.servo.alpha", "1.0"}}, "calibration.servo.alpha");
  refused("seed002_biaxial.toml", {{"calibration.wall_material", "\"steel\""}}, "calibration.wall_material");
  refused("seed002_biaxial.toml", {{"calibration.max_axial_strain", "0.9"}}, "calibration.max_axial_strain");
  refused("seed004_triaxial.toml", {{"calibration.specimens", "0"}}, "calibration.specimens");
  refused("seed004_triaxial.toml", {{"particles[0].region_hi", "[0.075, 0.075, 0.13]"}}, "calibration.test");  // the box reaches the domain's edge

  try {
    Simulation sim(scene("seed002_biaxial.toml", {}), RunOptions{});
    FAIL("a calibration scene was accepted by a run");
  } catch (const SceneError& e) {
    CHECK(std::string(e.what()).find("rollerdem calibrate") != std::string::npos);
  }

  // 0.25 MPa is reached; 1 GPa would need overlaps larger than the grains
  auto keys = kBiaxialCI;
  keys.push_back({"calibration.pressures", "[0.25e6, 1.0e9]"});
  keys.push_back({"calibration.max_axial_strain", "0.004"});
  keys.push_back({"calibration.max_consolidation_time", "0.05"});
  const Scene s = scene("seed002_biaxial.toml", keys);
  CalibrationOptions opt;
  opt.quiet = true;
  opt.out_dir = temp_dir("bad");
  try {
    (void)run_calibration(s, opt);
    FAIL("1 GPa was reached");
  } catch (const SimulationError& e) {
    const std::string m = e.what();
    INFO(m);
    CHECK(m.find("1e+06 kPa") != std::string::npos);
    CHECK((m.find("not at rest within calibration.max_consolidation_time") != std::string::npos ||
           m.find("became unstable while consolidating") != std::string::npos));
  }
  const auto kept = test::read_series(opt.out_dir + "/calibration.h5", "/series/tests/pressure");
  REQUIRE(kept.size() == 1);
  CHECK(kept[0] == 0.25e6);
  std::filesystem::remove_all(opt.out_dir);
}
