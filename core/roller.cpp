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

Roller::Roller(const RollerSpec& spec, int dim, double gravity) : spec_(spec), dim_(dim), g_(gravity) {
  inertia_ = spec_.shape_inertia();
  core_ = spec_.core_vertices();
}

// The supports are blocks: a top face at `height` over [x_min, x_max] and vertical sides below its two top edges.
// Two kinds of contact, as vertex-edge pairs of polygon DEM both ways: each corner circle of the body (radius
// spec_.radius about a core vertex) against the block's nearest feature (top face, side face or top edge, by
// the block's Voronoi regions), and each top edge against a flat face of the body (its nearest core feature an
// edge, not a vertex, which the first kind already covers). A corner that meets a block from the side (a module
// that has sunk below a frame's height) is pushed back and up along the real normal instead of being thrown
// upwards by the top face's spring at the full depth. Each contact: a linear spring-dashpot normal force and
// Coulomb friction regularised by a dashpot whose relaxation time is four steps of the body's rotational mass at
// its reach (stick without a tangential spring, stable at any step).
void Roller::support_forces() {
  fsx_ = fsz_ = tsup_ = 0.0;
  sup_dz_ = sup_dx_ = sup_dt_ = 0.0;
  rec_.support_energy = 0.0;
  if (spec_.supports.empty()) return;
  const double sg = dim_ == 2 ? 1.0 : -1.0;
  const double ca = std::cos(angle_), sa = std::sin(angle_);
  const double m_rot = inertia_ / (spec_.reach() * spec_.reach());
  const double c_t = m_rot / (4.0 * dt_);
  const double rc = spec_.radius;
  const int nv = static_cast<int>(core_.size() / 2);
  // one contact: lever (a, b) from the centre to the contact point, unit normal (nx, nz) of the force on the body
  auto contact = [&](const SupportSpec& sp, double a, double b, double nx, double nz, double pen) {
    const double va = vx_ - sg * omega_ * b, vb = vz_ + sg * omega_ * a;
    const double vn = va * nx + vb * nz, vt = va * nz - vb * nx;  // tangent (nz, -nx)
    const double c_n = 2.0 * sp.damping_ratio * std::sqrt(sp.stiffness * spec_.mass);
    const double fn = std::max(0.0, sp.stiffness * pen - c_n * vn);
    const double ft = std::clamp(-c_t * vt, -sp.friction * fn, sp.friction * fn);
    const double fx = fn * nx + ft * nz, fz = fn * nz - ft * nx;
    fsx_ += fx;
    fsz_ += fz;
    tsup_ += sg * (a * fz - b * fx);
    rec_.support_energy += 0.5 * sp.stiffness * pen * pen;
    // the dissipative forces (normal: all but the spring, the no-tension cut included; friction), whose loss
    // post_force books at the full-step velocities
    const double fnd = fn - sp.stiffness * pen;
    const double dx = fnd * nx + ft * nz, dz = fnd * nz - ft * nx;
    sup_dx_ += dx;
    sup_dz_ += dz;
    sup_dt_ += sg * (a * dz - b * dx);
  };
  for (const SupportSpec& sp : spec_.supports) {
    const double h = sp.height;
    for (int k = 0; k < nv; ++k) {
      const double u = core_[2 * k], w = core_[2 * k + 1];
      const double ac = ca * u - sg * sa * w, bc = sg * sa * u + ca * w;  // corner centre from the body centre
      const double cx = x_ + ac, cz = z_ + bc;
      double sd, nx = 0.0, nz = 1.0;  // signed distance of the corner centre from the block, outward normal
      if (cx >= sp.x_min && cx <= sp.x_max) {
        const double top = h - cz, left = cx - sp.x_min, right = sp.x_max - cx;
        sd = -top;
        if (top > 0.0 && left < top && left <= right) {
          sd = -left;
          nx = -1.0, nz = 0.0;
        } else if (top > 0.0 && right < top && right < left) {
          sd = -right;
          nx = 1.0, nz = 0.0;
        }
      } else {
        const double ex = cx < sp.x_min ? sp.x_min : sp.x_max;
        const double ox = cx - ex, oz = cz - h;
        if (oz > 0.0) {
          sd = std::hypot(ox, oz);
          nx = ox / sd, nz = oz / sd;
        } else {
          sd = std::fabs(ox);
          nx = ox > 0.0 ? 1.0 : -1.0, nz = 0.0;
        }
      }
      const double pen = rc - sd;
      if (pen > 0.0) contact(sp, ac - rc * nx, bc - rc * nz, nx, nz, pen);
    }
    if (nv < 2) continue;
    for (const double ex : {sp.x_min, sp.x_max}) {
      const double a = ex - x_, b = h - z_;
      const double pu = ca * a + sg * sa * b, pw = -sg * sa * a + ca * b;  // into the body frame
      double d, nu, nw;
      convex_distance(core_.data(), nv, pu, pw, d, nu, nw);
      const double pen = rc - d;
      if (pen <= 0.0) continue;
      if (d > 0.0) {  // a vertex nearest: the corner circle's contact above
        const double qu = pu - d * nu, qw = pw - d * nw;
        bool at_vertex = false;
        for (int k = 0; k < nv; ++k) at_vertex = at_vertex || std::hypot(qu - core_[2 * k], qw - core_[2 * k + 1]) <= 1e-9 * spec_.reach();
        if (at_vertex) continue;
      }
      // the body's outward normal there, in the world; the edge pushes the body the other way
      const double na = ca * nu - sg * sa * nw, nb = sg * sa * nu + ca * nw;
      contact(sp, a, b, -na, -nb, pen);
    }
  }
}

double Roller::rest_on_support(double x) const {
  const SupportSpec* under = nullptr;
  for (const SupportSpec& sp : spec_.supports)
    if (x >= sp.x_min && x <= sp.x_max) under = &sp;
  if (!under) return std::nan("");
  const double sg = dim_ == 2 ? 1.0 : -1.0;
  double low = 1e300;
  for (std::size_t k = 0; k < core_.size() / 2; ++k) low = std::min(low, sg * std::sin(angle_) * core_[2 * k] + std::cos(angle_) * core_[2 * k + 1]);
  return under->height - low + spec_.radius;
}

// A one-way schedule jumps back to x_start between passes: the machine is set down there at rest (a drum on the
// bed, a module at its start angle on the support), as an operator would. Over the jump only the operator and
// gravity work: the operator's work (work_reposition) is the change of potential energy, which gravity's work
// takes back, less the kinetic energy it takes away, counted from the state at the start of this step (z_old,
// zf_old, kinetic). The excitation and the particles do no work over it. The energy stored in the machine's
// contacts with the bed vanishes with them: reposition_released.
void Roller::reposition(IEngine& e, double z_old, double zf_old) {
  const bool frame = spec_.frame_mass > 0.0 && spec_.frame_inertia;
  double z_new = z_;
  if (spec_.shape == RollerSpec::Shape::polygon) {
    angle_ = spec_.start_angle;
    const double h = rest_on_support(x_);
    if (std::isfinite(h)) z_new = h;
  } else {
    const double h = e.rest_height(spec_.wall, x_, spec_.lane_y);
    if (std::isfinite(h)) z_new = h;
  }
  rec_.reposition_released += e.wall_stored_energy(spec_.wall);  // before the jump: the last evaluation's contacts
  const double dz = z_new - z_;
  z_ = z_new;
  if (frame) zf_ += dz;
  vz_ = vf_ = 0.0;
  if (spec_.rotation_free) omega_ = 0.0;
  const double potential = spec_.mass * g_ * (z_ - z_old) + spec_.frame_mass * g_ * (frame ? zf_ - zf_old : z_ - z_old);
  // the supports' springs are released with the jump (set down without penetration): their energy goes too
  rec_.work_reposition += potential - rec_.kinetic - rec_.support_energy;
}

void Roller::push_state(IEngine& e) {
  std::array<double, 3> pos{x_, 0, 0}, vel{vx_, 0, 0}, om{0, 0, 0};
  if (dim_ == 3) pos[1] = spec_.lane_y;
  pos[dim_ - 1] = z_;
  vel[dim_ - 1] = vz_;
  om[dim_ == 2 ? 2 : 1] = omega_;
  e.set_wall_state(spec_.wall, pos, vel, om, angle_);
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
  e.set_reference();
  for (SupportSpec& sp : spec_.supports)
    if (sp.height_from_surface) {
      Box all;
      all.lo = e.config().domain_lo;
      all.hi = e.config().domain_hi;
      sp.height = e.box_stats({all})[0].top;
    }
  x_ = spec_.x_start;
  vx_ = vz_ = omega_ = 0.0;
  angle_ = spec_.start_angle;
  if (spec_.shape == RollerSpec::Shape::polygon) {
    const double on_support = rest_on_support(x_);
    if (spec_.start_height >= 0.0) {
      z_ = spec_.start_height;
    } else if (std::isfinite(on_support)) {
      z_ = on_support;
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
      z_ = spec_.start_height;
    } else {
      if (!std::isfinite(rest))
        throw std::runtime_error(fmt::format("{}: key 'roller.x_start' = {:g} m: no particle lies under the drum to rest it on", scene_path,
                                             spec_.x_start));
      z_ = rest;
    }
  }
  z_place_ = z_;
  // frame above the drum with the coupling spring at its static compression
  s0_ = spec_.radius;
  const bool frame = spec_.frame_mass > 0.0 && spec_.frame_inertia;
  zf_ = frame ? z_ + s0_ - spec_.frame_mass * g_ / spec_.k_df : 0.0;
  vf_ = 0.0;
  push_state(e);
  rec_ = RollerRecord{};
  forces(e.time(), {0, 0, 0, 0, 0, 0});
  rec_.z = z_;
  rec_.z_frame = zf_;
  rec_.x = x_;
  rec_.angle = angle_;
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
      coupling_damper_ = spec_.c_df * rate;  // its loss: post_force, at the full-step rate
    } else {
      fz_ -= spec_.frame_mass * g_;
    }
  }
  // torque about the drum axis: z component in 2D (index 5), y in 3D (index 4)
  torque_ = dim_ == 2 ? load[5] : load[4];
  support_forces();
  fz_ += fsz_;
  torque_ += tsup_;
  rec_.f_support_x = fsx_;
  rec_.f_support_z = fsz_;
  rec_.f_contact_x = fpx_;
  rec_.f_contact_z = fpz;
  rec_.torque = torque_;
  rec_.excitation = exc_;
}

// Half of the present forces' work over a step's displacement (dx, dz, and dt_rot of rotation at omega_): the
// trapezoid over a step is this with the forces at its start (pre_force) plus this with those at its end
// (post_force). The drive supplies what the particles and supports resist along x and about the axis.
void Roller::book_work_half(double dx, double dz, double dt_rot) {
  rec_.work_excitation += 0.5 * exc_ * dz;
  rec_.work_drive += -0.5 * (fpx_ + fsx_) * dx + (spec_.rotation_free ? 0.0 : -0.5 * torque_ * omega_ * dt_rot);
  rec_.work_contact += 0.5 * (fpx_ * dx + rec_.f_contact_z * dz + (torque_ - tsup_) * omega_ * dt_rot);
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
  const bool jump = std::fabs(sp.x - x_) > 2.0 * spec_.velocity * dt_;
  x_ = sp.x;
  // the step's own velocity (where a leg starts, ends or turns, the schedule's velocity is not the step's): the
  // wall moves as its position does, and its work on the particles is the machine's drive work
  vx_ = jump ? sp.vx : (x_ - x_old) / dt_;
  rec_.pass = sp.pass;
  if (jump) reposition(e, z_old, zf_old);
  if (spec_.rotation_free) omega_ += jump ? 0.0 : 0.5 * dt_ * torque_ / inertia_;  // set down at rest
  else omega_ = (dim_ == 2 ? -1.0 : 1.0) * vx_ / spec_.radius;  // rolling without slip along +x
  angle_ += dt_ * omega_;
  // work of the previous forces over this step's displacement (first half of the trapezoid); none over a jump
  const double dz = jump ? 0.0 : z_ - z_old;
  const double dx = jump ? 0.0 : x_ - x_old;
  const double dt_work = jump ? 0.0 : dt_;  // the rotation's share
  book_work_half(dx, dz, dt_work);
  // gravity works on every change of height, the jump's included (the operator's work holds its opposite)
  rec_.work_gravity += -spec_.mass * g_ * (z_ - z_old) - spec_.frame_mass * g_ * (frame ? zf_ - zf_old : z_ - z_old);
  last_dz_ = dz;
  last_dx_ = dx;
  last_dt_work_ = dt_work;
  push_state(e);
}

void Roller::post_force(IEngine& e) {
  forces(e.time(), e.wall_load(spec_.wall));
  book_work_half(last_dx_, last_dz_, last_dt_work_);
  const double vz_half = vz_;
  vz_ += 0.5 * dt_ * fz_ / spec_.mass;
  const bool frame = spec_.frame_mass > 0.0 && spec_.frame_inertia;
  if (frame) vf_ += 0.5 * dt_ * ff_ / spec_.frame_mass;
  if (spec_.rotation_free) omega_ += 0.5 * dt_ * torque_ / inertia_;
  // the dampers' losses with the full-step velocities (velocity Verlet: a force's work over a step is F . v dt
  // at the full step, the mean of the half steps either side)
  if (frame) rec_.coupling_dissipated += coupling_damper_ * (vz_ - vf_) * dt_;
  rec_.support_dissipated -= (sup_dz_ * vz_ + sup_dx_ * vx_ + sup_dt_ * omega_) * dt_;
  rec_.t = e.time();
  if (schedule(rec_.t - t0_).vibrating) {  // for the amplitude of the vibration (RunSummary::drum_amplitude)
    rec_.vz2_integral += vz_ * vz_ * dt_;
    rec_.vibrating_time += dt_;
  }
  rec_.x = x_;
  rec_.z = z_;
  rec_.az = (vz_ - vz_half) * 2.0 / dt_;
  rec_.a_frame = frame ? ff_ / spec_.frame_mass : 0.0;
  rec_.vz = vz_;
  rec_.z_frame = zf_;
  rec_.v_frame = vf_;
  rec_.omega = omega_;
  rec_.angle = angle_;
  rec_.sinkage = z_place_ - z_;
  rec_.kinetic = 0.5 * spec_.mass * vz_ * vz_ + (frame ? 0.5 * spec_.frame_mass * vf_ * vf_ : 0.0) +
                 (spec_.rotation_free ? 0.5 * inertia_ * omega_ * omega_ : 0.0);
}

}  // namespace rd

namespace rd {

namespace {
constexpr std::size_t kRecordWords = (sizeof(RollerRecord) + sizeof(double) - 1) / sizeof(double);
}  // namespace

// The dynamic members, in a fixed order (RollerRecord is plain data, stored bytewise after them).
template <class Fn> void Roller::visit_state(Fn&& fn) {
  for (double* p : {&dt_, &t0_, &z_, &vz_, &fz_, &zf_, &vf_, &ff_, &omega_, &torque_, &inertia_, &x_, &vx_, &z_place_, &s0_, &angle_, &fsx_,
                    &fsz_, &tsup_, &exc_, &fpx_, &last_dz_, &last_dx_, &last_dt_work_})
    fn(*p);
  for (auto& sp : spec_.supports) fn(sp.height);
}

std::vector<double> Roller::state() const {
  std::vector<double> s;
  const_cast<Roller&>(*this).visit_state([&](double& v) { s.push_back(v); });
  const std::size_t head = s.size();
  s.resize(head + kRecordWords, 0.0);
  std::memcpy(s.data() + head, &rec_, sizeof(RollerRecord));
  return s;
}

void Roller::set_state(const std::vector<double>& s) {
  std::size_t k = 0;
  visit_state([&](double& v) {
    if (k >= s.size()) throw std::runtime_error("roller: saved machine state is too short");
    v = s[k++];
  });
  if (s.size() != k + kRecordWords) throw std::runtime_error("roller: saved machine state has the wrong size");
  static_assert(std::is_trivially_copyable_v<RollerRecord>);
  std::memcpy(static_cast<void*>(&rec_), s.data() + k, sizeof(RollerRecord));
}

}  // namespace rd
