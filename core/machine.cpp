#include "core/machine.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "kernels/contact/contact.hpp"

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
    const double exc = p.f_max * std::sin(w * t);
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

DemRollerResult two_dof_dem(const TwoDofParams& p, double t_end, double dt, int every) {
  using F = Features<false, false, false, false>;
  const double R = 0.75, s0 = 1.0;  // drum radius and drum-frame rest offset (m); neither enters the dynamics
  const double w = 2.0 * M_PI * p.freq;
  // Soil: a plane wall at z = 0 with a linear spring-dashpot contact, tension allowed (mode 0).
  ContactParams soil;
  soil.kn = p.k_ds;
  soil.beta_n = p.c_ds / (2.0 * std::sqrt(p.m_d * p.k_ds));  // m_c = m_d against a wall
  // Drum-frame: linear contact bond, k_n = k_df, beta_n from seed 000 eq. 7 (corrected).
  ContactParams bond;
  bond.kn = p.k_df;
  bond.beta_n = drum_frame_damping_ratio(p);
  const double m_c_bond = p.m_d * p.m_f / (p.m_d + p.m_f);

  const Equilibrium e = static_equilibrium(p);
  double zd = R - e.x_d, vd = 0.0;
  double zf = R + s0 - e.x_f, vf = 0.0;
  DemRollerResult res;
  double loss_soil = 0.0, loss_bond = 0.0;
  double fd = 0.0, ff = 0.0, fc = 0.0;  // net vertical forces on drum and frame, soil force (up)
  double e_soil = 0.0, e_bond = 0.0;
  // Forces at time t with velocities v (the half-step velocities inside the loop).
  auto forces = [&](double t, double ddt) {
    contact::Geometry<2> g;
    g.n = Vec<2>{{0.0, -1.0}};
    g.overlap = R - zd;
    g.r_i = R;
    g.r_j = 0.0;
    g.m_c = p.m_d;
    g.vrel = Vec<2>{{0.0, -vd}};
    g.wrel = Vec<1>::zero();
    contact::History<2> h{Vec<2>::zero(), Vec<1>::zero()};
    double soil_force = 0.0;
    e_soil = 0.0;
    if (g.overlap > 0.0) {
      const auto r = contact::evaluate<2, F>(soil, g, h, 1.0, ddt);
      soil_force = r.f_i[1];
      e_soil = r.energy;
      loss_soil += r.loss_normal;
    }
    const double exc = -p.f_max * std::sin(w * t);  // downward in seed 000's convention
    fc = soil_force;
    fd = -p.m_d * p.g + exc + soil_force;
    ff = 0.0;
    if (p.frame_inertia) {
      const double overlap = s0 - (zf - zd), rate = -(vf - vd);
      const auto n = contact::linear_normal(bond, bond.kn, m_c_bond, overlap, rate);  // force pushing the frame up
      fd -= n.f_total;
      ff = -p.m_f * p.g + n.f_total;
      e_bond = n.energy;
      loss_bond += (n.f_total - n.f_elastic) * rate * ddt;
    } else {
      fd -= p.m_f * p.g;  // frame weight as a static load
    }
    return exc;
  };
  double exc_old = forces(0.0, 0.0);
  const double e0 = e_soil + e_bond;
  auto sample = [&](double t) {
    res.samples.push_back({t, R - zd, -vd, p.frame_inertia ? R + s0 - zf : R - zd, p.frame_inertia ? -vf : -vd, fc});
  };
  const double zd0 = zd, zf0 = zf;
  double vd_full = 0.0, vf_full = 0.0;
  sample(0.0);
  const long long n = std::llround(t_end / dt);
  for (long long s = 0; s < n; ++s) {
    vd += 0.5 * dt * fd / p.m_d;
    vf += 0.5 * dt * ff / p.m_f;
    const double dz = dt * vd;
    zd += dz;
    if (p.frame_inertia) zf += dt * vf;
    const double t = (s + 1) * dt;
    const double exc = forces(t, dt);
    res.excitation_work += 0.5 * (exc_old + exc) * dz;
    exc_old = exc;
    vd += 0.5 * dt * fd / p.m_d;
    vf += 0.5 * dt * ff / p.m_f;
    vd_full = vd;
    vf_full = vf;
    if ((s + 1) % every == 0) sample(t);
  }
  res.gravity_work = -p.m_d * p.g * (zd - zd0) - (p.frame_inertia ? p.m_f * p.g * (zf - zf0) : p.m_f * p.g * (zd - zd0));
  res.dissipated = loss_soil + loss_bond;
  res.kinetic = 0.5 * p.m_d * vd_full * vd_full + (p.frame_inertia ? 0.5 * p.m_f * vf_full * vf_full : 0.0);
  res.elastic = e_soil + e_bond - e0;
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
