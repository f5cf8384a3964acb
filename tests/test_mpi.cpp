// Sweeps over MPI ranks (issue 18 item 2): `mpirun -np 2 rollerdem sweep` gives the one-process sweep's summary,
// bitwise per case; a killed case is reported and the others complete; a killed rank ends the job, and a rerun
// skips the cases already complete. Skipped where mpirun is missing or the build has no MPI.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "apps/mpi_world.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kScene = std::string(ROLLERDEM_SOURCE_DIR) + "/tests/scenes/restart.toml";
const std::string kAxis = " --axis roller.frequency=10,15,20,25 --case-threads 1 --no-plot";

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

bool have_mpirun() { return rd::app::MpiWorld::built_with_mpi() && std::system("command -v mpirun > /dev/null 2>&1") == 0; }

// Open MPI as root (CI), more ranks than cores, and no shared-memory single copy (containers forbid the ptrace it
// needs): what the README's MPI line says too
const std::string kMpirun = "mpirun --allow-run-as-root --oversubscribe --mca btl_vader_single_copy_mechanism none ";
std::string mpirun(int n) { return kMpirun + "-np " + std::to_string(n) + " "; }

std::string sweep_cmd(const fs::path& out, const std::string& extra = "") {
  return std::string(ROLLERDEM_BINARY) + " sweep " + kScene + kAxis + " --out " + out.string() + extra;
}

// Every case's summary cells but its wall time, by case index.
std::map<std::string, std::string> cases_of(const fs::path& csv) {
  std::map<std::string, std::string> out;
  std::ifstream in(csv);
  std::string header, line;
  std::getline(in, header);
  std::vector<std::string> h;
  std::string x;
  for (std::istringstream a(header); std::getline(a, x, ',');) h.push_back(x);
  while (std::getline(in, line)) {
    std::vector<std::string> v;
    for (std::istringstream b(line); std::getline(b, x, ',');) v.push_back(x);
    std::string kept;
    for (std::size_t k = 0; k < h.size() && k < v.size(); ++k)
      if (h[k] != "wall_seconds") kept += h[k] + "=" + v[k] + ";";
    if (!v.empty()) out[v[0]] = kept;
  }
  return out;
}

pid_t spawn_shell(const std::string& cmd) {
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/bash", "bash", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// A process whose command line holds every one of `words` (and, if given, whose environment holds `env`), or -1.
pid_t find_process(const std::vector<std::string>& words, const std::string& env = "") {
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmd = slurp(e.path() / "cmdline");
    for (char& c : cmd)
      if (c == '\0') c = ' ';
    bool all = !cmd.empty();
    for (const auto& w : words) all = all && cmd.find(w) != std::string::npos;
    if (!all) continue;
    if (!env.empty()) {
      std::string en = slurp(e.path() / "environ");
      for (char& c : en)
        if (c == '\0') c = '\n';
      if (("\n" + en).find("\n" + env + "\n") == std::string::npos) continue;
    }
    return static_cast<pid_t>(std::stol(name));
  }
  return -1;
}

int exit_code(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status); }

// `cmd` with its output in `log`: its exit code and the output
std::pair<int, std::string> shell(const std::string& cmd, const fs::path& log) {
  const int rc = std::system((cmd + " > " + log.string() + " 2>&1").c_str());
  return {exit_code(rc), slurp(log)};
}

}  // namespace

TEST_CASE("sweeps over MPI: the one-process summary bitwise per case, a killed case reported, a killed rank resumed", "[sweep][mpi]") {
  if (!have_mpirun()) {
    WARN("skipped: no mpirun, or this build has no MPI");
    return;
  }
  const fs::path dir = fs::temp_directory_path() / ("rollerdem_test_mpi_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);

  // the reference: one process, two cases at once (run once: Catch enters the test again for every section)
  static std::map<std::string, std::string> ref;
  if (ref.empty()) {
    REQUIRE(shell(sweep_cmd(dir / "one", " --jobs 2"), dir / "one.log").first == 0);
    ref = cases_of(dir / "one" / "summary.csv");
  }
  REQUIRE(ref.size() == 4);
  for (const auto& [k, row] : ref) CHECK(row.find("status=complete;") != std::string::npos);

  SECTION("two ranks: the same summary, bitwise per case; more ranks than cases say so") {
    const auto [rc, log] = shell(mpirun(2) + sweep_cmd(dir / "two"), dir / "two.log");
    INFO(log);
    REQUIRE(rc == 0);
    CHECK(log.find("rank 0 of 2") != std::string::npos);
    CHECK(log.find("rank 1 of 2") != std::string::npos);
    CHECK(cases_of(dir / "two" / "summary.csv") == ref);
    int specimens = 0;
    for (const auto& e : fs::directory_iterator(dir / "two" / "specimens")) specimens += e.path().extension() == ".state";
    CHECK(specimens == 1);  // prepared once, by one rank, for all
    // a rerun with three ranks: nothing left to run, every rank says so, the summary unchanged
    const auto [rc3, log3] = shell(mpirun(3) + sweep_cmd(dir / "two"), dir / "three.log");
    INFO(log3);
    CHECK(rc3 == 0);
    CHECK(log3.find("rank 2 of 3") != std::string::npos);
    CHECK(log3.find("has no case to run") != std::string::npos);
    CHECK(cases_of(dir / "two" / "summary.csv") == ref);
  }

  SECTION("an output folder one rank cannot write is refused at the start, naming the rank") {
    // the same relative --out from two working directories: for rank 1 it is a file, not a folder
    fs::create_directories(dir / "a");
    fs::create_directories(dir / "b");
    std::ofstream(dir / "b" / "out") << "not a folder\n";
    const std::string one = std::string(ROLLERDEM_BINARY) + " sweep " + kScene + kAxis + " --out out";
    const auto [rc, log] =
        shell(kMpirun + "-np 1 --wdir " + (dir / "a").string() + " " + one + " : -np 1 --wdir " + (dir / "b").string() + " " + one, dir / "unwritable.log");
    INFO(log);
    CHECK(rc != 0);
    CHECK(log.find("cannot be written from rank 1") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "a" / "out" / "cases"));  // nothing ran
  }

  SECTION("a killed case is reported, the others complete") {
    const fs::path out = dir / "killcase";
    const pid_t job = spawn_shell(mpirun(2) + sweep_cmd(out) + " > " + (dir / "killcase.log").string() + " 2>&1");
    pid_t victim = -1;
    for (int i = 0; i < 3000 && victim < 0; ++i) {
      victim = find_process({" run ", (out / "cases").string(), "--load-prepared"});
      if (victim < 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    REQUIRE(victim > 0);
    kill(victim, SIGKILL);
    int status = 0;
    waitpid(job, &status, 0);
    const std::string log = slurp(dir / "killcase.log");
    INFO(log);
    CHECK(exit_code(status) == 1);  // the sweep's verdict: a case failed
    const auto got = cases_of(out / "summary.csv");
    REQUIRE(got.size() == 4);
    int failed = 0;
    for (const auto& [k, row] : got) {
      if (row.find("status=failed: exit 137") != std::string::npos) ++failed;
      else CHECK(row == ref.at(k));
    }
    CHECK(failed == 1);
  }

  SECTION("a killed rank ends the job; a rerun skips the complete cases and ends as the reference") {
    const fs::path out = dir / "killrank";
    const pid_t job = spawn_shell(mpirun(2) + sweep_cmd(out) + " > " + (dir / "killrank.log").string() + " 2>&1");
    // rank 1, once some case is complete
    auto complete = [&] {
      int n = 0;
      if (fs::exists(out / "cases"))
        for (const auto& e : fs::directory_iterator(out / "cases")) n += fs::exists(e.path() / "summary.csv");
      return n;
    };
    for (int i = 0; i < 6000 && complete() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const pid_t rank1 = find_process({" sweep ", out.string()}, "OMPI_COMM_WORLD_RANK=1");
    REQUIRE(rank1 > 0);
    kill(rank1, SIGKILL);
    int status = 0;
    waitpid(job, &status, 0);
    INFO(slurp(dir / "killrank.log"));
    CHECK(exit_code(status) != 0);
    // its cases die with it: within 10 s (a loaded machine takes a while to take the job down; a case that wrote
    // its summary before it died is complete, so the count waits for them)
    bool cases_alive = true;
    for (int i = 0; i < 1000 && cases_alive; ++i) {
      cases_alive = find_process({" run ", (out / "cases").string()}) > 0;
      if (cases_alive) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    CHECK_FALSE(cases_alive);
    const int done = complete();
    CHECK(done >= 1);
    CHECK(done < 4);
    CHECK_FALSE(fs::exists(out / "summary.csv"));
    const auto [rc, log] = shell(mpirun(2) + sweep_cmd(out), dir / "rerun.log");
    INFO(log);
    CHECK(rc == 0);
    CHECK(log.find(std::to_string(done) + " already complete") != std::string::npos);
    CHECK(cases_of(out / "summary.csv") == ref);
  }
  fs::remove_all(dir);
}
