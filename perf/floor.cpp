// The floor kernel of issue 15 item 1: the least a DEM step on the peers' beds has to do, written only to be
// timed beside rollerdem's full kernel and the peers (perf/peers/run.sh). It shares no code with the engine.
//
//   build/perf/rollerdem_floor --scene s2d-gravity|s2d-plate|s3d --bed FILE [--steps N] [--threads N] [--batch W]
//                              [--tsv FILE]
//
// What it does, and nothing more: a half Verlet list (pairs within r_i + r_j + skin, owner the lower index, rows
// sorted by partner) rebuilt when a particle has moved half the skin; LAMMPS's gran/hooke/history contact (normal
// spring and damping per unit effective mass, tangential spring with history projected into the contact plane
// without keeping its length, Coulomb limit on the total normal force, no tangential damping) with rotation;
// per-pair results summed per particle in a fixed order (by the other particle's index), so a run is the same on
// any thread count; planar walls with the same law (LAMMPS's wall/gran, a spring per particle and wall: the issue's
// floor had frictionless walls, under which these beds, settled against friction, slump, and its contacts and
// kinetic energy cannot be checked against the peers'); velocity Verlet. No re-sorting, no rolling resistance, no energy terms, no measurements. Its
// contacts and kinetic energy are printed beside LAMMPS's (perf/peers/compare.py). `--batch 2` (or 4) runs the same
// pair law in packed SSE2 lanes (pairs_batched), bitwise the same results: how much a vectorised pair kernel gains
// on this CPU with the portable instruction set.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <Kokkos_Core.hpp>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include "backends/compat.hpp"

namespace {

namespace compat = rd::compat;

using Exec = Kokkos::DefaultExecutionSpace;
using Policy = Kokkos::RangePolicy<Exec, Kokkos::IndexType<int>>;
using V1 = Kokkos::View<double*>;
using V2 = Kokkos::View<double**>;
using I1 = Kokkos::View<int*>;

#if defined(__SSE2__) && !defined(__CUDACC__) && !defined(__HIPCC__)
#define ROLLERDEM_FLOOR_SIMD 1
#include <emmintrin.h>
// W doubles in packed registers (GCC's and Clang's vector extension: arithmetic, comparisons giving lane masks, and
// `mask ? a : b` lane by lane)
template <int W> struct LanesOf {
  typedef double type __attribute__((vector_size(8 * W)));
};
template <int W> using Lanes = typename LanesOf<W>::type;
// sqrtpd on each pair of lanes (the extension has no square root); by reference, so no function passes a 32-byte
// vector in registers the portable ABI lacks
template <int W> KOKKOS_FORCEINLINE_FUNCTION void lanes_sqrt(const Lanes<W>& a, Lanes<W>& out) {
  for (int l = 0; l < W; l += 2) {
    const __m128d h = _mm_sqrt_pd(__m128d{a[l], a[l + 1]});
    out[l] = h[0], out[l + 1] = h[1];
  }
}
#else
#define ROLLERDEM_FLOOR_SIMD 0
#endif

struct Physics {
  double kn, kt, gn, mu, dt, density, g = 9.81, skin = 0.001;
  double wall_lo[3], wall_hi[3];  // planes at lo/hi per axis (hi < lo: none)
  bool plate = false;             // 2D: a top plate y = y0 - 2 mm (1 - cos(2 pi 25 t)), LAMMPS's wiggle
};

// Sorts v[b, e) by v (rows and cells are short).
KOKKOS_INLINE_FUNCTION void sort_ints(const I1& v, int b, int e) {
  for (int s = b + 1; s < e; ++s) {
    const int item = v(s);
    int t = s - 1;
    while (t >= b && v(t) > item) {
      v(t + 1) = v(t);
      --t;
    }
    v(t + 1) = item;
  }
}

// LAMMPS's gran/hooke/history between i and j (a wall: r_j = 0, w_j = 0, m_eff = m_i), del = x_i - x_j with |del| <
// r_i + r_j, vr = v_i - v_j, wsum = r_i w_i + r_j w_j (3 components; 2D: z only). Advances the spring s (D
// components) and returns the force on i and the torque vector rinv (del x f_s) (i takes -r_i of it, j -r_j).
template <int D>
KOKKOS_INLINE_FUNCTION void hooke(const Physics& p, const double* del, double r2, double rsum, const double* vr, const double* wsum, double meff, double* s,
                                  double* f, double* tor) {
  const double dist = compat::sqrt(r2), rinv = 1.0 / dist, rsqinv = rinv * rinv;
  double vnnr = 0;
  for (int d = 0; d < D; ++d) vnnr += vr[d] * del[d];
  const double ccel = p.kn * (rsum - dist) * rinv - meff * p.gn * vnnr * rsqinv;
  double wr[3], vtr[3] = {0, 0, 0};
  for (int c = 0; c < 3; ++c) wr[c] = wsum[c] * rinv;
  for (int d = 0; d < D; ++d) vtr[d] = vr[d] - del[d] * vnnr * rsqinv;
  vtr[0] -= del[2] * wr[1] - del[1] * wr[2];
  vtr[1] -= del[0] * wr[2] - del[2] * wr[0];
  vtr[2] -= D == 3 ? del[1] * wr[0] - del[0] * wr[1] : 0.0;
  double rsht = 0, fs[3] = {0, 0, 0}, fs2 = 0;
  for (int d = 0; d < D; ++d) s[d] += vtr[d] * p.dt, rsht += s[d] * del[d];
  for (int d = 0; d < D; ++d) s[d] -= rsht * rsqinv * del[d], fs[d] = -p.kt * s[d], fs2 += fs[d] * fs[d];
  const double fn = p.mu * compat::fabs(ccel * dist);
  if (fs2 > fn * fn) {
    const double scale = fn / compat::sqrt(fs2);
    for (int d = 0; d < D; ++d) s[d] *= scale, fs[d] *= scale;
  }
  for (int d = 0; d < D; ++d) f[d] = del[d] * ccel + fs[d];
  tor[0] = rinv * (del[1] * fs[2] - del[2] * fs[1]);
  tor[1] = rinv * (del[2] * fs[0] - del[0] * fs[2]);
  tor[2] = rinv * (del[0] * fs[1] - del[1] * fs[0]);
}

// The cell grid as a device lambda sees it (nvcc: an extended lambda cannot be generic, so the cell loop is a
// member template here).
template <int D> struct Cells {
  V2 x;
  V1 r;
  I1 start, list;
  double lo[D], h, skin;
  int n[D];
  KOKKOS_INLINE_FUNCTION int coord(double y, int d) const {
    const int c = static_cast<int>((y - lo[d]) / h);
    return c < 0 ? 0 : (c >= n[d] ? n[d] - 1 : c);
  }
  // fn(j) for every j > i within r_i + r_j + skin of i, in the 3^D cells around i's
  template <class Fn> KOKKOS_INLINE_FUNCTION void visit(int i, Fn&& fn) const {
    int a[3] = {0, 0, 0}, b[3] = {0, 0, 0};
    for (int d = 0; d < D; ++d) a[d] = coord(x(i, d) - h, d), b[d] = coord(x(i, d) + h, d);
    for (int cz = (D == 3 ? a[2] : 0); cz <= (D == 3 ? b[2] : 0); ++cz)
      for (int cy = a[1]; cy <= b[1]; ++cy)
        for (int cx = a[0]; cx <= b[0]; ++cx) {
          const int c = D == 3 ? (cz * n[1] + cy) * n[0] + cx : cy * n[0] + cx;
          for (int s = start(c); s < start(c + 1); ++s) {
            const int j = list(s);
            if (j <= i) continue;
            double d2 = 0;
            for (int d = 0; d < D; ++d) d2 += (x(j, d) - x(i, d)) * (x(j, d) - x(i, d));
            const double cut = r(i) + r(j) + skin;
            if (d2 < cut * cut) fn(j);
          }
        }
  }
};

template <int D> struct Floor {
  static constexpr int R = D == 3 ? 3 : 1;  // rotational components
  static constexpr int C = D + 2 * R;       // a pair's result: force on the owner, torque on each
  Physics ph;
  int n = 0, m = 0;
  V2 x, v, f, w, t, x0, shear, old_shear, res;
  Kokkos::View<double***> wall_shear;  // per particle and wall slot (2 d + hi; 2D plate: 3)
  V1 r, mass, inertia;
  I1 cell_start, cell_list, cell_of, rp, old_rp, par, old_par, own, inc_ptr, inc, cnt;
  double lo[D], h = 0;
  int nc[D];
  double plate_y0 = 0, time = 0;
  long long builds = 1;
  int batch = 1;  // pairs per pair-kernel thread: 1 scalar, 2 or 4 in SIMD lanes

  explicit Floor(const Physics& p, const std::vector<double>& rows, int batch_width) : ph(p), batch(batch_width) {
    n = static_cast<int>(rows.size() / (D + 1));
    x = V2("x", n, D), v = V2("v", n, D), f = V2("f", n, D), x0 = V2("x0", n, D);
    w = V2("w", n, R), t = V2("t", n, R), r = V1("r", n), mass = V1("m", n), inertia = V1("I", n);
    wall_shear = Kokkos::View<double***>("wall_shear", n, 2 * D, D);
    auto hx = Kokkos::create_mirror_view(x);
    auto hr = Kokkos::create_mirror_view(r);
    double rmax = 0, top = -1e300;
    for (int d = 0; d < D; ++d) lo[d] = 1e300;
    for (int i = 0; i < n; ++i) {  // setup from the file, before any kernel
      for (int d = 0; d < D; ++d) hx(i, d) = rows[i * (D + 1) + d], lo[d] = std::min(lo[d], hx(i, d));
      hr(i) = rows[i * (D + 1) + D];
      rmax = std::max(rmax, hr(i));
      top = std::max(top, hx(i, D - 1) + hr(i));
    }
    Kokkos::deep_copy(x, hx);
    Kokkos::deep_copy(r, hr);
    plate_y0 = top;
    set_masses();
    h = 2 * rmax + ph.skin;
    int total = 1;
    for (int d = 0; d < D; ++d) {  // up to the walls, or 0.5 m above the bed (cells clamp what flies higher)
      lo[d] -= rmax;
      const double hi = ph.wall_hi[d] > ph.wall_lo[d] ? ph.wall_hi[d] + rmax : top + 0.5;
      nc[d] = std::max(1, static_cast<int>(std::ceil((hi - lo[d]) / h)));
      total *= nc[d];
    }
    cell_start = I1("cs", total + 1), cell_list = I1("cl", n), cell_of = I1("co", n), cnt = I1("cnt", std::max(n, total));
    rp = I1("rp", n + 1), old_rp = I1("orp", n + 1), inc_ptr = I1("ip", n + 1);
    build();
    forces();
  }

  // (nvcc: a constructor cannot enclose a device lambda)
  void set_masses() {
    const double rho = ph.density;
    auto rr = r;
    auto ms = mass, in = inertia;
    Kokkos::parallel_for("floor::mass", Policy(0, n), KOKKOS_LAMBDA(int i) {
      const double a = rr(i);
      ms(i) = D == 3 ? rho * 4.18879020478639 * a * a * a : rho * 3.14159265358979 * a * a;
      in(i) = (D == 3 ? 0.4 : 0.5) * ms(i) * a * a;
    });
  }

  void build() {
    const int nn = n;
    Cells<D> cells{x, r, cell_start, cell_list, {}, h, ph.skin, {}};
    for (int d = 0; d < D; ++d) cells.n[d] = nc[d], cells.lo[d] = lo[d];
    const int total = cell_start.extent_int(0) - 1;
    auto xx = x;
    auto co = cell_of, cs = cell_start, cl = cell_list, ct = cnt;
    Kokkos::deep_copy(ct, 0);
    Kokkos::parallel_for("floor::bin", Policy(0, nn), KOKKOS_LAMBDA(int i) {
      int c = 0;
      for (int d = D - 1; d >= 0; --d) c = c * cells.n[d] + cells.coord(xx(i, d), d);
      co(i) = c;
      Kokkos::atomic_fetch_add(&ct(c), 1);
    });
    Kokkos::parallel_scan("floor::bin_scan", Policy(0, total + 1), KOKKOS_LAMBDA(int c, int& u, bool fin) {
      const int k = c < total ? ct(c) : 0;
      if (fin) cs(c) = u;
      u += k;
    });
    Kokkos::deep_copy(ct, 0);
    Kokkos::parallel_for("floor::bin_fill", Policy(0, nn), KOKKOS_LAMBDA(int i) { cl(cs(co(i)) + Kokkos::atomic_fetch_add(&ct(co(i)), 1)) = i; });
    Kokkos::parallel_for("floor::bin_sort", Policy(0, total), KOKKOS_LAMBDA(int c) { sort_ints(cl, cs(c), cs(c + 1)); });
    std::swap(rp, old_rp), std::swap(par, old_par), std::swap(shear, old_shear);
    auto row = rp;
    // pairs of i (Cells::visit): counted, then filled
    Kokkos::parallel_for("floor::pairs_count", Policy(0, nn), KOKKOS_LAMBDA(int i) {
      int k = 0;
      cells.visit(i, [&](int) { ++k; });
      row(i + 1) = k;
    });
    Kokkos::parallel_scan("floor::pairs_scan", Policy(0, nn + 1), KOKKOS_LAMBDA(int i, int& u, bool fin) {
      const int k = i < nn ? row(i + 1) : 0;
      if (fin) row(i) = u;
      u += k;
    });
    Kokkos::deep_copy(m, Kokkos::subview(row, nn));
    if (par.extent_int(0) < m || shear.extent_int(0) < m) {  // room for 25 % more pairs, so that a rebuild seldom allocates
      const int cap = m + m / 4 + 64;
      par = I1("par", cap), own = I1("own", cap), shear = V2("shear", cap, D), res = V2("res", cap, C), inc = I1("inc", 2 * cap);
    }
    auto pr = par, ow = own;
    Kokkos::parallel_for("floor::pairs_fill", Policy(0, nn), KOKKOS_LAMBDA(int i) {
      int k = row(i);
      cells.visit(i, [&](int j) { pr(k++) = j; });
      sort_ints(pr, row(i), row(i + 1));
      for (int q = row(i); q < row(i + 1); ++q) ow(q) = i;
    });
    // history by (owner, partner) from the old rows
    auto sh = shear, osh = old_shear;
    auto orow = old_rp, opr = old_par;
    const bool have_old = osh.extent(0) > 0;
    Kokkos::parallel_for("floor::history", Policy(0, m), KOKKOS_LAMBDA(int k) {
      int b = have_old ? orow(ow(k)) : 0, e = have_old ? orow(ow(k) + 1) : 0, found = -1;
      while (b < e) {
        const int mid = (b + e) / 2;
        if (opr(mid) == pr(k)) {
          found = mid;
          break;
        }
        if (opr(mid) < pr(k)) b = mid + 1;
        else e = mid;
      }
      for (int d = 0; d < D; ++d) sh(k, d) = found >= 0 ? osh(found, d) : 0.0;
    });
    // incidence: per particle its pairs (2k owner, 2k + 1 partner) by the other particle's index
    auto ip = inc_ptr, ic = inc;
    Kokkos::deep_copy(ct, 0);
    Kokkos::parallel_for("floor::inc_count", Policy(0, m), KOKKOS_LAMBDA(int k) { Kokkos::atomic_fetch_add(&ct(pr(k)), 1); });
    Kokkos::parallel_scan("floor::inc_scan", Policy(0, nn + 1), KOKKOS_LAMBDA(int i, int& u, bool fin) {
      const int k = i < nn ? row(i + 1) - row(i) + ct(i) : 0;
      if (fin) ip(i) = u;
      u += k;
    });
    Kokkos::deep_copy(ct, 0);
    Kokkos::parallel_for("floor::inc_partner", Policy(0, m), KOKKOS_LAMBDA(int k) {
      const int j = pr(k);
      ic(ip(j) + row(j + 1) - row(j) + Kokkos::atomic_fetch_add(&ct(j), 1)) = 2 * k + 1;
    });
    Kokkos::parallel_for("floor::inc_owner", Policy(0, nn), KOKKOS_LAMBDA(int i) {
      for (int k = row(i); k < row(i + 1); ++k) ic(ip(i) + k - row(i)) = 2 * k;
      for (int s = ip(i) + 1; s < ip(i + 1); ++s) {  // by the other particle's index
        const int item = ic(s), key = (item & 1) ? ow(item >> 1) : pr(item >> 1);
        int q = s - 1;
        while (q >= ip(i) && ((ic(q) & 1) ? ow(ic(q) >> 1) : pr(ic(q) >> 1)) > key) ic(q + 1) = ic(q), --q;
        ic(q + 1) = item;
      }
    });
    Kokkos::deep_copy(x0, x);
  }

#if ROLLERDEM_FLOOR_SIMD
  // The pair kernel in packed SSE2 lanes (--batch W, W = 2 or 4 lanes per vector; GCC's vector extension: divpd,
  // sqrtpd, a 4-lane vector as two). A thread takes a chunk of kChunk pairs: the distance test per pair (a pair
  // not touching stores its zeros at once), the touching ones packed into lanes, then the law in stages, each a
  // loop over the chunk's vectors, so that the square roots and divisions of successive vectors overlap instead
  // of forming one chain per pair. The same operations in the same order per pair as hooke(), so the results are
  // bitwise those of --batch 1 (SSE2 has no fused multiply-add to change them).
  static constexpr int kChunk = 32;
  template <int W> void pairs_batched() const {
    using V = Lanes<W>;
    constexpr int NV = kChunk / W;
    const Physics p = ph;
    auto xx = x, vv = v, ww = w, sh = shear, rs = res;
    auto rr = r, ms = mass;
    auto pr = par, ow = own;
    const int mm = m;
    Kokkos::parallel_for("floor::pair_batched", Policy(0, (mm + kChunk - 1) / kChunk), KOKKOS_LAMBDA(int b) {
      // (not zeroed: only the lanes filled below are read)
      V del[3][NV], vr[3][NV], wsum[3][NV], s[3][NV], rsum[NV], mi[NV], mj[NV], ri[NV], rj[NV];
      int slot[kChunk], idle[kChunk], nt = 0, ni = 0;
      const int e = (b + 1) * kChunk < mm ? (b + 1) * kChunk : mm;
      for (int k = b * kChunk; k < e; ++k) {  // the distance test; touching pairs packed into lanes, without a branch
        const int i = ow(k), j = pr(k), q = nt / W, l = nt % W;
        double r2 = 0;
        for (int d = 0; d < D; ++d) del[d][q][l] = xx(i, d) - xx(j, d), r2 += del[d][q][l] * del[d][q][l];
        for (int d = 0; d < D; ++d) vr[d][q][l] = vv(i, d) - vv(j, d), s[d][q][l] = sh(k, d);
        for (int c = 0; c < R; ++c) wsum[D == 3 ? c : 2][q][l] = rr(i) * ww(i, c) + rr(j) * ww(j, c);
        ri[q][l] = rr(i), rj[q][l] = rr(j), mi[q][l] = ms(i), mj[q][l] = ms(j), rsum[q][l] = rr(i) + rr(j);
        const int on = r2 < rsum[q][l] * rsum[q][l];
        slot[nt] = k, idle[ni] = k, nt += on, ni += 1 - on;
      }
      for (int u = 0; u < ni; ++u) {  // pairs not touching: no force, no spring
        for (int d = 0; d < D; ++d) sh(idle[u], d) = 0.0;
        for (int c = 0; c < C; ++c) rs(idle[u], c) = 0.0;
      }
      const int nv = (nt + W - 1) / W;
      for (int u = nt; u < nv * W; ++u) {  // the last vector's empty lanes: lane 0's geometry at rest, not stored
        const int q = u / W, l = u % W;
        for (int d = 0; d < D; ++d) del[d][q][l] = del[d][0][0], vr[d][q][l] = 0, s[d][q][l] = 0;
        for (int c = 0; c < R; ++c) wsum[D == 3 ? c : 2][q][l] = 0;
        ri[q][l] = ri[0][0], rj[q][l] = rj[0][0], mi[q][l] = mi[0][0], mj[q][l] = mj[0][0], rsum[q][l] = rsum[0][0];
      }
      for (int q = 0; D == 2 && q < nv; ++q)  // 2D: the components the 3D formulas read as zero
        del[2][q] = vr[2][q] = s[2][q] = wsum[0][q] = wsum[1][q] = V{};
      V dist[NV], rinv[NV], rsqinv[NV], ccel[NV], fn[NV], fs[3][NV], fs2[NV];
      for (int q = 0; q < nv; ++q) {  // the divider's first work: distance, 1/d, effective mass
        V r2 = del[0][q] * del[0][q];
        for (int d = 1; d < D; ++d) r2 += del[d][q] * del[d][q];
        lanes_sqrt<W>(r2, dist[q]);
        rinv[q] = 1.0 / dist[q], rsqinv[q] = rinv[q] * rinv[q];
        mi[q] = mi[q] * mj[q] / (mi[q] + mj[q]);  // now the effective mass
      }
      for (int q = 0; q < nv; ++q) {  // normal force, the spring's increment and rotation, Coulomb's test
        V vnnr = vr[0][q] * del[0][q];
        for (int d = 1; d < D; ++d) vnnr += vr[d][q] * del[d][q];
        ccel[q] = p.kn * (rsum[q] - dist[q]) * rinv[q] - mi[q] * p.gn * vnnr * rsqinv[q];
        V wr[3], vtr[3] = {};
        for (int c = 0; c < 3; ++c) wr[c] = wsum[c][q] * rinv[q];
        for (int d = 0; d < D; ++d) vtr[d] = vr[d][q] - del[d][q] * vnnr * rsqinv[q];
        vtr[0] -= del[2][q] * wr[1] - del[1][q] * wr[2];
        vtr[1] -= del[0][q] * wr[2] - del[2][q] * wr[0];
        if (D == 3) vtr[2] -= del[1][q] * wr[0] - del[0][q] * wr[1];
        V rsht = {};
        fs2[q] = fs[2][q] = V{};
        for (int d = 0; d < D; ++d) s[d][q] += vtr[d] * p.dt, rsht += s[d][q] * del[d][q];
        for (int d = 0; d < D; ++d) s[d][q] -= rsht * rsqinv[q] * del[d][q], fs[d][q] = -p.kt * s[d][q], fs2[q] += fs[d][q] * fs[d][q];
        const V fnormal = p.mu * (ccel[q] * dist[q]);
        fn[q] = fnormal < 0.0 ? -fnormal : fnormal;
      }
      for (int q = 0; q < nv; ++q) {  // the Coulomb cap (a root and a division), the results
        const auto sl = fs2[q] > fn[q] * fn[q];
        V root;
        lanes_sqrt<W>(sl ? fs2[q] : V{} + 1.0, root);
        const V scale = fn[q] / root;
        for (int d = 0; d < D; ++d) s[d][q] = sl ? s[d][q] * scale : s[d][q], fs[d][q] = sl ? fs[d][q] * scale : fs[d][q];
      }
      for (int u = 0; u < nt; ++u) {  // store
        const int q = u / W, l = u % W, k = slot[u];
        for (int d = 0; d < D; ++d) sh(k, d) = s[d][q][l], rs(k, d) = del[d][q][l] * ccel[q][l] + fs[d][q][l];
        const double tor[3] = {rinv[q][l] * (del[1][q][l] * fs[2][q][l] - del[2][q][l] * fs[1][q][l]),
                               rinv[q][l] * (del[2][q][l] * fs[0][q][l] - del[0][q][l] * fs[2][q][l]),
                               rinv[q][l] * (del[0][q][l] * fs[1][q][l] - del[1][q][l] * fs[0][q][l])};
        for (int c = 0; c < R; ++c) rs(k, D + c) = -ri[q][l] * tor[D == 3 ? c : 2], rs(k, D + R + c) = -rj[q][l] * tor[D == 3 ? c : 2];
      }
    });
  }
#endif

  // Pair results, then per particle: its pairs in order, the walls, gravity.
  void forces() {
    const Physics p = ph;
    auto xx = x, vv = v, ww = w, ff = f, tt = t, sh = shear, rs = res;
    auto rr = r, ms = mass;
    auto pr = par, ow = own, ip = inc_ptr, ic = inc;
    auto wsh = wall_shear;
#if ROLLERDEM_FLOOR_SIMD
    if (batch == 2) pairs_batched<2>();
    else if (batch == 4) pairs_batched<4>();
    else
#endif
      Kokkos::parallel_for("floor::pair", Policy(0, m), KOKKOS_LAMBDA(int k) {
      const int i = ow(k), j = pr(k);
      double del[3] = {0, 0, 0}, r2 = 0;
      for (int d = 0; d < D; ++d) del[d] = xx(i, d) - xx(j, d), r2 += del[d] * del[d];
      const double rsum = rr(i) + rr(j);
      if (r2 >= rsum * rsum) {
        for (int d = 0; d < D; ++d) sh(k, d) = 0.0;
        for (int c = 0; c < C; ++c) rs(k, c) = 0.0;
        return;
      }
      double vr[3] = {0, 0, 0}, ws[3] = {0, 0, 0}, sp[3] = {0, 0, 0}, fo[3], tor[3];
      for (int d = 0; d < D; ++d) vr[d] = vv(i, d) - vv(j, d), sp[d] = sh(k, d);
      for (int c = 0; c < R; ++c) ws[D == 3 ? c : 2] = rr(i) * ww(i, c) + rr(j) * ww(j, c);
      hooke<D>(p, del, r2, rsum, vr, ws, ms(i) * ms(j) / (ms(i) + ms(j)), sp, fo, tor);
      for (int d = 0; d < D; ++d) sh(k, d) = sp[d], rs(k, d) = fo[d];
      for (int c = 0; c < R; ++c) rs(k, D + c) = -rr(i) * tor[D == 3 ? c : 2], rs(k, D + R + c) = -rr(j) * tor[D == 3 ? c : 2];
    });
    const double plate = p.plate ? plate_y0 - 0.002 * (1.0 - std::cos(2.0 * 3.14159265358979 * 25.0 * time)) : 1e300;
    const double plate_v = p.plate ? -0.002 * 2.0 * 3.14159265358979 * 25.0 * std::sin(2.0 * 3.14159265358979 * 25.0 * time) : 0.0;
    Kokkos::parallel_for("floor::gather", Policy(0, n), KOKKOS_LAMBDA(int i) {
      double fi[3] = {0, 0, 0}, ti[3] = {0, 0, 0};
      for (int s = ip(i); s < ip(i + 1); ++s) {
        const int k = ic(s) >> 1;
        const bool partner = ic(s) & 1;
        for (int d = 0; d < D; ++d) fi[d] += partner ? -rs(k, d) : rs(k, d);
        for (int c = 0; c < R; ++c) ti[c] += rs(k, D + (partner ? R : 0) + c);
      }
      auto wall = [&](int slot, int d, double gap, double sign, double wv) {  // a plane, its normal sign along axis d
        if (gap >= rr(i)) {
          for (int q = 0; q < D; ++q) wsh(i, slot, q) = 0.0;
          return;
        }
        double del[3] = {0, 0, 0}, vr[3] = {0, 0, 0}, ws[3] = {0, 0, 0}, sp[3] = {0, 0, 0}, fo[3], tor[3];
        del[d] = sign * gap;
        for (int q = 0; q < D; ++q) vr[q] = vv(i, q), sp[q] = wsh(i, slot, q);
        vr[d] -= wv;
        for (int c = 0; c < R; ++c) ws[D == 3 ? c : 2] = rr(i) * ww(i, c);
        hooke<D>(p, del, gap * gap, rr(i), vr, ws, ms(i), sp, fo, tor);
        for (int q = 0; q < D; ++q) wsh(i, slot, q) = sp[q], fi[q] += fo[q];
        for (int c = 0; c < R; ++c) ti[c] -= rr(i) * tor[D == 3 ? c : 2];
      };
      for (int d = 0; d < D; ++d) {
        if (p.wall_lo[d] <= p.wall_hi[d] || d == D - 1) wall(2 * d, d, xx(i, d) - p.wall_lo[d], 1.0, 0.0);
        if (p.wall_lo[d] < p.wall_hi[d]) wall(2 * d + 1, d, p.wall_hi[d] - xx(i, d), -1.0, 0.0);
      }
      if (D == 2) wall(3, 1, plate - xx(i, 1), -1.0, plate_v);
      fi[D - 1] -= ms(i) * p.g;
      for (int d = 0; d < D; ++d) ff(i, d) = fi[d];
      for (int c = 0; c < R; ++c) tt(i, c) = ti[c];
    });
  }

  void kick(double half) {
    auto vv = v, ww = w, ff = f, tt = t;
    auto ms = mass, in = inertia;
    Kokkos::parallel_for("floor::kick", Policy(0, n), KOKKOS_LAMBDA(int i) {
      for (int d = 0; d < D; ++d) vv(i, d) += half * ff(i, d) / ms(i);
      for (int c = 0; c < R; ++c) ww(i, c) += half * tt(i, c) / in(i);
    });
  }

  void step() {
    const double dt = ph.dt, half2 = 0.25 * ph.skin * ph.skin;
    kick(0.5 * dt);
    auto xx = x, vv = v, xr = x0;
    int moved = 0;
    Kokkos::parallel_reduce("floor::drift", Policy(0, n), KOKKOS_LAMBDA(int i, int& any) {  // how many moved half a skin
      double d2 = 0;
      for (int d = 0; d < D; ++d) xx(i, d) += dt * vv(i, d), d2 += (xx(i, d) - xr(i, d)) * (xx(i, d) - xr(i, d));
      any += d2 > half2 ? 1 : 0;
    }, moved);
    time += dt;
    if (moved) build(), ++builds;
    forces();
    kick(0.5 * dt);
  }

  // contacts per particle (pairs touching, walls excluded) and translational kinetic energy
  std::pair<double, double> state() const {
    auto xx = x, vv = v;
    auto rr = r, ms = mass;
    auto pr = par, ow = own;
    long long touching = 0;
    double ke = 0;
    Kokkos::parallel_reduce("floor::contacts", Policy(0, m), KOKKOS_LAMBDA(int k, long long& c) {
      double d2 = 0;
      for (int d = 0; d < D; ++d) d2 += (xx(ow(k), d) - xx(pr(k), d)) * (xx(ow(k), d) - xx(pr(k), d));
      c += d2 < (rr(ow(k)) + rr(pr(k))) * (rr(ow(k)) + rr(pr(k))) ? 1 : 0;
    }, touching);
    Kokkos::parallel_reduce("floor::ke", Policy(0, n), KOKKOS_LAMBDA(int i, double& e) {
      for (int d = 0; d < D; ++d) e += 0.5 * ms(i) * vv(i, d) * vv(i, d);
    }, ke);
    return {2.0 * touching / n, ke};
  }
};

template <int D>
int run(const Physics& ph, const std::vector<double>& rows, const std::string& scene, long long steps, int threads, int batch, const std::string& tsv) {
  Floor<D> fl(ph, rows, batch);
  const auto start = fl.state();
  Kokkos::fence();
  const auto t0 = std::chrono::steady_clock::now();
  for (long long s = 0; s < steps; ++s) fl.step();
  Kokkos::fence();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto end = fl.state();
  const double rate = fl.n * static_cast<double>(steps) / wall;
  fmt::print("floor {}: {} particles, {} steps, {} threads, batch {}: {:.3f} s, {:.3g} particle-steps/s; contacts/p {:.4f} -> {:.4f}, KE end {:.12g} J; {} list builds, {} listed pairs\n",
             scene, fl.n, steps, threads, batch, wall, rate, start.first, end.first, end.second, fl.builds, fl.m);
  if (!tsv.empty()) {
    // a header when the file has none, or when its last one names other columns (an older floor's)
    const std::string header = "scene\tthreads\tbatch\tparticles\tsteps\twall_s\tpsteps_per_s\tcontacts_per_particle_end\tke_end_J";
    std::string line, last;
    for (std::ifstream probe(tsv); std::getline(probe, line);)
      if (line.rfind("scene\t", 0) == 0) last = line;
    std::ofstream o(tsv, std::ios::app);
    if (last != header) o << header << "\n";
    o << fmt::format("{}\t{}\t{}\t{}\t{}\t{:.4f}\t{:.6g}\t{:.6g}\t{:.12g}\n", scene, threads, batch, fl.n, steps, wall, rate, end.first, end.second);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rollerdem_floor: the floor kernel of the peer benchmark (perf/floor.cpp)"};
  std::string scene, bed, tsv;
  long long steps = 1000;
  int threads = 1, batch = 1;
  app.add_option("--scene", scene, "s2d-gravity, s2d-plate or s3d")->required()->check(CLI::IsMember({"s2d-gravity", "s2d-plate", "s3d"}));
  app.add_option("--bed", bed, "x y [z] r per line (the peers' settled bed)")->required()->check(CLI::ExistingFile);
  app.add_option("--steps", steps, "timed steps")->check(CLI::Range(1LL, 100000000LL));
  app.add_option("--threads", threads, "OpenMP threads")->check(CLI::Range(1, 1024));
  app.add_option("--batch", batch, "pairs per pair-kernel thread: 1 scalar; 2 or 4 in packed SSE2 lanes (x86-64 CPU builds)")
      ->check(CLI::IsMember(ROLLERDEM_FLOOR_SIMD ? std::vector<int>{1, 2, 4} : std::vector<int>{1}));
  app.add_option("--tsv", tsv, "append a row to this TSV file");
  CLI11_PARSE(app, argc, argv);
  const bool three = scene == "s3d";
  std::vector<double> rows;
  {
    std::ifstream in(bed);
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      double a;
      while (ls >> a) rows.push_back(a);
    }
  }
  if (rows.empty() || rows.size() % (three ? 4 : 3) != 0) {
    fmt::print(stderr, "{}: expected {} numbers per line\n", bed, three ? 4 : 3);
    return 1;
  }
  // the peers' parameters (perf/peers/lammps/*_run.in)
  Physics ph = three ? Physics{1.86e6, 1.86e6, 15884.0, 0.306, 6.5e-6, 2200.0, 9.81, 0.001, {0.0, 0.0, 0.0}, {0.30, 0.28, -1.0}, false}
                     : Physics{1.0e7, 1.0e7, 5699.0, 0.5, 1.0e-5, 2230.0, 9.81, 0.001, {0.0, 0.0, 0.0}, {2.0, -1.0, -1.0}, scene == "s2d-plate"};
  compat::initialize(threads);
  int rc = 0;
  {
    rc = three ? run<3>(ph, rows, scene, steps, threads, batch, tsv) : run<2>(ph, rows, scene, steps, threads, batch, tsv);
  }
  Kokkos::finalize();
  return rc;
}
