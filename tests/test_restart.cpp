// Prepared specimens and restarts: a run started from the state saved at the end of deposition ends bitwise
// identical to the uninterrupted run (contact and wall history, neighbour list, machine); a state of another
// specimen or a damaged file is refused. The sweep verb prepares one specimen for cases that share it, skips
// complete cases on a rerun and writes its summary; the plot command draws a run.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "apps/sweep.hpp"
#include "core/io/h5_export.hpp"
#include "core/io/state_file.hpp"
#include "core/scene.hpp"
#include "core/simulation.hpp"
#include "kernels/engine.hpp"
#include "tests/h5_read.hpp"
#include "tests/helpers.hpp"

using namespace rd;
namespace fs = std::filesystem;

namespace {

const std::string kScene = std::string(ROLLERDEM_SOURCE_DIR) + "/tests/scenes/restart.toml";

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rollerdem_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

RunSummary run(const Scene& s, const fs::path& out, const std::string& save = "", const std::string& load = "", bool prepare_only = false) {
  RunOptions o;
  o.quiet = true;
  o.out_dir = out.string();
  o.save_prepared = save;
  o.load_prepared = load;
  o.prepare_only = prepare_only;
  Simulation sim(s, o);
  return sim.run();
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream b;
  b << f.rdbuf();
  return b.str();
}

// `rollerdem sweep ARGS --out DIR`, its output in DIR/log.txt (or `log`); the exit status.
int sweep(const std::string& args, const fs::path& dir, const std::string& log = "log.txt") {
  const std::string cmd = std::string(ROLLERDEM_BINARY) + " sweep " + args + " --out " + dir.string() + " > " + (dir / log).string() + " 2>&1";
  return std::system(cmd.c_str());
}

// The lines of a file: a sweep's summary.csv is the header, then a row per case.
std::vector<std::string> lines(const fs::path& p) {
  std::vector<std::string> out;
  std::ifstream f(p);
  for (std::string l; std::getline(f, l);) out.push_back(l);
  return out;
}

// As if the run writing `h5` had been killed in a flush: its first 64 bytes overwritten, 100 appended, and its
// rollback journal (core/io/h5_journal.cpp: header {magic, version, base}, records {tag, offset, length} + old
// bytes) beside it. Returns the file's bytes before, which a rollback must give back exactly.
std::string crash_in_a_flush(const fs::path& h5) {
  const std::string before = slurp(h5);
  const std::uint64_t head[3] = {0x4c4e524a35484452ULL, 1, before.size()}, rec[3] = {0x3130434552354852ULL, 0, 64};
  std::ofstream j(h5.string() + "-journal", std::ios::binary);
  j.write(reinterpret_cast<const char*>(head), sizeof head).write(reinterpret_cast<const char*>(rec), sizeof rec).write(before.data(), 64);
  std::fstream f(h5, std::ios::binary | std::ios::in | std::ios::out);
  f.write(std::string(64, '\0').data(), 64);
  f.seekp(0, std::ios::end);
  f.write(std::string(100, 'x').data(), 100);
  return before;
}

}  // namespace

TEST_CASE("a run from a saved prepared specimen ends bitwise identical to the uninterrupted run", "[restart]") {
  const fs::path dir = fresh_dir("restart");
  const Scene s = load_scene(kScene);
  const std::string state = (dir / "bed.state").string();
  const RunSummary a = run(s, dir / "a", state);
  REQUIRE(fs::exists(state));
  const RunSummary b = run(s, dir / "b", "", state);
  CHECK(a.passes == 2);
  CHECK(b.passes == 2);
  CHECK(b.steps == a.steps);
  CHECK(b.sim_time == a.sim_time);
  CHECK(b.state_hash == a.state_hash);
  CHECK(b.energy.dissipated() == a.energy.dissipated());  // accumulators carried over, bit for bit
  CHECK(b.settlement == a.settlement);
  CHECK(b.work_excitation == a.work_excitation);
  CHECK(b.deposition_time == a.deposition_time);
  CHECK(a.settlement.at(0) > 0.0);  // the drum did settle the bed

  // prepare-only stops at the end of deposition with the same state
  const RunSummary p = run(s, dir / "p", (dir / "again.state").string(), "", true);
  CHECK(p.sim_time == a.deposition_time);
  CHECK(p.passes == 0);
  const io::SavedState s1 = io::read_state_file(state), s2 = io::read_state_file((dir / "again.state").string());
  REQUIRE(s1.engine.blocks.size() == s2.engine.blocks.size());
  for (std::size_t k = 0; k < s1.engine.blocks.size(); ++k) CHECK(s1.engine.blocks[k].second.bytes == s2.engine.blocks[k].second.bytes);

  // the machine does not shape the specimen: another frequency loads the same state
  const Scene f = parse_scene(set_scene_key(s.text, s.path, "roller.frequency", "25.0"), "f.toml");
  CHECK(specimen_text(f.text, f.path) == specimen_text(s.text, s.path));
  CHECK(run(f, dir / "f", "", state).passes == 2);

  // another bed is refused, naming the file and the cause
  const Scene other = parse_scene(set_scene_key(s.text, s.path, "particles[0].count", "240"), "other.toml");
  try {
    run(other, dir / "o", "", state);
    FAIL("a state of another specimen was accepted");
  } catch (const SceneError& e) {
    CHECK(std::string(e.what()).find("not the one scene") != std::string::npos);
    CHECK(std::string(e.what()).find("bed.state") != std::string::npos);
  }
  // a damaged file is refused
  {
    std::fstream fh(state, std::ios::in | std::ios::out | std::ios::binary);
    fh.seekp(200);
    fh.put('\x7f');
  }
  CHECK_THROWS_WITH(run(s, dir / "d", "", state), Catch::Contains("checksum"));
  fs::remove_all(dir);
}

// Breakable grains: their step is fitted to the triangles' hard limit during the preparation (fit_polygon_step); a
// run from the saved specimen must take the same step, not the discs' estimate that the scene alone gives (about
// 40 x larger here, where the loaded bed blew up), and end as the uninterrupted run does.
TEST_CASE("breakable grains: a run from a saved prepared specimen takes the polygon step and ends bitwise identical", "[restart][polygon]") {
  const fs::path dir = fresh_dir("restart_breakable");
  const Scene s = load_scene(std::string(ROLLERDEM_SOURCE_DIR) + "/tests/scenes/breakable_determinism.toml");
  const std::string state = (dir / "bed.state").string();
  const RunSummary a = run(s, dir / "a", state);
  REQUIRE(fs::exists(state));
  const RunSummary b = run(s, dir / "b", "", state);
  CHECK(b.steps == a.steps);
  CHECK(b.sim_time == a.sim_time);
  CHECK(b.state_hash == a.state_hash);
  CHECK(b.energy.diss_bond == a.energy.diss_bond);
  fs::remove_all(dir);
}

TEST_CASE("saved states carry a layout version: another build's state of the same layout loads, another layout is refused saying why",
          "[restart]") {
  const fs::path dir = fresh_dir("layout");
  const Scene s = load_scene(kScene);
  const std::string state = (dir / "bed.state").string(), other = (dir / "other.state").string(), future = (dir / "future.state").string();
  (void)run(s, dir / "p", state, "", true);
  io::SavedState st = io::read_state_file(state);
  CHECK(st.layout == io::kStateLayout);
  st.git_revision = "0000000 (another build)";
  io::write_state_file(other, st);
  const RunSummary a = run(s, dir / "a", "", state), b = run(s, dir / "b", "", other);
  CHECK(b.state_hash == a.state_hash);  // (this build's code runs both)
  st.layout = io::kStateLayout + 1;
  io::write_state_file(future, st);
  CHECK_THROWS_WITH(run(s, dir / "f", "", future), Catch::Contains("with state layout " + std::to_string(io::kStateLayout + 1)) &&
                                                       Catch::Contains("reads layout " + std::to_string(io::kStateLayout)));
  fs::remove_all(dir);
}

TEST_CASE("a run resumed from a checkpoint mid-pass ends bitwise identical, machine state included", "[restart]") {
  const fs::path dir = fresh_dir("checkpoint");
  const Scene s = load_scene(kScene);
  const RunSummary a = run(s, dir / "a");
  RunOptions o;
  o.quiet = true;
  o.out_dir = (dir / "c").string();
  o.checkpoint_at = a.deposition_time + 0.23;  // during the first pass, the drum vibrating on the bed
  o.checkpoint_file = (dir / "run.ckpt").string();
  const RunSummary c = Simulation(s, o).run();
  REQUIRE(fs::exists(o.checkpoint_file));
  CHECK(c.state_hash == a.state_hash);  // writing a checkpoint changes nothing
  RunOptions r;
  r.quiet = true;
  r.out_dir = (dir / "r").string();
  r.resume = o.checkpoint_file;
  const RunSummary b = Simulation(s, r).run();
  CHECK(b.steps == a.steps);
  CHECK(b.passes == a.passes);
  CHECK(b.state_hash == a.state_hash);
  CHECK(b.work_excitation == a.work_excitation);  // the machine's cumulative works, bit for bit
  CHECK(b.sinkage == a.sinkage);
  CHECK(b.settlement == a.settlement);
  CHECK(b.settlement_by_pass == a.settlement_by_pass);
  // resumed with the machine's step in a kernel on the engine's own copy (a device's path): the restored state reaches it
  Scene sk = s;
  sk.engine.machine_kernel = sk.engine.deferred_check = true;  // (and the check read a step late, as a device does)
  RunOptions rk = r;
  rk.out_dir = (dir / "rk").string();
  const RunSummary bk = Simulation(sk, rk).run();
  CHECK(bk.state_hash == a.state_hash);
  CHECK(bk.work_excitation == a.work_excitation);
  CHECK(bk.sinkage == a.sinkage);
  // resumed into the folder of the run it resumes: that run's file is kept as it was, the resumed one written beside it
  auto bytes = [](const fs::path& f) {
    std::ifstream in(f, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const fs::path original = fs::path(o.out_dir) / s.output_file;
  REQUIRE(fs::exists(original));
  // as if that run had been killed in a flush: the resumed run returns its file to its last flush
  const std::string before = crash_in_a_flush(original);
  REQUIRE(bytes(original) != before);
  RunOptions same = r;
  same.out_dir = o.out_dir;
  const RunSummary b2 = Simulation(s, same).run();
  CHECK(b2.state_hash == a.state_hash);
  CHECK(bytes(original) == before);
  CHECK_FALSE(fs::exists(original.string() + "-journal"));
  const fs::path resumed = fs::path(o.out_dir) / (original.stem().string() + ".resumed-1.h5");
  CHECK(b2.h5_path == resumed.string());
  CHECK(fs::exists(resumed));
  // a checkpoint is not a prepared specimen, and resumes only its own scene
  RunOptions l;
  l.quiet = true;
  l.out_dir = (dir / "l").string();
  l.load_prepared = o.checkpoint_file;
  CHECK_THROWS_WITH(Simulation(s, l).run(), Catch::Contains("use --resume"));
  const Scene f = parse_scene(set_scene_key(s.text, s.path, "roller.frequency", "25.0"), "f.toml");
  CHECK_THROWS_WITH(Simulation(f, r).run(), Catch::Contains("same scene only"));
  // its comments and layout are not the scene: they may change in between (a scene header corrected mid-run)
  const Scene commented = parse_scene("# a corrected header\n\n" + s.text + "\n# a closing remark\n", s.path);
  RunOptions again = r;
  again.out_dir = (dir / "c").string();
  CHECK(Simulation(commented, again).run().state_hash == a.state_hash);
  fs::remove_all(dir);
}

TEST_CASE("set_scene_key edits one key and refuses a missing table", "[restart][scene]") {
  const Scene s = load_scene(kScene);
  const Scene t = parse_scene(set_scene_key(s.text, s.path, "contact[1].mu", "0.25"), "t.toml");
  CHECK(t.engine.table.at(1).mu == 0.25);  // gravel-steel
  CHECK(t.engine.table.at(0).mu == 0.5);
  CHECK(t.roller->frequency == s.roller->frequency);
  CHECK_THROWS_WITH(set_scene_key(s.text, s.path, "machine.frequency", "20"), Catch::Contains("has no 'machine'"));
  CHECK_THROWS_WITH(set_scene_key(s.text, s.path, "contact[7].mu", "0.2"), Catch::Contains("no entry [7]"));
  CHECK_THROWS_WITH(set_scene_key(s.text, s.path, "roller.frequency", "fast"), Catch::Contains("not a TOML value"));
}

TEST_CASE("sweep: one specimen for a frequency axis, a summary row per case, complete cases skipped on a rerun", "[restart][sweep]") {
  const fs::path dir = fresh_dir("sweep");
  const std::string args = kScene + " --axis roller.frequency=10,20 --jobs 2 --case-threads 1";
  REQUIRE(sweep(args, dir) == 0);
  int specimens = 0;
  for (const auto& e : fs::directory_iterator(dir / "specimens")) specimens += e.path().extension() == ".state";
  CHECK(specimens == 1);
  const std::string csv = slurp(dir / "summary.csv");
  INFO(csv << slurp(dir / "log.txt"));
  const auto rows = lines(dir / "summary.csv");
  REQUIRE(rows.size() == 3);
  const std::string &header = rows[0], &r0 = rows[1], &r1 = rows[2];
  CHECK(header.rfind("case,status,roller.frequency,", 0) == 0);
  CHECK(header.find("final_band0_porosity") != std::string::npos);
  CHECK(header.find("settlement_0mm") != std::string::npos);
  CHECK(header.find("row_1_porosity") != std::string::npos);  // [[measure]] at the end
  CHECK(header.find(",cmv,rmv,k_s,operating_mode,") != std::string::npos);  // the drum's readings
  CHECK(r0.rfind("0,complete,10,", 0) == 0);
  CHECK(r1.rfind("1,complete,20,", 0) == 0);
  CHECK(fs::exists(dir / "summary.h5"));
  // the frequency matters: the final states differ; and a rerun skips both cases
  auto cell = [&](const std::string& row, const std::string& col) {
    std::vector<std::string> h, v;
    std::string x;
    for (std::istringstream a(header); std::getline(a, x, ',');) h.push_back(x);
    for (std::istringstream b(row); std::getline(b, x, ',');) v.push_back(x);
    for (std::size_t k = 0; k < h.size() && k < v.size(); ++k)
      if (h[k] == col) return v[k];
    return std::string();
  };
  CHECK_FALSE(cell(r0, "state_hash").empty());
  CHECK(cell(r0, "state_hash") != cell(r1, "state_hash"));
  CHECK(std::stod(cell(r0, "power")) > 0.0);
  REQUIRE(sweep(args, dir) == 0);
  CHECK(slurp(dir / "log.txt").find("2 already complete, running 0") != std::string::npos);
  CHECK(slurp(dir / "summary.csv") == csv);
  // a bad axis is refused before anything runs, naming the key
  fs::create_directories(dir / "bad");
  CHECK(sweep(kScene + " --axis roller.frequency=-5", dir / "bad", "../bad.txt") != 0);
  CHECK(slurp(dir / "bad.txt").find("roller.frequency") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "bad" / "summary.csv"));
  fs::remove_all(dir);
}

TEST_CASE("sweep axes: crossed and zipped, every preset's keys and values are its scene's", "[sweep][scene]") {
  using rd::app::parse_axis;
  const std::vector<rd::app::SweepAxis> axes = {parse_axis("a=1,2,3"), parse_axis("b=10,20", true), parse_axis("c=x,y", true), parse_axis("d=7,8")};
  const auto cases = rd::app::sweep_cases(axes);
  REQUIRE(cases.size() == 3 * 2 * 2);
  for (const auto& c : cases) CHECK(c[1] == c[2]);  // b and c advance together
  CHECK(cases[0] == std::vector<std::size_t>{0, 0, 0, 0});
  CHECK(cases[1] == std::vector<std::size_t>{0, 0, 0, 1});  // the last crossed axis fastest
  CHECK(cases[2] == std::vector<std::size_t>{0, 1, 1, 0});
  CHECK(cases.back() == std::vector<std::size_t>{2, 1, 1, 1});
  const std::vector<rd::app::SweepAxis> unequal = {parse_axis("b=10,20", true), parse_axis("c=x,y,z", true)};
  CHECK_THROWS_WITH(rd::app::sweep_cases(unequal), Catch::Contains("b (2 values), c (3 values)"));
  // values that are arrays or strings with commas (a non-scalar key a series needs)
  const auto arrays = parse_axis("domain.hi=[1.0,0.5],[2.0,0.5]");
  CHECK(arrays.values == std::vector<std::string>{"[1.0,0.5]", "[2.0,0.5]"});
  CHECK(parse_axis("output.file=\"a,b.h5\",\"c.h5\"").values.size() == 2);
  CHECK_THROWS_WITH(parse_axis("domain.hi=[1.0,0.5"), Catch::Contains("unbalanced"));
  // the presets: their scenes parse with the first and the last case's values (the keys exist, the values are in
  // range), seed 001's frequencies are the paper's eleven, seed 003's grid is ten frequencies x five fractions
  for (const std::string& name : rd::app::sweep_preset_names()) {
    INFO("preset " << name);
    const rd::app::SweepPreset p = rd::app::sweep_preset(name, std::string(ROLLERDEM_SOURCE_DIR) + "/apps/scenes");
    REQUIRE_FALSE(p.scene.empty());
    const auto pc = rd::app::sweep_cases(p.axes);
    const std::string text = slurp(p.scene);
    for (const auto& c : {pc.front(), pc.back()}) {
      std::string t = text;
      for (std::size_t a = 0; a < p.axes.size(); ++a) t = set_scene_key(t, p.scene, p.axes[a].key, p.axes[a].values[c[a]]);
      CHECK_NOTHROW(parse_scene(t, p.scene));
    }
    if (name == "seed001-frequency") CHECK(pc.size() == 11);
    if (name == "seed003-frequency") CHECK(pc.size() == 50);
    if (name == "seed003-frequency-ci") CHECK(pc.size() == 12);
  }
  CHECK(rd::app::sweep_preset("nonsense", ".").scene.empty());
}

TEST_CASE("sweep: a case that fails is reported and the others complete", "[restart][sweep]") {
  const fs::path dir = fresh_dir("sweep_fail");
  // the second case's output file lies in a folder that does not exist: its run fails when it opens the file
  const int rc = sweep(kScene + " --axis 'output.file=\"ok.h5\",\"missing/dir/x.h5\"' --jobs 2 --case-threads 1 --no-plot", dir);
  INFO(slurp(dir / "summary.csv") << slurp(dir / "log.txt"));
  CHECK(rc != 0);  // some case failed
  const auto rows = lines(dir / "summary.csv");
  REQUIRE(rows.size() == 3);
  const std::string &r0 = rows[1], &r1 = rows[2];
  CHECK(r0.rfind("0,complete,", 0) == 0);
  CHECK(r1.rfind("1,failed: exit 1", 0) == 0);
  CHECK(r1.find("failed: exit 1: error: ") != std::string::npos);  // the case's diagnosis, not its last log line
  CHECK(slurp(dir / "log.txt").find("1 complete, 1 failed") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("sweep: a case stopped at --max-hours resumes from its checkpoint on a rerun and ends bitwise as the uninterrupted run",
          "[restart][sweep][checkpoint]") {
  const fs::path dir = fresh_dir("sweep_resume");
  auto state_hash = [](const fs::path& summary) {
    const auto rows = lines(summary);
    if (rows.size() < 2) return std::string("(no row)");
    const auto h = rd::app::split_csv_line(rows[0]), v = rd::app::split_csv_line(rows[1]);
    for (std::size_t k = 0; k < h.size() && k < v.size(); ++k)
      if (h[k] == "state_hash") return v[k];
    return std::string("(no state_hash)");
  };
  const std::string args = kScene + " --axis roller.frequency=20 --jobs 1 --case-threads 1 --no-plot";
  fs::create_directories(dir / "whole");
  REQUIRE(sweep(args, dir / "whole") == 0);
  const std::string whole = state_hash(dir / "whole" / "summary.csv");
  // stopped after 0.36 s of wall time (a checkpoint written there, at a series row), then resumed by a rerun
  fs::create_directories(dir / "cut");
  const std::string ckpt = " --checkpoint-minutes 0.002";
  CHECK(WEXITSTATUS(sweep(args + ckpt + " --max-hours 0.0001", dir / "cut")) == 4);
  INFO(slurp(dir / "cut" / "log.txt") << slurp(dir / "cut" / "summary.csv"));
  CHECK(lines(dir / "cut" / "summary.csv").at(1).find(",stopped,") != std::string::npos);
  REQUIRE(sweep(args + ckpt, dir / "cut", "log2.txt") == 0);
  CHECK(slurp(dir / "cut" / "log2.txt").find("1 case(s) resume from their newest checkpoint") != std::string::npos);
  CHECK(lines(dir / "cut" / "summary.csv").at(1).rfind("0,complete,", 0) == 0);
  CHECK(state_hash(dir / "cut" / "summary.csv") == whole);
  fs::remove_all(dir);
}

TEST_CASE("sweep preset seed001-velocity-ci: seed 001's velocity sweep on the CI bed", "[restart][sweep][preset]") {
  const fs::path dir = fresh_dir("preset");
  REQUIRE(sweep("--preset seed001-velocity-ci --jobs 2 --case-threads 1", dir) == 0);
  INFO(slurp(dir / "summary.csv") << slurp(dir / "log.txt"));
  const auto rows = lines(dir / "summary.csv");
  REQUIRE(rows.size() == 3);
  const std::string &header = rows[0], &r0 = rows[1], &r1 = rows[2];
  CHECK(header.rfind("case,status,roller.velocity,roller.operating_time,", 0) == 0);
  CHECK(r0.rfind("0,complete,0.5,1.0,", 0) == 0);
  CHECK(r1.rfind("1,complete,2.0,1.0,", 0) == 0);
  fs::remove_all(dir);
}

TEST_CASE("plot draws a run's PNGs (skipped without python3, h5py and matplotlib)", "[restart][plot][python]") {
  const std::string py = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";  // Debian's, with h5py
  if (std::system((py + " -c 'import h5py, matplotlib' > /dev/null 2>&1").c_str()) != 0) {
    WARN("python3 with h5py and matplotlib not found: plot test skipped");
    return;
  }
  const fs::path dir = fresh_dir("plot");
  const Scene s = load_scene(kScene);
  const RunSummary a = run(s, dir);
  const std::string before = crash_in_a_flush(a.h5_path);  // plot rolls a killed run's file back first
  const std::string cmd = std::string(ROLLERDEM_BINARY) + " plot " + a.h5_path + " --out " + (dir / "png").string() + " > " +
                          (dir / "log.txt").string() + " 2>&1";
  INFO(slurp(dir / "log.txt"));
  REQUIRE(std::system(cmd.c_str()) == 0);
  CHECK(slurp(dir / "log.txt").find("rolled back to its last flush") != std::string::npos);
  CHECK(slurp(a.h5_path) == before);
  for (const char* name : {"porosity.png", "settlement.png", "machine.png", "snapshot.png"}) {
    const fs::path p = dir / "png" / name;
    INFO(p);
    REQUIRE(fs::exists(p));
    const std::string head = slurp(p).substr(0, 8);
    CHECK(head == std::string("\x89PNG\r\n\x1a\n", 8));
    CHECK(fs::file_size(p) > 10000);
  }
  // the relative settlement ratio: 1 at placement (nothing settled yet), 0 after the last pass
  const std::string check = py + " -c \"import h5py; r = h5py.File('" + a.h5_path +
                            "', 'r')['/series/relative_settlement/rsr_0mm'][:]; assert len(r) == 3 and abs(r[0] - 1) < 1e-12 and r[-1] == 0 and 0 < r[1] < 1, r\"";
  CHECK(std::system(check.c_str()) == 0);
  fs::remove_all(dir);
}

// What a ParaView user needs from the output, as data (every build): the radius array that scripts/paraview_view.py
// scales the glyphs by is the particles' radii; the walls are drawn (/geometry) at every snapshot time, the drum's
// outline about its recorded centre; the per-particle contact data add up: every pair's force cancels in the sum of
// contact_force, which leaves the walls' forces, and the coordinations count each contact twice.
TEST_CASE("output for ParaView: radii, walls drawn at every snapshot, per-particle contact data", "[restart][io][xdmf]") {
  using test::read_series;
  const fs::path dir = fresh_dir("paraview_data");
  RunOptions o;
  o.quiet = true;
  o.out_dir = dir.string();
  Simulation sim(load_scene(kScene), o);
  const RunSummary a = sim.run();
  IEngine& e = sim.engine();
  const HostSnapshot h = e.snapshot();
  auto attr = [&](const std::string& obj, const char* key) {
    const hid_t f = H5Fopen(a.h5_path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t at = H5Aopen_by_name(f, obj.c_str(), key, H5P_DEFAULT, H5P_DEFAULT);
    double v = -1;
    H5Aread(at, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(at);
    H5Fclose(f);
    return v;
  };
  const int snaps = static_cast<int>(attr("/snapshots", "count"));
  REQUIRE(snaps >= 3);
  CHECK(attr("/geometry", "count") == snaps);
  const std::string xml = slurp(a.xdmf_path);
  char last[16];
  std::snprintf(last, sizeof last, "%06d", snaps - 1);
  for (int k = 0; k < snaps; ++k) {
    char name[16];
    std::snprintf(name, sizeof name, "%06d", k);
    INFO("snapshot " << name);
    CHECK(attr(std::string("/geometry/") + name, "time") == attr(std::string("/snapshots/") + name, "time"));
    CHECK(xml.find(":/geometry/" + std::string(name) + "/points") != std::string::npos);  // in the XDMF's geometry block
    CHECK(xml.find(":/snapshots/" + std::string(name) + "/radius") != std::string::npos);
  }
  CHECK(xml.find("<Grid Name=\"geometry\" GridType=\"Collection\" CollectionType=\"Temporal\">") != std::string::npos);
  // the radius array of the last snapshot: the engine's radii
  const std::vector<double> radius = read_series(a.h5_path, std::string("/snapshots/") + last + "/radius");
  CHECK(radius == h.radius);
  // the drum (wall 3, after the three planes): its 96 points at its radius about the recorded centre
  const std::vector<double> pts = read_series(a.h5_path, std::string("/geometry/") + last + "/points"),
                            wall = read_series(a.h5_path, std::string("/geometry/") + last + "/wall");
  REQUIRE(wall.size() == 4);
  CHECK(wall[3] == 3.0);
  REQUIRE(pts.size() == 2 * (3 * 2 + 96));
  const RollerRecord& m = sim.roller()->record();
  const double R = load_scene(kScene).roller->radius;
  double cx = 0, cz = 0;
  for (int k = 0; k < 96; ++k) {
    const double px = pts[12 + 2 * k], pz = pts[12 + 2 * k + 1];
    cx += px / 96;
    cz += pz / 96;
    CHECK(std::hypot(px - m.x, pz - m.z) == Approx(R).epsilon(1e-12));
  }
  CHECK(cx == Approx(m.x).margin(1e-12));
  CHECK(cz == Approx(m.z).margin(1e-12));
  // the floor's line spans the domain's width (clipped to it)
  CHECK(std::fabs(pts[2] - pts[0]) == Approx(e.config().domain_hi[0] - e.config().domain_lo[0]).epsilon(1e-12));
  // per-particle contact data: file = engine; sum of contact forces = minus the particles' forces on the walls
  CHECK(read_series(a.h5_path, std::string("/snapshots/") + last + "/contact_force") == h.contact_force);
  const std::vector<double> wf = e.wall_forces();
  double sum[2] = {0, 0}, on_walls[2] = {0, 0}, scale = 0;
  long long coordination = 0, wall_contacts = 0;
  for (int i = 0; i < h.n; ++i) {
    for (int d = 0; d < 2; ++d) sum[d] += h.contact_force[2 * i + d];
    scale = std::max(scale, std::hypot(h.contact_force[2 * i], h.contact_force[2 * i + 1]));
    coordination += h.coordination[i];
    wall_contacts += h.contact_count[i] - h.coordination[i];
  }
  for (std::size_t w = 0; w < wf.size() / 3; ++w)
    for (int d = 0; d < 2; ++d) on_walls[d] += wf[3 * w + d];
  INFO("sum of contact forces (" << sum[0] << ", " << sum[1] << ") N, forces on the walls (" << on_walls[0] << ", " << on_walls[1] << ") N");
  CHECK(std::fabs(sum[1]) > 10.0);  // the bed's weight on the floor, and the drum's
  for (int d = 0; d < 2; ++d) CHECK(std::fabs(sum[d] + on_walls[d]) < 1e-9 * scale * h.n);
  CHECK(coordination == 2 * e.count_contacts());
  long long touching = 0;
  for (long long c : e.wall_contact_counts()) touching += c;
  CHECK(wall_contacts == touching);
  fs::remove_all(dir);
}

// What ParaView really draws: tests/paraview/check_view.py renders the run with scripts/paraview_view.py and
// compares the picture with the data (coverage of the particles against the solid fraction, the drum's drawn
// centre against its recorded position). Needs pvpython (Debian paraview) and a display or xvfb-run.
TEST_CASE("ParaView draws the particles at their radius and the drum where it is (run only where pvpython is installed)", "[restart][python][paraview]") {
  if (std::system("command -v pvpython > /dev/null 2>&1") != 0) {
    WARN("pvpython (Debian paraview) not installed: the ParaView check is skipped");
    return;
  }
  const bool xvfb = std::system("command -v xvfb-run > /dev/null 2>&1") == 0;
  if (!std::getenv("DISPLAY") && !xvfb) {
    WARN("no DISPLAY and no xvfb-run (Debian xvfb): ParaView cannot render here, the check is skipped");
    return;
  }
  const fs::path dir = fresh_dir("paraview");
  // (a virtual X server that another one still holds the number of fails to connect: xvfb-run -a is tried again)
  const std::string cmd = std::string(std::getenv("DISPLAY") ? "" : "xvfb-run -a -e " + (dir / "xvfb.txt").string() + " -s '-screen 0 1600x1200x24' ") +
                          "pvpython " + std::string(ROLLERDEM_SOURCE_DIR) + "/tests/paraview/check_view.py " + ROLLERDEM_BINARY + " " + kScene + " " +
                          dir.string() + " > " + (dir / "log.txt").string() + " 2>&1";
  int rc = -1;
  for (int attempt = 0; attempt < 4 && rc != 0; ++attempt) {
    if (attempt > 0) std::this_thread::sleep_for(std::chrono::seconds(3 * attempt));  // (under load the server starts late)
    rc = std::system(cmd.c_str());
    if (rc != 0 && slurp(dir / "log.txt").find("bad X server connection") == std::string::npos) break;  // not the server: no retry
  }
  INFO(slurp(dir / "log.txt") << slurp(dir / "xvfb.txt"));
  CHECK(rc == 0);
  CHECK(slurp(dir / "log.txt").find("check_view: passed") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("export: a run's series and a snapshot as CSV, every value as in the HDF5 file", "[restart][io]") {
  const fs::path dir = fresh_dir("export");
  const Scene s = parse_scene(test::kSmallScene, (dir / "small.toml").string());
  const RunSummary r = run(s, dir / "run");
  REQUIRE(!r.h5_path.empty());
  const std::vector<std::string> names = io::series_names(r.h5_path);
  REQUIRE(std::find(names.begin(), names.end(), "energy") != names.end());
  const std::vector<std::string> files = io::export_series_csv(r.h5_path, {}, (dir / "csv").string());
  CHECK(files.size() == names.size());
  // energy.csv: the header names each column with its unit, each row the file's values to the last bit
  const std::vector<std::string> csv = lines(dir / "csv" / "energy.csv");
  REQUIRE(csv.size() >= 3);
  CHECK(csv[0].rfind("time [s],step [1],phase [1],kinetic_translation [J]", 0) == 0);
  const std::vector<double> kin = test::read_series(r.h5_path, "/series/energy/kinetic_translation");
  REQUIRE(csv.size() == kin.size() + 1);
  for (std::size_t k = 0; k < kin.size(); ++k) {
    std::stringstream row(csv[k + 1]);
    std::string cell;
    for (int c = 0; c < 4; ++c) std::getline(row, cell, ',');
    CHECK(std::stod(cell) == kin[k]);
  }
  // the last snapshot: one row per particle, id then position
  const std::string snap = io::export_snapshot_csv(r.h5_path, -1, (dir / "csv").string());
  const std::vector<std::string> rows = lines(snap);
  REQUIRE(rows.size() == 2 + 100);  // the comment line, the header, 100 discs
  CHECK(rows[1].rfind("id [1],position_x [m],position_y [m],", 0) == 0);
  CHECK_THROWS_WITH(io::export_series_csv(r.h5_path, {"nosuch"}, (dir / "csv").string()), Catch::Contains("no series 'nosuch' (there: "));
  CHECK_THROWS_WITH(io::export_snapshot_csv(r.h5_path, 1000, (dir / "csv").string()), Catch::Contains("snapshot 1000 of"));
  // `rollerdem export` of a killed run's file rolls it back to its last flush first, and says so
  const std::string before = crash_in_a_flush(r.h5_path);
  const std::string log = (dir / "export.txt").string();
  CHECK(std::system((std::string(ROLLERDEM_BINARY) + " export " + r.h5_path + " --series energy --out " + (dir / "csv2").string() + " > " + log +
                     " 2>&1").c_str()) == 0);
  INFO(slurp(log));
  CHECK(slurp(log).find("rolled back to its last flush") != std::string::npos);
  CHECK(slurp(r.h5_path) == before);
  CHECK(slurp(dir / "csv2" / "energy.csv") == slurp(dir / "csv" / "energy.csv"));
  fs::remove_all(dir);
}
