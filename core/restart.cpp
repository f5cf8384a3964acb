// Restarts during the run phase: a checkpoint holds the engine's state, the machine's, and the run values
// listed once in visit_run_values(), which both the writer and the reader walk. A resumed run ends bitwise
// identical to the uninterrupted one.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "core/simulation.hpp"
#include "rollerdem_version.hpp"

namespace rd {

// Every scalar of the run's own state that a resumed run needs, by name (ints travel as doubles).
template <class Fn> void Simulation::visit_run_values(Fn&& fn) {
  visit_ledger_fields(energy_start_, [&](const char* name, double& v) { fn((std::string("energy_start.") + name).c_str(), v); });
  visit_ledger_fields(energy_run_, [&](const char* name, double& v) { fn((std::string("energy_run.") + name).c_str(), v); });
  visit_ledger_fields(machine_start_, [&](const char* name, double& v) { fn((std::string("machine_start.") + name).c_str(), v); });
  fn("roller_t0", roller_t0_);
  fn("passes_done", passes_done_);
  fn("settlement_top", settlement_.top);
  fn("pass_start.pass", pass_start_.pass);
  fn("pass_start.t", pass_start_.t);
  fn("pass_start.w_exc", pass_start_.w_exc);
  fn("pass_start.w_drive", pass_start_.w_drive);
  fn("pass_start.w_grav", pass_start_.w_grav);
  fn("pass_start.dissipated", pass_start_.dissipated);
}

std::vector<std::pair<long long, std::string>> numbered_checkpoints(const std::string& base) {
  namespace fs = std::filesystem;
  std::vector<std::pair<long long, std::string>> out;
  const fs::path b(base);
  const fs::path dir = b.has_parent_path() ? b.parent_path() : fs::path(".");
  const std::string stem = b.filename().string() + ".";
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(dir, ec)) {
    const std::string name = f.path().filename().string();
    if (name.size() <= stem.size() || name.compare(0, stem.size(), stem) != 0) continue;
    const std::string num = name.substr(stem.size());
    if (num.find_first_not_of("0123456789") != std::string::npos || num.size() > 12) continue;
    out.emplace_back(std::stoll(num), f.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string latest_checkpoint(const std::string& base) {
  const auto all = numbered_checkpoints(base);
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    try {
      (void)io::read_state_file(it->second);
      return it->second;
    } catch (const std::runtime_error&) {
      // damaged: try the one before
    }
  }
  return {};
}

void Simulation::periodic_checkpoint(long long target) {
  write_checkpoint(target, fmt::format("{}.{}", opt_.checkpoint_file, ++checkpoint_index_));
  const auto all = numbered_checkpoints(opt_.checkpoint_file);
  for (std::size_t k = 0; k + static_cast<std::size_t>(std::max(1, opt_.checkpoint_keep)) < all.size(); ++k) std::remove(all[k].second.c_str());
}

void Simulation::write_checkpoint(long long target, const std::string& path) {
  io::SavedState st;
  st.program_version = ROLLERDEM_VERSION;
  st.git_revision = ROLLERDEM_GIT_REVISION;
  st.specimen_hash = scene_hash();  // the whole scene: a run, not a specimen
  st.values = {{"stage", 1.0}, {"target_step", static_cast<double>(target)}};
  visit_run_values([&](const char* name, auto& v) { st.values[name] = static_cast<double>(v); });
  if (roller_) {
    st.arrays["roller"] = roller_->state();
    std::vector<double>& ds = st.arrays["drum_samples"];
    for (const DrumSample& d : drum_samples_) ds.insert(ds.end(), {d.t, d.z, d.a_drum, d.a_frame, d.f_contact, d.excitation});
    st.arrays["drum_sum"] = {drum_sum_.t, drum_sum_.z, drum_sum_.a_drum, drum_sum_.a_frame, drum_sum_.f_contact, drum_sum_.excitation,
                             static_cast<double>(drum_sum_n_)};
  }
  st.arrays["wall_motions"] = motions_.saved();
  std::vector<double>& boxes = st.arrays["settlement_layers"];
  for (const Box& b : settlement_.layers) {
    boxes.insert(boxes.end(), b.lo.begin(), b.lo.end());
    boxes.insert(boxes.end(), b.hi.begin(), b.hi.end());
  }
  std::vector<double>& rows = st.arrays["settlement_rows"];
  for (const auto& r : settlement_rows_) rows.insert(rows.end(), r.begin(), r.end());
  st.values["settlement_row_length"] = settlement_rows_.empty() ? 0.0 : static_cast<double>(settlement_rows_[0].size());
  st.engine = engine_->save_state();
  io::write_state_file(path, st);
  if (!opt_.quiet) fmt::print("{}checkpoint at t = {:.6g} s written to {}\n", isatty(fileno(stdout)) ? "\n" : "", engine_->time(), path);
}

// The run state of a checkpoint (the engine's, reference positions included, came with its state); returns the
// step the interrupted run was heading for.
long long Simulation::resume_from(const io::SavedState& saved) {
  const auto& v = saved.values;
  // a checkpoint with a valid checksum may still hold values no run wrote: every one used here is finite and in
  // range before it is converted (an int from NaN or 1e300 is undefined)
  auto value = [&](const std::string& name, double lo, double hi) {
    const auto it = v.find(name);
    if (it == v.end()) throw std::runtime_error(fmt::format("checkpoint: the run value '{}' is missing", name));
    if (!(it->second >= lo && it->second <= hi))
      throw std::runtime_error(fmt::format("checkpoint: the run value '{}' is {}, outside [{:g}, {:g}]", name, it->second, lo, hi));
    return it->second;
  };
  visit_run_values([&](const char* name, auto& x) { x = static_cast<std::remove_reference_t<decltype(x)>>(value(name, -1e15, 1e15)); });
  auto array = [&](const std::string& name) -> const std::vector<double>& {
    const auto it = saved.arrays.find(name);
    if (it == saved.arrays.end()) throw std::runtime_error(fmt::format("checkpoint: the array '{}' is missing", name));
    return it->second;
  };
  const EngineConfig& ec = engine_->config();
  if (scene_.roller) {
    roller_ = std::make_unique<Roller>(*scene_.roller, ec.dim, std::fabs(ec.gravity[ec.dim - 1]));
    roller_->set_state(array("roller"), *engine_);
    set_machine_intervals();
    declare_machine_series();
    // the readings' samples of the pass in progress (DrumSample: 6 numbers each) and the sample being summed
    const std::vector<double>& ds = array("drum_samples");
    for (std::size_t k = 0; k + 6 <= ds.size(); k += 6) drum_samples_.push_back({ds[k], ds[k + 1], ds[k + 2], ds[k + 3], ds[k + 4], ds[k + 5]});
    const std::vector<double>& sum = array("drum_sum");
    if (sum.size() != 7 || !(sum[6] >= 0.0 && sum[6] < 1e12)) throw std::runtime_error(fmt::format("checkpoint: {} numbers for the drum sample in progress, expected 7", sum.size()));
    drum_sum_ = {sum[0], sum[1], sum[2], sum[3], sum[4], sum[5]};
    drum_sum_n_ = static_cast<long long>(sum[6]);
  }
  if (!scene_.wall_motions.empty()) {
    const std::vector<double>& m = array("wall_motions");  // 4 numbers per moving wall (WallMotions::saved)
    if (m.size() != 4 * scene_.wall_motions.size())
      throw std::runtime_error(fmt::format("checkpoint: {} numbers of wall motion state for the scene's {} moving walls", m.size(), scene_.wall_motions.size()));
    motions_.restore(m);
  }
  const std::vector<double>& boxes = array("settlement_layers");
  for (std::size_t k = 0; k + 6 <= boxes.size(); k += 6) {
    Box b;
    std::copy(boxes.begin() + k, boxes.begin() + k + 3, b.lo.begin());
    std::copy(boxes.begin() + k + 3, boxes.begin() + k + 6, b.hi.begin());
    settlement_.layers.push_back(b);
  }
  const auto len = static_cast<std::size_t>(value("settlement_row_length", 0.0, 1e6));
  const std::vector<double>& rows = array("settlement_rows");
  for (std::size_t k = 0; len > 0 && k + len <= rows.size(); k += len) settlement_rows_.emplace_back(rows.begin() + k, rows.begin() + k + len);
  if (scene_.settlement) declare_settlement_series();
  checkpointed_ = true;  // not again
  return static_cast<long long>(value("target_step", static_cast<double>(engine_->steps_done()), 1e15));
}

}  // namespace rd
