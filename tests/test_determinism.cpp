// Determinism: bitwise identical trajectories for 1, 2 and 4 OpenMP threads (separate processes: the
// thread count is fixed at Kokkos start-up), with extra list rebuilds and re-sorts, for discs, clumps and breakable
// grains, between Serial and every other backend of the build, and between a specialised kernel and the general one.
#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "core/scene.hpp"
#include "core/simulation.hpp"
#include "helpers.hpp"

using namespace rd;

namespace {

// `rollerdem run` on a scene of tests/scenes/ with --no-output --print-hash and `extra`: its output (it must succeed).
std::string run_output(const std::string& extra, const std::string& scene = "determinism.toml") {
  const std::string cmd = std::string(ROLLERDEM_BINARY) + " run " + ROLLERDEM_SOURCE_DIR + "/tests/scenes/" + scene + " --no-output --print-hash " + extra + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  std::string out;
  char buf[512];
  while (fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  INFO(cmd << "\n" << out);
  REQUIRE(rc == 0);
  return out;
}

std::string hash_in(const std::string& out) {
  const auto k = out.find("state hash: ");
  REQUIRE(k != std::string::npos);
  return out.substr(k + 12, 16);
}

std::string run_hash(const std::string& extra, const std::string& scene = "determinism.toml") { return hash_in(run_output("--quiet " + extra, scene)); }

double max_difference(const HostSnapshot& a, const HostSnapshot& b) {
  double d = 0;
  for (std::size_t k = 0; k < a.x.size(); ++k) d = std::max(d, std::fabs(a.x[k] - b.x[k]));
  for (std::size_t k = 0; k < a.v.size(); ++k) d = std::max(d, std::fabs(a.v[k] - b.v[k]));
  for (std::size_t k = 0; k < a.w.size(); ++k) d = std::max(d, std::fabs(a.w[k] - b.w[k]));
  return d;
}

// A scene of tests/scenes/ ends with the same state hash at 1, 2 and 4 threads, with forced rebuilds and on Serial.
void same_hash_everywhere(const std::string& scene) {
  const std::string h1 = run_hash("--threads 1", scene);
  CHECK(run_hash("--threads 2", scene) == h1);
  CHECK(run_hash("--threads 4", scene) == h1);
  CHECK(run_hash("--threads 2 --rebuild-every 7", scene) == h1);
  CHECK(run_hash("--threads 1 --space serial", scene) == h1);
}

EngineConfig scene_config() { return load_scene(std::string(ROLLERDEM_SOURCE_DIR) + "/tests/scenes/determinism.toml").engine; }

}  // namespace

TEST_CASE("bitwise identical for 1, 2 and 4 threads, with a moving wall and forced rebuilds", "[determinism]") {
  same_hash_everywhere("determinism.toml");
}

TEST_CASE("run --profile says where the run phase's time went and changes no result", "[determinism][cli]") {
  const std::string out = run_output("--profile --threads 1");
  INFO(out);
  CHECK(hash_in(out) == run_hash("--threads 1"));
  const auto line_at = out.find("run phase by part: ");
  REQUIRE(line_at != std::string::npos);
  const std::string line = out.substr(line_at, out.find('\n', line_at) - line_at);
  // every part and the rest, their shares of the run phase's wall time adding up to it
  double total = 0.0;
  for (const char* part : {"neighbor", "pair", "gather", "integrate", "machine", "measure", "output", "the rest"}) {
    const auto at = line.find(std::string(part) + " ");
    REQUIRE(at != std::string::npos);
    const auto open = line.find('(', at);
    total += std::stod(line.substr(open + 1));
  }
  CHECK(total == Approx(100.0).margin(0.5));
  const auto pair_at = line.find("pair ");
  CHECK(std::stod(line.substr(line.find('(', pair_at) + 1)) > 0.0);  // a bed of touching discs spends time on its pairs
}

TEST_CASE("clumps: bitwise identical for 1, 2 and 4 threads, with forced rebuilds and on Serial", "[determinism]") {
  // a dense placement of two-disc and bubble-packed clumps, deposited and pressed by a lid (tests/scenes/clump_determinism.toml)
  same_hash_everywhere("clump_determinism.toml");
}

TEST_CASE("breakable grains: bitwise identical for 1, 2 and 4 threads with bonds breaking, forced rebuilds and on Serial", "[determinism][bond]") {
  // bonded triangles of seed 000's outlines, weak bonds breaking on landing (tests/scenes/breakable_determinism.toml)
  same_hash_everywhere("breakable_determinism.toml");
}

TEST_CASE("every backend of this build gives the Serial trajectory over 1000 steps", "[determinism]") {
  EngineConfig c = scene_config();
  c.dt = 2e-5;
  c.space = "serial";
  auto a = test::engine(c);
  a->generate();
  a->run(1000);
  CHECK(a->space_name() == "serial");
  CHECK(a->count_contacts() > 20);
  int compared = 0;
  for (const std::string& space : test::spaces()) {
    if (space == "serial") continue;
    INFO("space " << space);
    c.space = space;
    auto b = test::engine(c);
    b->generate();
    b->run(1000);
    CHECK(b->space_name() == space);
    CHECK(max_difference(a->snapshot(), b->snapshot()) == 0.0);
    CHECK(a->state_hash() == b->state_hash());
    ++compared;
  }
  CHECK(compared >= 1);  // CI's build has OpenMP beside Serial
}

TEST_CASE("a forced re-sort and list rebuild leave the trajectory unchanged", "[determinism]") {
  EngineConfig c = scene_config();
  c.dt = 2e-5;
  c.resort_every = 0;
  auto a = test::engine(c);
  auto b = test::engine(c);
  a->generate();
  b->generate();
  for (int k = 0; k < 20; ++k) {
    a->run(50);
    b->run(50);
    b->force_rebuild(true);
  }
  CHECK(b->neighbor_stats().rebuilds > a->neighbor_stats().rebuilds);
  CHECK(a->state_hash() == b->state_hash());
}

TEST_CASE("specialised kernels match the general kernel", "[determinism][menu]") {
  struct Case {
    bool locked;
    double mu_r;
    std::string expect;
  };
  for (const Case& k : {Case{false, 0.1, "rolling"}, Case{false, 0.0, "rot_hist"}, Case{true, 0.0, "locked_hist"}}) {
    EngineConfig c = scene_config();
    c.dt = 2e-5;
    c.rotation_locked = k.locked;
    c.table[0].mu_r = k.mu_r;
    auto s = test::engine(c);
    auto g = test::engine(c, "general");
    CHECK(s->kernel_name() == k.expect);
    CHECK(g->kernel_name() == "general");
    s->generate();
    g->generate();
    s->run(1500);
    g->run(1500);
    const double d = max_difference(s->snapshot(), g->snapshot());
    INFO(k.expect << ": largest difference " << d);
    CHECK(d <= 1e-12);
  }
}

TEST_CASE("the near-wall mask misses no wall contact: the same trajectory as testing every wall", "[determinism][walls]") {
  // a lid driven down fast (the mask is made again every few steps), a segment wall and two planes
  EngineConfig c = scene_config();
  c.dt = 2e-5;
  auto a = test::engine(c);
  c.wall_culling = false;
  auto b = test::engine(c);
  a->generate();
  b->generate();
  a->set_wall_velocity(3, {0.0, -1.0, 0.0});
  b->set_wall_velocity(3, {0.0, -1.0, 0.0});
  a->run(2500);
  b->run(2500);
  CHECK(a->count_contacts() > 20);
  CHECK(a->wall_position(3)[1] < 0.3 - 0.045);  // the lid has moved 150 mask refresh thresholds
  CHECK(max_difference(a->snapshot(), b->snapshot()) == 0.0);
  CHECK(a->state_hash() == b->state_hash());
}

TEST_CASE("results do not depend on the skin or the re-sort (a drum on a clump bed, bitwise)", "[determinism][roller]") {
  // The drum's load was summed in memory order, which the re-sorts change at moments set by the skin: seed 001's
  // roundtrip settled up to 12 % differently with skins of 0.1, 0.2 and 1 r_min (perf/README.md). It is summed in
  // id order now, as every particle sum is (sum_by_id).
  const std::string path = std::string(ROLLERDEM_SOURCE_DIR) + "/apps/scenes/seed001_roundtrip_ci.toml";
  std::ifstream in(path);
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string base = test::replaced(test::replaced(buf.str(), "passes = 2", "passes = 1"), "x_end = 1.4", "x_end = 0.9");
  auto hash = [&](const std::string& neighbor) {
    RunOptions o;
    o.quiet = true;
    o.write_output = false;
    return Simulation(parse_scene(base + neighbor, path), o).run().state_hash;
  };
  const std::uint64_t h = hash("");
  CHECK(hash("\n[neighbor]\nskin = 0.008\n") == h);  // 1 r_min against the default 0.2 r_min
  CHECK(hash("\n[neighbor]\nresort_every = 1\n") == h);
  CHECK(hash("\n[neighbor]\nresort_every = 0\n") == h);  // never re-sorted, not even at an engine's first build
  CHECK(hash("\n[neighbor]\ncheck_max = 1\n") == h);  // the displacement checked every step
  // and with the machine's step in a kernel on the engine's own copy, as a device runs it (kernels/machine_step.hpp)
  RunOptions o;
  o.quiet = true;
  o.write_output = false;
  Scene k = parse_scene(base, path);
  k.engine.machine_kernel = true;
  CHECK(Simulation(k, o).run().state_hash == h);
  // and with each displacement check read a step late, as a device does (engine_impl.hpp step_begin_deferred)
  k.engine.deferred_check = true;
  Simulation deferred(k, o);
  CHECK(deferred.run().state_hash == h);
  CHECK(deferred.engine().neighbor_stats().dangerous == 0);
}

TEST_CASE("a displacement check every few steps rebuilds when one every step would (same trajectory)", "[determinism]") {
  struct Run {
    std::uint64_t hash;
    NeighborStats list;
    HostTraffic traffic;
  };
  auto run = [](int check_max, bool clumps, bool deferred = false) {
    RunOptions o;
    o.quiet = true;
    o.write_output = false;
    const std::string path = std::string(ROLLERDEM_SOURCE_DIR) + "/tests/scenes/" + (clumps ? "clump_determinism.toml" : "determinism.toml");
    Scene sc = load_scene(path);
    sc.engine.check_max = check_max;
    sc.engine.deferred_check = deferred;
    Simulation sim(sc, o);
    const RunSummary s = sim.run();
    return Run{s.state_hash, sim.engine().neighbor_stats(), sim.engine().host_traffic()};
  };
  for (const bool clumps : {false, true}) {
    INFO((clumps ? "clump_determinism.toml" : "determinism.toml"));
    const Run every = run(1, clumps), scheduled = run(50, clumps);
    CHECK(scheduled.hash == every.hash);
    CHECK(scheduled.list.rebuilds == every.list.rebuilds);
    CHECK(scheduled.list.dangerous == 0);
    INFO("checks: every step " << every.list.checks << ", scheduled " << scheduled.list.checks);
    CHECK(scheduled.list.checks * 2 < every.list.checks);
    CHECK(scheduled.traffic.round_trips < every.traffic.round_trips);
    // read a step late (a device's schedule): the same trajectory, no check found a particle already past the half,
    // and the list rebuilds no less often (it rebuilds a step before the half may be passed)
    const Run late = run(50, clumps, true);
    INFO("deferred: " << late.list.rebuilds << " builds, " << late.list.checks << " checks");
    CHECK(late.hash == every.hash);
    CHECK(late.list.dangerous == 0);
    CHECK(late.list.rebuilds >= every.list.rebuilds);
  }
}
