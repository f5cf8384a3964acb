#include "apps/sweep.hpp"
#include "apps/mpi_world.hpp"
#include "core/scene_checks.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "core/io/h5_writer.hpp"
#include "core/scene.hpp"
#include "rollerdem_version.hpp"

namespace fs = std::filesystem;

namespace rd::app {
namespace {

std::string hex(std::uint64_t h) { return fmt::format("{:016x}", h); }

void write_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    f << text;
    f.flush();  // a full disk shows here, not in the close
    if (!f) throw std::runtime_error("cannot write " + tmp);
  }
  fs::rename(tmp, path);
}

// A value for CSV: no commas or newlines (TOML strings and arrays keep their text otherwise).
std::string csv_cell(std::string v) {
  for (char& c : v)
    if (c == ',' || c == '\n') c = ';';
  return v;
}

struct Case {
  std::vector<std::string> values;  // one per axis
  std::string text, hash, specimen;
  fs::path dir;
  std::string status = "pending";
  std::map<std::string, std::string> results;
};

struct Job {
  std::vector<std::string> args;
  std::string log;
  int* status = nullptr;
  bool append_log = false;  // a resumed case adds to its log
};

// The "result" cell of a case's summary.csv: "complete", "stopped" (at the wall-clock limit), or "" (none yet).
std::string case_result(const fs::path& summary) {
  std::ifstream f(summary);
  std::string h, v;
  if (!std::getline(f, h) || !std::getline(f, v)) return "";
  const auto hs = split_csv_line(h), vs = split_csv_line(v);
  for (std::size_t q = 0; q < hs.size() && q < vs.size(); ++q)
    if (hs[q] == "result") return vs[q];
  return "";
}

// Runs the jobs with at most `width` child processes of `program` (empty: this program) at once; each job's status
// is its exit code (128 + signal when killed).
void run_jobs(std::vector<Job>& jobs, int width, const std::string& program) {
  const std::string self = program.empty() ? fs::read_symlink("/proc/self/exe").string() : program;
  std::map<pid_t, Job*> running;
  std::size_t next = 0;
  while (next < jobs.size() || !running.empty()) {
    while (next < jobs.size() && static_cast<int>(running.size()) < width) {
      Job& j = jobs[next++];
      std::fflush(stdout);
      const pid_t pid = fork();
      if (pid == 0) {
        // a case dies with the sweep (or the rank) that started it: a killed rank leaves no case running on, which
        // a rerun would find still writing its folder
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        const int fd = open(j.log.c_str(), O_WRONLY | O_CREAT | (j.append_log ? O_APPEND : O_TRUNC), 0644);
        if (fd >= 0) {
          dup2(fd, 1);
          dup2(fd, 2);
          close(fd);
        }
        std::vector<char*> argv;
        argv.push_back(const_cast<char*>(self.c_str()));
        for (auto& a : j.args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        execv(self.c_str(), argv.data());
        _exit(127);
      }
      if (pid < 0) {
        *j.status = 126;
        continue;
      }
      running[pid] = &j;
    }
    int st = 0;
    const pid_t done = waitpid(-1, &st, 0);
    if (done < 0) break;
    auto it = running.find(done);
    if (it == running.end()) continue;
    *it->second->status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
    running.erase(it);
  }
}

// What a failed case's log says: its last "error:" line (the diagnosis), else its last line.
std::string case_error(const std::string& path) {
  std::ifstream f(path);
  std::string line, last, error;
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    last = line;
    if (line.rfind("error:", 0) == 0) error = line;
  }
  return error.empty() ? last : error;
}

}  // namespace

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r' && c != '\n') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

constexpr double kMaxSweepCases = 100000;

std::string read_text_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw SceneError(fmt::format("{}: cannot read the file", path));
  std::stringstream b;
  b << f.rdbuf();
  return b.str();
}

std::string python() { return fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3"; }

SweepAxis parse_axis(const std::string& spec, bool zipped) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
    throw SceneError(fmt::format("sweep axis '{}': expected key=v1,v2,... or key=lo:hi:n", spec));
  SweepAxis a;
  a.zipped = zipped;
  a.key = spec.substr(0, eq);
  const std::string v = spec.substr(eq + 1);
  if (v.find(':') != std::string::npos && v.find(',') == std::string::npos && v.front() != '"') {
    const auto p1 = v.find(':'), p2 = v.find(':', p1 + 1);
    try {
      if (p2 == std::string::npos) throw std::invalid_argument("");
      const double lo = std::stod(v.substr(0, p1)), hi = std::stod(v.substr(p1 + 1, p2 - p1 - 1));
      const int n = std::stoi(v.substr(p2 + 1));
      if (n < 1 || n > 1000) throw std::invalid_argument("");
      for (int k = 0; k < n; ++k) a.values.push_back(fmt::format("{:.17g}", n == 1 ? lo : lo + (hi - lo) * k / (n - 1)));
    } catch (const std::exception&) {
      throw SceneError(fmt::format("sweep axis '{}': a range is lo:hi:n with numbers lo, hi and 1 <= n <= 1000", spec));
    }
  } else {
    // split at the commas outside brackets and quotes: array values ("[0.5, 2.0]") and strings with commas
    std::string cur;
    int depth = 0;
    bool quoted = false;
    for (char c : v + ",") {
      if (c == '"') quoted = !quoted;
      if (!quoted && (c == '[' || c == '{')) ++depth;
      if (!quoted && (c == ']' || c == '}')) --depth;
      if (depth < 0) break;
      if (c == ',' && depth == 0 && !quoted) {
        if (cur.empty()) throw SceneError(fmt::format("sweep axis '{}': empty value", spec));
        a.values.push_back(cur);
        cur.clear();
      } else {
        cur += c;
      }
    }
    if (depth != 0 || quoted) throw SceneError(fmt::format("sweep axis '{}': unbalanced brackets or quotes", spec));
  }
  return a;
}

std::vector<std::pair<std::string, std::string>> summary_row(const RunSummary& s) {
  std::vector<std::pair<std::string, std::string>> r;
  auto num = [&](const std::string& k, double v) { r.emplace_back(k, fmt::format("{:.10g}", v)); };
  r.emplace_back("result", s.complete ? "complete" : "stopped");
  num("passes", s.passes);
  num("sim_time", s.sim_time);
  num("wall_seconds", s.wall_seconds);
  num("steps", static_cast<double>(s.steps));
  num("particles", static_cast<double>(s.particles));
  if (!s.layer_porosity.empty()) {
    num("final_top", s.layer_top);
    for (std::size_t k = 0; k < s.layer_porosity.size(); ++k) num(fmt::format("final_band{}_porosity", k), s.layer_porosity[k]);
  }
  for (std::size_t k = 0; k < s.settlement.size(); ++k) num(fmt::format("settlement_{:g}mm", 1e3 * s.settlement_depths[k]), s.settlement[k]);
  num("work_excitation", s.work_excitation);
  num("work_drive", s.work_drive);
  num("power", s.power);
  num("sinkage", s.sinkage);
  num("drum_amplitude", s.drum_amplitude);
  for (const auto& [name, v] : s.regions) num(name, v);  // [[measure]] at the end
  // a vibrating drum's readings (core/readings.hpp) over its last pass with a whole number of cycles; empty cells for
  // a roller without them, so that every case of a sweep has the same columns in the same order
  if (s.passes > 0) {
    const PassReadings* last = nullptr;
    for (const PassReadings& p : s.readings)
      if (p.readings.cycles > 0) last = &p;
    if (last) {
      num("cmv", last->readings.cmv);
      num("rmv", last->readings.rmv);
      num("k_s", last->readings.k_s);
      num("operating_mode", static_cast<double>(last->readings.mode));
    } else {
      for (const char* k : {"cmv", "rmv", "k_s", "operating_mode"}) r.emplace_back(k, "");
    }
  }
  num("bed_dissipated", s.energy.dissipated());
  if (s.bonds > 0) {  // breakable grains (issue 16)
    num("bonds_broken", static_cast<double>(s.bonds_broken));
    num("fragments", static_cast<double>(s.fragments));
    num("breakage_ratio", s.breakage_ratio);
    num("breakage_ratio_area", s.breakage_ratio_area);
  }
  r.emplace_back("state_hash", hex(s.state_hash));
  return r;
}

void write_summary_file(const std::string& path, const RunSummary& s) {
  std::string head, vals;
  for (const auto& [k, v] : summary_row(s)) {
    head += (head.empty() ? "" : ",") + k;
    vals += (vals.empty() ? "" : ",") + csv_cell(v);
  }
  write_atomically(path, head + "\n" + vals + "\n");
}

// The papers' series with their exact values. Seed 001 sec. 4: frequency 11-35 Hz over one roundtrip (Figs. 7-11)
// and velocity 0.5-4 m/s over the same 10 s of operation (Figs. 12-14). Seed 003 Table 3, five roundtrips each:
// its ten frequencies for each rubber fraction of Table 1 (Figs. 5, 6), its velocities and masses at 20 % rubber
// (Figs. 7, 8). The -ci versions run the CI beds; seed003-frequency-ci is the reduced grid VF 0/20/40 % x
// 12/20/30/35 Hz, and the CI bed's masses are Table 3's scaled as its drum is (822 / 7600).
namespace {
struct PresetRow {
  const char *name, *scene, *about;
  std::vector<const char*> axes;
};
const std::vector<PresetRow>& preset_table() {
  static const char* s003_freq = "roller.frequency=12,15,18,20,22,25,28,30,32,35";
  static const char* s003_vf = "particles[0].mixture.volume_fraction=0.0,0.1,0.2,0.3,0.4";
  static const std::vector<PresetRow> rows = {
      {"seed001-frequency", "seed001_roundtrip.toml", "seed 001 Figs. 7-11: frequency, one roundtrip at the scene's 1 m/s",
       {"roller.frequency=11,13,15,17,18,20,22,25,28,31,35"}},
      {"seed001-velocity", "seed001_roundtrip.toml", "seed 001 Figs. 12-14: velocity over 10 s of operation at 15 Hz",
       {"roller.velocity=0.5,1.0,2.0,4.0", "roller.operating_time=10.0"}},
      {"seed001-frequency-ci", "seed001_roundtrip_ci.toml", "seed001-frequency on the CI bed, three frequencies", {"roller.frequency=11,23,35"}},
      {"seed001-velocity-ci", "seed001_roundtrip_ci.toml", "seed001-velocity on the CI bed, 1 s of operation",
       {"roller.velocity=0.5,2.0", "roller.operating_time=1.0"}},
      {"seed003-frequency", "seed003_rubber_sand_vf20.toml", "seed 003 Figs. 5-6: ten frequencies x five rubber fractions, five roundtrips",
       {s003_freq, s003_vf, "roller.passes=10"}},
      {"seed003-velocity", "seed003_rubber_sand_vf20.toml", "seed 003 Fig. 7: velocity at 20 % rubber, five roundtrips",
       {"roller.velocity=1.0,2.0,3.0,4.0", "roller.passes=10"}},
      {"seed003-mass", "seed003_rubber_sand_vf20.toml", "seed 003 Fig. 8: roller mass at 20 % rubber, five roundtrips",
       {"roller.mass=7000.0,7600.0,8000.0,8500.0", "roller.passes=10"}},
      {"seed003-frequency-ci", "seed003_rubber_sand_ci.toml", "seed003-frequency reduced: VF 0/20/40 % x 12/20/30/35 Hz on the CI bed",
       {"roller.frequency=12,20,30,35", "particles[0].mixture.volume_fraction=0.0,0.2,0.4"}},
      {"seed003-velocity-ci", "seed003_rubber_sand_ci.toml", "seed003-velocity on the CI bed", {"roller.velocity=1.0,2.0,3.0,4.0"}},
      {"seed003-mass-ci", "seed003_rubber_sand_ci.toml", "seed003-mass on the CI bed (Table 3's masses x 822 / 7600)",
       {"roller.mass=757.1,822.0,865.3,919.4"}},
  };
  return rows;
}
}  // namespace

std::vector<std::string> sweep_preset_names() {
  std::vector<std::string> names;
  for (const PresetRow& r : preset_table()) names.emplace_back(r.name);
  return names;
}

SweepPreset sweep_preset(const std::string& name, const std::string& dir) {
  SweepPreset p;
  for (const PresetRow& r : preset_table()) {
    if (name != r.name) continue;
    p.scene = dir + "/" + r.scene;
    p.about = r.about;
    for (const char* a : r.axes) p.axes.push_back(parse_axis(a));
  }
  return p;
}

std::vector<std::vector<std::size_t>> sweep_cases(const std::vector<SweepAxis>& axes) {
  // the dimensions: every crossed axis, and the zipped group as one at the place of its first axis
  std::vector<std::vector<std::size_t>> dims;
  std::size_t zip_dim = SIZE_MAX;
  bool equal = true;
  std::string zip_keys;
  for (std::size_t a = 0; a < axes.size(); ++a) {
    if (!axes[a].zipped) {
      dims.push_back({a});
      continue;
    }
    if (zip_dim == SIZE_MAX) {
      zip_dim = dims.size();
      dims.push_back({});
    }
    equal = equal && axes[a].values.size() == axes[dims[zip_dim].empty() ? a : dims[zip_dim][0]].values.size();
    zip_keys += fmt::format("{}{} ({} values)", zip_keys.empty() ? "" : ", ", axes[a].key, axes[a].values.size());
    dims[zip_dim].push_back(a);
  }
  if (!equal) throw SceneError(fmt::format("sweep: zipped axes (--zip) need equal numbers of values: {}", zip_keys));
  double combos = 1;
  for (const auto& d : dims) combos *= static_cast<double>(axes[d[0]].values.size());
  if (combos > kMaxSweepCases)
    throw SceneError(fmt::format("sweep: the axes give {:.3g} cases: allowed at most {:.0f} (split the sweep)", combos, kMaxSweepCases));
  std::vector<std::vector<std::size_t>> cases(1, std::vector<std::size_t>(axes.size(), 0));
  for (const auto& d : dims) {
    std::vector<std::vector<std::size_t>> next;
    for (const auto& c : cases)
      for (std::size_t v = 0; v < axes[d[0]].values.size(); ++v) {
        auto e = c;
        for (std::size_t a : d) e[a] = v;
        next.push_back(e);
      }
    cases = next;
  }
  return cases;
}

int run_sweep(const SweepOptions& opt) {
  if (opt.axes.empty()) throw SceneError("sweep: give at least one --axis key=values");
  const std::string base = read_text_file(opt.base_scene);
  const Scene base_scene = parse_scene(base, opt.base_scene);
  // every combination, the last axis fastest; counted first (axes of 1000 values each multiply to 1e9 cases, each
  // a folder and a process)
  std::vector<Case> cases;
  for (const auto& index : sweep_cases(opt.axes)) {
    Case c;
    for (std::size_t a = 0; a < opt.axes.size(); ++a) c.values.push_back(opt.axes[a].values[index[a]]);
    cases.push_back(c);
  }
  // build and check every case before running any
  for (std::size_t k = 0; k < cases.size(); ++k) {
    Case& c = cases[k];
    std::string label;
    c.text = base;
    for (std::size_t a = 0; a < opt.axes.size(); ++a) {
      c.text = set_scene_key(c.text, opt.base_scene, opt.axes[a].key, c.values[a]);
      label += fmt::format("{}{}={}", a ? " " : "", opt.axes[a].key, c.values[a]);
    }
    const std::string where = fmt::format("{} (sweep case {}: {})", opt.base_scene, k, label);
    Scene sc = parse_scene(c.text, where);
    check_scene(sc);  // the time-step and machine checks a run makes (SceneError)
    c.hash = fnv1a64_hex(c.text + "\n" + ROLLERDEM_VERSION + "\n" + ROLLERDEM_GIT_REVISION);
    c.specimen = fnv1a64_hex(specimen_text(c.text, where));
    c.dir = fs::path(opt.out_dir) / "cases" / c.hash;
  }
  // over MPI (mpirun -np N rollerdem sweep): every rank has built the same cases; each prepares and runs its share,
  // and they meet only to exchange the statuses; rank 0 writes the summary
  const MpiWorld& world = MpiWorld::get();
  const int rank = world.rank(), nranks = world.size();
  {
    // the ranks share specimens and cases through the output folder: every one must be able to write it
    std::error_code ec;
    fs::create_directories(fs::path(opt.out_dir) / "specimens", ec);
    const fs::path probe = fs::path(opt.out_dir) / fmt::format(".rank-{}-probe", rank);
    bool ok = !ec;
    if (ok) {
      std::ofstream f(probe);
      f << world.host() << "\n";
      f.flush();
      ok = static_cast<bool>(f);
    }
    fs::remove(probe, ec);
    if (!ok) fmt::print(stderr, "sweep: rank {} ({}) cannot write {}\n", rank, world.host(), opt.out_dir);
    const std::vector<int> oks = world.allgather(ok ? 1 : 0);
    std::string bad;
    for (int r = 0; r < nranks; ++r)
      if (oks[static_cast<std::size_t>(r)] == 0) bad += fmt::format("{}rank {}", bad.empty() ? "" : ", ", r);
    if (!bad.empty())
      throw SceneError(fmt::format("sweep: the output folder {} cannot be written from {}: the ranks share their specimens and cases "
                                   "through it (give an --out that every machine mounts writable)",
                                   opt.out_dir, bad));
  }
  const int jobs = std::max(1, opt.jobs);
  const int cores = std::max(1u, std::thread::hardware_concurrency());
  const int threads = opt.threads > 0 ? opt.threads : std::max(1, cores / (jobs * std::max(1, world.local_size())));

  // a specimen's prepared state, written when its preparation has finished
  const auto state_of = [&](const std::string& spec) { return fs::path(opt.out_dir) / "specimens" / (spec + ".state"); };
  // prepare each specimen once (over MPI: the k-th missing one by rank k mod N)
  std::map<std::string, std::size_t> first_of;
  for (std::size_t k = 0; k < cases.size(); ++k) first_of.emplace(cases[k].specimen, k);
  std::vector<Job> prep;
  std::map<std::string, int> prep_status;
  std::vector<std::string> to_prepare;
  for (const auto& [spec, k] : first_of) {
    const fs::path state = state_of(spec);
    prep_status[spec] = 0;
    if (fs::exists(state)) continue;
    to_prepare.push_back(spec);
    if (static_cast<int>((to_prepare.size() - 1) % static_cast<std::size_t>(nranks)) != rank) continue;
    const fs::path dir = fs::path(opt.out_dir) / "specimens" / spec;
    fs::create_directories(dir);
    write_atomically((dir / "scene.toml").string(), cases[k].text);
    std::vector<std::string> args = {"--threads", std::to_string(threads), "run", (dir / "scene.toml").string(), "--out", dir.string(), "--save-prepared",
                                     state.string(), "--prepare-only"};
    // a multi-stage preparation stops at the wall-clock limit after a stage, and a rerun goes on from that stage
    // (core/specimen.hpp PreparationCheckpoint); the state file is written only when it has finished
    if (opt.checkpoint_minutes > 0)
      args.insert(args.end(), {"--checkpoint", (dir / "checkpoint").string(), "--checkpoint-every-minutes", fmt::format("{:g}", opt.checkpoint_minutes)});
    if (opt.max_hours > 0) args.insert(args.end(), {"--max-hours", fmt::format("{:g}", opt.max_hours)});
    prep.push_back({args, (dir / "log.txt").string(), &prep_status[spec]});
  }
  if (!prep.empty()) {
    fmt::print("sweep: {}preparing {} specimen(s) for {} case(s)\n", nranks > 1 ? fmt::format("rank {}: ", rank) : "", prep.size(), cases.size());
    run_jobs(prep, jobs, opt.program);
  }
  if (nranks > 1) {  // every rank learns every preparation's status (and waits for them all)
    std::vector<int> st;
    for (const std::string& spec : to_prepare) st.push_back(prep_status[spec]);
    st = world.allreduce_max(st);
    for (std::size_t k = 0; k < to_prepare.size(); ++k) prep_status[to_prepare[k]] = st[k];
  }

  std::vector<Job> runs;
  std::vector<int> run_status(cases.size(), -1);
  int skipped = 0;
  std::size_t to_run = 0;
  int resumed = 0;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    Case& c = cases[k];
    // a case stopped at the wall-clock limit (or killed) resumes from its newest periodic checkpoint, when the
    // sweep writes them; one without checkpoints starts again
    const std::string result = case_result(c.dir / "summary.csv");
    const std::string ckpt = (c.dir / "checkpoint").string();
    const bool resume = opt.checkpoint_minutes > 0 && result != "complete" && !latest_checkpoint(ckpt).empty();
    if (result == "complete" || (result == "stopped" && opt.checkpoint_minutes <= 0)) {
      c.status = result;
      ++skipped;
      continue;
    }
    if (prep_status[c.specimen] != 0) {
      c.status = fmt::format("failed: preparing specimen {} exited with {} (see specimens/{}/log.txt)", c.specimen, prep_status[c.specimen],
                             c.specimen);
      continue;
    }
    if (!fs::exists(state_of(c.specimen))) {  // its preparation stopped at the limit
      c.status = "stopped";
      continue;
    }
    if (static_cast<int>(to_run++ % static_cast<std::size_t>(nranks)) != rank) continue;  // another rank's
    fs::create_directories(c.dir);
    write_atomically((c.dir / "scene.toml").string(), c.text);
    fs::remove(c.dir / "summary.csv");
    std::vector<std::string> args = {"--threads", std::to_string(threads), "run", (c.dir / "scene.toml").string(), "--out", c.dir.string()};
    if (resume) {
      args.insert(args.end(), {"--resume", ckpt});
      ++resumed;
    } else {
      args.insert(args.end(), {"--load-prepared", state_of(c.specimen).string()});
    }
    args.insert(args.end(), {"--summary", (c.dir / "summary.csv").string()});
    if (opt.checkpoint_minutes > 0)
      args.insert(args.end(), {"--checkpoint", ckpt, "--checkpoint-every-minutes", fmt::format("{:g}", opt.checkpoint_minutes)});
    if (opt.max_hours > 0) args.insert(args.end(), {"--max-hours", fmt::format("{:g}", opt.max_hours)});
    runs.push_back({args, (c.dir / "log.txt").string(), &run_status[k], resume});
  }
  if (resumed > 0) fmt::print("sweep: {} case(s) resume from their newest checkpoint\n", resumed);
  if (nranks == 1)
    fmt::print("sweep: {} case(s), {} already complete, running {} ({} at once, {} thread(s) each)\n", cases.size(), skipped, runs.size(), jobs,
               threads);
  else if (runs.empty())
    fmt::print("sweep: rank {} of {} ({}) has no case to run: {} case(s) to run for {} ranks\n", rank, nranks, world.host(), to_run, nranks);
  else
    fmt::print("sweep: rank {} of {} ({}): {} case(s), {} already complete, running {} of the {} left ({} at once, {} thread(s) each)\n", rank,
               nranks, world.host(), cases.size(), skipped, runs.size(), to_run, jobs, threads);
  std::fflush(stdout);
  run_jobs(runs, jobs, opt.program);
  // every rank: every case's status (-1: not run, complete before); rank 0 reports them and writes the summary
  if (nranks > 1) run_status = world.allreduce_max(run_status);

  // collect
  std::vector<std::string> columns;
  std::set<std::string> seen;
  int failed = 0, stopped = 0;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    Case& c = cases[k];
    if (run_status[k] > 0 || (run_status[k] == 0 && !fs::exists(c.dir / "summary.csv")))
      c.status = fmt::format("failed: exit {}: {}", run_status[k], csv_cell(case_error((c.dir / "log.txt").string())));
    else if (run_status[k] == 0)
      c.status = case_result(c.dir / "summary.csv");
    if (c.status == "stopped") {
      ++stopped;
      if (rank == 0 && !fs::exists(state_of(c.specimen)))
        fmt::print("sweep: case {} ({}) not run: the preparation of its specimen {} stopped at the wall-clock limit (specimens/{}/log.txt){}\n", k,
                   c.hash, c.specimen, c.specimen, opt.checkpoint_minutes > 0 ? ": rerun the sweep to go on from its last settled stage" : "");
      else if (rank == 0)
        fmt::print("sweep: case {} ({}) stopped at the wall-clock limit{}\n", k, c.hash,
                   opt.checkpoint_minutes > 0 ? ": rerun the sweep to resume it from its checkpoint" : "");
    } else if (c.status != "complete") {
      ++failed;
      if (rank == 0) fmt::print("sweep: case {} ({}) {}\n", k, c.hash, c.status);
      continue;
    }
    std::ifstream f(c.dir / "summary.csv");
    if (!f) continue;  // stopped in its specimen's preparation: no results yet
    std::string h, v;
    std::getline(f, h);
    std::getline(f, v);
    const auto hs = split_csv_line(h), vs = split_csv_line(v);
    for (std::size_t q = 0; q < hs.size() && q < vs.size(); ++q) {
      c.results[hs[q]] = vs[q];
      if (seen.insert(hs[q]).second) columns.push_back(hs[q]);
    }
  }
  if (rank != 0) return failed > 0 ? 1 : stopped > 0 ? 4 : 0;  // every rank read the same shared folder: the same verdict
  std::string csv = "case,status";
  for (const auto& a : opt.axes) csv += "," + a.key;
  for (const auto& col : columns) csv += "," + col;
  csv += ",hash\n";
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    csv += fmt::format("{},{}", k, csv_cell(c.status));
    for (const auto& v : c.values) csv += "," + csv_cell(v);
    for (const auto& col : columns) csv += "," + (c.results.count(col) ? c.results.at(col) : std::string());
    csv += "," + c.hash + "\n";
  }
  const std::string csv_path = (fs::path(opt.out_dir) / "summary.csv").string();
  write_atomically(csv_path, csv);
  {
    io::RunMeta meta{ROLLERDEM_VERSION, ROLLERDEM_GIT_REVISION, "", opt.base_scene, base, base_scene.engine.seed, base_scene.engine.dim};
    io::H5Writer h5((fs::path(opt.out_dir) / "summary.h5").string(), meta);
    std::vector<io::Column> cols = {{"case", "1", "case index (row of summary.csv)"}, {"complete", "1", "1 complete, 0 failed"}};
    for (const auto& a : opt.axes) cols.push_back({"axis_" + std::to_string(&a - opt.axes.data()), "", a.key + " (NaN if not a number)"});
    std::vector<std::string> numeric;
    for (const auto& col : columns)
      if (col != "result" && col != "state_hash") numeric.push_back(col);
    for (const auto& col : numeric) cols.push_back({col, "", "see the run's summary; SI units"});
    h5.declare_series("cases", cols);
    auto number = [](const std::string& s) {
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      return end && *end == '\0' && !s.empty() ? v : std::nan("");
    };
    for (std::size_t k = 0; k < cases.size(); ++k) {
      const Case& c = cases[k];
      std::vector<double> row = {static_cast<double>(k), c.status == "complete" ? 1.0 : 0.0};
      for (const auto& v : c.values) row.push_back(number(v));
      for (const auto& col : numeric) row.push_back(c.results.count(col) ? number(c.results.at(col)) : std::nan(""));
      h5.append("cases", row);
    }
    for (std::size_t a = 0; a < opt.axes.size(); ++a) h5.set_attr("/series/cases", "axis_" + std::to_string(a), opt.axes[a].key);
    h5.close();
  }
  fmt::print("sweep: {} complete, {} failed{}; summary {} and summary.h5\n", cases.size() - failed - stopped, failed,
             stopped > 0 ? fmt::format(", {} stopped at --max-hours", stopped) : "", csv_path);
  if (opt.plot && cases.size() - failed - stopped > 0) {
    const std::string cmd = fmt::format("{} '{}/plot.py' --sweep '{}'", python(), ROLLERDEM_SCRIPTS_DIR, csv_path);
    std::fflush(stdout);
    if (std::system(cmd.c_str()) != 0) fmt::print(stderr, "sweep: the plot failed ({})\n", cmd);
  }
  return failed > 0 ? 1 : stopped > 0 ? 4 : 0;
}

std::string shell_quote(const std::string& word) {
  std::string q = "'";
  for (char c : word) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace rd::app
