// rollerdem_fuzz: a seeded mutation fuzzer (issue 17 item 5) for the scene checker and the saved-state reader.
//   rollerdem_fuzz scenes --corpus A.toml B.toml ... [--executions N] [--seconds T] [--seed S] [--out DIR]
//   rollerdem_fuzz states --scene SCENE.toml [...]
// scenes: each input is a corpus scene with 1-3 mutations (numbers replaced by extreme values, strings by hostile
// ones, lines deleted, duplicated, swapped or spliced from another scene, bytes flipped, deep nesting, long arrays),
// at most 1 MB, put through everything `rollerdem check` does (parse_scene, check_scene, describe,
// count_gradations, the kernel choice). states: each input is a prepared specimen of SCENE or a checkpoint of its
// run (both made once, at the start), with its blocks, extents, values or bytes mutated and its checksum made valid
// again, loaded (--load-prepared, --resume) and run for 0.2 s of wall time (Simulation, output off). Inputs run in batches in child processes: a crash (signal) or a hang (more than
// --timeout s) ends only its batch and is counted, its input kept as OUT/crash-N or OUT/hang-N (OUT/other-N: the
// first 20 inputs refused with an exception that is not a named scene error, to read; OUT/slow-N: the first 20
// taking more than a quarter of --timeout); an input that
// needs more than --memory-mb (address-space limit; not under ASan) counts as a memory finding. Prints the counts
// and exits 1 if there was any crash, hang or memory finding.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/io/state_file.hpp"
#include "core/runtime.hpp"
#include "core/scene.hpp"
#include "core/scene_checks.hpp"
#include "core/simulation.hpp"
#include "core/specimen.hpp"

namespace fs = std::filesystem;
using namespace rd;

namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAsan = true;
#else
constexpr bool kAsan = false;
#endif
constexpr std::size_t kMaxInput = 1 << 20;  // 1 MB

enum Outcome : int { kAccepted = 0, kRefused, kOtherError, kMemory, kOutcomes };
const char* kOutcomeNames[] = {"accepted", "refused (named error)", "other error", "memory"};

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void write_file(const std::string& path, const std::string& data) { std::ofstream(path, std::ios::binary | std::ios::trunc) << data; }

using Rng = std::mt19937_64;
std::size_t pick(Rng& r, std::size_t n) { return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(r); }

const std::vector<std::string> kNumbers = {"0",     "-0",   "-1",   "1",    "2",      "0.5",   "1e-300", "5e-324", "1e308",  "1e999", "-1e999",
                                           "nan",   "inf",  "-inf", "1e15", "1e-9",   "1e6",   "-1e6",   "3",      "1e200",  "-5",    "100000",
                                           "9223372036854775807", "99999999999999999999", "-9223372036854775808", "2147483648", "1e-30", "0.999999"};
const std::vector<std::string> kStrings = {"\"\"", "\"auto\"", "\"/dev/zero\"", "\"x.xdmf\"", "\"sand\"", "\"steel\"", "\"drum\"", "\"plane\"", "\"linear\"",
                                           "\"hertz_mindlin\"", "\"dense\"", "\"..\"", "\"/\"", "\"" + std::string(3000, 'a') + "\"", "\"\\\"\\\"\\\"\"",
                                           "\"nonexistent.csv\"", "\"general\"", "\"cuda\"", "\"uniform\"", "\"gaussian\""};
const std::vector<std::string> kHeaders = {"[scene]", "[domain]", "[[material]]", "[[contact]]", "[[wall]]", "[[particles]]", "[run]", "[roller]",
                                           "[output]", "[settlement]", "[layers]", "[[measure]]", "[particles.breakable]", "[calibration]", "[[stage]]"};

bool number_char(char c) { return (c >= '0' && c <= '9') || c == '.' || c == 'e' || c == 'E' || c == '-' || c == '+' || c == '_'; }

// Spans [begin, end) of numbers and of double-quoted strings outside comments.
void tokens(const std::string& t, std::vector<std::pair<std::size_t, std::size_t>>& nums, std::vector<std::pair<std::size_t, std::size_t>>& strs) {
  for (std::size_t i = 0; i < t.size();) {
    const char c = t[i];
    if (c == '#') {
      while (i < t.size() && t[i] != '\n') ++i;
    } else if (c == '"') {
      std::size_t j = i + 1;
      while (j < t.size() && t[j] != '"' && t[j] != '\n') j += t[j] == '\\' ? 2 : 1;
      strs.emplace_back(i, std::min(j + 1, t.size()));
      i = j + 1;
    } else if ((c >= '0' && c <= '9') || ((c == '-' || c == '+') && i + 1 < t.size() && t[i + 1] >= '0' && t[i + 1] <= '9')) {
      std::size_t j = i + 1;
      while (j < t.size() && number_char(t[j])) ++j;
      if (i == 0 || !(std::isalnum(static_cast<unsigned char>(t[i - 1])) || t[i - 1] == '_')) nums.emplace_back(i, j);
      i = j;
    } else {
      ++i;
    }
  }
}

std::vector<std::string> lines_of(const std::string& t) {
  std::vector<std::string> out;
  std::size_t a = 0;
  while (a <= t.size()) {
    const std::size_t b = t.find('\n', a);
    out.push_back(t.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) break;
    a = b + 1;
  }
  return out;
}
std::string join(const std::vector<std::string>& ls) {
  std::string out;
  for (std::size_t k = 0; k < ls.size(); ++k) out += ls[k] + (k + 1 < ls.size() ? "\n" : "");
  return out;
}

std::string mutate_scene(std::string t, const std::vector<std::string>& corpus, Rng& r) {
  const int rounds = 1 + static_cast<int>(pick(r, 3));
  for (int m = 0; m < rounds; ++m) {
    std::vector<std::pair<std::size_t, std::size_t>> nums, strs;
    tokens(t, nums, strs);
    switch (pick(r, 12)) {
      case 0:
      case 1:
      case 2:  // a number (the most common: ranges are what the checker guards)
        if (!nums.empty()) {
          const auto [a, b] = nums[pick(r, nums.size())];
          t.replace(a, b - a, kNumbers[pick(r, kNumbers.size())]);
        }
        break;
      case 3:
        if (!strs.empty()) {
          const auto [a, b] = strs[pick(r, strs.size())];
          t.replace(a, b - a, kStrings[pick(r, kStrings.size())]);
        }
        break;
      case 4: {  // delete a line
        auto ls = lines_of(t);
        if (ls.size() > 1) ls.erase(ls.begin() + static_cast<long>(pick(r, ls.size())));
        t = join(ls);
        break;
      }
      case 5: {  // duplicate a line elsewhere
        auto ls = lines_of(t);
        const std::string l = ls[pick(r, ls.size())];
        ls.insert(ls.begin() + static_cast<long>(pick(r, ls.size() + 1)), l);
        t = join(ls);
        break;
      }
      case 6: {  // swap two lines
        auto ls = lines_of(t);
        std::swap(ls[pick(r, ls.size())], ls[pick(r, ls.size())]);
        t = join(ls);
        break;
      }
      case 7: {  // a line, or a whole table, from another scene
        const auto other = lines_of(corpus[pick(r, corpus.size())]);
        auto ls = lines_of(t);
        const std::size_t from = pick(r, other.size()), len = 1 + pick(r, 12);
        ls.insert(ls.begin() + static_cast<long>(pick(r, ls.size() + 1)), other.begin() + static_cast<long>(from),
                  other.begin() + static_cast<long>(std::min(other.size(), from + len)));
        t = join(ls);
        break;
      }
      case 8: {  // bytes
        const int k = 1 + static_cast<int>(pick(r, 4));
        for (int q = 0; q < k && !t.empty(); ++q) {
          const std::size_t at = pick(r, t.size());
          switch (pick(r, 3)) {
            case 0: t[at] = static_cast<char>(pick(r, 256)); break;
            case 1: t.erase(at, 1); break;
            default: t.insert(at, 1, "[]{}=\",.#\n\\0"[pick(r, 12)]); break;
          }
        }
        break;
      }
      case 9: {  // a table header
        auto ls = lines_of(t);
        ls.insert(ls.begin() + static_cast<long>(pick(r, ls.size() + 1)), kHeaders[pick(r, kHeaders.size())]);
        t = join(ls);
        break;
      }
      case 10: {  // a number becomes a long array or a deep nesting
        if (nums.empty()) break;
        const auto [a, b] = nums[pick(r, nums.size())];
        const std::size_t n = 1 + pick(r, pick(r, 2) ? 50 : 20000);
        std::string v;
        if (pick(r, 2)) {
          v = "[";
          for (std::size_t k = 0; k < n; ++k) v += (k ? ", " : "") + kNumbers[pick(r, kNumbers.size())];
          v += "]";
        } else {
          const std::size_t depth = std::min<std::size_t>(n, 200);
          v = std::string(depth, '[') + "1" + std::string(depth, ']');
        }
        t.replace(a, b - a, v);
        break;
      }
      default: {  // a value becomes an inline table, a boolean or a date
        if (nums.empty()) break;
        const auto [a, b] = nums[pick(r, nums.size())];
        const char* vs[] = {"{ a = 1 }", "true", "1979-05-27T07:32:00Z", "\"1.0\"", "[]", "[[1, 2], [3]]"};
        t.replace(a, b - a, vs[pick(r, 6)]);
        break;
      }
    }
    if (t.size() > kMaxInput) t.resize(kMaxInput);
  }
  return t;
}

Outcome check_scene_text(const std::string& text, const std::string& path) {
  try {
    Scene s = parse_scene(text, path);
    const TimestepChoice tc = check_scene(s);
    (void)describe(s, tc);
    count_gradations(s);
    (void)choose_kernel(s.engine, needs_of(s.engine));
    return kAccepted;
  } catch (const SceneError&) {
    return kRefused;
  } catch (const std::bad_alloc&) {
    return kMemory;
  } catch (const std::exception&) {
    return kOtherError;
  }
}

// ---- states
const std::vector<long long> kInts = {0, -1, 1, 2, 3, 7, 8, 16, 17, 255, 1ll << 31, (1ll << 31) - 1, 1ll << 40, 1ll << 62, -(1ll << 62), 1000000007};
const std::vector<double> kDoubles = {0.0, -1.0, 1e308, -1e308, 5e-324, 1e-300, 1e15, 0.5};

void put_random_value(std::vector<unsigned char>& bytes, Rng& r) {
  if (bytes.empty()) return;
  const int width = bytes.size() >= 8 && pick(r, 2) ? 8 : 4;
  if (bytes.size() < static_cast<std::size_t>(width)) return;
  const std::size_t at = width * pick(r, bytes.size() / width);
  if (width == 4) {
    const int v = static_cast<int>(kInts[pick(r, kInts.size())]);
    std::memcpy(bytes.data() + at, &v, 4);
  } else if (pick(r, 2)) {
    const long long v = kInts[pick(r, kInts.size())];
    std::memcpy(bytes.data() + at, &v, 8);
  } else {
    double v = kDoubles[pick(r, kDoubles.size())];
    if (pick(r, 4) == 0) v = std::numeric_limits<double>::quiet_NaN();
    if (pick(r, 4) == 0) v = std::numeric_limits<double>::infinity();
    std::memcpy(bytes.data() + at, &v, 8);
  }
}

// A mutated copy of the state: structured (a block's value, extents or bytes, a host value or array), or raw bytes
// of the written file with its checksum made valid again.
std::string mutate_state(const io::SavedState& base, const std::string& path, Rng& r) {
  io::SavedState s = base;
  const int rounds = 1 + static_cast<int>(pick(r, 3));
  for (int m = 0; m < rounds; ++m) {
    switch (pick(r, 8)) {
      case 0:
      case 1:
      case 2: {  // a value inside an engine block
        auto& b = s.engine.blocks[pick(r, s.engine.blocks.size())].second;
        put_random_value(b.bytes, r);
        break;
      }
      case 3: {  // extents
        auto& b = s.engine.blocks[pick(r, s.engine.blocks.size())].second;
        b.extents[pick(r, 3)] = kInts[pick(r, kInts.size())];
        break;
      }
      case 4: {  // block length or order
        auto& blocks = s.engine.blocks;
        if (pick(r, 2)) {
          auto& b = blocks[pick(r, blocks.size())].second;
          b.bytes.resize(pick(r, 2) ? b.bytes.size() / 2 : b.bytes.size() + 8 * (1 + pick(r, 4)));
        } else {
          std::swap(blocks[pick(r, blocks.size())], blocks[pick(r, blocks.size())]);
        }
        break;
      }
      case 5: {  // a host value
        if (s.values.empty()) break;
        auto it = s.values.begin();
        std::advance(it, static_cast<long>(pick(r, s.values.size())));
        const double vs[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), -1.0, 1e300, 0.0, 1e18, -1e18, 2.5};
        it->second = vs[pick(r, 8)];
        break;
      }
      case 6: {  // a host array
        if (s.arrays.empty()) break;
        auto it = s.arrays.begin();
        std::advance(it, static_cast<long>(pick(r, s.arrays.size())));
        if (pick(r, 2) && !it->second.empty()) it->second[pick(r, it->second.size())] = std::numeric_limits<double>::quiet_NaN();
        else it->second.resize(pick(r, 2) ? it->second.size() / 2 : it->second.size() + 1 + pick(r, 10));
        break;
      }
      default: {  // the strings the loader compares
        const char* ks[] = {"", "general", "x", "frictionless"};
        s.engine.kernel = pick(r, 3) ? s.engine.kernel : ks[pick(r, 4)];
        s.engine.dim = pick(r, 4) ? s.engine.dim : static_cast<int>(kInts[pick(r, kInts.size())]);
        break;
      }
    }
  }
  io::write_state_file(path, s);
  if (pick(r, 5) == 0) {  // raw: the framing itself, checksum recomputed (FNV-1a 64 of all before it)
    std::string data = read_file(path);
    if (data.size() > 24) {
      for (int q = 0, k = 1 + static_cast<int>(pick(r, 8)); q < k; ++q) data[16 + pick(r, data.size() - 24)] = static_cast<char>(pick(r, 256));
      std::uint64_t h = 1469598103934665603ull;
      for (std::size_t k = 0; k < data.size() - 8; ++k) h = (h ^ static_cast<unsigned char>(data[k])) * 1099511628211ull;
      std::memcpy(data.data() + data.size() - 8, &h, 8);
      write_file(path, data);
    }
  }
  return read_file(path);
}

Outcome run_state(const Scene& scene, const std::string& path, bool checkpoint) {
  try {
    RunOptions o;
    o.write_output = false;
    o.quiet = true;
    (checkpoint ? o.resume : o.load_prepared) = path;
    o.max_wall_seconds = 0.2;
    Simulation sim(scene, o);
    (void)sim.run();
    return kAccepted;
  } catch (const SceneError&) {
    return kRefused;
  } catch (const SimulationError&) {
    return kRefused;  // the run's diagnosis (exit 3)
  } catch (const std::bad_alloc&) {
    return kMemory;
  } catch (const std::exception&) {
    return kOtherError;
  }
}

struct Totals {
  long long executions = 0, crashes = 0, hangs = 0;
  long long outcome[kOutcomes] = {};
  double slowest_ms = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rollerdem_fuzz: seeded mutation fuzzing of the scene checker and the saved-state reader"};
  std::string mode, out = "out/fuzz", scene_path;
  std::vector<std::string> corpus_files;
  long long executions = 100000, batch = 0;
  double seconds = 1800, timeout = 10;
  std::uint64_t seed = 1;
  long long memory_mb = 1024;
  app.add_option("mode", mode, "scenes or states")->required()->check(CLI::IsMember({"scenes", "states"}));
  app.add_option("--corpus", corpus_files, "scenes: the seed inputs");
  app.add_option("--scene", scene_path, "states: the scene whose prepared specimen is mutated");
  app.add_option("--executions", executions, "stop after this many inputs")->capture_default_str();
  app.add_option("--seconds", seconds, "or after this wall time")->capture_default_str();
  app.add_option("--seed", seed, "of the mutations")->capture_default_str();
  app.add_option("--out", out, "folder of the reproducers (crash-N, hang-N, memory-N; other-N: the first 20 inputs refused with an error that is not a scene error) and the current input")->capture_default_str();
  app.add_option("--timeout", timeout, "seconds an input may take before it counts as a hang")->capture_default_str();
  app.add_option("--memory-mb", memory_mb, "address space an input may use (not enforced under ASan)")->capture_default_str();
  app.add_option("--batch", batch, "inputs per child process (default 400 scenes, 25 states)");
  CLI11_PARSE(app, argc, argv);
  const bool scenes = mode == "scenes";
  if (batch <= 0) batch = scenes ? 400 : 25;
  fs::create_directories(out);
  const std::string current = out + (scenes ? "/current.toml" : "/current.state");

  std::vector<std::string> corpus, corpus_paths;
  std::vector<io::SavedState> bases;  // states: the prepared specimen (even inputs) and a checkpoint (odd)
  if (scenes) {
    for (const auto& f : corpus_files) {
      corpus.push_back(read_file(f));
      corpus_paths.push_back(f);
    }
    if (corpus.empty()) {
      fmt::print(stderr, "error: scenes: give --corpus files\n");
      return 2;
    }
  } else {
    if (scene_path.empty()) {
      fmt::print(stderr, "error: states: give --scene\n");
      return 2;
    }
    // the specimen, prepared in a child (Kokkos is started in children only: fork after it is not safe)
    const std::string seed_state = out + "/seed.state", seed_checkpoint = out + "/seed.checkpoint";
    const pid_t pid = fork();
    if (pid == 0) {
      int rc = 0;
      {
        KokkosSession kokkos(1);
        try {
          RunOptions o;
          o.write_output = false;
          o.quiet = true;
          o.save_prepared = seed_state;
          o.prepare_only = true;
          const Scene scene = load_scene(scene_path);
          (void)Simulation(scene, o).run();
          // and a checkpoint at the run phase's first series row, from that specimen
          RunOptions c;
          c.write_output = false;
          c.quiet = true;
          c.load_prepared = seed_state;
          c.checkpoint_at = 0.0;
          c.checkpoint_file = seed_checkpoint;
          c.max_wall_seconds = 2.0;
          (void)Simulation(scene, c).run();
          if (!fs::exists(seed_checkpoint)) throw std::runtime_error("no checkpoint was written within 2 s of the run phase");
        } catch (const std::exception& e) {
          fmt::print(stderr, "error: preparing {}: {}\n", scene_path, e.what());
          rc = 1;
        }
      }
      _exit(rc);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return 1;
    bases = {io::read_state_file(seed_state), io::read_state_file(seed_checkpoint)};
  }

  Totals tot;
  std::vector<std::pair<long long, std::string>> kept_inputs;
  int slow_kept = 0;  // inputs to keep after the batch: memory findings, other errors
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  long long next = 0;
  while (next < executions && elapsed() < seconds) {
    const long long end = std::min(executions, next + batch);
    int fds[2];
    if (pipe(fds) != 0) return 1;
    std::fflush(stdout);
    const pid_t pid = fork();
    if (pid == 0) {
      close(fds[0]);
      if (!kAsan) {
        rlimit lim{static_cast<rlim_t>(memory_mb) << 20, static_cast<rlim_t>(memory_mb) << 20};
        setrlimit(RLIMIT_AS, &lim);
      }
      std::signal(SIGALRM, SIG_DFL);
      {
        KokkosSession kokkos(1);
        Scene scene;
        if (!scenes) scene = load_scene(scene_path);
        for (long long i = next; i < end; ++i) {
          Rng r(seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(i));
          std::string path;
          std::string input;
          Outcome oc;
          const auto s0 = std::chrono::steady_clock::now();
          const std::string start = fmt::format("S {}\n", i);
          if (scenes) {
            const std::size_t c = pick(r, corpus.size());
            input = mutate_scene(corpus[c], corpus, r);
            write_file(current, input);
            (void)!write(fds[1], start.data(), start.size());
            alarm(static_cast<unsigned>(std::ceil(timeout)));
            oc = check_scene_text(input, corpus_paths[c]);
          } else {
            (void)mutate_state(bases[i % 2], current, r);
            (void)!write(fds[1], start.data(), start.size());
            alarm(static_cast<unsigned>(std::ceil(timeout)));
            oc = run_state(scene, current, i % 2 == 1);
          }
          alarm(0);
          const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s0).count();
          const std::string done = fmt::format("E {} {} {:.3f}\n", i, static_cast<int>(oc), ms);
          (void)!write(fds[1], done.data(), done.size());
        }
      }
      close(fds[1]);
      _exit(0);
    }
    close(fds[1]);
    std::string text;
    char buf[4096];
    for (ssize_t got; (got = read(fds[0], buf, sizeof buf)) > 0;) text.append(buf, static_cast<std::size_t>(got));
    close(fds[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    long long started = -1;
    for (const std::string& line : lines_of(text)) {
      long long i = 0;
      int oc = 0;
      double ms = 0;
      if (std::sscanf(line.c_str(), "S %lld", &i) == 1) started = i;
      if (std::sscanf(line.c_str(), "E %lld %d %lf", &i, &oc, &ms) == 3) {
        ++tot.executions;
        ++tot.outcome[oc];
        tot.slowest_ms = std::max(tot.slowest_ms, ms);
        started = -1;
        // (the child has moved on: the input is made again from its seed, in this process, for the record)
        if (oc == kMemory || (oc == kOtherError && tot.outcome[oc] <= 20)) kept_inputs.push_back({i, oc == kMemory ? "memory" : "other"});
        else if (ms > 250.0 * timeout && ++slow_kept <= 20) kept_inputs.push_back({i, "slow"});  // a quarter of a hang
        next = i + 1;
      }
    }
    for (const auto& [i, kind] : kept_inputs) {
      Rng r(seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(i));
      const std::string kept = fmt::format("{}/{}-{}{}", out, kind, i, scenes ? ".toml" : ".state");
      if (scenes) {
        const std::size_t c = pick(r, corpus.size());
        write_file(kept, mutate_scene(corpus[c], corpus, r));
      } else {
        (void)mutate_state(bases[i % 2], kept, r);
      }
    }
    kept_inputs.clear();
    if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
      const bool hang = WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM;
      const long long i = started >= 0 ? started : next;
      const std::string kept = fmt::format("{}/{}-{}{}", out, hang ? "hang" : "crash", i, scenes ? ".toml" : ".state");
      std::error_code ec;
      fs::copy_file(current, kept, fs::copy_options::overwrite_existing, ec);
      ++tot.executions;
      ++(hang ? tot.hangs : tot.crashes);
      fmt::print("{} on input {} ({}): kept as {}\n", hang ? "HANG" : "CRASH", i,
                 WIFSIGNALED(status) ? fmt::format("signal {}", WTERMSIG(status)) : fmt::format("exit {}", WEXITSTATUS(status)), kept);
      next = i + 1;
    }
    fmt::print("{} inputs in {:.0f} s: {} crashes, {} hangs, {} memory\n", tot.executions, elapsed(), tot.crashes, tot.hangs, tot.outcome[kMemory]);
    std::fflush(stdout);
  }
  fmt::print("\nrollerdem_fuzz {} (seed {}): {} executions in {:.0f} s ({:.0f} per s)\n", mode, seed, tot.executions, elapsed(), tot.executions / std::max(elapsed(), 1e-9));
  for (int k = 0; k < kOutcomes; ++k) fmt::print("  {:<24} {}\n", kOutcomeNames[k], tot.outcome[k]);
  fmt::print("  {:<24} {}\n  {:<24} {}\n  slowest input            {:.0f} ms (hang: over {:g} s)\n", "crashes", tot.crashes, "hangs", tot.hangs,
             tot.slowest_ms, timeout);
  if (kAsan) fmt::print("  (ASan build: the memory limit is not enforced; ASan reports errors as crashes)\n");
  return tot.crashes + tot.hangs + tot.outcome[kMemory] > 0 ? 1 : 0;
}
