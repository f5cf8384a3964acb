// A run killed with SIGKILL part-way leaves an HDF5 file that opens and holds every record up to the last
// flush: equally spaced series rows with no gap, all columns of equal length, snapshots complete. A run with
// periodic checkpoints, killed again and again and resumed each time, ends bitwise equal to the uninterrupted one.
#include <catch2/catch.hpp>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <chrono>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/scene.hpp"
#include "core/simulation.hpp"

namespace {
std::vector<double> column(hid_t f, const std::string& path) {
  const hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  REQUIRE(d >= 0);
  const hid_t sp = H5Dget_space(d);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp));  // all elements, any rank
  std::vector<double> v(n);
  if (n > 0) H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  return v;
}
}  // namespace

TEST_CASE("a run killed with SIGKILL leaves a readable file with every record up to the last flush", "[io][kill]") {
  const auto dir = std::filesystem::temp_directory_path() / "rollerdem_test_kill";
  std::filesystem::remove_all(dir);
  const std::string h5 = (dir / "kill.h5").string();
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const std::string scene = std::string(ROLLERDEM_SOURCE_DIR) + "/tests/scenes/kill.toml";
    execl(ROLLERDEM_BINARY, ROLLERDEM_BINARY, "run", scene.c_str(), "--out", dir.c_str(), "--quiet", "--threads", "1", (char*)nullptr);
    _exit(127);
  }
  // let it write for a while: wait for the file, then a few seconds more
  for (int i = 0; i < 300 && !std::filesystem::exists(h5); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::this_thread::sleep_for(std::chrono::seconds(4));
  REQUIRE(kill(pid, SIGKILL) == 0);
  int status = 0;
  waitpid(pid, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == SIGKILL);

  // the killed run's rollback journal returns the file to its last flush (the kill may have landed in one):
  // `rollerdem recover`
  const std::string journal = h5 + "-journal";
  REQUIRE(std::filesystem::exists(journal));
  INFO("journal at the kill: " << std::filesystem::file_size(journal) << " bytes, file " << std::filesystem::file_size(h5) << " bytes");
  const std::string log = (dir / "recover.log").string();
  REQUIRE(std::system((std::string(ROLLERDEM_BINARY) + " recover '" + h5 + "' > '" + log + "' 2>&1").c_str()) == 0);
  {
    std::ifstream in(log);
    const std::string said((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    INFO(said);
    CHECK((said.find("rolled back to its last flush") != std::string::npos || said.find("already at its last flush") != std::string::npos));
  }
  CHECK_FALSE(std::filesystem::exists(journal));
  CHECK(std::filesystem::exists(dir / "kill.xdmf"));  // recover writes the snapshots' XDMF the run did not reach

  const hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const auto t = column(f, "/series/energy/time");
  const auto step = column(f, "/series/energy/step");
  const auto ke = column(f, "/series/energy/kinetic_translation");
  const auto wall = column(f, "/series/walls/time");
  INFO(t.size() << " energy rows, last at t = " << (t.empty() ? 0.0 : t.back()) << " s");
  REQUIRE(t.size() > 20);
  CHECK(step.size() == t.size());
  CHECK(ke.size() == t.size());
  CHECK(wall.size() == t.size());
  // rows every series interval from the start, none missing (flushed at every row)
  bool spaced = true, finite = true;
  for (std::size_t k = 2; k < step.size(); ++k) spaced = spaced && step[k] - step[k - 1] == step[2] - step[1];
  for (double v : ke) finite = finite && std::isfinite(v);
  CHECK(spaced);
  CHECK(finite);
  // snapshots written before the kill are complete: positions of all 600 particles
  const hid_t g = H5Gopen2(f, "/snapshots", H5P_DEFAULT);
  REQUIRE(g >= 0);
  H5G_info_t info;
  H5Gget_info(g, &info);
  CHECK(info.nlinks >= 1);
  const auto x0 = column(f, "/snapshots/000000/position");
  CHECK(x0.size() == 2 * 600);
  H5Gclose(g);
  // the run did not finish: no "complete" status
  CHECK(H5Aexists_by_name(f, "/", "status", H5P_DEFAULT) <= 0);
  H5Fclose(f);
}

namespace {
// `rollerdem ARGS` in a child process with its output in `log`; its pid.
pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    std::vector<char*> argv{const_cast<char*>(ROLLERDEM_BINARY)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(ROLLERDEM_BINARY, argv.data());
    _exit(127);
  }
  return pid;
}
std::string state_hash_in(const std::string& log) {
  std::ifstream f(log);
  std::string line, hash;
  while (std::getline(f, line))
    if (line.rfind("state hash: ", 0) == 0) hash = line.substr(12);
  return hash;
}
}  // namespace

TEST_CASE("periodic checkpoints: a run killed with SIGKILL at random moments and resumed from its newest checkpoint ends bitwise equal",
          "[io][kill][restart]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("rollerdem_test_ckpt_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // tests/scenes/restart.toml (a drum vibrating on a bed: machine state, contact and wall histories) with more passes
  const std::string src = std::string(ROLLERDEM_SOURCE_DIR) + "/tests/scenes/restart.toml";
  std::ifstream in(src);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string scene = (dir / "ckpt.toml").string();
  std::ofstream(scene) << rd::set_scene_key(text, src, "roller.passes", "16");
  const std::vector<std::string> common = {"run", scene, "--quiet", "--threads", "1", "--print-hash"};

  auto args = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = common;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  int status = 0;
  const pid_t ref = spawn(args({"--no-output"}), (dir / "ref.log").string());
  waitpid(ref, &status, 0);
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  const std::string expected = state_hash_in((dir / "ref.log").string());
  REQUIRE(expected.size() == 16);

  const std::string base = (dir / "ck").string();
  const std::vector<std::string> periodic = {"--checkpoint", base, "--checkpoint-every", "0.05", "--checkpoint-keep", "2"};
  std::mt19937 rng(20261217);
  std::uniform_int_distribution<int> delay_ms(800, 2500), first_ms(200, 1500);
  int resumed = 0;
  for (int k = 0; k < 4; ++k) {
    std::vector<std::string> a = args({"--out", (dir / ("k" + std::to_string(k))).string()});
    a.insert(a.end(), periodic.begin(), periodic.end());
    if (!rd::latest_checkpoint(base).empty()) {
      a.insert(a.end(), {"--resume", base});
      ++resumed;
    }
    const pid_t pid = spawn(a, (dir / ("k" + std::to_string(k) + ".log")).string());
    // the first run is killed at a random moment after its first checkpoint (past its deposition), the resumed
    // ones at random moments after they start
    if (k == 0)
      for (int i = 0; i < 1200 && rd::numbered_checkpoints(base).empty(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const int ms = k == 0 ? first_ms(rng) : delay_ms(rng);
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    REQUIRE(WIFSIGNALED(status));  // killed before it ended
    INFO("kill " << k << " after " << ms << " ms");
    // the newest two kept; a kill between a new one's rename and the oldest's removal leaves three
    CHECK(rd::numbered_checkpoints(base).size() <= 3);
  }
  CHECK(resumed == 3);
  std::vector<std::string> a = args({"--out", (dir / "last").string(), "--resume", base});
  a.insert(a.end(), periodic.begin(), periodic.end());
  const pid_t last = spawn(a, (dir / "last.log").string());
  waitpid(last, &status, 0);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(state_hash_in((dir / "last.log").string()) == expected);
  CHECK(rd::numbered_checkpoints(base).size() == 2);
  fs::remove_all(dir);
}
