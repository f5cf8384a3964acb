#include "core/simulation.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/io/h5_writer.hpp"
#include "core/io/xdmf.hpp"
#include "rollerdem_version.hpp"

namespace rd {

// Seed 001 eq. 9 (n_2d = 0.42 n_3d^2 + 0.25 n_3d) solved for n_3d: the 3D porosity a 2D run stands for.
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

void Simulation::record(const char* phase) {
  if (!out_) return;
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
    for (const RegionStats& st : measure_regions()) {
      cells.push_back(st.porosity);
      if (out_->dim == 2) cells.push_back(porosity_3d_from_2d(st.porosity));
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

void Simulation::progress(const char* phase, double t_end, bool force) {
  if (opt_.quiet) return;
  const double now = wall_now();
  if (!force && now - last_progress_ < scene_.progress_interval) return;
  const double rate = (engine_->steps_done() - progress_steps_) / std::max(now - last_progress_, 1e-9);
  const double left = (t_end - engine_->time()) / scene_.engine.dt / std::max(rate, 1e-9);
  const bool tty = isatty(fileno(stdout));
  fmt::print("{}[{}] t = {:.4f} / {:.4f} s, step {}, {:.3g} steps/s, {:.3g} particle-steps/s, est. {:.0f} s left{}", tty ? "\r" : "", phase,
             engine_->time(), t_end, engine_->steps_done(), rate, rate * engine_->num_particles(), std::max(left, 0.0), tty ? "   " : "\n");
  std::fflush(stdout);
  last_progress_ = now;
  progress_steps_ = engine_->steps_done();
}

void Simulation::steps(long long n) {
  if (!roller_) {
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
    roller_->pre_force(*engine_);
    engine_->step_forces();
    roller_->post_force(*engine_);
    engine_->step_end();
    if (roller_->record().pass != pass_start_.pass) pass_summary();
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
  if (out_) {
    std::vector<io::Column> cols = {{"passes", "1", "passes completed"}, {"time", "s", "simulated time"}};
    for (double d : sp.depths)
      cols.push_back({fmt::format("settlement_{:g}mm", 1e3 * d), "m",
                      fmt::format("mean downward displacement of the particles {:g} m below the top (layer {:g} m thick) since placement", d,
                                  sp.thickness)});
    out_->h5->declare_series("settlement", cols);
    out_->h5->set_attr("/series/settlement", "top", all.top);
    out_->h5->set_attr("/series/settlement", "top_units", "m");
  }
  std::vector<double> row = {0.0, engine_->time()};
  for (double v : settlement_now()) row.push_back(v);
  if (out_) out_->h5->append("settlement", row);
  settlement_rows_.push_back(row);
}

std::vector<double> Simulation::settlement_now() {
  const int V = engine_->config().dim - 1;
  std::vector<double> out;
  for (const BoxStats& b : engine_->box_stats(layers_)) out.push_back(-b.displacement[V]);
  return out;
}

void Simulation::snapshot() {
  if (!out_) return;
  const HostSnapshot h = engine_->snapshot();
  const auto n = static_cast<std::size_t>(h.n), d = static_cast<std::size_t>(h.dim);
  std::vector<io::Field> f = {{"position", "m", h.x.data(), nullptr, nullptr, n, d},
                              {"velocity", "m/s", h.v.data(), nullptr, nullptr, n, d},
                              {"angular_velocity", "rad/s", h.w.data(), nullptr, nullptr, n, d == 2 ? 1u : 3u},
                              {"radius", "m", h.radius.data(), nullptr, nullptr, n, 1},
                              {"mass", "kg", h.mass.data(), nullptr, nullptr, n, 1},
                              {"material", "1", nullptr, h.material.data(), nullptr, n, 1},
                              {"id", "1", nullptr, nullptr, h.id.data(), n, 1}};
  out_->h5->write_snapshot(engine_->time(), engine_->steps_done(), f);
  out_->h5->flush();
}

void Simulation::advance(double duration, const char* phase, bool deposition) {
  const double dt = scene_.engine.dt;
  const long long target = engine_->steps_done() + std::llround(duration / dt);
  const double t_end = engine_->time() + duration;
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
        out_->h5->flush();
        last_flush_ = wall_now();
      }
    }
    if (now % check_every_ == 0) check_stability();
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

RunSummary Simulation::run() {
  RunSummary sum;
  wall_start_ = last_progress_ = last_flush_ = wall_now();
  engine_->generate();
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
          cols.push_back({p + "coordination", "1", "mean particle contacts of the particles whose centre is inside"});
          cols.push_back({p + "particles", "1", "particles whose centre is inside"});
          for (const auto& [a, b] : stress_components(ec.dim))
            cols.push_back({fmt::format("{}s{}{}", p, ax[a], ax[b]), "Pa", "contact stress (1/V) sum f (x) l, compression positive"});
          for (int d = 0; d < ec.dim; ++d) cols.push_back({fmt::format("{}v{}", p, ax[d]), "m/s", "mean velocity of the particles inside"});
        }
      h5.declare_series("regions", cols);
    }
  }
  {
    const EnergyReport e0 = engine_->energies();
    e_input_ref_ = e0.kinetic() + (std::isfinite(e0.elastic) ? e0.elastic : 0.0) + e0.gravity_potential;
  }
  snapshot();
  record("deposition");
  if (scene_.deposition.enabled) {
    engine_->set_local_damping(scene_.deposition.local_damping);
    advance(scene_.deposition.max_time, "deposition", true);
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
  engine_->set_local_damping(ec.local_damping);
  double run_time = scene_.run_time;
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
    if (out_)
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
    if (out_)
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
  advance(run_time, "run", false);
  if (roller_ && !stopped_) {
    // the last leg (and a single-point vibration after it) ends with the run, not with a change of pass index
    const int expected = roller_->schedule(1e300).pass + (roller_->spec().vibration_time > 0.0 ? 1 : 0);
    while (passes_done_ < expected) pass_summary();
  }
  progress("run", engine_->time(), true);
  if (!opt_.quiet && isatty(fileno(stdout))) fmt::print("\n");
  sum.steps = engine_->steps_done();
  sum.particles = engine_->num_particles();
  sum.contacts = engine_->count_contacts();
  sum.sim_time = engine_->time();
  sum.state_hash = engine_->state_hash();
  sum.energy = engine_->energies();
  sum.wall_seconds = wall_now() - wall_start_;
  sum.complete = !stopped_;
  sum.passes = passes_done_;
  if (scene_.settlement) {
    sum.settlement_depths = scene_.settlement->depths;
    sum.settlement = settlement_now();
    for (const auto& row : settlement_rows_) {  // drop the time column
      std::vector<double> r = {row[0]};
      r.insert(r.end(), row.begin() + 2, row.end());
      sum.settlement_by_pass.push_back(r);
    }
  }
  if (out_) {
    if (snapshot_every_ == 0 || engine_->steps_done() % snapshot_every_ != 0) snapshot();
    record("run");
    out_->h5->set_attr("/", "status", stopped_ ? fmt::format("stopped at the wall-clock limit of {:g} s after {} passes", opt_.max_wall_seconds,
                                                             passes_done_)
                                               : std::string("complete"));
    out_->h5->set_attr("/meta", "wall_seconds", sum.wall_seconds);
    out_->h5->close();
    io::write_xdmf(out_->h5_path, out_->xdmf_path);
    sum.h5_path = out_->h5_path;
    sum.xdmf_path = out_->xdmf_path;
  }
  return sum;
}

}  // namespace rd
