// Specimens (core/specimen.hpp): a sieve table becomes counts by seed 002 eq. 1-4 and is generated interval by
// interval until each volume is reached; the dense placement reaches its solid fraction with overlaps below 1 %
// of the smallest radius; a later stage fills only the space the settled earlier one leaves; breakable grains
// (seed 000) deposit as bonded triangles; bad input is named.
#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>

#include "core/grain_mesh.hpp"
#include "core/scene.hpp"
#include "core/simulation.hpp"
#include "core/specimen.hpp"
#include "h5_read.hpp"
#include "helpers.hpp"

using namespace rd;

namespace {

const char* kTable2 = R"(sieves = [10e-3, 5e-3, 2e-3, 1e-3, 0.5e-3, 0.25e-3, 0.075e-3]
passing = [100, 72.5, 42.7, 36.5, 21.2, 18.4, 7.8]
)";

// A box of sand (2D: w x h at z = 0; 3D: w x w x h) with [[particles]] blocks given as text.
std::string box_scene(int dim, double w, double h, const std::string& blocks, const std::string& extra = "") {
  auto vec = [&](double x, double y, double z) {
    char b[128];
    if (dim == 2) std::snprintf(b, sizeof b, "[%.17g, %.17g]", x, y);
    else std::snprintf(b, sizeof b, "[%.17g, %.17g, %.17g]", x, y, z);
    return std::string(b);
  };
  std::string s = "[scene]\ndimension = " + std::to_string(dim) + "\nseed = 7\n";
  s += "[domain]\nlo = " + vec(0, 0, 0) + "\nhi = " + vec(w, dim == 2 ? 2 * h : w, 2 * h) + "\n";
  s += "[[material]]\nname = \"sand\"\ndensity = 2650.0\n";
  s += "[[contact]]\npair = [\"sand\", \"sand\"]\nmodel = \"linear\"\nkn = 1e5\nks = 1e5\nmu = 0.5\nbeta_n = 0.3\nbeta_s = 0.3\n";
  auto plane = [&](std::array<double, 3> p, std::array<double, 3> n) {
    return "[[wall]]\ntype = \"plane\"\npoint = " + vec(p[0], p[1], p[2]) + "\nnormal = " + vec(n[0], n[1], n[2]) + "\nmaterial = \"sand\"\n";
  };
  if (dim == 2) s += plane({0, 0, 0}, {0, 1, 0}) + plane({0, 0, 0}, {1, 0, 0}) + plane({w, 0, 0}, {-1, 0, 0});
  else
    s += plane({0, 0, 0}, {0, 0, 1}) + plane({0, 0, 0}, {1, 0, 0}) + plane({w, 0, 0}, {-1, 0, 0}) + plane({0, 0, 0}, {0, 1, 0}) +
         plane({0, w, 0}, {0, -1, 0});
  s += blocks;
  s += "[deposition]\nmax_time = 3.0\nmin_time = 0.05\nke_per_particle = 1e-8\nlocal_damping = 0.7\n";
  s += "[run]\ntime = 0.0\ndt = \"auto\"\n" + extra;
  return s;
}

std::string block(int dim, const std::string& name, double w, double h, const std::string& body) {
  const std::string hi = dim == 2 ? "[" + std::to_string(w) + ", " + std::to_string(h) + "]"
                                  : "[" + std::to_string(w) + ", " + std::to_string(w) + ", " + std::to_string(h) + "]";
  return "[[particles]]\nname = \"" + name + "\"\nmaterial = \"sand\"\nregion_lo = " + std::string(dim == 2 ? "[0.0, 0.0]" : "[0.0, 0.0, 0.0]") +
         "\nregion_hi = " + hi + "\n" + body;
}

Scene with_dt(Scene s) {
  RunOptions opt;
  opt.quiet = true;
  opt.write_output = false;
  Simulation sim(s, opt);  // chooses the step
  s.engine.dt = sim.engine().config().dt;
  return s;
}

using rd::test::error_of;

// The mass-median of size(i) over the particles of s (2D) whose centre lies below (lower) or above half of `top`.
template <class Size> double mass_median(const HostSnapshot& s, double top, bool lower, const Size& size) {
  std::vector<std::pair<double, double>> dm;
  double total = 0;
  for (int i = 0; i < s.n; ++i)
    if ((s.x[2 * i + 1] < 0.5 * top) == lower) {
      dm.push_back({size(i), s.mass[i]});
      total += s.mass[i];
    }
  std::sort(dm.begin(), dm.end());
  double cum = 0;
  for (const auto& p : dm)
    if ((cum += p.second) >= 0.5 * total) return p.first;
  return 0.0;
}

}  // namespace

TEST_CASE("seed 002 eq. 1-4: p_i, V_i, the eq. 3 mean volume and N_i of Table 2 without grains below 0.25 mm", "[specimen]") {
  Gradation g;
  g.sieves = {10e-3, 5e-3, 2e-3, 1e-3, 0.5e-3, 0.25e-3, 0.075e-3};
  g.passing = {100, 72.5, 42.7, 36.5, 21.2, 18.4, 7.8};
  g.drop_below = 0.25e-3;
  const double V = 0.4 * 1.0;  // m^3 (2D, thickness 1 m)
  const GradationPlan p = plan_gradation(g, V, 2, 1.0);
  REQUIRE(p.intervals.size() == 5);
  CHECK(p.dropped == Approx(0.184));
  // 5-10 mm: p = 27.5 / 81.6 renormalised; eq. 3 (pi 5^2 + pi 2.5^2) / 2 mm^2
  const auto& top = p.intervals.back();
  CHECK(top.d_lo == 5e-3);
  CHECK(top.p == Approx(27.5 / 81.6));
  CHECK(top.volume == Approx(V * 27.5 / 81.6));
  CHECK(top.mean_volume == Approx(0.5 * M_PI * (25e-6 + 6.25e-6)));
  CHECK(top.n_eq4 == Approx(V * 27.5 / 81.6 / (0.5 * M_PI * (25e-6 + 6.25e-6))));
  double sum = 0;
  for (const auto& iv : p.intervals) sum += iv.p;
  CHECK(sum == Approx(1.0));
  g.renormalise = false;
  const GradationPlan q = plan_gradation(g, V, 2, 1.0);
  double sq = 0;
  for (const auto& iv : q.intervals) sq += iv.volume;
  CHECK(sq == Approx(V * 0.816));
}

TEST_CASE("a gradation is generated interval by interval to its volume: every sieve within tolerance", "[specimen]") {
  // Table 2 in a 2D box, and a uniform 5-10 mm interval, where eq. 4's count is 7 % short of what fills V_i
  const std::string grad = std::string("fill = 0.8\nplacement = \"dense\"\n[particles.gradation]\n") + kTable2 + "drop_below = 0.25e-3\n";
  Scene s = with_dt(parse_scene(box_scene(2, 0.08, 0.04, block(2, "sand", 0.08, 0.04, grad)), "table2.toml"));
  const PreparedSpecimen ps = prepare_specimen(s, true);
  REQUIRE(s.prep[0].plan);
  const GradationPlan& plan = *s.prep[0].plan;
  double total = 0;
  for (const auto& iv : plan.intervals) {
    const double grain = M_PI * 0.25 * iv.d_hi * iv.d_hi;
    CHECK(std::abs(iv.generated_volume - iv.volume) <= 0.5 * grain + 1e-12);  // the closest count
    total += iv.generated_volume;
  }
  // the radii handed on are the ones counted
  double handed = 0;
  for (double r : ps.particles.radius) handed += M_PI * r * r;
  CHECK(handed == Approx(total).epsilon(1e-9));
  for (const PsdRow& r : psd_table(plan, *s.prep[0].gradation, 2, 1.0)) {
    INFO("sieve " << r.size << " m: target " << r.target << " %, generated " << r.generated << " %");
    CHECK(std::abs(r.generated - r.target) <= r.tolerance);
  }

  Scene u = with_dt(parse_scene(box_scene(2, 0.5, 0.25, block(2, "u", 0.5, 0.25, "fill = 0.35\n[particles.gradation]\nsieves = [10e-3, 5e-3]\npassing = [100, 0]\n")),
                                "uniform.toml"));
  prepare_specimen(u, true);
  const auto& iv = u.prep[0].plan->intervals[0];
  // mean of pi r^2 for r uniform on [2.5, 5] mm is 14.58 pi mm^2; eq. 3 gives 15.625 pi: 7.1 % more grains needed
  CHECK(iv.count / iv.n_eq4 == Approx(15.625 / (875.0 / 60.0)).epsilon(0.03));
}

TEST_CASE("a normal law by diameter truncated to the interval (seed 004: 6-10 mm, mean 8 mm)", "[specimen]") {
  const std::string grad = "fill = 0.18\n[particles.gradation]\nsieves = [10e-3, 6e-3]\npassing = [100, 0]\nwithin = \"normal\"\ndeviation = 0.25\n";
  Scene s = with_dt(parse_scene(box_scene(3, 0.12, 0.12, block(3, "bed", 0.12, 0.12, grad)), "normal.toml"));
  const PreparedSpecimen ps = prepare_specimen(s, true);
  const auto& r = ps.particles.radius;
  REQUIRE(r.size() > 500);
  double m = 0, m2 = 0;
  for (double x : r) {
    CHECK(2 * x >= 6e-3);
    CHECK(2 * x <= 10e-3);
    m += 2 * x;
    m2 += 4 * x * x;
  }
  m /= r.size();
  const double sd = std::sqrt(m2 / r.size() - m * m);
  CHECK(m == Approx(8e-3).epsilon(0.01));
  // a normal of sd 1 mm truncated at +-2 sd has sd 0.880 mm
  CHECK(sd == Approx(0.880e-3).epsilon(0.06));
}

TEST_CASE("dense placement: 0.80 in 2D and 0.60 in 3D with overlaps below 1 % of the smallest radius", "[specimen]") {
  for (int dim : {2, 3}) {
    // 3D: a box of 25 mean diameters (4,800 spheres); in one of 10 the walls' looser layers jam it near 0.60
    const double w = dim == 2 ? 0.2 : 0.1, h = 0.1;
    const std::string body = std::string("placement = \"dense\"\nfill = ") + (dim == 2 ? "0.80" : "0.60") +
                             "\nradius_min = 0.002\nradius_max = 0.004\n";
    Scene s = with_dt(parse_scene(box_scene(dim, w, h, block(dim, "dense", w, h, body)), "dense.toml"));
    const PreparedSpecimen ps = prepare_specimen(s, true);
    REQUIRE(ps.placements.size() == 1);
    const PlacementReport& p = ps.placements[0];
    INFO(dim << "D: solid fraction " << p.solid_fraction << ", overlap " << p.max_overlap << " of r_min after " << p.cycles << " steps");
    CHECK(p.solid_fraction == Approx(dim == 2 ? 0.80 : 0.60).epsilon(0.02));
    // brute force over the placed particles: the largest overlap, and every particle inside the region
    const auto& x = ps.particles.x;
    const auto& r = ps.particles.radius;
    const std::size_t n = r.size();
    double rmin = 1, worst = -1, solid = 0;
    for (std::size_t i = 0; i < n; ++i) {
      rmin = std::min(rmin, r[i]);
      solid += dim == 2 ? M_PI * r[i] * r[i] : 4.0 / 3.0 * M_PI * r[i] * r[i] * r[i];
      for (int d = 0; d < dim; ++d) {
        worst = std::max(worst, r[i] - x[i * dim + d]);
        worst = std::max(worst, x[i * dim + d] + r[i] - (d == dim - 1 ? h : w));
      }
      for (std::size_t j = i + 1; j < n; ++j) {
        double d2 = 0;
        for (int d = 0; d < dim; ++d) d2 += (x[i * dim + d] - x[j * dim + d]) * (x[i * dim + d] - x[j * dim + d]);
        worst = std::max(worst, r[i] + r[j] - std::sqrt(d2));
      }
    }
    CHECK(worst < 0.01 * rmin);
    CHECK(worst / 0.002 == Approx(p.max_overlap).margin(1e-9));  // the report's unit: the block's radius_min
    // the report measures the region (layer_porosity); overlaps past its planes, below 1 % of r_min, are the difference
    CHECK(solid / (dim == 2 ? w * h : w * w * h) == Approx(p.solid_fraction).margin(1e-3));
  }
}

TEST_CASE("a later stage fills only the space the settled earlier stage leaves free", "[specimen]") {
  const double w = 0.1, h = 0.08;
  const std::string coarse = "placement = \"dense\"\nfill = 0.4\n[particles.gradation]\nsieves = [16e-3, 8e-3]\npassing = [100, 0]\n";
  const std::string fine = "stage = 1\nplacement = \"dense\"\nfill = 0.3\n[particles.gradation]\nsieves = [6e-3, 3e-3]\npassing = [100, 0]\n";
  Scene s = with_dt(parse_scene(box_scene(2, w, h, block(2, "coarse", w, h, coarse) + block(2, "fine", w, h, fine)), "stages.toml"));
  const PreparedSpecimen ps = prepare_specimen(s, true);
  REQUIRE(ps.stage_settle_time.size() == 1);
  const auto& x = ps.particles.x;
  const auto& r = ps.particles.radius;
  const std::size_t nc = static_cast<std::size_t>(s.prep[0].plan->intervals[0].count);
  double rmin = 1, worst = -1, coarse_top = 0;
  for (std::size_t i = 0; i < nc; ++i) coarse_top = std::max(coarse_top, x[2 * i + 1] + r[i]);
  std::size_t between = 0;
  for (std::size_t j = nc; j < r.size(); ++j) {
    rmin = std::min(rmin, r[j]);
    if (x[2 * j + 1] < coarse_top) ++between;
    for (std::size_t i = 0; i < nc; ++i) worst = std::max(worst, r[i] + r[j] - std::hypot(x[2 * i] - x[2 * j], x[2 * i + 1] - x[2 * j + 1]));
  }
  CHECK(worst < 0.01 * rmin);  // no fine grain inside a settled coarse one
  CHECK(between > 10);          // fine grains between the coarse ones, not only above them
  CHECK(coarse_top < 0.75 * h);  // the coarse stage settled before the fine one was placed
}

TEST_CASE("bad specimen input is named with the key and the allowed range", "[specimen][scene]") {
  const std::string ok = std::string("fill = 0.5\n[particles.gradation]\n") + kTable2;
  struct Case {
    std::string body, key, also;
  };
  const std::vector<Case> cases = {
      {"fill = 0.5\n[particles.gradation]\nsieves = [1e-3, 2e-3]\npassing = [100, 0]\n", "particles[0].gradation.sieves", "decrease"},
      {"fill = 0.5\n[particles.gradation]\nsieves = [2e-3, 1e-3]\npassing = [100, 110]\n", "particles[0].gradation.passing", "[0, 100]"},
      {"fill = 0.5\n[particles.gradation]\nsieves = [4e-3, 2e-3, 1e-3]\npassing = [100, 20, 40]\n", "particles[0].gradation.passing",
       "must not increase"},
      {"fill = 0.5\n[particles.gradation]\nsieves = [2e-3, 1e-3]\npassing = [100]\n", "particles[0].gradation.passing", "2 to 17 numbers"},
      {ok + "drop_below = 0.3e-3\n", "particles[0].gradation.drop_below", "one of the sieves"},
      {"[particles.gradation]\nsieves = [2e-3, 1e-3]\npassing = [100, 0]\n", "particles[0].fill", "needs fill"},
      {"fill = 0.97\nplacement = \"dense\"\nradius_min = 0.002\nradius_max = 0.003\n", "particles[0].fill", "(0, 0.95]"},
      {"fill = 0.5\nstage = 1\nradius_min = 0.002\nradius_max = 0.003\n", "particles[0].stage", "placement = \"dense\""},
      {"fill = 0.5\nplacement = \"tight\"\nradius_min = 0.002\nradius_max = 0.003\n", "particles[0].placement", "lattice, dense"},
      {"fill = 0.1\n[particles.gradation]\nsieves = [4e-3, 2e-3]\npassing = [100, 0]\n[particles.mixture]\nmaterial = \"sand\"\nvolume_fraction = 0.2\n",
       "particles[0].mixture", "placement = \"dense\""},
      {"placement = \"dense\"\n" + ok + "[particles.mixture]\nmaterial = \"sand\"\nvolume_fraction = 1.5\n", "particles[0].mixture.material",
       "must differ"},
  };
  for (const auto& c : cases) {
    const std::string msg = error_of(box_scene(2, 0.1, 0.05, block(2, "b", 0.1, 0.05, c.body)));
    INFO(c.body << " -> " << msg);
    CHECK(msg.find("bad.toml") != std::string::npos);
    CHECK(msg.find(c.key) != std::string::npos);
    CHECK(msg.find(c.also) != std::string::npos);
  }
  {  // a mixture fraction outside 0-1
    std::string t = box_scene(2, 0.1, 0.05, block(2, "b", 0.1, 0.05, "placement = \"dense\"\n" + ok + "[particles.mixture]\nmaterial = \"rubber\"\nvolume_fraction = 1.5\n"));
    t.replace(t.find("[[contact]]"), 0, "[[material]]\nname = \"rubber\"\ndensity = 1680.0\n");
    const std::string m = error_of(t);
    INFO(m);
    CHECK(m.find("particles[0].mixture.volume_fraction") != std::string::npos);
    CHECK(m.find("[0, 1]") != std::string::npos);
  }
  // [tamping]: a speed out of range, an unknown plate material, no deposition to end its stages
  {
    const std::string bed = block(2, "b", 0.1, 0.05, "fill = 0.3\nradius_min = 0.002\nradius_max = 0.003\n");
    const std::vector<Case> tamping = {{"[tamping]\nspeed = 0.0\n", "tamping.speed", "(0, 100]"},
                                       {"[tamping]\nmaterial = \"steel\"\n", "tamping.material", "unknown material"},
                                       {"[tamping]\nmax_pressure = -1.0\n", "tamping.max_pressure", "[0, 1e+12]"}};
    for (const auto& c : tamping) {
      const std::string m = error_of(box_scene(2, 0.1, 0.05, bed, c.body));
      INFO(c.body << " -> " << m);
      CHECK(m.find(c.key) != std::string::npos);
      CHECK(m.find(c.also) != std::string::npos);
    }
    std::string t = box_scene(2, 0.1, 0.05, bed, "[tamping]\nstroke = 0.01\n");
    t.replace(t.find("[deposition]\n"), 13, "[deposition]\nenabled = false\n");
    const std::string m = error_of(t);
    INFO(m);
    CHECK(m.find("tamping.stroke") != std::string::npos);
    CHECK(m.find("needs [deposition]") != std::string::npos);
  }
  // two blocks of one stage with overlapping regions: both names
  const std::string b = "fill = 0.3\nradius_min = 0.002\nradius_max = 0.003\n";
  const std::string msg = error_of(box_scene(2, 0.1, 0.05, block(2, "left", 0.1, 0.05, b) + block(2, "right", 0.06, 0.05, b)));
  CHECK(msg.find("'left'") != std::string::npos);
  CHECK(msg.find("'right'") != std::string::npos);
  CHECK(msg.find("overlap") != std::string::npos);
  // a placement that cannot relax: a diagnosis naming the overlap reached
  Scene jam = with_dt(parse_scene(box_scene(2, 0.05, 0.05, block(2, "jam", 0.05, 0.05, "placement = \"dense\"\nfill = 0.93\nradius_min = 0.002\nradius_max = 0.0021\n"),
                                            "[placement]\nmax_cycles = 2000\n"),
                                  "jam.toml"));
  try {
    prepare_specimen(jam, true);
    FAIL("a jammed placement was accepted");
  } catch (const SimulationError& e) {
    const std::string m = e.what();
    CHECK(m.find("jam.toml") != std::string::npos);
    CHECK(m.find("largest overlap") != std::string::npos);
    CHECK(m.find("placement.max_cycles") != std::string::npos);
    CHECK(m.find("lowest porosity reached") != std::string::npos);
  }
}

TEST_CASE("a packing written and read back gives the same doubles and a bitwise identical run", "[specimen]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("rollerdem_packing_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const double w = 0.1, h = 0.05;
  const std::string p1 = (dir / "p1.txt").string(), p2 = (dir / "p2.txt").string();
  RunOptions opt;
  opt.quiet = true;
  opt.write_output = false;
  opt.prepare_only = true;
  opt.save_packing = p1;
  Simulation prep(parse_scene(box_scene(2, w, h, block(2, "bed", w, h, "placement = \"dense\"\nfill = 0.75\nradius_min = 0.002\nradius_max = 0.004\n")),
                              "prep.toml"),
                  opt);
  prep.run();
  const HostSnapshot bed = prep.engine().snapshot();

  // the packing as the only block, run for a while from rest
  auto from = [&](const std::string& file) {
    std::string t = box_scene(2, w, h, "[[particles]]\nfile = \"" + file + "\"\nmaterial = \"sand\"\n");
    t.replace(t.find("[deposition]"), t.find("[run]") - t.find("[deposition]"), "");
    t.replace(t.find("time = 0.0"), 10, "time = 0.02");
    return parse_scene(t, (dir / "from.toml").string());
  };
  const Scene t1 = from(p1);
  REQUIRE(t1.packing);
  CHECK(t1.packing->x == bed.x);  // bitwise: 17 significant digits
  CHECK(t1.packing->radius == bed.radius);
  RunOptions o1;
  o1.quiet = true;
  o1.write_output = false;
  o1.save_packing = p2;
  Simulation s1(t1, o1);
  const RunSummary r1 = s1.run();
  auto bytes = [](const std::string& f) {
    std::ifstream in(f);
    std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return all.substr(all.find('\n', all.find('\n') + 1));  // past the two comment lines (they name the origin)
  };
  CHECK(bytes(p1) == bytes(p2));
  RunOptions o2;
  o2.quiet = true;
  o2.write_output = false;
  Simulation s2(from(p2), o2);
  const RunSummary r2 = s2.run();
  CHECK(r1.steps > 100);
  CHECK(r1.state_hash == r2.state_hash);
  fs::remove_all(dir);
}

TEST_CASE("the shipped seed gradations give the seeds' stated grain counts and their tables within tolerance", "[specimen][scenes]") {
  auto load = [](const std::string& name) { return load_scene(std::string(ROLLERDEM_SOURCE_DIR) + "/apps/scenes/" + name); };
  auto grains = [](Scene& s) {
    count_gradations(s);
    long long n = 0;
    for (const auto& bp : s.prep) {
      if (!bp.plan) continue;
      for (const auto& iv : bp.plan->intervals) n += iv.count;
      for (const PsdRow& r : psd_table(*bp.plan, *bp.gradation, s.engine.dim, s.engine.thickness)) {
        INFO(s.path << " " << bp.name << ": sieve " << r.size << " m, target " << r.target << " %, generated " << r.generated << " %");
        CHECK(std::abs(r.generated - r.target) <= r.tolerance);
      }
    }
    return n;
  };
  Scene s000 = load("seed000_rockfill_yzt16.toml");  // seed 000: 537 grains in the 6.0 x 0.8 m pavement
  CHECK(grains(s000) == Approx(537).epsilon(0.05));
  Scene s001 = load("seed001_roundtrip.toml");  // seed 001: about 20,000 grains in 7.0 x 1.0 m
  CHECK(grains(s001) == Approx(20000).epsilon(0.10));
  Scene s002 = load("seed002_single_point_table2.toml");  // seed 002 Table 2 above 0.25 mm: about a million
  const long long n002 = grains(s002);
  CHECK(n002 > 500000);
  CHECK(n002 < 2000000);
  Scene s004 = load("seed004_impact_roller.toml");  // seed 004: about 42,000 spheres of 6-10 mm
  CHECK(grains(s004) == Approx(42000).epsilon(0.03));
}

TEST_CASE("segregated class-by-class deposition (seed 000 sec. 2.2): the lower half is coarser than the upper", "[specimen]") {
  const double w = 0.3, h = 0.15;
  auto cls = [&](const std::string& name, int stage, const std::string& sieves) {
    return block(2, name, w, h,
                 "stage = " + std::to_string(stage) + "\nplacement = \"dense\"\nfill = 0.2\n[particles.gradation]\nsieves = " + sieves +
                     "\npassing = [100.0, 0.0]\n");
  };
  const std::string blocks = cls("coarse", 0, "[0.032, 0.016]") + cls("medium", 1, "[0.016, 0.008]") + cls("fine", 2, "[0.008, 0.004]");
  RunOptions opt;
  opt.quiet = true;
  opt.write_output = false;
  opt.prepare_only = true;
  Simulation sim(parse_scene(box_scene(2, w, h, blocks), "segregated.toml"), opt);
  sim.run();
  const HostSnapshot b = sim.engine().snapshot();
  double top = 0;
  for (int i = 0; i < b.n; ++i) top = std::max(top, b.x[2 * i + 1] + b.radius[i]);
  // mass-median diameter of the particles whose centre lies in each half
  auto diameter = [&](int i) { return 2 * b.radius[i]; };
  const double lo = mass_median(b, top, true, diameter), up = mass_median(b, top, false, diameter);
  INFO("mass-median diameter: lower half " << lo << " m, upper half " << up << " m");
  CHECK(lo >= 2.0 * up);
}

// Seed 002's CI bed of six-pebble clumps, placed with its scene.seed 1 or 3, went non-finite at the run's step (growth
// packs several partners onto each pebble); the placement is started again at half the step.
TEST_CASE("a dense placement unstable at the scene's step is placed again at half the step", "[specimen]") {
  const std::string path = std::string(ROLLERDEM_SOURCE_DIR) + "/apps/scenes/seed002_single_point_ci.toml";
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto placed = [&](const std::string& seed) {
    Scene s = with_dt(parse_scene(set_scene_key(text, path, "scene.seed", seed), path));  // the run's "auto" step
    const double dt = s.engine.dt;
    const PreparedSpecimen ps = prepare_specimen(s, true);
    REQUIRE(ps.placements.size() == 1);
    for (double v : ps.particles.x) REQUIRE(std::isfinite(v));
    return std::make_pair(ps.placements[0], dt);
  };
  const auto [shipped, dt2] = placed("2");
  CHECK(shipped.dt == dt2);  // stable at the scene's step: not retried
  const auto [retried, dt1] = placed("1");
  INFO("placement at " << retried.dt << " s against the scene's " << dt1 << " s; overlap " << retried.max_overlap << ", solid fraction "
                       << retried.solid_fraction);
  CHECK(retried.dt < dt1);
  CHECK(retried.dt >= dt1 / 8.0);
  CHECK(retried.max_overlap < 0.01);
  CHECK(retried.solid_fraction == Approx(shipped.solid_fraction).margin(0.05));
}

TEST_CASE("seed 003's mixture: Table 1's counts, and the rubber fraction even over depth", "[specimen]") {
  const std::string path = std::string(ROLLERDEM_SOURCE_DIR) + "/apps/scenes/seed003_rubber_sand_vf20.toml";
  auto counts = [&](const std::string& vf) {
    std::ifstream in(path);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    Scene s = parse_scene(set_scene_key(text, path, "particles[0].mixture.volume_fraction", vf), path);
    count_gradations(s);
    std::vector<long long> n;
    for (const auto& bp : s.prep) {
      long long c = 0;
      for (const auto& iv : bp.plan->intervals) c += iv.count;
      n.push_back(c);
    }
    return n;
  };
  const auto vf20 = counts("0.2");
  REQUIRE(vf20.size() == 2);
  CHECK(vf20[0] == Approx(48204).epsilon(0.02));  // Table 1, VF 20 %
  CHECK(vf20[1] == Approx(10446).epsilon(0.02));
  const auto vf0 = counts("0.0");
  REQUIRE(vf0.size() == 1);
  CHECK(vf0[0] == Approx(60356).epsilon(0.02));  // Table 1, VF 0

  // a small bed of the mixture: placed, deposited; rubber's share of the solid in five depth bands
  const double w = 0.9, h = 0.12;  // about 3,700 grains: 150 rubber grains per band
  std::string blocks = block(2, "mix", w, h,
                             "placement = \"dense\"\nfill = 0.8\n[particles.gradation]\nsieves = [0.008, 0.004]\npassing = [100.0, 0.0]\n"
                             "[particles.mixture]\nmaterial = \"rubber\"\nvolume_fraction = 0.2\nsize_ratio = 1.074\n");
  std::string text = box_scene(2, w, h, blocks);
  text.replace(text.find("[[contact]]"), 0,
               "[[material]]\nname = \"rubber\"\ndensity = 1680.0\n[[contact]]\npair = [\"rubber\", \"rubber\"]\nmodel = \"linear\"\nkn = 2e4\nks = 2e4\n"
               "mu = 0.5\nbeta_n = 0.3\n[[contact]]\npair = [\"sand\", \"rubber\"]\nmodel = \"linear\"\nkn = 2e4\nks = 2e4\nmu = 0.5\nbeta_n = 0.3\n");
  RunOptions opt;
  opt.quiet = true;
  opt.write_output = false;
  opt.prepare_only = true;
  Simulation sim(parse_scene(text, "mixture.toml"), opt);
  sim.run();
  const HostSnapshot b = sim.engine().snapshot();
  double top = 0;
  for (int i = 0; i < b.n; ++i) top = std::max(top, b.x[2 * i + 1]);
  double rub[5] = {0, 0, 0, 0, 0}, all[5] = {0, 0, 0, 0, 0};
  for (int i = 0; i < b.n; ++i) {
    const int k = std::min(4, static_cast<int>(5 * b.x[2 * i + 1] / top));
    const double a = M_PI * b.radius[i] * b.radius[i];
    all[k] += a;
    if (b.material[i] == 1) rub[k] += a;
  }
  for (int k = 0; k < 5; ++k) {
    INFO("band " << k << ": rubber " << rub[k] / all[k] << " of the solid");
    CHECK(std::abs(rub[k] / all[k] - 0.2) < 0.03);
  }
}

TEST_CASE("preparation to a target porosity: the friction servo reaches it within 0.005, or names the porosity the range reaches", "[specimen]") {
  const std::string base =
      box_scene(2, 0.2, 0.2, block(2, "bed", 0.2, 0.2, "count = 300\nradius_min = 0.003\nradius_max = 0.005\nrandom_velocity = 0.2\n"));
  auto run_with = [&](double target) {
    RunOptions opt;
    opt.quiet = true;
    opt.write_output = false;
    opt.prepare_only = true;
    Simulation sim(parse_scene(set_scene_key(base, "servo.toml", "deposition.target_porosity", fmt::format("{:.17g}", target)), "servo.toml"), opt);
    return sim.run();
  };
  auto reached = [&](double target, const std::string& what) {
    try {
      (void)run_with(target);
    } catch (const SimulationError& e) {
      const std::string m = e.what();
      INFO(m);
      const auto at = m.find(what);
      REQUIRE(at != std::string::npos);
      return std::stod(m.substr(at + what.size()));
    }
    FAIL("target " << target << " was reached");
    return 0.0;
  };
  // the ends of the default range, friction 0 and 1: a target beyond either is refused with the porosity it gives
  const double densest = reached(0.02, "is below the lowest porosity reached, ");
  const double loosest = reached(0.95, "is above the highest porosity reached, ");
  INFO("porosity at friction 0: " << densest << ", at friction 1: " << loosest);
  REQUIRE(loosest > densest + 0.02);
  const double target = 0.5 * (densest + loosest);
  const RunSummary s = run_with(target);
  CHECK(std::abs(s.settled_porosity - target) <= 0.005);  // the run's own deposition, at the friction found
  CHECK(s.porosity_trials >= 3);
  CHECK(s.deposition_friction > 0.0);
  CHECK(s.deposition_friction < 1.0);
}

// Seed 004 sec. 3.1 on a 100 x 100 mm box instead of its 300 x 280 mm chamber: two layers of the shipped scene's
// recipe (apps/scenes/seed004_impact_roller.toml: Table 2's spheres, each layer placed at a solid fraction of
// 0.3476 in a box 280-360 mm above the floor, dropped, settled, tamped). Without [tamping] the same scene is the
// seed's e_max recipe (pluviation under gravity).
TEST_CASE("layered pluviation with plate tamping (seed 004 sec. 3.1): porosity below 50 mm depth, plate pressure, inertial number", "[specimen]") {
  const double w = 0.1;
  std::string t = R"([scene]
dimension = 3
seed = 4
gravity = [0.0, 0.0, -9.81]
rotation = false
[domain]
lo = [-0.01, -0.01, -0.01]
hi = [0.11, 0.11, 0.40]
[[material]]
name = "quartz"
density = 2200.0
[[material]]
name = "steel"
density = 7850.0
[[contact]]
pair = ["quartz", "quartz"]
model = "linear"
kn = 1.86e6
ks = 1.86e6
mu = 0.306
beta_n = 0.1
beta_s = 0.1
[[contact]]
pair = ["quartz", "steel"]
model = "linear"
kn = 1.86e6
ks = 1.86e6
mu = 0.306
beta_n = 0.1
beta_s = 0.1
)";
  auto plane = [&](const char* p, const char* n) { return fmt::format("[[wall]]\ntype = \"plane\"\npoint = {}\nnormal = {}\nmaterial = \"steel\"\n", p, n); };
  t += plane("[0.0, 0.0, 0.0]", "[0.0, 0.0, 1.0]") + plane("[0.0, 0.0, 0.0]", "[1.0, 0.0, 0.0]") + plane("[0.1, 0.0, 0.0]", "[-1.0, 0.0, 0.0]") +
       plane("[0.0, 0.0, 0.0]", "[0.0, 1.0, 0.0]") + plane("[0.0, 0.1, 0.0]", "[0.0, -1.0, 0.0]");
  for (int k = 0; k < 2; ++k)
    t += fmt::format(R"([[particles]]
name = "layer{}"
material = "quartz"
stage = {}
placement = "dense"
region_lo = [0.0, 0.0, 0.28]
region_hi = [0.1, 0.1, 0.36]
fill = 0.3476
gap = 0.0
random_velocity = 0.5
[particles.gradation]
sieves = [0.010, 0.006]
passing = [100.0, 0.0]
within = "normal"
deviation = 0.25
)",
                     k, k);
  t += R"([layers]
x = [0.0, 0.1]
y = [0.0, 0.1]
bottom = 0.0
bands = 2
[deposition]
max_time = 4.0
min_time = 0.4
ke_per_particle = 2e-7
local_damping = 0.7
dashpot_mode = 2
[run]
time = 0.0
dt = 6.53e-6
)";
  const std::string tamped = t + "[tamping]\nstroke = 0.015\nspeed = 0.15\nduration = 1.0\nmax_pressure = 1.109e6\nmaterial = \"steel\"\n";
  RunOptions opt;
  opt.quiet = true;
  opt.write_output = false;
  opt.prepare_only = true;
  // porosity below 50 mm under the surface (the mean over 10 mm columns of their highest particle top): over the
  // whole box, and over its interior one largest grain (10 mm) away from the side walls
  struct Below50 {
    double full = 0, interior = 0, chamber = 0;
  };
  auto below50 = [&](Simulation& sim) {
    IEngine& e = sim.engine();
    const HostSnapshot b = e.snapshot();
    std::vector<double> col(100, 0.0);
    for (int i = 0; i < b.n; ++i) {
      const int cx = std::clamp(static_cast<int>(b.x[3 * i] / 0.01), 0, 9), cy = std::clamp(static_cast<int>(b.x[3 * i + 1] / 0.01), 0, 9);
      col[cx * 10 + cy] = std::max(col[cx * 10 + cy], b.x[3 * i + 2] + b.radius[i]);
    }
    double top = 0;
    for (double c : col) top += c / col.size();
    const double m = 0.01;
    Box full, in;
    full.hi = {w, w, top - 0.05};
    in.lo = {m, m, 0.0};
    in.hi = {w - m, w - m, top - 0.05};
    const auto n = e.layer_porosity({full, in});
    Below50 r{n[0], n[1], 0.0};
    // the seed's 300 x 280 mm chamber has the same wall zone (its side walls' first 10 mm) and interior: weighted by
    // its areas instead of this box's
    const double a_in = (w - 2 * m) * (w - 2 * m), a_wall = w * w - a_in;
    const double n_wall = (r.full * w * w - r.interior * a_in) / a_wall;
    const double c_in = (0.3 - 2 * m) * (0.28 - 2 * m), c_all = 0.3 * 0.28;
    r.chamber = (r.interior * c_in + n_wall * (c_all - c_in)) / c_all;
    return r;
  };
  Simulation loose(parse_scene(t, "pluviated.toml"), opt);
  const RunSummary ls = loose.run();
  const Below50 nl = below50(loose);
  Simulation sim(parse_scene(tamped, "tamped.toml"), opt);
  const RunSummary s = sim.run();
  const Below50 nt = below50(sim);
  auto e_of = [](double n) { return n / (1 - n); };
  WARN(fmt::format("seed 004 e_max recipe (pluviation under gravity): porosity below 50 mm {:.4f} (interior {:.4f}, whole box {:.4f}), e = {:.3f}; "
                   "seed 0.853 (porosity 0.460)",
                   nl.chamber, nl.interior, nl.full, e_of(nl.chamber)));
  WARN(fmt::format("seed 004 sec. 3.1 (pluviation, plate tamping): porosity below 50 mm {:.4f} (interior {:.4f}, whole box {:.4f}); seed 0.426 "
                   "(experiment 0.421)",
                   nt.chamber, nt.interior, nt.full));
  REQUIRE(s.tampings.size() == 2);
  for (const TampingReport& r : s.tampings) {
    WARN(fmt::format("layer {}: {} strokes, plate pressure at the turn {:.1f}-{:.1f} kPa (seed: minimum about 1,109 kPa), inertial number {:.3g} "
                     "(seed: at most 9.67e-4), bed {:.1f} -> {:.1f} mm",
                     r.stage, r.strokes, 1e-3 * r.min_peak_pressure, 1e-3 * r.max_peak_pressure, r.max_inertial_number, 1e3 * r.top_before,
                     1e3 * r.top_after));
    CHECK(r.strokes >= 4);                                     // 1 s at 150 mm/s with 15 mm rises
    CHECK(r.min_peak_pressure >= 1.109e6);                     // every stroke reached the plate's pressure ...
    CHECK(r.max_peak_pressure <= 1.05 * 1.109e6);              // ... and turned there (not at the floor)
    CHECK(r.max_inertial_number < 9.67e-4);                    // quasi-static as the seed's eq. 3
    CHECK(r.top_after < r.top_before - 0.005);                 // the plate compacted the layer
  }
  CHECK(std::abs(nt.chamber - 0.426) <= 0.01);                 // the issue's test: 0.426 +- 0.01 below 50 mm
  CHECK(nl.chamber > nt.chamber + 0.05);                       // the e_max recipe is far looser
  CHECK(std::abs(ls.settled_porosity - s.settled_porosity) > 0.03);
}

TEST_CASE("tamping in 2D by displacement alone: the plate's strokes between the bed's top and a stroke below it", "[specimen]") {
  const std::string bed = block(2, "bed", 0.1, 0.05, "fill = 0.4\nradius_min = 0.002\nradius_max = 0.003\nrandom_velocity = 0.1\n");
  RunOptions opt;
  opt.quiet = true;
  opt.write_output = false;
  opt.prepare_only = true;
  Simulation sim(parse_scene(box_scene(2, 0.1, 0.05, bed, "[tamping]\nstroke = 0.004\nspeed = 0.04\nduration = 0.4\n"), "tamp2d.toml"), opt);
  const RunSummary s = sim.run();
  REQUIRE(s.tampings.size() == 1);
  const TampingReport& r = s.tampings[0];
  INFO("strokes " << r.strokes << ", peak pressure " << r.min_peak_pressure << "-" << r.max_peak_pressure << " Pa, top " << r.top_before << " -> "
                  << r.top_after << " m, porosity " << r.porosity_before << " -> " << r.porosity);
  CHECK(r.strokes == 2);  // 0.4 s of 0.2 s cycles: 4 mm down and up at 40 mm/s
  CHECK(r.max_peak_pressure > 0.0);
  CHECK(r.top_after < r.top_before);
  CHECK(r.porosity < r.porosity_before);
  CHECK(r.time > 0.4);
  CHECK(std::abs(r.bed_height - r.top_before) < 1e-12);  // the floor of box_scene is at 0
}

TEST_CASE("breakable grains (seed 000): bonded triangles of random outlines, deposited, weak bonds break on landing", "[specimen][grain]") {
  const double w = 0.3, h = 0.2;
  const std::string grains = "count = 8\nradius_min = 0.02\nradius_max = 0.03\n[particles.breakable]\ncorners = [4, 6]\nirregularity = 0.5\n"
                             "bond_kn = 1e5\nbond_ks = 1e5\ncohesion = 2e6\n";
  {  // bad input: the key and the allowed range
    struct Case {
      std::string from, to, key, also;
    };
    const std::vector<Case> cases = {
        {"corners = [4, 6]", "corners = 3", "particles[0].breakable.corners", "4-6"},
        {"corners = [4, 6]", "corners = [5, 8]", "particles[0].breakable.corners", "12-20"},
        {"irregularity = 0.5", "irregularity = 1.0", "particles[0].breakable.irregularity", "(-1, 1)"},
        {"cohesion = 2e6", "cohesion = 0.0", "particles[0].breakable.cohesion", "Pa"},
        {"bond_kn = 1e5", "bond_kn = -1.0", "particles[0].breakable.bond_kn", "N/m"},
    };
    for (const auto& c : cases) {
      const std::string body = rd::test::replaced(grains + "tensile_strength = 2e6\n", c.from, c.to);
      const std::string msg = error_of(box_scene(2, w, h, block(2, "rock", w, h, body)));
      INFO(c.to << " -> " << msg);
      CHECK(msg.find("bad.toml") != std::string::npos);
      CHECK(msg.find(c.key) != std::string::npos);
      CHECK(msg.find(c.also) != std::string::npos);
    }
    CHECK(error_of(box_scene(2, w, h, block(2, "rock", w, h, grains))).find("particles[0].breakable.tensile_strength") != std::string::npos);
    CHECK(error_of(box_scene(3, w, h, block(3, "rock", w, h, grains + "tensile_strength = 2e6\n"))).find("breakable grains are 2D") != std::string::npos);
    // a fixed step above the triangles' hard limit is refused when they exist, before anything runs, naming run.dt
    RunOptions opt;
    opt.quiet = true;
    opt.write_output = false;
    const std::string fixed = rd::test::replaced(box_scene(2, w, h, block(2, "rock", w, h, grains + "tensile_strength = 2e6\n")), "dt = \"auto\"", "dt = 1e-3");
    Simulation sim(parse_scene(fixed, "fixed.toml"), opt);
    std::string msg;
    try {
      sim.run();
    } catch (const SceneError& e) {
      msg = e.what();
    }
    INFO(msg);
    CHECK(msg.find("fixed.toml") != std::string::npos);
    CHECK(msg.find("run.dt") != std::string::npos);
    CHECK(msg.find("hard stability limit") != std::string::npos);
  }
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / fmt::format("rd_breakable_{}", getpid());
  for (double tensile : {2e6, 3e2}) {
    RunOptions opt;
    opt.quiet = true;
    opt.write_output = tensile < 1e6;  // the weak grains' output: the polygons and the crack map
    opt.out_dir = dir.string();
    opt.prepare_only = true;
    const std::string body = grains + fmt::format("tensile_strength = {:g}\n", tensile);
    // (fragments rocking on their corners settle slowly: 1e-7 J per particle, a triangle of 0.2 kg at 1 mm/s)
    const std::string text = rd::test::replaced(box_scene(2, w, h, block(2, "rock", w, h, body)), "ke_per_particle = 1e-8", "ke_per_particle = 1e-7");
    Simulation sim(parse_scene(text, "breakable.toml"), opt);
    sim.run();
    IEngine& e = sim.engine();
    const HostSnapshot sn = e.snapshot();
    const BondSnapshot b = e.bond_snapshot();
    int broken = 0;
    for (int st : b.state) broken += st != kBondIntact;
    const std::vector<long long> f = fragment_of(sn.n, b);
    const std::set<long long> pieces(f.begin(), f.end());
    double lowest = 1.0;
    for (int i = 0; i < sn.n; ++i)
      for (int k = 0; k < sn.nvert[i]; ++k) lowest = std::min(lowest, sn.vertices[(2 * i) * kMaxPolygonVertices + 2 * k + 1]);
    INFO("tensile strength " << tensile << " Pa: " << sn.n << " triangles, " << b.n << " bonds, " << broken << " broken, " << pieces.size()
                             << " fragments; step " << e.config().dt << " s against the triangles' limit " << e.polygon_step_limit() << " s");
    // 8 grains of 4-6 corners: 3 N triangles and 4 N bonds each
    CHECK(sn.n >= 8 * 12);
    CHECK(sn.n <= 8 * 18);
    CHECK(b.n * 3 == 4 * sn.n);
    CHECK(e.config().dt <= 0.05 * e.polygon_step_limit() * (1 + 1e-12));  // the automatic step: 0.5 x 0.1 of the triangles' limit
    CHECK(lowest > -0.005);                                               // on the floor, not through it
    if (tensile > 1e6) {  // strong bonds survive a 10 cm fall: 8 whole grains
      CHECK(broken == 0);
      CHECK(pieces.size() == 8);
    } else {  // 300 Pa bonds break on landing
      CHECK(broken > 0);
      CHECK(pieces.size() > 8);
      // the output: every triangle in /polygons (XDMF Mixed cells: 3, 3, three indices), every crack once in /series/cracks
      const std::string h5 = (dir / "rollerdem.h5").string();
      CHECK(rd::test::read_series(h5, "/polygons/000000/cells").size() == 5u * sn.n);
      CHECK(rd::test::read_series(h5, "/polygons/000000/vertices").size() == 6u * sn.n);
      const std::vector<double> when = rd::test::read_series(h5, "/series/cracks/time"), mode = rd::test::read_series(h5, "/series/cracks/mode");
      CHECK(when.size() == static_cast<std::size_t>(broken));
      CHECK(std::is_sorted(when.begin(), when.end()));
      for (double m : mode) CHECK((m == 0.0 || m == 1.0));
      // the grains as meshed (stage 0) and the fragments (stage 1), and Marsal's B_g by smallest width
      const std::vector<double> stage = rd::test::read_series(h5, "/series/fragments/stage");
      CHECK(std::count(stage.begin(), stage.end(), 0.0) == 8);
      CHECK(std::count(stage.begin(), stage.end(), 1.0) == static_cast<long>(pieces.size()));
      std::ifstream x(dir / "rollerdem.xdmf");
      const std::string xdmf((std::istreambuf_iterator<char>(x)), std::istreambuf_iterator<char>());
      CHECK(xdmf.find("TopologyType=\"Mixed\"") != std::string::npos);
    }
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("breakable grains deposited class by class (seed 000 sec. 2.2): placed dense as their discs, meshed, the lower half coarser",
          "[specimen][grain]") {
  const double w = 0.6, h = 0.3;
  auto cls = [&](const std::string& name, int stage, const std::string& sieves) {
    return block(2, name, w, h,
                 "stage = " + std::to_string(stage) + "\nplacement = \"dense\"\nfill = 0.12\n[particles.gradation]\nsieves = " + sieves +
                     "\npassing = [100.0, 0.0]\n[particles.breakable]\ncorners = [4, 6]\nbond_kn = 1e5\nbond_ks = 1e5\ntensile_strength = 2e6\n"
                     "cohesion = 2e6\n");
  };
  const std::string blocks = cls("coarse", 0, "[0.16, 0.10]") + cls("fine", 1, "[0.08, 0.05]");
  RunOptions opt;
  opt.quiet = true;
  opt.write_output = false;
  opt.prepare_only = true;
  const std::string text = rd::test::replaced(box_scene(2, w, h, blocks), "ke_per_particle = 1e-8", "ke_per_particle = 1e-6");
  Simulation sim(parse_scene(text, "segregated_breakable.toml"), opt);
  sim.run();
  IEngine& e = sim.engine();
  const HostSnapshot sn = e.snapshot();
  BondSnapshot b = e.bond_snapshot();
  // every grain whole (strong bonds), each triangle's grain by its intact bonds, sized by its equal-area diameter
  int broken = 0;
  for (int st : b.state) broken += st != kBondIntact;
  const std::vector<FragmentSize> grains = fragment_sizes(sn, b, true);
  const std::vector<long long> root = fragment_of(sn.n, b);
  std::map<long long, double> size;
  for (const auto& g : grains) size[g.root] = g.d_area;
  double top = 0;
  for (int i = 0; i < sn.n; ++i)
    for (int k = 0; k < sn.nvert[i]; ++k) top = std::max(top, sn.vertices[2 * i * kMaxPolygonVertices + 2 * k + 1]);
  // mass-median grain size of the triangles whose centre lies in each half
  auto grain_size = [&](int i) { return size[root[i]]; };
  const double lo = mass_median(sn, top, true, grain_size), up = mass_median(sn, top, false, grain_size);
  INFO(grains.size() << " grains, " << sn.n << " triangles, " << broken << " of " << b.n << " bonds broken; mass-median grain size: lower half " << lo
                     << " m, upper half " << up << " m; step " << e.config().dt << " s");
  CHECK(broken == 0);
  CHECK(grains.size() == std::set<long long>(root.begin(), root.end()).size());  // the grains are whole
  CHECK(lo >= 1.5 * up);
}
