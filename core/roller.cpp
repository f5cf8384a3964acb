#include "core/roller.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace rd {

double RollerSpec::excitation_amplitude() const {
  if (eccentric_moment > 0.0) return eccentric_moment * std::pow(2.0 * M_PI * frequency, 2);
  return force_amplitude;
}

namespace {
// End of the legs (static rolling or vibrating), relative to the start of the roller phase.
double legs_end(const RollerSpec& r) {
  if (r.operating_time > 0.0) return r.settle_time + r.operating_time;
  return r.settle_time + r.passes * std::fabs(r.x_end - r.x_start) / r.velocity;
}
// Where the drum is when the legs end.
double x_after_legs(const RollerSpec& r) {
  const double len = std::fabs(r.x_end - r.x_start);
  if (len == 0.0) return r.x_start;
  const double travelled = (legs_end(r) - r.settle_time) * r.velocity;
  const int leg = static_cast<int>(std::floor(travelled / len + 1e-12));
  const double in_leg = travelled - leg * len;
  const bool back = r.roundtrip && (leg % 2 == 1);
  const double from = back ? r.x_end : r.x_start, to = back ? r.x_start : r.x_end;
  return from + (to - from) * (in_leg / len);
}
}  // namespace

double RollerSpec::schedule_end() const {
  if (vibration_time <= 0.0) return legs_end(*this);
  return legs_end(*this) + std::fabs(vibration_x - x_after_legs(*this)) / velocity + vibration_time;
}

Roller::Roller(const RollerSpec& spec, int dim, double gravity) : spec_(spec), dim_(dim), g_(gravity) {
  inertia_ = 0.5 * spec_.mass * spec_.radius * spec_.radius;  // solid disc / cylinder
}

double Roller::excitation(double t) const {
  const double tau = t - t0_;
  if (!schedule(tau).vibrating || spec_.frequency <= 0.0) return 0.0;
  double t_on = spec_.vibrate_while_settling ? tau : tau - spec_.settle_time;
  if (spec_.vibration_time > 0.0) t_on = tau - (spec_.schedule_end() - spec_.vibration_time);
  const double ramp = spec_.ramp_time > 0.0 ? std::min(1.0, t_on / spec_.ramp_time) : 1.0;
  return ramp * spec_.excitation_amplitude() * std::sin(2.0 * M_PI * spec_.frequency * t_on);
}

Roller::SchedulePoint Roller::schedule(double tau) const {
  const RollerSpec& r = spec_;
  SchedulePoint p{r.x_start, 0.0, 0, r.vibrate_while_settling && r.vibration_time <= 0.0};
  const double len = std::fabs(r.x_end - r.x_start);
  const double t_legs = legs_end(r);
  if (tau <= r.settle_time) return p;
  if (tau < t_legs && len > 0.0) {
    const double travelled = (tau - r.settle_time) * r.velocity;
    const int leg = static_cast<int>(std::floor(travelled / len));
    const double in_leg = travelled - leg * len;
    const bool back = r.roundtrip && (leg % 2 == 1);
    const double from = back ? r.x_end : r.x_start, to = back ? r.x_start : r.x_end;
    const double dir = to >= from ? 1.0 : -1.0;
    return {from + dir * in_leg, dir * r.velocity, leg, r.vibration_time <= 0.0};
  }
  const double xl = x_after_legs(r);
  const int legs = len > 0.0 ? static_cast<int>(std::floor((t_legs - r.settle_time) * r.velocity / len + 1e-9)) : 0;
  if (r.vibration_time <= 0.0) return {xl, 0.0, legs, false};
  // single point: roll statically to vibration_x, then vibrate in place
  const double t_move = std::fabs(r.vibration_x - xl) / r.velocity;
  const double dir = r.vibration_x >= xl ? 1.0 : -1.0;
  if (tau < t_legs + t_move) return {xl + dir * r.velocity * (tau - t_legs), dir * r.velocity, legs, false};
  return {r.vibration_x, 0.0, legs, tau < r.schedule_end()};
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
  const SchedulePoint sp = schedule(t - t0_);
  x_ = sp.x;
  vx_ = sp.vx;
  rec_.pass = sp.pass;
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
