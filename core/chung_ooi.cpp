// Chung & Ooi (2011)'s eight tests. Inputs: tests 1-4 and 6 as the verification issue quotes them (glass 48 GPa,
// 0.20, 2800 kg/m^3 and limestone 20 GPa, 0.25, 2500 at R 10 mm, +-10 m/s; Al alloy 70 GPa, 0.33, 2699 and Mg alloy 40
// GPa, 0.35, 1800 at R 0.1 m, 0.2 m/s; Al oxide 380 GPa, 0.23, 4000 and cast iron 100 GPa, 0.25, 7000 at R 2.5 mm,
// 3.9 m/s; Kharaz et al. 2001: Al oxide R 2.5 mm, 3.9 m/s, mu 0.092, e 0.98; R 0.1 m, 0.2 m/s, omega 0.175-21
// rad/s, mu 0.4, e 0.5, Al alloy). Chosen here, the issue giving none: test 5 Al oxide as test 4 at v_n = 5 m/s;
// tests 6-8 Al alloy; test 7 both spheres spinning the same way (their surfaces slip at 2 omega R); test 8 a 0.1 m
// sphere spinning against a 0.05 m one at rest. Planes are rigid (E* = E / (1 - nu^2)). The linear law gets the
// stiffness that gives Hertz's maximum overlap of the same impact (k_n = m* v^2 / delta_H^2) and k_s = k_n 2 (1 -
// nu) / (2 - nu) (Mindlin's ratio). Both laws' dashpots get beta = -ln e / sqrt(pi^2 + ln^2 e), as a scene's
// `restitution` sets it: with Hertz-Mindlin's Tsuji dashpot in its 2 sqrt(5/6) beta sqrt(S_n m*) form (LIGGGHTS,
// EDEM) that too gives e back, to 1e-6 in restitution_ode and 0.11 % in the engine (the verification issue, after
// Thornton et al. 2013, expected it not to). The shear dashpot is off in tests 4-8 (it would add to the Coulomb force
// while sliding, as in tests/test_oblique.cpp), friction is off in tests 1-3.
#include "core/chung_ooi.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>

#include "core/scene.hpp"
#include "kernels/engine.hpp"

namespace rd {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = 180.0 / M_PI;
constexpr double kStepsPerContact = 2000.0;
constexpr double kValueTolerance = 0.02;    // analytic values: 2 %
constexpr double kAngleTolerance = 1.0;     // transitions: 1 degree
constexpr double kSlidingMargin = 1.05;     // gross-sliding rows asserted from 5 % above the transition's slip

double normal_speed(const ImpactCase& c) { return c.plane ? -c.a.v[0] : c.b.v[0] - c.a.v[0]; }
double effective_mass(const ImpactCase& c) {
  const double ma = body_mass(c.dim, c.a);
  return c.plane ? ma : 1.0 / (1.0 / ma + 1.0 / body_mass(c.dim, c.b));
}
double effective_radius(const ImpactCase& c) { return c.plane ? c.a.radius : c.a.radius * c.b.radius / (c.a.radius + c.b.radius); }

// Hertz's solution of an elastic impact: maximum overlap, force, contact time.
struct Hertz {
  double overlap, force, time;
};
Hertz hertz_solution(double e_eff, double r_eff, double m_eff, double v) {
  Hertz h;
  h.overlap = std::pow(15.0 * m_eff * v * v / (16.0 * e_eff * std::sqrt(r_eff)), 0.4);
  h.force = 4.0 / 3.0 * e_eff * std::sqrt(r_eff) * std::pow(h.overlap, 1.5);
  // t_c = 2 delta / v int_0^1 (1 - x^2.5)^-1/2 dx = 2 delta / v B(0.4, 0.5) / 2.5
  h.time = 2.0 * h.overlap / v * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9) / 2.5;
  return h;
}

double contact_time_estimate(const ImpactCase& c) {
  const double m = effective_mass(c), v = std::max(normal_speed(c), 1e-12);
  if (c.law.model == NormalModel::hertz_mindlin) return hertz_solution(c.law.e_eff, effective_radius(c), m, v).time;
  return M_PI * std::sqrt(m / c.law.kn);
}

}  // namespace

double body_mass(int dim, const ImpactBody& b) {
  return dim == 2 ? b.density * M_PI * b.radius * b.radius : b.density * 4.0 / 3.0 * M_PI * b.radius * b.radius * b.radius;
}
double body_inertia(int dim, const ImpactBody& b) { return (dim == 2 ? 0.5 : 0.4) * body_mass(dim, b) * b.radius * b.radius; }

ImpactResult simulate_impact(const ImpactCase& c) {
  const int D = c.dim, R = D == 2 ? 1 : 3, n = c.plane ? 1 : 2;
  const double reach = 4.0 * (c.a.radius + (c.plane ? 0.0 : c.b.radius));
  EngineConfig cfg;
  cfg.dim = D;
  cfg.thickness = 1.0;
  cfg.gravity = {0, 0, 0};
  cfg.domain_lo = {-reach, -reach, -reach};
  cfg.domain_hi = {reach, reach, reach};
  cfg.dt = c.dt > 0.0 ? c.dt : contact_time_estimate(c) / kStepsPerContact;
  cfg.skin = 0.5 * (c.plane ? c.a.radius : std::min(c.a.radius, c.b.radius));
  cfg.track_energy = false;
  cfg.space = "serial";  // one or two particles: no thread to wake
  cfg.nmat = 2;
  cfg.table = {c.law, c.law, c.law, c.law};
  cfg.density = {c.a.density, c.plane ? c.a.density : c.b.density};
  if (c.plane) {
    WallSpec w;
    w.type = WallSpec::Type::plane;
    w.normal = {1, 0, 0};
    w.material = 1;
    cfg.walls = {w};
  }
  auto eng = make_engine(cfg, needs_of(cfg));

  const double v0 = std::max(normal_speed(c), 1e-12);
  const double gap = 10.0 * v0 * cfg.dt;  // touching within 10 steps
  ParticleInput in;
  in.x.assign(n * D, 0.0);
  in.v.assign(n * D, 0.0);
  in.w.assign(n * R, 0.0);
  in.radius = {c.a.radius};
  in.material = {0};
  in.x[0] = c.a.radius + (c.plane ? gap : 0.5 * gap);
  auto set_motion = [&](int i, const ImpactBody& b) {
    for (int d = 0; d < D; ++d) in.v[i * D + d] = b.v[d];
    if (D == 2) in.w[i] = b.w[2];
    else
      for (int d = 0; d < 3; ++d) in.w[i * 3 + d] = b.w[d];
  };
  set_motion(0, c.a);
  if (!c.plane) {
    in.radius.push_back(c.b.radius);
    in.material.push_back(1);
    in.x[D] = -c.b.radius - 0.5 * gap;
    set_motion(1, c.b);
  }
  eng->set_particles(in);

  ImpactResult out;
  out.dt = cfg.dt;
  const double ma = body_mass(D, c.a);
  const long long max_steps = static_cast<long long>(100.0 * kStepsPerContact) + 1000;
  long long touching = 0;
  bool started = false;
  double va_prev = c.a.v[0];
  for (long long s = 0; s < max_steps; ++s) {
    eng->run(1);
    const HostSnapshot h = eng->snapshot();
    out.max_force = std::max(out.max_force, ma * std::fabs(h.v[0] - va_prev) / cfg.dt);  // the step-averaged force
    va_prev = h.v[0];
    const double overlap = c.plane ? c.a.radius - h.x[0] : c.a.radius + c.b.radius - (h.x[0] - h.x[D]);
    if (overlap > 0.0) {
      started = true;
      ++touching;
      out.max_overlap = std::max(out.max_overlap, overlap);
      continue;
    }
    if (!started) continue;
    auto get = [&](int i, std::array<double, 3>& v, std::array<double, 3>& w) {
      for (int d = 0; d < D; ++d) v[d] = h.v[i * D + d];
      if (D == 2) w[2] = h.w[i];
      else
        for (int d = 0; d < 3; ++d) w[d] = h.w[i * 3 + d];
    };
    get(0, out.va, out.wa);
    if (!c.plane) get(1, out.vb, out.wb);
    out.contact_time = static_cast<double>(touching) * cfg.dt;
    return out;
  }
  throw std::runtime_error(fmt::format("verify chung-ooi: the bodies did not separate within {} steps of {:.3g} s", max_steps, cfg.dt));
}

RigidImpact rigid_impact(const ImpactCase& c, double e, double mu) {
  RigidImpact r;
  const int D = c.dim;
  const double ma = body_mass(D, c.a), Ia = body_inertia(D, c.a);
  const double mb = c.plane ? 0.0 : body_mass(D, c.b), Ib = c.plane ? 0.0 : body_inertia(D, c.b);
  const double Ra = c.a.radius, Rb = c.plane ? 0.0 : c.b.radius;
  r.va = c.a.v, r.wa = c.a.w, r.vb = c.plane ? std::array<double, 3>{} : c.b.v, r.wb = c.plane ? std::array<double, 3>{} : c.b.w;
  // a's contact point is at -Ra x, b's at +Rb x: their velocities along y are v_y - w_z Ra and v_y + w_z Rb
  r.slip0 = (c.a.v[1] - c.a.w[2] * Ra) - (c.plane ? 0.0 : c.b.v[1] + c.b.w[2] * Rb);
  r.j_normal = effective_mass(c) * (1.0 + e) * normal_speed(c);
  const double compliance = 1.0 / ma + Ra * Ra / Ia + (c.plane ? 0.0 : 1.0 / mb + Rb * Rb / Ib);  // slip per tangential impulse
  r.slip_limit = mu * r.j_normal * compliance;
  r.gross_sliding = std::fabs(r.slip0) >= r.slip_limit;
  r.j_tangent = r.gross_sliding ? mu * r.j_normal : std::fabs(r.slip0) / compliance;
  const double s = r.slip0 >= 0.0 ? 1.0 : -1.0, jt = s * r.j_tangent;
  r.va[0] += r.j_normal / ma;
  r.va[1] -= jt / ma;
  r.wa[2] += Ra * jt / Ia;
  if (!c.plane) {
    r.vb[0] -= r.j_normal / mb;
    r.vb[1] += jt / mb;
    r.wb[2] += Rb * jt / Ib;
  }
  return r;
}

double restitution_ode(NormalModel model, double beta, bool no_tension) {
  const bool hertz = model == NormalModel::hertz_mindlin;
  const double c = hertz ? 2.0 * std::sqrt(1.25) * beta : 2.0 * beta;
  auto acc = [&](double x, double u) {
    const double xp = std::max(x, 0.0);
    const double f = hertz ? xp * std::sqrt(xp) + c * std::sqrt(std::sqrt(xp)) * u : x + c * u;
    return no_tension ? -std::max(f, 0.0) : -f;
  };
  const double h = 1e-4;  // of a contact time of about 3.1 (linear) or 3.2 (Hertz); h / 4 changes e by < 1e-6
  double x = 0.0, u = 1.0;
  for (int s = 0; s < 500000; ++s) {
    const double k1x = u, k1u = acc(x, u);
    const double k2x = u + 0.5 * h * k1u, k2u = acc(x + 0.5 * h * k1x, u + 0.5 * h * k1u);
    const double k3x = u + 0.5 * h * k2u, k3u = acc(x + 0.5 * h * k2x, u + 0.5 * h * k2u);
    const double k4x = u + h * k3u, k4u = acc(x + h * k3x, u + h * k3u);
    const double xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
    const double un = u + h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
    if (s > 0 && u < 0.0) {
      if (xn <= 0.0) return -(u + (un - u) * x / (x - xn));  // the velocity where the overlap reaches zero
      // no tension: once the clipped force is zero it stays zero (the dashpot's pull grows as x falls)
      if (no_tension && acc(xn, un) == 0.0) return -un;
    }
    x = xn;
    u = un;
  }
  return 0.0;  // overdamped: still creeping out of the contact
}

double ChungOoiRow::error() const {
  if (std::isnan(reference)) return kNaN;
  return relative ? std::fabs(measured - reference) / std::max(std::fabs(reference), 1e-300) : std::fabs(measured - reference);
}
bool ChungOoiRow::ok() const { return !asserted() || error() <= tolerance; }

namespace {

struct Material {
  std::string name;
  double young, poisson, density;
};
const Material kGlass{"glass", 48e9, 0.20, 2800}, kLimestone{"limestone", 20e9, 0.25, 2500}, kAlAlloy{"Al alloy", 70e9, 0.33, 2699},
    kMgAlloy{"Mg alloy", 40e9, 0.35, 1800}, kAlOxide{"Al oxide", 380e9, 0.23, 4000}, kCastIron{"cast iron", 100e9, 0.25, 7000};

struct Suite {
  ChungOoiOptions opt;
  std::vector<ChungOoiRow> rows;

  void add(int test, const ImpactCase& c, const std::string& setting, const std::string& x_name, double x, const std::string& quantity,
           double measured, double reference, double tolerance, bool relative = true) {
    rows.push_back({test, c.law.model == NormalModel::hertz_mindlin ? "hertz_mindlin" : "linear", c.dim, setting, x_name, x, quantity, measured,
                    reference, relative, tolerance});
  }
  bool wanted(int test) const { return opt.only.empty() || opt.only == std::to_string(test); }
  void progress(int test) const {
    if (!opt.progress) return;
    fmt::print("chung-ooi test {}: done, {} rows so far\n", test, rows.size());
    std::fflush(stdout);
  }
};

// The law for material m: Hertz-Mindlin from E and nu (a pair of the same material, or against a rigid plane), or the
// linear law of the same impact's Hertz overlap. e: the restitution its dashpot is set for (1: none).
ContactParams law_for(const std::string& law, const Material& m, ImpactCase c, double e, double mu, bool shear_dashpot) {
  const double nu = m.poisson, E = m.young;
  const double e_eff = c.plane ? E / (1.0 - nu * nu) : E / (2.0 * (1.0 - nu * nu));
  const double g_eff = c.plane ? E / (2.0 * (2.0 - nu) * (1.0 + nu)) : E / (4.0 * (2.0 - nu) * (1.0 + nu));
  ContactParams p;
  p.mu = mu;
  if (law == "hertz_mindlin") {
    p.model = NormalModel::hertz_mindlin;
    p.e_eff = e_eff;
    p.g_eff = g_eff;
  } else {
    const double v = normal_speed(c), m_eff = effective_mass(c);
    // the 3D Hertz overlap of this impact (2D discs: the same overlap, the disc's own mass)
    ImpactCase sphere = c;
    sphere.dim = 3;
    const double delta = hertz_solution(e_eff, effective_radius(c), effective_mass(sphere), v).overlap;
    p.kn = m_eff * v * v / (delta * delta);
    p.ks = p.kn * 2.0 * (1.0 - nu) / (2.0 - nu);
  }
  p.beta_n = e < 1.0 ? damping_ratio_from_restitution(e) : 0.0;  // as a scene's `restitution` sets it
  p.beta_s = shear_dashpot ? p.beta_n : 0.0;
  return p;
}

ImpactCase make_case(int dim, bool plane, const Material& m, double ra, double rb, double va_x, double vb_x) {
  ImpactCase c;
  c.dim = dim;
  c.plane = plane;
  c.a.radius = ra;
  c.a.density = m.density;
  c.a.v = {va_x, 0, 0};
  if (!plane) {
    c.b.radius = rb;
    c.b.density = m.density;
    c.b.v = {vb_x, 0, 0};
  }
  return c;
}

struct LawDim {
  std::string law;
  int dim;
};
const std::vector<LawDim> kLaws3 = {{"hertz_mindlin", 3}, {"linear", 3}}, kLawsAll = {{"hertz_mindlin", 3}, {"linear", 3}, {"linear", 2}};

// Tests 1 and 2: elastic normal impacts against Hertz's solution (the linear law against its own).
void elastic_normal(Suite& s, int test, bool plane, double R, double v, const std::vector<Material>& materials) {
  for (const Material& m : materials)
    for (const LawDim& ld : test == 1 ? kLawsAll : kLaws3) {
      ImpactCase c = plane ? make_case(ld.dim, true, m, R, 0, -v, 0) : make_case(ld.dim, false, m, R, R, -v, v);
      c.law = law_for(ld.law, m, c, 1.0, 0.0, false);
      const ImpactResult r = simulate_impact(c);
      const double vn = normal_speed(c), m_eff = effective_mass(c);
      Hertz ref;
      if (c.law.model == NormalModel::hertz_mindlin) ref = hertz_solution(c.law.e_eff, effective_radius(c), m_eff, vn);
      else ref = {vn * std::sqrt(m_eff / c.law.kn), vn * std::sqrt(m_eff * c.law.kn), M_PI * std::sqrt(m_eff / c.law.kn)};
      const double e = plane ? r.va[0] / vn : (r.va[0] - r.vb[0]) / vn;
      s.add(test, c, m.name, "-", 0, "max overlap (m)", r.max_overlap, ref.overlap, kValueTolerance);
      s.add(test, c, m.name, "-", 0, "max force (N)", r.max_force, ref.force, kValueTolerance);
      s.add(test, c, m.name, "-", 0, "contact time (s)", r.contact_time, ref.time, kValueTolerance);
      s.add(test, c, m.name, "-", 0, "restitution", e, 1.0, kValueTolerance);
    }
  s.progress(test);
}

// Test 3: the restitution each law's damping gives, against the one it was set for (dashpot mode 0) and against its
// contact's own equation of motion (every mode).
void restitution(Suite& s) {
  const std::vector<double> es = s.opt.quick ? std::vector<double>{0.2, 0.5, 0.8, 1.0}
                                             : std::vector<double>{0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0};
  const std::vector<std::pair<std::string, int>> variants = {{"hertz_mindlin", 0}, {"hertz_mindlin", 1}, {"linear", 0}, {"linear", 1}, {"linear", 3}};
  for (const Material& m : {kAlOxide, kCastIron})
    for (double e : es)
      for (const auto& [law, mode] : variants) {
        ImpactCase c = make_case(3, true, m, 2.5e-3, 0, -3.9, 0);
        c.law = law_for(law, m, c, e, 0.0, false);
        c.law.dashpot_mode = mode;
        const double measured = simulate_impact(c).va[0] / normal_speed(c);
        const std::string setting = fmt::format("{}, dashpot mode {}", m.name, mode);
        s.add(3, c, setting, "e set", e, "restitution", measured, e, mode == 0 ? kValueTolerance : 0.0);
        s.add(3, c, setting, "e set", e, "restitution against its equation of motion", measured,
              restitution_ode(c.law.model, c.law.beta_n, (mode & 1) != 0), kValueTolerance);
      }
  s.progress(3);
}

// Tests 4-8: a family of oblique or spinning impacts, x the swept input. The gross-sliding rows are asserted against the
// rigid-body solution, the rest plotted beside it; the transition (the least x at which the contact slides
// throughout) is found by bisection on x and compared, as an angle, with the rigid-body one.
struct Family {
  int test;
  std::string x_name;
  std::vector<double> xs, quick_xs;
  double x_lo, x_hi;                                                 // the transition's bracket
  std::function<ImpactCase(double x, const std::string& law, int dim)> make;
  std::function<double(const ImpactCase& c)> angle;                  // the slip's incidence angle (deg) of a case
  std::vector<std::pair<std::string, std::function<double(const ImpactCase&, const std::array<double, 3>& va, const std::array<double, 3>& wa,
                                                          const std::array<double, 3>& vb, const std::array<double, 3>& wb)>>>
      quantities;
  std::string setting;
  double e, mu;
  std::vector<LawDim> laws;
};

// The contact point's slip after the impact, along the initial slip (rigid_impact's sign convention): positive when
// it slid throughout, zero or negative when the slip was stopped (and reversed by the released shear spring).
double final_slip(const ImpactCase& c, const ImpactResult& r) {
  const double u0 = rigid_impact(c, 1.0, 0.0).slip0;
  const double u = (r.va[1] - r.wa[2] * c.a.radius) - (c.plane ? 0.0 : r.vb[1] + r.wb[2] * c.b.radius);
  return u0 >= 0.0 ? u : -u;
}

void family(Suite& s, const Family& f) {
  for (const LawDim& ld : f.laws) {
    for (double x : s.opt.quick ? f.quick_xs : f.xs) {
      const ImpactCase c = f.make(x, ld.law, ld.dim);
      const ImpactResult r = simulate_impact(c);
      const RigidImpact ref = rigid_impact(c, f.e, f.mu);
      const bool assert_it = ref.gross_sliding && std::fabs(ref.slip0) >= kSlidingMargin * ref.slip_limit;
      for (const auto& [name, value] : f.quantities)
        s.add(f.test, c, f.setting, f.x_name, x, name, value(c, r.va, r.wa, r.vb, r.wb), value(c, ref.va, ref.wa, ref.vb, ref.wb),
              assert_it ? kValueTolerance : 0.0);
    }
    // the transition: the slip not yet stopped at separation at x_hi, stopped at x_lo. (Not J_t = mu J_n: with a
    // shear spring the Coulomb force stays at its falling limit for a while after the slip reverses.)
    double lo = f.x_lo, hi = f.x_hi;
    auto slides = [&](double x) {
      const ImpactCase c = f.make(x, ld.law, ld.dim);
      return final_slip(c, simulate_impact(c)) > 0.0;
    };
    if (slides(lo) || !slides(hi)) throw std::runtime_error(fmt::format("verify chung-ooi test {}: no transition in [{}, {}]", f.test, lo, hi));
    for (int k = 0; k < (s.opt.quick ? 7 : 10); ++k) {
      const double mid = 0.5 * (lo + hi);
      (slides(mid) ? hi : lo) = mid;
    }
    // the rigid-body transition: the slip that sliding just stops, as the slip's incidence angle
    const ImpactCase c = f.make(0.5 * (lo + hi), ld.law, ld.dim);
    const RigidImpact ref = rigid_impact(c, f.e, f.mu);
    const double vn = normal_speed(c);
    const double angle_ref = kDeg * std::atan(ref.slip_limit / vn);
    s.add(f.test, c, f.setting, f.x_name, 0.5 * (lo + hi), "transition, slip incidence angle (deg)", f.angle(c), angle_ref, kAngleTolerance, false);
  }
  s.progress(f.test);
}

double slip_angle(const ImpactCase& c) { return kDeg * std::atan(std::fabs(rigid_impact(c, 1.0, 0.0).slip0) / normal_speed(c)); }

std::vector<double> range(double lo, double hi, double step) {
  std::vector<double> v;
  for (double x = lo; x <= hi + 1e-9; x += step) v.push_back(x);
  return v;
}

}  // namespace

std::vector<ChungOoiRow> run_chung_ooi(const ChungOoiOptions& o) {
  Suite s;
  s.opt = o;
  if (s.wanted(1)) elastic_normal(s, 1, false, 0.010, 10.0, {kGlass, kLimestone});
  if (s.wanted(2)) elastic_normal(s, 2, true, 0.1, 0.2, {kAlAlloy, kMgAlloy});
  if (s.wanted(3)) restitution(s);

  using V3 = std::array<double, 3>;
  // outputs of a body a hitting a plane or b: its spin, tangential velocity, rebound angle of its centre
  auto spin_a = [](const ImpactCase&, const V3&, const V3& wa, const V3&, const V3&) { return wa[2]; };
  auto spin_b = [](const ImpactCase&, const V3&, const V3&, const V3&, const V3& wb) { return wb[2]; };
  auto vt_a = [](const ImpactCase&, const V3& va, const V3&, const V3&, const V3&) { return va[1]; };
  auto vt_ratio = [](const ImpactCase& c, const V3& va, const V3&, const V3&, const V3&) { return va[1] / c.a.v[1]; };
  auto rebound = [](const ImpactCase&, const V3& va, const V3&, const V3&, const V3&) { return kDeg * std::atan2(va[1], va[0]); };

  // test 4: Kharaz et al.'s Al oxide sphere at 3.9 m/s, angle theta from the normal
  if (s.wanted(4) || s.wanted(5)) {
    for (int test : {4, 5}) {
      if (!s.wanted(test)) continue;
      const double e = 0.98, mu = 0.092;
      Family f;
      f.test = test;
      f.e = e;
      f.mu = mu;
      f.setting = test == 4 ? "Al oxide, 3.9 m/s" : "Al oxide, v_n 5 m/s";
      f.x_name = "incident angle (deg)";
      f.xs = range(5, 85, 5);
      f.quick_xs = {10, 25, 45, 65, 85};
      const double theta_c = kDeg * std::atan(3.5 * mu * (1.0 + e));  // 32.5 deg (discs: 3 mu (1 + e), 28.7 deg)
      f.x_lo = theta_c - 6.0;
      f.x_hi = theta_c + 6.0;
      f.laws = kLawsAll;
      f.make = [test, e, mu](double theta, const std::string& law, int dim) {
        const double t = theta / kDeg;
        const double vn = test == 4 ? 3.9 * std::cos(t) : 5.0, vt = test == 4 ? 3.9 * std::sin(t) : 5.0 * std::tan(t);
        ImpactCase c = make_case(dim, true, kAlOxide, 2.5e-3, 0, -vn, 0);
        c.a.v[1] = vt;
        c.law = law_for(law, kAlOxide, c, e, mu, false);
        return c;
      };
      f.angle = slip_angle;
      f.quantities = {{"tangential velocity ratio v_t'/v_t", vt_ratio}, {"spin (rad/s)", spin_a}, {"rebound angle (deg)", rebound}};
      family(s, f);
    }
  }

  // tests 6-8: Al alloy spheres of 0.1 m at 0.2 m/s (each, towards the other, in 7-8), spinning at omega about z
  const double e68 = 0.5, mu68 = 0.4;
  for (int test : {6, 7, 8}) {
    if (!s.wanted(test)) continue;
    Family f;
    f.test = test;
    f.e = e68;
    f.mu = mu68;
    f.x_name = "initial spin (rad/s)";
    f.xs = {0.175, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 14.0, 17.5, 21.0};
    f.quick_xs = {1.0, 6.0, 14.0, 21.0};
    f.laws = kLaws3;
    f.setting = test == 6 ? "Al alloy on a plane" : test == 7 ? "two Al alloy spheres, same spin" : "Al alloy 0.1 m spinning, 0.05 m at rest";
    // the rigid-body transition in spin: 3.5 mu (1 + e) v_rel / R_slip
    const double w_c = test == 6 ? 3.5 * mu68 * (1 + e68) * 0.2 / 0.1 : test == 7 ? 3.5 * mu68 * (1 + e68) * 0.4 / 0.2 : 3.5 * mu68 * (1 + e68) * 0.4 / 0.1;
    f.x_lo = 0.5 * w_c;
    f.x_hi = 1.6 * w_c;
    f.make = [test, e68, mu68](double w, const std::string& law, int dim) {
      ImpactCase c = test == 6 ? make_case(dim, true, kAlAlloy, 0.1, 0, -0.2, 0)
                               : make_case(dim, false, kAlAlloy, 0.1, test == 7 ? 0.1 : 0.05, -0.2, 0.2);
      c.a.w[2] = w;
      if (test == 7) c.b.w[2] = w;
      c.law = law_for(law, kAlAlloy, c, e68, mu68, false);
      return c;
    };
    f.angle = slip_angle;
    f.quantities = {{"spin (rad/s)", spin_a}, {"tangential velocity (m/s)", vt_a}, {"rebound angle (deg)", rebound}};
    if (test == 8) f.quantities.push_back({"spin of the 0.05 m sphere (rad/s)", spin_b});
    family(s, f);
  }
  return s.rows;
}

namespace {
std::string csv_field(const std::string& s) { return s.find_first_of(",\"") == std::string::npos ? s : "\"" + s + "\""; }
std::string num(double v) { return std::isnan(v) ? std::string("nan") : fmt::format("{:.10g}", v); }
}  // namespace

std::string chung_ooi_csv(const std::vector<ChungOoiRow>& rows) {
  std::string out = "test,law,dim,setting,x_name,x,quantity,measured,reference,error,error_kind,tolerance,ok\n";
  for (const auto& r : rows)
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", r.test, r.law, r.dim, csv_field(r.setting), csv_field(r.x_name), num(r.x),
                       csv_field(r.quantity), num(r.measured), num(r.reference), num(r.error()), r.relative ? "relative" : "absolute",
                       num(r.tolerance), r.ok() ? 1 : 0);
  return out;
}

std::string chung_ooi_markdown(const std::vector<ChungOoiRow>& rows) {
  std::string out =
      "# Chung & Ooi (2011) benchmark tests, rollerdem\n\n"
      "Written by `rollerdem verify chung-ooi`. Every asserted row: tests 1-3 within 2 % of the analytic value, tests 4-8 "
      "within 2 % of the rigid-body gross-sliding solution where the contact slides throughout (from 5 % above the "
      "transition's slip), and each transition (the least input at which the contact point still slips at separation, by "
      "bisection) within 1 degree of the rigid-body one, as the incidence angle of the contact point's slip, atan(slip / v_n). Inputs: "
      "core/chung_ooi.cpp's header. chung_ooi.csv has every row, the sticking regime's (no closed form) included.\n\n"
      "| test | law | D | setting | input | quantity | measured | reference | error | tolerance | ok |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n";
  int failed = 0, asserted = 0;
  for (const auto& r : rows) {
    if (!r.asserted()) continue;
    ++asserted;
    failed += r.ok() ? 0 : 1;
    const std::string err = r.relative ? fmt::format("{:.3f} %", 100 * r.error()) : fmt::format("{:.3f} deg", r.error());
    const std::string tol = r.relative ? fmt::format("{:g} %", 100 * r.tolerance) : fmt::format("{:g} deg", r.tolerance);
    out += fmt::format("| {} | {} | {} | {} | {} | {} | {:.6g} | {:.6g} | {} | {} | {} |\n", r.test, r.law, r.dim, r.setting,
                       r.x_name == "-" ? std::string("-") : fmt::format("{} {:.4g}", r.x_name, r.x), r.quantity, r.measured, r.reference, err,
                       tol, r.ok() ? "yes" : "**no**");
  }
  out += "\nReported, not asserted (no closed form, or a damping map that is not meant to reproduce e):\n\n"
         "| test | law | D | setting | input | quantity | measured | rigid body / set |\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows)
    if (!r.asserted() && (r.test == 3))
      out += fmt::format("| {} | {} | {} | {} | {} {:.4g} | {} | {:.6g} | {:.6g} |\n", r.test, r.law, r.dim, r.setting, r.x_name, r.x, r.quantity,
                         r.measured, r.reference);
  out += fmt::format("\n{} of {} asserted rows within tolerance.\n", asserted - failed, asserted);
  return out;
}

}  // namespace rd
