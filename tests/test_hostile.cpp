// Hostile input (issue 17 item 5, the audit of main 4279328): each finding that used to crash, hang or run
// "done" after 0 steps is refused before anything runs, naming the file and the key, or stops the run with a
// diagnosis and a readable file.
#include <catch2/catch.hpp>
#include <filesystem>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <fstream>
#include <iterator>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "core/io/h5_journal.hpp"
#include "core/io/state_file.hpp"
#include "core/scene.hpp"
#include "core/scene_checks.hpp"
#include "core/simulation.hpp"
#include "tests/h5_read.hpp"
#include "tests/helpers.hpp"

using namespace rd;
namespace fs = std::filesystem;

namespace {

const std::string& kBase = test::kSmallScene;
// kBase (or t) with the first `from` replaced by `to`
std::string with(const std::string& from, const std::string& to, const std::string& t = kBase) { return test::replaced(t, from, to); }

// The SceneError of parsing and checking a scene text (named "bad.toml"), or "".
std::string refusal(const std::string& text) {
  try {
    check_scene(parse_scene(text, "bad.toml"));
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("hostile scenes: deep nesting, overflowing numbers, devices as files, unknown names are refused naming the key", "[scene]") {
  struct Case {
    std::string text, want, also;
  };
  const std::vector<Case> cases = {
      // 6,000 nested '[' (and 4,000 inline tables) overflowed toml11's recursion: a segfault
      {kBase + "x = " + std::string(6000, '[') + std::string(6000, ']') + "\n", "bad.toml:", "nested more than 8 deep"},
      {kBase + "y = " + [] {
         std::string s;
         for (int i = 0; i < 4000; ++i) s += "{a = ";
         return s + "1" + std::string(4000, '}');
       }() + "\n",
       "bad.toml:", "nested more than 8 deep"},
      // found by tests/fuzz.cpp: 27 levels around an inline table took 16 s to refuse (the message's formatting)
      {with("mu = 0.5", "mu = " + std::string(27, '[') + "{ a = 1 }" + std::string(27, ']')), "bad.toml:", "nested more than 8 deep"},
      // brackets inside strings and comments do not count
      {with("name = \"sand\"\ndensity", "name = \"sand\" # [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\ndensity"), "", ""},
      // an array of 80,000 numbers on one line took 13 s to check (toml11 scans a value's line for its comments)
      {with("mu = 0.5", "mu = [" + [] {
         std::string v = "1e6";
         for (int i = 1; i < 80000; ++i) v += ", 1e6";
         return v;
       }() + "]"),
       "bad.toml:", "a line of 400"},
      // toml11 turns these into the largest double or integer instead of failing
      {with("kn = 1e6", "kn = 1e999"), "key 'contact[0].kn'", "beyond the range of a double"},
      {with("seed = 3", "seed = 99999999999999999999"), "key 'scene.seed'", "beyond the range of a 64-bit integer"},
      {with("point = [0.0, 0.0]", "point = [0.0, -1e999]"), "key 'wall[0].point[1]'", "beyond the range of a double"},
      // a material pair without a law used to get zero stiffness: particles passed through each other
      {with("pair = [\"sand\", \"sand\"]", "pair = [\"rock\", \"rock\"]", with("density = 2650.0", "density = 2650.0\n[[material]]\nname = \"rock\"\ndensity = 2000.0")),
       "key 'contact'", "[\"sand\", \"sand\"] (particles[0] against particles[0])"},
      {with("[[particles]]\nmaterial = \"sand\"", "[[contact]]\npair = [\"rock\", \"rock\"]\nmodel = \"linear\"\nkn = 1e6\nks = 1e6\n[[particles]]\nmaterial = \"rock\"",
            with("density = 2650.0", "density = 2650.0\n[[material]]\nname = \"rock\"\ndensity = 2000.0")),
       "key 'contact'", "[\"rock\", \"sand\"] (particles[0] against wall[0])"},
      // names the build checks: exit 1 without file or key before
      {with("dt = \"auto\"", "dt = \"auto\"\nkernel = \"bogus\""), "key 'run.kernel'", "must be one of: auto, general"},
      {with("dt = \"auto\"", "dt = \"auto\"\nspace = \"bogus\""), "key 'run.space'", "must be one of: default, serial, openmp"},
      // runs of 0 steps or of more than anyone waits for ("done" after 0 steps before)
      {with("time = 0.01", "time = 1e15"), "key 'run.time'", "allowed at most 1e+12 steps"},
      {with("dt = \"auto\"", "dt = 5e-324"), "key 'run.time'", "inf steps"},
      {with("radius_min = 0.01", "radius_min = 1e-30"), "key 'run.time'", "allowed at most 1e+12 steps"},
      {with("density = 2650.0", "density = 1e-300"), "the time step is 0 s", "check the densities"},
      {with("density = 2650.0", "density = 1e308"), "the time step is inf s", "check the densities"},
      {with("time = 0.01", "time = 1e-9"), "key 'run.time'", "shorter than one time step"},
      // 1e9 surface columns: no progress
      {kBase + "[layers]\nx = [0.0, 1.0]\ncolumn_width = 1e-9\n", "key 'layers.column_width'", "allowed at most 1e5"},
      // the XDMF beside the HDF5 takes its name with .xdmf: it overwrote an output named so
      {kBase + "[output]\nfile = \"x.xdmf\"\n", "key 'output.file'", "ending in .h5"},
  };
  for (const Case& c : cases) {
    const std::string msg = refusal(c.text);
    INFO("expected '" << c.want << "' and '" << c.also << "'; message: " << msg);
    if (c.want.empty()) {
      CHECK(msg.empty());
      continue;
    }
    CHECK(msg.find("bad.toml") != std::string::npos);
    CHECK(msg.find(c.want) != std::string::npos);
    CHECK(msg.find(c.also) != std::string::npos);
  }

  {  // found by tests/fuzz.cpp: an outline stretched to an area of 2^31 at unit width asked for 1e9 pebbles (an
     // unnamed "cannot create std::vector larger than max_size()")
    std::ifstream in(std::string(ROLLERDEM_SOURCE_DIR) + "/apps/scenes/seed002_single_point_ci.toml");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string msg = refusal(test::replaced(text, "unit_area = 1.6685", "unit_area = 2147483648"));
    INFO(msg);
    CHECK(msg.find("key 'template[1].unit_area'") != std::string::npos);
  }
  // a wall normal of [1e200, 1e200] squared to inf and normalised to zero: particles froze in mid-air
  const Scene s = parse_scene(with("normal = [0.0, 1.0]", "normal = [1e200, 1e200]"), "bad.toml");
  CHECK(s.engine.walls[0].normal[0] == Approx(std::sqrt(0.5)).epsilon(1e-15));
  CHECK(s.engine.walls[0].normal[1] == Approx(std::sqrt(0.5)).epsilon(1e-15));

  // a device as the scene or as a packing file was read without end
  try {
    (void)load_scene("/dev/zero");
    FAIL("/dev/zero was read as a scene");
  } catch (const SceneError& e) {
    CHECK(std::string(e.what()).find("not a regular file") != std::string::npos);
  }
  const std::string packed = with("region_lo = [0.1, 0.1]\nregion_hi = [0.9, 0.9]\nradius_min = 0.01\nradius_max = 0.02\ncount = 100",
                                  "file = \"/dev/zero\"");
  const std::string msg = refusal(packed);
  INFO(msg);
  CHECK(msg.find("key 'particles[0].file'") != std::string::npos);
  CHECK(msg.find("/dev/zero is not a regular file") != std::string::npos);
}

TEST_CASE("a roller that leaves the domain stops the run with a diagnosis and a readable file", "[scene][roller]") {
  // a 1e-300 kg drum placed on a bed: the first contact force throws it out of the box (it flew to 4e296 m, exit 0)
  const std::string walls = with("[[particles]]", test::kSideWalls + "[[particles]]");
  const std::string text = with("[run]\ntime = 0.01\ndt = \"auto\"\n", R"([[material]]
name = "steel"
density = 7800.0
[[contact]]
pair = ["sand", "steel"]
model = "linear"
kn = 1e6
ks = 5e5
mu = 0.5
beta_n = 0.2
[deposition]
max_time = 5.0
min_time = 0.05
ke_per_particle = 1e-4
local_damping = 0.7
[run]
time = 0.0
dt = "auto"
[roller]
diameter = 0.1
mass = 1e-300
material = "steel"
x_start = 0.3
x_end = 0.7
velocity = 0.5
)", walls);
  // a roller crawling at 5e-324 m/s ran "done" after 0 steps; its schedule is refused, the message naming its duration
  const std::string crawl = refusal(with("velocity = 0.5\n", "velocity = 5e-324\n", text));
  CHECK_THAT(crawl, Catch::Contains("key 'roller.velocity': the roller's schedule of inf s") && Catch::Contains("allowed at most 1e+12 steps"));

  const fs::path dir = fs::temp_directory_path() / "rollerdem_test_hostile_roller";
  fs::remove_all(dir);
  RunOptions o;
  o.quiet = true;
  o.out_dir = dir.string();
  std::string msg;
  try {
    Simulation sim(parse_scene(text, "escape.toml"), o);
    sim.run();
  } catch (const SimulationError& e) {
    msg = e.what();
  }
  INFO(msg);
  REQUIRE(!msg.empty());
  CHECK(msg.find("escape.toml: run stopped at") != std::string::npos);
  CHECK((msg.find("the roller left the domain") != std::string::npos || msg.find("the roller's state is not finite") != std::string::npos));
  // the output written so far stays readable and says why the run stopped
  fs::path h5;
  for (const auto& f : fs::directory_iterator(dir))
    if (f.path().extension() == ".h5") h5 = f.path();
  REQUIRE(!h5.empty());
  const std::string status = test::read_string_attr(h5.string(), "/", "status");
  CHECK(status.find("unstable: the roller") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("hostile command lines and domains: thread counts, unwritable result files, sweeps of 1e9 cases, a 1e6 m domain", "[scene]") {
  const fs::path dir = fs::temp_directory_path() / "rollerdem_test_hostile_cli";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string scene = (dir / "s.toml").string(), log = (dir / "log.txt").string();
  std::ofstream(scene) << kBase;
  auto run = [&](const std::string& args) {
    const int rc = std::system((std::string(ROLLERDEM_BINARY) + " " + args + " > " + log + " 2>&1").c_str());
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return std::make_pair(WEXITSTATUS(rc), text);
  };
  {  // Kokkos's pool segfaulted at 600 threads on 2 cores
    const auto [rc, text] = run("run " + scene + " --no-output --threads 100000");
    INFO(text);
    CHECK(rc == 2);
    CHECK(text.find("--threads 100000: allowed 1 to") != std::string::npos);
  }
  {  // a summary into a folder that does not exist failed only after the whole run
    const auto [rc, text] = run("run " + scene + " --no-output --summary " + (dir / "missing" / "s.csv").string());
    INFO(text);
    CHECK(rc == 2);
    CHECK(text.find("--summary") != std::string::npos);
    CHECK(text.find("does not exist or is not writable") != std::string::npos);
  }
  {  // three axes of 1000 values: 1e9 cases
    const auto [rc, text] =
        run("sweep " + scene + " --out " + (dir / "sw").string() + " --axis contact[0].kn=1e5:1e6:1000 --axis contact[0].mu=0.1:0.9:1000 --axis scene.seed=1:1000:1000");
    INFO(text);
    CHECK(rc != 0);
    CHECK(text.find("1e+09 cases: allowed at most 100000") != std::string::npos);
    CHECK(!fs::exists(dir / "sw" / "cases"));  // refused before any case folder (a 2-case sweep makes sw/cases)
  }
  {  // a 3D domain of 1e6 m: its cell count (1e24 at 1 cm) overflowed, 7 GB and rising; now coarsened to the particles
    std::ofstream(dir / "big.toml") << R"([scene]
dimension = 3
seed = 1
[domain]
lo = [0.0, 0.0, 0.0]
hi = [1e6, 1e6, 1e6]
[[material]]
name = "sand"
density = 2650.0
[[contact]]
pair = ["sand", "sand"]
model = "linear"
kn = 1e6
ks = 5e5
mu = 0.5
[[particles]]
material = "sand"
positions = [[1.0, 1.0, 1.0], [1.0, 1.0, 1.019], [1.05, 1.0, 1.0]]
radius = 0.01
[run]
time = 0.01
dt = "auto"
)";
    const auto [rc, text] = run("run " + (dir / "big.toml").string() + " --no-output --quiet");
    INFO(text);
    CHECK(rc == 0);
  }
  fs::remove_all(dir);
}

TEST_CASE("hostile saved states: extents beyond their bytes, counts beyond their arrays, indices out of range are refused", "[restart][io]") {
  // a settled bed with contacts, saved; then copies with one thing wrong, each loaded into a fresh engine
  ContactParams p = test::linear(1e5, 1e5, 0.1, 0.5);
  EngineConfig c = test::config(2, p);
  c.gravity = {0, -9.81, 0};
  c.walls = {test::plane({0, -0.5, 0}, {0, 1, 0})};
  c.dt = 1e-5;
  GenerationSpec g;
  g.lo = {-0.2, -0.5, 0};
  g.hi = {0.2, -0.3, 0};
  g.class_lo = {0.008};
  g.class_hi = {0.012};
  g.cum = {1.0};
  g.count = 60;
  c.blocks = {g};
  auto eng = test::engine(c);
  eng->generate();
  eng->run(3000);
  REQUIRE(eng->count_contacts() > 0);
  const EngineState good = eng->save_state();
  auto block = [&](EngineState& s, const std::string& name) -> StateBlock& {
    for (auto& [n, b] : s.blocks)
      if (n == name) return b;
    FAIL("no block " << name);
    return s.blocks[0].second;
  };
  auto refusal = [&](const EngineState& s) {
    auto fresh = test::engine(c);
    try {
      fresh->load_state(s);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(refusal(good).empty());
  auto set_int = [](StateBlock& b, std::size_t k, int v) { std::memcpy(b.bytes.data() + 4 * k, &v, 4); };
  auto set_i64 = [](StateBlock& b, long long v) { std::memcpy(b.bytes.data(), &v, 8); };
  struct Case {
    std::string what, want;
    std::function<void(EngineState&)> edit;
  };
  const std::vector<Case> cases = {
      // the audit's 15 GB: extents that the block's bytes do not hold were allocated before the size check
      {"extents of 2e9 rows", "block x has extents that do not match its size", [&](EngineState& s) { block(s, "x").extents[0] = 2000000000; }},
      {"negative extents", "block partner has extents that do not match its size", [&](EngineState& s) { block(s, "partner").extents[0] = -4; }},
      {"a particle count beyond the arrays", "array id has", [&](EngineState& s) { set_i64(block(s, "n"), 61); }},
      {"a pair count beyond the rows", "pair", [&](EngineState& s) { set_i64(block(s, "npairs"), 1ll << 20); }},
      {"a partner index out of range", "a pair names a particle outside", [&](EngineState& s) { set_int(block(s, "partner"), 0, 1 << 30); }},
      {"pair rows out of order", "the pair rows are not ordered", [&](EngineState& s) { set_int(block(s, "row_ptr"), 1, -7); }},
      {"an incidence entry beyond the pairs", "an incidence entry outside the pairs", [&](EngineState& s) { set_int(block(s, "inc"), 0, 1 << 29); }},
      {"a material beyond the table", "material outside", [&](EngineState& s) { set_int(block(s, "material"), 3, 5); }},
      {"ids that are not a permutation", "index_of_id", [&](EngineState& s) { set_int(block(s, "index_of_id"), 0, 1); }},
      {"a cell count beyond the grid", "the cell grid does not fit", [&](EngineState& s) { set_int(block(s, "ncells"), 0, 1 << 30); }},
      // found by rollerdem_fuzz: a particle flagged as a clump's pebble in a bed without clumps (a segfault in the kick)
      {"a pebble without a body", "name it a pebble without a body", [&](EngineState& s) { set_int(block(s, "flags"), 2, static_cast<int>(kFlagPebble)); }},
  };
  for (const Case& k : cases) {
    EngineState s = good;
    k.edit(s);
    const std::string msg = refusal(s);
    INFO(k.what << ": " << msg);
    CHECK(msg.find(k.want) != std::string::npos);
  }
}

TEST_CASE("fuzzing: mutated shipped scenes and mutated saved states give named errors, no crash or hang (short run)", "[scene][fuzz]") {
  const fs::path dir = fs::temp_directory_path() / "rollerdem_test_fuzz";
  fs::remove_all(dir);
  std::string corpus;
  for (const char* sub : {"apps/scenes", "tests/scenes", "perf/scenes"})
    for (const auto& f : fs::directory_iterator(fs::path(ROLLERDEM_SOURCE_DIR) / sub))
      if (f.path().extension() == ".toml") corpus += " " + f.path().string();
  auto run = [&](const std::string& args) {
    const std::string log = (dir / "log.txt").string();
    fs::create_directories(dir);
    const int rc = std::system((std::string(ROLLERDEM_FUZZ) + " " + args + " --out " + dir.string() + " > " + log + " 2>&1").c_str());
    std::ifstream in(log);
    return std::make_pair(WEXITSTATUS(rc), std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()));
  };
#if defined(__SANITIZE_ADDRESS__)
  const std::string timeout = " --timeout 120";  // (a hang is 10 s of a release build; ASan runs some 7 times slower)
#else
  const std::string timeout = "";
#endif
  {
    const auto [rc, text] = run("scenes --executions 1500 --seed 7" + timeout + " --corpus" + corpus);
    INFO(text);
    CHECK(rc == 0);
    CHECK(text.find("1500 executions") != std::string::npos);
    CHECK(text.find("crashes                  0") != std::string::npos);
    CHECK(text.find("hangs                    0") != std::string::npos);
  }
  {
    const auto [rc, text] = run("states --executions 150 --seed 7" + timeout + " --scene " + (fs::path(ROLLERDEM_SOURCE_DIR) / "tests/scenes/restart.toml").string());
    INFO(text);
    CHECK(rc == 0);
    CHECK(text.find("150 executions") != std::string::npos);
    CHECK(text.find("crashes                  0") != std::string::npos);
  }
  fs::remove_all(dir);
}

// A full disk (the audit: "the message is clear, then a segfault at exit, and 3 of 5 files did not open"). A file-size
// limit (RLIMIT_FSIZE, SIGXFSZ ignored) stands in for it: every write past the limit fails as on a full disk, with
// EFBIG for ENOSPC, without needing a small file system mounted. The run must stop with the output file named, exit
// 1 without a signal, and leave every file it wrote readable: the HDF5 output after its rollback (h5_journal.hpp)
// as its last flush left it, the XDMF whole.
TEST_CASE("a full disk stops the run naming the file, without a crash, and the output reads as its last flush left it", "[io][hostile]") {
  const fs::path dir = fs::temp_directory_path() / ("rollerdem_test_full_disk_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string scene = std::string(ROLLERDEM_SOURCE_DIR) + "/tests/scenes/restart.toml", log = (dir / "log.txt").string();
  // restart.toml's output ends near 1.9 MB; the limit falls in its run phase, after the deposition's snapshots
  const std::string state = (dir / "bed.state").string(), ckpt = (dir / "ck").string(), summary = (dir / "summary.csv").string();
  const std::string cmd = "ulimit -f 1500; trap '' XFSZ; exec " + std::string(ROLLERDEM_BINARY) + " run " + scene + " --out " + dir.string() +
                          " --threads 1 --save-prepared " + state + " --checkpoint " + ckpt + " --checkpoint-every 0.05 --summary " + summary +
                          " > " + log + " 2>&1";
  const int rc = std::system(("bash -c \"" + cmd + "\"").c_str());
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  INFO(text);
  REQUIRE(WIFEXITED(rc));
  const int code = WEXITSTATUS(rc);
  CHECK(code == 1);  // not 128 + a signal: no crash on the way out
  const std::string h5 = (dir / "restart.h5").string();
  CHECK(text.find("restart.h5") != std::string::npos);
  CHECK(text.find("File too large") != std::string::npos);
  CHECK(text.find("error:") != std::string::npos);
  REQUIRE(fs::exists(h5));
  CHECK(fs::file_size(h5) <= 1500 * 1024);
  const io::Recovery r = io::recover_output(h5);
  INFO(io::describe(r, h5));
  CHECK(r.journal_found);
  const hid_t h = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(h >= 0);
  H5Fclose(h);
  const auto t = test::read_series(h5, "/series/energy/time");
  CHECK(t.size() > 5);
  CHECK(test::read_series(h5, "/series/energy/step").size() == t.size());
  CHECK(test::read_series(h5, "/snapshots/000000/radius").size() > 100);
  // the other files it was asked to keep: whole (each written beside and renamed, with a checksum) or absent
  REQUIRE(fs::exists(state));
  CHECK_NOTHROW(io::read_state_file(state));
  const auto ckpts = numbered_checkpoints(ckpt);
  CHECK(!ckpts.empty());
  for (const auto& c : ckpts) CHECK_NOTHROW(io::read_state_file(c.second));
  CHECK_FALSE(fs::exists(summary));  // written at the end, which it did not reach
  const std::string xdmf = (dir / "restart.xdmf").string();
  if (fs::exists(xdmf)) {
    std::ifstream x(xdmf);
    const std::string xt((std::istreambuf_iterator<char>(x)), std::istreambuf_iterator<char>());
    CHECK(xt.find("</Xdmf>") != std::string::npos);
  }
  fs::remove_all(dir);
}
