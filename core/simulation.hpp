// Orchestration of one run: the phases (preparation, deposition, the run phase) and the step loop, with the
// machine in lockstep, stability checks and progress. Its rooms: scene checks and the time step
// (core/scene_checks.cpp), measurements (core/measurements.cpp), series (core/series.cpp), output file and
// snapshots (core/run_output.cpp), restarts (core/restart.cpp), oscillating walls (core/wall_motion.cpp).
// Everything per particle happens inside the engine's kernels.
#pragma once
#include <map>
#include <set>
#include <memory>
#include <stdexcept>
#include <array>
#include <string>
#include <vector>

#include "core/energy_ledger.hpp"
#include "core/io/state_file.hpp"
#include "core/measurements.hpp"
#include "core/readings.hpp"
#include "core/roller.hpp"
#include "core/run_output.hpp"
#include "core/scene.hpp"
#include "core/timestep.hpp"
#include "core/wall_motion.hpp"
#include "kernels/engine.hpp"

namespace rd {

// A run that became unstable or did not settle: the message is the diagnosis; output so far is flushed.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunOptions {
  std::string out_dir = "out";
  bool write_output = true;
  bool quiet = false;
  std::string kernel;  // overrides run.kernel when not empty
  std::string space;   // overrides run.space when not empty
  int force_rebuild_every = 0;  // tests: extra list rebuild (with re-sort) every N steps
  // > 0: stop the run phase after this wall time; the file stays complete so far. With checkpoint_file, a multi-stage
  // preparation also stops at this limit, after the stage under way has settled and its checkpoint
  // (checkpoint_file + ".prep", core/specimen.hpp PreparationCheckpoint) is written; a run with the same
  // checkpoint_file goes on from it.
  double max_wall_seconds = 0.0;
  // Prepared specimens (sweeps, restarts): save the state at the end of deposition to this file, and/or stop
  // there; or start from such a file instead of generating and depositing. A run started from a saved state
  // is bitwise identical to the run that saved it from that point on.
  std::string save_prepared, load_prepared;
  // the bed at the end of deposition as a packing file (core/specimen.hpp write_packing), for another scene's
  // [[particles]] file = ...
  std::string save_packing;
  bool prepare_only = false;
  // Restarts during the run phase: write a checkpoint (engine, machine and run state) at the first series row at
  // or after simulated time checkpoint_at; resume from one. A resumed run ends bitwise identical to the
  // uninterrupted one; its output file starts at the checkpoint (and is <stem>.resumed-N.h5 when the original
  // output file is there: that one is kept).
  double checkpoint_at = -1.0;
  std::string checkpoint_file, resume;
  // Periodic checkpoints (long runs): during the run phase, at the first series row after every checkpoint_every
  // simulated seconds (counted from t = 0, so a resumed run writes at the same times) and after every
  // checkpoint_every_wall wall seconds (0: off), a checkpoint to checkpoint_file + ".N" (N = 1, 2, ...; written to
  // a temporary file and renamed), keeping the newest checkpoint_keep. `resume` naming the base resumes from the
  // newest of them that reads back whole (latest_checkpoint), and goes on numbering after it.
  double checkpoint_every = 0.0, checkpoint_every_wall = 0.0;
  int checkpoint_keep = 2;
  bool profile = false;  // fence the engine's phases and time every phase of the run (RunSummary::run_phases)
  // keep every series row the run appends also in memory (Simulation::series_kept; the Python module's
  // sim.series()), with or without an output file
  bool keep_series = false;
};

// One series kept in memory: its columns (as /series/<name> declares them) and rows.
struct SeriesTable {
  std::vector<io::Column> columns;
  std::vector<std::vector<double>> rows;
};

// Wall-clock seconds by phase (RunOptions::profile): the engine's (neighbour list, pair forces, gather of forces
// with walls, integration) and the orchestration's (machine and moving walls, measurements and series rows,
// snapshots and flushes).
// The numbered checkpoints base.N of a run (RunOptions::checkpoint_every), by N ascending.
std::vector<std::pair<long long, std::string>> numbered_checkpoints(const std::string& base);
// The newest of them that reads back whole (a checkpoint cut short by a kill was never renamed into place, and a
// damaged one fails its checksum); empty if none.
std::string latest_checkpoint(const std::string& base);

struct PhaseSeconds {
  double neighbor = 0, pair = 0, gather = 0, integrate = 0, machine = 0, measure = 0, output = 0;
  PhaseSeconds operator-(const PhaseSeconds& o) const {
    return {neighbor - o.neighbor, pair - o.pair, gather - o.gather, integrate - o.integrate, machine - o.machine, measure - o.measure, output - o.output};
  }
  double total() const { return neighbor + pair + gather + integrate + machine + measure + output; }
  // (name, seconds) in the order the step runs them, for printing
  std::array<std::pair<const char*, double>, 7> named() const {
    return {{{"neighbor", neighbor}, {"pair", pair}, {"gather", gather}, {"integrate", integrate}, {"machine", machine}, {"measure", measure}, {"output", output}}};
  }
};

struct RunSummary {
  long long steps = 0, particles = 0, contacts = 0;
  // bonded polygon grains (issue 16): the grains as meshed and the fragments at the end (core/grain_mesh.hpp),
  // the bonds broken, and Marsal's B_g (%) on kRockfillSieves with each fragment sized by its smallest width and
  // by its equal-area diameter (-1 without bonds)
  long long grains = 0, fragments = 0, bonds = 0, bonds_broken = 0;
  double breakage_ratio = -1, breakage_ratio_area = -1;
  double sim_time = 0, wall_seconds = 0, deposition_time = 0;
  double deposition_wall_seconds = 0;  // wall time until the roller was placed
  // a prepared specimen (core/specimen.hpp): wall time of the placement and the earlier stages' depositions, the
  // dense blocks' placements, and the bed's porosity when deposition ended ([layers] bands' mean; 1 - solid
  // fraction of the particles below their highest top over the domain's width otherwise)
  double preparation_wall_seconds = 0;
  std::vector<PlacementReport> placements;
  std::vector<TampingReport> tampings;  // [tamping]: one per stage
  int preparation_stages_loaded = 0;     // stages of the preparation read from its checkpoint (RunOptions::checkpoint_file + ".prep")
  double settled_porosity = 0;
  double settled_porosity_pebbles = 0;  // with clumps: from the pebbles' whole discs (spheres), a clump's overlaps twice
  // [deposition] target_porosity: the friction the servo chose and how many depositions it took (0: no servo)
  double deposition_friction = 0;
  int porosity_trials = 0;
  std::uint64_t state_hash = 0;
  std::string h5_path, xdmf_path;
  EnergyReport energy;
  // energy balance (core/energy_ledger.hpp) at the end: since generation (or the packing's load), and over the
  // run phase alone (from its start: the roller's placement)
  EnergyLedger ledger, ledger_run;
  bool complete = true;            // false: stopped at RunOptions::max_wall_seconds
  int passes = 0;                  // passes (legs) completed
  // [settlement]: depth (m) and mean settlement (m, downward positive) of each layer at the end, and after
  // every pass (rows: pass, then one value per depth)
  std::vector<double> settlement_depths, settlement;
  std::vector<std::vector<double>> settlement_by_pass;
  std::vector<double> pass_wall_seconds;  // wall time since the start when each pass ended (s)
  std::vector<double> layer_porosity;  // [layers] bands at the end, bottom first
  double layer_top = 0.0;              // m, the moving top at the end
  // the machine over the whole roller phase: works (J), mean power (W) and final sinkage (m)
  double work_excitation = 0, work_drive = 0, power = 0, sinkage = 0;
  // the run phase alone (after deposition or from a prepared bed): steps, wall time and, when profiled, its phases
  long long run_steps = 0;
  double run_wall_seconds = 0;
  PhaseSeconds run_phases;
  long long run_contacts_start = 0;  // particle-particle contacts when the run phase started
  HostTraffic run_traffic;           // the run phase's host round trips and bytes (HostTraffic)
  // the drum's vertical vibration amplitude while the excitation is on: sqrt(2) RMS(v_z) / (2 pi f) (m), the
  // amplitude of the sinusoid with the same mean square velocity; 0 without a vibrating roller
  double drum_amplitude = 0;
  // a vibrating drum's readings per pass (core/readings.hpp: CMV, RMV, k_s, operating mode), as /series/readings
  std::vector<PassReadings> readings;
  // [[measure]] at the end: every /series/regions column but time (porosity, relative density, coordination,
  // stress, velocity per circle or sphere), by column name
  std::vector<std::pair<std::string, double>> regions;
};

class Simulation {
 public:
  // Chooses and checks the time step (SceneError if above the hard limit) and creates the engine.
  Simulation(Scene scene, RunOptions opt);
  ~Simulation();
  RunSummary run();
  // Stepping from outside (the Python module), in place of run(): start() takes the run to its run phase
  // (generation or the load, preparation, deposition, the roller placed; a prepare_only run ends there, returns
  // false and summary() holds its summary); advance_run(n) takes n more steps of the run phase with run()'s
  // series, checks, checkpoints and snapshots, and returns false once stopped by max_wall_seconds; finish_run()
  // ends it (the last passes' rows, the output closed). run() is start(), the steps to the scene's run_time (or a
  // checkpoint's end), finish_run(). A checkpoint written during advance_run(n) resumes to that call's last step.
  bool start();
  bool advance_run(long long steps);
  RunSummary finish_run();
  bool started() const { return started_; }
  bool finished() const { return finished_; }
  long long run_target() const { return run_target_; }  // the step run() would end at (after start())
  const RunSummary& summary() const { return sum_; }     // filled by finish_run()
  // The series this run appended since start (RunOptions::keep_series), by name as in /series/<name>.
  const std::map<std::string, SeriesTable>& series_kept() const { return kept_; }
  IEngine& engine() { return *engine_; }
  const Scene& scene() const { return scene_; }
  const Roller* roller() const { return roller_.get(); }
  const TimestepReport& timestep() const { return ts_; }
  double dt() const { return scene_.engine.dt; }
  // The energy balance now: since generation (run_phase = false) or since the run phase started.
  EnergyLedger energy_ledger(bool run_phase = false) const;

 private:
  void advance(double duration, const char* phase, bool deposition);
  void advance_to(long long target, double t_end, const char* phase, bool deposition);
  void steps(long long n);  // particle steps, with the roller and oscillating walls in lockstep
  void record(const char* phase);
  // /series/gradation, /series/psd and /series/placement of a prepared specimen, and the PSD table on stdout
  void write_specimen(const RunSummary& sum);
  void snapshot();
  bool roller_ok(std::string& why) const;
  void check_stability();
  void progress(const char* phase, double t_end, bool force);
  int total_passes() const;
  void pass_summary();
  void place_roller();
  void count_intervals();
  void declare_machine_series();
  // a vibrating drum: the machine series' and the readings' sampling intervals (steps), from its frequency
  void set_machine_intervals();
  void sample_drum();  // one step into the readings' sample (box average over sample_every_ steps)
  DrumMachine drum_machine() const;
  void declare_settlement_series();
  void append_settlement_row();
  RunSummary finish(RunSummary& sum, const std::string& status);
  // one row of /series/<name> to the output file (declared there) and, with keep_series, to memory
  template <class Fill> void emit(const std::string& name, Fill&& fill);
  // the [layers] and [[measure]] rows now, as each(name, fill) (core/simulation_rows.hpp)
  template <class Each> void measures_now(Each&& each);
  PhaseSeconds phases_now() const;
  // The run's scene as a checkpoint records it: the hash of its canonical text (comments and layout left out).
  std::string scene_hash() const;
  // restarts (core/restart.cpp): the run values a checkpoint holds, in one list for writing and reading
  template <class Fn> void visit_run_values(Fn&& fn);
  void write_checkpoint(long long target, const std::string& path);
  void periodic_checkpoint(long long target);  // the next numbered one, the oldest beyond checkpoint_keep removed
  long long resume_from(const io::SavedState& saved);  // returns the target step

  Scene scene_;
  RunOptions opt_;
  TimestepReport ts_;
  std::unique_ptr<IEngine> engine_;
  std::unique_ptr<RunOutput> out_;
  std::unique_ptr<Roller> roller_;
  WallMotions motions_;
  SettlementLayers settlement_;
  std::vector<std::vector<double>> settlement_rows_;  // passes, time, settlement per depth
  // per-pass summary of the roller: state at the start of the current pass
  struct PassStart {
    int pass = 0;
    double t = 0, w_exc = 0, w_drive = 0, w_grav = 0, dissipated = 0;
  } pass_start_;
  double roller_t0_ = 0.0;  // s, when the roller was placed
  int passes_done_ = 0;
  std::vector<double> pass_wall_;
  PhaseSeconds phases_;  // the orchestration's part (machine, measure, output) when profiled
  PhaseSeconds run_mark_;
  double run_wall_mark_ = 0.0;
  long long run_step_mark_ = 0;
  HostTraffic run_traffic_mark_;
  bool checkpointed_ = false, stopped_ = false, settled_ = false;
  std::string preparation_stopped_;  // the status of a preparation stopped at max_wall_seconds (empty: not stopped)
  bool started_ = false, finished_ = false;
  RunSummary sum_;
  double run_time_ = 0.0;
  long long run_target_ = 0;
  std::map<std::string, SeriesTable> kept_;
  long long checkpoint_index_ = 0;                   // of the last numbered checkpoint
  double next_checkpoint_time_ = 0, next_checkpoint_wall_ = 0;
  long long series_every_ = 1, snapshot_every_ = 0, check_every_ = 1;
  // the machine series every machine_every_ steps (at least 20 rows per excitation period); the drum sampled for
  // its readings every sample_every_ steps (40 per period; 0: no vibrating drum), this pass's samples and the
  // sums of the sample in progress (count in drum_sum_n_)
  long long machine_every_ = 1, sample_every_ = 0;
  std::vector<DrumSample> drum_samples_;
  DrumSample drum_sum_;
  long long drum_sum_n_ = 0;
  std::vector<PassReadings> readings_;
  std::set<std::string> pass_series_;  // the per-pass series declared in the output file so far
  // the ledger's starts: the bed at generation (carried by prepared specimens and checkpoints), at the start of
  // the run phase, and the machine's record at placement
  EnergyReport energy_start_, energy_run_;
  RollerRecord machine_start_;
  double wall_start_ = 0.0, last_progress_ = 0.0, last_flush_ = 0.0;
  long long progress_steps_ = 0;

 public:
  int passes_done() const { return passes_done_; }
};

}  // namespace rd
