#include "core/machine.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/roller.hpp"
#include "kernels/engine.hpp"

namespace rd {

double drum_frame_damping_ratio(const TwoDofParams& p) {
  return p.c_df / (2.0 * std::sqrt(p.k_df * p.m_d * p.m_f / (p.m_d + p.m_f)));
}

namespace {

struct Equilibrium {
  double x_d, x_f;
};
Equilibrium static_equilibrium(const TwoDofParams& p) {
  const double x_d = (p.m_d + p.m_f) * p.g / p.k_ds;
  return {x_d, p.frame_inertia ? x_d + p.m_f * p.g / p.k_df : x_d};
}

}  // namespace

std::vector<TwoDofSample> two_dof_reference(const TwoDofParams& p, double t_end, double h, int every) {
  const double w = 2.0 * M_PI * p.freq;
  // state y = (x_d, v_d, x_f, v_f), downward positive (seed 000 eq. 4-5)
  auto rhs = [&](double t, const double* y, double* dy) {
    const double exc = -p.f_max * std::sin(w * t);  // downward positive: the roller's upward F sin(wt)
    const double soil = p.k_ds * y[0] + p.c_ds * y[1];
    if (p.frame_inertia) {
      const double bond = p.k_df * (y[0] - y[2]) + p.c_df * (y[1] - y[3]);
      dy[1] = (exc + p.m_d * p.g - soil - bond) / p.m_d;
      dy[3] = (p.m_f * p.g + bond) / p.m_f;
    } else {
      dy[1] = (exc + (p.m_d + p.m_f) * p.g - soil) / p.m_d;
      dy[3] = 0.0;
    }
    dy[0] = y[1];
    dy[2] = p.frame_inertia ? y[3] : y[1];
  };
  const Equilibrium e = static_equilibrium(p);
  double y[4] = {e.x_d, 0.0, e.x_f, 0.0};
  std::vector<TwoDofSample> out;
  const long long n = std::llround(t_end / h);
  auto sample = [&](double t) { out.push_back({t, y[0], y[1], y[2], y[3], p.k_ds * y[0] + p.c_ds * y[1]}); };
  sample(0.0);
  for (long long s = 0; s < n; ++s) {
    const double t = s * h;
    double k1[4], k2[4], k3[4], k4[4], tmp[4];
    rhs(t, y, k1);
    for (int i = 0; i < 4; ++i) tmp[i] = y[i] + 0.5 * h * k1[i];
    rhs(t + 0.5 * h, tmp, k2);
    for (int i = 0; i < 4; ++i) tmp[i] = y[i] + 0.5 * h * k2[i];
    rhs(t + 0.5 * h, tmp, k3);
    for (int i = 0; i < 4; ++i) tmp[i] = y[i] + h * k3[i];
    rhs(t + h, tmp, k4);
    for (int i = 0; i < 4; ++i) y[i] += h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    if ((s + 1) % every == 0) sample((s + 1) * h);
  }
  return out;
}

DemRollerResult two_dof_machine(const TwoDofParams& p, double t_end, double dt, int every) {
  const double R = 0.75;  // drum radius (m); it does not enter the vertical dynamics
  RollerSpec rs;
  rs.shape = RollerSpec::Shape::drum;
  rs.radius = R;
  rs.mass = p.m_d;
  rs.frame_mass = p.m_f;
  rs.frame_inertia = p.frame_inertia;
  rs.k_df = p.k_df;
  rs.c_df = p.c_df;
  rs.force_amplitude = p.f_max;
  rs.frequency = p.freq;
  // in place at x = 0, vibrating from t = 0: the whole run is the schedule's settling time, excitation on
  rs.x_start = rs.x_end = 0.0;
  rs.settle_time = 2.0 * t_end + 1.0;
  rs.vibrate_while_settling = true;
  rs.start_height = R - static_equilibrium(p).x_d;
  rs.overlap_tolerance = R;
  SupportSpec soil;
  soil.x_min = -1.0;
  soil.x_max = 1.0;
  soil.height = 0.0;
  soil.stiffness = p.k_ds;
  soil.damping_ratio = p.c_ds / (2.0 * std::sqrt(p.k_ds * p.m_d));  // the support's dashpot acts on the drum's mass
  soil.friction = 0.0;
  rs.supports = {soil};

  EngineConfig ec;  // no particles: the drum is the engine's only wall
  ec.dim = 2;
  ec.domain_lo = {-2.0, -2.0, 0.0};
  ec.domain_hi = {2.0, 2.0, 0.0};
  ec.gravity = {0.0, -p.g, 0.0};
  ec.dt = dt;
  ec.skin = 1e-3;
  ec.nmat = 1;
  ec.table = {ContactParams{}};
  ec.density = {1.0};
  ec.space = "serial";  // nothing to spread over threads
  WallSpec drum;
  drum.type = WallSpec::Type::drum;
  drum.radius = R;
  drum.point = {0.0, 1.5, 0.0};
  ec.walls = {drum};
  rs.wall = 0;
  auto engine = make_engine(ec, needs_of(ec));
  engine->set_particles(ParticleInput{});
  Roller roller(rs, 2, p.g);
  roller.place(*engine, "verify two-dof");

  const double s0 = R;  // the roller's drum-frame rest offset (Roller::place)
  DemRollerResult res;
  auto sample = [&] {
    const RollerRecord& m = roller.record();
    const double x_d = R - m.z;
    res.samples.push_back({m.t, x_d, -m.vz, p.frame_inertia ? R + s0 - m.z_frame : x_d, p.frame_inertia ? -m.v_frame : -m.vz, m.f_support_z});
  };
  const RollerRecord start = roller.record();
  sample();
  const long long n = std::llround(t_end / dt);
  for (long long s = 0; s < n; ++s) {  // the run loop's lockstep (Simulation::steps)
    engine->step_begin();
    roller.pre_force(*engine);
    engine->step_forces();
    roller.post_force(*engine);
    engine->step_end();
    if ((s + 1) % every == 0) sample();
  }
  const RollerRecord& end = roller.record();
  res.excitation_work = end.work_excitation;
  res.gravity_work = end.work_gravity;
  res.dissipated = end.coupling_dissipated + end.support_dissipated;
  res.kinetic = end.kinetic;
  res.elastic = end.coupling_energy + end.support_energy - (start.coupling_energy + start.support_energy);
  return res;
}

TwoDofError two_dof_error(const std::vector<TwoDofSample>& ref, const std::vector<TwoDofSample>& dem, double t0, double t1) {
  if (ref.size() != dem.size()) throw std::runtime_error("two_dof_error: the series must have the same sampling");
  TwoDofError e;
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300}, dmax[3] = {0, 0, 0};
  for (std::size_t k = 0; k < ref.size(); ++k) {
    if (ref[k].t < t0 - 1e-12 || ref[k].t > t1 + 1e-12) continue;
    const double r[3] = {ref[k].x_d, ref[k].x_f, ref[k].f_c}, d[3] = {dem[k].x_d, dem[k].x_f, dem[k].f_c};
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min(lo[c], r[c]);
      hi[c] = std::max(hi[c], r[c]);
      dmax[c] = std::max(dmax[c], std::fabs(r[c] - d[c]));
    }
  }
  e.drum = dmax[0] / (hi[0] - lo[0]);
  e.frame = dmax[1] / (hi[1] - lo[1]);
  e.force = dmax[2] / (hi[2] - lo[2]);
  return e;
}

AmplitudePhase compare_harmonic(const std::vector<TwoDofSample>& ref, const std::vector<TwoDofSample>& dem, double freq, double t0, double t1,
                                int which) {
  // least squares y = a + b sin(wt) + c cos(wt)
  auto fit = [&](const std::vector<TwoDofSample>& s, double& amp, double& ph) {
    const double w = 2.0 * M_PI * freq;
    double A[3][3] = {{0}}, B[3] = {0};
    for (const auto& q : s) {
      if (q.t < t0 || q.t > t1) continue;
      const double y = which == 0 ? q.x_d : (which == 1 ? q.x_f : q.f_c);
      const double basis[3] = {1.0, std::sin(w * q.t), std::cos(w * q.t)};
      for (int i = 0; i < 3; ++i) {
        B[i] += basis[i] * y;
        for (int j = 0; j < 3; ++j) A[i][j] += basis[i] * basis[j];
      }
    }
    // Gaussian elimination (3x3, well conditioned over whole periods)
    for (int i = 0; i < 3; ++i)
      for (int r = i + 1; r < 3; ++r) {
        const double m = A[r][i] / A[i][i];
        for (int c = i; c < 3; ++c) A[r][c] -= m * A[i][c];
        B[r] -= m * B[i];
      }
    double x[3];
    for (int i = 2; i >= 0; --i) {
      double v = B[i];
      for (int c = i + 1; c < 3; ++c) v -= A[i][c] * x[c];
      x[i] = v / A[i][i];
    }
    amp = std::hypot(x[1], x[2]);
    ph = std::atan2(x[2], x[1]);
  };
  double ar, pr, ad, pd;
  fit(ref, ar, pr);
  fit(dem, ad, pd);
  double dp = pd - pr;
  while (dp > M_PI) dp -= 2 * M_PI;
  while (dp < -M_PI) dp += 2 * M_PI;
  return {ad / ar, dp};
}

}  // namespace rd
