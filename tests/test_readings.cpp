// Roller readings (core/readings.hpp) on synthetic signals of known value, and on a drum over a bed.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>

#include "core/readings.hpp"
#include "core/scene.hpp"
#include "core/simulation.hpp"

using namespace rd;

namespace {
constexpr double kPi = 3.14159265358979323846;

struct Soil {  // a drum on a Kelvin-Voigt soil, x down from the static position; in contact throughout (k X < m g)
  double m = 2000.0, k = 5e7, c = 5e4, force = 5e3, f = 20.0, g = 9.81;
};

// Steady state of m x'' + c x' + k x = F sin(w t): samples per period `per`, `cycles` cycles, starting at phase
// `t0` (so that the window is not aligned with the excitation). The contact force is W + k x + c x' (up on the drum).
std::vector<DrumSample> kelvin_voigt(const Soil& s, int per, int cycles, double t0 = 0.0123) {
  const double w = 2 * kPi * s.f;
  const double amp = s.force / std::hypot(s.k - s.m * w * w, s.c * w);
  const double phase = std::atan2(s.c * w, s.k - s.m * w * w);
  std::vector<DrumSample> out;
  const double h = 1.0 / (s.f * per);
  for (int i = 0; i < per * cycles + 1; ++i) {
    const double t = t0 + i * h;
    const double x = amp * std::sin(w * t - phase), v = amp * w * std::cos(w * t - phase), a = -amp * w * w * std::sin(w * t - phase);
    DrumSample d;
    d.t = t;
    d.z = 1.0 - x;
    d.a_drum = -a;
    d.excitation = -s.force * std::sin(w * t);
    d.f_contact = s.m * s.g + s.k * x + s.c * v;
    out.push_back(d);
  }
  return out;
}

DrumMachine machine_of(const Soil& s) {
  DrumMachine m;
  m.frequency = s.f;
  m.drum_mass = s.m;
  m.gravity = s.g;
  return m;
}

// a drum whose contact force is f(t) >= 0 given, its acceleration then following from the drum's equation
std::vector<DrumSample> from_contact(const Soil& s, int per, int cycles, double (*contact)(double, const Soil&), std::uint64_t noise = 0) {
  std::vector<DrumSample> out;
  const double w = 2 * kPi * s.f, h = 1.0 / (s.f * per);
  std::uint64_t state = 88172645463325252ull;
  for (int i = 0; i < per * cycles + 1; ++i) {
    const double t = 0.004 + i * h;
    DrumSample d;
    d.t = t;
    d.excitation = -s.force * std::sin(w * t);
    d.f_contact = contact(t, s);
    if (noise) {  // xorshift: a broadband force
      state ^= state << 13;
      state ^= state >> 7;
      state ^= state << 17;
      d.f_contact = std::max(0.0, d.f_contact + (static_cast<double>(state % 2001) / 1000.0 - 1.0) * static_cast<double>(noise));
    }
    d.a_drum = (d.f_contact + d.excitation - s.m * s.g) / s.m;
    d.z = 1.0 - 1e-3 * std::sin(w * t);  // (not used by these checks)
    out.push_back(d);
  }
  return out;
}
}  // namespace

TEST_CASE("harmonic fit: the amplitudes of a sum of harmonics of f/2 with drift, any sampling", "[readings]") {
  const double f = 25.0;
  std::vector<double> t, y;
  for (int i = 0; i < 1037; ++i) {  // 37.1 samples per period: no whole number
    const double ti = 0.1 + i / (f * 37.1);
    t.push_back(ti);
    y.push_back(3.0 + 0.5 * ti + 2.0 * std::sin(2 * kPi * f * ti + 0.3) + 0.4 * std::cos(2 * kPi * 2 * f * ti) + 0.25 * std::sin(kPi * f * ti + 1.0) +
                0.1 * std::sin(2 * kPi * 3 * f * ti));
  }
  const HarmonicFit fit = fit_harmonics(t, y, f);
  CHECK(fit.amplitude[0] == Approx(0.25).epsilon(1e-9));
  CHECK(fit.amplitude[1] == Approx(2.0).epsilon(1e-9));
  CHECK(fit.amplitude[2] == Approx(0.0).margin(1e-9));
  CHECK(fit.amplitude[3] == Approx(0.4).epsilon(1e-9));
  CHECK(fit.amplitude[5] == Approx(0.1).epsilon(1e-9));
  CHECK(fit.drift == Approx(0.5).epsilon(1e-9));
  CHECK(fit.residual < 1e-9);
}

TEST_CASE("CMV and RMV: 300 A_2f / A_f and 300 A_f/2 / A_f of the drum's acceleration", "[readings]") {
  const Soil s;
  const auto linear = kelvin_voigt(s, 64, 20);
  const DrumReadings r = drum_readings(linear, machine_of(s));
  CHECK(r.cycles == 20);
  CHECK(r.cmv == Approx(0.0).margin(1e-6));  // a linear soil: no harmonics
  CHECK(r.rmv == Approx(0.0).margin(1e-6));
  // add a known second harmonic and subharmonic to the acceleration
  auto shaped = linear;
  const double w = 2 * kPi * s.f;
  for (auto& d : shaped) d.a_drum += 0.2 * r.a_f * std::cos(2 * w * d.t) + 0.05 * r.a_f * std::sin(0.5 * w * d.t);
  const DrumReadings q = drum_readings(shaped, machine_of(s));
  CHECK(q.a_f == Approx(r.a_f).epsilon(1e-9));
  CHECK(q.cmv == Approx(60.0).epsilon(1e-6));
  CHECK(q.rmv == Approx(15.0).epsilon(1e-6));
}

TEST_CASE("k_s: a Kelvin-Voigt soil's stiffness, from F_s computed two ways", "[readings]") {
  for (double c : {0.0, 5e4, 2e5}) {
    Soil s;
    s.c = c;
    const DrumReadings r = drum_readings(kelvin_voigt(s, 40, 12), machine_of(s));
    INFO("c = " << c);
    CHECK(r.k_s == Approx(s.k).epsilon(0.01));
    CHECK(r.f_s_difference < 1e-9);  // the drum's equation: both ways the same force
    CHECK(r.mode == OperatingMode::continuous_contact);
    CHECK(r.loss_fraction == 0.0);
  }
  // 2D: per metre of width
  Soil s;
  DrumMachine m = machine_of(s);
  m.per_width = 0.25;
  const DrumReadings r = drum_readings(kelvin_voigt(s, 40, 12), m);
  CHECK(r.k_s == Approx(s.k / 0.25).epsilon(0.01));
  CHECK(r.f_s_peak_contact == Approx(r.f_s_peak_accel).epsilon(1e-9));
  // a frame with inertia: its m_f a_f enters F_s
  auto with_frame = kelvin_voigt(s, 40, 12);
  DrumMachine mf = machine_of(s);
  mf.frame_mass = 500.0;
  mf.frame_inertia = true;
  for (auto& d : with_frame) {
    d.a_frame = 0.3 * std::sin(2 * kPi * s.f * d.t);  // the frame moves; its force on the drum is in f_contact's balance
    d.f_contact += mf.frame_mass * mf.gravity + mf.frame_mass * d.a_frame;
  }
  CHECK(drum_readings(with_frame, mf).f_s_difference < 1e-9);
}

TEST_CASE("operating modes: continuous contact, periodic loss, double jump, chaotic", "[readings]") {
  Soil s;
  s.force = s.m * s.g;  // an excitation of the drum's weight: the contact force's shape shows in the acceleration
  const DrumMachine m = machine_of(s);
  auto loss = [](double t, const Soil& p) { return std::max(0.0, p.m * p.g + 2.0 * p.m * p.g * std::sin(2 * kPi * p.f * t)); };
  auto jump = [](double t, const Soil& p) {
    return std::max(0.0, p.m * p.g + 3.0 * p.m * p.g * std::sin(2 * kPi * p.f * t) + 2.0 * p.m * p.g * std::sin(kPi * p.f * t));
  };
  auto steady = [](double t, const Soil& p) { return p.m * p.g + 0.5 * p.m * p.g * std::sin(2 * kPi * p.f * t); };
  CHECK(drum_readings(from_contact(s, 80, 16, steady), m).mode == OperatingMode::continuous_contact);
  const DrumReadings pl = drum_readings(from_contact(s, 80, 16, loss), m);
  CHECK(pl.mode == OperatingMode::periodic_loss);
  CHECK(pl.loss_fraction == 1.0);
  CHECK(pl.cmv > 10.0);  // the clipped force: a second harmonic
  const DrumReadings dj = drum_readings(from_contact(s, 80, 16, jump), m);
  CHECK(dj.mode == OperatingMode::double_jump);
  CHECK(dj.rmv >= 30.0);
  const DrumReadings ch = drum_readings(from_contact(s, 80, 16, steady, static_cast<std::uint64_t>(5.0 * s.m * s.g)), m);
  CHECK(ch.mode == OperatingMode::chaotic);
  CHECK(ch.broadband > 0.3);
  // too short a window: no reading
  CHECK(drum_readings(from_contact(s, 80, 3, steady), m).cycles == 0);
  CHECK(std::string(mode_name(OperatingMode::double_jump)) == "double jump");
}

TEST_CASE("readings of a vibrating drum on a bed: per pass, F_s both ways within 2 %, the machine series 20 times per period", "[readings][roller]") {
  const Scene scene = load_scene(std::string(ROLLERDEM_SOURCE_DIR) + "/tests/scenes/restart.toml");  // 15 Hz, 60 kg drum, two legs
  RunOptions opt;
  opt.write_output = false;
  opt.quiet = true;
  opt.keep_series = true;
  Simulation sim(scene, opt);
  const RunSummary sum = sim.run();
  const RollerSpec& sp = *scene.roller;
  REQUIRE(sum.readings.size() == static_cast<std::size_t>(sum.passes));
  int read = 0;
  for (const PassReadings& p : sum.readings) {
    const DrumReadings& r = p.readings;
    INFO("pass " << p.pass << " (" << p.t_start << " to " << p.t_end << " s): " << r.cycles << " cycles, CMV " << r.cmv << ", RMV " << r.rmv << ", k_s "
                 << r.k_s << " N/m/m, F_s difference " << r.f_s_difference << ", loss " << r.loss_fraction << ", " << mode_name(r.mode));
    if (r.cycles == 0) continue;
    ++read;
    CHECK(r.cycles >= 4);
    CHECK(r.f_s_difference < 0.02);
    CHECK(r.f_s_peak_contact == Approx(r.f_s_peak_accel).epsilon(0.02));
    CHECK(r.a_f > 0.0);
    CHECK(r.k_s > 0.0);
    CHECK(r.mode != OperatingMode::none);
  }
  CHECK(read == 2);  // both legs vibrate (the settling does not)
  // the machine series: at least 20 rows per excitation period, and its mean contact force while vibrating is the
  // drum's weight (whole cycles of a periodic force average to it)
  const SeriesTable& m = sim.series_kept().at("machine");
  auto column = [&](const std::string& name) {
    for (std::size_t c = 0; c < m.columns.size(); ++c)
      if (m.columns[c].name == name) return c;
    FAIL("no column " << name);
    return std::size_t{0};
  };
  const std::size_t ct = column("time"), cf = column("contact_force_z"), ce = column("excitation");
  double widest = 0.0, fsum = 0.0;
  int n = 0;
  for (std::size_t k = 1; k < m.rows.size(); ++k) {
    widest = std::max(widest, m.rows[k][ct] - m.rows[k - 1][ct]);
    if (m.rows[k][ce] != 0.0) {
      fsum += m.rows[k][cf];
      ++n;
    }
  }
  CHECK(widest <= 1.0 / (20.0 * sp.frequency) + 1e-12);
  REQUIRE(n > 100);
  CHECK(fsum / n == Approx(sp.mass * 9.81).epsilon(0.1));
  // and kept as /series/readings rows, one per pass
  CHECK(sim.series_kept().at("readings").rows.size() == sum.readings.size());
  // [layers] and [[measure]] at every pass's end; the last pass ends with the run
  const SeriesTable& pl = sim.series_kept().at("pass_layers");
  REQUIRE(pl.rows.size() == static_cast<std::size_t>(sum.passes));
  REQUIRE(pl.columns[0].name == "pass");
  for (std::size_t k = 0; k < sum.layer_porosity.size(); ++k) {
    const std::string band = "band" + std::to_string(k) + "_porosity";
    std::size_t c = 0;
    while (c < pl.columns.size() && pl.columns[c].name != band) ++c;
    REQUIRE(c < pl.columns.size());
    CHECK(pl.rows.back()[c] == sum.layer_porosity[k]);
  }
  CHECK(sim.series_kept().at("pass_regions").rows.size() == static_cast<std::size_t>(sum.passes));
}
