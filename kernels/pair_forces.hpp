// Pair forces: one contact-law evaluation per listed pair (orientation fixed by the ownership rule), into the
// pair list's per-pair arrays (result row, springs, losses). Reads particle state; writes only PairList's
// per-pair arrays. The per-particle sum is the gather's (gather.hpp).
#pragma once
#include <type_traits>

#include "kernels/contact/parallel_bond.hpp"
#include "kernels/polygon.hpp"
#include "kernels/state.hpp"

namespace rd {

struct NoBondViews {
  template <class E> explicit NoBondViews(const E&) {}
};

// What the pair kernel needs of the bonds, by value for a device lambda.
template <int D, class Space> struct BondViews {
  static constexpr int R = rot_dim(D);
  using T = ViewTypes<D, Space>;
  typename T::VD x, v;
  typename T::VR w;
  typename T::template V1<double> angle;
  typename T::template V1<long long> id;
  decltype(Particles<D, Space>::bond_slot) slot;
  decltype(Bonds<D, Space>::ids) ids;
  decltype(Bonds<D, Space>::spec) spec;
  decltype(Bonds<D, Space>::anchor) anchor, axis;
  decltype(Bonds<D, Space>::force) force;
  decltype(Bonds<D, Space>::state) state;
  decltype(Bonds<D, Space>::crack) crack;
  decltype(Bonds<D, Space>::released) released;
  double now;
  template <class E>
  explicit BondViews(const E& e)
      : x(e.p.x), v(e.p.v), w(e.p.w), angle(e.p.angle), id(e.p.id), slot(e.p.bond_slot), ids(e.bonds.ids), spec(e.bonds.spec), anchor(e.bonds.anchor),
        axis(e.bonds.axis), force(e.bonds.force), state(e.bonds.state), crack(e.bonds.crack), released(e.bonds.released), now(e.time) {}

  // The bond's centre (world) and unit normal (first -> second particle) at the particles' poses now: the mean of
  // its two anchors and of its two axes. a, b: the indices of the bond's first and second particle.
  KOKKOS_FORCEINLINE_FUNCTION void pose(long long bnd, int a, int b, Vec<D>& c, Vec<D>& n) const {
    const double ca = compat::cos(angle(a)), sa = compat::sin(angle(a)), cb = compat::cos(angle(b)), sb = compat::sin(angle(b));
    c = Vec<D>::zero();
    n = Vec<D>::zero();
    c[0] = 0.5 * (x(a, 0) + ca * anchor(bnd, 0) - sa * anchor(bnd, 1) + x(b, 0) + cb * anchor(bnd, 2) - sb * anchor(bnd, 3));
    c[1] = 0.5 * (x(a, 1) + sa * anchor(bnd, 0) + ca * anchor(bnd, 1) + x(b, 1) + sb * anchor(bnd, 2) + cb * anchor(bnd, 3));
    n[0] = ca * axis(bnd, 0) - sa * axis(bnd, 1) + cb * axis(bnd, 2) - sb * axis(bnd, 3);
    n[1] = sa * axis(bnd, 0) + ca * axis(bnd, 1) + sb * axis(bnd, 2) + cb * axis(bnd, 3);
    n = (1.0 / compat::sqrt(norm2(n))) * n;
  }

  // Pair (owner i, partner j): if bonded by an intact bond, its step (dt > 0 advances and stores it, and a break
  // records its crack) and its force and torques on owner and partner.
  KOKKOS_FORCEINLINE_FUNCTION void evaluate(int i, int j, double dt, double thick, Vec<D>& f_i, Vec<R>& t_i, Vec<R>& t_j, double& energy) const {
    const long long idj = id(j);
    int bnd = -1;
    for (int s = 0; s < kMaxBondsPerParticle && bnd < 0; ++s) {
      const int c = slot(i, s);
      if (c < 0) break;
      if (ids(c, 0) == idj || ids(c, 1) == idj) bnd = c;
    }
    if (bnd < 0 || state(bnd) != kBondIntact) return;
    const bool own_first = ids(bnd, 0) == id(i);
    const int a = own_first ? i : j, b = own_first ? j : i;
    Vec<D> c, n;
    pose(bnd, a, b, c, n);
    const Vec<R> wa = load<R>(w, a), wb = load<R>(w, b);
    const Vec<D> vrel = load<D>(v, b) + cross(wb, c - load<D>(x, b)) - load<D>(v, a) - cross(wa, c - load<D>(x, a));
    Vec<D> fs;
    for (int d = 0; d < D; ++d) fs[d] = force(bnd, 1 + d);
    Vec<R> m;
    for (int d = 0; d < R; ++d) m[d] = force(bnd, 1 + D + d);
    const auto r = contact::parallel_bond<D>(spec(bnd), thick, force(bnd, 0), fs, m, n, vrel, wb - wa, dt);
    if (dt > 0.0) {
      force(bnd, 0) = r.fn;
      for (int d = 0; d < D; ++d) force(bnd, 1 + d) = r.fs[d];
      for (int d = 0; d < R; ++d) force(bnd, 1 + D + d) = r.m[d];
      if (r.state != kBondIntact) {
        state(bnd) = r.state;
        crack(bnd, 0) = now;
        for (int d = 0; d < D; ++d) crack(bnd, 1 + d) = c[d];
        released(bnd) = r.released;
      }
    }
    energy = r.energy;
    // on the first particle: the force at the bond's centre and the bending moment; the second takes the opposite
    const Vec<D> fa = r.fn * n + r.fs;
    const Vec<R> ta = cross(c - load<D>(x, a), fa) + r.m, tb = cross(c - load<D>(x, b), (-1.0) * fa) - r.m;
    f_i = own_first ? fa : (-1.0) * fa;
    t_i = own_first ? ta : tb;
    t_j = own_first ? tb : ta;
  }
};

// dt = 0 evaluates the forces without advancing the springs (nor the dashpot forces the losses' second half needs).
//
// Energy: a dashpot's loss over a step is F_d . v_rel dt at the full-step velocity, the mean of the half-step
// velocities before and after (velocity Verlet); booked half now, half at the next evaluation (hist_d).
// Shapes: polygons or bonds are present. The scene without them runs the instantiation without their code (a disc
// pair then costs what it did before they existed: perf/README.md).
template <bool Shapes, int D, class Space, class F> void pair_forces_launch(EngineData<D, Space, F>& e, double dt) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  constexpr int R = rot_dim(D);
  [[maybe_unused]] constexpr int kTi = ViewTypes<D, Space>::kTi, kTj = ViewTypes<D, Space>::kTj;
  auto x = e.p.x, v = e.p.v;
  auto w = e.p.w;
  auto rad = e.p.radius, mass = e.p.mass, inv_mass = e.p.inv_mass;
  auto mat = e.p.material;
  auto own = e.pairs.owner, par = e.pairs.partner;
  auto hs = e.pairs.hist_s;
  auto hr = e.pairs.hist_r;
  auto pr = e.pairs.result;
  auto aux = e.pairs.aux;
  auto hd = e.pairs.hist_d;
  auto table = e.table;
  const int nmat = e.nmat;
  const double thick = e.cfg.thickness;
  const bool energy = e.cfg.track_energy, tdash = e.shear_dashpot;
  // polygons (2D; kernels/polygon.hpp): a pair with one touches when the shapes overlap, not the bounding circles
  const bool poly = e.p.has_polygons();
  auto nv = e.p.nvert;
  auto vt = e.p.vert;
  auto ang = e.p.angle;
  // bonds (2D; kernels/contact/parallel_bond.hpp): a bonded pair's bond is evaluated with the pair, once, by its
  // thread, and acts whether the shapes touch or not; it is found among the owner's bond slots by the partner's id
  const bool bonded = e.bonds.n > 0;
  // (without shapes the lambda carries none of the bonds' views)
  const std::conditional_t<Shapes && D == 2, BondViews<D, Space>, NoBondViews> bv(e);
  Kokkos::parallel_for(
      "rd::pair_forces", Policy(0, e.pairs.npairs), KOKKOS_LAMBDA(const long long k) {
        (void)w;  // nvcc: an extended lambda may not first-capture a variable inside if constexpr
        (void)hs;
        (void)hr;
        (void)nv;
        (void)vt;
        (void)ang;
        (void)bv;
        (void)bonded;
        (void)poly;
        (void)dt;
        (void)thick;
        const int i = own(k), j = par(k);
        // the bond's force and torques on owner and partner, and its strain energy
        Vec<D> bf = Vec<D>::zero();
        Vec<R> bti = Vec<R>::zero(), btj = Vec<R>::zero();
        double b_energy = 0.0;
        if constexpr (Shapes && D == 2) {
          if (bonded) bv.evaluate(i, j, dt, thick, bf, bti, btj, b_energy);
        }
        Vec<D> dx;
        for (int d = 0; d < D; ++d) dx[d] = x(j, d) - x(i, d);
        const double dist2 = norm2(dx);
        const double rs = rad(i) + rad(j);
        bool touch = dist2 < rs * rs, polygon = false;
        Vec<D> cp = Vec<D>::zero();  // a polygon contact's point, about i's centre
        poly::Geom pg{};
        if constexpr (Shapes && D == 2) {
          if (touch && poly && (nv(i) > 0 || nv(j) > 0)) {
            polygon = true;
            touch = poly::shapes(&vt(i, 0), nv(i), ang(i), rad(i), &vt(j, 0), nv(j), ang(j), rad(j), dx[0], dx[1], pg);
            cp[0] = pg.c[0];
            cp[1] = pg.c[1];
          }
        }
        if (!touch) {
          store<D>(pr, k, bf);  // (zero without a bond)
          if constexpr (F::rotation) {
            store_at<R, kTi>(pr, k, bti);
            store_at<R, kTj>(pr, k, btj);
          }
          // the history arrays of features a kernel lacks stay zero: they are never written
          if constexpr (F::history) store<D>(hs, k, Vec<D>::zero());
          if constexpr (F::rolling) store<R>(hr, k, Vec<R>::zero());
          if (energy) {
            for (int c = 0; c < kAuxColumns; ++c) aux(k, c) = 0.0;
            aux(k, kAuxEnergy) = b_energy;
            if (hd(k, 0) != 0.0 || (tdash && norm2(load_at<D, 1>(hd, k)) != 0.0)) {  // the contact ended: its dashpots' last half
              const double dist = compat::sqrt(dist2);
              Vec<D> vrel = load<D>(v, j) - load<D>(v, i);
              if constexpr (F::rotation) {
                const Vec<D> n = (1.0 / dist) * dx;
                vrel += cross(load<R>(w, j), (-rad(j)) * n) - cross(load<R>(w, i), rad(i) * n);
              }
              double ln = 0.0, ls = 0.0;
              contact::pending_dashpot_loss<D>(hd(k, 0), tdash ? load_at<D, 1>(hd, k) : Vec<D>::zero(), (1.0 / dist) * dx, vrel, dt, ln, ls);
              aux(k, kAuxNormal) = ln;
              aux(k, kAuxShear) = ls;
              if (dt > 0.0)
                for (int d = 0; d <= (tdash ? D : 0); ++d) hd(k, d) = 0.0;
            }
          }
          return;
        }
        contact::Geometry<D> g;
        const double dist = compat::sqrt(dist2);
        g.n = (1.0 / dist) * dx;
        g.overlap = rs - dist;
        if (Shapes && polygon) {
          for (int d = 0; d < 2; ++d) g.n[d] = pg.n[d];
          g.overlap = pg.overlap;
        }
        g.r_i = rad(i);
        g.r_j = rad(j);
        const double inv_i = inv_mass(i), inv_j = inv_mass(j);
        // two fixed particles: their relative motion is prescribed, but the dashpot still needs a finite mass
        g.m_c = inv_i + inv_j > 0.0 ? 1.0 / (inv_i + inv_j) : mass(i) * mass(j) / (mass(i) + mass(j));
        g.vrel = load<D>(v, j) - load<D>(v, i);
        g.wrel = Vec<R>::zero();
        if constexpr (F::rotation) {
          const Vec<R> wi = load<R>(w, i), wj = load<R>(w, j);
          if (Shapes && polygon) {  // at the contact point; no rolling resistance between polygons
            g.vrel += cross(wj, cp - dx) - cross(wi, cp);
          } else {
            g.vrel += cross(wj, (-(g.r_j - 0.5 * g.overlap)) * g.n) - cross(wi, (g.r_i - 0.5 * g.overlap) * g.n);
            g.wrel = wj - wi;
          }
        }
        contact::History<D> h;
        h.shear = load<D>(hs, k);
        h.rolling = load<R>(hr, k);
        ContactParams prm = pick_params<F>(table, nmat, mat(i), mat(j));
        if constexpr (Shapes && D == 2)
          if (polygon) prm.mu *= poly::normal_share(pg);
        const auto res = contact::evaluate<D, F>(prm, g, h, thick, dt, energy);
        // a flat polygon contact's elastic force from the chord's change of length, on i (kernels/polygon.hpp)
        Vec<D> fl = Vec<D>::zero();
        Vec<R> tl = Vec<R>::zero();
        if constexpr (Shapes && D == 2) {
          if (polygon) {
            fl[0] = res.f_elastic * pg.dl[0];
            fl[1] = res.f_elastic * pg.dl[1];
            tl[0] = res.f_elastic * pg.dl[2];
          }
        }
        store<D>(pr, k, Shapes ? res.f_i + fl + bf : res.f_i);
        double rock_loss = 0.0;
        if constexpr (F::rotation) {
          if (Shapes && polygon) {  // the law's force acts at the contact point, off the centre line; a face contact's rocking dashpot
            const Vec<R> mr = poly::rocking_dashpot(contact::normal_dashpot<D>(prm, g, thick), pg.length) * (load<R>(w, j) - load<R>(w, i));
            store_at<R, kTi>(pr, k, cross(cp, res.f_i) + tl + mr + bti);
            store_at<R, kTj>(pr, k, cross(cp - dx, (-1.0) * res.f_i) - tl + cross(dx, fl) - mr + btj);
            rock_loss = dot(mr, load<R>(w, j) - load<R>(w, i)) * dt;
          } else {
            store_at<R, kTi>(pr, k, Shapes ? res.t_i + bti : res.t_i);
            store_at<R, kTj>(pr, k, Shapes ? res.t_j + btj : res.t_j);
          }
        }
        if constexpr (F::history) store<D>(hs, k, res.hist.shear);
        if constexpr (F::rolling) store<R>(hr, k, res.hist.rolling);
        if (energy) {
          double ln = res.loss_normal, ls = res.loss_shear;
          contact::pending_dashpot_loss<D>(hd(k, 0), tdash ? load_at<D, 1>(hd, k) : Vec<D>::zero(), g.n, g.vrel, dt, ln, ls);
          if (dt > 0.0) {
            hd(k, 0) = res.dash_n;
            if (tdash)
              for (int d = 0; d < D; ++d) hd(k, 1 + d) = res.dash_t[d];
          }
          aux(k, kAuxNormal) = Shapes ? ln + rock_loss : ln;
          aux(k, kAuxShear) = ls;
          aux(k, kAuxSlip) = res.loss_slip;
          aux(k, kAuxRolling) = res.loss_rolling;
          aux(k, kAuxEnergy) = Shapes ? res.energy + b_energy : res.energy;
        }
      });
}

template <int D, class Space, class F> void pair_forces(EngineData<D, Space, F>& e, double dt) {
  if (e.p.has_polygons() || e.bonds.n > 0) pair_forces_launch<true>(e, dt);
  else pair_forces_launch<false>(e, dt);
}

}  // namespace rd
