#include "core/simulation.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <tuple>

#include "core/io/h5_writer.hpp"
#include "core/io/state_file.hpp"
#include "core/io/xdmf.hpp"
#include "rollerdem_version.hpp"

namespace rd {

// Seed 001 eq. 9 (n_2d = 0.42 n_3d^2 + 0.25 n_3d) solved for n_3d: the 3D porosity a 2D run stands for.
double relative_density(double n3d, double e_min, double e_max) {
  const double e = n3d / (1.0 - n3d);
  return (e_max - e) / (e_max - e_min);
}
double porosity_3d_from_2d(double n2) { return (std::sqrt(0.0625 + 1.68 * n2) - 0.25) / 0.84; }
double porosity_2d_from_3d(double n3) { return 0.42 * n3 * n3 + 0.25 * n3; }

namespace {
// The full height of the domain over a horizontal extent (x, and y in 3D).
Box column_region(const EngineConfig& ec, const std::array<double, 2>& x, const std::array<double, 2>& y) {
  Box b;
  b.lo = ec.domain_lo;
  b.hi = ec.domain_hi;
  b.lo[0] = x[0];
  b.hi[0] = x[1];
  if (ec.dim == 3) {
    b.lo[1] = y[0];
    b.hi[1] = y[1];
  }
  return b;
}

std::vector<std::pair<int, int>> stress_components(int dim) {
  if (dim == 2) return {{0, 0}, {1, 1}, {0, 1}};
  return {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
}

double wall_now() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}
}  // namespace

struct Simulation::Output {
  std::unique_ptr<io::H5Writer> h5;
  std::string h5_path, xdmf_path;
  int nwall = 0, dim = 2;
};

Simulation::Simulation(Scene scene, RunOptions opt) : scene_(std::move(scene)), opt_(std::move(opt)) {
  EngineConfig& ec = scene_.engine;
  if (!opt_.kernel.empty()) ec.kernel = opt_.kernel;
  if (!opt_.space.empty()) ec.space = opt_.space;
  ts_ = estimate_timestep(ec, scene_.hertz_velocity);
  const std::string numbers =
      fmt::format("hard stability limit {:.4g} s (set by {}), recommended {:.4g} s (PFC per-body rule, typical coordination), seed 004 "
                  "eq. 8 {:.4g} s",
                  ts_.hard_limit, ts_.limiting, ts_.recommended, ts_.seed004);
  if (scene_.dt_auto) {
    ec.dt = scene_.dt_safety * std::min(ts_.recommended, ts_.hard_limit);
  } else {
    ec.dt = scene_.dt_fixed;
    if (ec.dt > ts_.hard_limit)
      throw SceneError(fmt::format("{}: key 'run.dt' = {:g} s is above the {}; use run.dt <= {:.4g} s or \"auto\"", scene_.path, ec.dt,
                                   numbers, ts_.hard_limit));
  }
  if (!opt_.quiet) {
    fmt::print("time step: {:.4g} s ({}); {}\n", ec.dt, scene_.dt_auto ? fmt::format("auto, safety {:g}", scene_.dt_safety) : "fixed",
               numbers);
    if (ec.dt > ts_.recommended)
      fmt::print("warning: run.dt = {:.4g} s is above the recommended {:.4g} s: stable, but contacts are resolved coarsely\n", ec.dt,
                 ts_.recommended);
  }
  if (scene_.roller && scene_.roller->frame_mass > 0 && scene_.roller->frame_inertia) {
    // the drum-frame coupling is one more spring-dashpot: its own stability limit
    const RollerSpec& r = *scene_.roller;
    const double inv = 1.0 / r.mass + 1.0 / r.frame_mass;
    const double omega = std::sqrt(r.k_df * inv);
    const double beta = r.c_df * inv / (2.0 * omega);
    const double limit = stability_limit(omega, beta);
    if (ec.dt > limit)
      throw SceneError(fmt::format("{}: key 'roller.coupling_stiffness' = {:g} N/m: the drum-frame spring needs dt <= {:.4g} s, the run uses {:.4g} s",
                                   scene_.path, r.k_df, limit, ec.dt));
  }
  if (scene_.roller) {
    // a corner on a support: a spring-dashpot against the body's mass, reduced by its rotation about the centre
    const RollerSpec& r = *scene_.roller;
    const double l = r.reach(), inertia = r.shape_inertia();
    const double m_eff = 1.0 / (1.0 / r.mass + l * l / inertia);
    for (std::size_t k = 0; k < r.supports.size(); ++k) {
      const SupportSpec& sp = r.supports[k];
      const double omega = std::sqrt(sp.stiffness / m_eff);
      const double beta = sp.damping_ratio * std::sqrt(r.mass / m_eff);
      const double limit = stability_limit(omega, beta);
      if (ec.dt > limit)
        throw SceneError(fmt::format("{}: key 'roller.support[{}].stiffness' = {:g} N/m: the support contact needs dt <= {:.4g} s, the run uses {:.4g} s",
                                     scene_.path, k, sp.stiffness, limit, ec.dt));
    }
  }
  engine_ = make_engine(ec, needs_of(ec));
  series_every_ = std::max<long long>(1, std::llround(scene_.series_interval / ec.dt));
  snapshot_every_ = scene_.snapshot_interval > 0 ? std::max<long long>(1, std::llround(scene_.snapshot_interval / ec.dt)) : 0;
  check_every_ = std::max<long long>(1, std::llround(scene_.check_interval / ec.dt));
}

Simulation::~Simulation() = default;

namespace {
// Adds the wall time of its scope to `slot` when profiling.
class PhaseTimer {
 public:
  PhaseTimer(bool on, double& slot) : slot_(on ? &slot : nullptr), t0_(on ? wall_now() : 0.0) {}
  ~PhaseTimer() {
    if (slot_) *slot_ += wall_now() - t0_;
  }
  PhaseTimer(const PhaseTimer&) = delete;
  PhaseTimer& operator=(const PhaseTimer&) = delete;

 private:
  double* slot_;
  double t0_;
};
}  // namespace

PhaseSeconds Simulation::phases_now() const {
  PhaseSeconds p = phases_;
  const PhaseTimes e = engine_->phase_times();
  p.neighbor = e.neighbor;
  p.pair = e.pair;
  p.gather = e.gather;
  p.integrate = e.integrate;
  return p;
}

void Simulation::start_wall_motions() {
  motions_.clear();
  const EngineConfig& ec = engine_->config();
  const int V = ec.dim - 1;
  for (const WallMotion& m : scene_.wall_motions) {
    MotionState st;
    st.p0 = ec.walls[m.wall].point;
    st.t0 = engine_->time();
    if (m.at_bed_top) {
      Box all;
      all.lo = ec.domain_lo;
      all.hi = ec.domain_hi;
      // the wall starts at the top: p0 is the centre of its motion
      st.p0[V] = engine_->box_stats({all}, true)[0].top - m.amplitude * std::sin(m.phase) * m.direction[V];
    }
    motions_.push_back(st);
  }
  move_walls();
}

void Simulation::move_walls() {
  for (std::size_t k = 0; k < motions_.size(); ++k) {
    const WallMotion& m = scene_.wall_motions[k];
    const double om = 2.0 * M_PI * m.frequency, ph = om * (engine_->time() - motions_[k].t0) + m.phase;
    std::array<double, 3> pos = motions_[k].p0, vel{};
    for (int d = 0; d < 3; ++d) {
      pos[d] += m.amplitude * std::sin(ph) * m.direction[d];
      vel[d] = m.amplitude * om * std::cos(ph) * m.direction[d];
    }
    engine_->set_wall_state(m.wall, pos, vel, {0, 0, 0});
  }
}

void Simulation::record(const char* phase) {
  if (!out_) return;
  PhaseTimer timer(opt_.profile, phases_.measure);
  const EnergyReport e = engine_->energies();
  const std::vector<double> wf = engine_->wall_forces();
  std::vector<double> row = {engine_->time(),
                             static_cast<double>(engine_->steps_done()),
                             std::string(phase) == "deposition" ? 0.0 : 1.0,
                             e.kinetic_translation,
                             e.kinetic_rotation,
                             e.elastic,
                             e.gravity_potential,
                             e.diss_normal,
                             e.diss_shear,
                             e.diss_friction,
                             e.diss_rolling,
                             e.diss_local,
                             e.wall_work};
  out_->h5->append("energy", row);
  if (roller_) {
    const RollerRecord& r = roller_->record();
    out_->h5->append("machine", {r.t, r.x, r.z, r.vz, r.az, r.z_frame, r.v_frame, r.omega, r.f_contact_x, r.f_contact_z, r.torque, r.excitation,
                                 r.work_excitation, r.work_drive, r.work_gravity, r.kinetic, r.coupling_energy, r.coupling_dissipated,
                                 r.sinkage, static_cast<double>(r.pass), r.angle, r.f_support_x, r.f_support_z, r.support_energy,
                                 r.support_dissipated, r.work_reposition});
  }
  if (scene_.layers) {
    const auto [top, por] = layer_porosities();
    std::vector<double> cells = {engine_->time(), top};
    for (double n : por) {
      cells.push_back(n);
      if (out_->dim == 2) cells.push_back(porosity_3d_from_2d(n));
    }
    out_->h5->append("layers", cells);
  }
  if (!scene_.measures.empty()) {
    std::vector<double> cells = {engine_->time()};
    const std::vector<RegionStats> stats = measure_regions();
    std::size_t q = 0;
    for (const MeasureSpec& m : scene_.measures)
      for (std::size_t k = 0; k < m.regions.size(); ++k) {
        const RegionStats& st = stats[q++];
        cells.push_back(st.porosity);
        if (out_->dim == 2) cells.push_back(porosity_3d_from_2d(st.porosity));
        if (m.e_max > 0.0) cells.push_back(relative_density(out_->dim == 2 ? porosity_3d_from_2d(st.porosity) : st.porosity, m.e_min, m.e_max));
        cells.push_back(st.coordination);
        cells.push_back(static_cast<double>(st.particles));
        const int D = out_->dim;
        for (const auto& [a, b] : stress_components(D)) cells.push_back(st.stress[3 * a + b]);
        for (int d = 0; d < D; ++d) cells.push_back(st.velocity[d]);
      }
    out_->h5->append("regions", cells);
  }
  if (out_->nwall > 0) {
    std::vector<double> w = {engine_->time()};
    for (int k = 0; k < out_->nwall; ++k)
      for (int d = 0; d < out_->dim; ++d) w.push_back(wf[3 * k + d]);
    out_->h5->append("walls", w);
  }
}

std::vector<RegionStats> Simulation::measure_regions() {
  std::vector<Region> all;
  for (const MeasureSpec& m : scene_.measures) all.insert(all.end(), m.regions.begin(), m.regions.end());
  std::vector<RegionStats> out;
  for (std::size_t k = 0; k < all.size(); k += kMaxBoxes) {
    const std::vector<Region> part(all.begin() + k, all.begin() + std::min(all.size(), k + kMaxBoxes));
    const auto st = engine_->region_stats(part);
    out.insert(out.end(), st.begin(), st.end());
  }
  return out;
}

std::pair<double, std::vector<double>> Simulation::layer_porosities() {
  const LayersSpec& sp = *scene_.layers;
  const EngineConfig& ec = engine_->config();
  const int V = ec.dim - 1;
  const Box region = column_region(ec, sp.x, sp.y);
  // the top: mean over columns of their highest particle top, particles selected where they are now
  const int ncol = std::max(1, static_cast<int>(std::floor((sp.x[1] - sp.x[0]) / sp.column_width)));
  std::vector<Box> cols;
  for (int c = 0; c < ncol; ++c) {
    Box b = region;
    b.lo[0] = sp.x[0] + (sp.x[1] - sp.x[0]) * c / ncol;
    b.hi[0] = sp.x[0] + (sp.x[1] - sp.x[0]) * (c + 1) / ncol;
    cols.push_back(b);
  }
  double sum = 0.0;
  int used = 0;
  for (std::size_t k = 0; k < cols.size(); k += kMaxBoxes) {
    const std::vector<Box> part(cols.begin() + k, cols.begin() + std::min(cols.size(), k + kMaxBoxes));
    for (const BoxStats& b : engine_->box_stats(part, true))
      if (b.count > 0) {
        sum += b.top;
        ++used;
      }
  }
  const double top = used > 0 ? sum / used : sp.bottom;
  std::vector<Box> bands;
  for (int k = 0; k < sp.bands; ++k) {
    Box b = region;
    b.lo[V] = sp.bottom + (top - sp.bottom) * k / sp.bands;
    b.hi[V] = sp.bottom + (top - sp.bottom) * (k + 1) / sp.bands;
    bands.push_back(b);
  }
  return {top, top > sp.bottom ? engine_->layer_porosity(bands) : std::vector<double>(sp.bands, 1.0)};
}

void Simulation::check_stability() {
  const Diagnosis dg = engine_->diagnose();
  std::string why;
  if (dg.non_finite > 0)
    why = fmt::format("{} particles have non-finite position or velocity (e.g. particle id {})", dg.non_finite, dg.worst_id);
  else if (dg.outside > 0)
    why = fmt::format("{} particles left the domain (e.g. particle id {}); max speed {:.3g} m/s", dg.outside, dg.worst_id, dg.max_speed);
  else if (scene_.engine.track_energy) {
    // Energy cannot appear from nowhere: kinetic energy far above everything the system was given is a blow-up.
    const EnergyReport e = engine_->energies();
    const double given = e_input_ref_ - e.gravity_potential + e.wall_work;
    if (e.kinetic() > 10.0 * std::max(given, 1e-300) && e.kinetic() > 1e-9)
      why = fmt::format("energy blow-up: kinetic energy {:.4g} J exceeds 10x the energy put in ({:.4g} J); the time step {:.4g} s is "
                        "probably too large for the stiffest contact (hard limit {:.4g} s)",
                        e.kinetic(), given, scene_.engine.dt, ts_.hard_limit);
  }
  if (why.empty()) return;
  if (out_) {
    out_->h5->set_attr("/", "status", "unstable: " + why);
    out_->h5->flush();
  }
  throw SimulationError(fmt::format("{}: run stopped at t = {:.6g} s (step {}): {}", scene_.path, engine_->time(), engine_->steps_done(), why));
}

// Legs of the schedule, plus the single-point vibration after them (seed 002): what pass_summary() counts.
int Simulation::total_passes() const {
  return roller_ ? roller_->schedule(1e300).pass + (roller_->spec().vibration_time > 0.0 ? 1 : 0) : 0;
}

void Simulation::progress(const char* phase, double t_end, bool force) {
  if (opt_.quiet) return;
  const double now = wall_now();
  if (!force && now - last_progress_ < scene_.progress_interval) return;
  const double rate = (engine_->steps_done() - progress_steps_) / std::max(now - last_progress_, 1e-9);
  const double left = (t_end - engine_->time()) / scene_.engine.dt / std::max(rate, 1e-9);
  const bool tty = isatty(fileno(stdout));
  const std::string passes = roller_ && std::string(phase) == "run" ? fmt::format(", passes {} / {}", passes_done_, total_passes()) : "";
  fmt::print("{}[{}] t = {:.4f} / {:.4f} s{}, step {}, {:.3g} steps/s, {:.3g} particle-steps/s, est. {:.0f} s left{}", tty ? "\r" : "", phase,
             engine_->time(), t_end, passes, engine_->steps_done(), rate, rate * engine_->num_particles(), std::max(left, 0.0),
             tty ? "   " : "\n");
  std::fflush(stdout);
  last_progress_ = now;
  progress_steps_ = engine_->steps_done();
}

void Simulation::steps(long long n) {
  if (!roller_ && motions_.empty()) {
    // Wall forces are only read at the end of a chunk (series rows): record them on its last step only.
    if (n > 1) {
      engine_->set_record_wall_forces(false);
      engine_->run(n - 1);
    }
    engine_->set_record_wall_forces(true);
    engine_->run(1);
    return;
  }
  for (long long k = 0; k < n; ++k) {
    engine_->step_begin();
    {
      PhaseTimer t(opt_.profile, phases_.machine);
      move_walls();
      if (roller_) roller_->pre_force(*engine_);
    }
    engine_->step_forces();
    if (roller_) {
      PhaseTimer t(opt_.profile, phases_.machine);
      roller_->post_force(*engine_);
    }
    engine_->step_end();
    if (roller_ && roller_->record().pass != pass_start_.pass) pass_summary();
  }
}

// One row of /series/passes when a pass (leg) ends: its works, the energy the bed dissipated, power.
void Simulation::pass_summary() {
  const RollerRecord& r = roller_->record();
  const double diss = engine_->energies().dissipated();
  const double dt = r.t - pass_start_.t;
  const double w_exc = r.work_excitation - pass_start_.w_exc, w_drive = r.work_drive - pass_start_.w_drive;
  if (out_)
    out_->h5->append("passes", {static_cast<double>(pass_start_.pass), pass_start_.t, r.t, w_exc, w_drive, r.work_gravity - pass_start_.w_grav,
                                diss - pass_start_.dissipated, r.sinkage, dt > 0 ? w_exc / dt : 0.0, dt > 0 ? w_drive / dt : 0.0,
                                dt > 0 ? (w_exc + w_drive) / dt : 0.0});
  ++passes_done_;
  pass_wall_.push_back(wall_now() - wall_start_);
  pass_start_ = {r.pass, r.t, r.work_excitation, r.work_drive, r.work_gravity, diss};
  if (!layers_.empty()) {
    std::vector<double> row = {static_cast<double>(passes_done_), r.t};
    for (double v : settlement_now()) row.push_back(v);
    if (out_) {
      out_->h5->append("settlement", row);
      out_->h5->flush();
    }
    settlement_rows_.push_back(row);
    if (!opt_.quiet) {
      std::string line = fmt::format("pass {} done at t = {:.4f} s: settlement", passes_done_, r.t);
      for (std::size_t k = 0; k < scene_.settlement->depths.size(); ++k)
        line += fmt::format(" {:.2f} mm at {:g} mm", 1e3 * row[2 + k], 1e3 * scene_.settlement->depths[k]);
      fmt::print("{}{}\n", isatty(fileno(stdout)) ? "\n" : "", line);
    }
  }
}

// Layers of [settlement] at the roller's placement: the top is the highest particle top in the region.
void Simulation::place_settlement_layers() {
  const SettlementSpec& sp = *scene_.settlement;
  const EngineConfig& ec = engine_->config();
  const int V = ec.dim - 1;
  const Box region = column_region(ec, sp.x, sp.y);
  engine_->set_reference();
  const BoxStats all = engine_->box_stats({region})[0];
  if (all.count == 0)
    throw SceneError(fmt::format("{}: key 'settlement.x': no particle lies in the settlement region when the roller is placed", scene_.path));
  layers_.clear();
  for (double d : sp.depths) {
    Box b = region;
    b.hi[V] = d == 0.0 ? all.top : all.top - d + 0.5 * sp.thickness;
    b.lo[V] = d == 0.0 ? all.top - sp.thickness : all.top - d - 0.5 * sp.thickness;
    layers_.push_back(b);
  }
  settlement_top_ = all.top;
  declare_settlement_series(all.top);
  std::vector<double> row = {0.0, engine_->time()};
  for (double v : settlement_now()) row.push_back(v);
  if (out_) out_->h5->append("settlement", row);
  settlement_rows_.push_back(row);
}

void Simulation::declare_settlement_series(double top) {
  if (!out_) return;
  const SettlementSpec& sp = *scene_.settlement;
  std::vector<io::Column> cols = {{"passes", "1", "passes completed"}, {"time", "s", "simulated time"}};
  for (double d : sp.depths)
    cols.push_back({fmt::format("settlement_{:g}mm", 1e3 * d), "m",
                    fmt::format("mean downward displacement of the particles {:g} m below the top (layer {:g} m thick) since placement", d,
                                sp.thickness)});
  out_->h5->declare_series("settlement", cols);
  out_->h5->set_attr("/series/settlement", "top", top);
  out_->h5->set_attr("/series/settlement", "top_units", "m");
}

// Engine, machine and run state in the run phase; resume (RunOptions::resume) continues from here.
void Simulation::write_checkpoint(long long target) {
  io::SavedState st;
  st.program_version = ROLLERDEM_VERSION;
  st.git_revision = ROLLERDEM_GIT_REVISION;
  st.specimen_hash = fmt::format("{:016x}", fnv1a64(scene_.text));  // the whole scene: a run, not a specimen
  st.values = {{"stage", 1.0},
               {"e_input_ref", e_input_ref_},
               {"target_step", static_cast<double>(target)},
               {"roller_t0", roller_t0_},
               {"passes_done", static_cast<double>(passes_done_)},
               {"settlement_top", settlement_top_},
               {"pass_start.pass", static_cast<double>(pass_start_.pass)},
               {"pass_start.t", pass_start_.t},
               {"pass_start.w_exc", pass_start_.w_exc},
               {"pass_start.w_drive", pass_start_.w_drive},
               {"pass_start.w_grav", pass_start_.w_grav},
               {"pass_start.dissipated", pass_start_.dissipated}};
  if (roller_) st.arrays["roller"] = roller_->state();
  std::vector<double>& mv = st.arrays["wall_motions"];
  for (const MotionState& m : motions_) mv.insert(mv.end(), {m.p0[0], m.p0[1], m.p0[2], m.t0});
  std::vector<double>& boxes = st.arrays["settlement_layers"];
  for (const Box& b : layers_) {
    boxes.insert(boxes.end(), b.lo.begin(), b.lo.end());
    boxes.insert(boxes.end(), b.hi.begin(), b.hi.end());
  }
  std::vector<double>& rows = st.arrays["settlement_rows"];
  for (const auto& r : settlement_rows_) rows.insert(rows.end(), r.begin(), r.end());
  st.values["settlement_row_length"] = settlement_rows_.empty() ? 0.0 : static_cast<double>(settlement_rows_[0].size());
  st.engine = engine_->save_state();
  io::write_state_file(opt_.checkpoint_file, st);
  if (!opt_.quiet) fmt::print("{}checkpoint at t = {:.6g} s written to {}\n", isatty(fileno(stdout)) ? "\n" : "", engine_->time(), opt_.checkpoint_file);
}

std::vector<double> Simulation::settlement_now() {
  const int V = engine_->config().dim - 1;
  std::vector<double> out;
  for (const BoxStats& b : engine_->box_stats(layers_)) out.push_back(-b.displacement[V]);
  return out;
}

void Simulation::snapshot() {
  if (!out_) return;
  PhaseTimer timer(opt_.profile, phases_.output);
  const HostSnapshot h = engine_->snapshot();
  const auto n = static_cast<std::size_t>(h.n), d = static_cast<std::size_t>(h.dim);
  std::vector<io::Field> f = {{"position", "m", h.x.data(), nullptr, nullptr, n, d},
                              {"velocity", "m/s", h.v.data(), nullptr, nullptr, n, d},
                              {"angular_velocity", "rad/s", h.w.data(), nullptr, nullptr, n, d == 2 ? 1u : 3u},
                              {"radius", "m", h.radius.data(), nullptr, nullptr, n, 1},
                              {"mass", "kg", h.mass.data(), nullptr, nullptr, n, 1},
                              {"displacement", "m", h.displacement.data(), nullptr, nullptr, n, d},
                              {"material", "1", nullptr, h.material.data(), nullptr, n, 1},
                              {"id", "1", nullptr, nullptr, h.id.data(), n, 1}};
  out_->h5->write_snapshot(engine_->time(), engine_->steps_done(), f);
  if (scene_.fields) {
    const FieldGrid& g = *scene_.fields;
    const GridFields gf = engine_->grid_fields(g);
    const std::size_t nc = gf.count.size();
    std::vector<double> centre(nc * d);
    for (std::size_t c = 0; c < nc; ++c) {  // cells, not particles
      std::size_t rest = c;
      for (std::size_t a = 0; a < d; ++a) {
        const std::size_t i = rest % static_cast<std::size_t>(g.cells[a]);
        rest /= static_cast<std::size_t>(g.cells[a]);
        centre[c * d + a] = g.lo[a] + (i + 0.5) * (g.hi[a] - g.lo[a]) / g.cells[a];
      }
    }
    out_->h5->write_fields(engine_->time(), engine_->steps_done(), static_cast<long long>(nc),
                           {{"position", "m", centre.data(), nullptr, nullptr, nc, d},
                            {"particles", "1", gf.count.data(), nullptr, nullptr, nc, 1},
                            {"displacement", "m", gf.displacement.data(), nullptr, nullptr, nc, d},
                            {"velocity", "m/s", gf.velocity.data(), nullptr, nullptr, nc, d}});
  }
  if (scene_.contact_snapshots) {
    const ContactSnapshot c = engine_->contacts();
    const auto m = static_cast<std::size_t>(c.n);
    out_->h5->write_contacts(engine_->time(), engine_->steps_done(), c.n,
                             {{"endpoints", "m", c.endpoints.data(), nullptr, nullptr, 2 * m, d},
                              {"connectivity", "1", nullptr, nullptr, c.connectivity.data(), m, 2},
                              {"id_i", "1", nullptr, nullptr, c.id_i.data(), m, 1},
                              {"id_j", "1", nullptr, nullptr, c.id_j.data(), m, 1},
                              {"point", "m", c.point.data(), nullptr, nullptr, m, d},
                              {"force", "N", c.force.data(), nullptr, nullptr, m, d},
                              {"normal_force", "N", c.normal_force.data(), nullptr, nullptr, m, 1}});
  }
  out_->h5->flush();
}

void Simulation::advance(double duration, const char* phase, bool deposition) {
  advance_to(engine_->steps_done() + std::llround(duration / scene_.engine.dt), engine_->time() + duration, phase, deposition);
}

void Simulation::advance_to(long long target, double t_end, const char* phase, bool deposition) {
  const double dt = scene_.engine.dt;
  const long long dep_every = std::max<long long>(1, std::llround(scene_.deposition.check_interval / dt));
  const double t0 = engine_->time();
  while (engine_->steps_done() < target) {
    const long long s = engine_->steps_done();
    auto next = [&](long long every) { return every > 0 ? (s / every + 1) * every : target; };
    long long stop = std::min<long long>({target, next(series_every_), next(check_every_), deposition ? next(dep_every) : target,
                               snapshot_every_ > 0 ? next(snapshot_every_) : target});
    if (opt_.force_rebuild_every > 0) stop = std::min(stop, next(opt_.force_rebuild_every));
    steps(stop - s);
    const long long now = engine_->steps_done();
    if (opt_.force_rebuild_every > 0 && now % opt_.force_rebuild_every == 0) engine_->force_rebuild(true);
    if (now % series_every_ == 0) {
      record(phase);
      // a run killed at any moment keeps everything up to the last flush, at most flush_interval old
      if (out_ && wall_now() - last_flush_ > scene_.flush_interval) {
        PhaseTimer t(opt_.profile, phases_.output);
        out_->h5->flush();
        last_flush_ = wall_now();
      }
    }
    if (now % check_every_ == 0) {
      PhaseTimer t(opt_.profile, phases_.measure);
      check_stability();
    }
    if (!deposition && opt_.checkpoint_at >= 0.0 && !checkpointed_ && engine_->time() >= opt_.checkpoint_at && now % series_every_ == 0) {
      write_checkpoint(target);
      checkpointed_ = true;
    }
    if (snapshot_every_ > 0 && now % snapshot_every_ == 0) snapshot();
    if (deposition && now % dep_every == 0 && engine_->time() - t0 >= scene_.deposition.min_time) {
      const double ke = engine_->kinetic_energy() / std::max<long long>(1, engine_->num_particles());
      if (ke < scene_.deposition.ke_per_particle) {
        settled_ = true;
        return;
      }
    }
    progress(phase, t_end, false);
    if (!deposition && opt_.max_wall_seconds > 0.0 && wall_now() - wall_start_ > opt_.max_wall_seconds) {
      stopped_ = true;
      return;
    }
  }
}

void Simulation::declare_machine_series() {
  if (!out_) return;
  out_->h5->declare_series("passes", {{"pass", "1", "index of the pass (leg) that ended"},
                                      {"t_start", "s", ""},
                                      {"t_end", "s", ""},
                                      {"work_excitation", "J", "during the pass"},
                                      {"work_drive", "J", "during the pass"},
                                      {"work_gravity", "J", "on the machine, during the pass"},
                                      {"bed_dissipated", "J", "energy dissipated in the bed during the pass"},
                                      {"sinkage", "m", "drum sinkage at the end of the pass"},
                                      {"power_excitation", "W", "work / time"},
                                      {"power_drive", "W", "work / time"},
                                      {"power", "W", "(excitation + drive work) / time: seeds 001/003's energy consumption"}});
  out_->h5->declare_series("machine", {{"time", "s", "simulated time"},
                                         {"x", "m", "drum centre, along the lane"},
                                         {"z", "m", "drum centre height"},
                                         {"vz", "m/s", "drum vertical velocity"},
                                         {"az", "m/s^2", "drum vertical acceleration"},
                                         {"z_frame", "m", "frame height (2-DOF model)"},
                                         {"v_frame", "m/s", "frame vertical velocity"},
                                         {"omega", "rad/s", "drum angular velocity"},
                                         {"contact_force_x", "N", "force of the particles on the drum, along the lane"},
                                         {"contact_force_z", "N", "force of the particles on the drum, vertical"},
                                         {"contact_torque", "N m", "torque of the particles on the drum about its axis"},
                                         {"excitation", "N", "vertical excitation force F(t)"},
                                         {"work_excitation", "J", "cumulative"},
                                         {"work_drive", "J", "cumulative work of the horizontal drive (and of a prescribed rotation)"},
                                         {"work_gravity", "J", "cumulative work of gravity on drum and frame"},
                                         {"kinetic", "J", "machine kinetic energy (vertical and rotation)"},
                                         {"coupling_energy", "J", "drum-frame spring"},
                                         {"coupling_dissipated", "J", "cumulative, drum-frame dashpot"},
                                         {"sinkage", "m", "drop of the drum centre since it was placed"},
                                         {"pass", "1", "index of the current pass (leg)"},
                                         {"angle", "rad", "rotation of the drum or module about its axis"},
                                         {"support_force_x", "N", "force of the rigid supports (frames) on the machine, along the lane"},
                                         {"support_force_z", "N", "force of the rigid supports on the machine, vertical"},
                                         {"support_energy", "J", "spring energy of the support contacts"},
                                         {"support_dissipated", "J", "cumulative, support dashpots and friction"},
                                         {"work_reposition", "J", "cumulative: energy added setting the machine back at x_start between one-way passes"}});
}

RunSummary Simulation::run() {
  RunSummary sum;
  wall_start_ = last_progress_ = last_flush_ = wall_now();
  const bool resumed = !opt_.resume.empty();
  const bool loaded = !opt_.load_prepared.empty() || resumed;
  const std::string specimen = fmt::format("{:016x}", fnv1a64(specimen_text(scene_.text, scene_.path)));
  io::SavedState saved;
  if (loaded) {
    const std::string file = resumed ? opt_.resume : opt_.load_prepared;
    try {
      saved = io::read_state_file(file);
    } catch (const std::runtime_error& e) {
      throw SceneError(e.what());
    }
    if (saved.program_version != ROLLERDEM_VERSION || saved.git_revision != ROLLERDEM_GIT_REVISION)
      throw SceneError(fmt::format("{}: saved by rollerdem {} ({}), this is {} ({}): prepare the specimen again", file, saved.program_version,
                                   saved.git_revision, ROLLERDEM_VERSION, ROLLERDEM_GIT_REVISION));
    const bool checkpoint = saved.values.count("stage") && saved.values.at("stage") == 1.0;
    if (checkpoint != resumed)
      throw SceneError(fmt::format("{}: {}", file, resumed ? "is a prepared specimen, not a checkpoint: use --load-prepared"
                                                            : "is a checkpoint of a run, not a prepared specimen: use --resume"));
    const std::string expect = resumed ? fmt::format("{:016x}", fnv1a64(scene_.text)) : specimen;
    if (saved.specimen_hash != expect)
      throw SceneError(fmt::format("{}: the saved {} ({}) is not the one scene {} describes ({}): {}", file, resumed ? "run" : "specimen",
                                   saved.specimen_hash, scene_.path, expect,
                                   resumed ? "a checkpoint resumes the same scene text only" : "a key that shapes the bed differs"));
    try {
      engine_->load_state(saved.engine);
    } catch (const std::runtime_error& e) {  // e.g. saved by a build of the same commit with other engine state
      throw SceneError(fmt::format("{}: {}: prepare the specimen again", file, e.what()));
    }
  } else if (scene_.packing) {
    engine_->set_particles(*scene_.packing);
  } else {
    engine_->generate();
  }
  engine_->set_profiling(opt_.profile);
  engine_->set_record_wall_forces(true);
  const EngineConfig& ec = engine_->config();
  if (opt_.write_output) {
    std::filesystem::create_directories(opt_.out_dir);
    out_ = std::make_unique<Output>();
    out_->h5_path = (std::filesystem::path(opt_.out_dir) / scene_.output_file).string();
    out_->xdmf_path = std::filesystem::path(out_->h5_path).replace_extension(".xdmf").string();
    out_->nwall = static_cast<int>(ec.walls.size());
    out_->dim = ec.dim;
    io::RunMeta meta;
    meta.program_version = ROLLERDEM_VERSION;
    meta.git_revision = ROLLERDEM_GIT_REVISION;
    meta.backend = engine_->space_name();
    meta.scene_path = scene_.path;
    meta.scene_text = scene_.text;
    meta.seed = ec.seed;
    meta.dimension = ec.dim;
    out_->h5 = std::make_unique<io::H5Writer>(out_->h5_path, meta);
    auto& h5 = *out_->h5;
    h5.set_attr("/meta", "kernel", engine_->kernel_name());
    h5.set_attr("/meta", "dt", ec.dt);
    h5.set_attr("/meta", "dt_hard_limit", ts_.hard_limit);
    h5.set_attr("/meta", "dt_recommended", ts_.recommended);
    h5.set_attr("/meta", "dt_seed004_eq8", ts_.seed004);
    h5.set_attr("/meta", "dt_units", "s");
    h5.set_attr("/meta", "n_particles", engine_->num_particles());
    h5.declare_series("energy", {{"time", "s", "simulated time"},
                                 {"step", "1", "time step number"},
                                 {"phase", "1", "0 deposition, 1 run"},
                                 {"kinetic_translation", "J", "sum of m v^2 / 2"},
                                 {"kinetic_rotation", "J", "sum of I w^2 / 2"},
                                 {"elastic", "J", "energy stored in normal, shear and rolling springs (pairs and walls)"},
                                 {"gravity_potential", "J", "-sum m g.x"},
                                 {"dissipated_normal_dashpot", "J", "cumulative"},
                                 {"dissipated_shear_dashpot", "J", "cumulative"},
                                 {"dissipated_friction", "J", "cumulative sliding loss"},
                                 {"dissipated_rolling", "J", "cumulative rolling-spring loss"},
                                 {"dissipated_local_damping", "J", "cumulative"},
                                 {"wall_work", "J", "cumulative work of moving walls on the particles"}});
    if (out_->nwall > 0) {
      std::vector<io::Column> cols = {{"time", "s", "simulated time"}};
      const char* ax = "xyz";
      for (int k = 0; k < out_->nwall; ++k)
        for (int d = 0; d < ec.dim; ++d)
          cols.push_back({fmt::format("wall{}_f{}", k, ax[d]), "N", fmt::format("force of the particles on wall {}, {} component", k, ax[d])});
      h5.declare_series("walls", cols);
    }
    if (scene_.layers) {
      std::vector<io::Column> cols = {{"time", "s", "simulated time"},
                                      {"top", "m", "moving top surface: mean over columns of the highest particle top"}};
      for (int k = 0; k < scene_.layers->bands; ++k) {
        cols.push_back({fmt::format("band{}_porosity", k), "1",
                        fmt::format("band {} of {} from the bottom: equal bands between layers.bottom and the top; particles split by area", k,
                                    scene_.layers->bands)});
        if (ec.dim == 2) cols.push_back({fmt::format("band{}_porosity_3d", k), "1", "the 3D porosity it stands for (seed 001 eq. 9 inverted)"});
      }
      h5.declare_series("layers", cols);
    }
    if (!scene_.measures.empty()) {
      std::vector<io::Column> cols = {{"time", "s", "simulated time"}};
      const char* ax = "xyz";
      for (const MeasureSpec& m : scene_.measures)
        for (std::size_t k = 0; k < m.regions.size(); ++k) {
          const std::string p = fmt::format("{}_{}_", m.name, k);
          const Region& g = m.regions[k];
          const std::string where =
              ec.dim == 2 ? fmt::format("circle r = {:g} m at ({:g}, {:g})", g.radius, g.centre[0], g.centre[1])
                          : fmt::format("sphere r = {:g} m at ({:g}, {:g}, {:g})", g.radius, g.centre[0], g.centre[1], g.centre[2]);
          cols.push_back({p + "porosity", "1", "1 - exact particle area (volume) inside / region area (volume), " + where});
          if (ec.dim == 2)
            cols.push_back({p + "porosity_3d", "1", "the 3D porosity this 2D porosity stands for, seed 001 eq. 9 inverted"});
          if (m.e_max > 0.0)
            cols.push_back({p + "relative_density", "1",
                            fmt::format("(e_max - e) / (e_max - e_min), e = n / (1 - n) of the 3D porosity, e_max = {:g}, e_min = {:g}", m.e_max, m.e_min)});
          cols.push_back({p + "coordination", "1", "mean particle contacts of the particles whose centre is inside"});
          cols.push_back({p + "particles", "1", "particles whose centre is inside"});
          for (const auto& [a, b] : stress_components(ec.dim))
            cols.push_back({fmt::format("{}s{}{}", p, ax[a], ax[b]), "Pa", "contact stress (1/V) sum f (x) l, compression positive"});
          for (int d = 0; d < ec.dim; ++d) cols.push_back({fmt::format("{}v{}", p, ax[d]), "m/s", "mean velocity of the particles inside"});
        }
      h5.declare_series("regions", cols);
    }
  }
  if (loaded) {
    e_input_ref_ = saved.values.at("e_input_ref");
    if (!resumed) sum.deposition_time = saved.values.at("deposition_time");
    settled_ = true;
  } else {
    // a packing may start with overlaps: its stored elastic energy counts as energy put in (a generated bed has
    // none, and its first force evaluation must wait for the deposition's damping and contact table)
    if (scene_.packing) engine_->run(0);
    const EnergyReport e0 = engine_->energies();
    e_input_ref_ = e0.kinetic() + (std::isfinite(e0.elastic) ? e0.elastic : 0.0) + e0.gravity_potential;
  }
  snapshot();
  record(resumed ? "run" : "deposition");
  if (scene_.deposition.enabled && !loaded) {
    engine_->set_local_damping(scene_.deposition.local_damping);
    const bool prep_table = scene_.deposition.friction || scene_.deposition.dashpot_mode;
    if (prep_table) {
      std::vector<ContactParams> table = ec.table;
      for (auto& c : table) {
        if (scene_.deposition.friction) c.mu = *scene_.deposition.friction;
        if (scene_.deposition.dashpot_mode) c.dashpot_mode = *scene_.deposition.dashpot_mode;
      }
      engine_->set_contact_table(table);
    }
    advance(scene_.deposition.max_time, "deposition", true);
    if (prep_table) engine_->set_contact_table(ec.table);
    if (!settled_) {
      const double ke = engine_->kinetic_energy() / std::max<long long>(1, engine_->num_particles());
      if (out_) {
        out_->h5->set_attr("/", "status", "deposition did not settle");
        out_->h5->flush();
      }
      throw SimulationError(fmt::format("{}: the bed did not settle within deposition.max_time = {:g} s: mean kinetic energy {:.3g} J per "
                                        "particle, threshold deposition.ke_per_particle = {:.3g} J",
                                        scene_.path, scene_.deposition.max_time, ke, scene_.deposition.ke_per_particle));
    }
    sum.deposition_time = engine_->time();
    sum.deposition_wall_seconds = wall_now() - wall_start_;
    progress("deposition", engine_->time(), true);
    if (!opt_.quiet) fmt::print("{}deposition settled at t = {:.4f} s\n", isatty(fileno(stdout)) ? "\n" : "", engine_->time());
    snapshot();
  }
  if (!opt_.save_prepared.empty() && !loaded) {  // (a resumed run is past its preparation)
    io::SavedState st;
    st.program_version = ROLLERDEM_VERSION;
    st.git_revision = ROLLERDEM_GIT_REVISION;
    st.specimen_hash = specimen;
    st.values = {{"e_input_ref", e_input_ref_}, {"deposition_time", sum.deposition_time}};
    st.engine = engine_->save_state();
    io::write_state_file(opt_.save_prepared, st);
    if (!opt_.quiet) fmt::print("prepared specimen {} saved to {}\n", specimen, opt_.save_prepared);
  }
  if (opt_.prepare_only) return finish(sum, "prepared");
  engine_->set_local_damping(ec.local_damping);
  double run_time = scene_.run_time;
  run_mark_ = phases_now();
  run_wall_mark_ = wall_now();
  run_step_mark_ = engine_->steps_done();
  engine_->run(0);  // the pair list and forces of the present state (a no-op when a step has built them)
  sum.run_contacts_start = engine_->count_contacts();
  if (resumed) {
    // the run state of the checkpoint; the engine's (reference positions included) came with its state
    const auto& v = saved.values;
    roller_t0_ = v.at("roller_t0");
    passes_done_ = static_cast<int>(v.at("passes_done"));
    settlement_top_ = v.at("settlement_top");
    pass_start_ = {static_cast<int>(v.at("pass_start.pass")), v.at("pass_start.t"),         v.at("pass_start.w_exc"),
                   v.at("pass_start.w_drive"),                 v.at("pass_start.w_grav"), v.at("pass_start.dissipated")};
    if (scene_.roller) {
      roller_ = std::make_unique<Roller>(*scene_.roller, ec.dim, std::fabs(ec.gravity[ec.dim - 1]));
      roller_->set_state(saved.arrays.at("roller"));
      declare_machine_series();
    }
    if (!scene_.wall_motions.empty()) {
      const std::vector<double>& mv = saved.arrays.at("wall_motions");
      for (std::size_t k = 0; k + 4 <= mv.size(); k += 4) motions_.push_back({{mv[k], mv[k + 1], mv[k + 2]}, mv[k + 3]});
    }
    const std::vector<double>& boxes = saved.arrays.at("settlement_layers");
    for (std::size_t k = 0; k + 6 <= boxes.size(); k += 6) {
      Box b;
      std::copy(boxes.begin() + k, boxes.begin() + k + 3, b.lo.begin());
      std::copy(boxes.begin() + k + 3, boxes.begin() + k + 6, b.hi.begin());
      layers_.push_back(b);
    }
    const auto len = static_cast<std::size_t>(v.at("settlement_row_length"));
    const std::vector<double>& rows = saved.arrays.at("settlement_rows");
    for (std::size_t k = 0; len > 0 && k + len <= rows.size(); k += len) settlement_rows_.emplace_back(rows.begin() + k, rows.begin() + k + len);
    if (scene_.settlement) declare_settlement_series(settlement_top_);
    checkpointed_ = true;  // not again
    const auto target = static_cast<long long>(v.at("target_step"));
    advance_to(target, engine_->time() + (target - engine_->steps_done()) * ec.dt, "run", false);
  } else {
    engine_->set_reference();  // snapshots' displacement counts from the prepared bed
    if (scene_.roller) {
      const double g = std::fabs(ec.gravity[ec.dim - 1]);
      roller_ = std::make_unique<Roller>(*scene_.roller, ec.dim, g);
      try {
        roller_->place(*engine_, scene_.path);
      } catch (const std::runtime_error& e) {
        throw SceneError(e.what());
      }
      // whole steps up to the schedule's end, so that the last step sees the end state (the last pass done)
      run_time = std::max(run_time, std::ceil(scene_.roller->schedule_end() / ec.dt - 1e-9) * ec.dt);
      if (scene_.settlement) place_settlement_layers();
      pass_start_ = {0, engine_->time(), 0, 0, 0, engine_->energies().dissipated()};
      roller_t0_ = engine_->time();
      declare_machine_series();
    }
    start_wall_motions();
    advance(run_time, "run", false);
  }
  if (roller_ && !stopped_) {
    // the last leg (and a single-point vibration after it) ends with the run, not with a change of pass index
    while (passes_done_ < total_passes()) pass_summary();
  }
  progress("run", engine_->time(), true);
  if (!opt_.quiet && isatty(fileno(stdout))) fmt::print("\n");
  return finish(sum, stopped_ ? fmt::format("stopped at the wall-clock limit of {:g} s after {} passes", opt_.max_wall_seconds, passes_done_)
                              : std::string("complete"));
}

// The summary at the end of a run (or of the preparation), and the output closed with its status.
RunSummary Simulation::finish(RunSummary& sum, const std::string& status) {
  sum.steps = engine_->steps_done();
  sum.particles = engine_->num_particles();
  sum.contacts = engine_->count_contacts();
  sum.sim_time = engine_->time();
  sum.state_hash = engine_->state_hash();
  sum.energy = engine_->energies();
  sum.wall_seconds = wall_now() - wall_start_;
  sum.complete = !stopped_;
  sum.passes = passes_done_;
  sum.pass_wall_seconds = pass_wall_;
  if (run_wall_mark_ > 0.0) {  // the run phase was reached
    sum.run_steps = engine_->steps_done() - run_step_mark_;
    sum.run_wall_seconds = wall_now() - run_wall_mark_;
    sum.run_phases = phases_now() - run_mark_;
  }
  if (scene_.settlement && !layers_.empty()) {
    sum.settlement_depths = scene_.settlement->depths;
    sum.settlement = settlement_now();
    for (const auto& row : settlement_rows_) {  // drop the time column
      std::vector<double> r = {row[0]};
      r.insert(r.end(), row.begin() + 2, row.end());
      sum.settlement_by_pass.push_back(r);
    }
  }
  if (scene_.layers) std::tie(sum.layer_top, sum.layer_porosity) = layer_porosities();
  if (out_ && settlement_rows_.size() > 1) {
    // seed 000 eq. 10: eta_i = (u_final - u_i) / u_final per layer, now that u_final is known
    std::vector<io::Column> cols = {{"passes", "1", "passes completed"}};
    for (double d : scene_.settlement->depths)
      cols.push_back({fmt::format("rsr_{:g}mm", 1e3 * d), "1", "relative settlement ratio (u_final - u_i) / u_final (seed 000 eq. 10)"});
    out_->h5->declare_series("relative_settlement", cols);
    const std::vector<double>& last = settlement_rows_.back();
    for (const auto& row : settlement_rows_) {
      std::vector<double> r = {row[0]};
      for (std::size_t k = 2; k < row.size(); ++k) r.push_back(last[k] != 0.0 ? (last[k] - row[k]) / last[k] : 0.0);
      out_->h5->append("relative_settlement", r);
    }
  }
  if (roller_) {
    const RollerRecord& r = roller_->record();
    if (r.vibrating_time > 0.0 && scene_.roller->frequency > 0.0)
      sum.drum_amplitude = std::sqrt(2.0 * r.vz2_integral / r.vibrating_time) / (2.0 * M_PI * scene_.roller->frequency);
    sum.work_excitation = r.work_excitation;
    sum.work_drive = r.work_drive;
    sum.sinkage = r.sinkage;
    sum.power = r.t > roller_t0_ ? (r.work_excitation + r.work_drive) / (r.t - roller_t0_) : 0.0;
  }
  if (out_) {
    if (snapshot_every_ == 0 || engine_->steps_done() % snapshot_every_ != 0) snapshot();
    record("run");
    out_->h5->set_attr("/", "status", status);
    out_->h5->set_attr("/meta", "wall_seconds", sum.wall_seconds);
    out_->h5->close();
    io::write_xdmf(out_->h5_path, out_->xdmf_path);
    sum.h5_path = out_->h5_path;
    sum.xdmf_path = out_->xdmf_path;
  }
  return sum;
}

}  // namespace rd
