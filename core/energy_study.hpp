// `rollerdem verify energy`: a scene's energy balance at several time steps and over an ensemble of beds, to
// tell the integrator's error (it converges with the time step, as dt^p) from a bookkeeping error (it does
// not), and to show that the balance holds for every member of an ensemble, not only for one realization.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/energy_ledger.hpp"
#include "core/scene.hpp"

namespace rd {

// One member of the ensemble: a bed (its seed) and a perturbation k: the machine's mass (with a roller) or
// gravity (without) scaled by 1 + k 1e-12. The same physics to twelve digits and, the motion being chaotic,
// another realization (what a change of summation order gives).
struct EnergyStudyMember {
  std::uint64_t seed = 1;
  int perturbation = 0;
};

struct EnergyStudyRun {
  double dt_scale = 1, dt = 0;
  EnergyStudyMember member;
  std::string failed;  // why the run stopped (then not in the statistics)
  EnergyLedger whole, run;  // since generation; over the run phase
  double wall_seconds = 0;
};

struct EnergyStudyLevel {  // one time step over the ensemble
  double dt_scale = 1, dt = 0;
  int members = 0, failed = 0;
  double mean_error = 0, sd_error = 0;        // run phase (whole run without a machine... see energy_study.cpp), J
  double mean_relative = 0, max_abs_relative = 0;
  double order = 0;  // observed order against the previous (larger) step: log(|e_prev| / |e|) / log(dt_prev / dt); 0 for the first
};

// Runs the scene for every time-step scale (of run.dt, or of run.safety for an automatic step) and member
// (scene.seed: ignored by a scene that loads a packing file). With a roller, each seed's bed is deposited once,
// at the scene's own step, and every run starts from it: the study judges the run phase, the same bed for
// every step and perturbation. No output files (the prepared beds go to the system's temporary folder). A member
// that fails (a bed that does not settle, an unstable run) is reported in its row and left out of the statistics.
// out_dir not empty: each run writes its output to out_dir/dt<scale>_seed<seed>_p<perturbation>/.
std::vector<EnergyStudyRun> energy_study(const Scene& base, const std::vector<double>& dt_scales, const std::vector<EnergyStudyMember>& members,
                                         const std::string& kernel, bool quiet, const std::string& out_dir = "");
// The ensemble statistics per time step, of the ledger the study judges: the run phase's with a machine (the
// deposition before it has none), the whole run's otherwise.
std::vector<EnergyStudyLevel> energy_levels(const std::vector<EnergyStudyRun>& runs);
const EnergyLedger& judged_ledger(const EnergyStudyRun& r);

}  // namespace rd
