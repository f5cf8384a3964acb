// The error-budget planner (issue 15 item 4): its acceptance rule against hand-computed values, and a plan of a
// small scene whose table agrees with its members' own summaries.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <sys/wait.h>

#include "apps/plan.hpp"
#include "apps/sweep.hpp"
#include "core/scene.hpp"
#include "tests/helpers.hpp"

using namespace rd;
namespace fs = std::filesystem;

namespace {

std::vector<std::map<std::string, std::string>> read_csv(const fs::path& path) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  const auto head = app::split_csv_line(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(f, line)) {
    const auto cells = app::split_csv_line(line);
    std::map<std::string, std::string> r;
    for (std::size_t k = 0; k < head.size() && k < cells.size(); ++k) r[head[k]] = cells[k];
    rows.push_back(r);
  }
  return rows;
}

}  // namespace

TEST_CASE("the planner accepts a setting only when |difference| + 2 SE < T with SE < T/3", "[plan]") {
  const std::vector<double> ref = {1, 2, 3, 4};  // mean 2.5, sample variance 5/3
  auto shifted = [&](double d) {
    std::vector<double> v = ref;
    for (double& x : v) x += d;
    return v;
  };
  const double se = std::sqrt(2.0 * (5.0 / 3.0) / 4.0);  // 0.9129
  {
    const app::Judgement j = app::judge(shifted(0.0), ref, 3.0);
    CHECK(j.std_error == Approx(se).epsilon(1e-12));
    CHECK(j.difference == Approx(0.0).margin(1e-12));
    CHECK(j.verdict == "accepted");  // SE 0.913 < 1, 0 + 1.83 < 3
  }
  CHECK(app::judge(shifted(0.5), ref, 3.0).verdict == "accepted");  // 0.5 + 1.83 = 2.33 < 3
  {
    const app::Judgement j = app::judge(shifted(2.0), ref, 3.0);  // resolved, but 2 + 1.83 = 3.83 > 3
    CHECK(j.difference == Approx(2.0));
    CHECK(j.verdict == "rejected");
    CHECK(j.settled);
  }
  {
    const app::Judgement j = app::judge(shifted(0.0), ref, 2.5);  // SE 0.913 >= 2.5 / 3: more members needed
    CHECK(j.verdict == "undecided");
    CHECK(!j.settled);
    CHECK(!j.accepted);
  }
  // far outside even with a large SE: settled as rejected without more members
  CHECK(app::judge(shifted(10.0), ref, 2.5).verdict == "rejected");
  CHECK(app::judge(shifted(10.0), ref, 2.5).settled);
  CHECK(app::judge({1.0}, ref, 3.0).verdict == "undecided");  // one member has no spread

  app::PlanOptions o;
  app::parse_tolerance("5%", o);
  CHECK(o.relative);
  CHECK(o.tolerance == Approx(0.05));
  app::parse_tolerance("0.002", o);
  CHECK(!o.relative);
  CHECK(o.tolerance == Approx(0.002));
  for (const char* bad : {"0", "-1", "abc", "150%", "1e999", "2 mm"}) {
    INFO(bad);
    CHECK_THROWS_AS(app::parse_tolerance(bad, o), SceneError);
  }
}

TEST_CASE("a plan of a small scene agrees with its members' summaries and refuses bad input", "[plan]") {
  const fs::path dir = fs::temp_directory_path() / "rollerdem_test_plan";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string scene = (dir / "drop.toml").string(), log = (dir / "log.txt").string();
  // the small scene's discs dropped into a box (side walls: none may roll out of the domain)
  const std::string box = test::replaced(test::kSmallScene, "[[particles]]", test::kSideWalls + "[[particles]]");
  std::ofstream(scene) << test::replaced(box, "time = 0.01", "time = 0.3");
  auto run = [&](const std::string& args) {
    const int rc = std::system((std::string(ROLLERDEM_BINARY) + " plan " + scene + " --out " + (dir / "plan").string() + " --no-plot --jobs 2 " + args +
                                " > " + log + " 2>&1")
                                   .c_str());
    std::ifstream in(log);
    return std::make_pair(WEXITSTATUS(rc), std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()));
  };
  {
    const auto [rc, text] = run("--quantity nonsense --tolerance 10% --only dt");
    INFO(text);
    CHECK(rc == 2);
    CHECK(text.find("--quantity 'nonsense' is not in the runs' summary") != std::string::npos);
    CHECK(text.find("bed_dissipated") != std::string::npos);  // the columns it could have named
  }
  {
    const auto [rc, text] = run("--quantity bed_dissipated --tolerance 10% --members 3");
    INFO(text);
    CHECK(rc == 2);
    CHECK(text.find("--members 3: at least 4") != std::string::npos);
  }
  const auto [rc, text] = run("--quantity bed_dissipated --tolerance 50% --only dt --max-members 8");
  INFO(text);
  REQUIRE(rc == 0);
  const auto rows = read_csv(dir / "plan" / "plan.csv");
  REQUIRE(rows.size() == 4);  // reference (safety 0.25), default, dt x 1.5, dt x 2
  CHECK(rows[0].at("setting") == "reference: safety 0.25");
  CHECK(rows[1].at("setting") == "default");
  CHECK(rows[3].at("setting") == "dt x 2");
  // the cost: the steps halve with twice the step, double with half of it (to a step)
  CHECK(std::stod(rows[3].at("particle_steps_vs_default")) == Approx(0.5).epsilon(0.01));
  CHECK(std::stod(rows[0].at("particle_steps_vs_default")) == Approx(2.0).epsilon(0.01));
  // every verdict is the rule applied to the members' own summaries
  auto values = [&](const std::string& slug) {
    std::vector<double> v;
    for (const auto& r : read_csv(dir / "plan" / "runs" / slug / "summary.csv"))
      if (r.at("status") == "complete") v.push_back(std::stod(r.at("bed_dissipated")));
    return v;
  };
  const std::vector<double> ref = values("reference-safety-0p25");
  REQUIRE(ref.size() >= 4);
  double ref_mean = 0;
  for (double x : ref) ref_mean += x / static_cast<double>(ref.size());
  CHECK(ref_mean > 0);  // the discs hit the floor: something to compare
  const double tol = 0.5 * ref_mean;
  CHECK(std::stod(rows[0].at("tolerance")) == Approx(tol).epsilon(1e-5));
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const std::string slug = k == 1 ? "default" : k == 2 ? "dt-x-1p5" : "dt-x-2";
    const std::vector<double> v = values(slug);
    INFO(rows[k].at("setting"));
    CHECK(static_cast<std::size_t>(std::stoi(rows[k].at("members"))) == v.size());
    const app::Judgement j = app::judge(v, ref, tol);
    CHECK(rows[k].at("failed") == "0");  // the discs stay in their box
    CHECK(rows[k].at("verdict") == j.verdict);
    CHECK(std::stod(rows[k].at("difference")) == Approx(j.difference).epsilon(1e-5).margin(1e-12));
    CHECK(std::stod(rows[k].at("std_error")) == Approx(j.std_error).epsilon(1e-5).margin(1e-12));
    // the loop grows an ensemble only while a setting is undecided below the cap
    if (j.verdict == "undecided") CHECK(v.size() == 8);
  }
  CHECK(fs::exists(dir / "plan" / "plan.md"));
  fs::remove_all(dir);
}
