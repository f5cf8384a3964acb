#include "apps/reproduce.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <sys/wait.h>

#include "apps/sweep.hpp"
#include "core/scene.hpp"
#include "rollerdem_version.hpp"

namespace fs = std::filesystem;

namespace rd::app {
namespace {

// One sweep of a reproduction: a shipped scene and the axes that make the paper's series (each "key=v1,v2"; the
// zipped ones advance together). The beds axis (scene.seed) is added to every study.
struct Study {
  const char *name, *scene, *about;
  std::vector<const char*> axes, zipped;
  int beds = 0;  // beds per setting for this study (0: the plan's)
};

struct Plan {
  const char *seed, *about;
  std::vector<Study> full, ci;
  int beds_full, beds_ci;
  std::vector<std::vector<const char*>> full_commands;  // other verbs the full reproduction runs (calibrate)
};

// What each seed's paper ran (full) and the CI variants whose trends tests/CMakeLists.txt asserts. The CI
// variants soften the grains and shrink the beds (their scene headers say how), so they show trends, not the
// paper's numbers.
const std::vector<Plan>& plans() {
  static const std::vector<Plan> p = {
      {"seed000", "rockfill under the YZT16 / YZT18 rollers, breakable polygon grains (cases A, B, C)",
       {{"case_a", "seed000_breakable_case_a.toml", "case A: YZT16, 800 mm lift, 8 passes", {}, {}},
        {"case_b", "seed000_breakable_case_b.toml", "case B: YZT18, 800 mm lift, 8 passes", {}, {}},
        {"case_c", "seed000_breakable_case_c.toml", "case C: YZT16, 600 mm lift, 8 passes", {}, {}}},
       {{"case_a", "seed000_breakable_ci.toml", "case A's roller at CI size on breakable rockfill (51 grains), two passes over 0.6 m", {}, {}}},
       1,
       1,
       {}},
      {"seed001",
       "vibratory roller on gravel: surface and porosity over roundtrips, frequency and velocity series",
       {{"roundtrips", "seed001_roundtrip.toml", "Figs. 5, 6: 8 roundtrips at 15 Hz, 1 m/s", {"roller.passes=16"}, {}},
        {"frequency", "seed001_roundtrip.toml", "Figs. 7-11: one roundtrip per frequency at 1 m/s", {"roller.frequency=11,13,15,17,18,20,22,25,28,31,35"}, {}},
        {"velocity", "seed001_roundtrip.toml", "Figs. 12-14: 10 s of operation at 15 Hz", {"roller.velocity=0.5,1.0,2.0,4.0", "roller.operating_time=10.0"}, {}}},
       // the CI bed placed looser than the scene's (0.6 in 0.4 m, deposited at friction 0.8: porosity about 0.28 under
       // the lane) so that the drum compacts it; the dense one (0.8 in 0.3 m) dilates under the drum
       {{"frequency", "seed001_roundtrip_ci.toml", "one roundtrip over 0.5 m per frequency, around the CI bed's resonance, loose bed",
         {"roller.frequency=3,5,8,12,20,30", "roller.x_end=1.1", "particles[0].region_hi=[2.0,0.4]", "particles[0].fill=0.6", "deposition.friction=0.8"},
         {}},
        {"velocity_time", "seed001_roundtrip_ci.toml", "1 s of operation at 15 Hz, 0.5 and 2 m/s, loose bed",
         {"roller.velocity=0.5,2.0", "roller.operating_time=1.0", "roller.x_end=1.1", "particles[0].region_hi=[2.0,0.4]", "particles[0].fill=0.6",
          "deposition.friction=0.8"},
         {},
         3},
        {"velocity_pass", "seed001_roundtrip_ci.toml", "one roundtrip over 0.5 m at 15 Hz, 0.5 and 2 m/s, loose bed",
         {"roller.velocity=0.5,2.0", "roller.x_end=1.1", "particles[0].region_hi=[2.0,0.4]", "particles[0].fill=0.6", "deposition.friction=0.8"},
         {},
         3}},
       1,
       1,
       {}},
      {"seed002",
       "static rolling then single-point vibration: stress histories at Table 6's circles",
       {{"coarse", "seed002_single_point.toml", "Figs. 7-13 on the stated coarser gradation (grains from 2 mm)", {}, {}},
        {"table2", "seed002_single_point_table2.toml", "Figs. 7-13 on Table 2 as sec. 2.1 uses it (about 1.24 million grains)", {}, {}}},
       {{"vibration", "seed002_single_point_ci.toml", "static rolling, then 0.4 s of vibration at 29 Hz above a column of circles", {}, {}}},
       1,
       3,
       {{"calibrate", "seed002_biaxial.toml"}}},
      {"seed003",
       "rubber-sand mixtures under a vibratory roller: porosity over roundtrips, frequency x rubber fraction, velocity, mass",
       {{"roundtrips", "seed003_rubber_sand_vf20.toml", "Figs. 4, 5: five roundtrips at 30 Hz, each rubber fraction",
         {"particles[0].mixture.volume_fraction=0.0,0.1,0.2,0.3,0.4", "roller.frequency=30", "roller.passes=10"}, {}},
        {"frequency", "seed003_rubber_sand_vf20.toml", "Figs. 5, 6: ten frequencies x five rubber fractions, five roundtrips",
         {"roller.frequency=12,15,18,20,22,25,28,30,32,35", "particles[0].mixture.volume_fraction=0.0,0.1,0.2,0.3,0.4", "roller.passes=10"}, {}},
        {"velocity", "seed003_rubber_sand_vf20.toml", "Fig. 7: velocity at 20 % rubber", {"roller.velocity=1.0,2.0,3.0,4.0", "roller.passes=10"}, {}},
        {"mass", "seed003_rubber_sand_vf20.toml", "Fig. 8: roller mass at 20 % rubber", {"roller.mass=7000.0,7600.0,8000.0,8500.0", "roller.passes=10"}, {}}},
       {{"roundtrips", "seed003_rubber_sand_ci.toml", "three roundtrips over 0.6 m at 2 m/s, 20 % rubber, on a looser bed (placed at 0.6 in 0.4 m, deposited at friction 0.8)",
         {"roller.passes=6", "roller.velocity=2.0", "roller.x_start=0.7", "roller.x_end=1.3", "particles[0].region_hi=[2.0,0.4]", "particles[0].fill=0.6",
          "deposition.friction=0.8"},
         {}}},
       1,
       1,
       {}},
      {"seed004",
       "impact roller module over a sand chamber: displacement and porosity by depth after 40 passes, both module masses",
       {{"modules", "seed004_impact_roller.toml", "Table 3, Table 4, Figs. 6, 13: 40 passes at 299 mm/s, 3.64 and 5.46 kg", {"roller.mass=3.64,5.46"}, {}}},
       {{"modules", "seed004_impact_roller_ci.toml", "2 passes at 299 mm/s, 3.64 and 5.46 kg", {"roller.mass=3.64,5.46"}, {}}},
       1,
       3,
       {}},
  };
  return p;
}

std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (c == '\n') {
      o += "\\n";
      continue;
    }
    o += c;
  }
  return o + "\"";
}

}  // namespace

std::vector<std::string> reproduce_seeds() {
  std::vector<std::string> s;
  for (const Plan& p : plans()) s.emplace_back(p.seed);
  return s;
}

int run_reproduce(const ReproduceOptions& opt) {
  const Plan* plan = nullptr;
  for (const Plan& p : plans())
    if (opt.seed == p.seed) plan = &p;
  if (!plan) throw SceneError(fmt::format("reproduce: unknown seed '{}'", opt.seed));
  if (opt.beds < 0 || opt.beds > 64) throw SceneError(fmt::format("reproduce: --beds {}: allowed 1 to 64 (0: the plan's)", opt.beds));
  if (opt.passes < 0) throw SceneError(fmt::format("reproduce: --passes {}: must be >= 1", opt.passes));
  const int beds = opt.beds > 0 ? opt.beds : (opt.ci ? plan->beds_ci : plan->beds_full);
  const fs::path out = fs::path(opt.out_dir) / (std::string(plan->seed) + (opt.ci ? "-ci" : ""));
  fs::create_directories(out);
  const auto& studies = opt.ci ? plan->ci : plan->full;
  fmt::print("reproduce {} ({}): {}\n{} stud{}, {} bed(s) per setting, output in {}\n", plan->seed, opt.ci ? "CI variant" : "full cases", plan->about,
             studies.size(), studies.size() == 1 ? "y" : "ies", beds, out.string());

  std::string json = fmt::format("{{\n  \"seed\": {},\n  \"mode\": {},\n  \"beds\": {},\n  \"version\": {},\n  \"studies\": [", json_string(plan->seed),
                                 json_string(opt.ci ? "ci" : "full"), beds, json_string(std::string(ROLLERDEM_VERSION) + " " + ROLLERDEM_GIT_REVISION));
  int worst = 0;
  for (std::size_t k = 0; k < studies.size(); ++k) {
    const Study& st = studies[k];
    SweepOptions sw;
    sw.base_scene = opt.scenes_dir + "/" + st.scene;
    sw.out_dir = (out / st.name).string();
    sw.jobs = opt.jobs;
    sw.threads = opt.threads;
    sw.plot = false;
    sw.max_hours = opt.max_hours;
    sw.checkpoint_minutes = opt.checkpoint_minutes > 0 ? opt.checkpoint_minutes : (opt.ci ? 0.0 : 10.0);
    std::string axes_json;
    for (const char* a : st.axes) {
      std::string spec = a;
      if (opt.passes > 0 && spec.rfind("roller.passes=", 0) == 0) continue;
      sw.axes.push_back(parse_axis(spec));
      axes_json += (axes_json.empty() ? "" : ", ") + json_string(spec);
    }
    for (const char* a : st.zipped) {
      sw.axes.push_back(parse_axis(a, true));
      axes_json += (axes_json.empty() ? "" : ", ") + json_string(a);
    }
    if (opt.passes > 0) {
      sw.axes.push_back(parse_axis(fmt::format("roller.passes={}", opt.passes)));
      axes_json += (axes_json.empty() ? "" : ", ") + json_string(fmt::format("roller.passes={}", opt.passes));
    }
    // the beds: the scene's own seed (the one its tests run) and the next ones
    const long long seed0 = static_cast<long long>(parse_scene(read_text_file(sw.base_scene), sw.base_scene).engine.seed);
    const int study_beds = opt.beds > 0 ? opt.beds : (st.beds > 0 ? st.beds : beds);
    std::string seeds;
    for (int b = 0; b < study_beds; ++b) seeds += fmt::format("{}{}", b ? "," : "", seed0 + b);
    sw.axes.push_back(parse_axis("scene.seed=" + seeds));
    fmt::print("\n[{}] {}: {}\n", st.name, st.scene, st.about);
    std::fflush(stdout);
    const auto t0 = std::chrono::steady_clock::now();
    const int rc = run_sweep(sw);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    worst = std::max(worst, rc == 1 ? 10 : rc);  // a failure outranks a stop
    json += fmt::format("{}\n    {{\"name\": {}, \"scene\": {}, \"about\": {}, \"axes\": [{}], \"beds\": {}, \"dir\": {}, \"exit\": {}, \"wall_seconds\": {:.1f}}}",
                        k ? "," : "", json_string(st.name), json_string(sw.base_scene), json_string(st.about), axes_json, study_beds, json_string(st.name), rc,
                        wall);
  }
  json += "\n  ],\n  \"commands\": [";
  if (!opt.ci) {
    // the other verbs a full reproduction needs (seed 002 Fig. 5: the biaxial calibration), as child processes
    const std::string self = fs::read_symlink("/proc/self/exe").string();
    for (std::size_t k = 0; k < plan->full_commands.size(); ++k) {
      const auto& c = plan->full_commands[k];
      const std::string dir = (out / c[0]).string();
      const std::string cmd = fmt::format("{} {} {} --out {} > {}/log.txt 2>&1", shell_quote(self), c[0], shell_quote(opt.scenes_dir + "/" + c[1]), shell_quote(dir), shell_quote(dir));
      fs::create_directories(dir);
      fmt::print("\n[{}] {}\n", c[0], cmd);
      std::fflush(stdout);
      const int rc = std::system(cmd.c_str());
      if (rc != 0) worst = std::max(worst, 10);
      json += fmt::format("{}\n    {{\"verb\": {}, \"scene\": {}, \"dir\": {}, \"exit\": {}}}", k ? "," : "", json_string(c[0]), json_string(c[1]), json_string(c[0]), rc);
    }
  }
  json += "\n  ]\n}\n";
  {
    std::ofstream f(out / "reproduce.json");
    f << json;
  }
  const std::string cmd = fmt::format("{} {} {}", python(), shell_quote(std::string(ROLLERDEM_SCRIPTS_DIR) + "/reproduce.py"), shell_quote(out.string()));
  fmt::print("\nreport: {}\n", cmd);
  std::fflush(stdout);
  const int st = std::system(cmd.c_str());
  const int rc = WIFEXITED(st) ? WEXITSTATUS(st) : 1;
  if (rc != 0 && rc != 3) {
    fmt::print(stderr, "error: reproduce: the report script failed ({}, exit {}): its message is above (it needs Debian's python3-h5py, "
               "python3-matplotlib and python3-numpy)\n", cmd, rc);
    return 1;
  }
  if (worst >= 10) return 1;
  if (worst == 4) return 4;
  return rc;  // 3 when a trend does not hold
}

}  // namespace rd::app
