// `rollerdem reproduce seedNNN`: a seed study's cases as its paper ran them, each a sweep (apps/sweep.hpp) over the
// case's axes and the beds (scene.seed), then scripts/reproduce.py draws the paper's figures and writes REPORT.md,
// rollerdem's numbers beside the paper's, and checks the trends the CI variants must show.
//
// Layout of the output folder OUT/seedNNN[-ci]/:
//   reproduce.json          what ran: seed, mode, beds, each study's scene, axes, folder, exit status and wall time
//   <study>/                the study's sweep folder (summary.csv, cases/<hash>/ with each case's HDF5 output)
//   *.png                   the paper's figures, as their captions describe them
//   REPORT.md, trends.csv   the tables beside the paper's, the trends and whether they hold
#pragma once
#include <string>
#include <vector>

namespace rd::app {

struct ReproduceOptions {
  std::string seed;  // seed000 .. seed004
  bool ci = false;   // the CI-sized variant (the trends; the paper's numbers need the full cases)
  int beds = 0;      // random beds per setting (0: the plan's: 3 where a case is cheap, else 1)
  int jobs = 1;      // cases at once
  int threads = 0;   // OpenMP threads per case (0: cores / jobs)
  std::string out_dir = "out";
  double max_hours = 0.0;           // per case, its run phase (0: no limit); a rerun resumes from checkpoints
  double checkpoint_minutes = 0.0;  // periodic checkpoints of each case (0: the plan's: 10 for full cases, none in CI)
  int passes = 0;                   // seed 004: passes instead of the paper's 40
  std::string scenes_dir;           // the shipped scenes (apps/scenes)
};

std::vector<std::string> reproduce_seeds();
// 0: every case complete and every trend holds; 3: a trend does not hold; 4: a case stopped at max_hours (rerun
// to resume); 1: a case failed. Throws SceneError for bad input.
int run_reproduce(const ReproduceOptions& opt);

}  // namespace rd::app
