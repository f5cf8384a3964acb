// Engine<D, Space, F>: the IEngine over one EngineData (kernels/state.hpp). It keeps the step sequence and the
// pair-list rebuild orchestration; every kernel lives in its room (state.hpp lists them) and this file only
// calls them. Included only by the generated instantiation files (kernels/menu/).
//
// Determinism: pair forces are computed once per pair (orientation fixed by the ownership rule), written to
// per-pair arrays, and gathered per particle in the order of the partner's id; walls follow in their fixed
// order. No floating-point atomics, so results are bitwise identical for any thread count, after a re-sort
// and after extra list rebuilds.
#pragma once
#include <Kokkos_Core.hpp>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "kernels/bodies.hpp"
#include "kernels/gather.hpp"
#include "kernels/integrate.hpp"
#include "kernels/machine_step.hpp"
#include "kernels/measure.hpp"
#include "kernels/pair_forces.hpp"
#include "kernels/pair_list.hpp"
#include "kernels/particles.hpp"
#include "kernels/queries.hpp"
#include "kernels/state.hpp"
#include "kernels/state_io.hpp"
#include "kernels/wall_contacts.hpp"

namespace rd {

template <int D, class Space, class F> class Engine final : public IEngine {
 public:
  Engine(const EngineConfig& cfg, std::string kernel) : kernel_(std::move(kernel)) {
    if (cfg.dim != D) throw std::runtime_error("engine: dimension mismatch");
    e_.cfg = cfg;
    e_.nmat = cfg.nmat;
    e_.table = decltype(e_.table)("rd::table", cfg.table.size());
    set_contact_table(cfg.table);
    e_.density = decltype(e_.density)("rd::density", cfg.density.size());
    auto dh = Kokkos::create_mirror_view(e_.density);
    for (std::size_t k = 0; k < cfg.density.size(); ++k) dh(k) = cfg.density[k];
    Kokkos::deep_copy(e_.density, dh);
    auto& W = e_.walls;
    W.n = static_cast<int>(cfg.walls.size());
    if (W.n > kMaxWalls) throw std::runtime_error("engine: at most 16 walls");
    W.dev = decltype(W.dev)("rd::walls", W.n > 0 ? W.n : 1);
    W.host = Kokkos::create_mirror_view(W.dev);
    for (int w = 0; w < W.n; ++w) W.host(w) = make_wall_dev(cfg.walls[w], D);
    W.push();
    for (int c = 0; c < 3; ++c) e_.gravity[c] = cfg.gravity[c];
    e_.alpha = cfg.local_damping;
    e_.pairs.check = decltype(e_.pairs.check)("rd::displacement_check");
  }

  // ---- set-up ---------------------------------------------------------------------------------------
  void generate() override {
    long long n = 0;
    for (const auto& b : e_.cfg.blocks) n += b.count;
    allocate(n);
    generate_particles(e_);
    finish_setup();
  }
  double polygon_step_limit() override { return rd::polygon_step_limit(e_); }
  void set_particles(const ParticleInput& in) override {
    allocate(static_cast<long long>(in.radius.size()));
    copy_particles(e_, in);
    finish_setup();
    setup_bodies(e_, in);  // after set_masses: pebbles then take their body's mass
    setup_bonds(e_, in);
    const double limit = rd::polygon_step_limit(e_);
    if (e_.cfg.dt > limit) {
      char msg[256];
      std::snprintf(msg, sizeof msg, "engine: the time step %.4g s is above the hard stability limit %.4g s of the polygon particles", e_.cfg.dt, limit);
      throw std::runtime_error(std::string(msg) + " (their mass and inertia against the contact and bond stiffness)");
    }
  }

  // ---- the time step ---------------------------------------------------------------------------------
  // One velocity-Verlet step: step_begin (half-kick and drift, list rebuild when a particle has moved half a
  // skin), step_forces (pair forces, then the gather of pairs, walls and body forces), step_end (half-kick).
  void run(long long steps) override {
    if (!e_.has_particles) throw std::runtime_error("engine: call generate() or set_particles() before run()");
    if (!e_.forces_valid) {
      // re-sorted at the very first build: generated or loaded particles come in no spatial order
      rebuild(e_.pairs.rebuilds == 0 && e_.cfg.resort_every > 0);
      compute_forces(0.0);  // no history increment at the first evaluation
      e_.forces_valid = true;
      if (deferred()) build_check();  // (here, not in that build: it saw no forces yet, the accelerations)
    }
    for (long long s = 0; s < steps; ++s) {
      step_begin();
      step_forces();
      step_end();
    }
  }
  void step_begin() override {
    if (!e_.forces_valid) run(0);
    if (e_.bodies.n > 0) phase(kRegionFirstHalf, e_.times.integrate, [&] { return bodies_first_half(e_), 0.0; });
    auto& L = e_.pairs;
    if (deferred()) return step_begin_deferred();
    const bool check = --L.until_check <= 0;
    const double half = 0.5 * e_.cfg.skin, dt = e_.cfg.dt;
    double t_safe = 0.0;
    phase(kRegionFirstHalf, e_.times.integrate, [&] { return t_safe = integrate_first_half(e_, check, half), 0.0; });
    e_.time += dt;
    ++e_.step;
    if (!check) return;
    // The list is exact while no particle has moved more than half the skin since its build. The next check comes
    // before any particle, at twice its present speed and acceleration, or a particle thrown by the fastest wall at
    // twice that wall's speed, could have used up what is left of that half; so the list is rebuilt at the step at
    // which checking every step would rebuild it, and results do not change (rebuild moments do not matter:
    // tests/test_determinism.cpp), while no result crosses to the host in between. A check after several steps
    // that finds a particle past the half is a dangerous build, as LAMMPS counts them: the margin was not enough.
    e_.traffic.add(sizeof(double));
    ++L.checks;
    if (t_safe < 0.0) {
      if (L.interval > 1) ++L.dangerous;
      phase(kRegionNeighbor, e_.times.neighbor, [&] { return rebuild(want_resort()), 0.0; });
      return;  // (rebuild: check at the next step)
    }
    if (L.wall_speed > 0.0) t_safe = std::min(t_safe, half / (2.0 * L.wall_speed));
    const double steps = t_safe / dt;
    L.interval = steps < e_.cfg.check_max - 1 ? 1 + static_cast<int>(steps) : std::max(1, e_.cfg.check_max);
    L.until_check = L.interval;
  }
  // The deferred schedule (a device, or EngineConfig::deferred_check): no step waits for a check. A check's least
  // time t (integrate_first_half) is left where the space computes and read at the next step, brought by the
  // step's one copy back when a machine ran (machine_step.hpp), else copied alone. Its prediction covers the
  // floor(t / dt) steps after its positions (at most check_max, and no more than the fastest wall allows), so the
  // next check is made at the last covered step, and a step that no check covers rebuilds the list first. A build
  // is a check too: it measures at its own positions (rebuild). Under the margin's assumption that step_begin's
  // check makes (twice the speed and acceleration) the list rebuilds no later than a check every step would, so
  // results do not change (tests/test_determinism.cpp); a read check that finds a particle already past half the
  // skin counts as dangerous (its step's forces used the old list).
  bool deferred() const { return e_.cfg.deferred_check || !host_reaches<Space>; }
  void step_begin_deferred() {
    auto& L = e_.pairs;
    const double half = 0.5 * e_.cfg.skin, dt = e_.cfg.dt;
    if (L.pending) {
      double t = L.delivered_t;
      if (!L.delivered) {
        Kokkos::deep_copy(t, L.check);
        e_.traffic.add(sizeof(double));
      }
      L.pending = L.delivered = false;
      if (t < 0.0) ++L.dangerous;
      if (L.wall_speed > 0.0) t = std::min(t, half / (2.0 * L.wall_speed));
      const int most = std::max(1, e_.cfg.check_max);
      L.covered = t < dt ? 0 : (t / dt < most ? static_cast<int>(t / dt) : most);
    }
    const bool build = L.covered <= 0, check = !build && L.covered == 1;
    phase(kRegionFirstHalf, e_.times.integrate, [&] { return integrate_first_half(e_, check, half, &L.check), 0.0; });
    e_.time += dt;
    ++e_.step;
    if (build) {
      phase(kRegionNeighbor, e_.times.neighbor, [&] { return rebuild(want_resort()), 0.0; });
      return;
    }
    --L.covered;
    if (check) {
      ++L.checks;
      L.pending = true;
    }
  }
  // Host changes that may speed particles up beyond the schedule's margin: check at the next step (the deferred
  // schedule: rebuild at the next step, which no check made before the change covers). A wall's fastest point (its
  // centre's speed plus its turn times its reach) raises the schedule's wall speed, the largest so far, so that a
  // drum vibrating at a steady amplitude does not force a check every step; in the deferred schedule it shortens
  // what the last check covers instead.
  void recheck() {
    e_.pairs.until_check = 0;
    e_.pairs.pending = e_.pairs.delivered = false;
    e_.pairs.covered = 0;
  }
  void wall_moved(int w) {
    const WallDev& d = e_.walls.host(w);
    double v2 = 0.0, o2 = 0.0;
    for (int c = 0; c < 3; ++c) {
      v2 += d.vel[c] * d.vel[c];
      o2 += d.omega[c] * d.omega[c];
    }
    const double speed = std::sqrt(v2) + std::sqrt(o2) * std::max(d.radius, d.bound);
    auto& L = e_.pairs;
    if (speed > L.wall_speed) {
      L.wall_speed = speed;
      if (!deferred()) {
        recheck();
      } else {
        const double steps = 0.5 * e_.cfg.skin / (2.0 * speed) / e_.cfg.dt;
        if (steps < L.covered) L.covered = static_cast<int>(steps);
      }
    }
  }
  void step_forces() override { compute_forces(e_.cfg.dt); }
  void step_end() override {
    phase(kRegionSecondHalf, e_.times.integrate, [&] { return integrate_second_half(e_), 0.0; });
    if (e_.bodies.n > 0) phase(kRegionSecondHalf, e_.times.integrate, [&] { return bodies_second_half(e_), 0.0; });
  }

  // ---- machine-driven walls ----------------------------------------------------------------------------
  void set_wall_state(int w, const std::array<double, 3>& pos, const std::array<double, 3>& vel, const std::array<double, 3>& om,
                      double angle) override {
    pose_wall(e_.walls.host(w), pos.data(), vel.data(), om.data(), angle, e_.time);
    e_.walls.push(w);
    wall_moved(w);
  }
  void machine_set(const MachineParams& p, const MachineState& s) override { rd::machine_set(e_, p, s); }
  void machine_pre(const MachineParams& p, MachineState& s, double x, double vx, int pass) override {
    rd::machine_pre(e_, p, s, x, vx, pass);
    wall_moved(p.wall);
  }
  void machine_post(const MachineParams& p, MachineState& s, double exc, bool vibrating) override { rd::machine_post(e_, p, s, exc, vibrating); }
  void set_wall_velocity(int w, const std::array<double, 3>& vel) override {
    WallDev& d = e_.walls.host(w);
    for (int c = 0; c < 3; ++c) {
      d.p[c] += d.vel[c] * (e_.time - d.t_ref);
      d.p2[c] += d.vel[c] * (e_.time - d.t_ref);
      d.vel[c] = vel[c];
    }
    d.t_ref = e_.time;
    e_.walls.push(w);
    wall_moved(w);
  }
  std::array<double, 3> wall_position(int w) const override { return rd::wall_position(e_, w); }
  WallSpec wall_now(int w) const override {
    WallSpec s = e_.cfg.walls.at(static_cast<std::size_t>(w));
    const WallDev& d = e_.walls.host(w);
    const double tau = e_.time - d.t_ref;
    for (int c = 0; c < 3; ++c) {
      s.point[c] = d.p[c] + d.vel[c] * tau;
      s.point2[c] = d.p2[c] + d.vel[c] * tau;
      s.velocity[c] = d.vel[c];
      s.omega[c] = d.omega[c];
    }
    s.angle = rd::wall_angle(e_, w);
    return s;
  }
  double wall_max_overlap(int w) override { return rd::wall_max_overlap(e_, w); }
  double rest_height(int w, double x, double y) override { return rd::rest_height(e_, w, x, y); }

  // ---- measurements (pure) -----------------------------------------------------------------------------
  void set_reference() override {
    if (!e_.p.has_reference()) e_.p.x0 = decltype(e_.p.x0)("rd::x0", e_.p.n);
    Kokkos::deep_copy(e_.p.x0, e_.p.x);
  }
  std::vector<RegionStats> region_stats(const std::vector<Region>& regions) override { return rd::region_stats(e_, regions); }
  GridFields grid_fields(const FieldGrid& g) override { return rd::grid_fields(e_, g); }
  std::vector<double> layer_porosity(const std::vector<Box>& boxes, bool pebble_sum) override { return rd::layer_porosity(e_, boxes, pebble_sum); }
  std::vector<BoxStats> box_stats(const std::vector<Box>& boxes, bool select_now) override { return rd::box_stats(e_, boxes, select_now); }
  std::array<double, 6> wall_load(int w) override { return rd::wall_load(e_, w); }
  double wall_stored_energy(int w) override { return rd::wall_stored_energy(e_, w); }
  std::vector<double> wall_forces() override { return rd::wall_forces(e_); }
  std::vector<long long> wall_contact_counts() override { return rd::wall_contact_counts(e_); }
  long long count_contacts() override { return rd::count_contacts(e_); }
  BondSnapshot bond_snapshot() override { return rd::bond_snapshot(e_); }
  double kinetic_energy() override { return rd::energies(e_, false).kinetic(); }
  EnergyReport energies() override { return rd::energies(e_, true); }
  HostSnapshot snapshot() override { return rd::snapshot(e_); }
  BodySnapshot bodies() override { return rd::body_snapshot(e_); }
  long long num_bodies() const override { return e_.bodies.n; }
  ContactSnapshot contacts() override { return rd::contacts(e_); }
  NeighborList neighbor_list() override { return rd::neighbor_list(e_); }
  std::uint64_t state_hash() override { return rd::state_hash(e_); }
  Diagnosis diagnose() override { return rd::diagnose(e_); }

  // ---- saved state -------------------------------------------------------------------------------------
  EngineState save_state() override { return rd::save_state(e_, kernel_); }
  void load_state(const EngineState& st) override {
    rd::load_state(e_, st, kernel_);
    if (deferred()) recheck();  // it keeps no check across a save: the first step rebuilds
  }

  // ---- queries and controls ----------------------------------------------------------------------------
  double time() const override { return e_.time; }
  long long steps_done() const override { return e_.step; }
  long long num_particles() const override { return e_.p.n; }
  std::string kernel_name() const override { return kernel_; }
  std::string space_name() const override { return rd::space_name<Space>(); }
  const EngineConfig& config() const override { return e_.cfg; }
  PhaseTimes phase_times() const override { return e_.times; }
  void set_profiling(bool on) override { e_.profiling = on; }
  HostTraffic host_traffic() const override {
    HostTraffic t = e_.traffic;
    t.round_trips += e_.bsum.round_trips + e_.walls.pushes + e_.machines.copies;
    t.bytes += e_.bsum.bytes + e_.walls.pushed_bytes + e_.machines.copied_bytes;
    return t;
  }
  NeighborStats neighbor_stats() const override {
    NeighborStats s;
    s.pairs = e_.pairs.npairs;
    s.rebuilds = e_.pairs.rebuilds;
    s.checks = e_.pairs.checks;
    s.dangerous = e_.pairs.dangerous;
    s.cell_size = e_.pairs.grid.h;
    s.large_threshold = e_.pairs.grid.r_th;
    s.large_particles = e_.pairs.nlarge;
    return s;
  }
  void set_record_wall_forces(bool on) override { e_.record_walls = on; }
  void set_gravity(const std::array<double, 3>& g) override {
    for (int c = 0; c < 3; ++c) e_.gravity[c] = g[c];
    recheck();
  }
  void set_local_damping(double a) override { e_.alpha = a; }
  void set_contact_table(const std::vector<ContactParams>& table) override {
    if (table.size() != e_.table.extent(0)) throw std::runtime_error("engine: contact table size mismatch");
    auto th = Kokkos::create_mirror_view(e_.table);
    for (std::size_t k = 0; k < table.size(); ++k) th(k) = table[k];
    if constexpr (!F::pair_table) {  // the one entry this kernel reads
      EngineConfig c = e_.cfg;
      c.table = table;
      th(0) = table[representative_entry(c)];
    }
    e_.shear_dashpot = !F::history;
    for (std::size_t k = 0; k < (F::pair_table ? table.size() : 1); ++k)
      e_.shear_dashpot = e_.shear_dashpot || (th(k).damping == DampingForm::per_mass ? th(k).gamma_t > 0.0 : th(k).beta_s > 0.0);
    Kokkos::deep_copy(e_.table, th);
    recheck();
  }
  void set_velocity_all(const std::array<double, 3>& vel) override {
    auto v = e_.p.v;
    const double u[3] = {vel[0], vel[1], vel[2]};  // std::array is host-only in device code
    Kokkos::parallel_for(
        "rd::set_velocity", typename ViewTypes<D, Space>::Policy(0, e_.p.n), KOKKOS_LAMBDA(const long long i) {
          for (int d = 0; d < D; ++d) v(i, d) = u[d];
        });
    recheck();
  }
  void set_particle_values(const std::string& what, const std::vector<long long>& ids, const std::vector<double>& values) override {
    rd::set_particle_values(e_, what, ids, values);
    recheck();
  }
  ParticleArray particle_array(const std::string& name) override { return rd::particle_array(e_, name); }
  void force_rebuild(bool resort) override {
    recheck();
    rebuild(resort);  // (after: in the deferred schedule the build's own check is the one that counts)
  }
  void scale_radii(double factor) override {
    rd::scale_radii(e_, factor);
    e_.forces_valid = false;  // the next run() rebuilds the list and evaluates the forces of the new radii
  }
  long long redraw_blocked(const std::vector<Box>& regions, const std::vector<long long>& id_end, std::uint64_t seed, int round) override {
    if (regions.size() != id_end.size() || regions.empty() || regions.size() > static_cast<std::size_t>(kMaxBoxes))
      throw std::runtime_error("engine: redraw_blocked needs 1 to 16 regions with their id ranges");
    PlacementRegions reg;
    reg.n = static_cast<int>(regions.size());
    for (int b = 0; b < reg.n; ++b) {
      for (int d = 0; d < 3; ++d) {
        reg.lo[b][d] = regions[b].lo[d];
        reg.hi[b][d] = regions[b].hi[d];
      }
      reg.id_end[b] = id_end[b];
    }
    rebuild(false);
    const long long moved = rd::redraw_blocked(e_, reg, seed, round);
    e_.forces_valid = false;
    return moved;
  }
  double max_free_overlap() override {
    if (!e_.forces_valid) run(0);
    return rd::max_free_overlap(e_);
  }

 private:
  // Kokkos profiling regions of the step's phases (named once: pushRegion takes a std::string)
  inline static const std::string kRegionFirstHalf = "rd::step::integrate_first_half", kRegionNeighbor = "rd::step::pair_list",
                                  kRegionPair = "rd::step::pair_forces", kRegionGather = "rd::step::gather",
                                  kRegionSecondHalf = "rd::step::integrate_second_half", kRegionBody = "rd::step::body_reduce";

  // Runs one phase inside its profiling region; when profiling, fenced and timed into `slot`.
  template <class Fn> double phase(const std::string& region, double& slot, Fn&& fn) {
    Kokkos::Profiling::pushRegion(region);
    double r;
    if (!e_.profiling) {
      r = fn();
    } else {
      Kokkos::fence();
      Kokkos::Timer t;
      r = fn();
      Kokkos::fence();
      slot += t.seconds();
    }
    Kokkos::Profiling::popRegion();
    return r;
  }

  // Pair forces (one evaluation per pair), then the per-particle gather with walls and body forces.
  // dt_hist = 0 evaluates forces without advancing the springs.
  void compute_forces(double dt_hist) {
    phase(kRegionPair, e_.times.pair, [&] { return pair_forces(e_, dt_hist), 0.0; });
    phase(kRegionGather, e_.times.gather, [&] { return update_wall_near(e_), gather(e_, dt_hist), 0.0; });
    if (e_.bodies.n > 0) phase(kRegionBody, e_.times.gather, [&] { return body_reduce(e_, dt_hist), 0.0; });
  }

  bool want_resort() const {
    const int every = e_.cfg.resort_every;
    return every > 0 && (e_.pairs.rebuilds % every) == every - 1;
  }
  void rebuild(bool resort) {
    build_pairs(e_, resort);
    auto& L = e_.pairs;
    L.until_check = L.interval = 1;  // the next step checks: the speeds are not known here
    e_.walls.near_valid = false;
    if (deferred() && e_.forces_valid) build_check();  // (without forces: run() checks after the first ones)
  }
  // The deferred schedule's check at the positions the list was built at, read at the next step.
  void build_check() {
    auto& L = e_.pairs;
    displacement_check_into(e_, 0.5 * e_.cfg.skin, L.check);
    ++L.checks;
    L.pending = true;
    L.delivered = false;
    L.covered = 0;
  }

  void allocate(long long n) {
    e_.p.allocate(n, e_.walls.n);
    e_.bodies = Bodies<D, Space>{};
    e_.pairs.allocate(n);
    for (int w = 0; w < e_.walls.n; ++w) wall_moved(w);  // the walls' own velocities from the scene
    e_.walls.near = decltype(e_.walls.near)("rd::wall_near", n);
    e_.walls.near_valid = false;
    e_.forces_valid = false;
  }
  // Masses, ids, flags, then the grid.
  void finish_setup() {
    set_masses(e_);
    setup_grid(e_);
    e_.forces_valid = false;
    e_.has_particles = true;
  }

  std::string kernel_;
  EngineData<D, Space, F> e_;
};

}  // namespace rd
