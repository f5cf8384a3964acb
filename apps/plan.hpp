// `rollerdem plan`: the error-budget planner. Short pilot ensembles of a scene, one per setting that trades accuracy
// for time (time-step fraction, stiffness scaling with its step, drum-contact stiffness, pair precision), each judged
// against a reference ensemble (half the scene's step) on one summary quantity: a setting is accepted when the
// standard error of its difference from the reference is below T/3 and |difference| + 2 standard errors < T.
// Ensembles grow (members doubled, up to a cap) until each setting is settled. Every ensemble is a `rollerdem
// sweep` over scene.seed (different beds), so a rerun skips the members already run.
//
// Output folder: settings/<slug>.toml (each setting's scene), runs/<slug>/ (its sweep), plan.csv, plan.md and
// plan.png (run time against error, the accepted settings' Pareto front; scripts/plot.py --plan).
#pragma once
#include <string>
#include <vector>

namespace rd::app {

struct PlanOptions {
  std::string scene, quantity, out_dir = "out/plan";
  double tolerance = 0;    // in the quantity's units, or a fraction of the reference mean when relative
  bool relative = false;   // --tolerance given as N%
  int members = 4;         // first ensemble size (at least 4)
  int max_members = 16;    // the cap when a setting is not yet settled
  int jobs = 1, threads = 0;
  std::vector<std::string> only;  // setting families: dt, stiffness, drum, float (empty: all that apply)
  std::string float_program;      // a -DROLLERDEM_PAIR_PRECISION=float build's rollerdem (the "float" setting)
  bool plot = true;
};

// The verdict on one setting's ensemble against the reference's (values of the quantity, one per member).
struct Judgement {
  double mean = 0, difference = 0, std_error = 0;  // mean of the setting; mean - reference mean; SE of that difference
  bool settled = false;   // SE < T/3, or the setting lies outside the tolerance beyond 2 SE
  bool accepted = false;  // SE < T/3 and |difference| + 2 SE < T
  std::string verdict;    // "accepted", "rejected" or "undecided"
};
// Unpaired: SE^2 = s_a^2 / n_a + s_r^2 / n_r with the sample variances (n - 1). Needs at least 2 members each.
Judgement judge(const std::vector<double>& setting, const std::vector<double>& reference, double tolerance);

// Parses "0.002" or "5%" (relative to the reference mean). Throws SceneError.
void parse_tolerance(const std::string& text, PlanOptions& opt);

// Returns 0 when the plan ran (whatever it accepted), 1 when a pilot failed; SceneError for bad input.
int run_plan(const PlanOptions& opt);

}  // namespace rd::app
