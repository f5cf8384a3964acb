#include "core/roller.hpp"

#include <cstring>
#include <type_traits>

#include "kernels/shape.hpp"

#include <fmt/format.h>

#include <algorithm>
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
  int leg = static_cast<int>(std::floor(travelled / len + 1e-12));
  double in_leg = travelled - leg * len;
  if (leg > 0 && in_leg <= 1e-12 * len) {  // the end of the last leg, not the start of one more (one-way legs: x_end)
    --leg;
    in_leg = len;
  }
  const bool back = r.roundtrip && (leg % 2 == 1);
  const double from = back ? r.x_end : r.x_start, to = back ? r.x_start : r.x_end;
  return from + (to - from) * (in_leg / len);
}
}  // namespace

std::vector<double> RollerSpec::core_vertices() const {
  if (shape == Shape::drum) return {0.0, 0.0};
  const double inr = 0.5 * size - radius;  // core inradius
  const double circ = inr / std::cos(M_PI / sides);
  std::vector<double> v;
  for (int k = 0; k < sides; ++k) {
    const double phi = -0.5 * M_PI + M_PI / sides + 2.0 * M_PI * k / sides;  // a face down at angle 0
    v.push_back(circ * std::cos(phi));
    v.push_back(circ * std::sin(phi));
  }
  return v;
}

double RollerSpec::reach() const {
  if (shape == Shape::drum) return radius;
  return (0.5 * size - radius) / std::cos(M_PI / sides) + radius;
}

double RollerSpec::shape_inertia() const {
  if (inertia > 0.0) return inertia;
  if (shape == Shape::drum) return 0.5 * mass * radius * radius;  // solid disc / cylinder
  // uniform rounded polygon: second moment of area by midpoint quadrature on a fine grid (once, at set-up)
  const std::vector<double> v = core_vertices();
  const double L = reach();
  const int n = 800;
  const double h = 2.0 * L / n;
  double area = 0.0, moment = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double u = -L + (i + 0.5) * h, w = -L + (j + 0.5) * h;
      double d, nu, nw;
      convex_distance(v.data(), sides, u, w, d, nu, nw);
      if (d - radius > 0.0) continue;
      area += h * h;
      moment += h * h * (u * u + w * w);
    }
  return mass * moment / area;
}

double RollerSpec::schedule_end() const {
  if (vibration_time <= 0.0) return legs_end(*this);
  return legs_end(*this) + std::fabs(vibration_x - x_after_legs(*this)) / velocity + vibration_time;
}

Roller::Roller(const RollerSpec& spec, int dim, double gravity) : spec_(spec) {
  const std::vector<double> core = spec_.core_vertices();
  if (core.size() > 2 * static_cast<std::size_t>(kMaxBodyVertices) || spec_.supports.size() > static_cast<std::size_t>(kMaxSupports))
    throw std::runtime_error(fmt::format("roller: at most {} sides and {} [[roller.support]] blocks", kMaxBodyVertices, kMaxSupports));
  p_.dim = dim;
  p_.wall = spec_.wall;
  p_.ncore = static_cast<int>(core.size() / 2);
  for (std::size_t k = 0; k < core.size(); ++k) p_.core[k] = core[k];
  p_.nsup = static_cast<int>(spec_.supports.size());
  p_.frame_inertia = spec_.frame_inertia;
  p_.rotation_free = spec_.rotation_free;
  p_.mass = spec_.mass;
  p_.frame_mass = spec_.frame_mass;
  p_.inertia = spec_.shape_inertia();
  p_.k_df = spec_.k_df;
  p_.c_df = spec_.c_df;
  p_.radius = spec_.radius;
  p_.reach = spec_.reach();
  p_.g = gravity;
  p_.lane_y = spec_.lane_y;
}

double Roller::rest_on_support(double x) const {
  const SupportDev* under = nullptr;
  for (int k = 0; k < p_.nsup; ++k)
    if (x >= p_.sup[k].x_min && x <= p_.sup[k].x_max) under = &p_.sup[k];
  if (!under) return std::nan("");
  const double sg = p_.dim == 2 ? 1.0 : -1.0;
  double low = 1e300;
  for (int k = 0; k < p_.ncore; ++k) low = std::min(low, sg * std::sin(s_.angle) * p_.core[2 * k] + std::cos(s_.angle) * p_.core[2 * k + 1]);
  return under->height - low + spec_.radius;
}

// A one-way schedule jumps back to x_start between passes: the machine is set down there at rest (a drum on the
// bed, a module at its start angle on the support), as an operator would. Over the jump only the operator and
// gravity work: the operator's work (work_reposition) is the change of potential energy, which gravity's work
// takes back, less the kinetic energy it takes away, counted from the state at the start of this step (z_old,
// zf_old, kinetic). The excitation and the particles do no work over it. The energy stored in the machine's
// contacts with the bed vanishes with them: reposition_released.
void Roller::reposition(IEngine& e, double z_old, double zf_old) {
  const bool frame = machine_frame(p_);
  double z_new = s_.z;
  if (spec_.shape == RollerSpec::Shape::polygon) {
    s_.angle = spec_.start_angle;
    const double h = rest_on_support(s_.x);
    if (std::isfinite(h)) z_new = h;
  } else {
    const double h = e.rest_height(spec_.wall, s_.x, spec_.lane_y);
    if (std::isfinite(h)) z_new = h;
  }
  RollerRecord& rec = s_.rec;
  rec.reposition_released += e.wall_stored_energy(spec_.wall);  // before the jump: the last evaluation's contacts
  const double dz = z_new - s_.z;
  s_.z = z_new;
  if (frame) s_.zf += dz;
  s_.vz = s_.vf = 0.0;
  if (spec_.rotation_free) s_.omega = 0.0;
  const double potential = spec_.mass * p_.g * (s_.z - z_old) + spec_.frame_mass * p_.g * (frame ? s_.zf - zf_old : s_.z - z_old);
  // the supports' springs are released with the jump (set down without penetration): their energy goes too
  rec.work_reposition += potential - rec.kinetic - rec.support_energy;
}

// The wall where the host's state has it, and the engine's copy of the machine the host's (after a host edit).
void Roller::push_state(IEngine& e) {
  std::array<double, 3> pos{}, vel{}, om{};
  machine_pose(p_, s_, pos.data(), vel.data(), om.data());
  e.set_wall_state(spec_.wall, pos, vel, om, s_.angle);
  e.machine_set(p_, s_);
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
  p_.dt = e.config().dt;
  t0_ = e.time();
  e.set_reference();
  // the supports as the machine sees them (p_.sup, the one copy saved with the state): a height from the surface
  // is resolved here, the scene's spec is left as written
  for (std::size_t k = 0; k < spec_.supports.size(); ++k) {
    const SupportSpec& sp = spec_.supports[k];
    double height = sp.height;
    if (sp.height_from_surface) {
      Box all;
      all.lo = e.config().domain_lo;
      all.hi = e.config().domain_hi;
      height = e.box_stats({all})[0].top;
    }
    p_.sup[k] = SupportDev{sp.x_min, sp.x_max, height, sp.stiffness, sp.damping_ratio, sp.friction};
  }
  s_.x = spec_.x_start;
  s_.vx = s_.vz = s_.omega = 0.0;
  s_.angle = spec_.start_angle;
  if (spec_.shape == RollerSpec::Shape::polygon) {
    const double on_support = rest_on_support(s_.x);
    if (spec_.start_height >= 0.0) {
      s_.z = spec_.start_height;
    } else if (std::isfinite(on_support)) {
      s_.z = on_support;
    } else {
      throw std::runtime_error(fmt::format("{}: key 'roller.start_height': a polygon roller needs roller.start_height or a [[roller.support]] "
                                           "under roller.x_start = {:g} m",
                                           scene_path, spec_.x_start));
    }
    push_state(e);
    const double ov = e.wall_max_overlap(spec_.wall);
    if (ov > spec_.overlap_tolerance)
      throw std::runtime_error(fmt::format("{}: key 'roller.{}' = {:g} m: the module would overlap the bed by {:.4g} m, more than "
                                           "roller.overlap_tolerance = {:g} m",
                                           scene_path, spec_.start_height >= 0.0 ? "start_height" : "x_start",
                                           spec_.start_height >= 0.0 ? spec_.start_height : spec_.x_start, ov, spec_.overlap_tolerance));
  } else {
    const double rest = e.rest_height(spec_.wall, spec_.x_start, spec_.lane_y);
    if (spec_.start_height >= 0.0) {
      if (std::isfinite(rest) && spec_.start_height < rest - spec_.overlap_tolerance)
        throw std::runtime_error(fmt::format(
            "{}: key 'roller.start_height' = {:g} m: the drum would overlap the bed by {:.4g} m, more than roller.overlap_tolerance = {:g} m "
            "(lowest height without overlap: {:.6g} m)",
            scene_path, spec_.start_height, rest - spec_.start_height, spec_.overlap_tolerance, rest));
      s_.z = spec_.start_height;
    } else {
      if (!std::isfinite(rest))
        throw std::runtime_error(fmt::format("{}: key 'roller.x_start' = {:g} m: no particle lies under the drum to rest it on", scene_path,
                                             spec_.x_start));
      s_.z = rest;
    }
  }
  p_.z_place = s_.z;
  // frame above the drum with the coupling spring at its static compression
  p_.s0 = spec_.radius;
  s_.zf = machine_frame(p_) ? s_.z + p_.s0 - spec_.frame_mass * p_.g / spec_.k_df : 0.0;
  s_.vf = 0.0;
  s_.rec = RollerRecord{};
  const double no_load[6] = {0, 0, 0, 0, 0, 0};
  machine_forces(p_, s_, excitation(e.time()), no_load);
  s_.rec.z = s_.z;
  s_.rec.z_frame = s_.zf;
  s_.rec.x = s_.x;
  s_.rec.angle = s_.angle;
  s_.rec.t = e.time();
  push_state(e);
}

void Roller::pre_force(IEngine& e) {
  const SchedulePoint sp = schedule(e.time() - t0_);  // the time already advanced by step_begin
  const bool jump = std::fabs(sp.x - s_.x) > 2.0 * spec_.velocity * p_.dt;
  if (!jump) {
    e.machine_pre(p_, s_, sp.x, sp.vx, sp.pass);
    return;
  }
  const MachineOld o = machine_pre_kick(p_, s_);
  machine_pre_place(p_, s_, o, sp.x, sp.vx, sp.pass, true);
  reposition(e, o.z, o.zf);
  machine_pre_finish(p_, s_, o, true);
  push_state(e);
}

void Roller::post_force(IEngine& e) { e.machine_post(p_, s_, excitation(e.time()), schedule(e.time() - t0_).vibrating); }

}  // namespace rd

namespace rd {

namespace {
constexpr std::size_t kRecordWords = (sizeof(RollerRecord) + sizeof(double) - 1) / sizeof(double);
}  // namespace

// The dynamic members, in a fixed order (RollerRecord is plain data, stored bytewise after them).
template <class Fn> void Roller::visit_state(Fn&& fn) {
  for (double* p : {&p_.dt, &t0_, &s_.z, &s_.vz, &s_.fz, &s_.zf, &s_.vf, &s_.ff, &s_.omega, &s_.torque, &p_.inertia, &s_.x, &s_.vx,
                    &p_.z_place, &p_.s0, &s_.angle, &s_.fsx, &s_.fsz, &s_.tsup, &s_.exc, &s_.fpx, &s_.last_dz, &s_.last_dx,
                    &s_.last_dt_work, &s_.coupling_damper, &s_.sup_dz, &s_.sup_dx, &s_.sup_dt})
    fn(*p);
  for (int k = 0; k < p_.nsup; ++k) fn(p_.sup[k].height);
}

std::vector<double> Roller::state() const {
  std::vector<double> s;
  const_cast<Roller&>(*this).visit_state([&](double& v) { s.push_back(v); });
  const std::size_t head = s.size();
  s.resize(head + kRecordWords, 0.0);
  std::memcpy(s.data() + head, &s_.rec, sizeof(RollerRecord));
  return s;
}

void Roller::set_state(const std::vector<double>& s, IEngine& e) {
  std::size_t k = 0;
  visit_state([&](double&) { ++k; });
  if (s.size() != k + kRecordWords)
    throw std::runtime_error(fmt::format("roller: the saved machine state has {} numbers, this build's has {}: it was saved by a build whose machine "
                                         "state differs; run the case again from its specimen",
                                         s.size(), k + kRecordWords));
  k = 0;
  visit_state([&](double& v) { v = s[k++]; });
  static_assert(std::is_trivially_copyable_v<RollerRecord>);
  std::memcpy(static_cast<void*>(&s_.rec), s.data() + k, sizeof(RollerRecord));
  e.machine_set(p_, s_);
}

}  // namespace rd
