// `rollerdem verify stability`: the real critical time step of each contact law, damping, rotation setting and
// dimension, found by bisection and set beside the estimate's hard limit (core/timestep.hpp). Over 100 periods of
// the fastest contact mode (the second 100 of a run of 200: the first holds the start's transient) a step is
// accurate when the energy balance (energy held + booked dissipation - work put in) grows by at most 1 % of the
// system's energy, and unstable when the run stops on a blow-up or the balance grows by the system's whole energy:
// the bisection finds the unstable step, since the 1 % growth of a chaotic bed or of the integrator's bounded
// energy error near the limit is not monotonic in the step. Three scenarios: a
// single pair in lasting contact, a dense bed at rest, a drum resting on a bed; and stress cases the
// verification issue names (repeated impacts, at 10 m/s with large Hertz overlaps among them; radius ratio 25).
#pragma once
#include <string>
#include <vector>

namespace rd {

struct StabilityRow {
  std::string name;      // unique, short: "pair 3D hertz rot beta0.3"
  std::string scenario;  // "pair", "impact", "bed", "drum"
  int dim = 2;
  std::string law;       // "linear", "hertz"
  bool rotation = true;
  double beta = 0.0;     // normal and shear damping ratio
  std::string note;      // what the row stresses beyond its scenario
  std::string text;      // the scene (TOML); its run time is set from the hard limit
  double energy0 = 0.0;  // J: the pair's initial energy (the scale of its balance); beds: their stored elastic energy
};

// Every row of the table, in a fixed order.
std::vector<StabilityRow> stability_rows();

struct StabilityProbe {
  bool stable = false;    // no blow-up, and the balance grew by less than the system's energy
  bool accurate = false;  // stable, and the balance grew by at most 1 % of the system's energy
  double drift = 0.0;     // |balance change| / energy scale over the probe's second half
  std::string why;        // not accurate: the growth or the run's diagnosis
};

struct StabilityResult {
  StabilityRow row;
  double hard_limit = 0, bed_limit = 0, recommended = 0;  // s, the estimate's
  std::string limiting;                                    // the estimate's limiting pair and mode
  StabilityProbe at_limit;                                 // a run at the dense-bed limit (the largest step a scene may set)
  double auto_dt = 0;                                      // s: run.dt = "auto" at the default run.safety
  StabilityProbe at_auto;                                  // a run at it
  double stable_dt = 0, unstable_dt = 0;   // s: the bisection's bracket (0: none found in [1/16, 4] x the hard limit)
  std::string error;                       // the row could not be run (a bed that did not settle)
};

// One row: its bed prepared once (bed and drum scenarios), probes at the automatic step and at the dense-bed limit, then `iterations` bisection
// steps on a log scale between 1/16 and 4 times the hard limit (iterations 0: the probe at the limit only).
// unstable_growth: the balance's growth over the second half (of the energy scale) that counts as unstable besides
// a blow-up; 1: the system's whole energy (the table's), 0.01: the 1 % criterion itself.
StabilityResult stability_row(const StabilityRow& row, int iterations, double unstable_growth = 1.0);

// The table as Markdown and CSV.
std::string stability_markdown(const std::vector<StabilityResult>& results);
std::string stability_csv(const std::vector<StabilityResult>& results);

}  // namespace rd
