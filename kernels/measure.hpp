// Measurement queries: pure reads of the positions, velocities and forces of the last completed step. None
// evaluates forces or changes state; the displacement reference is set only by IEngine::set_reference().
#pragma once
#include <array>
#include <limits>
#include <stdexcept>
#include <vector>

#include "kernels/geometry.hpp"
#include "kernels/bodies.hpp"
#include "kernels/polygon.hpp"
#include "kernels/state.hpp"
#include "kernels/wall_contacts.hpp"

namespace rd {

// Measurement boxes and regions by value for a kernel (CUDA lambdas cannot capture function-local types).
struct BoxSet {
  double lo[kMaxBoxes][3], hi[kMaxBoxes][3];
};
struct RegionSet {
  double c[kMaxBoxes][3], r[kMaxBoxes];
};

// The boxes as plain data a device lambda can capture (at most kMaxBoxes; the callers check).
inline BoxSet box_set(const std::vector<Box>& boxes) {
  BoxSet bx{};
  for (std::size_t b = 0; b < boxes.size(); ++b)
    for (int d = 0; d < 3; ++d) {
      bx.lo[b][d] = boxes[b].lo[d];
      bx.hi[b][d] = boxes[b].hi[d];
    }
  return bx;
}

template <int D, class Space, class F> std::vector<RegionStats> region_stats(EngineData<D, Space, F>& e, const std::vector<Region>& regions) {
  const int nr = static_cast<int>(regions.size());
  if (nr > kMaxBoxes) throw std::runtime_error("engine: at most 16 measurement regions per call");
  RegionSet rs{};
  for (int q = 0; q < nr; ++q) {
    for (int d = 0; d < 3; ++d) rs.c[q][d] = regions[q].centre[d];
    rs.r[q] = regions[q].radius;
  }
  auto x = e.p.x, v = e.p.v;
  auto rad = e.p.radius;
  auto solid = e.p.solid;
  // pebbles count their share of the clump's solid, polygons theirs of their bounding disc (Particles::solid)
  const bool clumps = e.p.solid.extent(0) > 0;
  auto dist2 = [=] KOKKOS_FUNCTION(int q, const Vec<D>& p) {
    double d2 = 0.0;
    for (int d = 0; d < D; ++d) d2 += (p[d] - rs.c[q][d]) * (p[d] - rs.c[q][d]);
    return d2;
  };
  // per particle: solid inside (exact lens), centres inside, their velocity, and last the whole lens (pebble sum)
  constexpr int W = 3 + D, KP = kMaxBoxes * W;
  const auto sp = sum_by_id<KP>(e, "rd::region_particles", KOKKOS_LAMBDA(const long long i, double* acc) {
    const Vec<D> xi = load<D>(x, i);
    for (int q = 0; q < nr; ++q) {
      const double d2 = dist2(q, xi);
      const double reach = rs.r[q] + rad(i);
      if (d2 >= reach * reach) continue;
      const double d = compat::sqrt(d2);
      const double lens = D == 2 ? geom::circle_lens_area(rad(i), rs.r[q], d) : geom::sphere_lens_volume(rad(i), rs.r[q], d);
      acc[q * W] += lens * (clumps ? solid(i) : 1.0);
      acc[q * W + 2 + D] += lens;
      if (d2 < rs.r[q] * rs.r[q]) {
        acc[q * W + 1] += 1.0;
        for (int c = 0; c < D; ++c) acc[q * W + 2 + c] += v(i, c);
      }
    }
  });
  // per pair in contact: contact count of endpoints inside, stress of contact points inside
  auto own = e.pairs.owner, par = e.pairs.partner;
  auto pf = e.pairs.result;
  auto body = e.p.body;
  auto bx = e.bodies.x;
  constexpr int KC = kMaxBoxes * (1 + D * D);
  const auto sc = e.bsum.template sum<KC>("rd::region_contacts", e.pairs.npairs, KOKKOS_LAMBDA(const long long k, double* acc) {
    const int i = own(k), j = par(k);
    const Vec<D> xi = load<D>(x, i), xj = load<D>(x, j);
    Vec<D> l = xj - xi;
    const double len = norm(l), rsum = rad(i) + rad(j);
    if (!(len < rsum) || len <= 0.0) return;
    const double overlap = rsum - len;
    const Vec<D> xc = xi + ((rad(i) - 0.5 * overlap) / len) * l;
    const Vec<D> fj = -load<D>(pf, k);  // force on the partner
    if (clumps && (body(i) >= 0 || body(j) >= 0)) {  // Love-Weber: the branch between the bodies' centres of mass
      const Vec<D> ci = body(i) >= 0 ? load<D>(bx, body(i)) : xi, cj = body(j) >= 0 ? load<D>(bx, body(j)) : xj;
      l = cj - ci;
    }
    for (int q = 0; q < nr; ++q) {
      const double r2 = rs.r[q] * rs.r[q];
      if (dist2(q, xi) < r2) acc[q * (1 + D * D)] += 1.0;
      if (dist2(q, xj) < r2) acc[q * (1 + D * D)] += 1.0;
      if (dist2(q, xc) >= r2) continue;
      for (int a = 0; a < D; ++a)
        for (int b = 0; b < D; ++b) acc[q * (1 + D * D) + 1 + a * D + b] += fj[a] * l[b];
    }
  });
  // per particle touching a wall at the last force evaluation (the drum, a plate, the box): the particle's half of the
  // contact, whose other side is rigid and outside every region: the force on the wall (x) the branch from the
  // particle's centre (a clump's centre of mass) to the contact point, when that point is inside. So a circle under
  // the drum holds the drum's load (seed 002's surface circles).
  auto mask = e.p.wall_mask;
  auto wf = e.p.wall_f;
  auto walls = e.walls.dev;
  const int nw = e.walls.n;
  const double now = e.time;
  constexpr int KW = kMaxBoxes * D * D;
  const auto sw = sum_by_id<KW>(e, "rd::region_wall_contacts", KOKKOS_LAMBDA(const long long i, double* acc) {
    const unsigned m = mask(i);
    if (m == 0u) return;
    const Vec<D> xi = load<D>(x, i);
    const Vec<D> ci = clumps && body(i) >= 0 ? load<D>(bx, body(i)) : xi;
    for (int iw = 0; iw < nw; ++iw) {
      if (!(m & (1u << iw))) continue;
      const WallDev& wall = walls(iw);
      const WallHit<D> hit = wall_hit<D>(wall, xi, now - wall.t_ref);
      const double overlap = rad(i) - hit.dist;
      const Vec<D> xc = xi + (rad(i) - 0.5 * overlap) * hit.n;
      const Vec<D> l = xc - ci;
      for (int q = 0; q < nr; ++q) {
        if (dist2(q, xc) >= rs.r[q] * rs.r[q]) continue;
        for (int a = 0; a < D; ++a)
          for (int b = 0; b < D; ++b) acc[q * D * D + a * D + b] += wf(i, iw, a) * l[b];
      }
    }
  });
  // with clumps, the coordination is per grain: a body (at its centre of mass) or a free particle counts the distinct
  // grains it touches, several pebble contacts with one of them once
  std::array<double, 2 * kMaxBoxes> grains{};
  if (clumps) {
    auto ip = e.pairs.inc_ptr, inc = e.pairs.inc;
    const BodyViews<D, Space> bv(e);
    const long long nb = e.bodies.n;
    constexpr int kSeen = 64;  // distinct partners remembered per grain (a grain touching more counts the excess each time)
    const auto sg = sum_by_id<2 * kMaxBoxes>(e, "rd::region_grains", KOKKOS_LAMBDA(const long long i, double* acc) {
      const int b = body(i);
      if (b >= 0 && bv.idx(bv.pid(bv.start(b))) != i) return;  // a body is counted at its first pebble
      long long seen[kSeen];
      int nseen = 0, distinct = 0;
      const int s0 = b >= 0 ? bv.start(b) : 0, s1 = b >= 0 ? bv.start(b + 1) : 1;
      for (int s = s0; s < s1; ++s) {
        const int p = b >= 0 ? bv.idx(bv.pid(s)) : static_cast<int>(i);
        for (int c = ip(p); c < ip(p + 1); ++c) {
          const int kk = inc(c) >> 1, o = (inc(c) & 1) ? own(kk) : par(kk);
          double d2 = 0.0;
          for (int d = 0; d < D; ++d) d2 += (x(o, d) - x(p, d)) * (x(o, d) - x(p, d));
          if (!(d2 < (rad(o) + rad(p)) * (rad(o) + rad(p)))) continue;
          const long long key = body(o) >= 0 ? static_cast<long long>(body(o)) : nb + o;
          bool dup = false;
          for (int u = 0; u < nseen && !dup; ++u) dup = seen[u] == key;
          if (dup) continue;
          if (nseen < kSeen) seen[nseen++] = key;
          ++distinct;
        }
      }
      Vec<D> c;
      for (int d = 0; d < D; ++d) c[d] = b >= 0 ? bx(b, d) : x(i, d);
      for (int q = 0; q < nr; ++q)
        if (dist2(q, c) < rs.r[q] * rs.r[q]) {
          acc[2 * q] += distinct;
          acc[2 * q + 1] += 1.0;
        }
    });
    for (int k = 0; k < 2 * kMaxBoxes; ++k) grains[k] = sg[k];
  }
  std::vector<RegionStats> out(nr);
  constexpr double pi = 3.14159265358979323846;
  for (int q = 0; q < nr; ++q) {
    const double r = regions[q].radius;
    const double size = D == 2 ? pi * r * r : 4.0 / 3.0 * pi * r * r * r;
    const double volume = D == 2 ? size * e.cfg.thickness : size;
    RegionStats& o = out[q];
    o.porosity = 1.0 - sp[q * W] / size;
    o.porosity_pebbles = 1.0 - sp[q * W + 2 + D] / size;
    o.particles = static_cast<long long>(sp[q * W + 1]);
    for (int c = 0; c < D; ++c) o.velocity[c] = o.particles > 0 ? sp[q * W + 2 + c] / o.particles : 0.0;
    o.coordination = o.particles > 0 ? sc[q * (1 + D * D)] / o.particles : 0.0;
    if (clumps) o.coordination = grains[2 * q + 1] > 0 ? grains[2 * q] / grains[2 * q + 1] : 0.0;
    for (int a = 0; a < D; ++a)
      for (int b = 0; b < D; ++b) o.stress[3 * a + b] = (sc[q * (1 + D * D) + 1 + a * D + b] + sw[q * D * D + a * D + b]) / volume;
  }
  return out;
}

// Displacements count from the reference (zero before any set_reference()).
template <int D, class Space, class F> GridFields grid_fields(EngineData<D, Space, F>& e, const FieldGrid& g) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  const long long nc = g.count(D);
  constexpr int W = 1 + 2 * D;  // count, displacement, velocity
  typename ViewTypes<D, Space>::template V1<double> acc("rd::grid_fields", nc * W);
  auto x = e.p.x, v = e.p.v;
  auto x0 = e.p.has_reference() ? e.p.x0 : e.p.x;
  double lo[3], inv[3];
  int nce[3];
  for (int d = 0; d < 3; ++d) {
    lo[d] = g.lo[d];
    nce[d] = d < D ? g.cells[d] : 1;
    inv[d] = nce[d] / (g.hi[d] - g.lo[d]);
  }
  Kokkos::parallel_for(
      "rd::grid_fields", Policy(0, e.p.n), KOKKOS_LAMBDA(const long long i) {
        long long cell = 0, stride = 1;
        for (int d = 0; d < D; ++d) {
          const double u = (x(i, d) - lo[d]) * inv[d];
          if (!(u >= 0.0) || u >= nce[d]) return;  // outside (NaN too)
          cell += static_cast<long long>(u) * stride;
          stride *= nce[d];
        }
        Kokkos::atomic_add(&acc(cell * W), 1.0);
        for (int d = 0; d < D; ++d) {
          Kokkos::atomic_add(&acc(cell * W + 1 + d), x(i, d) - x0(i, d));
          Kokkos::atomic_add(&acc(cell * W + 1 + D + d), v(i, d));
        }
      });
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), acc);
  GridFields out;
  out.count.resize(nc);
  out.displacement.assign(nc * D, 0.0);
  out.velocity.assign(nc * D, 0.0);
  for (long long c = 0; c < nc; ++c) {  // cells, not particles
    const double n = h(c * W);
    out.count[c] = n;
    if (n == 0.0) continue;
    for (int d = 0; d < D; ++d) {
      out.displacement[c * D + d] = h(c * W + 1 + d) / n;
      out.velocity[c * D + d] = h(c * W + 1 + D + d) / n;
    }
  }
  return out;
}

template <int D, class Space, class F>
std::vector<double> layer_porosity(EngineData<D, Space, F>& e, const std::vector<Box>& boxes, bool pebble_sum = false) {
  const int nb = static_cast<int>(boxes.size());
  if (nb > kMaxBoxes) throw std::runtime_error("engine: at most 16 layers per call");
  const BoxSet bx = box_set(boxes);
  auto x = e.p.x;
  auto rad = e.p.radius;
  auto solid = e.p.solid;
  // pebbles count their share of the clump's solid (Particles::solid), polygons theirs of their bounding disc
  const bool clumps = e.p.solid.extent(0) > 0 && !(pebble_sum && e.bodies.n > 0);
  const auto s = sum_by_id<kMaxBoxes>(e, "rd::layer_porosity", KOKKOS_LAMBDA(const long long i, double* acc) {
    const double z = x(i, D - 1), r = rad(i), share = clumps ? solid(i) : 1.0;
    for (int b = 0; b < nb; ++b) {
      bool in = true;
      for (int d = 0; d < D - 1; ++d) in = in && x(i, d) >= bx.lo[b][d] && x(i, d) < bx.hi[b][d];
      if (!in || z + r <= bx.lo[b][D - 1] || z - r >= bx.hi[b][D - 1]) continue;
      acc[b] += share * (D == 2 ? geom::disc_area_below(r, bx.hi[b][D - 1] - z) - geom::disc_area_below(r, bx.lo[b][D - 1] - z)
                                : geom::sphere_volume_below(r, bx.hi[b][D - 1] - z) - geom::sphere_volume_below(r, bx.lo[b][D - 1] - z));
    }
  });
  std::vector<double> out(nb);
  for (int b = 0; b < nb; ++b) {
    double size = 1.0;
    for (int d = 0; d < D; ++d) size *= boxes[b].hi[d] - boxes[b].lo[d];
    out[b] = 1.0 - s[b] / size;
  }
  return out;
}

template <int D, class Space, class F>
std::vector<BoxStats> box_stats(EngineData<D, Space, F>& e, const std::vector<Box>& boxes, bool select_now) {
  const int nb = static_cast<int>(boxes.size());
  if (nb > kMaxBoxes) throw std::runtime_error("engine: at most 16 measurement boxes per call");
  if (!select_now && !e.p.has_reference())
    throw std::logic_error("engine: box_stats by reference position needs set_reference() first");
  const BoxSet bx = box_set(boxes);
  auto x = e.p.x;
  auto x0 = select_now ? e.p.x : e.p.x0;
  auto rad = e.p.radius;
  auto inside = [=] KOKKOS_FUNCTION(int b, long long i) {
    for (int d = 0; d < D; ++d)
      if (x0(i, d) < bx.lo[b][d] || x0(i, d) >= bx.hi[b][d]) return false;
    return true;
  };
  constexpr int K = kMaxBoxes * (1 + D);
  const auto s = sum_by_id<K>(e, "rd::box_stats", KOKKOS_LAMBDA(const long long i, double* acc) {
    for (int b = 0; b < nb; ++b) {
      if (!inside(b, i)) continue;
      acc[b * (1 + D)] += 1.0;
      for (int d = 0; d < D; ++d) acc[b * (1 + D) + 1 + d] += x(i, d) - x0(i, d);
    }
  });
  const auto top = e.bsum.template max<kMaxBoxes>("rd::box_top", e.p.n, KOKKOS_LAMBDA(const long long i, double* acc) {
    for (int b = 0; b < nb; ++b) {
      const double t = x(i, D - 1) + rad(i);
      if (inside(b, i) && t > acc[b]) acc[b] = t;
    }
  });
  std::vector<BoxStats> out(nb);
  for (int b = 0; b < nb; ++b) {
    const double c = s[b * (1 + D)];
    out[b].count = static_cast<long long>(c);
    for (int d = 0; d < D; ++d) out[b].displacement[d] = c > 0 ? s[b * (1 + D) + 1 + d] / c : 0.0;
    out[b].top = top[b];
  }
  return out;
}

// Particle i's share of wall w's load, force (0-2) and torque about the wall point (3-5), for sum_by_id.
template <int D, class VF, class VT> struct WallLoadTerm {
  VF wf;
  VT wt;
  int w;
  KOKKOS_INLINE_FUNCTION void operator()(const long long i, double* acc) const {
    constexpr int R = rot_dim(D);
    for (int d = 0; d < D; ++d) acc[d] += wf(i, w, d);
    for (int d = 0; d < R; ++d) acc[3 + (R == 1 ? 2 : d)] += wt(i, w, d);
  }
};
template <int D, class Space, class F> auto wall_load_term(const EngineData<D, Space, F>& e, int w) {
  return WallLoadTerm<D, decltype(e.p.wall_f), decltype(e.p.wall_t)>{e.p.wall_f, e.p.wall_t, w};
}

// Force (0-2) and torque about the wall point (3-5) of the particles on wall w at the last force evaluation.
template <int D, class Space, class F> std::array<double, 6> wall_load(EngineData<D, Space, F>& e, int w) {
  std::array<double, 6> out{};
  if (!e.record_walls || w < 0 || w >= e.walls.n) return out;
  auto s = sum_by_id<6>(e, "rd::wall_load", wall_load_term(e, w));
  for (int k = 0; k < 6; ++k) out[k] = s[k];
  return out;
}

// Energy stored in wall w's contacts at the last force evaluation (J; 0 when the run keeps no energy balance).
template <int D, class Space, class F> double wall_stored_energy(EngineData<D, Space, F>& e, int w) {
  if (!e.cfg.track_energy || w < 0 || w >= e.walls.n) return 0.0;
  auto hd = e.p.wall_hd;
  return sum_by_id<1>(e, "rd::wall_stored_energy", KOKKOS_LAMBDA(const long long i, double* acc) { acc[0] += hd(i, w, ViewTypes<D, Space>::kWdEnergy); })[0];
}

template <int D, class Space, class F> std::vector<double> wall_forces(EngineData<D, Space, F>& e) {
  const int nw = e.walls.n;
  std::vector<double> out(3 * nw, 0.0);
  if (nw == 0 || !e.record_walls) return out;
  auto wf = e.p.wall_f;
  auto s = sum_by_id<3 * kMaxWalls>(e, "rd::wall_forces", KOKKOS_LAMBDA(const long long i, double* acc) {
    for (int w = 0; w < nw; ++w)
      for (int d = 0; d < D; ++d) acc[3 * w + d] += wf(i, w, d);
  });
  for (int k = 0; k < 3 * nw; ++k) out[k] = s[k];
  return out;
}

// Contacts on each wall at the last force evaluation: the particles touching it (its bit of the touch mask).
template <int D, class Space, class F> std::vector<long long> wall_contact_counts(EngineData<D, Space, F>& e) {
  const int nw = e.walls.n;
  std::vector<long long> out(nw, 0);
  if (nw == 0) return out;
  auto mask = e.p.wall_mask;
  auto s = sum_by_id<kMaxWalls>(e, "rd::wall_contact_counts", KOKKOS_LAMBDA(const long long i, double* acc) {
    const unsigned m = mask(i);
    for (int w = 0; w < nw; ++w)
      if (m & (1u << w)) acc[w] += 1.0;
  });
  for (int w = 0; w < nw; ++w) out[w] = std::llround(s[w]);
  return out;
}

template <int D, class Space, class F> long long count_contacts(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  auto x = e.p.x;
  auto rad = e.p.radius;
  auto own = e.pairs.owner, par = e.pairs.partner;
  auto pf = e.pairs.result;
  const bool poly = e.p.has_polygons();
  long long c = 0;
  Kokkos::parallel_reduce(
      "rd::count_contacts", Policy(0, e.pairs.npairs),
      KOKKOS_LAMBDA(const long long k, long long& acc) {
        if (pair_touching<D>(x, rad, pf, poly, own(k), par(k), k)) ++acc;
      },
      c);
  return c;
}

// Largest overlap of a particle that is not fixed, with another particle (r_i + r_j - |x_i - x_j| over the listed
// pairs: every pair within the skin when the list is current) or with a wall (m; -inf with none). Fixed particles
// overlapping each other or a wall are left out: they do not move (a dense placement's settled earlier stages).
// With polygons (2D) a pair with one is measured by its shapes (kernels/polygon.hpp: a disc's depth, two polygons'
// equivalent depth), a free polygon against a wall by its bounding disc (conservative).
template <int D, class Space, class F> double max_free_overlap(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  auto x = e.p.x;
  auto rad = e.p.radius;
  auto flags = e.p.flags;
  auto own = e.pairs.owner, par = e.pairs.partner;
  const bool poly = e.p.has_polygons();
  auto nv = e.p.nvert;
  auto vt = e.p.vert;
  auto ang = e.p.angle;
  double m = -std::numeric_limits<double>::infinity(), mw = m;
  Kokkos::parallel_reduce(
      "rd::max_free_overlap", Policy(0, e.pairs.npairs),
      KOKKOS_LAMBDA(const long long k, double& acc) {
        (void)nv;  // nvcc: an extended lambda may not first-capture a variable inside if constexpr
        (void)vt;
        (void)ang;
        (void)poly;
        const int i = own(k), j = par(k);
        if ((flags(i) & kFlagFixed) && (flags(j) & kFlagFixed)) return;
        double d2 = 0.0;
        for (int d = 0; d < D; ++d) d2 += (x(j, d) - x(i, d)) * (x(j, d) - x(i, d));
        double o = rad(i) + rad(j) - compat::sqrt(d2);
        if constexpr (D == 2) {
          if (poly && o > 0.0 && (nv(i) > 0 || nv(j) > 0)) {
            poly::Geom g{};
            const bool touch = poly::shapes(&vt(i, 0), nv(i), ang(i), rad(i), &vt(j, 0), nv(j), ang(j), rad(j), x(j, 0) - x(i, 0), x(j, 1) - x(i, 1), g);
            o = touch ? g.overlap : 0.0;
          }
        }
        if (o > acc) acc = o;
      },
      Kokkos::Max<double>(m));
  const int nw = e.walls.n;
  auto walls = e.walls.dev;
  const double time = e.time;
  Kokkos::parallel_reduce(
      "rd::max_free_wall_overlap", Policy(0, nw > 0 ? e.p.n : 0),
      KOKKOS_LAMBDA(const long long i, double& acc) {
        if (flags(i) & kFlagFixed) return;
        for (int w = 0; w < nw; ++w) {
          const WallHit<D> hit = wall_hit<D>(walls(w), load<D>(x, i), time - walls(w).t_ref);
          const double o = rad(i) - hit.dist;
          if (o > acc) acc = o;
        }
      },
      Kokkos::Max<double>(mw));
  return m > mw ? m : mw;
}

// ---- geometric questions a machine asks about its wall ---------------------------------------------
template <int D, class Space, class F> double wall_max_overlap(EngineData<D, Space, F>& e, int iw) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  auto x = e.p.x;
  auto rad = e.p.radius;
  const WallDev W = e.walls.host(iw);
  const double tau = e.time - W.t_ref;
  double m = -std::numeric_limits<double>::infinity();
  Kokkos::parallel_reduce(
      "rd::wall_max_overlap", Policy(0, e.p.n),
      KOKKOS_LAMBDA(const long long i, double& acc) {
        const WallHit<D> hit = wall_hit<D>(W, load<D>(x, i), tau);
        const double o = rad(i) - hit.dist;
        if (o > acc) acc = o;
      },
      Kokkos::Max<double>(m));
  return m;
}

// Lowest height (last axis) of wall w's centre above horizontal position x0 (3D: lateral centre y0) at which it
// touches no particle; -inf when no particle lies under it. Round walls (drums) only: the lowest point of a
// disc or cylinder of the wall's radius and half-width. In 3D a sphere whose centre lies a distance e beyond an
// end face (0 < e < r) still touches the end edge: it cuts the face's plane in a circle of radius sqrt(r^2 - e^2),
// which is its reach there.
template <int D, class Space, class F> double rest_height(EngineData<D, Space, F>& e, int iw, double x0, double y0) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  const WallDev& W = e.walls.host(iw);
  const bool round = W.type == static_cast<int>(WallSpec::Type::drum);
  if (!round) throw std::runtime_error("engine: rest_height needs a round wall (a drum)");
  const double radius = W.radius, half_width = W.half_width;
  auto x = e.p.x;
  auto rad = e.p.radius;
  double h = -std::numeric_limits<double>::infinity();
  Kokkos::parallel_reduce(
      "rd::rest_height", Policy(0, e.p.n),
      KOKKOS_LAMBDA(const long long i, double& m) {
        double r = rad(i);
        if (D == 3) {
          const double beyond = compat::fabs(x(i, 1) - y0) - half_width;
          if (beyond >= r) return;
          if (beyond > 0.0) r = compat::sqrt(r * r - beyond * beyond);
        }
        const double reach = radius + r;
        const double dx = x(i, 0) - x0;
        if (compat::fabs(dx) >= reach) return;
        const double z = x(i, D - 1) + compat::sqrt(reach * reach - dx * dx);
        if (z > m) m = z;
      },
      Kokkos::Max<double>(h));
  return h;
}

}  // namespace rd
