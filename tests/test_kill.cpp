// A run killed with SIGKILL part-way leaves an HDF5 file that opens and holds every record up to the last
// flush: equally spaced series rows with no gap, all columns of equal length, snapshots complete.
#include <catch2/catch.hpp>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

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
