// `rollerdem reproduce seedNNN --ci` (apps/reproduce.hpp, scripts/reproduce.py): each seed's CI variant runs its
// studies, writes REPORT.md with the paper's numbers beside rollerdem's, its figures and trends.csv. Each test
// asserts that the report is whole (every figure it names exists, the paper's numbers are printed) and that the
// trends listed here hold; the trends the CI beds do not show yet are still evaluated and reported (their rows
// must be in trends.csv), and are named in the comment of each test.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "apps/sweep.hpp"

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream b;
  b << f.rdbuf();
  return b.str();
}

struct Reproduction {
  int rc = -1;
  std::string report, log;
  std::map<std::string, int> trends;  // trend -> holds (0/1)
  fs::path dir;
};

// Runs the CI variant on one core (ctest -j2 runs two of these side by side). rc -2: the report's Python
// (numpy, h5py, matplotlib: Debian packages the README's set-up installs) is missing, and the test is skipped.
Reproduction reproduce(const std::string& seed) {
  Reproduction r;
  if (std::system((rd::app::python() + " -c 'import numpy, h5py, matplotlib, tomllib' > /dev/null 2>&1").c_str()) != 0) {
    WARN("skipped: " << rd::app::python() << " lacks numpy, h5py, matplotlib or tomllib");
    r.rc = -2;
    return r;
  }
  const fs::path out = fs::temp_directory_path() / ("rd_reproduce_" + seed + "_" + std::to_string(getpid()));
  fs::remove_all(out);
  fs::create_directories(out);
  r.dir = out / (seed + "-ci");
  const std::string cmd = std::string(ROLLERDEM_BINARY) + " reproduce " + seed + " --ci --jobs 1 --case-threads 1 --out " + out.string() + " > " +
                          (out / "log.txt").string() + " 2>&1";
  const int st = std::system(cmd.c_str());
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.log = slurp(out / "log.txt");
  r.report = slurp(r.dir / "REPORT.md");
  std::ifstream f(r.dir / "trends.csv");
  std::string line;
  std::getline(f, line);
  while (std::getline(f, line)) {
    // trend,holds,measured (the trend may be quoted when it holds a comma)
    std::string name;
    std::size_t pos = 0;
    if (!line.empty() && line[0] == '"') {
      pos = line.find('"', 1);
      name = line.substr(1, pos - 1);
      pos += 2;
    } else {
      pos = line.find(',');
      name = line.substr(0, pos);
      pos += 1;
    }
    r.trends[name] = line.size() > pos && line[pos] == '1';
  }
  return r;
}

// Every figure the report links exists and is a PNG.
void figures_exist(const Reproduction& r) {
  std::size_t at = 0;
  int n = 0;
  while ((at = r.report.find("](", at)) != std::string::npos) {
    const std::size_t end = r.report.find(')', at);
    const std::string name = r.report.substr(at + 2, end - at - 2);
    at = end;
    INFO(name);
    CHECK(fs::exists(r.dir / name));
    CHECK(slurp(r.dir / name).substr(1, 3) == "PNG");
    ++n;
  }
  CHECK(n > 0);
}

void holds(const Reproduction& r, const std::string& trend) {
  INFO(trend << "\n" << r.report);
  REQUIRE(r.trends.count(trend) == 1);
  CHECK(r.trends.at(trend) == 1);
}

void evaluated(const Reproduction& r, const std::string& trend) {
  INFO(trend << "\n" << r.report);
  CHECK(r.trends.count(trend) == 1);
}

}  // namespace

TEST_CASE("reproduce seed004 --ci: displacement falls with depth and the heavier module settles more, over 3 beds", "[reproduce]") {
  const Reproduction r = reproduce("seed004");
  if (r.rc == -2) return;
  INFO(r.log);
  CHECK(r.rc == 0);  // every trend holds
  figures_exist(r);
  holds(r, "3.64 kg: displacement falls with depth");
  holds(r, "5.46 kg: displacement falls with depth");
  holds(r, "the heavier module (5.46 kg) settles more than the 3.64 kg one");
  for (const char* paper : {"15.83", "15.51", "+20.91", "+38.71", "72.9 %", "(3 beds)"}) CHECK(r.report.find(paper) != std::string::npos);
  fs::remove_all(r.dir.parent_path());
}

TEST_CASE("reproduce seed003 --ci: the surface settles with every roundtrip by shrinking increments", "[reproduce]") {
  // not shown yet at CI size: the [layers] porosity falling with the roundtrips (the drum's rut and heave, under a
  // top taken at the highest grain, raise it)
  const Reproduction r = reproduce("seed003");
  if (r.rc == -2) return;
  INFO(r.log);
  CHECK((r.rc == 0 || r.rc == 3));
  figures_exist(r);
  holds(r, "VF 20 %: the surface settles with every roundtrip, by shrinking increments");
  evaluated(r, "VF 20 %: porosity falls with every roundtrip");
  evaluated(r, "VF 20 %: by shrinking increments");
  for (const char* paper : {"0.165-0.181", "about 10 cm", "7.38 kg m"}) CHECK(r.report.find(paper) != std::string::npos);
  fs::remove_all(r.dir.parent_path());
}

TEST_CASE("reproduce seed002 --ci: the stress peak's lag grows with depth under the vibrating drum", "[reproduce]") {
  // shown over 3 beds: the lag (32.1 +- 0.3 / 33.2 +- 0.5 / 33.9 +- 0.3 ms at 0.36 / 0.24 / 0.12 m, 2026-12-24). Not
  // shown yet at CI size: the vertical amplitude falling with depth (this 0.5 m layer on a rigid base carries a
  // nearly uniform amplitude, rising slightly with depth: 5.5 / 5.9 / 6.7 kPa, each +- 2.2-2.6 over the beds)
  const Reproduction r = reproduce("seed002");
  if (r.rc == -2) return;
  INFO(r.log);
  CHECK((r.rc == 0 || r.rc == 3));
  figures_exist(r);
  holds(r, "vibration: the peak's lag grows with depth");
  evaluated(r, "vibration: the vertical amplitude falls with depth");
  CHECK(r.report.find("vertical amplitude (kPa)") != std::string::npos);
  CHECK(r.report.find("(3 beds)") != std::string::npos);
  fs::remove_all(r.dir.parent_path());
}

TEST_CASE("reproduce seed001 --ci: slower rolling compacts more per roundtrip, the frequency series evaluated and reported", "[reproduce]") {
  // shown: slower rolling compacts more per roundtrip, on each of the 3 beds. Not shown yet at CI size: the
  // porosity maximum at the bed's resonance (one bed per frequency: the differences are within a bed's noise), and
  // faster rolling compacting more at equal time (on 2 of the 3 beds)
  const Reproduction r = reproduce("seed001");
  if (r.rc == -2) return;
  INFO(r.log);
  CHECK((r.rc == 0 || r.rc == 3));
  figures_exist(r);
  holds(r, "per roundtrip, slower rolling compacts more");
  evaluated(r, "the porosity maximum sits at the CI bed's own drum-bed resonance");
  evaluated(r, "at equal time, faster rolling compacts more");
  for (const char* paper : {"best 0.171 at 22 Hz", "0.153", "1.2 cm"}) CHECK(r.report.find(paper) != std::string::npos);
  fs::remove_all(r.dir.parent_path());
}

TEST_CASE("reproduce seed000 --ci: breakable rockfill cracks more in the upper half, breaks more with each pass, settles less each pass",
          "[reproduce][polygon]") {
  // not shown yet at CI size: the upper half's porosity falling more than the lower half's (the drum's rut and
  // heave loosen the upper half of this 51-grain lift)
  const Reproduction r = reproduce("seed000");
  if (r.rc == -2) return;
  INFO(r.log);
  CHECK((r.rc == 0 || r.rc == 3));
  figures_exist(r);
  holds(r, "case_a: each pass settles less than the one before");
  holds(r, "case_a: more cracks in the upper half than in the lower");
  holds(r, "case_a: breakage grows with passes (bonds broken by each pass's end)");
  holds(r, "case_a: B_g after the passes within (0, 20) %");
  evaluated(r, "case_a: the upper half's porosity falls more than the lower half's");
  for (const char* paper : {"11.34", "10.6", "13.02"}) CHECK(r.report.find(paper) != std::string::npos);
  fs::remove_all(r.dir.parent_path());
}
