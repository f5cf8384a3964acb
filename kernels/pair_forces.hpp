// Pair forces: one contact-law evaluation per listed pair (orientation fixed by the ownership rule), into the
// pair list's per-pair arrays (result row, springs, losses). Reads particle state; writes only PairList's
// per-pair arrays. The per-particle sum is the gather's (gather.hpp).
#pragma once
#include "kernels/state.hpp"

namespace rd {

// dt = 0 evaluates the forces without advancing the springs (nor the dashpot forces the losses' second half needs).
//
// Energy: a dashpot's loss over a step is F_d . v_rel dt at the full-step velocity, the mean of the half-step
// velocities before and after (velocity Verlet); booked half now, half at the next evaluation (hist_d).
template <int D, class Space, class F> void pair_forces(EngineData<D, Space, F>& e, double dt) {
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
  Kokkos::parallel_for(
      "rd::pair_forces", Policy(0, e.pairs.npairs), KOKKOS_LAMBDA(const long long k) {
        (void)w;  // nvcc: an extended lambda may not first-capture a variable inside if constexpr
        (void)hs;
        (void)hr;
        const int i = own(k), j = par(k);
        Vec<D> dx;
        for (int d = 0; d < D; ++d) dx[d] = x(j, d) - x(i, d);
        const double dist2 = norm2(dx);
        const double rs = rad(i) + rad(j);
        if (dist2 >= rs * rs) {
          store<D>(pr, k, Vec<D>::zero());
          if constexpr (F::rotation) {
            store_at<R, kTi>(pr, k, Vec<R>::zero());
            store_at<R, kTj>(pr, k, Vec<R>::zero());
          }
          // the history arrays of features a kernel lacks stay zero: they are never written
          if constexpr (F::history) store<D>(hs, k, Vec<D>::zero());
          if constexpr (F::rolling) store<R>(hr, k, Vec<R>::zero());
          if (energy) {
            for (int c = 0; c < kAuxColumns; ++c) aux(k, c) = 0.0;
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
        g.r_i = rad(i);
        g.r_j = rad(j);
        const double inv_i = inv_mass(i), inv_j = inv_mass(j);
        // two fixed particles: their relative motion is prescribed, but the dashpot still needs a finite mass
        g.m_c = inv_i + inv_j > 0.0 ? 1.0 / (inv_i + inv_j) : mass(i) * mass(j) / (mass(i) + mass(j));
        g.vrel = load<D>(v, j) - load<D>(v, i);
        g.wrel = Vec<R>::zero();
        if constexpr (F::rotation) {
          const Vec<R> wi = load<R>(w, i), wj = load<R>(w, j);
          g.vrel += cross(wj, (-(g.r_j - 0.5 * g.overlap)) * g.n) - cross(wi, (g.r_i - 0.5 * g.overlap) * g.n);
          g.wrel = wj - wi;
        }
        contact::History<D> h;
        h.shear = load<D>(hs, k);
        h.rolling = load<R>(hr, k);
        const auto res = contact::evaluate<D, F>(pick_params<F>(table, nmat, mat(i), mat(j)), g, h, thick, dt, energy);
        store<D>(pr, k, res.f_i);
        if constexpr (F::rotation) {
          store_at<R, kTi>(pr, k, res.t_i);
          store_at<R, kTj>(pr, k, res.t_j);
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
          aux(k, kAuxNormal) = ln;
          aux(k, kAuxShear) = ls;
          aux(k, kAuxSlip) = res.loss_slip;
          aux(k, kAuxRolling) = res.loss_rolling;
          aux(k, kAuxEnergy) = res.energy;
        }
      });
}

}  // namespace rd
