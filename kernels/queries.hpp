// Host copies and whole-state summaries: particle snapshots (in id order), the contact network, the pair list,
// the energy report, the state hash and the stability diagnosis. Pure reads.
#pragma once
#include <cmath>
#include <cstring>
#include <vector>

#include "kernels/bodies.hpp"
#include "kernels/pair_forces.hpp"
#include "kernels/polygon.hpp"
#include "kernels/state.hpp"

namespace rd {

template <int D, class Space, class F> HostSnapshot snapshot(EngineData<D, Space, F>& e) {
  using T = ViewTypes<D, Space>;
  using Policy = typename T::Policy;
  constexpr int R = rot_dim(D);
  const long long n_ = e.p.n;
  HostSnapshot h;
  h.n = static_cast<int>(n_);
  h.dim = D;
  h.id.resize(n_);
  h.x.resize(n_ * D);
  h.v.resize(n_ * D);
  h.w.resize(n_ * R);
  h.radius.resize(n_);
  h.mass.resize(n_);
  h.material.resize(n_);
  h.displacement.resize(n_ * D);
  // Scatter into id order on the device, then copy.
  typename T::VD xs("rd::snap_x", n_), vs("rd::snap_v", n_), us("rd::snap_u", n_);
  auto x0 = e.p.has_reference() ? e.p.x0 : e.p.x;
  typename T::VR ws("rd::snap_w", n_);
  typename T::template V1<double> rs("rd::snap_r", n_), ms("rd::snap_m", n_);
  typename T::template V1<int> mats("rd::snap_mat", n_);
  typename T::template V1<long long> ids("rd::snap_id", n_);
  auto x = e.p.x, v = e.p.v;
  auto w = e.p.w;
  auto rad = e.p.radius, mass = e.p.mass;
  auto mat = e.p.material;
  auto id = e.p.id;
  Kokkos::parallel_for(
      "rd::snapshot", Policy(0, n_), KOKKOS_LAMBDA(const long long i) {
        const long long t = id(i);
        for (int d = 0; d < D; ++d) {
          xs(t, d) = x(i, d);
          vs(t, d) = v(i, d);
          us(t, d) = x(i, d) - x0(i, d);
        }
        for (int d = 0; d < R; ++d) ws(t, d) = w(i, d);
        rs(t) = rad(i);
        ms(t) = mass(i);
        mats(t) = mat(i);
        ids(t) = t;
      });
  using HD = Kokkos::View<double* [D], Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>;
  using HR = Kokkos::View<double* [R], Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>;
  Kokkos::deep_copy(HD(h.x.data(), n_), xs);
  Kokkos::deep_copy(HD(h.v.data(), n_), vs);
  Kokkos::deep_copy(HR(h.w.data(), n_), ws);
  Kokkos::deep_copy(HD(h.displacement.data(), n_), us);
  Kokkos::deep_copy(Kokkos::View<double*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(h.radius.data(), n_), rs);
  Kokkos::deep_copy(Kokkos::View<double*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(h.mass.data(), n_), ms);
  Kokkos::deep_copy(Kokkos::View<int*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(h.material.data(), n_), mats);
  Kokkos::deep_copy(Kokkos::View<long long*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(h.id.data(), n_), ids);
  if (e.bodies.n > 0) {
    typename T::template V1<long long> bs("rd::snap_body", n_);
    auto body = e.p.body;
    Kokkos::parallel_for(
        "rd::snapshot_body", Policy(0, n_), KOKKOS_LAMBDA(const long long i) { bs(id(i)) = body(i); });
    h.body.resize(n_);
    Kokkos::deep_copy(Kokkos::View<long long*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(h.body.data(), n_), bs);
  }
  {  // per-particle contact data, from the incidence rows as the gather reads them (no atomics: deterministic)
    typename T::VD cf("rd::snap_cf", n_);
    typename T::template V1<int> co("rd::snap_coord", n_), cc("rd::snap_count", n_);
    auto ip = e.pairs.inc_ptr;
    auto inc = e.pairs.inc;
    auto own = e.pairs.owner, par = e.pairs.partner;
    auto pr = e.pairs.result;
    auto wf = e.p.wall_f;
    auto mask = e.p.wall_mask;
    const bool poly = e.p.has_polygons(), walls_kept = e.record_walls || e.cfg.track_energy;
    const int nw = e.walls.n;
    const bool listed = static_cast<long long>(ip.extent(0)) == n_ + 1;  // (no list before the first build)
    Kokkos::parallel_for(
        "rd::snapshot_contacts", Policy(0, n_), KOKKOS_LAMBDA(const long long p) {
          const long long t = id(p);
          double fs[D] = {};
          int touching = 0;
          for (int s = listed ? ip(p) : 0; listed && s < ip(p + 1); ++s) {
            const int c = inc(s);
            const int k = c >> 1;
            if (!pair_touching<D>(x, rad, pr, poly, own(k), par(k), k)) continue;
            ++touching;
            for (int d = 0; d < D; ++d) fs[d] += (c & 1) ? -pr(k, d) : pr(k, d);
          }
          int walls = 0;
          for (int iw = 0; iw < nw; ++iw) {
            if (!(mask(p) & (1u << iw))) continue;
            ++walls;
            if (walls_kept)
              for (int d = 0; d < D; ++d) fs[d] -= wf(p, iw, d);  // (wall_f: the particle's force on the wall)
          }
          for (int d = 0; d < D; ++d) cf(t, d) = fs[d];
          co(t) = touching;
          cc(t) = touching + walls;
        });
    h.contact_force.resize(n_ * D);
    h.coordination.resize(n_);
    h.contact_count.resize(n_);
    Kokkos::deep_copy(HD(h.contact_force.data(), n_), cf);
    Kokkos::deep_copy(Kokkos::View<int*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(h.coordination.data(), n_), co);
    Kokkos::deep_copy(Kokkos::View<int*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(h.contact_count.data(), n_), cc);
  }
  if constexpr (D == 2) {
    if (e.p.has_polygons()) {
      constexpr int K = 2 * kMaxPolygonVertices;
      decltype(e.p.vert) vs_("rd::snap_vert", n_);
      typename T::template V1<double> as("rd::snap_angle", n_);
      typename T::template V1<int> ns("rd::snap_nvert", n_);
      auto nv = e.p.nvert;
      auto vt = e.p.vert;
      auto ang = e.p.angle;
      Kokkos::parallel_for(
          "rd::snapshot_polygons", Policy(0, n_), KOKKOS_LAMBDA(const long long i) {
            const long long t = id(i);
            as(t) = ang(i);
            ns(t) = nv(i);
            poly::world_vertices(&vt(i, 0), nv(i), x(i, 0), x(i, 1), compat::cos(ang(i)), compat::sin(ang(i)), &vs_(t, 0));
          });
      h.angle.resize(n_);
      h.nvert.resize(n_);
      h.vertices.resize(n_ * K);
      Kokkos::deep_copy(Kokkos::View<double*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(h.angle.data(), n_), as);
      Kokkos::deep_copy(Kokkos::View<int*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(h.nvert.data(), n_), ns);
      Kokkos::deep_copy(Kokkos::View<double* [K], Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(h.vertices.data(), n_), vs_);
    }
  }
  return h;
}

// The bonds by bond index: centre and normal at the poses now (where it broke for a broken bond), forces, state.
template <int D, class Space, class F> BondSnapshot bond_snapshot(EngineData<D, Space, F>& e) {
  constexpr int R = rot_dim(D);
  BondSnapshot h;
  h.dim = D;
  h.time = e.time;
  h.n = e.bonds.n;
  if (h.n == 0) return h;
  const long long nb = h.n;
  Kokkos::View<double* [2 * D], Kokkos::LayoutRight, typename ViewTypes<D, Space>::Mem> pn("rd::bond_pose", nb);
  if constexpr (D == 2) {
    const BondViews<D, Space> bv(e);
    auto idx = e.p.index_of_id;
    auto ids = e.bonds.ids;
    Kokkos::parallel_for(
        "rd::bond_pose", typename ViewTypes<D, Space>::Policy(0, nb), KOKKOS_LAMBDA(const long long b) {
          Vec<D> c, n;
          bv.pose(b, idx(ids(b, 0)), idx(ids(b, 1)), c, n);
          if (bv.state(b) != kBondIntact)
            for (int d = 0; d < D; ++d) c[d] = bv.crack(b, 1 + d);
          for (int d = 0; d < D; ++d) {
            pn(b, d) = c[d];
            pn(b, D + d) = n[d];
          }
        });
  }
  auto hp = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pn);
  auto hi = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), e.bonds.ids);
  auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), e.bonds.force);
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), e.bonds.state);
  auto hc = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), e.bonds.crack);
  auto hsp = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), e.bonds.spec);
  for (long long b = 0; b < nb; ++b) {  // (bonds, not particles: a host copy of what the device gave)
    h.id_i.push_back(hi(b, 0));
    h.id_j.push_back(hi(b, 1));
    for (int d = 0; d < D; ++d) {
      h.point.push_back(hp(b, d));
      h.normal.push_back(hp(b, D + d));
      h.shear_force.push_back(hf(b, 1 + d));
    }
    h.normal_force.push_back(hf(b, 0));
    for (int d = 0; d < R; ++d) h.moment.push_back(hf(b, 1 + D + d));
    h.state.push_back(hs(b));
    h.broke_at.push_back(hs(b) != kBondIntact ? hc(b, 0) : -1.0);
    h.spec.push_back(hsp(b));
  }
  return h;
}

// The bodies (clumps) as they are now, by body index.
template <int D, class Space, class F> BodySnapshot body_snapshot(EngineData<D, Space, F>& e) {
  constexpr int R = rot_dim(D);
  BodySnapshot h;
  h.dim = D;
  h.n = e.bodies.n;
  if (h.n == 0) return h;
  auto get = [](const auto& view, std::vector<double>& out) {
    auto m = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), view);
    out.assign(m.data(), m.data() + m.span());
  };
  get(e.bodies.x, h.x);
  get(e.bodies.v, h.v);
  get(e.bodies.q, h.q);
  get(e.bodies.w, h.w);
  get(e.bodies.mass, h.mass);
  get(e.bodies.inertia, h.inertia);
  (void)R;
  auto st = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), e.bodies.start);
  h.pebbles.resize(h.n);
  for (long long b = 0; b < h.n; ++b) h.pebbles[b] = st(b + 1) - st(b);
  return h;
}

template <int D, class Space, class F> ContactSnapshot contacts(EngineData<D, Space, F>& e) {
  using T = ViewTypes<D, Space>;
  using Policy = typename T::Policy;
  const long long np = e.pairs.npairs;
  auto x = e.p.x;
  auto rad = e.p.radius;
  auto id = e.p.id;
  auto own = e.pairs.owner, par = e.pairs.partner;
  auto pf = e.pairs.result;
  const bool poly = e.p.has_polygons();
  typename T::template V1<long long> slot("rd::contact_slot", np + 1);
  long long m = 0;
  Kokkos::parallel_scan(
      "rd::contact_scan", Policy(0, np),
      KOKKOS_LAMBDA(const long long k, long long& upd, const bool final) {
        if (final) slot(k) = upd;
        if (pair_touching<D>(x, rad, pf, poly, own(k), par(k), k)) ++upd;
      },
      m);
  ContactSnapshot c;
  c.n = m;
  c.dim = D;
  typename T::template V1<long long> ii("rd::contact_i", m), jj("rd::contact_j", m);
  typename T::VD ends("rd::contact_ends", 2 * m), xc("rd::contact_point", m), fc("rd::contact_f", m);
  typename T::template V1<long long> conn("rd::contact_conn", 2 * m);
  typename T::template V1<double> fn("rd::contact_fn", m);
  Kokkos::parallel_for(
      "rd::contact_fill", Policy(0, np), KOKKOS_LAMBDA(const long long k) {
        if (!pair_touching<D>(x, rad, pf, poly, own(k), par(k), k)) return;
        const long long s = slot(k);
        const int i = own(k), j = par(k);
        ii(s) = id(i);
        jj(s) = id(j);
        const Vec<D> a = load<D>(x, i), b = load<D>(x, j);
        const Vec<D> l = b - a;
        const double len = norm(l);
        const double overlap = rad(i) + rad(j) - len;
        const Vec<D> p = a + ((rad(i) - 0.5 * overlap) / len) * l;
        const Vec<D> f = -load<D>(pf, k);  // the result row holds the force on the owner i
        store<D>(ends, 2 * s, a);
        store<D>(ends, 2 * s + 1, b);
        conn(2 * s) = 2 * s;
        conn(2 * s + 1) = 2 * s + 1;
        store<D>(xc, s, p);
        store<D>(fc, s, f);
        fn(s) = dot(f, l) / len;
      });
  using HD = Kokkos::View<double* [D], Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>;
  using H1 = Kokkos::View<double*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>;
  using HL = Kokkos::View<long long*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>;
  c.id_i.resize(m);
  c.id_j.resize(m);
  c.endpoints.resize(2 * m * D);
  c.connectivity.resize(2 * m);
  c.point.resize(m * D);
  c.force.resize(m * D);
  c.normal_force.resize(m);
  Kokkos::deep_copy(HL(c.id_i.data(), m), ii);
  Kokkos::deep_copy(HL(c.id_j.data(), m), jj);
  Kokkos::deep_copy(HD(c.endpoints.data(), 2 * m), ends);
  Kokkos::deep_copy(HL(c.connectivity.data(), 2 * m), conn);
  Kokkos::deep_copy(HD(c.point.data(), m), xc);
  Kokkos::deep_copy(HD(c.force.data(), m), fc);
  Kokkos::deep_copy(H1(c.normal_force.data(), m), fn);
  return c;
}

// The pair list as particle ids, with every particle's position at the list's last build (id order).
template <int D, class Space, class F> NeighborList neighbor_list(EngineData<D, Space, F>& e) {
  using T = ViewTypes<D, Space>;
  using Policy = typename T::Policy;
  const long long np = e.pairs.npairs, n = e.p.n;
  NeighborList out;
  out.dim = D;
  out.skin = e.pairs.grid.skin;
  typename T::template V1<long long> ii("rd::nl_i", np), jj("rd::nl_j", np);
  typename T::VD xb("rd::nl_x", n);
  auto id = e.p.id;
  auto own = e.pairs.owner, par = e.pairs.partner;
  auto xr = e.pairs.xref;
  Kokkos::parallel_for(
      "rd::neighbor_ids", Policy(0, np), KOKKOS_LAMBDA(const long long k) {
        ii(k) = id(own(k));
        jj(k) = id(par(k));
      });
  Kokkos::parallel_for(
      "rd::neighbor_xref", Policy(0, n), KOKKOS_LAMBDA(const long long i) {
        for (int d = 0; d < D; ++d) xb(id(i), d) = xr(i, d);
      });
  out.id_i.resize(np);
  out.id_j.resize(np);
  out.x_build.resize(n * D);
  using HL = Kokkos::View<long long*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>;
  Kokkos::deep_copy(HL(out.id_i.data(), np), ii);
  Kokkos::deep_copy(HL(out.id_j.data(), np), jj);
  Kokkos::deep_copy(Kokkos::View<double* [D], Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(out.x_build.data(), n), xb);
  return out;
}

// kinetic and potential energies always; the cumulative channels and the stored elastic energy when `full`.
template <int D, class Space, class F> EnergyReport energies(EngineData<D, Space, F>& e, bool full) {
  constexpr int R = rot_dim(D);
  auto x = e.p.x, v = e.p.v;
  auto w = e.p.w;
  auto mass = e.p.mass, inertia = e.p.inertia;
  auto acc = e.p.acc;
  auto we = e.p.wall_e;
  auto flags = e.p.flags;
  const double g0 = e.gravity[0], g1 = e.gravity[1], g2 = e.gravity[2];
  constexpr int kKin = 0, kRot = 1, kPot = 2, kChan = 3, kWall = kChan + kChannels;
  auto s = sum_by_id<kWall + 1>(e, "rd::energy_particles", KOKKOS_LAMBDA(const long long i, double* o) {
    for (int c = 0; c < kChannels; ++c) o[kChan + c] += acc(i, c);
    o[kWall] += we(i);
    if (flags(i) & kFlagPebble) return;  // its body's motion counts below
    double v2 = 0.0, w2 = 0.0;
    for (int d = 0; d < D; ++d) v2 += v(i, d) * v(i, d);
    for (int d = 0; d < R; ++d) w2 += w(i, d) * w(i, d);
    o[kKin] += 0.5 * mass(i) * v2;
    o[kRot] += 0.5 * inertia(i) * w2;
    const double gx = g0 * x(i, 0) + g1 * x(i, 1) + (D == 3 ? g2 * x(i, D - 1) : 0.0);
    o[kPot] += -mass(i) * gx;
  });
  EnergyReport r;
  r.kinetic_translation = s[kKin];
  r.kinetic_rotation = s[kRot];
  r.gravity_potential = s[kPot];
  if (e.bodies.n > 0) {  // clumps: 1/2 M V^2, 1/2 sum_k I_k w_k^2 in the principal frame, -M g . X
    auto bx = e.bodies.x, bv = e.bodies.v;
    auto bw = e.bodies.w;
    auto bq = e.bodies.q;
    auto bi = e.bodies.inertia;
    auto bm = e.bodies.mass;
    auto sb = e.bsum.template sum<3>("rd::energy_bodies", e.bodies.n, KOKKOS_LAMBDA(const long long b, double* o) {
      (void)bq;  // nvcc: an extended lambda may not first-capture a variable inside if constexpr
      (void)bi;
      (void)bw;
      double v2 = 0.0;
      for (int d = 0; d < D; ++d) v2 += bv(b, d) * bv(b, d);
      o[0] += 0.5 * bm(b) * v2;
      if constexpr (D == 3) {
        const double qq[4] = {bq(b, 0), bq(b, 1), bq(b, 2), bq(b, 3)}, ww[3] = {bw(b, 0), bw(b, 1), bw(b, 2)};
        double wb[3];
        quat::rotate_back(qq, ww, wb);
        o[1] += 0.5 * (bi(b, 0) * wb[0] * wb[0] + bi(b, 1) * wb[1] * wb[1] + bi(b, 2) * wb[2] * wb[2]);
      } else {
        o[1] += 0.5 * bi(b, 0) * bw(b, 0) * bw(b, 0);
      }
      o[2] += -bm(b) * (g0 * bx(b, 0) + g1 * bx(b, 1) + (D == 3 ? g2 * bx(b, D - 1) : 0.0));
    });
    r.kinetic_translation += sb[0];
    r.kinetic_rotation += sb[1];
    r.gravity_potential += sb[2];
  }
  if (!full) return r;
  r.diss_normal = s[kChan + kLossNormal];
  r.diss_shear = s[kChan + kLossShear];
  r.diss_friction = s[kChan + kLossFriction];
  r.diss_rolling = s[kChan + kLossRolling];
  r.diss_local = s[kChan + kLossLocal];
  if (e.bonds.n > 0) {  // what the broken bonds held, summed in bond order
    auto rel = e.bonds.released;
    r.diss_bond = e.bsum.template sum<1>("rd::energy_bonds", e.bonds.n, KOKKOS_LAMBDA(const long long b, double* o) { o[0] += rel(b); })[0];
  }
  r.wall_work = s[kChan + kWallWork];
  auto aux = e.pairs.aux;
  auto sp = e.bsum.template sum<1>("rd::energy_pairs", e.pairs.npairs, KOKKOS_LAMBDA(const long long k, double* o) { o[0] += aux(k, kAuxEnergy); });
  r.elastic = e.cfg.track_energy ? s[kWall] + sp[0] : std::nan("");
  return r;
}

// Order-independent hash of the bits of x, v, w.
template <int D, class Space, class F> std::uint64_t state_hash(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  constexpr int R = rot_dim(D);
  auto x = e.p.x, v = e.p.v;
  auto w = e.p.w;
  auto id = e.p.id;
  std::uint64_t h = 0;
  Kokkos::parallel_reduce(
      "rd::state_hash", Policy(0, e.p.n),
      KOKKOS_LAMBDA(const long long i, std::uint64_t& acc) {
        std::uint64_t z = static_cast<std::uint64_t>(id(i)) * 0x9E3779B97F4A7C15ull;
        auto mix = [&](double val) {
          std::uint64_t b;
          memcpy(&b, &val, sizeof b);
          z ^= b + 0x9E3779B97F4A7C15ull + (z << 6) + (z >> 2);
          z *= 0xBF58476D1CE4E5B9ull;
        };
        for (int d = 0; d < D; ++d) {
          mix(x(i, d));
          mix(v(i, d));
        }
        for (int d = 0; d < R; ++d) mix(w(i, d));
        acc += z ^ (z >> 31);
      },
      h);
  return h;
}

template <int D, class Space, class F> Diagnosis diagnose(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  auto x = e.p.x, v = e.p.v;
  auto id = e.p.id;
  double lo[3], hi[3];
  for (int d = 0; d < 3; ++d) {
    lo[d] = e.cfg.domain_lo[d];
    hi[d] = e.cfg.domain_hi[d];
  }
  Diagnosis dg;
  long long bad = 0, out = 0, worst = -1;
  double vmax = 0.0;
  // Separate reductions: Kokkos 3.4 has no multi-reducer parallel_reduce.
  auto bad_or_out = [=] KOKKOS_FUNCTION(long long i, bool& finite, bool& inside, double& s2) {
    finite = true;
    inside = true;
    s2 = 0.0;
    for (int d = 0; d < D; ++d) {
      finite = finite && compat::isfinite(x(i, d)) && compat::isfinite(v(i, d));
      inside = inside && x(i, d) >= lo[d] && x(i, d) <= hi[d];
      s2 += v(i, d) * v(i, d);
    }
  };
  const long long n = e.p.n;
  Kokkos::parallel_reduce(
      "rd::diagnose_finite", Policy(0, n),
      KOKKOS_LAMBDA(const long long i, long long& b) {
        bool fi, in;
        double s2;
        bad_or_out(i, fi, in, s2);
        if (!fi) ++b;
      },
      bad);
  Kokkos::parallel_reduce(
      "rd::diagnose_outside", Policy(0, n),
      KOKKOS_LAMBDA(const long long i, long long& o) {
        bool fi, in;
        double s2;
        bad_or_out(i, fi, in, s2);
        if (fi && !in) ++o;
      },
      out);
  Kokkos::parallel_reduce(
      "rd::diagnose_speed", Policy(0, n),
      KOKKOS_LAMBDA(const long long i, double& vm) {
        bool fi, in;
        double s2;
        bad_or_out(i, fi, in, s2);
        if (fi && s2 > vm) vm = s2;
      },
      Kokkos::Max<double>(vmax));
  Kokkos::parallel_reduce(
      "rd::diagnose_worst", Policy(0, n),
      KOKKOS_LAMBDA(const long long i, long long& wi) {
        bool fi, in;
        double s2;
        bad_or_out(i, fi, in, s2);
        if ((!fi || !in) && id(i) > wi) wi = id(i);
      },
      Kokkos::Max<long long>(worst));
  dg.non_finite = bad;
  dg.outside = out;
  dg.max_speed = std::sqrt(vmax);
  dg.worst_id = worst;
  dg.ok = bad == 0 && out == 0;
  return dg;
}

}  // namespace rd
