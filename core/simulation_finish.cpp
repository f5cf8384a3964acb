// The end of a run (Simulation::finish): its summary, seed 000's relative settlement ratio, the fragments and
// Marsal's breakage ratio of a run with bonds, the last snapshot and the output closed.
#include <cmath>

#include "core/grain_mesh.hpp"
#include "core/measurements.hpp"
#include "core/series.hpp"
#include "core/simulation.hpp"
#include "core/specimen.hpp"

namespace rd {

RunSummary Simulation::finish(RunSummary& sum, const std::string& status) {
  sum.steps = engine_->steps_done();
  sum.particles = engine_->num_particles();
  sum.contacts = engine_->count_contacts();
  sum.sim_time = engine_->time();
  sum.state_hash = engine_->state_hash();
  sum.energy = engine_->energies();
  sum.ledger = energy_ledger(false);
  sum.ledger_run = energy_ledger(true);
  sum.wall_seconds = wall_seconds_now() - wall_start_;
  sum.complete = !stopped_;
  sum.passes = passes_done_;
  sum.pass_wall_seconds = pass_wall_;
  sum.readings = readings_;
  if (run_wall_mark_ > 0.0) {  // the run phase was reached
    sum.run_steps = engine_->steps_done() - run_step_mark_;
    sum.run_wall_seconds = wall_seconds_now() - run_wall_mark_;
    sum.run_phases = phases_now() - run_mark_;
    const HostTraffic t = engine_->host_traffic();
    sum.run_traffic = {t.round_trips - run_traffic_mark_.round_trips, t.bytes - run_traffic_mark_.bytes};
  }
  if (scene_.settlement && !settlement_.layers.empty()) {
    sum.settlement_depths = scene_.settlement->depths;
    sum.settlement = settlement_.now(*engine_);
    for (const auto& row : settlement_rows_) {  // drop the time column
      std::vector<double> r = {row[0]};
      r.insert(r.end(), row.begin() + 2, row.end());
      sum.settlement_by_pass.push_back(r);
    }
  }
  if (!scene_.measures.empty()) {
    const std::vector<RegionStats> stats = measure_regions(*engine_, scene_.measures);
    auto fill = [&](Row& r) { series::regions(r, engine_->time(), scene_.engine.dim, scene_.measures, stats, engine_->num_bodies() > 0); };
    Row names(true);
    fill(names);
    const std::vector<double> values = row_values(fill);
    for (std::size_t k = 0; k < values.size(); ++k)
      if (names.columns()[k].name != "time") sum.regions.emplace_back(names.columns()[k].name, values[k]);
  }
  if (scene_.layers) {
    const LayerPorosity lp = layer_porosities(*engine_, *scene_.layers);
    sum.layer_top = lp.top;
    sum.layer_porosity = lp.porosity;
  }
  if (out_ && settlement_rows_.size() > 1) {
    // seed 000 eq. 10: eta_i = (u_final - u_i) / u_final per layer, now that u_final is known
    const SettlementSpec& sp = *scene_.settlement;
    declare_series(out_->h5(), "relative_settlement", [&](Row& r) { series::relative_settlement(r, sp, 0, std::vector<double>(sp.depths.size())); });
    const std::vector<double>& last = settlement_rows_.back();
    for (const auto& row : settlement_rows_) {
      std::vector<double> ratio;
      for (std::size_t k = 2; k < row.size(); ++k) ratio.push_back(last[k] != 0.0 ? (last[k] - row[k]) / last[k] : 0.0);
      append_row(out_->h5(), "relative_settlement", [&](Row& r) { series::relative_settlement(r, sp, row[0], ratio); });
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
  if (const BondSnapshot bonds = engine_->bond_snapshot(); bonds.n > 0) {  // issue 16: the fragments and Marsal's B_g
    const HostSnapshot hs = engine_->snapshot();
    const std::vector<FragmentSize> before = fragment_sizes(hs, bonds, true), after = fragment_sizes(hs, bonds);
    sum.grains = static_cast<long long>(before.size());
    sum.fragments = static_cast<long long>(after.size());
    sum.bonds = bonds.n;
    for (int st : bonds.state) sum.bonds_broken += st != kBondIntact;
    auto bg = [&](bool feret) {
      std::vector<double> sb, mb, sa, ma;
      for (const auto& f : before) sb.push_back(feret ? f.feret_min : f.d_area), mb.push_back(f.mass);
      for (const auto& f : after) sa.push_back(feret ? f.feret_min : f.d_area), ma.push_back(f.mass);
      return marsal_breakage(kRockfillSieves, sb, mb, sa, ma);
    };
    sum.breakage_ratio = bg(true);
    sum.breakage_ratio_area = bg(false);
    if (out_) {
      auto& h5 = out_->h5();
      declare_series(h5, "fragments", [&](Row& r) { series::fragment(r, 0, before[0]); });
      for (const auto& f : before) append_row(h5, "fragments", [&](Row& r) { series::fragment(r, 0, f); });
      for (const auto& f : after) append_row(h5, "fragments", [&](Row& r) { series::fragment(r, 1, f); });
      h5.set_attr("/series/fragments", "breakage_ratio", sum.breakage_ratio);
      h5.set_attr("/series/fragments", "breakage_ratio_area", sum.breakage_ratio_area);
      h5.set_attr("/series/fragments", "breakage_ratio_units", "%");
      h5.set_attr("/series/fragments", "sieves", "800, 400, 200, 100, 60, 40, 20, 10, 5 mm and the pan (kRockfillSieves)");
    }
  }
  if (out_) {
    if (snapshot_every_ == 0 || engine_->steps_done() % snapshot_every_ != 0) snapshot();
    record("run");
    out_->close(status, sum.wall_seconds);
    sum.h5_path = out_->h5_path();
    sum.xdmf_path = out_->xdmf_path();
  }
  return sum;
}

}  // namespace rd
