// rollerdem command-line program.
//   rollerdem run SCENE [--out DIR] [--threads N] [--kernel NAME] [--space NAME] [--no-output] [--quiet]
//   rollerdem check SCENE      validate a scene and print its time step estimates
//   rollerdem info             kernel menu and execution spaces of this build
//   rollerdem verify energy    a scene's energy balance at dt, dt/2, dt/4 over an ensemble of beds
//   rollerdem verify chung-ooi Chung & Ooi (2011)'s eight impact benchmarks, linear and Hertz-Mindlin, against analytic values
//   rollerdem verify two-dof   the roller (drum + frame) on a spring-dashpot soil against the Yoo-Selig 2-DOF solution
//   rollerdem reproduce seedNNN [--ci] [--beds N] [--jobs N] [--max-hours H] [--out DIR]   a seed's cases, figures, REPORT.md (apps/reproduce.hpp)
//   rollerdem calibrate SCENE [--out DIR] [--set KEY=VALUE]   biaxial / triaxial test of the scene's [calibration]
//   rollerdem plot RUN.h5 [--out DIR] [--sweep SUMMARY.csv]   PNG plots (scripts/plot.py)
//   rollerdem export RUN.h5 [--series a,b] [--snapshot N|last] [--out DIR]   series and a snapshot as CSV
//   rollerdem sweep SCENE --axis KEY=V1,V2 [--axis ...] | --preset NAME [--out DIR] [--jobs N]   sweeps (apps/sweep.hpp)
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include <unistd.h>

#include "core/calibration.hpp"
#include "core/chung_ooi.hpp"
#include "core/io/h5_export.hpp"
#include "core/io/h5_journal.hpp"
#include "core/io/xdmf.hpp"
#include "core/energy_study.hpp"
#include "core/stability_study.hpp"
#include "core/machine.hpp"
#include "core/runtime.hpp"
#include "core/scene.hpp"
#include "core/specimen.hpp"
#include "core/scene_checks.hpp"
#include "core/simulation.hpp"
#include "apps/mpi_world.hpp"
#include "apps/plan.hpp"
#include "apps/reproduce.hpp"
#include "apps/sweep.hpp"
#include "rollerdem_version.hpp"

namespace {

// Runs scripts/plot.py, or another script of scripts/ (its PNG list goes to stdout); returns its exit status.
int run_plot_script(const std::string& h5, const std::string& out, const std::string& sweep, const std::string& script = "plot.py") {
  const auto quote = rd::app::shell_quote;
  std::string cmd = rd::app::python() + " " + quote(std::string(ROLLERDEM_SCRIPTS_DIR) + "/" + script);
  if (!h5.empty()) cmd += " " + quote(h5);
  if (!out.empty()) cmd += " --out " + quote(out);
  if (!sweep.empty()) cmd += " --sweep " + quote(sweep);
  std::fflush(stdout);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) fmt::print(stderr, "error: plot: '{}' failed (Debian packages python3-h5py and python3-matplotlib needed)\n", cmd);
  return rc == 0 ? 0 : 1;
}

// The stability table: every row (or those whose name contains `only`), its critical step by bisection.
int verify_stability(const std::string& out_dir, const std::string& only, const std::string& skip, int iterations, double unstable_growth) {
  std::vector<rd::StabilityResult> results;
  bool accepts_unstable = false;
  for (const rd::StabilityRow& row : rd::stability_rows()) {
    if (!only.empty() && row.name.find(only) == std::string::npos) continue;
    if (!skip.empty() && row.name.find(skip) != std::string::npos) continue;
    const rd::StabilityResult r = rd::stability_row(row, iterations, unstable_growth);
    // impacts: an accuracy limit below the dense-bed one (each impact resolved in a few steps there); the
    // automatic step must hold for them too
    const bool failed = !r.at_limit.stable || (row.scenario != "impact" && !r.at_auto.accurate);
    accepts_unstable = accepts_unstable || (r.error.empty() && failed);
    auto verdict = [](const rd::StabilityProbe& p) {
      return !p.stable ? "UNSTABLE (" + p.why + ")" : fmt::format("{}, growth {:.2g} %", p.accurate ? "accurate" : "stable", 100 * p.drift);
    };
    fmt::print("{:<40} hard limit {:.4g} s, dense-bed limit {:.4g} s: {}; automatic step {:.4g} s: {}; critical {}\n", row.name, r.hard_limit,
               r.bed_limit, !r.error.empty() && r.stable_dt == 0 ? r.error : verdict(r.at_limit), r.auto_dt, verdict(r.at_auto),
               r.stable_dt > 0 ? fmt::format("{:.4g} .. {:.4g} s ({:.3f} x the limit)", r.stable_dt, r.unstable_dt,
                                             std::sqrt(r.stable_dt * r.unstable_dt) / r.hard_limit)
                               : std::string("-"));
    std::fflush(stdout);
    results.push_back(r);
  }
  if (results.empty()) {
    fmt::print(stderr, "error: verify stability: no row left (--only '{}', --skip '{}')\n", only, skip);
    return 2;
  }
  std::filesystem::create_directories(out_dir);
  const std::string md = out_dir + "/stability.md", csv = out_dir + "/stability.csv";
  std::ofstream(md) << rd::stability_markdown(results);
  std::ofstream(csv) << rd::stability_csv(results);
  fmt::print("table: {} and {}\n", md, csv);
  if (accepts_unstable) fmt::print("failed: a row unstable at the dense-bed limit, or a lasting contact above 1 % growth at the automatic step\n");
  return accepts_unstable ? 1 : 0;
}

// Chung & Ooi's tests: chung_ooi.csv, chung_ooi.md and the plots; exit 1 if an asserted row is out of tolerance.
int verify_chung_ooi(const std::string& out_dir, const std::string& only, bool quick, bool plot) {
  if (!only.empty() && (only.size() != 1 || only[0] < '1' || only[0] > '8')) {
    fmt::print(stderr, "error: verify chung-ooi: --only {}: allowed a test number 1 to 8\n", only);
    return 2;
  }
  rd::ChungOoiOptions o;
  o.only = only;
  o.quick = quick;
  o.progress = true;
  const std::vector<rd::ChungOoiRow> rows = rd::run_chung_ooi(o);
  std::filesystem::create_directories(out_dir);
  const std::string md = out_dir + "/chung_ooi.md", csv = out_dir + "/chung_ooi.csv";
  std::ofstream(md) << rd::chung_ooi_markdown(rows);
  std::ofstream(csv) << rd::chung_ooi_csv(rows);
  int asserted = 0, failed = 0;
  for (const auto& r : rows) {
    if (!r.asserted()) continue;
    ++asserted;
    if (r.ok()) continue;
    ++failed;
    fmt::print("FAILED: test {} {} {}D {} {} {:g}: {} {:.6g} against {:.6g}\n", r.test, r.law, r.dim, r.setting, r.x_name, r.x, r.quantity, r.measured,
               r.reference);
  }
  fmt::print("{} of {} asserted rows within tolerance; table {} and {}\n", asserted - failed, asserted, md, csv);
  const int plot_rc = plot ? run_plot_script(csv, out_dir, "", "plot_chung_ooi.py") : 0;
  return failed > 0 ? 1 : plot_rc;
}

int verify_energy(const std::string& path, const std::vector<double>& scales, const std::vector<std::uint64_t>& seeds, int per_seed,
                  const std::string& kernel, const std::string& out_dir) {
  if (scales.empty() || seeds.empty()) {
    fmt::print(stderr, "error: verify energy: give at least one --dt-scales factor and one --seeds value\n");
    return 2;
  }
  for (std::size_t k = 0; k < scales.size(); ++k)
    if (!(scales[k] > 0 && scales[k] <= 1) || (k > 0 && !(scales[k] < scales[k - 1]))) {
      fmt::print(stderr, "error: verify energy: --dt-scales must be decreasing factors in (0, 1]\n");
      return 2;
    }
  const rd::Scene scene = rd::load_scene(path);
  std::vector<rd::EnergyStudyMember> members;
  for (std::uint64_t s : seeds)
    for (int k = 0; k < per_seed; ++k) members.push_back({s, k});
  fmt::print("energy balance of {} ({}): {} time steps x {} members ({} seeds x {} perturbations)\n", path,
             scene.roller ? "run phase: the machine is placed after deposition" : "whole run", scales.size(), members.size(), seeds.size(), per_seed);
  const auto runs = rd::energy_study(scene, scales, members, kernel, false, out_dir);
  fmt::print("\n{:>8} {:>11} {:>6} {:>6} {:>13} {:>13} {:>9} {:>13} {:>13} {:>13}\n", "dt x", "dt (s)", "seed", "pert.", "put in (J)", "error (J)",
             "rel. %", "bed (J)", "machine (J)", "interface (J)");
  for (const auto& r : runs) {
    const rd::EnergyLedger& l = rd::judged_ledger(r);
    if (!r.failed.empty()) {
      fmt::print("{:>8g} {:>11.4g} {:>6} {:>6}   failed: {}\n", r.dt_scale, r.dt, r.member.seed, r.member.perturbation, r.failed);
      continue;
    }
    fmt::print("{:>8g} {:>11.4g} {:>6} {:>6} {:>13.6g} {:>+13.5g} {:>+9.4f} {:>+13.5g} {:>+13.5g} {:>+13.5g}\n", r.dt_scale, r.dt, r.member.seed,
               r.member.perturbation, l.input(), l.error(), 100 * l.relative_error(), l.bed_error(), l.machine_error(), l.interface_error());
  }
  fmt::print("\nerror = held or dissipated - put in; bed, machine and interface are its parts (core/energy_ledger.hpp)\n");
  fmt::print("{:>8} {:>11} {:>8} {:>7} {:>15} {:>13} {:>12} {:>14} {:>8}\n", "dt x", "dt (s)", "members", "failed", "mean error (J)", "sd (J)",
             "mean rel. %", "max |rel.| %", "order p");
  int failed = 0;
  for (const auto& l : rd::energy_levels(runs)) {
    failed += l.failed;
    fmt::print("{:>8g} {:>11.4g} {:>8} {:>7} {:>+15.5g} {:>13.4g} {:>+12.4f} {:>14.4f} {:>8}\n", l.dt_scale, l.dt, l.members, l.failed, l.mean_error,
               l.sd_error, 100 * l.mean_relative, 100 * l.max_abs_relative, l.order != 0.0 ? fmt::format("{:.2f}", l.order) : std::string("-"));
  }
  fmt::print("order p: the mean error scales as dt^p between consecutive steps; p near 2 is velocity Verlet's own error, p near 0 a "
             "bookkeeping error that does not go away with the step\n");
  return failed > 0 ? 1 : 0;
}

// fn's exit code; a SceneError (bad input) exits 2, any other error 1, each printed as the message.
template <class Fn> int exit_code_of(Fn&& fn) {
  try {
    return fn();
  } catch (const rd::SceneError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  // Line by line: an error (stderr) printed into a log that takes both streams lands after the progress before it,
  // not inside a buffered line of it.
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  CLI::App app{"rollerdem " ROLLERDEM_VERSION ": discrete element simulation of granular layers compacted by rollers"};
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("--threads", threads, "OpenMP threads (default: OMP_NUM_THREADS or all cores)");

  auto* run = app.add_subcommand("run", "run a scene and write its HDF5 + XDMF output");
  std::string scene_path;
  rd::RunOptions opt;
  bool no_output = false, print_hash = false;
  run->add_option("scene", scene_path, "scene file (TOML)")->required()->check(CLI::ExistingFile);
  run->add_option("--out", opt.out_dir, "output folder (created)");
  run->add_option("--kernel", opt.kernel, "kernel menu entry (default: chosen from the scene)");
  run->add_option("--space", opt.space, "execution space: default, openmp, serial, cuda, hip");
  run->add_option("--rebuild-every", opt.force_rebuild_every, "tests: extra neighbour rebuild with re-sort every N steps");
  run->add_flag("--no-output", no_output, "write no files");
  run->add_flag("--quiet", opt.quiet, "no progress lines");
  run->add_flag("--print-hash", print_hash, "print a hash of the final state (determinism checks)");
  run->add_flag("--profile", opt.profile,
                "print where the run phase's wall time went (list builds, pair forces, gather, integration, machine, measurements, output); "
                "each part is fenced, which costs a little speed");
  run->add_option("--threads", threads, "OpenMP threads");

  auto* check = app.add_subcommand("check", "validate a scene and print its time step estimates");
  check->add_option("scene", scene_path, "scene file (TOML)")->required()->check(CLI::ExistingFile);
  auto* info = app.add_subcommand("info", "kernel menu and execution spaces of this build");

  auto* verify = app.add_subcommand("verify", "verification against reference solutions");
  auto* two_dof = verify->add_subcommand("two-dof", "the roller (drum + frame) resting on a spring-dashpot soil vs the lumped 2-DOF model (seed 000 eq. 4-6)");
  verify->require_subcommand(1);
  auto* energy = verify->add_subcommand("energy", "a scene's energy balance at dt, dt/2, dt/4 over an ensemble of beds: integrator error or bookkeeping error");
  std::string energy_scene, energy_kernel;
  std::vector<double> dt_scales = {1.0, 0.5, 0.25};
  std::vector<std::uint64_t> energy_seeds = {1};
  int energy_members = 4;
  energy->add_option("scene", energy_scene, "scene file (TOML)")->required()->check(CLI::ExistingFile);
  energy->add_option("--dt-scales", dt_scales, "time-step factors, largest first (of run.dt, or of run.safety for an automatic step)")
      ->delimiter(',')
      ->capture_default_str();
  energy->add_option("--seeds", energy_seeds, "bed seeds of the ensemble (scene.seed)")->delimiter(',')->capture_default_str();
  energy->add_option("--members", energy_members, "realizations per seed: member 0 as the scene is, member k > 0 with the machine's mass (without a machine, "
                     "gravity) scaled by 1 + k 1e-12: the same physics, another realization where the motion is chaotic enough "
                     "to amplify it")->check(CLI::Range(1, 64))->capture_default_str();
  energy->add_option("--kernel", energy_kernel, "kernel menu entry (default: chosen from the scene)");
  std::string energy_out;
  auto* chung_ooi = verify->add_subcommand("chung-ooi", "Chung & Ooi (2011)'s eight impact benchmarks for the linear and Hertz-Mindlin laws against "
                                           "Hertz's solution and the rigid-body gross-sliding one (CSV, Markdown, PNG)");
  std::string co_out = "out/chung_ooi", co_only;
  bool co_quick = false, co_no_plot = false;
  chung_ooi->add_option("--out", co_out, "folder of chung_ooi.csv, chung_ooi.md and the PNGs")->capture_default_str();
  chung_ooi->add_option("--only", co_only, "one test, 1 to 8");
  chung_ooi->add_flag("--quick", co_quick, "fewer points on each curve (every analytic check stays)");
  chung_ooi->add_flag("--no-plot", co_no_plot, "no PNGs");
  auto* stability = verify->add_subcommand("stability", "the real critical time step of each contact law, damping, rotation setting and dimension "
                                           "(pair, bed at rest, drum on a bed) by bisection, beside the estimate's hard limit");
  std::string stability_out = "out/stability", stability_only, stability_skip;
  int stability_iterations = 10;
  stability->add_option("--out", stability_out, "folder of stability.md and stability.csv")->capture_default_str();
  stability->add_option("--only", stability_only, "only the rows whose name contains this");
  stability->add_option("--skip", stability_skip, "not the rows whose name contains this (seed 002's contrast rows: 'k 1e+11', half an hour here)");
  stability->add_option("--iterations", stability_iterations, "bisection steps between 1/16 and 4x the hard limit (0: the probe at the limit only)")
      ->check(CLI::Range(0, 30))
      ->capture_default_str();
  double stability_growth = 1.0;
  stability->add_option("--unstable-growth", stability_growth, "balance growth over the second 100 periods, of the energy scale, that counts as "
                        "unstable besides a blow-up (0.01: the 1 % criterion; not monotonic in the step for chaotic beds)")
      ->check(CLI::Range(1e-6, 1e6))
      ->capture_default_str();
  energy->add_option("--out", energy_out, "keep each run's output in DIR/dt<scale>_seed<seed>_p<perturbation>/ (default: none)");
  rd::TwoDofParams tp;  // defaults: seed 000 Table 1 (Sakai SV510D)
  double t_end = 42.0, vdt = 1e-5, window = 2.0;
  std::string csv;
  two_dof->add_option("--m-d", tp.m_d, "drum mass (kg)")->capture_default_str();
  two_dof->add_option("--m-f", tp.m_f, "frame mass (kg)")->capture_default_str();
  two_dof->add_option("--k-df", tp.k_df, "drum-frame stiffness (N/m)")->capture_default_str();
  two_dof->add_option("--c-df", tp.c_df, "drum-frame damping (kg/s)")->capture_default_str();
  two_dof->add_option("--k-ds", tp.k_ds, "drum-soil stiffness (N/m)")->capture_default_str();
  two_dof->add_option("--c-ds", tp.c_ds, "drum-soil damping (kg/s)")->capture_default_str();
  two_dof->add_option("--force", tp.f_max, "excitation force amplitude (N)")->capture_default_str();
  two_dof->add_option("--freq", tp.freq, "excitation frequency (Hz)")->capture_default_str();
  two_dof->add_option("--t-end", t_end, "simulated time (s); the steady-state window is the last --window seconds")->capture_default_str();
  two_dof->add_option("--window", window, "window length (s)")->capture_default_str();
  two_dof->add_option("--dt", vdt, "time step of the DEM model and the RK4 reference (s)")->capture_default_str();
  two_dof->add_option("--csv", csv, "write the time series (reference, drum + frame, drum alone) to this CSV file");

  auto* reproduce = app.add_subcommand("reproduce", "run a seed study's cases, draw its figures and write REPORT.md beside the paper's numbers");
  rd::app::ReproduceOptions rep;
  rep.scenes_dir = ROLLERDEM_SCENES_DIR;
  reproduce->add_option("seed", rep.seed, "seed000, seed001, seed002, seed003 or seed004")->required()->check(CLI::IsMember(rd::app::reproduce_seeds()));
  reproduce->add_flag("--ci", rep.ci, "the CI-sized variant: checks the paper's trends (exit 3 when one does not hold)");
  reproduce->add_option("--beds", rep.beds, "random beds per setting (default: the seed's plan, 3 where cheap)");
  reproduce->add_option("--jobs", rep.jobs, "cases at once")->capture_default_str();
  reproduce->add_option("--case-threads", rep.threads, "OpenMP threads per case (default: cores / jobs)");
  reproduce->add_option("--passes", rep.passes, "seed 004: passes instead of the paper's 40");
  reproduce->add_option("--max-hours", rep.max_hours, "stop each case's run phase (and a multi-stage preparation, after a stage) after this wall "
                        "time; a rerun resumes it from its checkpoint");
  reproduce->add_option("--checkpoint-minutes", rep.checkpoint_minutes, "each case's checkpoint interval (default 10 for the full cases, none in CI)");
  reproduce->add_option("--out", rep.out_dir, "output folder (OUT/seedNNN[-ci])")->capture_default_str();
  reproduce->add_option("--scenes", rep.scenes_dir, "folder of the shipped scenes")->capture_default_str();

  std::string summary_file;
  run->add_option("--save-prepared", opt.save_prepared, "save the state at the end of deposition to this file (a prepared specimen)");
  run->add_option("--load-prepared", opt.load_prepared, "start from a prepared specimen instead of generating and depositing")
      ->check(CLI::ExistingFile);
  run->add_flag("--prepare-only", opt.prepare_only, "stop at the end of deposition");
  run->add_option("--save-packing", opt.save_packing, "write the bed at the end of deposition as a packing file ([[particles]] file = ...)");
  run->add_option("--summary", summary_file, "write the run's results as a one-row CSV file (sweeps)");
  double run_max_hours = 0.0;
  run->add_option("--max-hours", run_max_hours, "stop the run phase after this wall time, writing a checkpoint first when periodic ones are on "
                  "(the output stays complete so far; --resume continues it); with --checkpoint, a multi-stage preparation stops after "
                  "the stage that settles past it (a run with the same --checkpoint goes on from FILE.prep)")->check(CLI::NonNegativeNumber);
  run->add_option("--checkpoint-at", opt.checkpoint_at, "write a checkpoint at the first series row at or after this simulated time (s)");
  run->add_option("--checkpoint", opt.checkpoint_file, "the checkpoint file (with --checkpoint-at), or the base name FILE of numbered ones FILE.N "
                                                     "(with --checkpoint-every or --checkpoint-every-minutes); a multi-stage preparation "
                                                     "writes FILE.prep after each settled stage and goes on from it when it is there");
  double ckpt_minutes = 0.0;
  run->add_option("--checkpoint-every", opt.checkpoint_every, "a numbered checkpoint every this many simulated seconds of the run phase");
  run->add_option("--checkpoint-every-minutes", ckpt_minutes, "a numbered checkpoint every this many minutes of wall time");
  run->add_option("--checkpoint-keep", opt.checkpoint_keep, "numbered checkpoints kept (the newest)")->check(CLI::Range(1, 1000))->capture_default_str();
  run->add_option("--resume", opt.resume, "continue a run from its checkpoint FILE, or from the newest readable FILE.N of a base name (same scene "
                                         "and build)");

  auto* calibrate = app.add_subcommand("calibrate", "biaxial (2D) or triaxial (3D) test of a scene's [calibration]: curves (CSV, HDF5, PNG), "
                                                   "friction angles and dilatancy per confining pressure");
  std::string cal_scene, cal_out = "calibration";
  std::vector<std::string> cal_set;
  bool cal_no_plot = false;
  calibrate->add_option("scene", cal_scene, "scene file (TOML) with a [calibration] table")->required()->check(CLI::ExistingFile);
  calibrate->add_option("--out", cal_out, "output folder: calibration.h5, curves.csv, tests.csv, calibration.png")->capture_default_str();
  calibrate->add_option("--set", cal_set, "KEY=VALUE (TOML value): change one scene key first, e.g. calibration.specimens=1 (repeatable)");
  calibrate->add_option("--kernel", opt.kernel, "kernel menu entry (default: chosen from the scene)");
  calibrate->add_option("--threads", threads, "OpenMP threads");
  calibrate->add_flag("--quiet", opt.quiet, "no progress lines");
  calibrate->add_flag("--no-plot", cal_no_plot, "no calibration.png");

  auto* sweep = app.add_subcommand("sweep", "run a base scene for every combination of axis values; summary table and plot");
  rd::app::SweepOptions sw;
  std::vector<std::string> axis_specs, zip_specs;
  std::string preset;
  bool no_plot = false;
  sweep->add_option("scene", sw.base_scene, "base scene file (TOML)")->check(CLI::ExistingFile);
  sweep->add_option("--axis", axis_specs, "key=v1,v2,... or key=lo:hi:n (repeatable; the product is swept)");
  sweep->add_option("--zip", zip_specs, "key=v1,v2,... advanced together with the other --zip axes (equal lengths), crossed with the --axis ones");
  sweep->add_option("--preset", preset, "a paper's series (base scene and axes): seed001-frequency, seed001-velocity, seed003-frequency, "
                                        "seed003-velocity, seed003-mass, each also as -ci");
  sweep->add_option("--out", sw.out_dir, "output folder")->capture_default_str();
  sweep->add_option("--jobs", sw.jobs, "cases at once")->capture_default_str();
  sweep->add_option("--case-threads", sw.threads, "OpenMP threads per case (default: cores / jobs)");
  sweep->add_flag("--no-plot", no_plot, "no sweep.png");
  sweep->add_option("--max-hours", sw.max_hours, "stop each case's run phase, and a specimen's multi-stage preparation after a stage, after "
                    "this wall time (a rerun resumes them with --checkpoint-minutes)");
  sweep->add_option("--checkpoint-minutes", sw.checkpoint_minutes, "each case writes a checkpoint every this many minutes of wall time and at "
                    "--max-hours; a rerun resumes the cases that did not complete (0: none)");

  auto* plan = app.add_subcommand("plan", "error-budget planner: pilot ensembles of the settings that trade accuracy for time, each judged "
                                          "against a reference ensemble at half the step (apps/plan.hpp)");
  rd::app::PlanOptions pl;
  std::string plan_tol;
  bool plan_no_plot = false;
  plan->add_option("scene", pl.scene, "scene file (TOML): the pilot, small enough to run in ensembles")->required()->check(CLI::ExistingFile);
  plan->add_option("--quantity", pl.quantity, "a column of the run summary, e.g. settlement_0mm, final_band0_porosity, sinkage")->required();
  plan->add_option("--tolerance", plan_tol, "T in the quantity's units (SI), or N% of the reference mean")->required();
  plan->add_option("--members", pl.members, "beds per setting to start with (at least 4)")->capture_default_str();
  plan->add_option("--max-members", pl.max_members, "the most beds per setting when one is not settled")->capture_default_str();
  plan->add_option("--only", pl.only, "setting families: dt, stiffness, drum, float (repeatable; default all that apply)");
  plan->add_option("--float-rollerdem", pl.float_program, "rollerdem of a -DROLLERDEM_PAIR_PRECISION=float build (the float setting)")->check(CLI::ExistingFile);
  plan->add_option("--out", pl.out_dir, "output folder: plan.md, plan.csv, plan.png, settings/, runs/")->capture_default_str();
  plan->add_option("--jobs", pl.jobs, "members at once")->capture_default_str();
  plan->add_option("--case-threads", pl.threads, "OpenMP threads per member (default: cores / jobs)");
  plan->add_flag("--no-plot", plan_no_plot, "no plan.png");

  auto* plot = app.add_subcommand("plot", "draw a run's PNG plots (scripts/plot.py: Python with h5py and matplotlib)");
  std::string plot_h5, plot_out, plot_sweep;
  plot->add_option("h5", plot_h5, "run output (.h5)")->check(CLI::ExistingFile);
  plot->add_option("--out", plot_out, "folder for the PNGs (default: beside the input)");
  plot->add_option("--sweep", plot_sweep, "sweep summary table (.csv)")->check(CLI::ExistingFile);
  auto* exporter = app.add_subcommand("export", "a run's series (and a particle snapshot) as CSV files (core/io/h5_export.hpp)");
  std::string ex_h5, ex_out, ex_snapshot;
  std::vector<std::string> ex_series;
  exporter->add_option("h5", ex_h5, "run output (.h5)")->required()->check(CLI::ExistingFile);
  exporter->add_option("--out", ex_out, "folder for the CSV files (default: beside the input)");
  exporter->add_option("--series", ex_series, "series to write (default: all), e.g. energy,machine")->delimiter(',');
  exporter->add_option("--snapshot", ex_snapshot, "also a particle snapshot: its index (0, 1, ...) or 'last'");
  exporter->add_flag("--list", "print the file's series, write nothing");
  auto* recover = app.add_subcommand("recover", "return the output of a killed run to its last flush (its rollback journal, core/io/README.md); "
                                                 "export, plot and --resume do it themselves");
  std::vector<std::string> recover_files;
  recover->add_option("h5", recover_files, "run outputs (.h5)")->required()->check(CLI::ExistingFile);
  bool run_plot = false;
  run->add_flag("--plot", run_plot, "draw the PNG plots into the output folder after the run");

  CLI11_PARSE(app, argc, argv);
  opt.checkpoint_every_wall = 60.0 * ckpt_minutes;
  if (run->parsed()) opt.max_wall_seconds = 3600.0 * run_max_hours;
  const bool periodic = opt.checkpoint_every > 0.0 || opt.checkpoint_every_wall > 0.0;
  if (run->parsed() && (opt.checkpoint_at >= 0.0 || periodic) != !opt.checkpoint_file.empty()) {
    fmt::print(stderr, "error: run: --checkpoint goes with --checkpoint-at, --checkpoint-every or --checkpoint-every-minutes\n");
    return 2;
  }
  if (run->parsed() && (opt.checkpoint_every < 0.0 || ckpt_minutes < 0.0)) {
    fmt::print(stderr, "error: run: --checkpoint-every and --checkpoint-every-minutes must be > 0\n");
    return 2;
  }
  if (run->parsed()) {
    // files asked for are written after the deposition or the whole run: a folder that cannot take them is named
    // now, not hours later
    for (const auto& [flag, file] : {std::pair<const char*, std::string>{"--summary", summary_file}, {"--save-prepared", opt.save_prepared},
                                     {"--save-packing", opt.save_packing}, {"--checkpoint", opt.checkpoint_file}}) {
      if (file.empty()) continue;
      const std::filesystem::path dir = std::filesystem::absolute(file).parent_path();
      std::error_code ec;
      if (!std::filesystem::is_directory(dir, ec) || access(dir.c_str(), W_OK) != 0) {
        fmt::print(stderr, "error: run: {} {}: the folder {} does not exist or is not writable\n", flag, file, dir.string());
        return 2;
      }
    }
  }
  if (sweep->parsed()) {
    sw.plot = !no_plot;
    rd::KokkosSession kokkos(1);  // the cases are child processes; this one only checks the scenes
    return exit_code_of([&] {
      if (!preset.empty()) {
        const rd::app::SweepPreset p = rd::app::sweep_preset(preset, ROLLERDEM_SCENES_DIR);
        if (p.scene.empty()) {
          std::string names;
          for (const auto& n : rd::app::sweep_preset_names()) names += (names.empty() ? "" : ", ") + n;
          fmt::print(stderr, "error: sweep: unknown preset '{}' (known: {})\n", preset, names);
          return 2;
        }
        if (sw.base_scene.empty()) sw.base_scene = p.scene;
        fmt::print("sweep preset {}: {}\n", preset, p.about);
        sw.axes.insert(sw.axes.end(), p.axes.begin(), p.axes.end());
      }
      if (sw.base_scene.empty()) {
        fmt::print(stderr, "error: sweep: give a base scene or --preset\n");
        return 2;
      }
      for (const auto& a : axis_specs) sw.axes.push_back(rd::app::parse_axis(a));
      for (const auto& a : zip_specs) sw.axes.push_back(rd::app::parse_axis(a, true));
      try {
        return rd::app::run_sweep(sw);
      } catch (const rd::SceneError& e) {  // over MPI: every rank ends, none waits on the others (a world of one: no-op)
        rd::app::MpiWorld::get().abort_all(e.what(), 2);
        throw;
      } catch (const std::exception& e) {
        rd::app::MpiWorld::get().abort_all(e.what(), 1);
        throw;
      }
    });
  }
  if (plan->parsed()) {
    pl.plot = !plan_no_plot;
    rd::KokkosSession kokkos(1);  // the members are child processes; this one only checks the scenes
    return exit_code_of([&] {
      rd::app::parse_tolerance(plan_tol, pl);
      return rd::app::run_plan(pl);
    });
  }
  // a killed run's output: rolled back to its last flush before it is read (a journal beside it says so)
  auto recovered = [](const std::string& h5) {
    const rd::io::Recovery r = rd::io::recover_output(h5);
    if (r.journal_found) fmt::print("{}\n", rd::io::describe(r, h5));
  };
  if (recover->parsed()) {
    return exit_code_of([&] {
      for (const std::string& h5 : recover_files) {
        fmt::print("{}\n", rd::io::describe(rd::io::recover_output(h5), h5));
        // a killed run wrote no XDMF (it is written at the end): the snapshots up to the last flush, for ParaView
        const std::string xdmf = std::filesystem::path(h5).replace_extension(".xdmf").string();
        rd::io::write_xdmf(h5, xdmf);
        fmt::print("{}: its snapshots for ParaView\n", xdmf);
      }
      return 0;
    });
  }
  if (exporter->parsed()) {
    return exit_code_of([&] {
      recovered(ex_h5);
      if (exporter->count("--list")) {
        for (const std::string& n : rd::io::series_names(ex_h5)) fmt::print("{}\n", n);
        return 0;
      }
      const std::string dir = !ex_out.empty() ? ex_out : std::filesystem::path(ex_h5).parent_path().string();
      for (const std::string& p : rd::io::export_series_csv(ex_h5, ex_series, dir.empty() ? "." : dir)) fmt::print("{}\n", p);
      if (!ex_snapshot.empty()) {
        long long index = -1;
        if (ex_snapshot != "last") {
          std::size_t used = 0;
          try {
            index = std::stoll(ex_snapshot, &used);
          } catch (const std::exception&) {
            used = 0;
          }
          if (used != ex_snapshot.size() || index < 0) throw rd::SceneError(fmt::format("export: --snapshot {}: give an index >= 0 or 'last'", ex_snapshot));
        }
        fmt::print("{}\n", rd::io::export_snapshot_csv(ex_h5, index, dir.empty() ? "." : dir));
      }
      return 0;
    });
  }
  if (plot->parsed()) {
    if (plot_h5.empty() && plot_sweep.empty()) {
      fmt::print(stderr, "error: plot: give a run's .h5 file or --sweep SUMMARY.csv\n");
      return 2;
    }
    if (!plot_h5.empty()) {
      const int rc = exit_code_of([&] {
        recovered(plot_h5);
        return 0;
      });
      if (rc != 0) return rc;
    }
    return run_plot_script(plot_h5, plot_out, plot_sweep);
  }
  if (two_dof->parsed()) {
    if (!(tp.m_d > 0 && tp.m_f > 0 && tp.k_df > 0 && tp.k_ds > 0 && tp.c_df >= 0 && tp.c_ds >= 0 && tp.freq >= 0 && vdt > 0 &&
          t_end > 2 * window && window > 0)) {
      fmt::print(stderr, "error: verify two-dof: masses and stiffnesses must be > 0, dampings and frequency >= 0, dt > 0, t-end > 2 window\n");
      return 2;
    }
    const int every = std::max(1, static_cast<int>(std::lround(1e-4 / vdt)));
    rd::KokkosSession kokkos(1);  // the machine runs with a (particle-free) engine, as on a bed
    rd::TwoDofParams alone = tp;
    alone.frame_inertia = false;
    const auto ref = rd::two_dof_reference(tp, t_end, vdt, every);
    const auto dem = rd::two_dof_machine(tp, t_end, vdt, every).samples;
    const auto dal = rd::two_dof_machine(alone, t_end, vdt, every).samples;
    fmt::print("2-DOF verification: m_d {:g} kg, m_f {:g} kg, k_df {:g} N/m, c_df {:g} kg/s (beta_n {:.4f}), k_ds {:g} N/m, c_ds {:g} kg/s, "
               "F {:g} N at {:g} Hz, dt {:g} s\n",
               tp.m_d, tp.m_f, tp.k_df, tp.c_df, rd::drum_frame_damping_ratio(tp), tp.k_ds, tp.c_ds, tp.f_max, tp.freq, vdt);
    fmt::print("model: the roller of the bed runs (core/roller.cpp) resting on a support with k = k_ds, c = c_ds, excitation F sin(2 pi f t) "
               "upward; reference: RK4 of seed 000 eq. 4-5 with the same excitation\n");
    fmt::print("error = max |DEM - reference| / reference peak-to-peak in the window\n");
    fmt::print("{:<24} {:>12} {:>12} {:>12}\n", "model, window", "drum x_d", "frame x_f", "force F_c");
    const double ts = t_end - window;
    for (const auto& [name, series] : {std::pair{"drum + frame", &dem}, std::pair{"drum alone", &dal}}) {
      const auto a = rd::two_dof_error(ref, *series, 0.0, window);
      const auto b = rd::two_dof_error(ref, *series, ts, t_end);
      const bool frame = series == &dem;  // the drum-alone model has no frame
      auto pct = [&](double v) { return frame ? fmt::format("{:.4f}%", 100 * v) : std::string("n/a"); };
      fmt::print("{:<24} {:>11.4f}% {:>12} {:>11.4f}%\n", fmt::format("{}, 0-{:g} s", name, window), 100 * a.drum, pct(a.frame), 100 * a.force);
      fmt::print("{:<24} {:>11.4f}% {:>12} {:>11.4f}%\n", fmt::format("{}, {:g}-{:g} s", name, ts, t_end), 100 * b.drum, pct(b.frame),
                 100 * b.force);
    }
    for (int which : {0, 2}) {
      const auto h = rd::compare_harmonic(ref, dal, tp.freq, ts, t_end, which);
      fmt::print("drum alone, steady state, {}: amplitude {:.3f} x reference, phase {:+.3f} rad ({:+.1f} deg)\n",
                 which == 0 ? "drum displacement" : "contact force", h.amplitude_ratio, h.phase, h.phase * 180 / M_PI);
    }
    if (!csv.empty()) {
      std::ofstream o(csv);
      o << "# seed 000 convention: downward positive; units s, m, N\n";
      o << "t,xd_ref,xf_ref,fc_ref,xd_dem,xf_dem,fc_dem,xd_alone,fc_alone\n";
      for (std::size_t k = 0; k < ref.size(); ++k)
        o << fmt::format("{:.6f},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}\n", ref[k].t, ref[k].x_d, ref[k].x_f, ref[k].f_c,
                         dem[k].x_d, dem[k].x_f, dem[k].f_c, dal[k].x_d, dal[k].f_c);
      fmt::print("time series written to {}\n", csv);
    }
    return 0;
  }
  opt.write_output = !no_output;
  {  // Kokkos's OpenMP pool crashed at 600 threads on a 2-core machine: more than 4 per core helps nothing
    const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    if (threads < 0 || threads > 4 * cores) {
      fmt::print(stderr, "error: --threads {}: allowed 1 to {} (4 per core of this machine's {}; 0 or unset: OMP_NUM_THREADS or all cores)\n", threads,
                 4 * cores, cores);
      return 2;
    }
  }
  rd::KokkosSession kokkos(threads);
  try {
    if (info->parsed()) {
      fmt::print("rollerdem {} ({})\nkernels:", ROLLERDEM_VERSION, ROLLERDEM_GIT_REVISION);
      for (const auto& k : rd::kernel_menu()) fmt::print(" {}", k);
      fmt::print("\nexecution spaces:");
      for (const auto& s : rd::available_spaces()) fmt::print(" {}", s);
      fmt::print("\n");
      return 0;
    }
    if (reproduce->parsed()) return rd::app::run_reproduce(rep);
    if (chung_ooi->parsed()) return verify_chung_ooi(co_out, co_only, co_quick, !co_no_plot);
    if (stability->parsed()) return verify_stability(stability_out, stability_only, stability_skip, stability_iterations, stability_growth);
    if (energy->parsed()) return verify_energy(energy_scene, dt_scales, energy_seeds, energy_members, energy_kernel, energy_out);
    if (calibrate->parsed()) {
      std::ifstream in(cal_scene, std::ios::binary);
      std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      for (const auto& kv : cal_set) {
        const auto eq = kv.find('=');
        if (eq == std::string::npos) throw rd::SceneError(fmt::format("calibrate: --set '{}' must be KEY=VALUE", kv));
        text = rd::set_scene_key(text, cal_scene, kv.substr(0, eq), kv.substr(eq + 1));
      }
      const rd::Scene cs = rd::parse_scene(text, cal_scene);
      rd::CalibrationOptions co;
      co.out_dir = cal_out;
      co.quiet = opt.quiet;
      co.kernel = opt.kernel;
      const rd::CalibrationResult r = rd::run_calibration(cs, co);
      fmt::print("{}output: {}, curves.csv and tests.csv in {}\n", rd::describe_calibration(cs, r), r.h5_path, cal_out);
      return cal_no_plot ? 0 : run_plot_script(r.h5_path, cal_out, "", "plot_calibration.py");
    }
    rd::Scene scene = rd::load_scene(scene_path);
    if (check->parsed()) {  // every check a run makes before it starts, without building an engine
      const rd::TimestepChoice tc = rd::check_scene(scene);
      fmt::print("{}", rd::describe(scene, tc));
      if (!opt.kernel.empty()) scene.engine.kernel = opt.kernel;
      rd::count_gradations(scene);
      for (const auto& bp : scene.prep) {
        if (!bp.plan) continue;
        long long n = 0;
        double n4 = 0, v = 0;
        for (const auto& iv : bp.plan->intervals) {
          n += iv.count;
          n4 += iv.n_eq4;
          v += iv.generated_volume;
        }
        double worst = 0.0;
        for (const auto& r : rd::psd_table(*bp.plan, *bp.gradation, scene.engine.dim, scene.engine.thickness))
          worst = std::max(worst, std::abs(r.generated - r.target));
        fmt::print("gradation of {}: {} grains (eq. 4: {:.0f}) of {:.6g} m^3 in {} intervals, {:.1f} % of the table's mass dropped; largest "
                   "deviation from the table {:.3f} % of the mass\n",
                   bp.name, n, n4, v, bp.plan->intervals.size(), 100 * bp.plan->dropped, worst);
      }
      fmt::print("{}: valid; kernel {}, {} particles to generate\n", scene_path, rd::choose_kernel(scene.engine, rd::needs_of(scene.engine)), [&] {
        long long n = 0;
        for (const auto& b : scene.engine.blocks) n += b.count;
        return n;
      }());
      return 0;
    }
    rd::Simulation sim(scene, opt);
    if (!opt.quiet)
      fmt::print("scene {}: {}D, kernel {}, space {}, dt {:.4g} s\n", scene.name, scene.engine.dim, sim.engine().kernel_name(),
                 sim.engine().space_name(), sim.dt());
    const rd::RunSummary s = sim.run();
    if (!opt.quiet) {
      fmt::print("done: {} particles, {} steps, t = {:.4f} s in {:.1f} s wall ({:.3g} particle-steps/s), {} contacts at the end\n", s.particles,
                 s.steps, s.sim_time, s.wall_seconds, s.steps * double(s.particles) / std::max(s.wall_seconds, 1e-9), s.contacts);
      if (s.run_steps > 0)
        fmt::print("run phase: {} steps in {:.1f} s wall ({:.3g} particle-steps/s)\n", s.run_steps, s.run_wall_seconds,
                   s.run_steps * double(s.particles) / std::max(s.run_wall_seconds, 1e-9));
      if (opt.profile && s.run_steps > 0) {
        const double wall = std::max(s.run_wall_seconds, 1e-9), rest = s.run_wall_seconds - s.run_phases.total();
        std::string parts;
        for (const auto& [name, sec] : s.run_phases.named())
          parts += fmt::format("{}{} {:.3g} s ({:.1f} %)", parts.empty() ? ": " : ", ", name, sec, 100.0 * sec / wall);
        fmt::print("run phase by part{}, the rest {:.3g} s ({:.1f} %)\n", parts, rest, 100.0 * rest / wall);
      }
      const rd::NeighborStats ns = sim.engine().neighbor_stats();
      fmt::print("pair list: {} builds, {} displacement checks ({:.3g} per step), {} dangerous builds\n", ns.rebuilds, ns.checks,
                 ns.checks / std::max(1.0, double(s.steps)), ns.dangerous);
      if (ns.dangerous > 0)
        fmt::print("warning: {} checks found a particle past half the skin after an interval of several steps: a contact may have been "
                   "missed; set neighbor.check_max = 1 or a larger neighbor.skin\n", ns.dangerous);
      if (s.bonds > 0)
        fmt::print("breakage: {} of {} bonds broken, {} grains into {} fragments; Marsal's B_g {:.2f} % by smallest width ({:.2f} % by equal-area "
                   "diameter; sieves 800-5 mm)\n",
                   s.bonds_broken, s.bonds, s.grains, s.fragments, s.breakage_ratio, s.breakage_ratio_area);
      if (!s.h5_path.empty()) fmt::print("output: {} and {} (open the .xdmf in ParaView)\n", s.h5_path, s.xdmf_path);
    }
    if (print_hash) fmt::print("state hash: {:016x}\n", s.state_hash);
    if (!summary_file.empty()) rd::app::write_summary_file(summary_file, s);
    if (run_plot && !s.h5_path.empty()) return run_plot_script(s.h5_path, "", "");
    return 0;
  } catch (const rd::SceneError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  } catch (const rd::SimulationError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
}
