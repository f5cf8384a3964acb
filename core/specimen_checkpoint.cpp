// Preparation checkpoints (core/specimen.hpp PreparationCheckpoint): the state of a multi-stage preparation after
// each stage that settled, so that a preparation of hours (seed 004's five tamped layers of 42,000 spheres) can be
// stopped and go on from its last settled stage, bitwise as if it had not stopped.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "core/io/state_file.hpp"
#include "core/simulation.hpp"
#include "core/specimen.hpp"
#include "core/specimen_detail.hpp"
#include "rollerdem_version.hpp"

namespace rd::specimen_detail {

namespace {

constexpr double kPreparationMarker = 2.0;  // SavedState values["stage"]: 1 a run's checkpoint, 2 a preparation's
constexpr std::size_t kTampingNumbers = 11, kPlacementNumbers = 7;

}  // namespace

bool is_preparation_checkpoint(const io::SavedState& st) {
  const auto it = st.values.find("stage");
  return it != st.values.end() && it->second == kPreparationMarker;
}

void write_stage_checkpoint(const PreparationCheckpoint& ck, const Scene& s, int stage, const PreparedSpecimen& out, IEngine& settled_stage,
                            double wall_seconds) {
  io::SavedState st;
  st.program_version = ROLLERDEM_VERSION;
  st.git_revision = ROLLERDEM_GIT_REVISION;
  st.specimen_hash = ck.specimen;
  st.values = {{"stage", kPreparationMarker},
               {"preparation_stage", static_cast<double>(stage)},
               {"dt", s.engine.dt},
               {"step_changed", out.step_changed ? 1.0 : 0.0},
               {"polygon_step_limit", std::isfinite(out.polygon_step_limit) ? out.polygon_step_limit : -1.0},
               {"wall_seconds", wall_seconds}};
  st.arrays["stage_settle_time"] = out.stage_settle_time;
  std::vector<double>& tp = st.arrays["tampings"];
  for (const TampingReport& t : out.tampings)
    tp.insert(tp.end(), {static_cast<double>(t.stage), static_cast<double>(t.strokes), t.top_before, t.top_after, t.bed_height, t.min_peak_pressure,
                         t.max_peak_pressure, t.max_inertial_number, t.porosity_before, t.porosity, t.time});
  std::vector<double>& pl = st.arrays["placements"];
  for (const PlacementReport& r : out.placements) {
    double block = -1;
    for (std::size_t k = 0; k < s.prep.size(); ++k)
      if (s.prep[k].name == r.block) block = static_cast<double>(k);
    pl.insert(pl.end(), {block, static_cast<double>(r.stage), static_cast<double>(r.particles), r.solid_fraction, r.max_overlap,
                         static_cast<double>(r.cycles), r.dt});
  }
  st.engine = settled_stage.save_state();
  io::write_state_file(ck.file, st);
  if (!ck.quiet) fmt::print("preparation checkpoint after stage {} written to {}\n", stage, ck.file);
}

int read_stage_checkpoint(const PreparationCheckpoint& ck, Scene& s, int nstages, PreparedSpecimen& out, EngineState& state, double& wall_seconds) {
  if (ck.file.empty() || !std::filesystem::exists(ck.file)) return -1;
  auto skip = [&](const std::string& why) {
    if (!ck.quiet) fmt::print("note: the preparation checkpoint {} is not used ({}): preparing from the first stage\n", ck.file, why);
    return -1;
  };
  io::SavedState st;
  try {
    st = io::read_state_file(ck.file);
  } catch (const std::runtime_error& e) {
    return skip(e.what());
  }
  if (!is_preparation_checkpoint(st)) return skip("not a preparation checkpoint");
  if (st.layout != io::kStateLayout) return skip(fmt::format("state layout {}, this build reads {}", st.layout, io::kStateLayout));
  if (st.specimen_hash != ck.specimen) return skip(fmt::format("saved for specimen {}, this scene's is {}", st.specimen_hash, ck.specimen));
  const auto value = [&](const char* name, double lo, double hi) {
    const auto it = st.values.find(name);
    if (it == st.values.end() || !(it->second >= lo && it->second <= hi))
      throw SimulationError(fmt::format("{}: the preparation checkpoint's value '{}' is {}, outside [{:g}, {:g}]", ck.file, name,
                                        it == st.values.end() ? std::string("missing") : fmt::format("{}", it->second), lo, hi));
    return it->second;
  };
  const auto array = [&](const char* name, std::size_t per) -> const std::vector<double>& {
    const auto it = st.arrays.find(name);
    if (it == st.arrays.end() || it->second.size() % per != 0)
      throw SimulationError(fmt::format("{}: the preparation checkpoint's array '{}' is missing or not a multiple of {} numbers", ck.file, name, per));
    return it->second;
  };
  const int stage = static_cast<int>(value("preparation_stage", 0, nstages - 1));
  if (st.git_revision != ROLLERDEM_GIT_REVISION && !ck.quiet)
    fmt::print("note: {} was written by rollerdem {} ({}); this build ({} {}) goes on from it (only the build that wrote it continues bitwise)\n",
               ck.file, st.program_version, st.git_revision, ROLLERDEM_VERSION, ROLLERDEM_GIT_REVISION);
  s.engine.dt = value("dt", 0.0, 1.0);
  out.step_changed = value("step_changed", 0, 1) != 0.0;
  const double limit = value("polygon_step_limit", -1.0, 1.0);
  out.polygon_step_limit = limit < 0 ? std::numeric_limits<double>::infinity() : limit;
  wall_seconds = value("wall_seconds", 0.0, 1e12);
  out.stage_settle_time = array("stage_settle_time", 1);
  const std::vector<double>& tp = array("tampings", kTampingNumbers);
  for (std::size_t k = 0; k < tp.size(); k += kTampingNumbers) {
    const double* t = &tp[k];
    out.tampings.push_back({static_cast<int>(t[0]), static_cast<int>(t[1]), t[2], t[3], t[4], t[5], t[6], t[7], t[8], t[9], t[10]});
  }
  const std::vector<double>& pl = array("placements", kPlacementNumbers);
  for (std::size_t k = 0; k < pl.size(); k += kPlacementNumbers) {
    const double* p = &pl[k];
    const long long block = static_cast<long long>(p[0]);
    PlacementReport r;
    r.block = block >= 0 && block < static_cast<long long>(s.prep.size()) ? s.prep[static_cast<std::size_t>(block)].name : std::string("?");
    r.stage = static_cast<int>(p[1]);
    r.particles = static_cast<long long>(p[2]);
    r.solid_fraction = p[3], r.max_overlap = p[4], r.cycles = static_cast<long long>(p[5]), r.dt = p[6];
    out.placements.push_back(r);
  }
  state = std::move(st.engine);
  if (!ck.quiet) fmt::print("preparation: stages 0-{} of {} from the checkpoint {}\n", stage, nstages, ck.file);
  return stage;
}

}  // namespace rd::specimen_detail
