// Particle-wall contacts: which walls each particle may touch (the near mask), and the contacts themselves,
// evaluated inside the gather (gather.hpp) with the same contact law as pairs. Wall geometry is walls.hpp's.
// Writes the per-particle wall arrays (springs, recorded loads, touch mask) and Walls' near mask.
#pragma once
#include <cmath>
#include <limits>

#include "kernels/polygon.hpp"
#include "kernels/state.hpp"

namespace rd {

// ---- which walls each particle may touch -----------------------------------------------------------
// The gather evaluates only the walls of a particle's "near" mask (and those it touched last time). The mask
// holds the walls within 1.5 skin of the particle when it was made: since then the particle has moved at most
// one skin (half a skin since the list build, which it may postdate by half a skin) and each wall at most half
// a skin (else the mask is made again), so no contact is missed. A far wall contributed nothing before either:
// results are unchanged, only the per-step test of every particle against every wall is gone.

// Where wall w's reference point is now (it moves with its velocity since it was last set).
template <int D, class Space, class F> std::array<double, 3> wall_position(const EngineData<D, Space, F>& e, int w) {
  const WallDev& d = e.walls.host(w);
  return {d.p[0] + d.vel[0] * (e.time - d.t_ref), d.p[1] + d.vel[1] * (e.time - d.t_ref), d.p[2] + d.vel[2] * (e.time - d.t_ref)};
}
template <int D, class Space, class F> double wall_angle(const EngineData<D, Space, F>& e, int w) {
  const WallDev& W = e.walls.host(w);
  return W.angle + W.omega[D == 2 ? 2 : 1] * (e.time - W.t_ref);
}
// Upper bound of how far any point of wall w has moved since the mask was made.
template <int D, class Space, class F> double wall_travel(const EngineData<D, Space, F>& e, int w) {
  const WallDev& W = e.walls.host(w);
  const std::array<double, 3> pos = wall_position(e, w);
  double along = 0.0, len2 = 0.0;
  for (int c = 0; c < 3; ++c) {
    const double dp = pos[c] - e.walls.near_pos[w][c];
    along += dp * W.n[c];
    len2 += dp * dp;
  }
  if (W.type == 0) return std::fabs(along);  // a plane only moves along its normal
  const bool round = W.nvert == 1 && W.vert[0] == 0.0 && W.vert[1] == 0.0;  // a drum: turning leaves it in place
  return std::sqrt(len2) + (W.type >= 2 && !round ? W.bound * std::fabs(wall_angle(e, w) - e.walls.near_angle[w]) : 0.0);
}

// Makes the near mask again when it is stale (after a list build or a wall's travel of half a skin).
template <int D, class Space, class F> void update_wall_near(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  auto& Wl = e.walls;
  if (Wl.n == 0) return;
  if (Wl.near_valid) {
    bool moved = false;
    for (int w = 0; w < Wl.n && !moved; ++w) moved = wall_travel(e, w) > 0.5 * e.cfg.skin;
    if (!moved) return;
  }
  for (int w = 0; w < Wl.n; ++w) {
    Wl.near_pos[w] = wall_position(e, w);
    Wl.near_angle[w] = wall_angle(e, w);
  }
  auto x = e.p.x;
  auto rad = e.p.radius;
  auto near = Wl.near;
  auto walls = Wl.dev;
  const int nw = Wl.n;
  const double now = e.time, margin = e.cfg.wall_culling ? 1.5 * e.cfg.skin : std::numeric_limits<double>::infinity();
  Kokkos::parallel_for(
      "rd::wall_near", Policy(0, e.p.n), KOKKOS_LAMBDA(const long long p) {
        const Vec<D> xp = load<D>(x, p);
        const double r = rad(p);
        unsigned m = 0;
        for (int iw = 0; iw < nw; ++iw) {
          const WallDev& W = walls(iw);
          const double tau = now - W.t_ref;
          if (W.type >= 2) {
            double d2 = 0.0;
            for (int d = 0; d < D; ++d) d2 += (xp[d] - W.p[d] - W.vel[d] * tau) * (xp[d] - W.p[d] - W.vel[d] * tau);
            if (d2 > (W.bound + r + margin) * (W.bound + r + margin)) continue;
          }
          if (wall_hit<D>(W, xp, tau).dist - r < margin) m |= 1u << iw;
        }
        near(p) = m;
      });
  Wl.near_valid = true;
}

// ---- the contacts ----------------------------------------------------------------------------------
// What the gather needs to evaluate one particle's wall contacts, by value for a device lambda.
template <int D, class Space, class F> struct WallContactKernel {
  static constexpr int R = rot_dim(D);
  using T = ViewTypes<D, Space>;
  typename T::template V1<WallDev> walls;
  typename T::template V1<unsigned> near, mask;
  typename T::VWD hs, wf;
  typename T::VWR hr, wt;
  typename T::VWDash hd;
  typename T::template V1<ContactParams> table;
  typename T::template V1<double> mass;
  typename T::template V1<int> material;
  // polygons (empty without them; kernels/polygon.hpp): they meet every wall type
  typename T::template V1<int> nvert;
  decltype(Particles<D, Space>::vert) vert;
  typename T::template V1<double> angle;
  int nmat;
  double thick, now;
  bool energy, record, tdash, poly;

  explicit WallContactKernel(const EngineData<D, Space, F>& e)
      : walls(e.walls.dev), near(e.walls.near), mask(e.p.wall_mask), hs(e.p.wall_hs), wf(e.p.wall_f), hr(e.p.wall_hr), wt(e.p.wall_t), hd(e.p.wall_hd),
        table(e.table), mass(e.p.mass), material(e.p.material), nvert(e.p.nvert), vert(e.p.vert), angle(e.p.angle), nmat(e.nmat), thick(e.cfg.thickness),
        now(e.time), energy(e.cfg.track_energy), record(e.record_walls), tdash(e.shear_dashpot), poly(e.p.has_polygons()) {}

  // Polygon p (centre xp, circumradius r) against wall W: the contact's geometry into hit (normal, the wall's
  // velocity at the contact point) and cp (the point, about xp); the overlap, or -1 when the shapes do not touch.
  // Planes, segments and modules are flat partners, drums round ones (kernels/polygon.hpp).
  KOKKOS_FORCEINLINE_FUNCTION double polygon_hit(long long p, const Vec<D>& xp, double r, const WallDev& W, double tau, WallHit<D>& hit, Vec<D>& cp,
                                                  poly::Geom& pg) const {
    double pv[2 * kMaxPolygonVertices];
    const int nv = nvert(p);
    poly::world_vertices(&vert(p, 0), nv, 0.0, 0.0, compat::cos(angle(p)), compat::sin(angle(p)), pv);
    bool touch;
    if (W.type == 0) {  // a plane (walls.hpp's: its point moves with its velocity)
      touch = poly::plane(pv, nv, W.p[0] + W.vel[0] * tau - xp[0], W.p[1] + W.vel[1] * tau - xp[1], W.n[0], W.n[1], pg);
    } else if (W.type == 1) {  // a segment
      double box[8];
      poly::segment_box(W.p[0] + W.vel[0] * tau - xp[0], W.p[1] + W.vel[1] * tau - xp[1], W.p2[0] + W.vel[0] * tau - xp[0],
                        W.p2[1] + W.vel[1] * tau - xp[1], 2.0 * r, box);
      touch = poly::pair<4>(pv, nv, box, 4, r * r, pg);
    } else if (W.type == 2) {  // a drum
      touch = poly::round(pv, nv, hit.cen[0] - xp[0], hit.cen[1] - xp[1], W.radius, pg);
    } else {  // a module: its core turned as wall_hit turns it, then rounded
      const double th = W.angle + W.omega[2] * tau;
      double core[2 * kMaxBodyVertices];
      poly::world_vertices(W.vert, W.nvert, hit.cen[0] - xp[0], hit.cen[1] - xp[1], compat::cos(th), compat::sin(th), core);
      if (W.nvert == 1) {
        touch = poly::round(pv, nv, core[0], core[1], W.radius, pg);
      } else {
        double outline[2 * poly::kMaxRoundedVertices];
        const int no = rounded_outline(core, W.nvert, W.radius, poly::kRoundedSteps, outline);
        touch = poly::pair<poly::kMaxRoundedVertices>(pv, nv, outline, no, r * r, pg);
      }
    }
    if (!touch) return -1.0;
    for (int d = 0; d < 2; ++d) {
      hit.n[d] = pg.n[d];
      cp[d] = pg.c[d];
    }
    hit.vw = wall_velocity<D>(W) + cross(wall_omega<D>(W), xp + cp - hit.cen);
    return pg.overlap;
  }

  // The previous evaluation's wall force on particle p (minus the recorded force on the wall) and its moment,
  // against the wall's present velocities: the second half of that force's work (velocity Verlet).
  KOKKOS_FORCEINLINE_FUNCTION double previous_work_rate(long long p, int iw, const WallDev& W) const {
    const Vec<D> vel = wall_velocity<D>(W);
    const Vec<R> om = wall_omega<D>(W);
    double s = 0.0;
    for (int d = 0; d < D; ++d) s -= wf(p, iw, d) * vel[d];
    for (int d = 0; d < R; ++d) s += hd(p, iw, T::kWdMoment + d) * om[d];
    return s;
  }
  // The previous evaluation's tangential dashpot force (zero where no contact of the table has a shear dashpot).
  KOKKOS_FORCEINLINE_FUNCTION Vec<D> previous_dash_t(long long p, int iw) const {
    Vec<D> t = Vec<D>::zero();
    if (tdash)
      for (int d = 0; d < D; ++d) t[d] = hd(p, iw, 1 + d);
    return t;
  }

  // Adds particle p's wall forces and torques to fs, ts, its losses to loss (EnergyChannel) and the energy
  // stored in its wall springs to stored; updates its wall springs, recorded loads and touch mask.
  // Energy: the dashpots' losses and the wall's work are booked at the full-step velocity, the mean of the half
  // steps before and after (velocity Verlet): half at this evaluation, half at the next (wall_hd, and the
  // recorded force wall_f for the work). The work is the force's power with the wall's velocity plus its
  // moment's with the wall's angular velocity, as the machine books the particles' work on it.
  template <class VW>
  KOKKOS_FORCEINLINE_FUNCTION void add(long long p, const Vec<D>& xp, const Vec<D>& vp, const VW& w, double r, double dt, Vec<D>& fs, Vec<R>& ts,
                                       double* loss, double& stored) const {
    unsigned touching = mask(p);  // walls this particle touched at the last evaluation
    // the walls it may touch, in their fixed order
    for (unsigned todo = near(p) | touching, iw = 0; todo != 0; todo >>= 1, ++iw) {
      if (!(todo & 1u)) continue;
      const WallDev& W = walls(iw);
      const unsigned bit = 1u << iw;
      const double tau = now - W.t_ref;
      bool far = false;
      if (W.type >= 2 && !(touching & bit)) {  // rigid body: bounding sphere first, most particles are nowhere near it
        double d2 = 0.0;
        for (int d = 0; d < D; ++d) d2 += (xp[d] - W.p[d] - W.vel[d] * tau) * (xp[d] - W.p[d] - W.vel[d] * tau);
        far = d2 > (W.bound + r) * (W.bound + r);
      }
      WallHit<D> hit;
      double overlap = -1.0;
      bool polygon = false;
      Vec<D> cp = Vec<D>::zero();  // a polygon contact's point, about xp, and its geometry
      poly::Geom pg{};
      if (!far) {
        hit = wall_hit<D>(W, xp, tau);
        overlap = r - hit.dist;
        if constexpr (D == 2) {
          if (poly && nvert(p) > 0) {
            polygon = true;
            if (overlap > 0.0) overlap = polygon_hit(p, xp, r, W, tau, hit, cp, pg);
          }
        }
      }
      if (!(overlap > 0.0)) {
        if (touching & bit) {  // contact ended: book the second halves, clear its history and recorded load
          if (energy) {
            Vec<D> vrel = hit.vw - vp;
            if constexpr (F::rotation) vrel -= cross(load<R>(w, p), r * hit.n);
            contact::pending_dashpot_loss<D>(hd(p, iw, 0), previous_dash_t(p, iw), hit.n, vrel, dt, loss[kLossNormal], loss[kLossShear]);
            loss[kWallWork] += 0.5 * previous_work_rate(p, iw, W) * dt;
            for (int d = 0; d < D + 2 + R; ++d)  // (dt = 0 keeps what the next step's halves need)
              if (dt > 0.0 || d == T::kWdEnergy) hd(p, iw, d) = 0.0;
          }
          for (int d = 0; d < D; ++d) hs(p, iw, d) = wf(p, iw, d) = 0.0;
          for (int d = 0; d < R; ++d) hr(p, iw, d) = wt(p, iw, d) = 0.0;
          touching &= ~bit;
        }
        continue;
      }
      touching |= bit;
      const Vec<D> n = hit.n, vw = hit.vw, cen = hit.cen;
      if (record)
        for (int d = 0; d < R; ++d) wt(p, iw, d) = 0.0;
      contact::Geometry<D> g;
      g.n = n;
      g.overlap = overlap;
      g.r_i = r;
      g.r_j = 0.0;
      g.m_c = mass(p);
      g.vrel = vw - vp;
      g.wrel = Vec<R>::zero();
      if constexpr (F::rotation) {
        const Vec<R> wp = load<R>(w, p);
        if (polygon) {  // at the contact point; no rolling resistance for polygons
          g.vrel -= cross(wp, cp);
        } else {
          g.vrel -= cross(wp, (r - 0.5 * overlap) * n);
          g.wrel = wall_omega<D>(W) - wp;  // a turning drum or module bends the rolling spring as a partner would
        }
      }
      contact::History<D> h;
      for (int d = 0; d < D; ++d) h.shear[d] = hs(p, iw, d);
      for (int d = 0; d < R; ++d) h.rolling[d] = hr(p, iw, d);
      ContactParams prm = pick_params<F>(table, nmat, W.material, material(p));
      if constexpr (D == 2)
        if (polygon) prm.mu *= poly::normal_share(pg);
      const auto res = contact::evaluate<D, F>(prm, g, h, thick, dt, energy);
      // a polygon's face on a plane: the rocking dashpot's moment on the particle (kernels/polygon.hpp)
      // and the elastic force's part from its chord's change of length (a force fl and a torque tl on the particle)
      Vec<R> rock = Vec<R>::zero(), tl = Vec<R>::zero();
      Vec<D> fl = Vec<D>::zero();
      if constexpr (D == 2) {
        if (polygon) {
          if constexpr (F::rotation)
            if (pg.length > 0.0) rock = poly::rocking_dashpot(contact::normal_dashpot<D>(prm, g, thick), pg.length) * (wall_omega<D>(W) - load<R>(w, p));
          fl[0] = res.f_elastic * pg.dl[0];
          fl[1] = res.f_elastic * pg.dl[1];
          tl[0] = res.f_elastic * pg.dl[2];
        }
      }
      const Vec<D> f = polygon ? res.f_i + fl : res.f_i;
      for (int d = 0; d < D; ++d) hs(p, iw, d) = res.hist.shear[d];
      for (int d = 0; d < R; ++d) hr(p, iw, d) = res.hist.rolling[d];
      fs += f;
      ts += polygon ? cross(cp, res.f_i) + tl + rock : res.t_i;
      // moment about the wall's centre of the wall's force on the particle, less the rolling moment on the wall
      // (minus the torque on the wall)
      Vec<R> moment = Vec<R>::zero();
      if (energy || record) {
        moment = cross(xp + (polygon ? cp : (r - 0.5 * overlap) * n) - cen, res.f_i) - res.t_j;
        if (polygon) moment += cross(xp - cen, fl) + tl + rock;
      }
      if (energy) {
        contact::pending_dashpot_loss<D>(hd(p, iw, 0), previous_dash_t(p, iw), n, g.vrel, dt, loss[kLossNormal], loss[kLossShear]);
        // the force's power with the wall's velocity and the moment's with its angular velocity: the rigid wall's work
        loss[kWallWork] += 0.5 * (previous_work_rate(p, iw, W) + dot(f, wall_velocity<D>(W)) + dot(moment, wall_omega<D>(W))) * dt;
        if (dt > 0.0) {
          hd(p, iw, 0) = res.dash_n;
          if (tdash)
            for (int d = 0; d < D; ++d) hd(p, iw, 1 + d) = res.dash_t[d];
          for (int d = 0; d < R; ++d) hd(p, iw, T::kWdMoment + d) = moment[d];
        }
        hd(p, iw, T::kWdEnergy) = res.energy;
      }
      if (record || energy)
        for (int d = 0; d < D; ++d) wf(p, iw, d) = -f[d];
      if (record && W.type >= 2)  // torque on the rigid body about its centre
        for (int d = 0; d < R; ++d) wt(p, iw, d) = -moment[d];
      if (energy) {
        loss[kLossNormal] += res.loss_normal;
        if (polygon) loss[kLossNormal] -= dot(rock, load<R>(w, p) - wall_omega<D>(W)) * dt;  // the rocking dashpot's
        loss[kLossShear] += res.loss_shear;
        loss[kLossFriction] += res.loss_slip;
        loss[kLossRolling] += res.loss_rolling;
        stored += res.energy;
      }
    }
    mask(p) = touching;
  }
};

}  // namespace rd
