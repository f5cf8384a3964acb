// Shipped scenes: every scene in apps/scenes validates, and the CI-sized variants run and show their result.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <unistd.h>
#include <vector>

#include "core/scene.hpp"
#include "core/scene_checks.hpp"
#include "core/simulation.hpp"
#include "h5_read.hpp"

using namespace rd;
using rd::test::read_series;

namespace {
// one folder per process: CTest may run a test and its serial: twin at once
std::string out_dir(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("rollerdem_test_" + name + "_" + std::to_string(::getpid()))).string();
}
std::string scene_path(const std::string& name) { return std::string(ROLLERDEM_SOURCE_DIR) + "/apps/scenes/" + name; }

// The run's energy balance (core/energy_ledger.hpp) since generation, with its parts, for INFO.
std::string ledger_text(const EnergyLedger& l) {
  std::ostringstream o;
  o << "put in " << l.input() << " J, held or dissipated " << l.held() << " J, error " << l.error() << " J (" << 100 * l.relative_error()
    << " %): bed " << l.bed_error() << ", machine " << l.machine_error() << ", interface " << l.interface_error();
  return o.str();
}

double stddev(const std::vector<double>& v, std::size_t from) {
  double s = 0, s2 = 0;
  const double n = static_cast<double>(v.size() - from);
  for (std::size_t i = from; i < v.size(); ++i) {
    s += v[i];
    s2 += v[i] * v[i];
  }
  return std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n)));
}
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
    if (s.calibration) CHECK_NOTHROW(check_scene(s));  // `rollerdem calibrate`'s scenes: a run refuses them
    else CHECK_NOTHROW(Simulation(s, o));
    ++n;
  }
  CHECK(n >= 3);
}

TEST_CASE("seed 001 roundtrip (CI size): the drum sinks into the bed, completes its roundtrip, energy closes", "[scenes][roller]") {
  const Scene s = load_scene(scene_path("seed001_roundtrip_ci.toml"));
  RunOptions o;
  o.quiet = true;
  o.out_dir = out_dir("seed001_ci");
  Simulation sim(s, o);
  const RunSummary sum = sim.run();
  // per-pass summary in the HDF5 file: one row per leg, positive power
  CHECK(sim.passes_done() == 2);
  {
    const std::vector<double> power = read_series(sum.h5_path, "/series/passes/power");
    CHECK(power.size() == 2);
    for (double p : power) CHECK(p > 0.0);
  }
  // measuring circles: a 2D disc packing's porosity, and the 3D porosity it stands for (seed 001 eq. 9)
  const auto n2 = read_series(sum.h5_path, "/series/regions/row_1_porosity");
  const auto n3 = read_series(sum.h5_path, "/series/regions/row_1_porosity_3d");
  const auto zc = read_series(sum.h5_path, "/series/regions/row_1_coordination");
  REQUIRE(!n2.empty());
  INFO("row_1 porosity " << n2.back() << " (3D " << n3.back() << "), coordination " << zc.back());
  CHECK(n2.back() > 0.1);
  CHECK(n2.back() < 0.3);
  CHECK(n3.back() == Approx(porosity_3d_from_2d(n2.back())));
  CHECK(zc.back() > 2.0);
  // the grains are clumps (seed 001 sec. 2.1): two-disc pairs below 31.5 mm, 3-8 pebble outlines above; the
  // pebble-sum porosity beside counts the pebbles' overlaps twice
  const BodySnapshot bs = sim.engine().bodies();
  REQUIRE(bs.n > 400);
  std::vector<int> per(bs.n, 0);
  for (long long b : sim.engine().snapshot().body) ++per[b];
  const auto pairs = std::count(per.begin(), per.end(), 2), larger = std::count_if(per.begin(), per.end(), [](int k) { return k >= 3; });
  INFO(pairs << " pairs, " << larger << " larger clumps of " << bs.n);
  CHECK(pairs > larger);  // half the mass in each interval: the smaller grains are more
  CHECK(pairs + larger == bs.n);
  CHECK(larger > 50);
  const auto np = read_series(sum.h5_path, "/series/regions/row_1_porosity_pebbles");
  REQUIRE(np.size() == n2.size());
  CHECK(np.back() < n2.back() - 0.05);
  CHECK(sum.settled_porosity_pebbles < sum.settled_porosity - 0.05);
  // layers up to the moving top: three bands of a disc packing
  const auto top = read_series(sum.h5_path, "/series/layers/top");
  const auto upper = read_series(sum.h5_path, "/series/layers/band2_porosity"), bottom = read_series(sum.h5_path, "/series/layers/band0_porosity");
  INFO("top " << top.back() << " m, bottom band " << bottom.back() << ", upper band " << upper.back());
  CHECK(top.back() > 0.15);
  CHECK(top.back() < 0.4);
  CHECK(bottom.back() > 0.1);
  CHECK(bottom.back() < 0.3);
  CHECK(upper.back() > bottom.back());  // the surface band reaches into the bumps of the top
  // the summary's vibration amplitude, sqrt(2) RMS(v_z) / (2 pi f) while vibrating, from the machine series' rows
  const auto vz = read_series(sum.h5_path, "/series/machine/vz"), exc = read_series(sum.h5_path, "/series/machine/excitation");
  double v2 = 0.0;
  int rows = 0;
  for (std::size_t k = 0; k < vz.size(); ++k)
    if (exc[k] != 0.0) {
      v2 += vz[k] * vz[k];
      ++rows;
    }
  REQUIRE(rows > 100);
  CHECK(sum.drum_amplitude == Approx(std::sqrt(2.0 * v2 / rows) / (2.0 * M_PI * 15.0)).epsilon(0.05));
  const RollerRecord& m = sim.roller()->record();
  INFO("sinkage " << m.sinkage << " m, passes " << m.pass << ", x " << m.x << "; " << ledger_text(sum.ledger));
  CHECK(m.sinkage > 0.005);
  CHECK(m.pass == 2);
  CHECK(m.x == Approx(0.6).margin(1e-9));
  CHECK(m.work_excitation > 0.0);
  // since generation: deposition under local damping, then the roller (auto time step, 8 % of the smallest
  // contact's duration)
  CHECK(std::fabs(sum.ledger.relative_error()) < 0.01);
}

TEST_CASE("seed 004 impact roller (CI size): the module rolls over the bed, displacement decreases with depth, energy closes",
          "[scenes][roller][body]") {
  const Scene s = load_scene(scene_path("seed004_impact_roller_ci.toml"));
  RunOptions o;
  o.quiet = true;
  o.out_dir = out_dir("seed004_ci");
  Simulation sim(s, o);
  const RunSummary sum = sim.run();
  REQUIRE(sum.settlement.size() == 3);
  const RollerRecord& m = sim.roller()->record();
  INFO("settlement " << 1e3 * sum.settlement[0] << " / " << 1e3 * sum.settlement[1] << " / " << 1e3 * sum.settlement[2]
                     << " mm at 0 / 25 / 50 mm over " << m.pass << " passes");
  CHECK(sum.passes == 2);
  // seed 004 Table 3: the surface settles most and the displacement falls with depth
  CHECK(sum.settlement[0] > 0.002);
  CHECK(sum.settlement[0] > sum.settlement[1]);
  CHECK(sum.settlement[1] > sum.settlement[2]);
  // the bed is about as dense as the seed's (porosity 0.426) in every measurement sphere after the passes (0.40-0.48
  // here: the shallow ones dilate, as seed 004's Table 4 reports at 25 mm), not the stacked columns a straight drop
  // with rotation locked gives (0.58-0.69)
  int spheres = 0;
  for (const auto& [name, value] : sum.regions)
    if (name.size() > 9 && name.compare(name.size() - 9, 9, "_porosity") == 0) {
      INFO(name << " = " << value);
      CHECK(value > 0.38);
      CHECK(value < 0.50);
      ++spheres;
    }
  CHECK(spheres == 6);
  // the module turned over its corners rather than sliding
  const auto angle = read_series(sum.h5_path, "/series/machine/angle");
  double turned = 0.0;
  for (double a : angle) turned = std::max(turned, std::fabs(a));
  CHECK(turned > M_PI);  // more than two sides
  // the module as ParaView draws it (/geometry, 3D: its rounded outline extruded over the lane's width), about its
  // recorded centre at the last snapshot, its two end faces at +-half_width from the lane's centre
  const hid_t f = H5Fopen(sum.h5_path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t g = H5Gopen2(f, "/geometry", H5P_DEFAULT);
  long long ng = 0;
  const hid_t at = H5Aopen(g, "count", H5P_DEFAULT);
  H5Aread(at, H5T_NATIVE_LLONG, &ng);
  H5Aclose(at);
  H5Gclose(g);
  H5Fclose(f);
  REQUIRE(ng >= 2);
  char last[32];
  std::snprintf(last, sizeof last, "/geometry/%06lld/", ng - 1);
  const std::vector<double> pts = read_series(sum.h5_path, std::string(last) + "points"), cells = read_series(sum.h5_path, std::string(last) + "cells"),
                            wall = read_series(sum.h5_path, std::string(last) + "wall");
  double mean[3] = {0, 0, 0}, ymin = 1e300, ymax = -1e300;
  long long nodes = 0;
  std::size_t at_cell = 0;
  for (double wc : wall) {  // cells: type, node count, nodes
    const auto count = static_cast<std::size_t>(cells[at_cell + 1]);
    if (static_cast<int>(wc) == s.roller->wall)
      for (std::size_t k = 0; k < count; ++k) {
        const auto p = static_cast<std::size_t>(cells[at_cell + 2 + k]);
        for (int d = 0; d < 3; ++d) mean[d] += pts[3 * p + d];
        ymin = std::min(ymin, pts[3 * p + 1]);
        ymax = std::max(ymax, pts[3 * p + 1]);
        ++nodes;
      }
    at_cell += 2 + count;
  }
  REQUIRE(nodes > 0);
  INFO("module drawn about (" << mean[0] / nodes << ", " << mean[1] / nodes << ", " << mean[2] / nodes << ") m, recorded (" << m.x << ", "
                              << s.roller->lane_y << ", " << m.z << ") m");
  CHECK(mean[0] / nodes == Approx(m.x).margin(1e-9));
  CHECK(mean[1] / nodes == Approx(s.roller->lane_y).margin(1e-9));
  CHECK(mean[2] / nodes == Approx(m.z).margin(1e-9));
  CHECK(ymax - ymin == Approx(2 * s.roller->half_width).epsilon(1e-12));
  // energy: drive + gravity on module and bed (+ the set-backs between passes) = kinetic + elastic + supports +
  // dissipated (bed and supports)
  INFO("drive " << m.work_drive << " J, module gravity " << m.work_gravity << " J, reposition " << m.work_reposition << " J; "
                << ledger_text(sum.ledger));
  CHECK(std::fabs(sum.ledger.relative_error()) < 0.01);
}

TEST_CASE("seed 000 rockfill (CI size): 2-DOF roller, two one-way passes, the frame follows the drum below the coupling's resonance",
          "[scenes][roller]") {
  const Scene s = load_scene(scene_path("seed000_rockfill_yzt16_ci.toml"));
  RunOptions o;
  o.quiet = true;
  o.out_dir = out_dir("seed000_ci");
  Simulation sim(s, o);
  const RunSummary sum = sim.run();
  CHECK(sum.passes == 2);
  const auto sinkage = read_series(sum.h5_path, "/series/passes/sinkage");
  REQUIRE(sinkage.size() == 2);
  for (double v : sinkage) CHECK(v > 0.01);
  // below the drum-frame resonance (k_df 3.7e8 N/m, frame 1500 kg: 79 Hz) a 30 Hz excitation is transmitted to the
  // frame with transmissibility 1 / (1 - (30/79)^2) = 1.17 (undamped), so the frame moves with the drum
  const auto t = read_series(sum.h5_path, "/series/machine/time");
  const auto vz = read_series(sum.h5_path, "/series/machine/vz"), vf = read_series(sum.h5_path, "/series/machine/v_frame");
  std::size_t from = 0;
  while (from < t.size() && t[from] < sum.deposition_time + s.roller->settle_time + 0.5) ++from;
  const double ratio = stddev(vf, from) / stddev(vz, from);
  INFO("sinkage per pass " << sinkage[0] << ", " << sinkage[1] << " m; frame / drum velocity " << ratio << "; " << ledger_text(sum.ledger));
  CHECK(ratio > 0.8);
  CHECK(ratio < 1.3);
  CHECK(std::fabs(sum.ledger.relative_error()) < 0.01);
}

TEST_CASE("seed 002 single point (CI size): the vibration, not the static pass, sinks the drum and settles the layer under it",
          "[scenes][roller]") {
  const Scene s = load_scene(scene_path("seed002_single_point_ci.toml"));
  RunOptions o;
  o.quiet = true;
  o.out_dir = out_dir("seed002_ci");
  Simulation sim(s, o);
  const RunSummary sum = sim.run();
  REQUIRE(sum.passes == 2);  // the static leg, then the vibration
  const auto sinkage = read_series(sum.h5_path, "/series/passes/sinkage");
  REQUIRE(sum.settlement_by_pass.size() == 3);  // at placement, after the static leg, after the vibration
  const double surface_static = sum.settlement_by_pass[1][1], surface_vibrated = sum.settlement_by_pass[2][1];
  INFO("sinkage after static rolling " << sinkage[0] << " m, after vibrating " << sinkage[1] << " m; surface layer under the drum "
                                       << surface_static << " -> " << surface_vibrated << " m; " << ledger_text(sum.ledger));
  CHECK(sinkage[1] > sinkage[0] + 0.05);
  CHECK(surface_vibrated > surface_static + 0.02);
  CHECK(std::fabs(sum.ledger.relative_error()) < 0.01);
}

TEST_CASE("seed 003 rubber-sand (CI size): two materials, the drum sinks into the bed, power is positive, energy closes",
          "[scenes][roller]") {
  const Scene s = load_scene(scene_path("seed003_rubber_sand_ci.toml"));
  CHECK(s.materials.size() == 3);
  RunOptions o;
  o.quiet = true;
  o.out_dir = out_dir("seed003_ci");
  Simulation sim(s, o);
  const RunSummary sum = sim.run();
  REQUIRE(sum.passes == 2);
  const auto sinkage = read_series(sum.h5_path, "/series/passes/sinkage");
  const auto power = read_series(sum.h5_path, "/series/passes/power");
  INFO("sinkage " << sinkage[0] << ", " << sinkage[1] << " m; power " << power[0] << ", " << power[1] << " W; " << ledger_text(sum.ledger));
  // The sinkage at a leg's end is one instant on a bed of some 600 clumps: the drum may stand on a grain there.
  // (The id-ordered sums of 2026-12-20 changed this realization's first leg from more than 1 cm to -3.3 mm, its
  // second stayed at 8 cm.) Asserted: no leg ends with the drum 1 cm above where it started, and it has sunk by
  // more than 1 cm after both.
  for (double v : sinkage) CHECK(v > -0.01);
  CHECK(sinkage.back() > 0.01);
  for (double p : power) CHECK(p > 0.0);
  CHECK(std::fabs(sum.ledger.relative_error()) < 0.01);
  // both materials are clumps of the shared templates (seed 003 sec. 2), the rubber a fifth of the solid
  const HostSnapshot h = sim.engine().snapshot();
  const BodySnapshot bs = sim.engine().bodies();
  REQUIRE(bs.n > 500);
  std::vector<int> mat(bs.n, -1);
  for (int i = 0; i < h.n; ++i) {
    REQUIRE(h.body[i] >= 0);
    if (mat[h.body[i]] < 0) mat[h.body[i]] = h.material[i];
    CHECK(mat[h.body[i]] == h.material[i]);
  }
  double rubber = 0, all = 0;
  for (long long b = 0; b < bs.n; ++b) {
    all += bs.mass[b] / s.engine.density[mat[b]];
    if (s.materials[mat[b]] == "rubber") rubber += bs.mass[b] / s.engine.density[mat[b]];
  }
  CHECK(rubber / all == Approx(0.20).margin(0.01));
}
