#include "core/simulation.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <tuple>

#include "core/io/state_file.hpp"
#include "core/scene_checks.hpp"
#include "core/measurements.hpp"
#include "core/series.hpp"
#include "core/simulation_rows.hpp"
#include "core/specimen.hpp"
#include "core/specimen_detail.hpp"  // is_preparation_checkpoint
#include "rollerdem_version.hpp"

namespace rd {

namespace {
// Adds the wall time of its scope to `slot` when profiling.
class PhaseTimer {
 public:
  PhaseTimer(bool on, double& slot) : slot_(on ? &slot : nullptr), t0_(on ? wall_seconds_now() : 0.0) {}
  ~PhaseTimer() {
    if (slot_) *slot_ += wall_seconds_now() - t0_;
  }
  PhaseTimer(const PhaseTimer&) = delete;
  PhaseTimer& operator=(const PhaseTimer&) = delete;

 private:
  double* slot_;
  double t0_;
};
}  // namespace

Simulation::Simulation(Scene scene, RunOptions opt) : scene_(std::move(scene)), opt_(std::move(opt)) {
  if (scene_.calibration)
    throw SceneError(fmt::format("{}: a scene with [calibration] is a biaxial / triaxial test: run it with `rollerdem calibrate`", scene_.path));
  EngineConfig& ec = scene_.engine;
  if (!opt_.kernel.empty()) ec.kernel = opt_.kernel;
  if (!opt_.space.empty()) ec.space = opt_.space;
  const TimestepChoice tc = check_scene(scene_);
  ts_ = tc.report;
  ec.dt = tc.dt;
  if (!opt_.quiet) fmt::print("{}", describe(scene_, tc));
  engine_ = make_engine(ec, needs_of(ec));
  count_intervals();
}

// The series, snapshot and check intervals in steps of the scene's dt.
void Simulation::count_intervals() {
  const double dt = scene_.engine.dt;
  series_every_ = std::max<long long>(1, std::llround(scene_.series_interval / dt));
  snapshot_every_ = scene_.snapshot_interval > 0 ? std::max<long long>(1, std::llround(scene_.snapshot_interval / dt)) : 0;
  check_every_ = std::max<long long>(1, std::llround(scene_.check_interval / dt));
}

Simulation::~Simulation() = default;

std::string Simulation::scene_hash() const { return fnv1a64_hex(canonical_scene_text(scene_.text, scene_.path)); }

PhaseSeconds Simulation::phases_now() const {
  PhaseSeconds p = phases_;
  const PhaseTimes e = engine_->phase_times();
  p.neighbor = e.neighbor;
  p.pair = e.pair;
  p.gather = e.gather;
  p.integrate = e.integrate;
  return p;
}

void Simulation::write_specimen(const RunSummary& sum) {
  auto& h5 = out_->h5();
  const EngineConfig& ec = scene_.engine;
  bool first = true;
  for (std::size_t b = 0; b < scene_.prep.size(); ++b) {
    const BlockPrep& bp = scene_.prep[b];
    if (!bp.plan) continue;
    const int k = static_cast<int>(b);
    if (first) {
      declare_series(h5, "gradation", [&](Row& r) { series::gradation(r, k, bp.plan->intervals[0]); });
      declare_series(h5, "psd", [&](Row& r) { series::psd(r, k, PsdRow{}); });
      first = false;
    }
    for (const auto& iv : bp.plan->intervals) append_row(h5, "gradation", [&](Row& r) { series::gradation(r, k, iv); });
    const auto rows = psd_table(*bp.plan, *bp.gradation, ec.dim, ec.thickness);
    double worst = 0.0;
    for (const auto& p : rows) {
      append_row(h5, "psd", [&](Row& r) { series::psd(r, k, p); });
      worst = std::max(worst, std::abs(p.generated - p.target));
    }
    if (opt_.quiet) continue;
    fmt::print("gradation of {} (seed 002 eq. 1-4; V = {:.6g} m^3{}):\n", bp.name, bp.plan->target_volume,
               bp.plan->dropped > 0 ? fmt::format(", {:.1f} % of the table's mass below {:g} mm dropped{}", 100 * bp.plan->dropped,
                                                  1e3 * bp.plan->intervals[0].d_lo, bp.gradation->renormalise ? ", p_i renormalised" : "")
                                    : std::string());
    fmt::print("  {:>9} {:>9} {:>8} {:>12} {:>12} {:>10}\n", "d_lo mm", "d_hi mm", "p_i", "N_i eq. 4", "generated", "V_gen/V_i");
    for (const auto& iv : bp.plan->intervals)
      fmt::print("  {:9.4g} {:9.4g} {:8.4f} {:12.1f} {:12d} {:10.5f}\n", 1e3 * iv.d_lo, 1e3 * iv.d_hi, iv.p, iv.n_eq4, iv.count,
                 iv.volume > 0 ? iv.generated_volume / iv.volume : 0.0);
    fmt::print("  {:>9} {:>10} {:>10} {:>10}\n", "sieve mm", "target %", "rollerdem", "tolerance");
    for (const auto& p : rows) fmt::print("  {:9.4g} {:10.2f} {:10.2f} {:10.2f}\n", 1e3 * p.size, p.target, p.generated, p.tolerance);
    fmt::print("  largest deviation from the table: {:.3f} % of the mass\n", worst);
  }
  if (!sum.placements.empty()) {
    declare_series(h5, "placement", [&](Row& r) { series::placement(r, 0, sum.placements[0]); });
    for (const auto& p : sum.placements) {
      int k = 0;
      for (std::size_t b = 0; b < scene_.prep.size(); ++b)
        if (scene_.prep[b].name == p.block) k = static_cast<int>(b);
      append_row(h5, "placement", [&](Row& r) { series::placement(r, k, p); });
    }
  }
  if (!sum.tampings.empty()) {
    declare_series(h5, "tamping", [&](Row& r) { series::tamping(r, sum.tampings[0]); });
    for (const auto& t : sum.tampings) append_row(h5, "tamping", [&](Row& r) { series::tamping(r, t); });
  }
  h5.flush();
}

// One row of every series the run writes at a series interval.
void Simulation::record(const char* phase) {
  if (!out_ && !opt_.keep_series) return;
  PhaseTimer timer(opt_.profile, phases_.measure);
  const double t = engine_->time();
  const int dim = scene_.engine.dim;
  const EnergyReport e = engine_->energies();
  const EnergyLedger l = make_ledger(energy_start_, e, roller_ ? &machine_start_ : nullptr, roller_ ? &roller_->record() : nullptr);
  emit("energy", [&](Row& r) { series::energy(r, t, engine_->steps_done(), std::string(phase) == "deposition", e, l); });
  measures_now([&](const std::string& name, auto&& fill) { emit(name, fill); });
  if (!scene_.engine.walls.empty()) {
    const std::vector<double> wf = engine_->wall_forces();
    emit("walls", [&](Row& r) { series::walls(r, t, dim, wf); });
  }
}

void Simulation::snapshot() {
  if (!out_) return;
  PhaseTimer timer(opt_.profile, phases_.output);
  out_->snapshot(*engine_, scene_);
}

EnergyLedger Simulation::energy_ledger(bool run_phase) const {
  const RollerRecord* m = roller_ ? &roller_->record() : nullptr;
  return make_ledger(run_phase ? energy_run_ : energy_start_, engine_->energies(), m ? &machine_start_ : nullptr, m);
}

// The machine's own check: its state finite and its centre no farther outside the domain than its size (a drum
// that sinks through the bed or flies off is an instability the particles' checks never see).
bool Simulation::roller_ok(std::string& why) const {
  const RollerRecord& r = roller_->record();
  const EngineConfig& ec = scene_.engine;
  const int D = ec.dim;
  for (double v : {r.x, r.z, r.vz, r.z_frame, r.v_frame, r.omega, r.kinetic, r.work_excitation})
    if (!std::isfinite(v)) {
      why = fmt::format("the roller's state is not finite (centre x = {:g} m, z = {:g} m, v_z = {:g} m/s, frame z = {:g} m)", r.x, r.z, r.vz, r.z_frame);
      return false;
    }
  const double reach = roller_->spec().reach();
  if (r.x < ec.domain_lo[0] - reach || r.x > ec.domain_hi[0] + reach || r.z < ec.domain_lo[D - 1] - reach || r.z > ec.domain_hi[D - 1] + reach) {
    why = fmt::format("the roller left the domain: its centre is at x = {:.4g} m, z = {:.4g} m (v_z = {:.3g} m/s), the domain spans x {:g} to {:g} m, "
                      "z {:g} to {:g} m (by its size, {:g} m, at most); check its mass, excitation and contact stiffness",
                      r.x, r.z, r.vz, ec.domain_lo[0], ec.domain_hi[0], ec.domain_lo[D - 1], ec.domain_hi[D - 1], reach);
    return false;
  }
  return true;
}

void Simulation::check_stability() {
  const Diagnosis dg = engine_->diagnose();
  std::string why;
  if (dg.non_finite > 0)
    why = fmt::format("{} particles have non-finite position or velocity (e.g. particle id {})", dg.non_finite, dg.worst_id);
  else if (dg.outside > 0)
    why = fmt::format("{} particles left the domain (e.g. particle id {}); max speed {:.3g} m/s", dg.outside, dg.worst_id, dg.max_speed);
  else if (roller_ && !roller_ok(why)) {
    // why: the machine's state is not finite, or the machine left the domain (none of the particle checks sees it)
  } else if (scene_.engine.track_energy) {
    // Energy cannot appear from nowhere: kinetic energy far above everything the system was given is a blow-up.
    const EnergyReport e = engine_->energies();
    const EnergyReport& e0 = energy_start_;
    const double given = e0.kinetic() + (std::isfinite(e0.elastic) ? e0.elastic : 0.0) + (e0.gravity_potential - e.gravity_potential) + (e.wall_work - e0.wall_work);
    if (e.kinetic() > 10.0 * std::max(given, 1e-300) && e.kinetic() > 1e-9)
      why = fmt::format("energy blow-up: kinetic energy {:.4g} J exceeds 10x the energy put in ({:.4g} J); the time step {:.4g} s is "
                        "probably too large for the stiffest contact (dense-bed limit {:.4g} s, one contact's hard limit {:.4g} s)",
                        e.kinetic(), given, scene_.engine.dt, ts_.bed_limit, ts_.hard_limit);
  }
  if (why.empty()) return;
  if (out_) {
    out_->h5().set_attr("/", "status", "unstable: " + why);
    out_->h5().flush();
  }
  throw SimulationError(fmt::format("{}: run stopped at t = {:.6g} s (step {}): {}", scene_.path, engine_->time(), engine_->steps_done(), why));
}

void Simulation::progress(const char* phase, double t_end, bool force) {
  if (opt_.quiet) return;
  const double now = wall_seconds_now();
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
      motions_.move(*engine_, scene_.wall_motions);
      if (roller_) roller_->pre_force(*engine_);
    }
    engine_->step_forces();
    if (roller_) {
      PhaseTimer t(opt_.profile, phases_.machine);
      roller_->post_force(*engine_);
    }
    engine_->step_end();
    if (sample_every_ > 0) sample_drum();
    if (roller_ && roller_->record().pass != pass_start_.pass) pass_summary();
  }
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
                                          snapshot_every_ > 0 ? next(snapshot_every_) : target, roller_ ? next(machine_every_) : target});
    if (opt_.force_rebuild_every > 0) stop = std::min(stop, next(opt_.force_rebuild_every));
    steps(stop - s);
    const long long now = engine_->steps_done();
    if (opt_.force_rebuild_every > 0 && now % opt_.force_rebuild_every == 0) engine_->force_rebuild(true);
    if (roller_ && now % machine_every_ == 0) {
      PhaseTimer t(opt_.profile, phases_.measure);
      emit("machine", [&](Row& r) { series::machine(r, roller_->record()); });
    }
    if (now % series_every_ == 0) {
      record(phase);
      // a run killed at any moment keeps everything up to the last flush, at most flush_interval old
      if (out_ && wall_seconds_now() - last_flush_ > scene_.flush_interval) {
        PhaseTimer t(opt_.profile, phases_.output);
        out_->h5().flush();
        last_flush_ = wall_seconds_now();
      }
    }
    if (now % check_every_ == 0) {
      PhaseTimer t(opt_.profile, phases_.measure);
      check_stability();
    }
    if (!deposition && opt_.checkpoint_at >= 0.0 && !checkpointed_ && engine_->time() >= opt_.checkpoint_at && now % series_every_ == 0) {
      write_checkpoint(target, opt_.checkpoint_file);
      checkpointed_ = true;
    }
    if (!deposition && now % series_every_ == 0 &&
        ((opt_.checkpoint_every > 0 && engine_->time() >= next_checkpoint_time_) ||
         (opt_.checkpoint_every_wall > 0 && wall_seconds_now() >= next_checkpoint_wall_))) {
      periodic_checkpoint(target);
      if (opt_.checkpoint_every > 0) next_checkpoint_time_ = (std::floor(engine_->time() / opt_.checkpoint_every) + 1.0) * opt_.checkpoint_every;
      next_checkpoint_wall_ = wall_seconds_now() + opt_.checkpoint_every_wall;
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
    if (!deposition && opt_.max_wall_seconds > 0.0 && wall_seconds_now() - wall_start_ > opt_.max_wall_seconds) {
      // with periodic checkpoints, stop at the next series row with one written there, so that a resume loses
      // nothing (a checkpoint resumes bitwise only from a series row)
      const bool periodic = opt_.checkpoint_every > 0 || opt_.checkpoint_every_wall > 0;
      if (periodic && now % series_every_ != 0) continue;
      if (periodic) periodic_checkpoint(target);
      stopped_ = true;
      return;
    }
  }
}

bool Simulation::start() {
  if (started_) throw std::logic_error("Simulation::start: already started");
  started_ = true;
  RunSummary& sum = sum_;
  wall_start_ = last_progress_ = last_flush_ = wall_seconds_now();
  // polygon grains (fit_polygon_step / apply_polygon_step): their triangles' limit into the report, and when it
  // changed the step, the engine made again with it (nothing has run yet); true then
  auto take_polygon_step = [&](double limit, bool step_changed) {
    if (limit < ts_.hard_limit) {
      ts_.hard_limit = limit;
      ts_.limiting = "the polygon grains' triangles (their mass and inertia against the contact and bond stiffness)";
    }
    if (!step_changed) return false;
    ts_.recommended = scene_.engine.dt;
    engine_ = make_engine(scene_.engine, needs_of(scene_.engine));
    count_intervals();
    return true;
  };
  const bool resumed = !opt_.resume.empty();
  const bool loaded = !opt_.load_prepared.empty() || resumed;
  if (resumed && !std::filesystem::exists(opt_.resume)) {  // a base name: its newest numbered checkpoint
    const std::string latest = latest_checkpoint(opt_.resume);
    if (latest.empty()) throw SceneError(fmt::format("{}: no such checkpoint, nor a readable {}.N", opt_.resume, opt_.resume));
    opt_.resume = latest;
  }
  if (!opt_.checkpoint_file.empty()) {
    const auto numbered = numbered_checkpoints(opt_.checkpoint_file);
    checkpoint_index_ = numbered.empty() ? 0 : numbered.back().first;  // go on numbering after the ones there
  }
  next_checkpoint_wall_ = wall_seconds_now() + opt_.checkpoint_every_wall;
  const std::string specimen = fnv1a64_hex(specimen_text(scene_.text, scene_.path));
  io::SavedState saved;
  if (loaded) {
    const std::string file = resumed ? opt_.resume : opt_.load_prepared;
    try {
      saved = io::read_state_file(file);
    } catch (const std::runtime_error& e) {
      throw SceneError(e.what());
    }
    if (saved.layout != io::kStateLayout)
      throw SceneError(fmt::format("{}: saved by rollerdem {} ({}) with state layout {}; this build ({} {}) reads layout {}: what a state holds "
                                   "changed meaning in between: prepare the specimen (or run) again",
                                   file, saved.program_version, saved.git_revision, saved.layout == 0 ? std::string("unversioned") : std::to_string(saved.layout),
                                   ROLLERDEM_VERSION, ROLLERDEM_GIT_REVISION, io::kStateLayout));
    if (saved.git_revision != ROLLERDEM_GIT_REVISION && !opt_.quiet)
      fmt::print("note: {} was saved by rollerdem {} ({}); this build ({} {}) reads its state layout and goes on from it (only the build that saved "
                 "it continues bitwise)\n",
                 file, saved.program_version, saved.git_revision, ROLLERDEM_VERSION, ROLLERDEM_GIT_REVISION);
    if (specimen_detail::is_preparation_checkpoint(saved))
      throw SceneError(fmt::format("{}: is a preparation's checkpoint (written after one of its stages), not a {}: run the scene again with the same "
                                   "--checkpoint to go on preparing it",
                                   file, resumed ? "run's checkpoint" : "prepared specimen"));
    const bool checkpoint = saved.values.count("stage") && saved.values.at("stage") == 1.0;
    if (checkpoint != resumed)
      throw SceneError(fmt::format("{}: {}", file, resumed ? "is a prepared specimen, not a checkpoint: use --load-prepared"
                                                            : "is a checkpoint of a run, not a prepared specimen: use --resume"));
    const std::string expect = resumed ? scene_hash() : specimen;
    // (checkpoints written before 2026-12-25 hold the hash of the scene's raw text)
    const bool raw_match = resumed && saved.specimen_hash == fnv1a64_hex(scene_.text);
    if (saved.specimen_hash != expect && !raw_match)
      throw SceneError(fmt::format("{}: the saved {} ({}) is not the one scene {} describes ({}): {}", file, resumed ? "run" : "specimen",
                                   saved.specimen_hash, scene_.path, expect,
                                   resumed ? "a checkpoint resumes the same scene only (its comments and layout may differ, no key)" : "a key that shapes the bed differs"));
    try {
      engine_->load_state(saved.engine);
    } catch (const std::runtime_error& e) {  // e.g. saved by a build of the same commit with other engine state
      throw SceneError(fmt::format("{}: {}: prepare the specimen again", file, e.what()));
    }
    // as the preparation took it, so that a loaded specimen or checkpoint runs at the uninterrupted run's step
    const double limit = engine_->polygon_step_limit();
    if (take_polygon_step(limit, apply_polygon_step(scene_, limit, opt_.quiet || resumed))) engine_->load_state(saved.engine);
  } else {
    if (scene_.packing) {
      engine_->set_particles(*scene_.packing);
    } else if (needs_preparation(scene_)) {
      // with a checkpoint file, the preparation's own checkpoints beside it, and the wall-clock limit checked
      // after each stage
      PreparationCheckpoint ck;
      if (!opt_.checkpoint_file.empty()) {
        ck.file = opt_.checkpoint_file + ".prep";
        ck.specimen = specimen;
        ck.stop_at_wall = opt_.max_wall_seconds > 0.0 ? wall_start_ + opt_.max_wall_seconds : 0.0;
        ck.quiet = opt_.quiet;
      }
      PreparedSpecimen ps = prepare_specimen(scene_, opt_.quiet, ck);
      take_polygon_step(ps.polygon_step_limit, ps.step_changed);
      engine_->set_particles(ps.particles);
      sum.preparation_wall_seconds = ps.wall_seconds;
      sum.placements = ps.placements;
      sum.tampings = ps.tampings;
      sum.preparation_stages_loaded = ps.stages_loaded;
      if (ps.stopped) {
        stopped_ = true;
        preparation_stopped_ = fmt::format("stopped at the wall-clock limit of {:g} s in the preparation, after {} of its {} stages (checkpoint {}: "
                                           "run again with the same --checkpoint to go on)",
                                           opt_.max_wall_seconds, ps.stages_done, stage_count(scene_), ck.file);
      }
    } else {
      engine_->generate();
    }
    engine_->set_reference();  // displacements during deposition count from the bed as generated
  }
  engine_->set_profiling(opt_.profile);
  engine_->set_record_wall_forces(true);
  const EngineConfig& ec = engine_->config();
  if (opt_.write_output) {
    out_ = std::make_unique<RunOutput>(scene_, opt_.out_dir, *engine_, ts_, resumed);
    const std::string original = (std::filesystem::path(opt_.out_dir) / scene_.output_file).string();
    if (resumed && out_->h5_path() != original && !opt_.quiet)
      fmt::print("note: {} is kept as it is (the run up to the checkpoint and beyond); the resumed run writes {}\n", original, out_->h5_path());
  }
  if (loaded) {
    // the ledger's start: from generation, carried by the file (a checkpoint also holds its run-phase starts,
    // restored with its run values)
    const std::string file = resumed ? opt_.resume : opt_.load_prepared;
    auto saved_value = [&](const std::string& name) {
      const auto it = saved.values.find(name);
      if (it == saved.values.end() || !std::isfinite(it->second))
        throw SceneError(fmt::format("{}: the saved state's value '{}' is {}", file, name, it == saved.values.end() ? "missing" : "not finite"));
      return it->second;
    };
    visit_ledger_fields(energy_start_, [&](const char* name, double& v) { v = saved_value(std::string("energy_start.") + name); });
    if (!resumed) sum.deposition_time = saved_value("deposition_time");
    settled_ = true;
  } else {
    // a packing may start with overlaps: its stored elastic energy counts as energy put in (a generated bed has
    // none, and its first force evaluation must wait for the deposition's damping and contact table)
    if (scene_.packing || needs_preparation(scene_)) engine_->run(0);
    energy_start_ = engine_->energies();
    if (out_) write_specimen(sum);
  }
  snapshot();
  record(resumed ? "run" : "deposition");
  if (!preparation_stopped_.empty()) {  // the stages settled so far are the output's bed; the rest on a rerun
    if (!opt_.quiet) fmt::print("{}\n", preparation_stopped_);
    finish(sum, preparation_stopped_);
    finished_ = true;
    return false;
  }
  if (scene_.deposition.enabled && !loaded) {
    if (scene_.deposition.target_porosity) {
      FrictionSearch fs;
      try {
        fs = find_deposition_friction(*engine_, scene_, opt_.quiet);
      } catch (const SimulationError&) {
        if (out_) {
          out_->h5().set_attr("/", "status", "target porosity not reached");
          out_->h5().flush();
        }
        throw;
      }
      scene_.deposition.friction = fs.friction;  // the run deposits at it: the last trial's bed again
      sum.deposition_friction = fs.friction;
      sum.porosity_trials = static_cast<int>(fs.trials.size());
      if (out_) {
        out_->h5().set_attr("/", "deposition_friction", fs.friction);
        out_->h5().set_attr("/", "porosity_trials", static_cast<long long>(fs.trials.size()));
      }
    }
    engine_->set_local_damping(scene_.deposition.local_damping);
    const bool prep_table = scene_.deposition.friction || scene_.deposition.dashpot_mode;
    if (prep_table) engine_->set_contact_table(deposition_table(scene_));
    advance(scene_.deposition.max_time, "deposition", true);
    if (prep_table) engine_->set_contact_table(ec.table);
    if (!settled_) {
      const double ke = engine_->kinetic_energy() / std::max<long long>(1, engine_->num_particles());
      if (out_) {
        out_->h5().set_attr("/", "status", "deposition did not settle");
        out_->h5().flush();
      }
      throw SimulationError(fmt::format("{}: the bed did not settle within deposition.max_time = {:g} s: mean kinetic energy {:.3g} J per "
                                        "particle, threshold deposition.ke_per_particle = {:.3g} J",
                                        scene_.path, scene_.deposition.max_time, ke, scene_.deposition.ke_per_particle));
    }
    sum.deposition_time = engine_->time();
    sum.deposition_wall_seconds = wall_seconds_now() - wall_start_;
    progress("deposition", engine_->time(), true);
    const LayerPorosity settled = bed_layer_porosities(*engine_, scene_);
    const bool clumps = !settled.pebbles.empty();  // the seeds do not say which of the two PFC reported
    sum.settled_porosity = mean_of(settled.porosity);
    if (clumps) sum.settled_porosity_pebbles = mean_of(settled.pebbles);
    if (out_) {
      out_->h5().set_attr("/", "settled_porosity", sum.settled_porosity);
      if (clumps) out_->h5().set_attr("/", "settled_porosity_pebbles", sum.settled_porosity_pebbles);
      out_->h5().set_attr("/", "settled_porosity_of", scene_.layers ? "mean of the [layers] bands" : "below the moving top over the blocks' width");
    }
    if (!opt_.quiet)
      fmt::print("{}deposition settled at t = {:.4f} s (mean kinetic energy below {:.3g} J per particle); porosity {:.4f}{} ({})\n",
                 isatty(fileno(stdout)) ? "\n" : "", engine_->time(), scene_.deposition.ke_per_particle, sum.settled_porosity,
                 clumps ? fmt::format(" counting each clump's solid once, {:.4f} from the pebbles' sum", sum.settled_porosity_pebbles) : std::string(),
                 scene_.layers ? "mean of the [layers] bands" : "below the moving top over the blocks' width");
    snapshot();
  }
  if (!opt_.save_packing.empty() && !resumed) {
    try {
      write_packing(opt_.save_packing, engine_->snapshot(), scene_.materials, scene_.path);
    } catch (const std::runtime_error& e) {
      throw SimulationError(e.what());
    }
    if (!opt_.quiet) fmt::print("packing of {} particles written to {}\n", engine_->num_particles(), opt_.save_packing);
  }
  if (!opt_.save_prepared.empty() && !loaded) {  // (a resumed run is past its preparation)
    io::SavedState st;
    st.program_version = ROLLERDEM_VERSION;
    st.git_revision = ROLLERDEM_GIT_REVISION;
    st.specimen_hash = specimen;
    st.values = {{"deposition_time", sum.deposition_time}};
    visit_ledger_fields(energy_start_, [&](const char* name, double& v) { st.values[std::string("energy_start.") + name] = v; });
    st.engine = engine_->save_state();
    io::write_state_file(opt_.save_prepared, st);
    if (!opt_.quiet) fmt::print("prepared specimen {} saved to {}\n", specimen, opt_.save_prepared);
  }
  if (opt_.prepare_only) {
    finish(sum, "prepared");
    finished_ = true;
    return false;
  }
  engine_->set_local_damping(ec.local_damping);
  run_time_ = scene_.run_time;
  run_mark_ = phases_now();
  run_wall_mark_ = wall_seconds_now();
  run_step_mark_ = engine_->steps_done();
  run_traffic_mark_ = engine_->host_traffic();
  engine_->run(0);  // the pair list and forces of the present state (a no-op when a step has built them)
  sum.run_contacts_start = engine_->count_contacts();
  if (opt_.checkpoint_every > 0) next_checkpoint_time_ = (std::floor(engine_->time() / opt_.checkpoint_every) + 1.0) * opt_.checkpoint_every;
  if (resumed) {
    try {
      run_target_ = resume_from(saved);
    } catch (const std::exception& e) {  // runtime_error, or out_of_range for a missing array
      throw SceneError(fmt::format("{}: {}", opt_.resume, e.what()));
    }
  } else {
    engine_->set_reference();  // snapshots' displacement counts from the prepared bed
    energy_run_ = engine_->energies();
    if (scene_.roller) {
      place_roller();
      // whole steps up to the schedule's end, so that the last step sees the end state (the last pass done)
      run_time_ = std::max(run_time_, std::ceil(scene_.roller->schedule_end() / ec.dt - 1e-9) * ec.dt);
    }
    motions_.start(*engine_, scene_.wall_motions);
    run_target_ = engine_->steps_done() + std::llround(run_time_ / ec.dt);
  }
  return true;
}

bool Simulation::advance_run(long long n) {
  if (!started_ || finished_) throw std::logic_error("Simulation::advance_run: the run phase has not started or has finished");
  if (stopped_ || n <= 0) return !stopped_;
  const long long target = engine_->steps_done() + n;
  advance_to(target, engine_->time() + n * scene_.engine.dt, "run", false);
  return !stopped_;
}

RunSummary Simulation::finish_run() {
  if (!started_ || finished_) throw std::logic_error("Simulation::finish_run: the run phase has not started or has finished");
  finished_ = true;
  if (roller_ && !stopped_) {
    // the last leg (and a single-point vibration after it) ends with the run, not with a change of pass index
    while (passes_done_ < total_passes()) pass_summary();
  }
  progress("run", engine_->time(), true);
  if (!opt_.quiet && isatty(fileno(stdout))) fmt::print("\n");
  return finish(sum_, stopped_ ? fmt::format("stopped at the wall-clock limit of {:g} s after {} passes", opt_.max_wall_seconds, passes_done_)
                               : std::string("complete"));
}

RunSummary Simulation::run() {
  if (!start()) return sum_;  // prepare_only: finished at the end of deposition
  // the scene's run time, or a checkpoint's rest: both end at the step the uninterrupted run ends at
  const double dt = scene_.engine.dt;
  advance_to(run_target_, engine_->time() + (run_target_ - engine_->steps_done()) * dt, "run", false);
  return finish_run();
}

// The summary at the end of a run (or of the preparation), and the output closed with its status.
}  // namespace rd
