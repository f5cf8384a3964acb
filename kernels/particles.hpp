// Particle set-up (generated blocks, explicit particles, masses and flags) and the spatial re-sort of every
// per-particle array. Touches Particles only (and reads the pair list's permutation when re-sorting).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "kernels/state.hpp"
// after state.hpp: shape.hpp then sees Kokkos and marks its functions for the device
#include "kernels/contact/parallel_bond.hpp"
#include "kernels/polygon.hpp"
#include "kernels/shape.hpp"

namespace rd {

struct GenDev {
  int material, nclasses;
  long long count, offset;
  double lo[3], hi[3], cell, vrand;
  int nx[3];
  double clo[kMaxSizeClasses], chi[kMaxSizeClasses], cum[kMaxSizeClasses];
  int exact, within, random;
  unsigned long long perm_a, perm_b;  // exact counts on a lattice: particle k takes site (perm_a k + perm_b) mod count
  long long cend[kMaxSizeClasses];  // exact counts: class c holds block indices [cend[c-1], cend[c])
  double cmean[kMaxSizeClasses], csd[kMaxSizeClasses];
};

// Counter-based random numbers: the same (seed, particle, stream) always gives the same value on any backend.
KOKKOS_INLINE_FUNCTION double hash_uniform(std::uint64_t seed, std::uint64_t id, std::uint64_t stream) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + id * 0xBF58476D1CE4E5B9ull + stream * 0x94D049BB133111EBull + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z = z ^ (z >> 31);
  return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);
}

// The radius of particle `id` in a class [lo, hi]: uniform, or (within = normal) normal with mean and deviation sd,
// truncated to the class by rejection (Box-Muller on counter-based numbers; after 64 rejections, a class deep in
// the normal's tail, uniform). count_to_volume() counts with the same radii.
KOKKOS_INLINE_FUNCTION double class_radius(std::uint64_t seed, long long id, double lo, double hi, int within, double mean, double sd) {
  if (within == static_cast<int>(GenerationSpec::Within::normal) && sd > 0.0 && hi > lo) {
    for (int k = 0; k < 64; ++k) {
      const double u1 = hash_uniform(seed, id, 16 + 2 * k), u2 = hash_uniform(seed, id, 17 + 2 * k);
      const double r = mean + sd * compat::sqrt(-2.0 * compat::log(1.0 - u1)) * compat::cos(2.0 * M_PI * u2);
      if (r >= lo && r <= hi) return r;
    }
  }
  return lo + hash_uniform(seed, id, 1) * (hi - lo);
}

// Random radii on a jittered lattice per block of cfg.blocks (allocated by the caller); a block with
// random_positions puts each centre uniformly at random in its region, at least one radius inside it.
template <int D, class Space, class F> void generate_particles(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  long long offset = 0;
  auto x = e.p.x, v = e.p.v;
  auto rad = e.p.radius;
  auto mat = e.p.material;
  const std::uint64_t seed = e.cfg.seed;
  for (const auto& b : e.cfg.blocks) {
    GenDev g{};
    g.material = b.material;
    g.nclasses = b.nclasses;
    g.count = b.count;
    g.offset = offset;
    g.cell = 2.0 * b.rmax() * (1.0 + b.gap);
    g.vrand = b.random_velocity;
    for (int d = 0; d < 3; ++d) {
      g.lo[d] = b.lo[d];
      g.hi[d] = b.hi[d];
      g.nx[d] = d < D ? std::max(1, static_cast<int>(std::floor((b.hi[d] - b.lo[d]) / g.cell))) : 1;
    }
    long long end = 0;
    for (int c = 0; c < kMaxSizeClasses; ++c) {
      g.clo[c] = b.class_lo[c];
      g.chi[c] = b.class_hi[c];
      g.cum[c] = b.cum[c];
      end += b.class_count[c];
      g.cend[c] = end;
      g.cmean[c] = b.class_mean[c];
      g.csd[c] = b.class_sd[c];
    }
    g.exact = b.exact_counts ? 1 : 0;
    g.within = static_cast<int>(b.within);
    g.random = b.random_positions ? 1 : 0;
    // exact counts fill the classes one after the other: spread them over the lattice by a golden-ratio stride
    // (coprime to the count, so every site is taken once) instead of stacking the classes
    g.perm_a = 1;
    g.perm_b = 0;
    if (b.exact_counts && b.count > 2) {
      const auto n = static_cast<unsigned long long>(b.count);
      unsigned long long a = static_cast<unsigned long long>(0.6180339887498949 * static_cast<double>(n)) | 1ull;
      auto gcd = [](unsigned long long u, unsigned long long w) {
        while (w) {
          const unsigned long long t = u % w;
          u = w;
          w = t;
        }
        return u;
      };
      while (gcd(a, n) != 1) a += 2;
      g.perm_a = a % n;
      g.perm_b = static_cast<unsigned long long>(hash_uniform(seed, static_cast<std::uint64_t>(offset), 15) * static_cast<double>(n)) % n;
    }
    Kokkos::parallel_for(
        "rd::generate", Policy(0, b.count), KOKKOS_LAMBDA(const long long k) {
          const long long gid = g.offset + k;
          int c = 0;
          if (g.exact) {
            while (c < g.nclasses - 1 && k >= g.cend[c]) ++c;
          } else {
            const double u0 = hash_uniform(seed, gid, 0);
            while (c < g.nclasses - 1 && u0 > g.cum[c]) ++c;
          }
          const double r = g.exact || g.within ? class_radius(seed, gid, g.clo[c], g.chi[c], g.within, g.cmean[c], g.csd[c])
                                               : g.clo[c] + hash_uniform(seed, gid, 1) * (g.chi[c] - g.clo[c]);
          long long rest = g.exact ? static_cast<long long>((g.perm_a * static_cast<unsigned long long>(k) + g.perm_b) % static_cast<unsigned long long>(g.count)) : k;
          for (int d = 0; d < D; ++d) {
            if (g.random) {
              const double a = g.lo[d] + r, span = g.hi[d] - g.lo[d] - 2.0 * r;
              x(gid, d) = span > 0.0 ? a + span * hash_uniform(seed, gid, 2 + d) : 0.5 * (g.lo[d] + g.hi[d]);
            } else {
              const long long site = (d == D - 1) ? rest : rest % g.nx[d];
              rest = (d == D - 1) ? 0 : rest / g.nx[d];
              const double free = 0.5 * g.cell - r;
              x(gid, d) = g.lo[d] + (static_cast<double>(site) + 0.5) * g.cell + free * (2.0 * hash_uniform(seed, gid, 2 + d) - 1.0);
            }
            v(gid, d) = g.vrand * (2.0 * hash_uniform(seed, gid, 5 + d) - 1.0);
          }
          rad(gid) = r;
          mat(gid) = g.material;
        });
    offset += b.count;
  }
}

// Explicit particles from host arrays (allocated by the caller).
template <int D, class Space, class F> void copy_particles(EngineData<D, Space, F>& e, const ParticleInput& in) {
  constexpr int R = rot_dim(D);
  const long long n = e.p.n;
  using HD = Kokkos::View<const double* [D], Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>;
  using HR = Kokkos::View<const double* [R], Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>;
  Kokkos::deep_copy(e.p.x, HD(in.x.data(), n));
  if (!in.v.empty()) Kokkos::deep_copy(e.p.v, HD(in.v.data(), n));
  if (!in.w.empty()) Kokkos::deep_copy(e.p.w, HR(in.w.data(), n));
  Kokkos::deep_copy(e.p.radius, Kokkos::View<const double*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(in.radius.data(), n));
  if (!in.material.empty())
    Kokkos::deep_copy(e.p.material, Kokkos::View<const int*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(in.material.data(), n));
  if (!in.flags.empty())
    Kokkos::deep_copy(e.p.flags, Kokkos::View<const unsigned*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(in.flags.data(), n));
  if (in.nvert.empty()) return;
  // polygons: set_masses derives their radius, mass, inertia and solid share from the vertices
  constexpr int K = 2 * kMaxPolygonVertices;
  if (D != 2) throw std::runtime_error("engine: polygon particles are 2D only");
  if (!in.body.empty()) throw std::runtime_error("engine: polygon particles and clumps do not mix in one engine");
  if (in.nvert.size() != static_cast<std::size_t>(n) || in.vertices.size() != static_cast<std::size_t>(n * K) ||
      (!in.angle.empty() && in.angle.size() != static_cast<std::size_t>(n)))
    throw std::runtime_error("engine: polygon input needs nvert (n), vertices (n x 2 x kMaxPolygonVertices) and angle (n or none)");
  for (int k : in.nvert)
    if (k != 0 && (k < 3 || k > kMaxPolygonVertices)) throw std::runtime_error("engine: a polygon particle has 3 to 8 vertices");
  e.p.nvert = decltype(e.p.nvert)("rd::nvert", n);
  e.p.vert = decltype(e.p.vert)("rd::vert", n);
  e.p.angle = decltype(e.p.angle)("rd::angle", n);
  e.p.solid = decltype(e.p.solid)("rd::solid", n);
  Kokkos::deep_copy(e.p.nvert, Kokkos::View<const int*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(in.nvert.data(), n));
  using HK = Kokkos::View<const double* [K], Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>;
  Kokkos::deep_copy(e.p.vert, HK(in.vertices.data(), n));
  if (!in.angle.empty()) Kokkos::deep_copy(e.p.angle, Kokkos::View<const double*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(in.angle.data(), n));
}

// Bonds from the input (after set_masses: ids are the input rows, no re-sort yet): each bond's centre and normal in
// both particles' body frames, and each particle's bond slots. Set-up from the input's host arrays, like the copy
// above; the slots are filled in bond order, so they do not depend on threads.
template <int D, class Space, class F> void setup_bonds(EngineData<D, Space, F>& e, const ParticleInput& in) {
  auto& B = e.bonds;
  B.n = static_cast<long long>(in.bonds.size());
  if (B.n == 0) return;
  if (D != 2) throw std::runtime_error("engine: bonds are 2D only");
  if (in.nvert.empty())  // (the bond turns with the particles: their angles live with the polygons' arrays)
    throw std::runtime_error("engine: bonds need the polygon input arrays (nvert, vertices, angle; a disc has nvert 0)");
  if (!in.body.empty()) throw std::runtime_error("engine: bonds and clumps do not mix in one engine");
  const long long n = e.p.n;
  constexpr int K = 2 * kMaxPolygonVertices;
  auto ids = Kokkos::create_mirror_view(B.ids = decltype(B.ids)("rd::bond_ids", B.n));
  auto spec = Kokkos::create_mirror_view(B.spec = decltype(B.spec)("rd::bond_spec", B.n));
  auto anchor = Kokkos::create_mirror_view(B.anchor = decltype(B.anchor)("rd::bond_anchor", B.n));
  auto axis = Kokkos::create_mirror_view(B.axis = decltype(B.axis)("rd::bond_axis", B.n));
  B.force = decltype(B.force)("rd::bond_force", B.n);
  B.state = decltype(B.state)("rd::bond_state", B.n);
  B.crack = decltype(B.crack)("rd::bond_crack", B.n);
  B.released = decltype(B.released)("rd::bond_released", B.n);
  auto slot = Kokkos::create_mirror_view(e.p.bond_slot = decltype(e.p.bond_slot)("rd::bond_slot", n));
  Kokkos::deep_copy(slot, -1);
  const double skin = e.cfg.skin;
  for (long long b = 0; b < B.n; ++b) {
    const BondSpec& s = in.bonds[b];
    const std::string what = "engine: bond " + std::to_string(b);
    if (s.id_i < 0 || s.id_i >= n || s.id_j < 0 || s.id_j >= n || s.id_i == s.id_j)
      throw std::runtime_error(what + " needs two different particles among the " + std::to_string(n));
    if (!(s.half_width > 0) || !(s.kn > 0) || !(s.ks > 0) || !(s.tensile > 0) || !(s.cohesion > 0) || !(s.tan_phi >= 0) || !(s.beta_m >= 0))
      throw std::runtime_error(what + ": half-width, stiffnesses and strengths must be positive, tan(phi) and beta_m not negative");
    const double nl = std::hypot(s.normal[0], s.normal[1]);
    if (!(nl > 0)) throw std::runtime_error(what + ": the normal must not be zero");
    ids(b, 0) = s.id_i;
    ids(b, 1) = s.id_j;
    spec(b) = s;
    for (int side = 0; side < 2; ++side) {
      const long long p = side == 0 ? s.id_i : s.id_j;
      // its reach (a polygon's farthest vertex from its centre): the bond's centre within it, so that the pair is listed
      double reach = in.radius[p];
      if (!in.nvert.empty() && in.nvert[p] > 0) {
        reach = 0.0;
        for (int k = 0; k < in.nvert[p]; ++k) reach = std::max(reach, std::hypot(in.vertices[p * K + 2 * k], in.vertices[p * K + 2 * k + 1]));
      }
      const double th = in.angle.empty() ? 0.0 : in.angle[p], c = std::cos(th), sn = std::sin(th);
      const double dx = s.point[0] - in.x[p * D], dy = s.point[1] - in.x[p * D + 1];
      if (std::hypot(dx, dy) > reach + 0.5 * skin)
        throw std::runtime_error(what + ": its centre lies outside particle " + std::to_string(p) + "'s reach");
      anchor(b, 2 * side) = c * dx + sn * dy;  // into the body frame
      anchor(b, 2 * side + 1) = -sn * dx + c * dy;
      axis(b, 2 * side) = (c * s.normal[0] + sn * s.normal[1]) / nl;
      axis(b, 2 * side + 1) = (-sn * s.normal[0] + c * s.normal[1]) / nl;
      int k = 0;
      while (k < kMaxBondsPerParticle && slot(p, k) >= 0) ++k;
      if (k == kMaxBondsPerParticle) throw std::runtime_error(what + ": particle " + std::to_string(p) + " has more than 8 bonds");
      slot(p, k) = static_cast<int>(b);
    }
  }
  Kokkos::deep_copy(B.ids, ids);
  Kokkos::deep_copy(B.spec, spec);
  Kokkos::deep_copy(B.anchor, anchor);
  Kokkos::deep_copy(B.axis, axis);
  Kokkos::deep_copy(e.p.bond_slot, slot);
  Kokkos::deep_copy(Kokkos::subview(B.crack, Kokkos::ALL, 0), -1.0);
}

// The hard stability limit (s) of the polygon particles' step: per polygon, 2 / omega with omega^2 the sum over a
// contact and its bonds of k (1/m + rho^2 / I), doubled for a free partner of its kind (the pair estimate's
// sqrt(2)), plus each bond's bending k_n I_b / I: k the larger of the table's normal and shear stiffness against any
// material (a contact's lever rho its bounding radius), k_n A and k_s A for a bond (lever: the bond's centre). A
// sliver (a small I for its m rho^2) sets it. +inf without polygons.
template <int D, class Space, class F> double polygon_step_limit(EngineData<D, Space, F>& e) {
  if (!e.p.has_polygons()) return std::numeric_limits<double>::infinity();
  auto nv = e.p.nvert;
  auto rad = e.p.radius, mass = e.p.mass, inertia = e.p.inertia;
  auto mat = e.p.material;
  auto table = e.table;
  auto slot = e.p.bond_slot;
  auto spec = e.bonds.spec;
  auto anchor = e.bonds.anchor;
  auto ids = e.bonds.ids;
  auto id = e.p.id;
  const int nmat = e.nmat;
  const double thick = e.cfg.thickness;
  const bool bonded = e.bonds.n > 0;
  double least = std::numeric_limits<double>::infinity();
  Kokkos::parallel_reduce(
      "rd::polygon_step_limit", typename ViewTypes<D, Space>::Policy(0, e.p.n),
      KOKKOS_LAMBDA(const long long i, double& lo) {
        if (nv(i) == 0) return;
        const double m = mass(i), I = inertia(i), r = rad(i);
        double k = 0.0;
        for (int other = 0; other < nmat; ++other) {
          const ContactParams p = pick_params<F>(table, nmat, mat(i), other);
          double A, L, kn, ks;
          contact::modulus_geometry<D>(r, r, thick, A, L);
          contact::linear_stiffness(p, A, L, kn, ks);
          k = k > kn ? k : kn;
          k = k > ks ? k : ks;
        }
        double w2 = 2.0 * k * (1.0 / m + r * r / I);
        for (int s = 0; bonded && s < kMaxBondsPerParticle; ++s) {
          const int b = slot(i, s);
          if (b < 0) break;
          const int side = ids(b, 0) == id(i) ? 0 : 1;
          const double rho2 = anchor(b, 2 * side) * anchor(b, 2 * side) + anchor(b, 2 * side + 1) * anchor(b, 2 * side + 1);
          double A, Ib;
          contact::bond_section(spec(b).half_width, thick, A, Ib);
          const double kb = (spec(b).kn > spec(b).ks ? spec(b).kn : spec(b).ks) * A;
          w2 += 2.0 * (kb * (1.0 / m + rho2 / I) + spec(b).kn * Ib / I);
        }
        const double limit = 2.0 / compat::sqrt(w2);
        if (limit < lo) lo = limit;
      },
      Kokkos::Min<double>(least));
  return least;
}

// index_of_id(id(i)) = i: after the ids are set and after every re-sort.
template <int D, class Space, class F> void refresh_index_of_id(EngineData<D, Space, F>& e) {
  auto id = e.p.id;
  auto idx = e.p.index_of_id;
  Kokkos::parallel_for(
      "rd::index_of_id", typename ViewTypes<D, Space>::Policy(0, e.p.n), KOKKOS_LAMBDA(const long long i) { idx(id(i)) = static_cast<int>(i); });
}

// Ids, masses, inertias, 1/m and rotation flags from radius, material and the flags given.
template <int D, class Space, class F> void set_masses(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  constexpr int R = rot_dim(D);
  auto id = e.p.id;
  auto rad = e.p.radius, mass = e.p.mass, inertia = e.p.inertia, inv_mass = e.p.inv_mass;
  auto mat = e.p.material;
  auto dens = e.density;
  auto flags = e.p.flags;
  auto w = e.p.w;
  const double t = e.cfg.thickness;
  const bool locked = e.cfg.rotation_locked || !F::rotation;
  const bool poly = e.p.has_polygons();
  auto nv = e.p.nvert;
  auto vt = e.p.vert;
  auto solid = e.p.solid;
  Kokkos::parallel_for(
      "rd::masses", Policy(0, e.p.n), KOKKOS_LAMBDA(const long long i) {
        id(i) = i;
        double m, I;
        if (poly && nv(i) > 0) {  // a polygon: its bounding circle about the centroid, area and polar moment
          double vb[2 * kMaxPolygonVertices], area, polar, r2 = 0.0;
          for (int k = 0; k < 2 * nv(i); ++k) vb[k] = vt(i, k);
          for (int k = 0; k < nv(i); ++k) {
            const double rk = vb[2 * k] * vb[2 * k] + vb[2 * k + 1] * vb[2 * k + 1];
            if (rk > r2) r2 = rk;
          }
          poly::area_moment(vb, nv(i), area, polar);
          rad(i) = compat::sqrt(r2);
          m = dens(mat(i)) * area * t;
          I = dens(mat(i)) * polar * t;
          solid(i) = area / (3.14159265358979323846 * r2);
        } else {
          ball_mass_inertia(D, dens(mat(i)), rad(i), t, m, I);
          if (poly) solid(i) = 1.0;
        }
        mass(i) = m;
        inertia(i) = I;
        // the pair kernel's 1 / m (0: translation prescribed)
        inv_mass(i) = (flags(i) & kFlagFixed) ? 0.0 : 1.0 / m;
        if (locked) flags(i) |= kFlagNoRotation;
        if (flags(i) & kFlagNoRotation)
          for (int c = 0; c < R; ++c) w(i, c) = 0.0;
      });
  refresh_index_of_id(e);
}

// Radius expansion of the dense placement: radius *= factor for every particle that is not fixed. A clump grows
// about its centre of mass: its pebbles' offsets and their distances from it scale too (masses stay, as the discs').
template <int D, class Space, class F> void scale_radii(EngineData<D, Space, F>& e, double factor) {
  auto rad = e.p.radius;
  auto flags = e.p.flags;
  auto body = e.p.body;
  auto offset = e.p.offset;
  auto x = e.p.x;
  auto bx = e.bodies.x;
  const bool clumps = e.bodies.n > 0;
  Kokkos::parallel_for(
      "rd::scale_radii", typename ViewTypes<D, Space>::Policy(0, e.p.n), KOKKOS_LAMBDA(const long long i) {
        if (flags(i) & kFlagFixed) return;
        rad(i) *= factor;
        if (!clumps) return;
        const int b = body(i);
        if (b < 0) return;
        for (int d = 0; d < D; ++d) {
          offset(i, d) *= factor;
          x(i, d) = bx(b, d) + factor * (x(i, d) - bx(b, d));
        }
      });
}

// Regions of a dense placement by id range: particle id in [id_end[b-1], id_end[b]) belongs to box b.
struct PlacementRegions {
  int n = 0;
  double lo[kMaxBoxes][3], hi[kMaxBoxes][3];
  long long id_end[kMaxBoxes];
};

// A dense placement's start beside fixed particles (settled earlier stages): every free particle that overlaps a
// fixed one at its present radius gets a new uniformly random centre in its region (streams by `round`, so that
// repeated rounds draw anew). The pair list must be current for the present positions and radii. Returns how
// many were moved.
template <int D, class Space, class F>
long long redraw_blocked(EngineData<D, Space, F>& e, const PlacementRegions& reg, std::uint64_t seed, int round) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  const long long n = e.p.n;
  Kokkos::View<int*, Space> hit("rd::blocked", n);
  auto x = e.p.x;
  auto rad = e.p.radius;
  auto flags = e.p.flags;
  auto id = e.p.id;
  auto own = e.pairs.owner, par = e.pairs.partner;
  Kokkos::parallel_for(
      "rd::placement_blocked", Policy(0, e.pairs.npairs), KOKKOS_LAMBDA(const long long k) {
        const int i = own(k), j = par(k);
        const bool fi = flags(i) & kFlagFixed, fj = flags(j) & kFlagFixed;
        if (fi == fj) return;
        double d2 = 0.0;
        for (int d = 0; d < D; ++d) d2 += (x(j, d) - x(i, d)) * (x(j, d) - x(i, d));
        const double rs = rad(i) + rad(j);
        if (d2 < rs * rs) Kokkos::atomic_fetch_or(&hit(fi ? j : i), 1);
      });
  long long moved = 0;
  Kokkos::parallel_reduce(
      "rd::placement_redraw", Policy(0, n),
      KOKKOS_LAMBDA(const long long i, long long& acc) {
        if (!hit(i)) return;
        int b = 0;
        while (b < reg.n - 1 && id(i) >= reg.id_end[b]) ++b;
        const double r = rad(i);
        for (int d = 0; d < D; ++d) {
          const double a = reg.lo[b][d] + r, span = reg.hi[b][d] - reg.lo[b][d] - 2.0 * r;
          x(i, d) = span > 0.0 ? a + span * hash_uniform(seed, static_cast<std::uint64_t>(id(i)), 64 + 4 * round + d) : 0.5 * (reg.lo[b][d] + reg.hi[b][d]);
        }
        ++acc;
      },
      moved);
  return moved;
}

// v = src[perm] row by row, for any per-particle view (a view not sized to n, like an unset reference, is left).
template <class Space, class View, class Perm> void permute_rows(View& v, const Perm& perm, long long n) {
  if (v.extent(0) != static_cast<std::size_t>(n)) return;
  View tmp(v.label(), v.layout());
  using T = typename View::value_type;
  const std::size_t per = v.span() / (n > 0 ? n : 1);
  T* s = v.data();
  T* d = tmp.data();
  Kokkos::parallel_for(
      "rd::permute", Kokkos::RangePolicy<Space>(0, n), KOKKOS_LAMBDA(const long long i) {
        for (std::size_t c = 0; c < per; ++c) d[i * per + c] = s[static_cast<std::size_t>(perm(i)) * per + c];
      });
  v = tmp;
}

// Every per-particle array into the order given by perm (new index i holds old particle perm(i)).
template <int D, class Space, class F, class Perm> void resort_particles(EngineData<D, Space, F>& e, const Perm& perm) {
  const long long n = e.p.n;
  e.p.for_each_array([&](const char*, auto& view) { permute_rows<Space>(view, perm, n); });
  refresh_index_of_id(e);
}

// Per-particle values set from outside between steps (IEngine::set_particle_values): velocity, angular velocity
// or the fixed / rotation-locked flags of the particles with the given ids.
template <int D, class Space, class F>
void set_particle_values(EngineData<D, Space, F>& e, const std::string& what, const std::vector<long long>& ids, const std::vector<double>& values) {
  constexpr int R = rot_dim(D);
  const int cols = what == "v" ? D : what == "w" ? R : what == "flags" ? 1 : 0;
  if (cols == 0) throw std::runtime_error("set_particle_values: '" + what + "' is not one of v, w, flags");
  const long long m = static_cast<long long>(ids.size());
  if (static_cast<long long>(values.size()) != m * cols)
    throw std::runtime_error("set_particle_values: " + std::to_string(values.size()) + " values for " + std::to_string(m) + " ids, expected " +
                             std::to_string(m * cols) + " (" + std::to_string(cols) + " per particle for '" + what + "')");
  for (long long k = 0; k < m; ++k) {
    if (ids[k] < 0 || ids[k] >= e.p.n)
      throw std::runtime_error("set_particle_values: particle id " + std::to_string(ids[k]) + " is not one of 0 to " + std::to_string(e.p.n - 1));
    if (what == "flags" && (values[k] != std::floor(values[k]) || values[k] < 0 || values[k] > (kFlagFixed | kFlagNoRotation)))
      throw std::runtime_error("set_particle_values: flags " + std::to_string(values[k]) + " for particle id " + std::to_string(ids[k]) +
                               ": allowed 0 to 3 (1 fixed, 2 rotation locked)");
  }
  if (m == 0) return;
  using Mem = typename Space::memory_space;
  Kokkos::View<long long*, Mem> idv("rd::set_ids", m);
  Kokkos::View<double*, Mem> val("rd::set_values", values.size());
  Kokkos::deep_copy(idv, Kokkos::View<const long long*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(ids.data(), m));
  Kokkos::deep_copy(val, Kokkos::View<const double*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(values.data(), values.size()));
  auto idx = e.p.index_of_id;
  auto flags = e.p.flags;
  long long pebble = std::numeric_limits<long long>::max();
  Kokkos::parallel_reduce(
      "rd::set_check", typename ViewTypes<D, Space>::Policy(0, m),
      KOKKOS_LAMBDA(const long long k, long long& lo) {
        if ((flags(idx(idv(k))) & kFlagPebble) && idv(k) < lo) lo = idv(k);
      },
      Kokkos::Min<long long>(pebble));
  if (pebble != std::numeric_limits<long long>::max())
    throw std::runtime_error("set_particle_values: particle id " + std::to_string(pebble) + " is a clump's pebble: it moves with its body");
  auto v = e.p.v;
  auto w = e.p.w;
  const int mode = cols == 1 && what == "flags" ? 2 : what == "w" ? 1 : 0;
  Kokkos::parallel_for(
      "rd::set_values", typename ViewTypes<D, Space>::Policy(0, m), KOKKOS_LAMBDA(const long long k) {
        const int i = idx(idv(k));
        if (mode == 0)
          for (int d = 0; d < D; ++d) v(i, d) = val(k * D + d);
        else if (mode == 1)
          for (int r = 0; r < R; ++r) w(i, r) = val(k * R + r);
        else
          flags(i) = (flags(i) & ~(kFlagFixed | kFlagNoRotation)) | static_cast<unsigned>(val(k));
      });
}

// The per-particle array `name` as the engine holds it (IEngine::particle_array).
template <int D, class Space, class F> ParticleArray particle_array(EngineData<D, Space, F>& e, const std::string& name) {
  ParticleArray out;
  bool found = false;
  e.p.for_each_array([&](const char* n, auto& view) {
    if (found || name != n) return;
    using V = std::decay_t<decltype(view)>;
    using T = std::remove_cv_t<typename V::value_type>;
    found = true;
    out.data = view.data();
    out.rows = static_cast<long long>(view.extent(0));
    out.cols = out.rows > 0 ? static_cast<int>(view.size() / view.extent(0)) : static_cast<int>(view.extent(1) * view.extent(2));
    if (out.cols == 0) out.cols = 1;
    out.kind = std::is_same_v<T, double> ? 'd' : std::is_same_v<T, int> ? 'i' : std::is_same_v<T, unsigned> ? 'u' : std::is_same_v<T, long long> ? 'q' : 'f';
    out.host = host_reaches<V>;
    out.keep = std::make_shared<V>(view);
  });
  if (!found) {
    std::string names;
    e.p.for_each_array([&](const char* n, auto&) { names += std::string(names.empty() ? "" : ", ") + n; });
    throw std::runtime_error("no per-particle array '" + name + "': the engine holds " + names);
  }
  return out;
}

}  // namespace rd
