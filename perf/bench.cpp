// The benchmark harness of issue 5: the standard scenes at a CI size or full size, timed by phase, one child
// process per thread count (Kokkos fixes its thread pool at start-up), rows appended to a TSV file.
//
//   build/perf/rollerdem_bench [--scene s2d-gravity,s2d-plate,s2d-drum,s2d-clumps,s3d,s3d-clumps,r20,roundtrip] [--size ci|full]
//       [--threads 1,2] [--steps N] [--bed FILE] [--peer] [--kernels auto|fit|NAME,...] [--tsv FILE]
//       [--cache DIR] [--set key=value ...]
//
// Each scene's bed is prepared once (deposited from perf/scenes/*.toml, saved as a prepared specimen in the
// cache folder) or read from --bed (x y [z] r per line, e.g. the peers' LAMMPS-settled packing); only the run
// phase is timed. --peer switches the contact to the peers' form (perf/peers/README.md): damping gamma per unit
// effective mass with the same zeta at the mean pair, the Coulomb limit on the total normal force, and no energy
// bookkeeping (the peers keep none). Figures and how to read them: perf/README.md.
#include <fmt/format.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/runtime.hpp"
#include "core/scene_checks.hpp"
#include "core/simulation.hpp"
#include "rollerdem_version.hpp"

using namespace rd;
namespace fs = std::filesystem;

namespace {

using Keys = std::vector<std::pair<std::string, std::string>>;

// One standard scene: its file, what the CI size changes, what it adds, how the peers' damping reads.
struct BenchScene {
  std::string file;        // relative to ROLLERDEM_SOURCE_DIR
  Keys ci;                 // keys set for --size ci
  std::string extra_full;  // TOML appended (walls, roller) at full size
  std::string extra_ci;    // ... at the CI size
  long long steps_ci = 0, steps_full = 0;  // timed steps (0: the scene's own run: a roller schedule)
  double gamma_n = 0;      // --peer: 1/s, the peers' gamma_n (perf/peers/README.md)
  bool output = false;     // write the scene's HDF5 output while timed
};

const std::string kPlateFull = R"(
[[wall]]
type = "plane"
point = [0.0, 1.5]
normal = [0.0, -1.0]
material = "grain"
amplitude = 0.002
frequency = 25.0
phase = -1.5707963267948966
at_bed_top = true
)";  // LAMMPS's wiggle: y = y0 - 2 mm (1 - cos(2 pi 25 t)), from the bed's top down to 4 mm below it

std::string plate_at(double y) {
  std::string s = kPlateFull;
  return s.replace(s.find("1.5]"), 4, fmt::format("{:g}]", y));
}

// seed 001's drum scaled to the box (mass and eccentric moment by area), vibrating at 25 Hz while it rolls
std::string drum(double d, double x0, double x1) {
  const double area = (d / 1.52) * (d / 1.52);
  return fmt::format(R"(
[roller]
diameter = {:g}
mass = {:g}
eccentric_moment = {:g}
frequency = 25.0
material = "grain"
rotation = "free"
x_start = {:g}
x_end = {:g}
velocity = 1.0
passes = 1
settle_time = 0.02

[settlement]
x = [{:g}, {:g}]
depths = [0.0, {:g}]
thickness = {:g}

[layers]
x = [{:g}, {:g}]
bands = 2
)",
                     d, 7600.0 * area, 7.38 * area, x0, x1, x0 + 0.25 * d, x1, 0.25 * d, 0.1 * d, x0 + 0.25 * d, x1);
}

const Keys kS2dCi = {{"domain.hi", "[0.5, 0.6]"},
                     {"wall[2].point", "[0.5, 0.0]"},
                     {"particles[0].region_hi", "[0.5, 0.45]"},
                     {"particles[0].count", "2000"}};

std::map<std::string, BenchScene> scenes() {
  std::map<std::string, BenchScene> m;
  m["s2d-gravity"] = {"perf/scenes/s2d.toml", kS2dCi, "", "", 2000, 10000, 5699.0, false};
  m["s2d-plate"] = {"perf/scenes/s2d.toml", kS2dCi, kPlateFull, plate_at(0.55), 2000, 10000, 5699.0, false};
  m["s2d-drum"] = {"perf/scenes/s2d.toml", kS2dCi, drum(0.76, 0.8, 1.2), drum(0.2, 0.15, 0.3), 0, 0, 5699.0, false};
  // S2D's box and physics with clump grains, about as many pebbles as s2d-gravity has discs (issue 14, "Speed")
  m["s2d-clumps"] = {"perf/scenes/s2d_clumps.toml",
                     {{"domain.hi", "[0.5, 0.6]"}, {"wall[2].point", "[0.5, 0.0]"}, {"particles[0].region_hi", "[0.5, 0.45]"}},
                     "", "", 2000, 10000, 5699.0, false};
  m["s3d"] = {"perf/scenes/s3d.toml",
              {{"domain.hi", "[0.1, 0.1, 0.5]"},
               {"wall[2].point", "[0.1, 0.0, 0.0]"},
               {"wall[4].point", "[0.0, 0.1, 0.0]"},
               {"particles[0].region_hi", "[0.1, 0.1, 0.48]"},
               {"particles[0].count", "2500"}},
              "", "", 1000, 5000, 15884.0, false};
  // S3D's box and physics with clump grains (two-sphere pairs and four-sphere tetrahedra), about S3D's pebble count
  m["s3d-clumps"] = {"perf/scenes/s3d_clumps.toml",
                     {{"domain.hi", "[0.1, 0.1, 0.5]"},
                      {"wall[2].point", "[0.1, 0.0, 0.0]"},
                      {"wall[4].point", "[0.0, 0.1, 0.0]"},
                      {"particles[0].region_hi", "[0.1, 0.1, 0.21]"}},
                     "", "", 1000, 5000, 15884.0, false};
  m["r20"] = {"perf/scenes/r20.toml",
              {{"domain.hi", "[0.5, 1.8]"},
               {"wall[2].point", "[0.5, 0.0]"},
               {"particles[0].region_hi", "[0.5, 0.5]"},
               {"particles[0].count", "1750"},
               {"particles[1].region_hi", "[0.5, 1.25]"},
               {"particles[1].count", "100"},
               {"particles[2].region_hi", "[0.5, 1.75]"},
               {"particles[2].count", "15"}},
              "", "", 2000, 10000, 0.0, false};
  // the README's main job; one size (the full seed 001 roundtrip takes about 40 min)
  m["roundtrip"] = {"apps/scenes/seed001_roundtrip_reduced.toml", {}, "", "", 0, 0, 0.0, true};
  return m;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string t; std::getline(ss, t, sep);)
    if (!t.empty()) out.push_back(t);
  return out;
}

struct Options {
  std::string scene = "s2d-gravity", size = "ci", bed, tsv = "perf-results.tsv", cache = "perf-cache", kernel = "auto", write_scene;
  long long steps = 0;
  int threads = 1;
  bool peer = false;
  bool device_steps = false;  // the machine's step in a kernel and the deferred displacement check, as a device runs them
  std::vector<std::string> sets;
};

// The scene text of one benchmark case, and the number of steps to time (0: the scene's own run time).
std::pair<std::string, long long> case_text(const BenchScene& b, const Options& o) {
  std::string text = load_scene(std::string(ROLLERDEM_SOURCE_DIR) + "/" + b.file).text;
  const std::string where = b.file;
  if (!o.bed.empty()) {  // the packing replaces the generation block and the deposition
    const auto a = text.find("# bench:particles-begin"), e = text.find("# bench:particles-end");
    if (a == std::string::npos || e == std::string::npos) throw SceneError(where + ": has no bench particle markers: --bed does not apply");
    const std::string mat = text.substr(text.find("name = \"", text.find("[[material]]")) + 8);
    text = text.substr(0, a) + fmt::format("[[particles]]\nmaterial = \"{}\"\nfile = \"{}\"\n", mat.substr(0, mat.find('"')),
                                           fs::absolute(o.bed).string()) +
           text.substr(e);
  }
  const bool ci = o.size == "ci";
  if (ci && o.bed.empty())
    for (const auto& [k, v] : b.ci) text = set_scene_key(text, where, k, v);
  text += ci && o.bed.empty() ? b.extra_ci : b.extra_full;
  if (o.peer) {
    if (!(b.gamma_n > 0)) throw SceneError(where + ": --peer applies to the S2D and S3D scenes only");
    for (const char* k : {"contact[0].beta_n", "contact[0].beta_s"}) text = set_scene_key(text, where, k, "");
    text = set_scene_key(text, where, "contact[0].gamma_n", fmt::format("{:.17g}", b.gamma_n));
    text = set_scene_key(text, where, "contact[0].friction_on_total_normal", "true");
    text = set_scene_key(text, where, "run.track_energy", "false");
  }
  if (o.kernel != "auto") text = set_scene_key(text, where, "run.kernel", fmt::format("\"{}\"", o.kernel));
  for (const std::string& kv : o.sets) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) throw SceneError("--set " + kv + ": expected key=value");
    text = set_scene_key(text, where, kv.substr(0, eq), kv.substr(eq + 1));
  }
  long long steps = o.steps > 0 ? o.steps : (ci ? b.steps_ci : b.steps_full);
  return {text, steps};
}

std::string today() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", std::gmtime(&t));
  return buf;
}

// One case in this process (Kokkos started with o.threads): prepare or load the bed, time the run phase.
int run_case(const Options& o) {
  const auto all = scenes();
  if (!all.count(o.scene)) throw SceneError("unknown scene " + o.scene);
  const BenchScene& b = all.at(o.scene);
  auto case_scene = case_text(b, o);  // (no structured binding: the lambda below captures text, C++17 forbids that)
  std::string& text = case_scene.first;
  auto& steps = case_scene.second;
  const std::string label = fmt::format("{}-{}{}", o.scene, o.size, o.bed.empty() ? "" : "-bed");
  fs::create_directories(o.cache);
  const std::string scene_path = (fs::path(o.cache) / (label + ".toml")).string();
  Scene probe = parse_scene(text, scene_path);
  RunOptions ro;
  ro.quiet = true;
  ro.out_dir = (fs::path(o.cache) / ("out-" + label)).string();
  ro.write_output = b.output;
  if (steps > 0) {  // the step is the run's choice (auto: from the bed's particles)
    const double dt = check_scene(probe).dt;
    text = set_scene_key(text, scene_path, "run.time", fmt::format("{:.17g}", static_cast<double>(steps) * dt));
  }
  { std::ofstream(scene_path) << text; }
  if (!o.write_scene.empty()) {  // the case's scene only (perf/accuracy.py runs its variants as sweeps)
    std::ofstream(o.write_scene) << text;
    return 0;
  }

  std::string state;
  if (probe.deposition.enabled && !probe.packing) {
    // prepared once per specimen and build: the cache holds the deposited bed
    state = (fs::path(o.cache) / fmt::format("{}-{:016x}.state", label, fnv1a64(specimen_text(text, scene_path)))).string();
    ro.load_prepared = state;
  }
  auto prepare = [&] {
    fmt::print("preparing the {} bed (deposition, saved to {}) ...\n", label, state);
    std::fflush(stdout);
    RunOptions prep = ro;
    prep.load_prepared.clear();
    prep.save_prepared = state;
    prep.prepare_only = true;
    prep.write_output = false;
    Simulation(parse_scene(text, scene_path), prep).run();
  };
  if (!state.empty() && !fs::exists(state)) prepare();
  ro.profile = true;
  auto timed_scene = [&] {
    Scene sc = parse_scene(text, scene_path);
    sc.engine.machine_kernel = sc.engine.deferred_check = o.device_steps;
    return sc;
  };
  std::unique_ptr<Simulation> sim;
  RunSummary s;
  try {
    sim = std::make_unique<Simulation>(timed_scene(), ro);
    s = sim->run();
  } catch (const SceneError& err) {
    if (state.empty()) throw;
    fmt::print("the cached bed does not load ({}): preparing it again\n", err.what());
    prepare();
    sim = std::make_unique<Simulation>(timed_scene(), ro);
    s = sim->run();
  }
  IEngine& e = sim->engine();
  std::size_t bytes = 0;
  for (const auto& [name, blk] : e.save_state().blocks) bytes += blk.bytes.size();
  const double n = static_cast<double>(s.particles), ps = n * static_cast<double>(s.run_steps);
  const double rate = ps / s.run_wall_seconds;
  const double cpp0 = 2.0 * s.run_contacts_start / n, cpp1 = 2.0 * s.contacts / n;
  fmt::print("{} ({} threads, kernel {}, {}): {} particles, {} steps in {:.2f} s: {:.3g} particle-steps/s, {:.3g} contacts/s\n", label,
             o.threads, e.kernel_name(), o.peer ? "peer physics" : "native physics", s.particles, s.run_steps, s.run_wall_seconds, rate,
             0.5 * (cpp0 + cpp1) * 0.5 * n * s.run_steps / s.run_wall_seconds);
  std::string ph;
  for (const auto& [name, sec] : s.run_phases.named()) ph += fmt::format("  {} {:.1f}", name, sec / ps * 1e9);
  fmt::print("  ns per particle-step:{}  (other {:.1f})\n", ph, (s.run_wall_seconds - s.run_phases.total()) / ps * 1e9);
  fmt::print("  contacts per particle {:.4f} -> {:.4f}, kinetic energy {:.6g} J, state {:.0f} bytes per particle\n", cpp0, cpp1,
             s.energy.kinetic_translation, bytes / n);
  const double steps_run = std::max(1.0, static_cast<double>(s.run_steps));
  const NeighborStats ns = e.neighbor_stats();
  fmt::print("  host round trips per step {:.3f} ({:.0f} bytes; a device copies them, a host space only waits{}); list builds {}, "
             "displacement checks {}, dangerous builds {}, listed pairs per particle {:.3f}\n",
             s.run_traffic.round_trips / steps_run, s.run_traffic.bytes / steps_run,
             o.device_steps ? "; steps as a device runs them" : "", ns.rebuilds, ns.checks, ns.dangerous, ns.pairs / n);
  const bool fresh = !fs::exists(o.tsv) || fs::file_size(o.tsv) == 0;
  std::ofstream t(o.tsv, std::ios::app);
  if (fresh)
    t << "scene\tsize\tthreads\tkernel\tparticles\tsteps\twall_s\tpsteps_per_s\tcontacts_per_particle_start\tcontacts_per_particle_end\t"
         "ke_end_J\tns_neighbor\tns_pair\tns_gather\tns_integrate\tns_machine\tns_measure\tns_output\tbytes_per_particle\tcommit\tdate\tmode\tspace\n";
  t << fmt::format("{}\t{}\t{}\t{}\t{}\t{}\t{:.6g}\t{:.6g}\t{:.6f}\t{:.6f}\t{:.6g}", o.scene, o.size + (o.bed.empty() ? "" : "-bed"), o.threads,
                   e.kernel_name(), s.particles, s.run_steps, s.run_wall_seconds, rate, cpp0, cpp1, s.energy.kinetic_translation);
  for (const auto& [name, sec] : s.run_phases.named()) t << fmt::format("\t{:.2f}", sec / ps * 1e9);
  const std::string mode = std::string(o.peer ? "peer" : "native") + (o.device_steps ? "+device-steps" : "");
  t << fmt::format("\t{:.0f}\t{}\t{}\t{}\t{}\n", bytes / n, ROLLERDEM_GIT_REVISION, today(), mode, e.space_name());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rollerdem benchmark harness (perf/README.md)"};
  Options o;
  std::string scene_list = "s2d-gravity,s2d-plate,s2d-drum,s3d,r20,roundtrip", threads = "1,2", kernels = "auto";
  bool child = false;
  app.add_option("--scene", scene_list, "comma-separated: s2d-gravity, s2d-plate, s2d-drum, s2d-clumps, s3d, s3d-clumps, r20, roundtrip");
  app.add_option("--size", o.size, "ci or full")->check(CLI::IsMember({"ci", "full"}));
  app.add_option("--threads", threads, "comma-separated thread counts, one child process each");
  app.add_option("--steps", o.steps, "timed steps (default: the scene's; roller scenes run their schedule)");
  app.add_option("--bed", o.bed, "packing file (x y [z] r per line) instead of the deposited bed");
  app.add_flag("--peer", o.peer, "the peers' damping form and friction limit, no energy bookkeeping");
  app.add_flag("--device-steps", o.device_steps,
               "on a host space, run the machine's step in a kernel and read each displacement check a step late, as a device does "
               "(the host round trips then count what a device copies)");
  app.add_option("--kernels", kernels, "auto, fit (every menu entry the scene fits), or comma-separated menu entries");
  app.add_option("--tsv", o.tsv, "results file (appended)");
  app.add_option("--cache", o.cache, "folder for prepared beds and case scenes");
  app.add_option("--set", o.sets, "extra scene key=value (repeatable)");
  app.add_option("--write-scene", o.write_scene, "write the (one) case's scene to this file and stop");
  app.add_flag("--child", child, "internal: run one case in this process")->group("");
  CLI11_PARSE(app, argc, argv);
  try {
    if (child) {
      o.threads = std::stoi(threads);
      KokkosSession k(o.threads);
      o.scene = scene_list;
      o.kernel = kernels;
      return run_case(o);
    }
    std::vector<std::string> kernel_list = split(kernels, ',');
    std::unique_ptr<KokkosSession> kokkos;
    if (kernels == "fit") kokkos = std::make_unique<KokkosSession>(1);
    int failed = 0;
    for (const std::string& sc : split(scene_list, ',')) {
      std::vector<std::string> ks = kernel_list;
      if (kernels == "fit") {  // every entry that fits the scene, from its own needs
        auto [text, steps] = case_text(scenes().at(sc), o);
        const Scene s = parse_scene(text, sc);
        FeatureNeeds need = needs_of(s.engine);
        ks.clear();
        for (const std::string& name : kernel_menu()) {
          EngineConfig c = s.engine;
          c.kernel = name;
          try {
            make_engine(c, need);
            ks.push_back(name);
          } catch (const std::runtime_error&) {
          }
        }
      }
      for (const std::string& kn : ks)
        for (const std::string& th : split(threads, ',')) {
          std::string cmd = fmt::format("'/proc/{}/exe' --child --scene {} --size {} --threads {} --kernels {} --tsv '{}' --cache '{}'", getpid(), sc,
                                        o.size, th, kn, o.tsv, o.cache);
          if (o.steps > 0) cmd += fmt::format(" --steps {}", o.steps);
          if (!o.bed.empty()) cmd += fmt::format(" --bed '{}'", o.bed);
          if (!o.write_scene.empty()) cmd += fmt::format(" --write-scene '{}'", o.write_scene);
          if (o.peer) cmd += " --peer";
          if (o.device_steps) cmd += " --device-steps";
          for (const auto& kv : o.sets) cmd += fmt::format(" --set '{}'", kv);
          std::fflush(stdout);
          if (std::system(cmd.c_str()) != 0) {
            fmt::print(stderr, "case {} (threads {}, kernel {}) failed\n", sc, th, kn);
            ++failed;
          }
        }
    }
    fmt::print("results appended to {}\n", o.tsv);
    return failed ? 1 : 0;
  } catch (const std::exception& e) {
    fmt::print(stderr, "rollerdem_bench: {}\n", e.what());
    return 2;
  }
}
