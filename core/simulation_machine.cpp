// The machine's side of the run loop (Simulation): the roller placed on the bed, its series, the passes' summaries
// with the layers, circles and drum readings at every pass's end, and the drum's sampling for its readings.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/simulation_rows.hpp"

namespace rd {

// Legs of the schedule, plus the single-point vibration after them (seed 002): what pass_summary() counts.
int Simulation::total_passes() const {
  return roller_ ? roller_->schedule(1e300).pass + (roller_->spec().vibration_time > 0.0 ? 1 : 0) : 0;
}

DrumMachine Simulation::drum_machine() const {
  const RollerSpec& sp = roller_->spec();
  const EngineConfig& ec = scene_.engine;
  DrumMachine m;
  m.frequency = sp.frequency;
  m.drum_mass = sp.mass;
  m.frame_mass = sp.frame_mass;
  m.frame_inertia = sp.frame_inertia;
  m.gravity = std::fabs(ec.gravity[ec.dim - 1]);
  m.per_width = ec.dim == 2 ? ec.thickness : 1.0;
  return m;
}

void Simulation::set_machine_intervals() {
  machine_every_ = series_every_;
  sample_every_ = 0;
  const RollerSpec& sp = roller_->spec();
  if (sp.shape != RollerSpec::Shape::drum || !(sp.frequency > 0.0) || !(sp.excitation_amplitude() > 0.0)) return;
  const double period_steps = 1.0 / (sp.frequency * scene_.engine.dt);
  machine_every_ = std::min(series_every_, std::max<long long>(1, static_cast<long long>(std::floor(period_steps / 20.0))));
  sample_every_ = std::max<long long>(1, static_cast<long long>(std::floor(period_steps / 40.0)));
}

// While the excitation is on: the step's drum state into the sample in progress; every sample_every_ steps (by
// step number, so that a resumed run samples the same steps) the sample's means into this pass's samples.
void Simulation::sample_drum() {
  const RollerRecord& r = roller_->record();
  if (!roller_->schedule(r.t - roller_t0_).vibrating) {
    drum_sum_ = DrumSample{};
    drum_sum_n_ = 0;
    return;
  }
  drum_sum_.t += r.t;
  drum_sum_.z += r.z;
  drum_sum_.a_drum += r.az;
  drum_sum_.a_frame += r.a_frame;
  drum_sum_.f_contact += r.f_contact_z;
  drum_sum_.excitation += r.excitation;
  ++drum_sum_n_;
  if (engine_->steps_done() % sample_every_ != 0) return;
  const double n = static_cast<double>(drum_sum_n_);
  drum_samples_.push_back({drum_sum_.t / n, drum_sum_.z / n, drum_sum_.a_drum / n, drum_sum_.a_frame / n, drum_sum_.f_contact / n, drum_sum_.excitation / n});
  drum_sum_ = DrumSample{};
  drum_sum_n_ = 0;
}

// One row of /series/passes when a pass (leg) ends: its works, the energy the bed dissipated, power; and a
// vibrating drum's readings over the pass (/series/readings).
void Simulation::pass_summary() {
  const RollerRecord& r = roller_->record();
  const double diss = engine_->energies().dissipated();
  const series::PassRow pass_row{pass_start_.pass, pass_start_.t, r.t, r.work_excitation - pass_start_.w_exc, r.work_drive - pass_start_.w_drive,
                                 r.work_gravity - pass_start_.w_grav, diss - pass_start_.dissipated, r.sinkage};
  emit("passes", [&](Row& w) { series::passes(w, pass_row); });
  // [layers] and [[measure]] at every pass's end (seed 001 Figs. 5-11, seed 003 Figs. 5-8 count in roundtrips), as
  // /series/pass_layers and /series/pass_regions: the pass that ended, then the columns of /series/layers, /regions
  measures_now([&](const std::string& name, auto&& columns) {
    const std::string pass_name = "pass_" + name;
    auto fill = [&](Row& w) {
      w.add("pass", "1", "index of the pass (leg) that ended", static_cast<double>(pass_start_.pass));
      columns(w);
    };
    if (out_ && pass_series_.insert(pass_name).second) declare_series(out_->h5(), pass_name, fill);
    emit(pass_name, fill);
  });
  if (sample_every_ > 0) {
    const PassReadings pr{pass_start_.pass, pass_start_.t, r.t, drum_readings(drum_samples_, drum_machine())};
    drum_samples_.clear();
    readings_.push_back(pr);
    emit("readings", [&](Row& w) { series::readings(w, scene_.engine.dim, pr); });
    if (!opt_.quiet && pr.readings.cycles > 0)
      fmt::print("{}pass {} readings over {} cycles: CMV {:.1f}, RMV {:.1f}, k_s {:.4g} MN/m{}, {}\n", isatty(fileno(stdout)) ? "\n" : "",
                 passes_done_ + 1, pr.readings.cycles, pr.readings.cmv, pr.readings.rmv, 1e-6 * pr.readings.k_s,
                 scene_.engine.dim == 2 ? " per m" : "", mode_name(pr.readings.mode));
  }
  ++passes_done_;
  pass_wall_.push_back(wall_seconds_now() - wall_start_);
  pass_start_ = {r.pass, r.t, r.work_excitation, r.work_drive, r.work_gravity, diss};
  if (!settlement_.layers.empty()) {
    append_settlement_row();
    if (out_) out_->h5().flush();
    if (!opt_.quiet) {
      const std::vector<double>& row = settlement_rows_.back();
      std::string line = fmt::format("pass {} done at t = {:.4f} s: settlement", passes_done_, r.t);
      for (std::size_t k = 0; k < scene_.settlement->depths.size(); ++k)
        line += fmt::format(" {:.2f} mm at {:g} mm", 1e3 * row[2 + k], 1e3 * scene_.settlement->depths[k]);
      fmt::print("{}{}\n", isatty(fileno(stdout)) ? "\n" : "", line);
    }
  }
}

void Simulation::declare_machine_series() {
  if (!out_) return;
  declare_series(out_->h5(), "passes", [&](Row& r) { series::passes(r, {}); });
  declare_series(out_->h5(), "machine", [&](Row& r) { series::machine(r, RollerRecord{}); });
  if (sample_every_ > 0) declare_series(out_->h5(), "readings", [&](Row& r) { series::readings(r, scene_.engine.dim, PassReadings{}); });
}

void Simulation::declare_settlement_series() {
  if (!out_) return;
  const SettlementSpec& sp = *scene_.settlement;
  declare_series(out_->h5(), "settlement", [&](Row& r) { series::settlement(r, sp, 0, 0, std::vector<double>(sp.depths.size(), 0.0)); });
  out_->h5().set_attr("/series/settlement", "top", settlement_.top);
  out_->h5().set_attr("/series/settlement", "top_units", "m");
}

// The settlement of every layer now, after passes_done_ passes: kept for the summary and written.
void Simulation::append_settlement_row() {
  const SettlementSpec& sp = *scene_.settlement;
  const std::vector<double> s = settlement_.now(*engine_);
  auto fill = [&](Row& r) { series::settlement(r, sp, passes_done_, engine_->time(), s); };
  settlement_rows_.push_back(row_values(fill));
  emit("settlement", fill);
}

// The roller on the prepared bed, its settlement layers and its series.
void Simulation::place_roller() {
  const EngineConfig& ec = engine_->config();
  roller_ = std::make_unique<Roller>(*scene_.roller, ec.dim, std::fabs(ec.gravity[ec.dim - 1]));
  try {
    roller_->place(*engine_, scene_.path);
  } catch (const std::runtime_error& e) {
    throw SceneError(e.what());
  }
  if (scene_.settlement) {
    settlement_.place(*engine_, *scene_.settlement, scene_.path);
    declare_settlement_series();
    append_settlement_row();
  }
  machine_start_ = roller_->record();
  pass_start_ = {0, engine_->time(), 0, 0, 0, engine_->energies().dissipated()};
  roller_t0_ = engine_->time();
  set_machine_intervals();
  declare_machine_series();
}

}  // namespace rd
