// Engine<D, Space, F>: particle state in Kokkos Views (structure of arrays), the Verlet pair list, and the
// time step as a readable sequence of kernels. Included only by the generated instantiation files.
//
// Determinism: pair forces are computed once per pair (orientation fixed by the ownership rule), written to
// per-pair arrays, and gathered per particle in the order of the partner's id; walls follow in their fixed
// order. No floating-point atomics, so results are bitwise identical for any thread count, after a re-sort
// and after extra list rebuilds.
//
// Rigid bodies (clumps, bonded clusters) later: forces and torques are accumulated per element here; a body
// reduction between gather() and integrate() will sum them per body, leaving the contact kernels unchanged.
#pragma once
#include <Kokkos_Core.hpp>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "backends/spaces.hpp"
#include "kernels/contact/contact.hpp"
#include "kernels/engine.hpp"
#include "kernels/geometry.hpp"
#include "kernels/neighbor.hpp"
#include "kernels/reduce.hpp"
#include "kernels/walls.hpp"

namespace rd {

// Measurement boxes and regions by value for a kernel (CUDA lambdas cannot capture function-local types).
struct BoxSet {
  double lo[kMaxBoxes][3], hi[kMaxBoxes][3];
};
struct RegionSet {
  double c[kMaxBoxes][3], r[kMaxBoxes];
};

struct GenDev {
  int material, nclasses;
  long long count, offset;
  double lo[3], cell, vrand;
  int nx[3];
  double clo[kMaxSizeClasses], chi[kMaxSizeClasses], cum[kMaxSizeClasses];
};

// Counter-based random numbers: the same (seed, particle, stream) always gives the same value on any backend.
KOKKOS_INLINE_FUNCTION double hash_uniform(std::uint64_t seed, std::uint64_t id, std::uint64_t stream) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + id * 0xBF58476D1CE4E5B9ull + stream * 0x94D049BB133111EBull + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z = z ^ (z >> 31);
  return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);
}

template <int D, class Space, class F> class Engine final : public IEngine {
 public:
  static constexpr int R = rot_dim(D);
  using Mem = typename Space::memory_space;
  template <class T> using V1 = Kokkos::View<T*, Mem>;
  // per-pair data (springs, results, losses): ROLLERDEM_PAIR_PRECISION; always computed and summed in double
#if defined(ROLLERDEM_PAIR_FLOAT)
  using PairReal = float;
#else
  using PairReal = double;
#endif
  using VPD = Kokkos::View<PairReal* [D], Kokkos::LayoutRight, Mem>;
  using VPRot = Kokkos::View<PairReal* [R], Kokkos::LayoutRight, Mem>;
  using VD = Kokkos::View<double* [D], Kokkos::LayoutRight, Mem>;
  using VR = Kokkos::View<double* [R], Kokkos::LayoutRight, Mem>;
  using VWD = Kokkos::View<double** [D], Kokkos::LayoutRight, Mem>;
  using VWR = Kokkos::View<double** [R], Kokkos::LayoutRight, Mem>;
  using VAcc = Kokkos::View<double* [6], Kokkos::LayoutRight, Mem>;  // normal, shear, friction, rolling, local, wall work
  using VAux = Kokkos::View<PairReal* [5], Kokkos::LayoutRight, Mem>;  // pair losses (4) and stored energy
  // per pair: force on the owner (D), torques on owner and partner (R each), in one row so that the gather
  // reads one or two cache lines per contact instead of three
  using VPR = Kokkos::View<PairReal* [D + 2 * R], Kokkos::LayoutRight, Mem>;
  static constexpr int kTi = D, kTj = D + R;  // column offsets of the torques in a VPR row
  using Policy = Kokkos::RangePolicy<Space>;

  Engine(const EngineConfig& cfg, std::string kernel) : cfg_(cfg), kernel_(std::move(kernel)) {
    if (cfg.dim != D) throw std::runtime_error("engine: dimension mismatch");
    nmat_ = cfg.nmat;
    table_ = V1<ContactParams>("rd::table", cfg.table.size());
    set_contact_table(cfg.table);
    density_ = V1<double>("rd::density", cfg.density.size());
    auto dh = Kokkos::create_mirror_view(density_);
    for (std::size_t k = 0; k < cfg.density.size(); ++k) dh(k) = cfg.density[k];
    Kokkos::deep_copy(density_, dh);
    nwall_ = static_cast<int>(cfg.walls.size());
    if (nwall_ > kMaxWalls) throw std::runtime_error("engine: at most 16 walls");
    walls_ = V1<WallDev>("rd::walls", nwall_ > 0 ? nwall_ : 1);
    walls_h_ = Kokkos::create_mirror_view(walls_);
    for (int w = 0; w < nwall_; ++w) walls_h_(w) = make_wall_dev(cfg.walls[w], D);
    Kokkos::deep_copy(walls_, walls_h_);
    for (int c = 0; c < 3; ++c) gravity_[c] = cfg.gravity[c];
    alpha_ = cfg.local_damping;
  }

  // ---- set-up ---------------------------------------------------------------------------------------
  void generate() override {
    long long n = 0;
    for (const auto& b : cfg_.blocks) n += b.count;
    allocate(n);
    long long offset = 0;
    auto x = x_, v = v_;
    auto rad = radius_;
    auto mat = mat_;
    const std::uint64_t seed = cfg_.seed;
    for (const auto& b : cfg_.blocks) {
      GenDev g{};
      g.material = b.material;
      g.nclasses = b.nclasses;
      g.count = b.count;
      g.offset = offset;
      g.cell = 2.0 * b.rmax() * (1.0 + b.gap);
      g.vrand = b.random_velocity;
      for (int d = 0; d < 3; ++d) {
        g.lo[d] = b.lo[d];
        g.nx[d] = d < D ? std::max(1, static_cast<int>(std::floor((b.hi[d] - b.lo[d]) / g.cell))) : 1;
      }
      for (int c = 0; c < kMaxSizeClasses; ++c) {
        g.clo[c] = b.class_lo[c];
        g.chi[c] = b.class_hi[c];
        g.cum[c] = b.cum[c];
      }
      Kokkos::parallel_for(
          "rd::generate", Policy(0, b.count), KOKKOS_LAMBDA(const long long k) {
            const long long gid = g.offset + k;
            const double u0 = hash_uniform(seed, gid, 0);
            int c = 0;
            while (c < g.nclasses - 1 && u0 > g.cum[c]) ++c;
            const double r = g.clo[c] + hash_uniform(seed, gid, 1) * (g.chi[c] - g.clo[c]);
            long long rest = k;
            for (int d = 0; d < D; ++d) {
              const long long site = (d == D - 1) ? rest : rest % g.nx[d];
              rest = (d == D - 1) ? 0 : rest / g.nx[d];
              const double free = 0.5 * g.cell - r;
              x(gid, d) = g.lo[d] + (static_cast<double>(site) + 0.5) * g.cell + free * (2.0 * hash_uniform(seed, gid, 2 + d) - 1.0);
              v(gid, d) = g.vrand * (2.0 * hash_uniform(seed, gid, 5 + d) - 1.0);
            }
            rad(gid) = r;
            mat(gid) = g.material;
          });
      offset += b.count;
    }
    finish_setup();
  }

  void set_particles(const ParticleInput& in) override {
    const long long n = static_cast<long long>(in.radius.size());
    allocate(n);
    using HD = Kokkos::View<const double* [D], Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>;
    using HR = Kokkos::View<const double* [R], Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>;
    Kokkos::deep_copy(x_, HD(in.x.data(), n));
    if (!in.v.empty()) Kokkos::deep_copy(v_, HD(in.v.data(), n));
    if (!in.w.empty()) Kokkos::deep_copy(w_, HR(in.w.data(), n));
    Kokkos::deep_copy(radius_, Kokkos::View<const double*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(in.radius.data(), n));
    if (!in.material.empty())
      Kokkos::deep_copy(mat_, Kokkos::View<const int*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(in.material.data(), n));
    if (!in.flags.empty())
      Kokkos::deep_copy(flags_, Kokkos::View<const unsigned*, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>(in.flags.data(), n));
    finish_setup();
  }

  // ---- the time step ---------------------------------------------------------------------------------
  void run(long long steps) override {
    if (!has_particles_) throw std::runtime_error("engine: call generate() or set_particles() before run()");
    if (!forces_valid_) {
      rebuild(false);
      compute_forces(0.0);  // no history increment at the first evaluation
      forces_valid_ = true;
    }
    for (long long s = 0; s < steps; ++s) {
      step_begin();
      step_forces();
      step_end();
    }
  }
  void step_begin() override {
    if (!forces_valid_) run(0);
    const double max_disp2 = timed(times_.integrate, [&] { return integrate_first_half(); });
    time_ += cfg_.dt;
    ++step_;
    if (max_disp2 > 0.25 * cfg_.skin * cfg_.skin) timed(times_.neighbor, [&] { return rebuild(want_resort()), 0.0; });
  }
  void step_forces() override { compute_forces(cfg_.dt); }
  void step_end() override {
    timed(times_.integrate, [&] { return integrate_second_half(), 0.0; });
  }

  void set_wall_state(int w, const std::array<double, 3>& pos, const std::array<double, 3>& vel, const std::array<double, 3>& om,
                      double angle) override {
    WallDev& d = walls_h_(w);
    for (int c = 0; c < 3; ++c) {
      d.p[c] = pos[c];
      d.vel[c] = vel[c];
      d.omega[c] = om[c];
    }
    d.angle = angle;
    d.cos_a = std::cos(angle);
    d.sin_a = std::sin(angle);
    d.t_ref = time_;
    Kokkos::deep_copy(walls_, walls_h_);
  }

  double wall_max_overlap(int iw) override {
    auto x = x_;
    auto rad = radius_;
    const WallDev W = walls_h_(iw);
    const double tau = time_ - W.t_ref;
    double m = -std::numeric_limits<double>::infinity();
    Kokkos::parallel_reduce(
        "rd::wall_max_overlap", Policy(0, n_),
        KOKKOS_LAMBDA(const long long i, double& acc) {
          const WallHit<D> hit = wall_hit<D>(W, load<D>(x, i), tau);
          const double o = rad(i) - hit.dist;
          if (o > acc) acc = o;
        },
        Kokkos::Max<double>(m));
    return m;
  }

  void set_reference() override {
    if (x0_.extent(0) != static_cast<std::size_t>(n_)) x0_ = VD("rd::x0", n_);
    Kokkos::deep_copy(x0_, x_);
  }

  std::vector<RegionStats> region_stats(const std::vector<Region>& regions) override {
    const int nr = static_cast<int>(regions.size());
    if (nr > kMaxBoxes) throw std::runtime_error("engine: at most 16 measurement regions per call");
    if (!forces_valid_) run(0);
    RegionSet rs{};
    for (int q = 0; q < nr; ++q) {
      for (int d = 0; d < 3; ++d) rs.c[q][d] = regions[q].centre[d];
      rs.r[q] = regions[q].radius;
    }
    auto x = x_, v = v_;
    auto rad = radius_;
    auto dist2 = [=] KOKKOS_FUNCTION(int q, const Vec<D>& p) {
      double d2 = 0.0;
      for (int d = 0; d < D; ++d) d2 += (p[d] - rs.c[q][d]) * (p[d] - rs.c[q][d]);
      return d2;
    };
    // per particle: solid inside (exact lens), centres inside, their velocity
    constexpr int KP = kMaxBoxes * (2 + D);
    const auto sp = bsum_.template sum<KP>("rd::region_particles", n_, KOKKOS_LAMBDA(const long long i, double* acc) {
      const Vec<D> xi = load<D>(x, i);
      for (int q = 0; q < nr; ++q) {
        const double d2 = dist2(q, xi);
        const double reach = rs.r[q] + rad(i);
        if (d2 >= reach * reach) continue;
        const double d = compat::sqrt(d2);
        acc[q * (2 + D)] += D == 2 ? geom::circle_lens_area(rad(i), rs.r[q], d) : geom::sphere_lens_volume(rad(i), rs.r[q], d);
        if (d2 < rs.r[q] * rs.r[q]) {
          acc[q * (2 + D) + 1] += 1.0;
          for (int c = 0; c < D; ++c) acc[q * (2 + D) + 2 + c] += v(i, c);
        }
      }
    });
    // per pair in contact: contact count of endpoints inside, stress of contact points inside
    auto own = owner_, par = partner_;
    auto pf = pair_r_;
    constexpr int KC = kMaxBoxes * (1 + D * D);
    const auto sc = bsum_.template sum<KC>("rd::region_contacts", npairs_, KOKKOS_LAMBDA(const long long k, double* acc) {
      const int i = own(k), j = par(k);
      const Vec<D> xi = load<D>(x, i), xj = load<D>(x, j);
      const Vec<D> l = xj - xi;
      const double len = norm(l), rsum = rad(i) + rad(j);
      if (!(len < rsum) || len <= 0.0) return;
      const double overlap = rsum - len;
      const Vec<D> xc = xi + ((rad(i) - 0.5 * overlap) / len) * l;
      const Vec<D> fj = -load<D>(pf, k);  // force on the partner
      for (int q = 0; q < nr; ++q) {
        const double r2 = rs.r[q] * rs.r[q];
        if (dist2(q, xi) < r2) acc[q * (1 + D * D)] += 1.0;
        if (dist2(q, xj) < r2) acc[q * (1 + D * D)] += 1.0;
        if (dist2(q, xc) >= r2) continue;
        for (int a = 0; a < D; ++a)
          for (int b = 0; b < D; ++b) acc[q * (1 + D * D) + 1 + a * D + b] += fj[a] * l[b];
      }
    });
    std::vector<RegionStats> out(nr);
    constexpr double pi = 3.14159265358979323846;
    for (int q = 0; q < nr; ++q) {
      const double r = regions[q].radius;
      const double size = D == 2 ? pi * r * r : 4.0 / 3.0 * pi * r * r * r;
      const double volume = D == 2 ? size * cfg_.thickness : size;
      RegionStats& o = out[q];
      o.porosity = 1.0 - sp[q * (2 + D)] / size;
      o.particles = static_cast<long long>(sp[q * (2 + D) + 1]);
      for (int c = 0; c < D; ++c) o.velocity[c] = o.particles > 0 ? sp[q * (2 + D) + 2 + c] / o.particles : 0.0;
      o.coordination = o.particles > 0 ? sc[q * (1 + D * D)] / o.particles : 0.0;
      for (int a = 0; a < D; ++a)
        for (int b = 0; b < D; ++b) o.stress[3 * a + b] = sc[q * (1 + D * D) + 1 + a * D + b] / volume;
    }
    return out;
  }

  GridFields grid_fields(const FieldGrid& g) override {
    const long long nc = g.count(D);
    constexpr int W = 1 + 2 * D;  // count, displacement, velocity
    V1<double> acc("rd::grid_fields", nc * W);
    if (x0_.extent(0) != static_cast<std::size_t>(n_)) set_reference();
    auto x = x_, v = v_, x0 = x0_;
    double lo[3], inv[3];
    int nce[3];
    for (int d = 0; d < 3; ++d) {
      lo[d] = g.lo[d];
      nce[d] = d < D ? g.cells[d] : 1;
      inv[d] = nce[d] / (g.hi[d] - g.lo[d]);
    }
    Kokkos::parallel_for(
        "rd::grid_fields", Policy(0, n_), KOKKOS_LAMBDA(const long long i) {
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

  // The boxes as plain data a device lambda can capture (at most kMaxBoxes; the callers check).
  static BoxSet box_set(const std::vector<Box>& boxes) {
    BoxSet bx{};
    for (std::size_t b = 0; b < boxes.size(); ++b)
      for (int d = 0; d < 3; ++d) {
        bx.lo[b][d] = boxes[b].lo[d];
        bx.hi[b][d] = boxes[b].hi[d];
      }
    return bx;
  }

  std::vector<double> layer_porosity(const std::vector<Box>& boxes) override {
    const int nb = static_cast<int>(boxes.size());
    if (nb > kMaxBoxes) throw std::runtime_error("engine: at most 16 layers per call");
    const BoxSet bx = box_set(boxes);
    auto x = x_;
    auto rad = radius_;
    const auto s = bsum_.template sum<kMaxBoxes>("rd::layer_porosity", n_, KOKKOS_LAMBDA(const long long i, double* acc) {
      const double z = x(i, D - 1), r = rad(i);
      for (int b = 0; b < nb; ++b) {
        bool in = true;
        for (int d = 0; d < D - 1; ++d) in = in && x(i, d) >= bx.lo[b][d] && x(i, d) < bx.hi[b][d];
        if (!in || z + r <= bx.lo[b][D - 1] || z - r >= bx.hi[b][D - 1]) continue;
        acc[b] += D == 2 ? geom::disc_area_below(r, bx.hi[b][D - 1] - z) - geom::disc_area_below(r, bx.lo[b][D - 1] - z)
                         : geom::sphere_volume_below(r, bx.hi[b][D - 1] - z) - geom::sphere_volume_below(r, bx.lo[b][D - 1] - z);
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

  std::vector<BoxStats> box_stats(const std::vector<Box>& boxes, bool select_now) override {
    const int nb = static_cast<int>(boxes.size());
    if (nb > kMaxBoxes) throw std::runtime_error("engine: at most 16 measurement boxes per call");
    if (!select_now && x0_.extent(0) != static_cast<std::size_t>(n_)) set_reference();
    const BoxSet bx = box_set(boxes);
    auto x = x_;
    auto x0 = select_now ? x_ : x0_;
    auto rad = radius_;
    auto inside = [=] KOKKOS_FUNCTION(int b, long long i) {
      for (int d = 0; d < D; ++d)
        if (x0(i, d) < bx.lo[b][d] || x0(i, d) >= bx.hi[b][d]) return false;
      return true;
    };
    constexpr int K = kMaxBoxes * (1 + D);
    const auto s = bsum_.template sum<K>("rd::box_stats", n_, KOKKOS_LAMBDA(const long long i, double* acc) {
      for (int b = 0; b < nb; ++b) {
        if (!inside(b, i)) continue;
        acc[b * (1 + D)] += 1.0;
        for (int d = 0; d < D; ++d) acc[b * (1 + D) + 1 + d] += x(i, d) - x0(i, d);
      }
    });
    const auto top = bsum_.template max<kMaxBoxes>("rd::box_top", n_, KOKKOS_LAMBDA(const long long i, double* acc) {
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

  std::array<double, 6> wall_load(int w) override {
    std::array<double, 6> out{};
    if (!record_walls_ || w < 0 || w >= nwall_) return out;
    auto wf = wall_f_;
    auto wt = wall_t_;
    auto s = bsum_.template sum<6>("rd::wall_load", n_, KOKKOS_LAMBDA(const long long i, double* acc) {
      for (int d = 0; d < D; ++d) acc[d] += wf(i, w, d);
      for (int d = 0; d < R; ++d) acc[3 + (R == 1 ? 2 : d)] += wt(i, w, d);
    });
    for (int k = 0; k < 6; ++k) out[k] = s[k];
    return out;
  }

  double drum_rest_height(double x0, double y0, double radius, double half_width) override {
    auto x = x_;
    auto rad = radius_;
    double h = -std::numeric_limits<double>::infinity();
    Kokkos::parallel_reduce(
        "rd::drum_rest_height", Policy(0, n_),
        KOKKOS_LAMBDA(const long long i, double& m) {
          const double reach = radius + rad(i);
          const double dx = x(i, 0) - x0;
          if (D == 3 && compat::fabs(x(i, 1) - y0) > half_width) return;
          if (compat::fabs(dx) >= reach) return;
          const double z = x(i, D - 1) + compat::sqrt(reach * reach - dx * dx);
          if (z > m) m = z;
        },
        Kokkos::Max<double>(h));
    return h;
  }

  // ---- queries ---------------------------------------------------------------------------------------
  double time() const override { return time_; }
  long long steps_done() const override { return step_; }
  long long num_particles() const override { return n_; }
  std::string kernel_name() const override { return kernel_; }
  std::string space_name() const override { return rd::space_name<Space>(); }
  const EngineConfig& config() const override { return cfg_; }
  PhaseTimes phase_times() const override { return times_; }
  void set_profiling(bool on) override { profiling_ = on; }
  void set_wall_culling(bool on) override {
    wall_culling_ = on;
    near_valid_ = false;
  }
  NeighborStats neighbor_stats() const override {
    NeighborStats s;
    s.pairs = npairs_;
    s.rebuilds = rebuilds_;
    s.cell_size = grid_.h;
    s.large_threshold = grid_.r_th;
    s.large_particles = nlarge_;
    return s;
  }

  double kinetic_energy() override { return energies_impl(false).kinetic(); }
  EnergyReport energies() override { return energies_impl(true); }

  long long count_contacts() override {
    auto x = x_;
    auto rad = radius_;
    auto own = owner_, par = partner_;
    long long c = 0;
    Kokkos::parallel_reduce(
        "rd::count_contacts", Policy(0, npairs_),
        KOKKOS_LAMBDA(const long long k, long long& acc) {
          const int i = own(k), j = par(k);
          double d2 = 0.0;
          for (int d = 0; d < D; ++d) d2 += (x(j, d) - x(i, d)) * (x(j, d) - x(i, d));
          const double rs = rad(i) + rad(j);
          if (d2 < rs * rs) ++acc;
        },
        c);
    return c;
  }

  void set_record_wall_forces(bool on) override { record_walls_ = on; }
  std::vector<double> wall_forces() override {
    std::vector<double> out(3 * nwall_, 0.0);
    if (nwall_ == 0 || !record_walls_) return out;
    auto wf = wall_f_;
    const int nw = nwall_;
    auto s = bsum_.template sum<3 * kMaxWalls>("rd::wall_forces", n_, KOKKOS_LAMBDA(const long long i, double* acc) {
      for (int w = 0; w < nw; ++w)
        for (int d = 0; d < D; ++d) acc[3 * w + d] += wf(i, w, d);
    });
    for (int k = 0; k < 3 * nwall_; ++k) out[k] = s[k];
    return out;
  }

  HostSnapshot snapshot() override {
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
    VD xs("rd::snap_x", n_), vs("rd::snap_v", n_), us("rd::snap_u", n_);
    const bool has_ref = x0_.extent(0) == static_cast<std::size_t>(n_);
    auto x0 = has_ref ? x0_ : x_;
    VR ws("rd::snap_w", n_);
    V1<double> rs("rd::snap_r", n_), ms("rd::snap_m", n_);
    V1<int> mats("rd::snap_mat", n_);
    V1<long long> ids("rd::snap_id", n_);
    auto x = x_, v = v_;
    auto w = w_;
    auto rad = radius_, mass = mass_;
    auto mat = mat_;
    auto id = id_;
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
    return h;
  }

  // ---- saved state ---------------------------------------------------------------------------------
  // Every member that carries over between steps, scratch arrays of the list build included (they are cheap
  // next to the pair data, and saving them leaves nothing to reason about).
  template <class Fn> void visit_state(Fn&& fn) {
    fn("n", n_);
    fn("step", step_);
    fn("time", time_);
    fn("gravity", gravity_);
    fn("alpha", alpha_);
    fn("forces_valid", forces_valid_);
    fn("has_particles", has_particles_);
    fn("record_walls", record_walls_);
    fn("grid", grid_);
    fn("ncells", ncells_);
    fn("nlarge", nlarge_);
    fn("rebuilds", rebuilds_);
    fn("npairs", npairs_);
    fn("old_npairs", old_npairs_);
    fn("table", table_);
    fn("walls", walls_h_);
    fn("id", id_);
    fn("x", x_);
    fn("v", v_);
    fn("f", f_);
    fn("xref", xref_);
    fn("w", w_);
    fn("t", t_);
    fn("radius", radius_);
    fn("mass", mass_);
    fn("inv_mass", inv_mass_);
    fn("inertia", inertia_);
    fn("material", mat_);
    fn("flags", flags_);
    fn("acc", acc_);
    fn("wall_e", wall_e_);
    fn("wall_hs", wall_hs_);
    fn("wall_f", wall_f_);
    fn("wall_mask", wall_mask_);
    fn("x0", x0_);
    fn("wall_hr", wall_hr_);
    fn("wall_t", wall_t_);
    fn("cell_of", cell_of_);
    fn("cell_start", cell_start_);
    fn("cell_fill", cell_fill_);
    fn("cell_list", cell_list_);
    fn("perm", perm_);
    fn("row_ptr", row_ptr_);
    fn("old_row_ptr", old_row_ptr_);
    fn("partner", partner_);
    fn("owner", owner_);
    fn("inc_ptr", inc_ptr_);
    fn("inc", inc_);
    fn("partner_id", partner_id_);
    fn("old_partner_id", old_partner_id_);
    fn("hist_s", hist_s_);
    fn("old_hist_s", old_hist_s_);
    fn("pair_r", pair_r_);
    fn("hist_r", hist_r_);
    fn("old_hist_r", old_hist_r_);
    fn("pair_aux", pair_aux_);
  }

  template <class T> static constexpr bool is_view() { return Kokkos::is_view<T>::value; }

  EngineState save_state() override {
    EngineState st;
    st.kernel = kernel_;
    st.dim = D;
    visit_state([&](const char* name, auto& m) {
      using T = std::remove_cv_t<std::remove_reference_t<decltype(m)>>;
      StateBlock b;
      if constexpr (is_view<T>()) {
        auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), m);
        for (int r = 0; r < 3; ++r) b.extents[r] = static_cast<long long>(m.extent(r));
        b.bytes.resize(h.span() * sizeof(typename T::value_type));
        if (!b.bytes.empty()) std::memcpy(b.bytes.data(), h.data(), b.bytes.size());
      } else {
        static_assert(std::is_trivially_copyable_v<T>);
        b.bytes.resize(sizeof(T));
        std::memcpy(b.bytes.data(), &m, sizeof(T));
      }
      st.blocks.emplace_back(name, std::move(b));
    });
    return st;
  }

  void load_state(const EngineState& st) override {
    if (st.kernel != kernel_ || st.dim != D)
      throw std::runtime_error("engine: saved state is of kernel " + st.kernel + " (" + std::to_string(st.dim) + "D), this engine runs " +
                               kernel_ + " (" + std::to_string(D) + "D)");
    std::size_t k = 0;
    visit_state([&](const char* name, auto& m) {
      using T = std::remove_cv_t<std::remove_reference_t<decltype(m)>>;
      if (k >= st.blocks.size() || st.blocks[k].first != name) throw std::runtime_error(std::string("engine: saved state lacks block ") + name);
      const StateBlock& b = st.blocks[k++].second;
      if constexpr (is_view<T>()) {
        constexpr int dyn = static_cast<int>(T::rank_dynamic);
        const std::string label = std::string("rd::") + name;
        if constexpr (dyn == 1) m = T(Kokkos::ViewAllocateWithoutInitializing(label), b.extents[0]);
        else m = T(Kokkos::ViewAllocateWithoutInitializing(label), b.extents[0], b.extents[1]);
        auto h = Kokkos::create_mirror_view(m);
        if (b.bytes.size() != h.span() * sizeof(typename T::value_type))
          throw std::runtime_error(std::string("engine: saved state block ") + name + " has the wrong size");
        if (!b.bytes.empty()) std::memcpy(h.data(), b.bytes.data(), b.bytes.size());
        Kokkos::deep_copy(m, h);
      } else {
        if (b.bytes.size() != sizeof(T)) throw std::runtime_error(std::string("engine: saved state block ") + name + " has the wrong size");
        std::memcpy(&m, b.bytes.data(), sizeof(T));
      }
    });
    wall_near_ = V1<unsigned>("rd::wall_near", n_);
    near_valid_ = false;
    // keep walls_h_ the mirror of walls_ (the same memory on a host space)
    const auto loaded = walls_h_;
    walls_ = V1<WallDev>("rd::walls", loaded.extent(0));
    walls_h_ = Kokkos::create_mirror_view(walls_);
    Kokkos::deep_copy(walls_h_, loaded);
    Kokkos::deep_copy(walls_, walls_h_);
  }

  KOKKOS_INLINE_FUNCTION static bool touching(const VD& x, const V1<double>& rad, int i, int j) {
    double d2 = 0.0;
    for (int d = 0; d < D; ++d) d2 += (x(j, d) - x(i, d)) * (x(j, d) - x(i, d));
    const double rs = rad(i) + rad(j);
    return d2 < rs * rs && d2 > 0.0;
  }

  ContactSnapshot contacts() override {
    auto x = x_;
    auto rad = radius_;
    auto id = id_;
    auto own = owner_, par = partner_;
    auto pf = pair_r_;
    V1<long long> slot("rd::contact_slot", npairs_ + 1);
    long long m = 0;
    Kokkos::parallel_scan(
        "rd::contact_scan", Policy(0, npairs_),
        KOKKOS_LAMBDA(const long long k, long long& upd, const bool final) {
          if (final) slot(k) = upd;
          if (touching(x, rad, own(k), par(k))) ++upd;
        },
        m);
    ContactSnapshot c;
    c.n = m;
    c.dim = D;
    V1<long long> ii("rd::contact_i", m), jj("rd::contact_j", m);
    VD ends("rd::contact_ends", 2 * m), xc("rd::contact_point", m), fc("rd::contact_f", m);
    V1<long long> conn("rd::contact_conn", 2 * m);
    V1<double> fn("rd::contact_fn", m);
    Kokkos::parallel_for(
        "rd::contact_fill", Policy(0, npairs_), KOKKOS_LAMBDA(const long long k) {
          if (!touching(x, rad, own(k), par(k))) return;
          const long long s = slot(k);
          const int i = own(k), j = par(k);
          ii(s) = id(i);
          jj(s) = id(j);
          const Vec<D> a = load<D>(x, i), b = load<D>(x, j);
          const Vec<D> l = b - a;
          const double len = norm(l);
          const double overlap = rad(i) + rad(j) - len;
          const Vec<D> p = a + ((rad(i) - 0.5 * overlap) / len) * l;
          const Vec<D> f = -load<D>(pf, k);  // pair_f is the force on the owner i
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

  std::uint64_t state_hash() override {
    auto x = x_, v = v_;
    auto w = w_;
    auto id = id_;
    std::uint64_t h = 0;
    Kokkos::parallel_reduce(
        "rd::state_hash", Policy(0, n_),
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

  Diagnosis diagnose() override {
    auto x = x_, v = v_;
    auto id = id_;
    double lo[3], hi[3];
    for (int d = 0; d < 3; ++d) {
      lo[d] = cfg_.domain_lo[d];
      hi[d] = cfg_.domain_hi[d];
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
    Kokkos::parallel_reduce(
        "rd::diagnose_finite", Policy(0, n_),
        KOKKOS_LAMBDA(const long long i, long long& b) {
          bool fi, in;
          double s2;
          bad_or_out(i, fi, in, s2);
          if (!fi) ++b;
        },
        bad);
    Kokkos::parallel_reduce(
        "rd::diagnose_outside", Policy(0, n_),
        KOKKOS_LAMBDA(const long long i, long long& o) {
          bool fi, in;
          double s2;
          bad_or_out(i, fi, in, s2);
          if (fi && !in) ++o;
        },
        out);
    Kokkos::parallel_reduce(
        "rd::diagnose_speed", Policy(0, n_),
        KOKKOS_LAMBDA(const long long i, double& vm) {
          bool fi, in;
          double s2;
          bad_or_out(i, fi, in, s2);
          if (fi && s2 > vm) vm = s2;
        },
        Kokkos::Max<double>(vmax));
    Kokkos::parallel_reduce(
        "rd::diagnose_worst", Policy(0, n_),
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

  // ---- controls --------------------------------------------------------------------------------------
  void set_gravity(const std::array<double, 3>& g) override {
    for (int c = 0; c < 3; ++c) gravity_[c] = g[c];
  }
  void set_local_damping(double a) override { alpha_ = a; }
  void set_contact_table(const std::vector<ContactParams>& table) override {
    if (table.size() != table_.extent(0)) throw std::runtime_error("engine: contact table size mismatch");
    auto th = Kokkos::create_mirror_view(table_);
    for (std::size_t k = 0; k < table.size(); ++k) th(k) = table[k];
    if constexpr (!F::pair_table) {  // the one entry this kernel reads
      EngineConfig c = cfg_;
      c.table = table;
      th(0) = table[representative_entry(c)];
    }
    Kokkos::deep_copy(table_, th);
  }
  void set_wall_velocity(int w, const std::array<double, 3>& vel) override {
    WallDev& d = walls_h_(w);
    for (int c = 0; c < 3; ++c) {
      d.p[c] += d.vel[c] * (time_ - d.t_ref);
      d.p2[c] += d.vel[c] * (time_ - d.t_ref);
      d.vel[c] = vel[c];
    }
    d.t_ref = time_;
    Kokkos::deep_copy(walls_, walls_h_);
  }
  std::array<double, 3> wall_position(int w) const override {
    const WallDev& d = walls_h_(w);
    return {d.p[0] + d.vel[0] * (time_ - d.t_ref), d.p[1] + d.vel[1] * (time_ - d.t_ref), d.p[2] + d.vel[2] * (time_ - d.t_ref)};
  }
  void set_velocity_all(const std::array<double, 3>& vel) override {
    auto v = v_;
    const double u[3] = {vel[0], vel[1], vel[2]};  // std::array is host-only in device code
    Kokkos::parallel_for(
        "rd::set_velocity", Policy(0, n_), KOKKOS_LAMBDA(const long long i) {
          for (int d = 0; d < D; ++d) v(i, d) = u[d];
        });
  }
  void force_rebuild(bool resort) override { rebuild(resort); }

  // Pairs a brute force finds that the list lacks, plus the difference in count, with the list's own
  // ownership rule and cutoff r_i + r_j + skin, at the positions of the last build.
  long long neighbor_mismatch() override {
    const auto c = brute_force(xref_, grid_.skin);
    return c[0] + std::llabs(c[1] - npairs_);
  }
  // Overlapping pairs (cutoff r_i + r_j, current positions) that the list lacks.
  long long missing_contacts() override { return brute_force(x_, 0.0)[0]; }

  // O(N^2) check of the pair list: {pairs within r_i + r_j + extra that the list lacks, pairs found}.
  std::array<long long, 2> brute_force(const VD& positions, double extra) {
    auto x = positions;
    auto rad = radius_;
    auto id = id_;
    auto rp = row_ptr_;
    auto pid = partner_id_;
    const Grid<D> g = grid_;
    const long long n = n_;
    Kokkos::View<long long[2], Mem> counts("rd::brute_counts");
    Kokkos::parallel_for(
        "rd::brute_force_pairs", Policy(0, n_), KOKKOS_LAMBDA(const long long i) {
          long long miss = 0, tot = 0;
          for (long long j = 0; j < n; ++j) {
            if (j == i || !g.owns(rad(i), id(i), rad(j), id(j))) continue;
            double d2 = 0.0;
            for (int d = 0; d < D; ++d) d2 += (x(j, d) - x(i, d)) * (x(j, d) - x(i, d));
            const double c = rad(i) + rad(j) + extra;
            if (d2 >= c * c) continue;
            ++tot;
            if (find_in_row(pid, rp(i), rp(i + 1), id(j)) < 0) ++miss;
          }
          Kokkos::atomic_fetch_add(&counts(0), miss);
          Kokkos::atomic_fetch_add(&counts(1), tot);
        });
    auto hc = Kokkos::create_mirror_view(counts);
    Kokkos::deep_copy(hc, counts);
    return {hc(0), hc(1)};
  }

 public:
  // The helpers below are public only because CUDA forbids extended (device) lambdas inside private or
  // protected member functions; they are not part of the IEngine interface.
  template <class Fn> double timed(double& acc, Fn&& fn) {
    if (!profiling_) return fn();
    Kokkos::fence();
    Kokkos::Timer t;
    const double r = fn();
    Kokkos::fence();
    acc += t.seconds();
    return r;
  }
  bool want_resort() const { return cfg_.resort_every > 0 && (rebuilds_ % cfg_.resort_every) == cfg_.resort_every - 1; }

  template <class PID> KOKKOS_INLINE_FUNCTION static int find_in_row(const PID& pid, int b, int e, long long key) {
    while (b < e) {
      const int m = (b + e) / 2;
      const long long v = pid(m);
      if (v == key) return m;
      if (v < key) b = m + 1;
      else e = m;
    }
    return -1;
  }

  void allocate(long long n) {
    n_ = n;
    id_ = V1<long long>("rd::id", n);
    x_ = VD("rd::x", n);
    v_ = VD("rd::v", n);
    f_ = VD("rd::f", n);
    xref_ = VD("rd::xref", n);
    w_ = VR("rd::w", n);
    t_ = VR("rd::t", n);
    radius_ = V1<double>("rd::radius", n);
    mass_ = V1<double>("rd::mass", n);
    inv_mass_ = V1<double>("rd::inv_mass", n);
    inertia_ = V1<double>("rd::inertia", n);
    mat_ = V1<int>("rd::material", n);
    flags_ = V1<unsigned>("rd::flags", n);
    acc_ = VAcc("rd::energy_acc", n);
    wall_e_ = V1<double>("rd::wall_energy", n);
    const int nw = nwall_ > 0 ? nwall_ : 1;
    wall_hs_ = VWD("rd::wall_shear", n, nw);
    wall_hr_ = VWR("rd::wall_rolling", n, nw);
    wall_f_ = VWD("rd::wall_force", n, nw);
    wall_t_ = VWR("rd::wall_torque", n, nw);
    wall_mask_ = V1<unsigned>("rd::wall_mask", n);
    wall_near_ = V1<unsigned>("rd::wall_near", n);
    near_valid_ = false;
    row_ptr_ = V1<int>("rd::row_ptr", n + 1);
    old_row_ptr_ = V1<int>("rd::old_row_ptr", n + 1);
    inc_ptr_ = V1<int>("rd::inc_ptr", n + 1);
    cell_of_ = V1<int>("rd::cell_of", n);
    perm_ = V1<int>("rd::perm", n);
    x0_ = VD();
    npairs_ = 0;
    old_npairs_ = 0;
    forces_valid_ = false;
  }

  // Masses, ids, flags, then the grid.
  void finish_setup() {
    auto id = id_;
    auto rad = radius_, mass = mass_, inertia = inertia_, inv_mass = inv_mass_;
    auto mat = mat_;
    auto dens = density_;
    auto flags = flags_;
    auto w = w_;
    const double t = cfg_.thickness;
    const bool locked = cfg_.rotation_locked || !F::rotation;
    Kokkos::parallel_for(
        "rd::masses", Policy(0, n_), KOKKOS_LAMBDA(const long long i) {
          id(i) = i;
          const double r = rad(i);
          const double rho = dens(mat(i));
          if (D == 2) {
            mass(i) = rho * 3.14159265358979323846 * r * r * t;
            inertia(i) = 0.5 * mass(i) * r * r;
          } else {
            mass(i) = rho * (4.0 / 3.0) * 3.14159265358979323846 * r * r * r;
            inertia(i) = 0.4 * mass(i) * r * r;
          }
          // the pair kernel's 1 / m (0: translation prescribed), the same value it computed each step before
          inv_mass(i) = (flags(i) & kFlagFixed) ? 0.0 : 1.0 / mass(i);
          if (locked) flags(i) |= kFlagNoRotation;
          if (flags(i) & kFlagNoRotation)
            for (int c = 0; c < R; ++c) w(i, c) = 0.0;
        });
    setup_grid();
    forces_valid_ = false;
    has_particles_ = true;
  }

  // Chooses the small/large threshold from a radius histogram (see neighbor.hpp) and sizes the grid.
  void setup_grid() {
    auto rad = radius_;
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
    const double skin = cfg_.skin;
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
    grid_.r_th = best_th;
    grid_.r_max = rmax;
    grid_.skin = skin;
    grid_.h = 2.0 * best_th + skin;
    long long total = 1;
    for (int d = 0; d < D; ++d) {
      grid_.lo[d] = cfg_.domain_lo[d];
      grid_.ncell[d] = std::max(1, static_cast<int>(std::ceil((cfg_.domain_hi[d] - cfg_.domain_lo[d]) / grid_.h)));
      total *= grid_.ncell[d];
    }
    // Huge mostly empty domains: coarsen rather than allocate more than ~4 cells per particle (+ slack).
    const long long cap = 4 * n_ + 4096;
    while (total > cap) {
      grid_.h *= 1.25;
      total = 1;
      for (int d = 0; d < D; ++d) {
        grid_.ncell[d] = std::max(1, static_cast<int>(std::ceil((cfg_.domain_hi[d] - cfg_.domain_lo[d]) / grid_.h)));
        total *= grid_.ncell[d];
      }
    }
    grid_.r_th = std::min(grid_.r_max, 0.5 * (grid_.h - skin));  // a coarser grid admits more small particles
    const double rth = grid_.r_th;
    nlarge_ = 0;
    Kokkos::parallel_reduce(
        "rd::count_large", Policy(0, n_), KOKKOS_LAMBDA(const long long i, long long& c) { c += rad(i) > rth ? 1 : 0; }, nlarge_);
    ncells_ = static_cast<int>(total);
    cell_start_ = V1<int>("rd::cell_start", ncells_ + 1);
    cell_fill_ = V1<int>("rd::cell_fill", ncells_);
    cell_list_ = V1<int>("rd::cell_list", n_);
  }

  void bin() {
    const Grid<D> g = grid_;
    auto x = x_;
    auto cof = cell_of_;
    auto fill = cell_fill_;
    auto start = cell_start_;
    auto list = cell_list_;
    auto id = id_;
    Kokkos::deep_copy(fill, 0);
    Kokkos::parallel_for(
        "rd::bin_count", Policy(0, n_), KOKKOS_LAMBDA(const long long i) {
          const int c = g.cell_of(load<D>(x, i));
          cof(i) = c;
          Kokkos::atomic_fetch_add(&fill(c), 1);
        });
    const int nc = ncells_;
    Kokkos::parallel_scan(
        "rd::bin_scan", Policy(0, nc + 1), KOKKOS_LAMBDA(const int c, int& upd, const bool final) {
          const int cnt = c < nc ? fill(c) : 0;
          if (final) start(c) = upd;
          upd += cnt;
        });
    Kokkos::deep_copy(fill, 0);
    Kokkos::parallel_for(
        "rd::bin_fill", Policy(0, n_), KOKKOS_LAMBDA(const long long i) {
          const int c = cof(i);
          const int s = Kokkos::atomic_fetch_add(&fill(c), 1);
          list(start(c) + s) = static_cast<int>(i);
        });
    Kokkos::parallel_for(
        "rd::bin_sort", Policy(0, nc), KOKKOS_LAMBDA(const int c) {
          sort_segment(list, start(c), start(c + 1), [&](int p) { return id(p); });
        });
  }

  template <class View> void permute_view(View& v) {
    View tmp(v.label(), v.layout());
    auto perm = perm_;
    const long long n = n_;
    auto src = v;
    using T = typename View::value_type;
    const std::size_t per = v.span() / (n > 0 ? n : 1);
    T* s = src.data();
    T* d = tmp.data();
    Kokkos::parallel_for(
        "rd::permute", Policy(0, n), KOKKOS_LAMBDA(const long long i) {
          for (std::size_t c = 0; c < per; ++c) d[i * per + c] = s[static_cast<std::size_t>(perm(i)) * per + c];
        });
    v = tmp;
  }

  // Spatial re-sort of all per-particle data in cell order (cache locality). Pair histories are found again
  // through perm_ in transfer_history().
  void resort() {
    Kokkos::deep_copy(perm_, cell_list_);
    permute_view(id_);
    permute_view(x_);
    permute_view(v_);
    permute_view(f_);
    permute_view(w_);
    permute_view(t_);
    permute_view(radius_);
    permute_view(mass_);
    permute_view(inv_mass_);
    permute_view(inertia_);
    permute_view(mat_);
    permute_view(flags_);
    permute_view(acc_);
    permute_view(wall_e_);
    permute_view(wall_hs_);
    permute_view(wall_hr_);
    permute_view(wall_f_);
    permute_view(wall_t_);
    permute_view(wall_mask_);
    if (x0_.extent(0) == static_cast<std::size_t>(n_)) permute_view(x0_);
    bin();
  }

  // Builds the pair list at the current positions and carries contact history over by (owner, partner id).
  double rebuild(bool resort_now) {
    bin();
    const bool permuted = resort_now && n_ > 0;
    if (permuted) resort();
    // keep the old list for the history transfer
    std::swap(row_ptr_, old_row_ptr_);
    std::swap(partner_id_, old_partner_id_);
    std::swap(hist_s_, old_hist_s_);
    std::swap(hist_r_, old_hist_r_);
    old_npairs_ = npairs_;

    const Grid<D> g = grid_;
    auto x = x_;
    auto rad = radius_;
    auto id = id_;
    auto start = cell_start_;
    auto list = cell_list_;
    auto rp = row_ptr_;
    const long long n = n_;
    auto accept = [=] KOKKOS_FUNCTION(int i, int j) {
      if (j == i || !g.owns(rad(i), id(i), rad(j), id(j))) return false;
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
    npairs_ = m;
    // Capacity with 25 % slack. The history set was swapped with the old list's and may be smaller.
    const long long cap = static_cast<long long>(m * 1.25) + 64;
    auto fit = [&](auto& view, long long need, long long size) {
      using T = std::decay_t<decltype(view)>;
      if (static_cast<long long>(view.extent(0)) < need) view = T(view.label().empty() ? "rd::pairs" : view.label(), size);
    };
    fit(partner_id_, m, cap);
    fit(hist_s_, m, cap);
    fit(hist_r_, m, cap);
    fit(partner_, m, cap);
    fit(owner_, m, cap);
    fit(pair_r_, m, cap);
    fit(pair_aux_, m, cap);
    fit(inc_, 2 * m, 2 * cap);
    auto par = partner_;
    auto own = owner_;
    auto pid = partner_id_;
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
    build_incidence();
    transfer_history(permuted);
    near_valid_ = false;
    Kokkos::deep_copy(xref_, x_);
    ++rebuilds_;
    return 0.0;
  }

  // Per particle: the pairs it belongs to, ordered by the other particle's id (deterministic gather).
  void build_incidence() {
    auto rp = row_ptr_;
    auto par = partner_;
    auto own = owner_;
    auto pid = partner_id_;
    auto id = id_;
    auto ip = inc_ptr_;
    auto inc = inc_;
    V1<int> cnt_view("rd::inc_count", n_);
    const long long n = n_, m = npairs_;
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
          sort_segment(inc, ip(i), ip(i + 1), [&](int e) { return (e & 1) ? id(own(e >> 1)) : pid(e >> 1); });
        });
  }

  void transfer_history(bool permuted) {
    auto rp = row_ptr_;
    auto own = owner_;
    auto pid = partner_id_;
    auto orp = old_row_ptr_;
    auto opid = old_partner_id_;
    auto hs = hist_s_, ohs = old_hist_s_;
    auto hr = hist_r_, ohr = old_hist_r_;
    auto perm = perm_;
    const bool have_old = old_npairs_ > 0 && opid.extent(0) > 0;
    Kokkos::parallel_for(
        "rd::history_transfer", Policy(0, npairs_), KOKKOS_LAMBDA(const long long k) {
          (void)hs;  // see integrate_first_half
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
            for (int d = 0; d < R; ++d) hr(k, d) = found >= 0 ? ohr(found, d) : 0.0;
        });
  }

  double integrate_first_half() {
    auto x = x_, v = v_, f = f_, xr = xref_;
    auto w = w_, t = t_;
    auto mass = mass_, inertia = inertia_;
    auto flags = flags_;
    const double dt = cfg_.dt;
    double max2 = 0.0;
    Kokkos::parallel_reduce(
        "rd::integrate_first_half", Policy(0, n_),
        KOKKOS_LAMBDA(const long long i, double& m2) {
          // nvcc: an extended lambda may not first-capture a variable inside if constexpr
          (void)w;
          (void)t;
          (void)inertia;
          const unsigned fl = flags(i);
          const double hm = (fl & kFlagFixed) ? 0.0 : 0.5 * dt / mass(i);
          double d2 = 0.0;
          for (int d = 0; d < D; ++d) {
            v(i, d) += hm * f(i, d);
            x(i, d) += dt * v(i, d);
            d2 += (x(i, d) - xr(i, d)) * (x(i, d) - xr(i, d));
          }
          if constexpr (F::rotation) {
            if (!(fl & kFlagNoRotation)) {
              const double hi = 0.5 * dt / inertia(i);
              for (int d = 0; d < R; ++d) w(i, d) += hi * t(i, d);
            }
          }
          if (d2 > m2) m2 = d2;
        },
        Kokkos::Max<double>(max2));
    return max2;
  }

  void integrate_second_half() {
    auto v = v_, f = f_;
    auto w = w_, t = t_;
    auto mass = mass_, inertia = inertia_;
    auto flags = flags_;
    const double dt = cfg_.dt;
    Kokkos::parallel_for(
        "rd::integrate_second_half", Policy(0, n_), KOKKOS_LAMBDA(const long long i) {
          (void)w;  // see integrate_first_half
          (void)t;
          (void)inertia;
          const unsigned fl = flags(i);
          if (!(fl & kFlagFixed)) {
            const double hm = 0.5 * dt / mass(i);
            for (int d = 0; d < D; ++d) v(i, d) += hm * f(i, d);
          }
          if constexpr (F::rotation) {
            if (!(fl & kFlagNoRotation)) {
              const double hi = 0.5 * dt / inertia(i);
              for (int d = 0; d < R; ++d) w(i, d) += hi * t(i, d);
            }
          }
        });
  }

  KOKKOS_INLINE_FUNCTION static ContactParams pick(const V1<ContactParams>& table, int nmat, int a, int b) {
    if constexpr (F::pair_table) return table(a * nmat + b);
    else return table(0);
  }

  // Pair forces (one evaluation per pair, into per-pair arrays), then the per-particle gather with walls,
  // gravity and local damping. dt_hist = 0 evaluates forces without advancing the springs.
  void compute_forces(double dt_hist) {
    timed(times_.pair, [&] { return pair_forces(dt_hist), 0.0; });
    timed(times_.gather, [&] { return update_wall_near(), gather(dt_hist), 0.0; });
  }

  // ---- which walls each particle may touch -----------------------------------------------------------
  // The gather evaluates only the walls of a particle's "near" mask (and those it touched last time). The mask
  // holds the walls within 1.5 skin of the particle when it was made: since then the particle has moved at most
  // one skin (half a skin since the list build, which it may postdate by half a skin) and each wall at most half
  // a skin (else the mask is made again), so no contact is missed. A far wall contributed nothing before either:
  // results are unchanged, only the per-step test of every particle against every wall is gone.
  double wall_angle(int w) const {
    const WallDev& W = walls_h_(w);
    return W.angle + W.omega[D == 2 ? 2 : 1] * (time_ - W.t_ref);
  }
  // Upper bound of how far any point of wall w has moved since the mask was made.
  double wall_travel(int w) const {
    const WallDev& W = walls_h_(w);
    const std::array<double, 3> pos = wall_position(w);
    double along = 0.0, len2 = 0.0;
    for (int c = 0; c < 3; ++c) {
      const double dp = pos[c] - near_pos_[w][c];
      along += dp * W.n[c];
      len2 += dp * dp;
    }
    if (W.type == 0) return std::fabs(along);  // a plane only moves along its normal
    const bool round = W.nvert == 1 && W.vert[0] == 0.0 && W.vert[1] == 0.0;  // a drum: turning leaves it in place
    return std::sqrt(len2) + (W.type >= 2 && !round ? W.bound * std::fabs(wall_angle(w) - near_angle_[w]) : 0.0);
  }
  void update_wall_near() {
    if (nwall_ == 0) return;
    if (near_valid_) {
      bool moved = false;
      for (int w = 0; w < nwall_ && !moved; ++w) moved = wall_travel(w) > 0.5 * cfg_.skin;
      if (!moved) return;
    }
    for (int w = 0; w < nwall_; ++w) {
      near_pos_[w] = wall_position(w);
      near_angle_[w] = wall_angle(w);
    }
    auto x = x_;
    auto rad = radius_;
    auto near = wall_near_;
    auto walls = walls_;
    const int nw = nwall_;
    const double now = time_, margin = wall_culling_ ? 1.5 * cfg_.skin : std::numeric_limits<double>::infinity();
    Kokkos::parallel_for(
        "rd::wall_near", Policy(0, n_), KOKKOS_LAMBDA(const long long p) {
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
    near_valid_ = true;
  }

  void pair_forces(double dt) {
    auto x = x_, v = v_;
    auto w = w_;
    auto rad = radius_, mass = mass_, inv_mass = inv_mass_;
    auto mat = mat_;
    auto own = owner_, par = partner_;
    auto hs = hist_s_;
    auto hr = hist_r_;
    auto pr = pair_r_;
    auto aux = pair_aux_;
    auto table = table_;
    const int nmat = nmat_;
    const double thick = cfg_.thickness;
    const bool energy = cfg_.track_energy;
    Kokkos::parallel_for(
        "rd::pair_forces", Policy(0, npairs_), KOKKOS_LAMBDA(const long long k) {
          (void)w;  // see integrate_first_half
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
            if (energy)
              for (int c = 0; c < 5; ++c) aux(k, c) = 0.0;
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
          const auto res = contact::evaluate<D, F>(pick(table, nmat, mat(i), mat(j)), g, h, thick, dt, energy);
          store<D>(pr, k, res.f_i);
          if constexpr (F::rotation) {
            store_at<R, kTi>(pr, k, res.t_i);
            store_at<R, kTj>(pr, k, res.t_j);
          }
          if constexpr (F::history) store<D>(hs, k, res.hist.shear);
          if constexpr (F::rolling) store<R>(hr, k, res.hist.rolling);
          if (energy) {
            aux(k, 0) = res.loss_normal;
            aux(k, 1) = res.loss_shear;
            aux(k, 2) = res.loss_slip;
            aux(k, 3) = res.loss_rolling;
            aux(k, 4) = res.energy;
          }
        });
  }

  void gather(double dt) {
    auto x = x_, v = v_, f = f_;
    auto w = w_, t = t_;
    auto rad = radius_, mass = mass_;
    auto mat = mat_;
    auto flags = flags_;
    auto ip = inc_ptr_;
    auto inc = inc_;
    auto pr = pair_r_;
    auto aux = pair_aux_;
    auto acc = acc_;
    auto we = wall_e_;
    auto whs = wall_hs_;
    auto whr = wall_hr_;
    auto wf = wall_f_;
    auto wt = wall_t_;
    auto wmask = wall_mask_;
    auto walls = walls_;
    auto table = table_;
    auto near = wall_near_;
    const int nmat = nmat_;
    const double thick = cfg_.thickness, now = time_, alpha = alpha_;
    const double g0 = gravity_[0], g1 = gravity_[1], g2 = gravity_[2];
    const bool energy = cfg_.track_energy, record = record_walls_;
    Kokkos::parallel_for(
        "rd::gather", Policy(0, n_), KOKKOS_LAMBDA(const long long p) {
          (void)w;  // see integrate_first_half
          Vec<D> fs = Vec<D>::zero();
          Vec<R> ts = Vec<R>::zero();
          double loss[6] = {0, 0, 0, 0, 0, 0};
          for (int s = ip(p); s < ip(p + 1); ++s) {
            const int e = inc(s);
            const int k = e >> 1;
            if (e & 1) {
              fs -= load<D>(pr, k);
              if constexpr (F::rotation) ts += load_at<R, kTj>(pr, k);
            } else {
              fs += load<D>(pr, k);
              if constexpr (F::rotation) ts += load_at<R, kTi>(pr, k);
            }
            if (energy)
              for (int c = 0; c < 4; ++c) loss[c] += 0.5 * aux(k, c);
          }
          // walls, in their fixed order
          const Vec<D> xp = load<D>(x, p), vp = load<D>(v, p);
          const double r = rad(p);
          double wall_energy = 0.0;
          unsigned touching = wmask(p);  // walls this particle touched at the last evaluation
          // the walls it may touch, in their fixed order
          for (unsigned todo = near(p) | touching, iw = 0; todo != 0; todo >>= 1, ++iw) {
            if (!(todo & 1u)) continue;
            const WallDev& W = walls(iw);
            const unsigned bit = 1u << iw;
            const double tau = now - W.t_ref;
            bool far = false;
            if (W.type >= 2) {  // rigid body: bounding sphere first, most particles are nowhere near it
              double d2 = 0.0;
              for (int d = 0; d < D; ++d) d2 += (xp[d] - W.p[d] - W.vel[d] * tau) * (xp[d] - W.p[d] - W.vel[d] * tau);
              far = d2 > (W.bound + r) * (W.bound + r);
            }
            WallHit<D> hit;
            double overlap = -1.0;
            if (!far) {
              hit = wall_hit<D>(W, xp, tau);
              overlap = r - hit.dist;
            }
            if (!(overlap > 0.0)) {
              if (touching & bit) {  // contact ended: clear its history and recorded load
                for (int d = 0; d < D; ++d) whs(p, iw, d) = wf(p, iw, d) = 0.0;
                for (int d = 0; d < R; ++d) whr(p, iw, d) = wt(p, iw, d) = 0.0;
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
              g.vrel -= cross(wp, (r - 0.5 * overlap) * n);
              g.wrel = -wp;
            }
            contact::History<D> h;
            for (int d = 0; d < D; ++d) h.shear[d] = whs(p, iw, d);
            for (int d = 0; d < R; ++d) h.rolling[d] = whr(p, iw, d);
            const auto res = contact::evaluate<D, F>(pick(table, nmat, W.material, mat(p)), g, h, thick, dt, energy);
            for (int d = 0; d < D; ++d) whs(p, iw, d) = res.hist.shear[d];
            for (int d = 0; d < R; ++d) whr(p, iw, d) = res.hist.rolling[d];
            fs += res.f_i;
            ts += res.t_i;
            if (record) {
              for (int d = 0; d < D; ++d) wf(p, iw, d) = -res.f_i[d];
              if (W.type >= 2) {  // torque on the rigid body about its centre
                const Vec<R> tq = cross(xp + (r - 0.5 * overlap) * n - cen, -res.f_i) + res.t_j;
                for (int d = 0; d < R; ++d) wt(p, iw, d) = tq[d];
              }
            }
            if (energy) {
              loss[0] += res.loss_normal;
              loss[1] += res.loss_shear;
              loss[2] += res.loss_slip;
              loss[3] += res.loss_rolling;
              loss[5] += dot(res.f_i, vw) * dt;
              wall_energy += res.energy;
            }
          }
          if (!(flags(p) & kFlagFixed)) {
            const double m = mass(p);
            fs[0] += m * g0;
            fs[1] += m * g1;
            if (D == 3) fs[D - 1] += m * g2;
          }
          if (alpha > 0.0) {
            for (int d = 0; d < D; ++d) {
              const double df = alpha * compat::fabs(fs[d]);
              const double vd = vp[d];
              fs[d] -= vd > 0.0 ? df : (vd < 0.0 ? -df : 0.0);
              loss[4] += df * compat::fabs(vd) * dt;
            }
            if constexpr (F::rotation) {
              for (int d = 0; d < R; ++d) {
                const double dm = alpha * compat::fabs(ts[d]);
                const double wd = w(p, d);
                ts[d] -= wd > 0.0 ? dm : (wd < 0.0 ? -dm : 0.0);
                loss[4] += dm * compat::fabs(wd) * dt;
              }
            }
          }
          store<D>(f, p, fs);
          store<R>(t, p, ts);
          if (energy) {
            for (int c = 0; c < 6; ++c) acc(p, c) += loss[c];
            we(p) = wall_energy;
          }
          wmask(p) = touching;
        });
  }

  EnergyReport energies_impl(bool full) {
    auto x = x_, v = v_;
    auto w = w_;
    auto mass = mass_, inertia = inertia_;
    auto acc = acc_;
    auto we = wall_e_;
    const double g0 = gravity_[0], g1 = gravity_[1], g2 = gravity_[2];
    auto s = bsum_.template sum<10>("rd::energy_particles", n_, KOKKOS_LAMBDA(const long long i, double* o) {
      double v2 = 0.0, w2 = 0.0;
      for (int d = 0; d < D; ++d) v2 += v(i, d) * v(i, d);
      for (int d = 0; d < R; ++d) w2 += w(i, d) * w(i, d);
      o[0] += 0.5 * mass(i) * v2;
      o[1] += 0.5 * inertia(i) * w2;
      const double gx = g0 * x(i, 0) + g1 * x(i, 1) + (D == 3 ? g2 * x(i, D - 1) : 0.0);
      o[2] += -mass(i) * gx;
      for (int c = 0; c < 6; ++c) o[3 + c] += acc(i, c);
      o[9] += we(i);
    });
    EnergyReport e;
    e.kinetic_translation = s[0];
    e.kinetic_rotation = s[1];
    e.gravity_potential = s[2];
    if (!full) return e;
    e.diss_normal = s[3];
    e.diss_shear = s[4];
    e.diss_friction = s[5];
    e.diss_rolling = s[6];
    e.diss_local = s[7];
    e.wall_work = s[8];
    auto aux = pair_aux_;
    auto sp = bsum_.template sum<1>("rd::energy_pairs", npairs_, KOKKOS_LAMBDA(const long long k, double* o) { o[0] += aux(k, 4); });
    e.elastic = cfg_.track_energy ? s[9] + sp[0] : std::nan("");
    return e;
  }

 private:
  EngineConfig cfg_;
  std::string kernel_;
  long long n_ = 0, step_ = 0;
  double time_ = 0.0;
  double gravity_[3] = {0, 0, 0};
  double alpha_ = 0.0;
  int nmat_ = 1, nwall_ = 0;
  bool forces_valid_ = false, profiling_ = false, record_walls_ = false, has_particles_ = false;
  PhaseTimes times_;
  BlockSum<Space> bsum_;

  V1<ContactParams> table_;
  V1<double> density_;
  V1<WallDev> walls_;
  typename V1<WallDev>::HostMirror walls_h_;

  V1<long long> id_;
  VD x_, v_, f_, xref_;
  VR w_, t_;
  V1<double> radius_, mass_, inertia_, inv_mass_;
  V1<int> mat_;
  V1<unsigned> flags_;
  VAcc acc_;
  V1<double> wall_e_;
  VWD wall_hs_, wall_f_;
  V1<unsigned> wall_mask_;  // bit w: the particle touched wall w at the last force evaluation
  VD x0_;  // measurement reference positions (set_reference)
  VWR wall_hr_, wall_t_;

  Grid<D> grid_{};
  int ncells_ = 0;
  long long nlarge_ = 0, rebuilds_ = 0;
  V1<int> cell_of_, cell_start_, cell_fill_, cell_list_, perm_;
  V1<int> row_ptr_, old_row_ptr_, partner_, owner_, inc_ptr_, inc_;
  // derived, not saved: the walls each particle may touch (update_wall_near) and the wall poses it was made at
  V1<unsigned> wall_near_;
  bool near_valid_ = false, wall_culling_ = true;
  std::array<std::array<double, 3>, kMaxWalls> near_pos_{};
  double near_angle_[kMaxWalls] = {};
  V1<long long> partner_id_, old_partner_id_;
  VPD hist_s_, old_hist_s_;
  VPRot hist_r_, old_hist_r_;
  VPR pair_r_;
  VAux pair_aux_;
  long long npairs_ = 0, old_npairs_ = 0;
};

}  // namespace rd
