// The roller machine's per-step equations (core/roller.hpp's Roller: drum or module, frame, supports, work
// booking), as plain data and functions that run where the particles are: on the host for a host space, in a
// one-thread kernel on a device (kernels/machine_step.hpp), so that a step needs no parameter copy to the device and
// one copy of the state back (issue 15 item 5; docs/architecture.md, "The machine per case"). Free of Kokkos like
// shape.hpp, whose marking for the device it follows. What depends on the schedule or on queries of the bed (the
// excitation's value, the lane position, a one-way pass's set-down) stays on the host and comes in as numbers.
//
// Vertical axis is the last one (y in 2D, z in 3D); the lane runs along x; in 3D the axis is along y.
#pragma once
#include <cmath>

#include "kernels/engine.hpp"  // kMaxBodyVertices (no Kokkos there)
#include "kernels/shape.hpp"

namespace rd {

constexpr int kMaxSupports = 4;        // [[roller.support]] blocks of one machine

// What the machine did, for the series, the energy ledger and the readings (downward forces negative: z is up).
struct RollerRecord {
  double t = 0, x = 0, z = 0, vz = 0, az = 0, z_frame = 0, v_frame = 0, omega = 0;
  double a_frame = 0;  // m/s^2: the frame's vertical acceleration (0 without a frame with inertia)
  double f_contact_x = 0, f_contact_z = 0, torque = 0, excitation = 0;
  double work_excitation = 0, work_drive = 0, work_gravity = 0;  // J, cumulative
  double work_reposition = 0;  // J, cumulative: machine energy added when a one-way pass sets it back at x_start
  // J, cumulative: energy stored in the machine's contacts with the bed when a one-way pass sets it back (it
  // vanishes with them)
  double reposition_released = 0;
  double work_contact = 0;  // J, cumulative: work of the particles' forces and torques on the machine (core/energy_ledger.hpp)
  double kinetic = 0, coupling_energy = 0, coupling_dissipated = 0;
  double sinkage = 0;  // m: drop of the drum centre since placement
  double angle = 0;    // rad, about the axis
  double f_support_x = 0, f_support_z = 0;                // N: force of the supports on the machine
  double support_energy = 0, support_dissipated = 0;      // J: spring energy now, cumulative dissipation
  double vz2_integral = 0, vibrating_time = 0;  // integral of v_z^2 dt (m^2/s) and its time (s) while the excitation is on
  int pass = 0;
};

// A rigid support block of the machine (core/roller.hpp's SupportSpec, its height resolved at placement).
struct SupportDev {
  double x_min = 0, x_max = 0, height = 0, stiffness = 0, damping_ratio = 0, friction = 0;
};

// What does not change during a run (set at placement; a restart sets it again).
struct MachineParams {
  int dim = 2, wall = -1, nsup = 0, ncore = 1;
  bool frame_inertia = true, rotation_free = true;
  double mass = 0, frame_mass = 0, inertia = 0;  // kg, kg, kg m^2
  double k_df = 0, c_df = 0, s0 = 0;             // drum-frame coupling: N/m, kg/s, rest offset (m)
  double radius = 0, reach = 0;                  // drum radius or corner rounding (m); largest reach (m)
  double g = 0, dt = 0, lane_y = 0, z_place = 0;  // m/s^2, s, m (3D lane centre), m (centre height at placement)
  double core[2 * kMaxBodyVertices] = {};     // core vertices (u, w), body frame; a drum: one at the centre
  SupportDev sup[kMaxSupports];
};

// What changes every step: the Roller's state, copied back to the host once a step on a device.
struct MachineState {
  double z = 0, vz = 0, fz = 0, zf = 0, vf = 0, ff = 0, omega = 0, torque = 0;
  double x = 0, vx = 0, angle = 0;
  double fsx = 0, fsz = 0, tsup = 0;  // support force and torque at the last evaluation
  double exc = 0, fpx = 0, last_dz = 0, last_dx = 0, last_dt_work = 0;
  // this step's dissipative forces, set by machine_forces, booked by machine_post_step: the drum-frame damper's
  // force (N), and the supports' normal and friction sums (N) and moment (N m)
  double coupling_damper = 0, sup_dz = 0, sup_dx = 0, sup_dt = 0;
  RollerRecord rec;
};

// What a device's machine step copies back to the host, once: the state, and the engine's displacement check made
// in that step (the deferred schedule reads it at the next step: engine_impl.hpp step_begin_deferred).
struct StepReport {
  MachineState machine;
  double check = 0.0;
};

// Where the first half of a step started (machine_pre_kick), for its work and a set-down.
struct MachineOld {
  double z, zf, x;
};

RD_HOST_DEVICE bool machine_frame(const MachineParams& P) { return P.frame_mass > 0.0 && P.frame_inertia; }

// std::clamp's and std::max's rules, written out for a device.
RD_HOST_DEVICE double machine_clamp(double v, double lo, double hi) { return v < lo ? lo : (hi < v ? hi : v); }

// One support contact: lever (a, b) from the centre to the contact point, unit normal (nx, nz) of the force on the
// body, penetration pen; c_t the friction dashpot.
RD_HOST_DEVICE void machine_support_contact(const MachineParams& P, MachineState& S, const SupportDev& sp, double a, double b, double nx, double nz,
                                            double pen, double sg, double c_t) {
  const double va = S.vx - sg * S.omega * b, vb = S.vz + sg * S.omega * a;
  const double vn = va * nx + vb * nz, vt = va * nz - vb * nx;  // tangent (nz, -nx)
  const double c_n = 2.0 * sp.damping_ratio * ::sqrt(sp.stiffness * P.mass);
  const double fn_raw = sp.stiffness * pen - c_n * vn;
  const double fn = 0.0 < fn_raw ? fn_raw : 0.0;
  const double ft = machine_clamp(-c_t * vt, -sp.friction * fn, sp.friction * fn);
  const double fx = fn * nx + ft * nz, fz = fn * nz - ft * nx;
  S.fsx += fx;
  S.fsz += fz;
  S.tsup += sg * (a * fz - b * fx);
  S.rec.support_energy += 0.5 * sp.stiffness * pen * pen;
  // the dissipative forces (normal: all but the spring, the no-tension cut included; friction), whose loss
  // machine_post_step books at the full-step velocities
  const double fnd = fn - sp.stiffness * pen;
  const double dx = fnd * nx + ft * nz, dz = fnd * nz - ft * nx;
  S.sup_dx += dx;
  S.sup_dz += dz;
  S.sup_dt += sg * (a * dz - b * dx);
}

// The supports are blocks: a top face at `height` over [x_min, x_max] and vertical sides below its two top edges.
// Two kinds of contact, as vertex-edge pairs of polygon DEM both ways: each corner circle of the body (radius
// P.radius about a core vertex) against the block's nearest feature (top face, side face or top edge, by the
// block's Voronoi regions), and each top edge against a flat face of the body (its nearest core feature an edge,
// not a vertex, which the first kind already covers). A corner that meets a block from the side (a module that has
// sunk below a frame's height) is pushed back and up along the real normal instead of being thrown upwards by the
// top face's spring at the full depth. Each contact: a linear spring-dashpot normal force and Coulomb friction
// regularised by a dashpot whose relaxation time is four steps of the body's rotational mass at its reach (stick
// without a tangential spring, stable at any step).
RD_HOST_DEVICE void machine_support_forces(const MachineParams& P, MachineState& S) {
  S.fsx = S.fsz = S.tsup = 0.0;
  S.sup_dz = S.sup_dx = S.sup_dt = 0.0;
  S.rec.support_energy = 0.0;
  if (P.nsup == 0) return;
  const double sg = P.dim == 2 ? 1.0 : -1.0;
  const double ca = ::cos(S.angle), sa = ::sin(S.angle);
  const double m_rot = P.inertia / (P.reach * P.reach);
  const double c_t = m_rot / (4.0 * P.dt);
  const double rc = P.radius;
  const int nv = P.ncore;
  for (int s = 0; s < P.nsup; ++s) {
    const SupportDev& sp = P.sup[s];
    const double h = sp.height;
    for (int k = 0; k < nv; ++k) {
      const double u = P.core[2 * k], w = P.core[2 * k + 1];
      const double ac = ca * u - sg * sa * w, bc = sg * sa * u + ca * w;  // corner centre from the body centre
      const double cx = S.x + ac, cz = S.z + bc;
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
          sd = ::hypot(ox, oz);
          nx = ox / sd, nz = oz / sd;
        } else {
          sd = ::fabs(ox);
          nx = ox > 0.0 ? 1.0 : -1.0, nz = 0.0;
        }
      }
      const double pen = rc - sd;
      if (pen > 0.0) machine_support_contact(P, S, sp, ac - rc * nx, bc - rc * nz, nx, nz, pen, sg, c_t);
    }
    if (nv < 2) continue;
    for (int e = 0; e < 2; ++e) {
      const double ex = e == 0 ? sp.x_min : sp.x_max;
      const double a = ex - S.x, b = h - S.z;
      const double pu = ca * a + sg * sa * b, pw = -sg * sa * a + ca * b;  // into the body frame
      double d, nu, nw;
      convex_distance(P.core, nv, pu, pw, d, nu, nw);
      const double pen = rc - d;
      if (pen <= 0.0) continue;
      if (d > 0.0) {  // a vertex nearest: the corner circle's contact above
        const double qu = pu - d * nu, qw = pw - d * nw;
        bool at_vertex = false;
        for (int k = 0; k < nv; ++k) at_vertex = at_vertex || ::hypot(qu - P.core[2 * k], qw - P.core[2 * k + 1]) <= 1e-9 * P.reach;
        if (at_vertex) continue;
      }
      // the body's outward normal there, in the world; the edge pushes the body the other way
      const double na = ca * nu - sg * sa * nw, nb = sg * sa * nu + ca * nw;
      machine_support_contact(P, S, sp, a, b, -na, -nb, pen, sg, c_t);
    }
  }
}

// The forces on the machine: the excitation exc (N, upward), the particles' load (force 0-2, torque about the
// centre 3-5, N and N m), gravity, the drum-frame bond and the supports.
RD_HOST_DEVICE void machine_forces(const MachineParams& P, MachineState& S, double exc, const double* load) {
  S.exc = exc;
  const int vert = P.dim - 1;
  S.fpx = load[0];
  const double fpz = load[vert];
  S.fz = -P.mass * P.g + S.exc + fpz;
  S.ff = 0.0;
  S.rec.coupling_energy = 0.0;
  if (P.frame_mass > 0.0) {
    if (P.frame_inertia) {
      // linear contact bond: force, no moment; compression s0 - (zf - z)
      const double comp = P.s0 - (S.zf - S.z), rate = -(S.vf - S.vz);
      const double bond = P.k_df * comp + P.c_df * rate;
      S.fz -= bond;
      S.ff = -P.frame_mass * P.g + bond;
      S.rec.coupling_energy = 0.5 * P.k_df * comp * comp;
      S.coupling_damper = P.c_df * rate;  // its loss: machine_post_step, at the full-step rate
    } else {
      S.fz -= P.frame_mass * P.g;
    }
  }
  // torque about the drum axis: z component in 2D (index 5), y in 3D (index 4)
  S.torque = P.dim == 2 ? load[5] : load[4];
  machine_support_forces(P, S);
  S.fz += S.fsz;
  S.torque += S.tsup;
  S.rec.f_support_x = S.fsx;
  S.rec.f_support_z = S.fsz;
  S.rec.f_contact_x = S.fpx;
  S.rec.f_contact_z = fpz;
  S.rec.torque = S.torque;
  S.rec.excitation = S.exc;
}

// Half of the present forces' work over a step's displacement (dx, dz, and dt_rot of rotation at omega): the
// trapezoid over a step is this with the forces at its start (machine_pre_finish) plus this with those at its end
// (machine_post_step). The drive supplies what the particles and supports resist along x and about the axis.
RD_HOST_DEVICE void machine_book_work_half(const MachineParams& P, MachineState& S, double dx, double dz, double dt_rot) {
  S.rec.work_excitation += 0.5 * S.exc * dz;
  S.rec.work_drive += -0.5 * (S.fpx + S.fsx) * dx + (P.rotation_free ? 0.0 : -0.5 * S.torque * S.omega * dt_rot);
  S.rec.work_contact += 0.5 * (S.fpx * dx + S.rec.f_contact_z * dz + (S.torque - S.tsup) * S.omega * dt_rot);
}

// The first half of a step, between the particles' drift and the forces: the half kick and the drift.
RD_HOST_DEVICE MachineOld machine_pre_kick(const MachineParams& P, MachineState& S) {
  const MachineOld o{S.z, S.zf, S.x};
  S.vz += 0.5 * P.dt * S.fz / P.mass;
  S.z += P.dt * S.vz;
  if (machine_frame(P)) {
    S.vf += 0.5 * P.dt * S.ff / P.frame_mass;
    S.zf += P.dt * S.vf;
  }
  return o;
}

// The lane position x of the schedule now, its velocity vx and leg; jump: a one-way pass's set-down at x_start
// (then the schedule's velocity; otherwise the step's own, where a leg starts, ends or turns the schedule's is not
// the step's: the wall moves as its position does, and its work on the particles is the machine's drive work).
RD_HOST_DEVICE void machine_pre_place(const MachineParams& P, MachineState& S, const MachineOld& o, double x, double vx, int pass, bool jump) {
  S.x = x;
  S.vx = jump ? vx : (S.x - o.x) / P.dt;
  S.rec.pass = pass;
}

// The rest of the first half: the turn, and the work of the previous forces over this step's displacement (the
// trapezoid's first half; none over a jump). Gravity works on every change of height, a jump's included (the
// operator's work, booked by the host's set-down, holds its opposite).
RD_HOST_DEVICE void machine_pre_finish(const MachineParams& P, MachineState& S, const MachineOld& o, bool jump) {
  if (P.rotation_free) S.omega += jump ? 0.0 : 0.5 * P.dt * S.torque / P.inertia;  // set down at rest
  else S.omega = (P.dim == 2 ? -1.0 : 1.0) * S.vx / P.radius;  // rolling without slip along +x
  S.angle += P.dt * S.omega;
  const double dz = jump ? 0.0 : S.z - o.z;
  const double dx = jump ? 0.0 : S.x - o.x;
  const double dt_work = jump ? 0.0 : P.dt;  // the rotation's share
  machine_book_work_half(P, S, dx, dz, dt_work);
  const bool frame = machine_frame(P);
  S.rec.work_gravity += -P.mass * P.g * (S.z - o.z) - P.frame_mass * P.g * (frame ? S.zf - o.zf : S.z - o.z);
  S.last_dz = dz;
  S.last_dx = dx;
  S.last_dt_work = dt_work;
}

// The first half of a step without a set-down (the device's part; the host's too).
RD_HOST_DEVICE void machine_pre_step(const MachineParams& P, MachineState& S, double x, double vx, int pass) {
  const MachineOld o = machine_pre_kick(P, S);
  machine_pre_place(P, S, o, x, vx, pass, false);
  machine_pre_finish(P, S, o, false);
}

// The second half, after the forces: the load, the second half kick, the dampers' losses with the full-step
// velocities (velocity Verlet: a force's work over a step is F . v dt at the full step, the mean of the half steps
// either side) and the record at time t. vibrating: the excitation is on (for the vibration's amplitude,
// RunSummary::drum_amplitude).
RD_HOST_DEVICE void machine_post_step(const MachineParams& P, MachineState& S, double exc, const double* load, bool vibrating, double t) {
  machine_forces(P, S, exc, load);
  machine_book_work_half(P, S, S.last_dx, S.last_dz, S.last_dt_work);
  const double vz_half = S.vz;
  S.vz += 0.5 * P.dt * S.fz / P.mass;
  const bool frame = machine_frame(P);
  if (frame) S.vf += 0.5 * P.dt * S.ff / P.frame_mass;
  if (P.rotation_free) S.omega += 0.5 * P.dt * S.torque / P.inertia;
  RollerRecord& r = S.rec;
  if (frame) r.coupling_dissipated += S.coupling_damper * (S.vz - S.vf) * P.dt;
  r.support_dissipated -= (S.sup_dz * S.vz + S.sup_dx * S.vx + S.sup_dt * S.omega) * P.dt;
  r.t = t;
  if (vibrating) {
    r.vz2_integral += S.vz * S.vz * P.dt;
    r.vibrating_time += P.dt;
  }
  r.x = S.x;
  r.z = S.z;
  r.az = (S.vz - vz_half) * 2.0 / P.dt;
  r.a_frame = frame ? S.ff / P.frame_mass : 0.0;
  r.vz = S.vz;
  r.z_frame = S.zf;
  r.v_frame = S.vf;
  r.omega = S.omega;
  r.angle = S.angle;
  r.sinkage = P.z_place - S.z;
  r.kinetic = 0.5 * P.mass * S.vz * S.vz + (frame ? 0.5 * P.frame_mass * S.vf * S.vf : 0.0) +
              (P.rotation_free ? 0.5 * P.inertia * S.omega * S.omega : 0.0);
}

// The machine's wall now: centre, velocity and angular velocity (3 components each, the engine's wall layout: the
// axis component of omega is z in 2D, y in 3D) and angle.
RD_HOST_DEVICE void machine_pose(const MachineParams& P, const MachineState& S, double* pos, double* vel, double* om) {
  for (int c = 0; c < 3; ++c) pos[c] = vel[c] = om[c] = 0.0;
  pos[0] = S.x;
  vel[0] = S.vx;
  if (P.dim == 3) pos[1] = P.lane_y;
  pos[P.dim - 1] = S.z;
  vel[P.dim - 1] = S.vz;
  om[P.dim == 2 ? 2 : 1] = S.omega;
}

}  // namespace rd
