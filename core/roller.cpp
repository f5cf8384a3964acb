#include "core/roller.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace rd {

double RollerSpec::excitation_amplitude() const {
  if (eccentric_moment > 0.0) return eccentric_moment * std::pow(2.0 * M_PI * frequency, 2);
  return force_amplitude;
}

double RollerSpec::schedule_end() const {
  if (operating_time > 0.0) return settle_time + operating_time;
  return settle_time + passes * std::fabs(x_end - x_start) / velocity;
}

Roller::Roller(const RollerSpec& spec, int dim, double gravity) : spec_(spec), dim_(dim), g_(gravity) {
  inertia_ = 0.5 * spec_.mass * spec_.radius * spec_.radius;  // solid disc / cylinder
}

double Roller::excitation(double t) const {
  const double tau = t - t0_;
  const bool on = spec_.vibrate_while_settling || tau >= spec_.settle_time;
  if (!on || spec_.frequency <= 0.0) return 0.0;
  const double t_on = spec_.vibrate_while_settling ? tau : tau - spec_.settle_time;
  const double ramp = spec_.ramp_time > 0.0 ? std::min(1.0, t_on / spec_.ramp_time) : 1.0;
  return ramp * spec_.excitation_amplitude() * std::sin(2.0 * M_PI * spec_.frequency * t_on);
}

void Roller::horizontal(double t, double& x, double& vx, int& pass) const {
  const double tau = t - t0_ - spec_.settle_time;
  const double len = std::fabs(spec_.x_end - spec_.x_start);
  const double dir0 = spec_.x_end >= spec_.x_start ? 1.0 : -1.0;
  const double leg_time = len / spec_.velocity;
  const double end = spec_.schedule_end() - spec_.settle_time;
  pass = 0;
  if (tau <= 0.0 || !(leg_time > 0.0)) {
    x = spec_.x_start;
    vx = 0.0;
    return;
  }
  const double tt = std::min(tau, end);
  const int leg = static_cast<int>(std::floor(tt / leg_time));
  const double in_leg = tt - leg * leg_time;
  const bool back = spec_.roundtrip && (leg % 2 == 1);
  const double from = back ? spec_.x_end : spec_.x_start;
  const double dir = back ? -dir0 : dir0;
  x = from + dir * spec_.velocity * in_leg;
  vx = tau < end ? dir * spec_.velocity : 0.0;
  pass = std::min(leg, static_cast<int>(std::floor(end / leg_time + 1e-9)));
}

void Roller::place(IEngine& e, const std::string& scene_path) {
  dt_ = e.config().dt;
  t0_ = e.time();
  const double rest = e.drum_rest_height(spec_.x_start, spec_.lane_y, spec_.radius, spec_.half_width);
  if (spec_.start_height >= 0.0) {
    if (std::isfinite(rest) && spec_.start_height < rest - spec_.overlap_tolerance)
      throw std::runtime_error(fmt::format(
          "{}: key 'roller.start_height' = {:g} m: the drum would overlap the bed by {:.4g} m, more than roller.overlap_tolerance = {:g} m "
          "(lowest height without overlap: {:.6g} m)",
          scene_path, spec_.start_height, rest - spec_.start_height, spec_.overlap_tolerance, rest));
    z_ = spec_.start_height;
  } else {
    if (!std::isfinite(rest))
      throw std::runtime_error(fmt::format("{}: key 'roller.x_start' = {:g} m: no particle lies under the drum to rest it on", scene_path,
                                           spec_.x_start));
    z_ = rest;
  }
  z_place_ = z_;
  x_ = spec_.x_start;
  vx_ = vz_ = omega_ = 0.0;
  // frame above the drum with the coupling spring at its static compression
  s0_ = spec_.radius;
  const bool frame = spec_.frame_mass > 0.0 && spec_.frame_inertia;
  zf_ = frame ? z_ + s0_ - spec_.frame_mass * g_ / spec_.k_df : 0.0;
  vf_ = 0.0;
  std::array<double, 3> pos{x_, 0, 0}, vel{0, 0, 0}, om{0, 0, 0};
  if (dim_ == 3) pos[1] = spec_.lane_y;
  pos[dim_ - 1] = z_;
  e.set_wall_state(spec_.wall, pos, vel, om);
  rec_ = RollerRecord{};
  forces(e.time(), {0, 0, 0, 0, 0, 0});
  rec_.z = z_;
  rec_.z_frame = zf_;
  rec_.x = x_;
  rec_.t = e.time();
}

void Roller::forces(double t, const std::array<double, 6>& load) {
  exc_ = excitation(t);
  const int vert = dim_ - 1;
  fpx_ = load[0];
  const double fpz = load[vert];
  fz_ = -spec_.mass * g_ + exc_ + fpz;
  ff_ = 0.0;
  rec_.coupling_energy = 0.0;
  if (spec_.frame_mass > 0.0) {
    if (spec_.frame_inertia) {
      // linear contact bond: force, no moment; compression s0 - (zf - z)
      const double comp = s0_ - (zf_ - z_), rate = -(vf_ - vz_);
      const double bond = spec_.k_df * comp + spec_.c_df * rate;
      fz_ -= bond;
      ff_ = -spec_.frame_mass * g_ + bond;
      rec_.coupling_energy = 0.5 * spec_.k_df * comp * comp;
      rec_.coupling_dissipated += spec_.c_df * rate * rate * dt_;
    } else {
      fz_ -= spec_.frame_mass * g_;
    }
  }
  // torque about the drum axis: z component in 2D (index 5), y in 3D (index 4)
  torque_ = dim_ == 2 ? load[5] : load[4];
  rec_.f_contact_x = fpx_;
  rec_.f_contact_z = fpz;
  rec_.torque = torque_;
  rec_.excitation = exc_;
}

void Roller::pre_force(IEngine& e) {
  const double t = e.time();  // already advanced by step_begin
  const double z_old = z_, zf_old = zf_, x_old = x_;
  vz_ += 0.5 * dt_ * fz_ / spec_.mass;
  z_ += dt_ * vz_;
  const bool frame = spec_.frame_mass > 0.0 && spec_.frame_inertia;
  if (frame) {
    vf_ += 0.5 * dt_ * ff_ / spec_.frame_mass;
    zf_ += dt_ * vf_;
  }
  int pass;
  horizontal(t, x_, vx_, pass);
  rec_.pass = pass;
  if (spec_.rotation_free) omega_ += 0.5 * dt_ * torque_ / inertia_;
  else omega_ = (dim_ == 2 ? -1.0 : 1.0) * vx_ / spec_.radius;  // rolling without slip along +x
  // work of the previous forces over this step's displacement (first half of the trapezoid)
  const double dz = z_ - z_old, dx = x_ - x_old;
  rec_.work_excitation += 0.5 * exc_ * dz;
  rec_.work_drive += -0.5 * fpx_ * dx + (spec_.rotation_free ? 0.0 : -0.5 * torque_ * omega_ * dt_);
  rec_.work_gravity += -spec_.mass * g_ * dz - (frame ? spec_.frame_mass * g_ * (zf_ - zf_old) : spec_.frame_mass * g_ * dz);
  last_dz_ = dz;
  last_dx_ = dx;
  std::array<double, 3> pos{x_, 0, 0}, vel{vx_, 0, 0}, om{0, 0, 0};
  if (dim_ == 3) pos[1] = spec_.lane_y;
  pos[dim_ - 1] = z_;
  vel[dim_ - 1] = vz_;
  om[dim_ == 2 ? 2 : 1] = omega_;
  e.set_wall_state(spec_.wall, pos, vel, om);
}

void Roller::post_force(IEngine& e) {
  forces(e.time(), e.wall_load(spec_.wall));
  rec_.work_excitation += 0.5 * exc_ * last_dz_;
  rec_.work_drive += -0.5 * fpx_ * last_dx_ + (spec_.rotation_free ? 0.0 : -0.5 * torque_ * omega_ * dt_);
  const double vz_half = vz_;
  vz_ += 0.5 * dt_ * fz_ / spec_.mass;
  const bool frame = spec_.frame_mass > 0.0 && spec_.frame_inertia;
  if (frame) vf_ += 0.5 * dt_ * ff_ / spec_.frame_mass;
  if (spec_.rotation_free) omega_ += 0.5 * dt_ * torque_ / inertia_;
  rec_.t = e.time();
  rec_.x = x_;
  rec_.z = z_;
  rec_.az = (vz_ - vz_half) * 2.0 / dt_;
  rec_.vz = vz_;
  rec_.z_frame = zf_;
  rec_.v_frame = vf_;
  rec_.omega = omega_;
  rec_.sinkage = z_place_ - z_;
  rec_.kinetic = 0.5 * spec_.mass * vz_ * vz_ + (frame ? 0.5 * spec_.frame_mass * vf_ * vf_ : 0.0) +
                 (spec_.rotation_free ? 0.5 * inertia_ * omega_ * omega_ : 0.0);
}

}  // namespace rd
