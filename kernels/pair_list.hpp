// The Verlet pair list: cell grid (neighbor.hpp's scheme), binning, list build with history transfer, and the
// per-particle incidence rows that make the gather deterministic. Writes PairList; re-sorts Particles through
// particles.hpp; reads nothing else.
#pragma once
#include <algorithm>
#include <cmath>
#include <type_traits>

#include "kernels/particles.hpp"
#include "kernels/state.hpp"

namespace rd {

// Position of `key` in the sorted row pid[b, e), or -1.
template <class PID> KOKKOS_INLINE_FUNCTION int find_in_row(const PID& pid, int b, int e, long long key) {
  while (b < e) {
    const int m = (b + e) / 2;
    const long long v = pid(m);
    if (v == key) return m;
    if (v < key) b = m + 1;
    else e = m;
  }
  return -1;
}

// Chooses the small/large threshold from a radius histogram (see neighbor.hpp) and sizes the grid.
template <int D, class Space, class F> void setup_grid(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  using Mem = typename Space::memory_space;
  auto& L = e.pairs;
  const long long n_ = e.p.n;
  auto rad = e.p.radius;
  double rmin = 0.0, rmax = 0.0;
  Kokkos::parallel_reduce(
      "rd::radius_min", Policy(0, n_), KOKKOS_LAMBDA(const long long i, double& lo) { lo = rad(i) < lo ? rad(i) : lo; },
      Kokkos::Min<double>(rmin));
  Kokkos::parallel_reduce(
      "rd::radius_max", Policy(0, n_), KOKKOS_LAMBDA(const long long i, double& hi) { hi = rad(i) > hi ? rad(i) : hi; },
      Kokkos::Max<double>(rmax));
  if (n_ == 0) rmin = rmax = 1.0;
  constexpr int nb = 32;
  Kokkos::View<long long*, Mem> hist("rd::radius_hist", nb);
  const double lr = std::log(rmin), span = std::max(std::log(rmax) - lr, 1e-12);
  Kokkos::parallel_for(
      "rd::radius_hist", Policy(0, n_), KOKKOS_LAMBDA(const long long i) {
        int b = static_cast<int>((compat::log(rad(i)) - lr) / span * nb);
        b = b < 0 ? 0 : (b >= nb ? nb - 1 : b);
        Kokkos::atomic_fetch_add(&hist(b), 1ll);
      });
  auto hh = Kokkos::create_mirror_view(hist);
  Kokkos::deep_copy(hh, hist);
  const double skin = e.cfg.skin;
  auto edge = [&](int b) { return std::exp(lr + span * b / nb); };
  // Number density of a packed bed: solid fraction ~0.7 over the mean particle volume.
  double vol = 0.0;
  for (int b = 0; b < nb; ++b) {
    const double rc = 0.5 * (edge(b) + edge(b + 1));
    vol += hh(b) * (D == 2 ? 3.14159265358979323846 * rc * rc : 4.18879020478639 * rc * rc * rc);
  }
  const double rho = n_ > 0 ? 0.7 * n_ / vol : 1.0;
  double best = -1.0, best_th = rmax;
  for (int t = 1; t <= nb; ++t) {
    const double th = t == nb ? rmax : edge(t);
    const double h = 2.0 * th + skin;
    double cost = 0.0;
    for (int b = 0; b < nb; ++b) {
      const double rc = (b == nb - 1 && t == nb) ? rmax : 0.5 * (edge(b) + edge(b + 1));
      const bool large = b >= t;
      const double box = large ? 2.0 * (rc + rmax + skin) + h : 3.0 * h;
      cost += hh(b) * rho * std::pow(box, D);
    }
    if (best < 0.0 || cost < best) {
      best = cost;
      best_th = th;
    }
  }
  Grid<D>& g = L.grid;
  g.r_th = best_th;
  g.r_max = rmax;
  g.skin = skin;
  g.h = 2.0 * best_th + skin;
  // counted in doubles: a 1e6 m domain in cells of 1 cm overflows any integer (a 3D product of 1e24)
  auto cells = [&] {
    double total = 1;
    for (int d = 0; d < D; ++d) {
      g.lo[d] = e.cfg.domain_lo[d];
      const double nd = std::ceil((e.cfg.domain_hi[d] - e.cfg.domain_lo[d]) / g.h);
      g.ncell[d] = static_cast<int>(std::clamp(nd, 1.0, 1e9));
      total *= std::max(nd, 1.0);
    }
    return total;
  };
  double total = cells();
  // Huge mostly empty domains: coarsen rather than allocate more than ~4 cells per particle (+ slack).
  const double cap = 4.0 * static_cast<double>(n_) + 4096.0;
  while (total > cap) {
    g.h *= 1.25;
    total = cells();
  }
  g.r_th = std::min(g.r_max, 0.5 * (g.h - skin));  // a coarser grid admits more small particles
  const double rth = g.r_th;
  L.nlarge = 0;
  Kokkos::parallel_reduce(
      "rd::count_large", Policy(0, n_), KOKKOS_LAMBDA(const long long i, long long& c) { c += rad(i) > rth ? 1 : 0; }, L.nlarge);
  L.ncells = static_cast<int>(total);  // at most cap
  L.cell_start = typename PairList<D, Space>::template V1<int>("rd::cell_start", L.ncells + 1);
  L.cell_fill = typename PairList<D, Space>::template V1<int>("rd::cell_fill", L.ncells);
  L.cell_list = typename PairList<D, Space>::template V1<int>("rd::cell_list", n_);
}

// Every particle into its cell; each cell's members sorted by id.
template <int D, class Space, class F> void bin(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  auto& L = e.pairs;
  const Grid<D> g = L.grid;
  auto x = e.p.x;
  auto cof = L.cell_of;
  auto fill = L.cell_fill;
  auto start = L.cell_start;
  auto list = L.cell_list;
  auto id = e.p.id;
  Kokkos::deep_copy(fill, 0);
  Kokkos::parallel_for(
      "rd::bin_count", Policy(0, e.p.n), KOKKOS_LAMBDA(const long long i) {
        const int c = g.cell_of(load<D>(x, i));
        cof(i) = c;
        Kokkos::atomic_fetch_add(&fill(c), 1);
      });
  const int nc = L.ncells;
  Kokkos::parallel_scan(
      "rd::bin_scan", Policy(0, nc + 1), KOKKOS_LAMBDA(const int c, int& upd, const bool final) {
        const int cnt = c < nc ? fill(c) : 0;
        if (final) start(c) = upd;
        upd += cnt;
      });
  Kokkos::deep_copy(fill, 0);
  Kokkos::parallel_for(
      "rd::bin_fill", Policy(0, e.p.n), KOKKOS_LAMBDA(const long long i) {
        const int c = cof(i);
        const int s = Kokkos::atomic_fetch_add(&fill(c), 1);
        list(start(c) + s) = static_cast<int>(i);
      });
  Kokkos::parallel_for(
      "rd::bin_sort", Policy(0, nc), KOKKOS_LAMBDA(const int c) { sort_segment(list, start(c), start(c + 1), [&](int p) { return id(p); }); });
}

// Per particle: the pairs it belongs to, ordered by the other particle's id (deterministic gather).
template <int D, class Space, class F> void build_incidence(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  auto& L = e.pairs;
  auto rp = L.row_ptr;
  auto par = L.partner;
  auto own = L.owner;
  auto pid = L.partner_id;
  auto id = e.p.id;
  auto ip = L.inc_ptr;
  auto inc = L.inc;
  typename PairList<D, Space>::template V1<int> cnt_view("rd::inc_count", e.p.n);
  const long long n = e.p.n, m = L.npairs;
  Kokkos::parallel_for(
      "rd::inc_count", Policy(0, m), KOKKOS_LAMBDA(const long long k) { Kokkos::atomic_fetch_add(&cnt_view(par(k)), 1); });
  Kokkos::parallel_scan(
      "rd::inc_scan", Policy(0, n + 1), KOKKOS_LAMBDA(const long long i, int& upd, const bool final) {
        const int c = i < n ? (rp(i + 1) - rp(i)) + cnt_view(i) : 0;
        if (final) ip(i) = upd;
        upd += c;
      });
  Kokkos::deep_copy(cnt_view, 0);
  Kokkos::parallel_for(
      "rd::inc_fill_partner", Policy(0, m), KOKKOS_LAMBDA(const long long k) {
        const int j = par(k);
        const int s = Kokkos::atomic_fetch_add(&cnt_view(j), 1);
        inc(ip(j) + (rp(j + 1) - rp(j)) + s) = static_cast<int>(2 * k + 1);
      });
  Kokkos::parallel_for(
      "rd::inc_fill_owner", Policy(0, n), KOKKOS_LAMBDA(const long long i) {
        for (int k = rp(i); k < rp(i + 1); ++k) inc(ip(i) + (k - rp(i))) = 2 * k;
        sort_segment(inc, ip(i), ip(i + 1), [&](int s) { return (s & 1) ? id(own(s >> 1)) : pid(s >> 1); });
      });
}

// Springs (and the dashpot forces the energy bookkeeping carries) of the new list's pairs from the old list,
// found by (owner, partner id); new pairs start at zero.
template <int D, class Space, class F> void transfer_history(EngineData<D, Space, F>& e, bool permuted) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  auto& L = e.pairs;
  auto own = L.owner;
  auto pid = L.partner_id;
  auto orp = L.old_row_ptr;
  auto opid = L.old_partner_id;
  auto hs = L.hist_s, ohs = L.old_hist_s;
  auto hr = L.hist_r, ohr = L.old_hist_r;
  auto hd = L.hist_d, ohd = L.old_hist_d;
  const bool energy = e.cfg.track_energy;
  auto perm = L.perm;
  const bool have_old = L.old_npairs > 0 && opid.extent(0) > 0;
  Kokkos::parallel_for(
      "rd::history_transfer", Policy(0, L.npairs), KOKKOS_LAMBDA(const long long k) {
        (void)hs;  // nvcc: an extended lambda may not first-capture a variable inside if constexpr
        (void)ohs;
        (void)hr;
        (void)ohr;
        int found = -1;
        if (have_old) {
          const int i = own(k);
          const int oi = permuted ? perm(i) : i;
          found = find_in_row(opid, orp(oi), orp(oi + 1), pid(k));
        }
        if constexpr (F::history)
          for (int d = 0; d < D; ++d) hs(k, d) = found >= 0 ? ohs(found, d) : 0.0;
        if constexpr (F::rolling)
          for (int d = 0; d < rot_dim(D); ++d) hr(k, d) = found >= 0 ? ohr(found, d) : 0.0;
        if (energy)
          for (int d = 0; d <= D; ++d) hd(k, d) = found >= 0 ? ohd(found, d) : 0.0;
      });
}

// Builds the pair list at the current positions (re-sorting the particles first when asked) and carries
// contact history over. Afterwards the near-wall mask is stale (the caller marks it).
template <int D, class Space, class F> void build_pairs(EngineData<D, Space, F>& e, bool resort_now) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  auto& L = e.pairs;
  bin(e);
  const bool permuted = resort_now && e.p.n > 0;
  if (permuted) {
    Kokkos::deep_copy(L.perm, L.cell_list);
    resort_particles(e, L.perm);
    bin(e);
  }
  // keep the old list for the history transfer
  std::swap(L.row_ptr, L.old_row_ptr);
  std::swap(L.partner_id, L.old_partner_id);
  std::swap(L.hist_s, L.old_hist_s);
  std::swap(L.hist_r, L.old_hist_r);
  std::swap(L.hist_d, L.old_hist_d);
  L.old_npairs = L.npairs;

  const Grid<D> g = L.grid;
  auto x = e.p.x;
  auto rad = e.p.radius;
  auto id = e.p.id;
  auto start = L.cell_start;
  auto list = L.cell_list;
  auto rp = L.row_ptr;
  const long long n = e.p.n;
  auto body = e.p.body;
  const bool clumps = e.bodies.n > 0;  // pebbles of one body never contact each other
  auto accept = [=] KOKKOS_FUNCTION(int i, int j) {
    if (j == i || !g.owns(rad(i), id(i), rad(j), id(j))) return false;
    if (clumps && body(i) >= 0 && body(i) == body(j)) return false;
    double d2 = 0.0;
    for (int d = 0; d < D; ++d) d2 += (x(j, d) - x(i, d)) * (x(j, d) - x(i, d));
    const double c = rad(i) + rad(j) + g.skin;
    return d2 < c * c;
  };
  Kokkos::parallel_for(
      "rd::pairs_count", Policy(0, n), KOKKOS_LAMBDA(const long long i) {
        int cnt = 0;
        g.visit(load<D>(x, i), g.reach(rad(i)), start, list, [&](int j) {
          if (accept(static_cast<int>(i), j)) ++cnt;
        });
        rp(i + 1) = cnt;
      });
  Kokkos::parallel_scan(
      "rd::pairs_scan", Policy(0, n + 1), KOKKOS_LAMBDA(const long long i, int& upd, const bool final) {
        const int cnt = i < n ? rp(i + 1) : 0;
        if (final) rp(i) = upd;
        upd += cnt;
      });
  int m = 0;
  Kokkos::deep_copy(m, Kokkos::subview(rp, n));
  e.traffic.add(sizeof(int));
  L.npairs = m;
  // Capacity with 25 % slack. The history set was swapped with the old list's and may be smaller.
  const long long cap = static_cast<long long>(m * 1.25) + 64;
  auto fit = [&](auto& view, long long need, long long size) {
    using T = std::decay_t<decltype(view)>;
    if (static_cast<long long>(view.extent(0)) < need) view = T(view.label().empty() ? "rd::pairs" : view.label(), size);
  };
  fit(L.partner_id, m, cap);
  fit(L.hist_s, m, cap);
  fit(L.hist_r, m, cap);
  if (e.cfg.track_energy) fit(L.hist_d, m, cap);
  fit(L.partner, m, cap);
  fit(L.owner, m, cap);
  fit(L.result, m, cap);
  fit(L.aux, m, cap);
  fit(L.inc, 2 * m, 2 * cap);
  auto par = L.partner;
  auto own = L.owner;
  auto pid = L.partner_id;
  Kokkos::parallel_for(
      "rd::pairs_fill", Policy(0, n), KOKKOS_LAMBDA(const long long i) {
        int pos = rp(i);
        g.visit(load<D>(x, i), g.reach(rad(i)), start, list, [&](int j) {
          if (accept(static_cast<int>(i), j)) par(pos++) = j;
        });
        sort_segment(par, rp(i), rp(i + 1), [&](int j) { return id(j); });
        for (int k = rp(i); k < rp(i + 1); ++k) {
          own(k) = static_cast<int>(i);
          pid(k) = id(par(k));
        }
      });
  build_incidence(e);
  transfer_history(e, permuted);
  Kokkos::deep_copy(L.xref, e.p.x);
  ++L.rebuilds;
}

}  // namespace rd
