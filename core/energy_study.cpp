#include "core/energy_study.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <unistd.h>

#include "core/simulation.hpp"

namespace rd {

std::vector<EnergyStudyRun> energy_study(const Scene& base, const std::vector<double>& dt_scales, const std::vector<EnergyStudyMember>& members,
                                         const std::string& kernel, bool quiet, const std::string& out_dir) {
  const bool prepare = base.roller && base.deposition.enabled && !base.packing;
  std::map<std::uint64_t, std::string> beds, bed_failed;  // seed -> prepared state file, or why it failed
  if (prepare)
    for (const EnergyStudyMember& mb : members) {
      if (beds.count(mb.seed) || bed_failed.count(mb.seed)) continue;
      Scene scene = base;
      scene.engine.seed = mb.seed;
      RunOptions o;
      o.quiet = true;
      o.write_output = false;
      o.kernel = kernel;
      o.prepare_only = true;
      o.save_prepared = (std::filesystem::temp_directory_path() / fmt::format("rollerdem_energy_{}_{}.state", ::getpid(), mb.seed)).string();
      try {
        Simulation(scene, o).run();
        beds[mb.seed] = o.save_prepared;
      } catch (const std::runtime_error& e) {
        bed_failed[mb.seed] = e.what();
      }
    }
  std::vector<EnergyStudyRun> out;
  for (double s : dt_scales)
    for (const EnergyStudyMember& mb : members) {
      Scene scene = base;
      if (scene.dt_auto) scene.dt_safety *= s;
      else scene.dt_fixed *= s;
      scene.engine.seed = mb.seed;
      const double perturb = 1.0 + 1e-12 * mb.perturbation;
      if (scene.roller) scene.roller->mass *= perturb;
      else
        for (double& g : scene.engine.gravity) g *= perturb;
      RunOptions o;
      o.quiet = true;
      o.write_output = false;
      o.kernel = kernel;
      if (prepare && beds.count(mb.seed)) o.load_prepared = beds[mb.seed];
      if (!out_dir.empty()) {
        o.write_output = true;
        o.out_dir = fmt::format("{}/dt{:g}_seed{}_p{}", out_dir, s, mb.seed, mb.perturbation);
      }
      EnergyStudyRun r;
      r.dt_scale = s;
      r.member = mb;
      const auto t0 = std::chrono::steady_clock::now();
      try {
        if (bed_failed.count(mb.seed)) throw std::runtime_error(bed_failed[mb.seed]);
        Simulation sim(scene, o);
        r.dt = sim.dt();
        const RunSummary sum = sim.run();
        r.whole = sum.ledger;
        r.run = sum.ledger_run;
      } catch (const std::runtime_error& e) {  // SimulationError, SceneError: this member only
        r.failed = e.what();
      }
      r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!quiet) {
        if (r.failed.empty())
          fmt::print("  dt x {:g} ({:.4g} s), seed {}, perturbation {}: error {:+.4g} J ({:+.3f} %) in {:.1f} s\n", s, r.dt, mb.seed, mb.perturbation,
                     judged_ledger(r).error(), 100 * judged_ledger(r).relative_error(), r.wall_seconds);
        else
          fmt::print("  dt x {:g}, seed {}, perturbation {}: FAILED: {}\n", s, mb.seed, mb.perturbation, r.failed);
        std::fflush(stdout);
      }
      out.push_back(r);
    }
  for (const auto& [seed, file] : beds) std::filesystem::remove(file);
  return out;
}

const EnergyLedger& judged_ledger(const EnergyStudyRun& r) { return r.run.has_machine ? r.run : r.whole; }

std::vector<EnergyStudyLevel> energy_levels(const std::vector<EnergyStudyRun>& runs) {
  std::vector<EnergyStudyLevel> levels;
  for (const EnergyStudyRun& r : runs) {
    if (levels.empty() || levels.back().dt_scale != r.dt_scale) levels.push_back({r.dt_scale, r.dt});
    EnergyStudyLevel& l = levels.back();
    if (!r.failed.empty()) {
      ++l.failed;
      continue;
    }
    const EnergyLedger& g = judged_ledger(r);
    ++l.members;
    l.mean_error += g.error();
    l.sd_error += g.error() * g.error();
    l.mean_relative += g.relative_error();
    l.max_abs_relative = std::max(l.max_abs_relative, std::fabs(g.relative_error()));
  }
  for (std::size_t k = 0; k < levels.size(); ++k) {
    EnergyStudyLevel& l = levels[k];
    const double n = l.members;
    if (n == 0) continue;
    l.mean_error /= n;
    l.mean_relative /= n;
    l.sd_error = n > 1 ? std::sqrt(std::max(0.0, (l.sd_error - n * l.mean_error * l.mean_error) / (n - 1))) : 0.0;
    if (k > 0 && l.mean_error != 0.0 && levels[k - 1].dt != l.dt)
      l.order = std::log(std::fabs(levels[k - 1].mean_error / l.mean_error)) / std::log(levels[k - 1].dt / l.dt);
  }
  return levels;
}

}  // namespace rd
