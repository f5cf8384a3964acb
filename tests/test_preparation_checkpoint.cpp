// Preparation checkpoints (core/specimen.hpp PreparationCheckpoint): a multi-stage preparation stopped at the
// wall-clock limit after a stage goes on from that stage's checkpoint and ends bitwise as the uninterrupted one; a
// checkpoint of another specimen is not used; a preparation's checkpoint is not taken for a prepared specimen; a
// sweep's specimen stopped in its preparation goes on from its last stage when the sweep runs again.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "apps/sweep.hpp"  // split_csv_line
#include "core/scene.hpp"
#include "core/simulation.hpp"

using namespace rd;
namespace fs = std::filesystem;

namespace {

// Three layers of discs dropped one after the other into a 100 mm wide box, each tamped (seed 004's recipe in 2D,
// small): every stage settles, so every stage writes a checkpoint.
std::string layered_scene(int seed) {
  std::string s = "[scene]\ndimension = 2\nseed = " + std::to_string(seed) + "\n[domain]\nlo = [0.0, 0.0]\nhi = [0.1, 0.3]\n";
  s += "[[material]]\nname = \"sand\"\ndensity = 2650.0\n";
  s += "[[contact]]\npair = [\"sand\", \"sand\"]\nmodel = \"linear\"\nkn = 1e5\nks = 1e5\nmu = 0.5\nbeta_n = 0.3\nbeta_s = 0.3\n";
  for (const char* w : {"point = [0.0, 0.0]\nnormal = [0.0, 1.0]", "point = [0.0, 0.0]\nnormal = [1.0, 0.0]", "point = [0.1, 0.0]\nnormal = [-1.0, 0.0]"})
    s += std::string("[[wall]]\ntype = \"plane\"\n") + w + "\nmaterial = \"sand\"\n";
  for (int k = 0; k < 3; ++k)  // each layer placed in the same box above the bed, as seed 004's scene does
    s += "[[particles]]\nname = \"layer" + std::to_string(k) + "\"\nmaterial = \"sand\"\nstage = " + std::to_string(k) +
         "\nplacement = \"dense\"\nregion_lo = [0.0, 0.1]\nregion_hi = [0.1, 0.13]\nfill = 0.4\nradius_min = 0.002\nradius_max = 0.003\n";
  s += "[tamping]\nstroke = 0.004\nspeed = 0.04\nduration = 0.2\n";
  s += "[deposition]\nmax_time = 3.0\nmin_time = 0.05\nke_per_particle = 1e-8\nlocal_damping = 0.7\n";
  s += "[run]\ntime = 0.0\ndt = \"auto\"\n";
  return s;
}

RunSummary prepare(const std::string& text, const std::string& checkpoint, double max_wall) {
  RunOptions opt;
  opt.quiet = true;
  opt.write_output = false;
  opt.prepare_only = true;
  opt.checkpoint_file = checkpoint;
  opt.max_wall_seconds = max_wall;
  Simulation sim(parse_scene(text, "layers.toml"), opt);
  return sim.run();
}

}  // namespace

TEST_CASE("a layered preparation stopped after a stage goes on from its checkpoint and ends bitwise as the uninterrupted one", "[specimen][restart]") {
  const fs::path dir = fs::temp_directory_path() / ("rollerdem_test_prep_ck_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string ck = (dir / "checkpoint").string(), text = layered_scene(11);

  const RunSummary whole = prepare(text, "", 0.0);
  REQUIRE(whole.tampings.size() == 3);
  REQUIRE(whole.complete);

  // a limit already passed: the preparation stops after its first stage, with that stage's checkpoint written
  const RunSummary first = prepare(text, ck, 1e-9);
  CHECK_FALSE(first.complete);
  CHECK(first.tampings.size() == 1);
  REQUIRE(fs::exists(ck + ".prep"));

  // the same checkpoint, no limit: stages 1 and 2 prepared after the loaded stage 0
  const RunSummary rest = prepare(text, ck, 0.0);
  CHECK(rest.complete);
  CHECK(rest.preparation_stages_loaded == 1);
  REQUIRE(rest.tampings.size() == 3);
  CHECK(rest.state_hash == whole.state_hash);
  for (std::size_t k = 0; k < 3; ++k) {  // the loaded stage's report as written, the others as prepared again
    CHECK(rest.tampings[k].strokes == whole.tampings[k].strokes);
    CHECK(rest.tampings[k].porosity == whole.tampings[k].porosity);
    CHECK(rest.tampings[k].min_peak_pressure == whole.tampings[k].min_peak_pressure);
  }

  // once more: every stage from the checkpoint written after the last one
  const RunSummary again = prepare(text, ck, 0.0);
  CHECK(again.preparation_stages_loaded == 3);
  CHECK(again.state_hash == whole.state_hash);

  // another specimen (another seed) does not take it: prepared from the first stage
  const RunSummary other = prepare(layered_scene(12), ck, 0.0);
  CHECK(other.preparation_stages_loaded == 0);
  CHECK(other.state_hash != whole.state_hash);

  // nor does --load-prepared take a preparation's checkpoint for a prepared specimen
  RunOptions opt;
  opt.quiet = true;
  opt.write_output = false;
  opt.load_prepared = ck + ".prep";
  Simulation sim(parse_scene(text, "layers.toml"), opt);
  CHECK_THROWS_WITH(sim.run(), Catch::Contains("preparation's checkpoint"));
  fs::remove_all(dir);
}

TEST_CASE("sweep: a specimen whose layered preparation stops at --max-hours goes on from its last stage on a rerun, ending as the uninterrupted sweep",
          "[specimen][restart][sweep]") {
  const fs::path dir = fs::temp_directory_path() / ("rollerdem_test_prep_sweep_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "whole");
  fs::create_directories(dir / "cut");
  const fs::path scene = dir / "layers.toml";
  std::ofstream(scene) << layered_scene(11);
  auto sweep = [&](const std::string& extra, const fs::path& out, const std::string& log) {
    const std::string cmd = std::string(ROLLERDEM_BINARY) + " sweep " + scene.string() + " --axis run.time=0.01 --jobs 1 --case-threads 1 --no-plot " +
                            extra + " --out " + out.string() + " > " + (out / log).string() + " 2>&1";
    return std::system(cmd.c_str());
  };
  auto slurp = [](const fs::path& p) {
    std::ifstream f(p);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  };
  auto column = [&](const fs::path& summary, const std::string& name) {
    std::ifstream f(summary);
    std::string h, v;
    std::getline(f, h);
    std::getline(f, v);
    const auto hs = rd::app::split_csv_line(h), vs = rd::app::split_csv_line(v);
    for (std::size_t k = 0; k < hs.size() && k < vs.size(); ++k)
      if (hs[k] == name) return vs[k];
    return std::string("(none)");
  };
  REQUIRE(sweep("", dir / "whole", "log.txt") == 0);
  const std::string whole = column(dir / "whole" / "summary.csv", "state_hash");

  const std::string ckpt = " --checkpoint-minutes 10";
  CHECK(WEXITSTATUS(sweep(ckpt + " --max-hours 1e-9", dir / "cut", "log.txt")) == 4);  // stopped after the first stage
  INFO(slurp(dir / "cut" / "log.txt") << slurp(dir / "cut" / "summary.csv"));
  CHECK(column(dir / "cut" / "summary.csv", "status") == "stopped");
  CHECK(slurp(dir / "cut" / "log.txt").find("the preparation of its specimen") != std::string::npos);
  REQUIRE(sweep(ckpt, dir / "cut", "log2.txt") == 0);
  INFO(slurp(dir / "cut" / "log2.txt"));
  CHECK(column(dir / "cut" / "summary.csv", "status") == "complete");
  CHECK(column(dir / "cut" / "summary.csv", "state_hash") == whole);
  bool went_on = false;  // the specimen's second preparation read stage 0 from its checkpoint
  for (const auto& e : fs::directory_iterator(dir / "cut" / "specimens"))
    if (e.is_directory()) went_on = went_on || slurp(e.path() / "log.txt").find("stages 0-0 of 3 from the checkpoint") != std::string::npos;
  CHECK(went_on);
  fs::remove_all(dir);
}
