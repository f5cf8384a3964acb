#include "apps/plan.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>
#include <toml.hpp>

#include "apps/sweep.hpp"
#include "core/scene.hpp"
#include "core/scene_checks.hpp"

namespace fs = std::filesystem;

namespace rd::app {
namespace {

double mean_of(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size()); }
double variance_of(const std::vector<double>& v) {
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return s / static_cast<double>(v.size() - 1);
}

// One setting: its scene text and, for the float setting, the build that runs it.
struct Setting {
  std::string label, slug, text, program, note;
  double dt = 0;  // the step its scene runs with (s)
  std::vector<double> values, wall_seconds, particle_steps;
  int members = 0, failed = 0;  // members asked for; members that did not complete (unstable, escaped)
  Judgement j;
};

// The contacts' stiffness keys: the linear law's kn and ks (N/m), the Hertz law's emod or young (Pa).
constexpr const char* kStiffnessKeys[] = {"kn", "ks", "emod", "young"};

// The scene text with every stiffness of the contacts that `pick` selects (by their two material names) divided by
// factor; damping ratios stay, so the contacts' restitution does.
template <class Pick> std::string soften(const std::string& text, const std::string& path, double factor, Pick&& pick) {
  std::istringstream in(text);
  toml::value root = toml::parse(in, path);
  for (auto& c : root.as_table().at("contact").as_array()) {
    const auto& pair = c.as_table().at("pair").as_array();
    if (!pick(pair[0].as_string().str, pair[1].as_string().str)) continue;
    for (const char* k : kStiffnessKeys) {
      auto& t = c.as_table();
      if (!t.count(k)) continue;
      const toml::value& v = t.at(k);
      const double x = v.is_integer() ? static_cast<double>(v.as_integer()) : v.as_floating();
      t[k] = toml::value(x / factor);
    }
  }
  std::ostringstream o;
  o << toml::format(root);
  return o.str();
}

// The stiffness of the first contact that `pick` selects, with its key ("" when none): kn for the linear law, else
// emod or young.
template <class Pick> std::pair<std::string, double> stiffness_of(const std::string& text, const std::string& path, Pick&& pick) {
  std::istringstream in(text);
  const toml::value root = toml::parse(in, path);
  for (const auto& c : root.as_table().at("contact").as_array()) {
    const auto& pair = c.as_table().at("pair").as_array();
    if (!pick(pair[0].as_string().str, pair[1].as_string().str)) continue;
    for (const char* k : {"kn", "emod", "young"})
      if (c.as_table().count(k)) {
        const toml::value& v = c.as_table().at(k);
        return {k, v.is_integer() ? static_cast<double>(v.as_integer()) : v.as_floating()};
      }
  }
  return {"", 0.0};
}

std::string slug_of(const std::string& label) {
  std::string s;
  for (char c : label) {
    if (std::isalnum(static_cast<unsigned char>(c))) s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    else if (c == '.') s += 'p';
    else if (!s.empty() && s.back() != '-') s += '-';
  }
  while (!s.empty() && s.back() == '-') s.pop_back();
  return s;
}

bool wanted(const PlanOptions& opt, const std::string& family) {
  return opt.only.empty() || std::find(opt.only.begin(), opt.only.end(), family) != opt.only.end();
}

// The settings the scene admits: the reference (half its step) and the default first.
std::vector<Setting> settings_of(const PlanOptions& opt, const std::string& base, std::vector<std::string>& skipped) {
  const Scene sc = parse_scene(base, opt.scene);
  const TimestepChoice c0 = check_scene(sc);
  std::vector<Setting> out;
  // follow_limit: with a fixed run.dt, the setting's step is the scene's scaled as the hard limit moves (with
  // "auto" the scene recomputes it)
  auto add = [&](const std::string& label, std::string text, bool follow_limit, const std::string& program = "", const std::string& note = "") {
    try {
      if (follow_limit && !sc.dt_auto) {
        const Scene probe = parse_scene(set_scene_key(text, opt.scene, "run.dt", "\"auto\""), opt.scene);
        const double limit = check_scene(probe).report.hard_limit;
        text = set_scene_key(text, opt.scene, "run.dt", fmt::format("{:.6g}", sc.dt_fixed * limit / c0.report.hard_limit));
      }
      const TimestepChoice c = check_scene(parse_scene(text, opt.scene));
      Setting st;
      st.label = label;
      st.slug = slug_of(label);
      st.text = text;
      st.program = program;
      st.note = note;
      st.dt = c.dt;
      out.push_back(st);
    } catch (const SceneError& e) {
      skipped.push_back(fmt::format("{}: refused by the scene checks: {}", label, e.what()));
    }
  };
  auto with_step = [&](double f) {
    return sc.dt_auto ? set_scene_key(base, opt.scene, "run.safety", fmt::format("{:.6g}", sc.dt_safety * f))
                      : set_scene_key(base, opt.scene, "run.dt", fmt::format("{:.6g}", sc.dt_fixed * f));
  };
  add(sc.dt_auto ? fmt::format("reference: safety {:g}", sc.dt_safety / 2) : fmt::format("reference: dt {:.4g} s", sc.dt_fixed / 2), with_step(0.5), false);
  add("default", base, false);
  if (wanted(opt, "dt"))
    for (double f : {1.5, 2.0}) {
      if (sc.dt_auto && sc.dt_safety * f > 1.0) {
        skipped.push_back(fmt::format("dt x {:g}: safety {:g} would exceed 1 (the hard limit)", f, sc.dt_safety * f));
        continue;
      }
      add(fmt::format("dt x {:g}", f), with_step(f), false);
    }
  if (wanted(opt, "stiffness"))
    for (double f : {4.0, 16.0}) add(fmt::format("k / {:g} with its step", f), soften(base, opt.scene, f, [](const std::string&, const std::string&) { return true; }), true);
  if (wanted(opt, "drum")) {
    if (!sc.roller) {
      skipped.push_back("drum contact: the scene has no roller");
    } else {
      const std::string drum = sc.materials[sc.engine.walls[sc.roller->wall].material];
      auto on_drum = [&](const std::string& a, const std::string& b) { return a == drum || b == drum; };
      auto between_grains = [&](const std::string& a, const std::string& b) { return a != drum && b != drum; };
      const auto [kd_key, kd] = stiffness_of(base, opt.scene, on_drum);
      const auto [kg_key, kg] = stiffness_of(base, opt.scene, between_grains);
      if (kd_key.empty() || kg_key.empty() || kd_key != kg_key)
        skipped.push_back(fmt::format("drum contact: the drum's and the grains' laws differ ({} against {})", kd_key, kg_key));
      else if (kd <= 10.0 * kg)
        skipped.push_back(fmt::format("drum contact: its {} ({:g}) is not far above the grains' ({:g})", kd_key, kd, kg));
      else
        for (double times : {10.0, 3.0})
          add(fmt::format("drum {} = {:g} x grains'", kd_key, times), soften(base, opt.scene, kd / (times * kg), on_drum), true, "",
              fmt::format("drum {} {:g} -> {:g}", kd_key, kd, times * kg));
    }
  }
  if (wanted(opt, "float")) {
    if (opt.float_program.empty()) skipped.push_back("pair data float: give --float-rollerdem (a -DROLLERDEM_PAIR_PRECISION=float build)");
    else add("pair data float", base, false, opt.float_program);
  }
  return out;
}

// Runs (or completes) the setting's ensemble of `members` beds and reads its values.
bool run_members(const PlanOptions& opt, Setting& s) {
  const fs::path scene = fs::path(opt.out_dir) / "settings" / (s.slug + ".toml");
  {
    std::ofstream f(scene);
    f << s.text;
  }
  SweepOptions sw;
  sw.base_scene = scene.string();
  sw.out_dir = (fs::path(opt.out_dir) / "runs" / s.slug).string();
  std::string seeds;
  for (int k = 1; k <= s.members; ++k) seeds += (k > 1 ? "," : "") + std::to_string(k);
  sw.axes = {parse_axis("scene.seed=" + seeds)};
  sw.jobs = opt.jobs;
  sw.threads = opt.threads;
  sw.plot = false;
  sw.program = s.program;
  fmt::print("plan: {} ({} members)\n", s.label, s.members);
  const int rc = run_sweep(sw);
  std::ifstream f(fs::path(sw.out_dir) / "summary.csv");
  std::string line;
  std::getline(f, line);
  const std::vector<std::string> head = split_csv_line(line);
  auto col = [&](const std::string& name) {
    const auto it = std::find(head.begin(), head.end(), name);
    return it == head.end() ? -1 : static_cast<int>(it - head.begin());
  };
  const int q = col(opt.quantity), st = col("status"), w = col("wall_seconds"), n = col("steps"), p = col("particles");
  s.values.clear();
  s.wall_seconds.clear();
  s.particle_steps.clear();
  s.failed = 0;
  if (q < 0 && w < 0) {  // no member completed: the summary has no result columns
    s.failed = s.members;
    return false;
  }
  if (q < 0) {
    std::string known;
    for (const auto& h : head)
      if (h != "case" && h != "status" && h != "hash" && h != "result" && h != "state_hash" && h != "scene.seed") known += (known.empty() ? "" : ", ") + h;
    throw SceneError(fmt::format("plan: --quantity '{}' is not in the runs' summary (this scene gives: {})", opt.quantity, known));
  }
  while (std::getline(f, line)) {
    const std::vector<std::string> cells = split_csv_line(line);
    if (static_cast<int>(cells.size()) <= std::max({q, st, w, n, p}) || cells[st] != "complete") {
      ++s.failed;
      continue;
    }
    s.values.push_back(std::stod(cells[q]));
    s.wall_seconds.push_back(std::stod(cells[w]));
    s.particle_steps.push_back(std::stod(cells[n]) * std::stod(cells[p]));
  }
  return rc == 0;
}

}  // namespace

Judgement judge(const std::vector<double>& setting, const std::vector<double>& reference, double tolerance) {
  Judgement j;
  if (setting.size() < 2 || reference.size() < 2) {  // no spread to judge by
    if (!setting.empty()) j.mean = mean_of(setting);
    if (!setting.empty() && !reference.empty()) j.difference = j.mean - mean_of(reference);
    j.verdict = "undecided";
    return j;
  }
  j.mean = mean_of(setting);
  j.difference = j.mean - mean_of(reference);
  j.std_error = std::sqrt(variance_of(setting) / static_cast<double>(setting.size()) + variance_of(reference) / static_cast<double>(reference.size()));
  const bool resolved = j.std_error < tolerance / 3.0;
  j.accepted = resolved && std::fabs(j.difference) + 2.0 * j.std_error < tolerance;
  j.settled = resolved || std::fabs(j.difference) - 2.0 * j.std_error >= tolerance;
  j.verdict = j.accepted ? "accepted" : j.settled ? "rejected" : "undecided";
  return j;
}

void parse_tolerance(const std::string& text, PlanOptions& opt) {
  std::string t = text;
  opt.relative = !t.empty() && t.back() == '%';
  if (opt.relative) t.pop_back();
  double v = 0;
  try {
    std::size_t used = 0;
    v = std::stod(t, &used);
    if (used != t.size()) throw std::invalid_argument("");
  } catch (const std::exception&) {
    v = -1;
  }
  if (!(v > 0) || !std::isfinite(v) || (opt.relative && v >= 100))
    throw SceneError(fmt::format("plan: --tolerance '{}': give a number > 0 in the quantity's units, or N% with 0 < N < 100", text));
  opt.tolerance = opt.relative ? v / 100.0 : v;
}

int run_plan(const PlanOptions& opt) {
  if (opt.quantity.empty()) throw SceneError("plan: give --quantity (a column of the run summary, e.g. settlement_0mm)");
  if (opt.members < 4) throw SceneError(fmt::format("plan: --members {}: at least 4 per setting", opt.members));
  if (opt.max_members < opt.members || opt.max_members > 256)
    throw SceneError(fmt::format("plan: --max-members {}: allowed {} to 256", opt.max_members, opt.members));
  for (const auto& o : opt.only)
    if (o != "dt" && o != "stiffness" && o != "drum" && o != "float") throw SceneError(fmt::format("plan: --only '{}': one of dt, stiffness, drum, float", o));
  const std::string base = read_text_file(opt.scene);
  std::vector<std::string> skipped;
  std::vector<Setting> settings = settings_of(opt, base, skipped);
  if (settings.size() < 2 || settings[0].label.rfind("reference", 0) != 0 || settings[1].label != "default")
    throw SceneError(fmt::format("plan: {}: the reference (half the step) or the default is refused by the scene checks", opt.scene));
  fs::create_directories(fs::path(opt.out_dir) / "settings");
  for (const auto& s : skipped) fmt::print("plan: skipped {}\n", s);

  bool ok = true;
  double tol = opt.tolerance;
  for (auto& s : settings) s.members = opt.members;
  // rounds: the reference first (a relative tolerance needs its mean), then every setting not yet settled, with
  // twice the members, until all are settled or at the cap
  std::vector<bool> due(settings.size(), true);
  for (int round = 0;; ++round) {
    for (std::size_t k = 0; k < settings.size(); ++k)
      if (due[k]) ok = run_members(opt, settings[k]) && ok;
    if (settings[0].values.size() < 2) throw SceneError("plan: fewer than 2 reference members completed (see runs/*/summary.csv)");
    tol = opt.relative ? opt.tolerance * std::fabs(mean_of(settings[0].values)) : opt.tolerance;
    bool more = false;
    std::fill(due.begin(), due.end(), false);
    for (std::size_t k = 1; k < settings.size(); ++k) {
      Setting& s = settings[k];
      s.j = judge(s.values, settings[0].values, tol);
      if (s.failed > 0) {  // a setting under which a bed goes unstable or escapes is no saving
        s.j.accepted = false;
        s.j.settled = true;
        s.j.verdict = fmt::format("rejected: {} of {} members failed", s.failed, s.members);
      }
      if (!s.j.settled && s.members < opt.max_members) {
        s.members = std::min(opt.max_members, 2 * s.members);
        due[k] = more = true;
      }
    }
    if (!more) break;
    // the reference grows with the largest ensemble it is compared with
    int need = 0;
    for (std::size_t k = 1; k < settings.size(); ++k)
      if (due[k]) need = std::max(need, settings[k].members);
    if (need > settings[0].members) {
      settings[0].members = need;
      due[0] = true;
    }
    fmt::print("plan: round {}: {} setting(s) not settled, members raised\n", round + 1, std::count(due.begin() + 1, due.end(), true));
  }

  // the table: cost relative to the default (its mean run-phase wall time and particle-steps)
  const Setting& def = settings[1];
  const double t_def = mean_of(def.wall_seconds), ps_def = mean_of(def.particle_steps);
  const double ref_mean = mean_of(settings[0].values);
  std::string csv = "setting,members,failed,dt_s,mean,difference,std_error,bound,verdict,time_vs_default,particle_steps_vs_default,speed_up,tolerance,note\n";
  std::string md = fmt::format("# Error-budget plan for {}\n\nQuantity `{}`, tolerance T = {:.4g}{} (reference mean {:.6g} over {} members). A setting is "
                               "accepted when the standard error of its difference from the reference is below T/3 and |difference| + 2 SE < T.\n\n"
                               "| setting | members (failed) | dt (s) | mean | difference | SE | abs(diff) + 2 SE | verdict | run time / default | particle-steps / default | speed-up |\n"
                               "|---|---|---|---|---|---|---|---|---|---|---|\n",
                               opt.scene, opt.quantity, tol, opt.relative ? fmt::format(" ({:g} % of the reference mean)", 100 * opt.tolerance) : "",
                               ref_mean, settings[0].values.size());
  for (std::size_t k = 0; k < settings.size(); ++k) {
    Setting& s = settings[k];
    if (k == 0) {
      s.j.mean = ref_mean;
      s.j.verdict = "reference";
    }
    const double tr = s.wall_seconds.empty() ? NAN : mean_of(s.wall_seconds) / t_def;
    const double pr = s.particle_steps.empty() ? NAN : mean_of(s.particle_steps) / ps_def;
    const double bound = std::fabs(s.j.difference) + 2.0 * s.j.std_error;
    csv += fmt::format("{},{},{},{:.6g},{:.8g},{:.6g},{:.6g},{:.6g},{},{:.4g},{:.4g},{:.4g},{:.6g},{}\n", s.label, s.values.size(), s.failed, s.dt, s.j.mean,
                       s.j.difference, s.j.std_error, bound, s.j.verdict, tr, pr, 1.0 / tr, tol, s.note);
    md += fmt::format("| {} | {}{} | {:.4g} | {:.6g} | {:+.3g} | {:.3g} | {:.3g} | {} | {:.3f} | {:.3f} | {:.2f} |\n", s.label, s.values.size(),
                      s.failed ? fmt::format(" ({})", s.failed) : "", s.dt, s.j.mean,
                      s.j.difference, s.j.std_error, bound, s.j.verdict, tr, pr, 1.0 / tr);
  }
  std::vector<const Setting*> accepted;
  for (std::size_t k = 2; k < settings.size(); ++k)
    if (settings[k].j.accepted) accepted.push_back(&settings[k]);
  std::sort(accepted.begin(), accepted.end(), [](const Setting* a, const Setting* b) { return mean_of(a->wall_seconds) < mean_of(b->wall_seconds); });
  md += fmt::format("\nThe default itself: {} (difference {:+.3g} +- {:.3g}, 1 SE).\n", def.j.verdict, def.j.difference, def.j.std_error);
  if (settings[0].failed > 0) md += fmt::format("Warning: {} reference member(s) failed; the reference mean is over the rest.\n", settings[0].failed);
  if (accepted.empty()) md += "No setting is accepted: keep the default, or raise --max-members where settings are undecided.\n";
  else
    for (const Setting* s : accepted)
      md += fmt::format("- accepted: **{}**, {:.2f}x the default's speed, difference {:+.3g} +- {:.3g} (1 SE){}\n", s->label, t_def / mean_of(s->wall_seconds),
                        s->j.difference, s->j.std_error, s->note.empty() ? "" : " (" + s->note + ")");
  for (const auto& s : skipped) md += "- skipped: " + s + "\n";
  md += "\nRun time is the mean wall time of a member's run from its bed, prepared once and loaded (the summary's wall_seconds: the load "
        "and the run phase), so it depends on what else the machine ran; the particle-steps do not.\n";
  {
    std::ofstream(fs::path(opt.out_dir) / "plan.csv") << csv;
    std::ofstream(fs::path(opt.out_dir) / "plan.md") << md;
  }
  fmt::print("\n{}\nplan: {} and plan.csv in {}\n", md, "plan.md", opt.out_dir);
  if (opt.plot) {
    const std::string cmd = fmt::format("{} '{}/plot.py' --plan '{}'", python(), ROLLERDEM_SCRIPTS_DIR, (fs::path(opt.out_dir) / "plan.csv").string());
    std::fflush(stdout);
    if (std::system(cmd.c_str()) != 0) fmt::print(stderr, "plan: the plot failed ({})\n", cmd);
  }
  return ok ? 0 : 1;
}

}  // namespace rd::app
