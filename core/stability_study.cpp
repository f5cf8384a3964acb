#include "core/stability_study.hpp"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <unistd.h>

#include "core/scene.hpp"
#include "core/scene_checks.hpp"
#include "core/simulation.hpp"
#include "kernels/shape.hpp"

namespace rd {

namespace {

constexpr double kDensity = 2500.0;  // kg/m^3, every row's grains
constexpr double kPeriods = 100.0;   // contact periods per probe
constexpr double kDrift = 0.01;      // accurate: the balance grows by at most 1 % of the energy scale

std::string vec(int dim, double x, double y, double z) { return dim == 2 ? fmt::format("[{}, {}]", x, z) : fmt::format("[{}, {}, {}]", x, y, z); }

std::string header(int dim, bool rotation, bool gravity, std::array<double, 3> lo, std::array<double, 3> hi) {
  return fmt::format(
      "[scene]\nname = \"stability\"\ndimension = {}\nseed = 1\ngravity = {}\nrotation = {}\n\n[domain]\nlo = {}\nhi = {}\n\n"
      "[[material]]\nname = \"grain\"\ndensity = {}\n\n[[material]]\nname = \"steel\"\ndensity = 7850.0\n\n",
      dim, vec(dim, 0, 0, gravity ? -9.81 : 0.0), rotation ? "true" : "false", vec(dim, lo[0], lo[1], lo[2]), vec(dim, hi[0], hi[1], hi[2]), kDensity);
}

// law "linear": stiffness k (N/m); "rolling": the same with rolling resistance mu_r 0.3 (its rolling spring and
// dashpot, PFC's rolling resistance linear model); "hertz": Young's modulus k (Pa), Poisson 0.25
// dashpot_mode: PFC's 0-3 (bit 1 no tension, bit 2 no shear dashpot while sliding)
// gamma > 0: LAMMPS's damping form instead of beta, F_d = gamma m_c v (1/s), gamma_t = gamma / 2
std::string contact(const std::string& a, const std::string& b, const std::string& law, double k, double beta, int dashpot_mode = 0,
                    double gamma = 0.0) {
  const std::string elastic = law == "hertz"     ? fmt::format("model = \"hertz_mindlin\"\nyoung = {}\npoisson = 0.25", k)
                              : law == "rolling" ? fmt::format("model = \"rolling\"\nkn = {}\nks = {}\nmu_r = 0.3", k, k)
                                                 : fmt::format("model = \"linear\"\nkn = {}\nks = {}", k, k);
  const std::string damping = gamma > 0.0 ? fmt::format("gamma_n = {}\ngamma_t = {}", gamma, 0.5 * gamma) : fmt::format("beta_n = {}\nbeta_s = {}", beta, beta);
  return fmt::format("[[contact]]\npair = [\"{}\", \"{}\"]\n{}\nmu = 0.5\n{}\ndashpot_mode = {}\n\n", a, b, elastic, damping, dashpot_mode);
}

std::string plane(int dim, double px, double py, double pz, double nx, double ny, double nz) {
  return fmt::format("[[wall]]\ntype = \"plane\"\npoint = {}\nnormal = {}\nmaterial = \"grain\"\n\n", vec(dim, px, py, pz), vec(dim, nx, ny, nz));
}

// A box of width w (3D: w x w) open at the top: floor and side walls.
std::string box(int dim, double w) {
  std::string s = plane(dim, 0, 0, 0, 0, 0, 1) + plane(dim, 0, 0, 0, 1, 0, 0) + plane(dim, w, 0, 0, -1, 0, 0);
  if (dim == 3) s += plane(dim, 0, 0, 0, 0, 1, 0) + plane(dim, 0, w, 0, 0, -1, 0);
  return s;
}

std::string block(int dim, double w, double height, double rmin, double rmax, int count) {
  return fmt::format("[[particles]]\nmaterial = \"grain\"\nregion_lo = {}\nregion_hi = {}\nradius_min = {}\nradius_max = {}\ncount = {}\n\n",
                     vec(dim, 0, 0, 0), vec(dim, w, w, height), rmin, rmax, count);
}

std::string deposition(double ke) {
  return fmt::format("[deposition]\nmax_time = 4.0\nmin_time = 0.3\nke_per_particle = {}\nlocal_damping = 0.7\n\n", ke);
}

std::string run(double hertz_velocity) { return fmt::format("[run]\ntime = 1e-3\ndt = \"auto\"\nhertz_velocity = {}\n", hertz_velocity); }

std::string law_name(const std::string& law, bool rotation, double beta, int dashpot_mode = 0, double gamma = 0.0) {
  return fmt::format("{} {} {}{}", law, rotation ? "rot" : "locked", gamma > 0.0 ? fmt::format("gamma {:g}", gamma) : fmt::format("beta {:g}", beta),
                     dashpot_mode ? fmt::format(" mode {}", dashpot_mode) : std::string());
}

// Two equal grains (r = 5 mm) approaching head-on at +-v0 between two walls 1e-4 r away: repeated impacts, each
// resolved in a few steps near the limit, so that the accuracy of the contact's start and end, not the linear
// stability, sets the critical step.
StabilityRow impact(int dim, const std::string& law, bool rotation, double beta, double k, double v0, const std::string& note) {
  StabilityRow r{fmt::format("impact {}D {} {:g} m/s", dim, law_name(law, rotation, beta), 2 * v0), "impact", dim, law, rotation, beta, note, "", 0.0};
  const double rad = 0.005, gap = 1e-4 * rad, w0 = 0.0;  // head-on: the normal mode alone
  std::string t = header(dim, rotation, false, {-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05});
  t += contact("grain", "grain", law, k, beta);
  t += plane(dim, -2 * rad - gap, 0, 0, 1, 0, 0) + plane(dim, 2 * rad + gap, 0, 0, -1, 0, 0);
  const std::string w = dim == 2 ? fmt::format("[{}], [{}]", w0, w0) : fmt::format("[0.0, {}, 0.0], [0.0, {}, 0.0]", w0, w0);
  t += fmt::format("[[particles]]\nmaterial = \"grain\"\nradius = {}\npositions = [{}, {}]\nvelocities = [{}, {}]\nangular_velocities = [{}]\n\n", rad,
                   vec(dim, -rad, 0, 0), vec(dim, rad, 0, 0), vec(dim, v0, 0, 0), vec(dim, -v0, 0, 0), w);
  t += run(2.0 * v0);
  r.text = t;
  double m, I;
  ball_mass_inertia(dim, kDensity, rad, 1.0, m, I);
  r.energy0 = 2.0 * (0.5 * m * v0 * v0 + 0.5 * I * w0 * w0);
  return r;
}

// A grain (r = 5 mm) resting on a plane under gravity, started at 1.5 times its static overlap and spinning
// (rotation free: it slips, then rolls, its tangential spring loaded): one contact that never opens, its normal
// and tangential-rotational modes. The estimate, which cannot know that the grains of a block never meet, takes
// the pair of two free grains, a mode sqrt(2) faster than the grain on the plane.
StabilityRow pair(int dim, const std::string& law, bool rotation, double beta, double k, int dashpot_mode = 0, double gamma = 0.0) {
  StabilityRow r{fmt::format("pair {}D {}", dim, law_name(law, rotation, beta, dashpot_mode, gamma)), "pair", dim, law, rotation, beta,
                 "a grain on a plane; the estimate takes two free grains (sqrt(2) faster)", "", 0.0};
  const double rad = 0.005, w0 = rotation ? 4.0 : 0.0, g = 9.81;
  double m, I;
  ball_mass_inertia(dim, kDensity, rad, 1.0, m, I);
  double delta = m * g / k;  // static overlap
  if (law == "hertz") {
    const double nu = 0.25, e_star = k / (2.0 * (1.0 - nu * nu));
    delta = std::pow(m * g / (4.0 / 3.0 * e_star * std::sqrt(rad)), 2.0 / 3.0);
  }
  std::string t = header(dim, rotation, true, {-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05});
  t += contact("grain", "grain", law, k, beta, dashpot_mode, gamma) + plane(dim, 0, 0, 0, 0, 0, 1);
  const std::string w = dim == 2 ? fmt::format("[{}]", w0) : fmt::format("[0.0, {}, 0.0]", w0);
  t += fmt::format("[[particles]]\nmaterial = \"grain\"\nradius = {}\npositions = [{}]\nangular_velocities = [{}]\n\n", rad,
                   vec(dim, 0, 0, rad - 1.5 * delta), w);
  t += run(1.0);
  r.text = t;
  r.energy0 = m * g * 1.5 * delta + 0.5 * I * w0 * w0;
  return r;
}

// A bed of grains of 4-6 mm radius deposited in a box and run at rest (gravity on): 150 discs, 250 spheres.
StabilityRow bed(int dim, const std::string& law, bool rotation, double beta, double k, const std::string& note, double gamma = 0.0) {
  StabilityRow r{fmt::format("bed {}D {}", dim, law_name(law, rotation, beta, 0, gamma)), "bed", dim, law, rotation, beta, note, "", 0.0};
  const double w = dim == 2 ? 0.1 : 0.06;
  std::string t = header(dim, rotation, true, {0, 0, 0}, {w, w, 0.4});
  t += contact("grain", "grain", law, k, beta, 0, gamma) + box(dim, w) + block(dim, w, 0.35, 0.004, 0.006, dim == 2 ? 150 : 250);
  t += deposition(dim == 2 ? 1e-5 : 1e-7) + run(1.0);
  r.text = t;
  return r;
}

// A bed of clumps: two-disc (3D: two-sphere) grains, equal pebbles at spacing 0.5 (seed 001's template), of 4-6 mm,
// placed dense (solid fraction 0.8 in 2D, 0.6 in 3D) in the box, deposited and run at rest. The estimate's clump
// rule (core/timestep.hpp: the body's highest mode on a plane; 3D its trace bound) sets the limit.
StabilityRow clump_bed(int dim, double beta) {
  StabilityRow r{fmt::format("clump bed {}D {}", dim, law_name("linear", true, beta)), "bed", dim, "linear", true, beta, "two-pebble clumps (spacing 0.5)",
                 "", 0.0};
  const double w = dim == 2 ? 0.1 : 0.06;
  std::string t = header(dim, true, true, {0, 0, 0}, {w, w, 0.4});
  t += contact("grain", "grain", "linear", 1e6, beta) + box(dim, w);
  t += "[[template]]\nname = \"pair\"\ntype = \"two_disc\"\nradius_ratio = 1.0\nspacing = 0.5\n\n";
  t += fmt::format("[[particles]]\nmaterial = \"grain\"\nregion_lo = {}\nregion_hi = {}\ntemplates = [\"pair\"]\nplacement = \"dense\"\n"
                   "fill = {}\nradius_min = 0.004\nradius_max = 0.006\n\n",
                   vec(dim, 0, 0, 0), vec(dim, w, w, dim == 2 ? 0.2 : 0.05), dim == 2 ? 0.8 : 0.6);
  t += deposition(dim == 2 ? 1e-5 : 1e-7) + run(1.0);
  r.text = t;
  return r;
}

// Radius ratio 25 in 2D: discs of 10 mm and of 0.4 mm, the small ones in the large ones' voids.
StabilityRow bed_ratio20() {
  StabilityRow r{"bed 2D linear rot beta 0 ratio 25", "bed", 2, "linear", true, 0.0, "radius ratio 25 (10 mm and 0.4 mm discs)", "", 0.0};
  std::string t = header(2, true, true, {0, 0, 0}, {0.1, 0.1, 0.4});
  t += contact("grain", "grain", "linear", 1e6, 0.0) + box(2, 0.1);
  t += block(2, 0.1, 0.2, 0.01, 0.01, 30);
  t += fmt::format("[[particles]]\nmaterial = \"grain\"\nregion_lo = [0.0, 0.2]\nregion_hi = [0.1, 0.38]\nradius_min = 0.0004\nradius_max = 0.0004\ncount = 400\n\n");
  t += deposition(1e-5) + run(1.0);
  r.text = t;
  return r;
}

// A drum (radius 50 mm 2D, 40 mm 3D) set on a deposited bed of 4-6 mm grains (about 400 discs, 1500 spheres),
// resting there; grains against each other at k_grain, against the drum at k_drum (N/m).
// vibrating: excited as seed 002's drum (29 Hz, force amplitude 1.5 x its weight) from the start, for two cycles (the
// probe's length then: 200 periods of the fastest mode would be 0.5 ms, in which the drum does not move)
StabilityRow drum(int dim, double k_grain = 1e6, double k_drum = 1e6, bool vibrating = false) {
  const bool contrast = k_drum != k_grain;
  StabilityRow r{fmt::format("drum {}D linear rot beta 0.3{}{}", dim, contrast ? fmt::format(" k {:g} / {:g}", k_drum, k_grain) : std::string(),
                             vibrating ? " vibrating" : ""),
                 "drum", dim, "linear", true, 0.3,
                 contrast ? fmt::format("seed 002's stiffness contrast: drum {:g} N/m against grains {:g} N/m{}", k_drum, k_grain,
                                        vibrating ? "; the drum vibrating at 29 Hz, force amplitude 1.5 x its weight, two cycles" : ", at rest")
                          : std::string(),
                 "", 0.0};
  const double w = dim == 2 ? 0.4 : 0.2, depth = dim == 2 ? 0.4 : 0.1, bed_depth = dim == 2 ? 0.08 : 0.04, rm = 0.005;
  std::string t = header(dim, true, true, {0, 0, 0}, {w, depth, 0.5});
  t += contact("grain", "grain", "linear", k_grain, 0.3) + contact("grain", "steel", "linear", k_drum, 0.3);
  t += plane(dim, 0, 0, 0, 0, 0, 1) + plane(dim, 0, 0, 0, 1, 0, 0) + plane(dim, w, 0, 0, -1, 0, 0);
  if (dim == 3) t += plane(dim, 0, 0, 0, 0, 1, 0) + plane(dim, 0, depth, 0, 0, -1, 0);
  const int count = dim == 2 ? static_cast<int>(w * bed_depth / (M_PI * rm * rm)) : static_cast<int>(w * depth * bed_depth / (4.0 / 3.0 * M_PI * rm * rm * rm));
  t += fmt::format("[[particles]]\nmaterial = \"grain\"\nregion_lo = {}\nregion_hi = {}\nradius_min = 0.004\nradius_max = 0.006\ncount = {}\n\n", vec(dim, 0, 0, 0),
                   vec(dim, w, depth, 0.45), count);
  t += deposition(dim == 2 ? 1e-5 : 1e-7) + run(1.0);
  t += fmt::format("\n[roller]\ndiameter = {}\n{}mass = {}\nmaterial = \"steel\"\nrotation = \"free\"\nx_start = {}\nx_end = {}\nvelocity = 1.0\n"
                   "passes = 1\nsettle_time = {}\n",
                   dim == 2 ? 0.1 : 0.08, dim == 3 ? "width = 0.08\n" : "", dim == 2 ? 20.0 : 2.0, 0.5 * w, 0.5 * w, vibrating ? "0.069" : "1e-3");
  if (vibrating)
    t += fmt::format("frequency = 29.0\nforce_amplitude = {}\nvibrate_while_settling = true\n", 1.5 * (dim == 2 ? 20.0 : 2.0) * 9.81);
  r.text = t;
  return r;
}

// A probe's energy scale and the balance (held - put in) at its end, from its summary: a deposited bed's stored
// elastic energy when the probe started plus what the machine put in over it, and the run phase's balance; a
// pair or an impact: its energy at the start, and the whole run's balance.
void balance_of(const StabilityRow& row, const RunSummary& s, double& scale, double& balance) {
  const EnergyLedger& run = s.ledger_run;
  const bool deposited = row.scenario == "bed" || row.scenario == "drum";
  scale = deposited ? std::fabs(s.ledger.bed_elastic - run.bed_elastic) + std::max(std::fabs(run.input()), std::fabs(run.held())) : row.energy0;
  balance = deposited ? run.error() : s.ledger.error();
}

}  // namespace

std::vector<StabilityRow> stability_rows() {
  std::vector<StabilityRow> rows;
  struct Law {
    int dim;
    std::string law;
    double k;
  };
  const Law laws[] = {{2, "linear", 1e6}, {3, "linear", 1e6}, {3, "hertz", 1e9}};
  for (const char* scenario : {"pair", "bed"})
    for (const Law& l : laws)
      for (const bool rot : {true, false})
        for (const double beta : {0.0, 0.3})
          rows.push_back(std::string(scenario) == "pair" ? pair(l.dim, l.law, rot, beta, l.k) : bed(l.dim, l.law, rot, beta, l.k, ""));
  // PFC's dashpot modes 1 (no tension) and 3 (and no shear dashpot while sliding), damped pairs
  for (const int mode : {1, 3})
    for (const int dim : {2, 3}) rows.push_back(pair(dim, "linear", true, 0.3, 1e6, mode));
  rows.push_back(pair(3, "hertz", true, 0.3, 1e9, 1));
  // the rolling-resistance law (its rolling spring beside the tangential one), LAMMPS's gamma damping, clumps
  for (const int dim : {2, 3}) rows.push_back(pair(dim, "rolling", true, 0.3, 1e6));
  rows.push_back(bed(2, "rolling", true, 0.3, 1e6, "rolling resistance mu_r 0.3"));
  for (const int dim : {2, 3}) rows.push_back(pair(dim, "linear", true, 0.0, 1e6, 0, 1000.0));
  rows.push_back(bed(2, "linear", true, 0.0, 1e6, "gamma_n 1000 1/s, gamma_t 500 1/s", 1000.0));
  for (const double beta : {0.0, 0.3}) rows.push_back(clump_bed(2, beta));
  rows.push_back(clump_bed(3, 0.3));
  rows.push_back(impact(3, "linear", true, 0.0, 1e6, 0.05, ""));
  rows.push_back(impact(3, "hertz", true, 0.0, 1e9, 0.05, ""));
  rows.push_back(impact(3, "hertz", true, 0.0, 1e8, 5.0, "E = 0.1 GPa: peak overlap about 17 % of the radius"));
  rows.push_back(bed_ratio20());
  rows.push_back(drum(2));
  rows.push_back(drum(3));
  rows.push_back(drum(2, 5e7, 1e11));
  rows.push_back(drum(2, 5e7, 1e11, true));
  // each probe lasts kPeriods periods of the fastest mode the estimate sees (its period is pi x its limit)
  for (StabilityRow& r : rows) {
    if (r.text.find("vibrate_while_settling = true") != std::string::npos) continue;  // its own length: two cycles
    const double limit = check_scene(parse_scene(r.text, r.name)).report.hard_limit;
    const std::string key = r.scenario == "drum" ? "settle_time = 1e-3" : "time = 1e-3";
    const std::size_t found = r.text.find((r.scenario == "drum" ? "" : "\n") + key);
    if (found == std::string::npos) throw std::logic_error("stability row " + r.name + ": no '" + key + "' to set");
    const std::size_t at = r.scenario == "drum" ? found : found + 1;
    r.text.replace(at, key.size(), fmt::format("{} = {:.6g}", key.substr(0, key.find(' ')), 2.0 * kPeriods * M_PI * limit));
  }
  return rows;
}

StabilityResult stability_row(const StabilityRow& row, int iterations, double unstable_growth) {
  StabilityResult res;
  res.row = row;
  Scene base = parse_scene(row.text, fmt::format("<stability: {}>", row.name));
  const TimestepChoice checked = check_scene(base);
  res.hard_limit = checked.report.hard_limit;
  res.recommended = checked.report.recommended;
  res.bed_limit = checked.report.bed_limit;
  res.limiting = checked.report.limiting;
  const double auto_base = std::min(res.recommended, res.bed_limit);  // what run.safety scales
  std::string prepared;
  if (base.deposition.enabled) {
    prepared = (std::filesystem::temp_directory_path() / fmt::format("rollerdem_stability_{}_{}.state", ::getpid(), std::hash<std::string>{}(row.name))).string();
    RunOptions o;
    o.quiet = true;
    o.write_output = false;
    o.prepare_only = true;
    o.save_prepared = prepared;
    try {
      Simulation(base, o).run();
    } catch (const std::runtime_error& e) {
      res.error = fmt::format("the bed was not prepared: {}", e.what());
      return res;
    }
  }
  auto probe = [&](double dt) {
    Scene s = base;
    s.dt_auto = true;
    s.dt_safety = dt / auto_base;
    RunOptions o;
    o.quiet = true;
    o.write_output = false;
    o.load_prepared = prepared;
    // the balance's growth over the second half: the first holds the start's transient (a damped oscillation dies
    // out there, a bed relaxes from its deposition's damping, and the dissipation they book has an error that does
    // not grow)
    StabilityProbe p;
    try {
      double scale, half, end;
      Scene first = s;
      if (first.roller) first.roller->settle_time *= 0.5;
      else first.run_time *= 0.5;
      balance_of(row, Simulation(first, o).run(), scale, half);
      balance_of(row, Simulation(s, o).run(), scale, end);
      p.drift = std::fabs(end - half) / scale;
      p.stable = std::isfinite(p.drift) && p.drift <= unstable_growth;
      p.accurate = p.stable && p.drift <= kDrift;
      if (!p.accurate)
        p.why = fmt::format("the balance grew by {:.3g} of the energy scale {:.3g} J over the second half ({:.3g} over the first)", p.drift, scale,
                            std::fabs(half) / scale);
    } catch (const std::runtime_error& e) {  // SimulationError: the run's own blow-up diagnosis
      p.why = e.what();
    }
    return p;
  };
  res.auto_dt = checked.dt;
  res.at_auto = probe(res.auto_dt);
  res.at_limit = probe(res.bed_limit);
  if (iterations > 0) {
    double lo = res.hard_limit / 16.0, hi = 4.0 * res.hard_limit;
    if (res.at_limit.stable) lo = res.bed_limit;
    else hi = res.bed_limit;
    const bool lo_ok = lo == res.bed_limit || probe(lo).stable;
    bool hi_bad = hi == res.bed_limit || !probe(hi).stable;
    // a mode the estimate counts may not act (a stiff drum contact at rest, seed 002's contrast): widen the bracket
    for (; !hi_bad && hi < 250.0 * res.hard_limit; hi_bad = !probe(hi).stable) {
      lo = hi;
      hi *= 4.0;
    }
    if (lo_ok && hi_bad) {
      for (int it = 0; it < iterations; ++it) {
        const double mid = std::sqrt(lo * hi);
        (probe(mid).stable ? lo : hi) = mid;
      }
      res.stable_dt = lo;
      res.unstable_dt = hi;
    } else {
      res.error = lo_ok ? fmt::format("still stable at {:g}x the hard limit", hi / res.hard_limit) : "unstable at 1/16 of the hard limit";
    }
  }
  if (!prepared.empty()) std::filesystem::remove(prepared);
  return res;
}

std::string stability_markdown(const std::vector<StabilityResult>& results) {
  std::string s =
      "| row | hard limit (s) | set by | dense-bed limit (s) | automatic step (s) | at the automatic step | at the dense-bed limit | critical step (s) | "
      "critical / hard | critical / dense-bed | note |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const StabilityResult& r : results) {
    auto verdict = [](const StabilityProbe& p) {
      return !p.stable ? std::string("**unstable**") : fmt::format("{}stable, growth {:.2g} %{}", p.accurate ? "" : "_", 100 * p.drift, p.accurate ? "" : "_");
    };
    const std::string at = verdict(r.at_limit);
    const std::string crit = r.stable_dt > 0 ? fmt::format("{:.4g} .. {:.4g}", r.stable_dt, r.unstable_dt) : r.error.empty() ? "-" : r.error;
    const double c = std::sqrt(r.stable_dt * r.unstable_dt);
    const std::string ratio = r.stable_dt > 0 ? fmt::format("{:.3f}", c / r.hard_limit) : "-";
    const std::string ratio_bed = r.stable_dt > 0 ? fmt::format("{:.3f}", c / r.bed_limit) : "-";
    s += fmt::format("| {} | {:.4g} | {} | {:.4g} | {:.4g} | {} | {} | {} | {} | {} | {} |\n", r.row.name, r.hard_limit, r.limiting, r.bed_limit,
                     r.auto_dt, verdict(r.at_auto), r.error.empty() || r.stable_dt > 0 ? at : r.error, crit, ratio, ratio_bed, r.row.note);
  }
  return s;
}

std::string stability_csv(const std::vector<StabilityResult>& results) {
  std::string s =
      "row,scenario,dim,law,rotation,beta,hard_limit_s,bed_limit_s,recommended_s,auto_dt_s,stable_at_auto,growth_at_auto,stable_at_bed_limit,"
      "growth_at_bed_limit,stable_dt_s,unstable_dt_s,error\n";
  for (const StabilityResult& r : results)
    s += fmt::format("{},{},{},{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{},{:.4g},{},{:.4g},{:.6g},{:.6g},\"{}\"\n", r.row.name, r.row.scenario,
                     r.row.dim, r.row.law, r.row.rotation ? 1 : 0, r.row.beta, r.hard_limit, r.bed_limit, r.recommended, r.auto_dt,
                     r.at_auto.stable ? 1 : 0, r.at_auto.drift, r.at_limit.stable ? 1 : 0, r.at_limit.drift, r.stable_dt, r.unstable_dt, r.error);
  return s;
}

}  // namespace rd
