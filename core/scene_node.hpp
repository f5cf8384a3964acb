// The scene parser's table reader (internal to core/scene*.cpp): a TOML table with its dotted path that
// remembers the keys read, so that unknown keys are errors, and whose failures name the file, line, key, value
// and allowed range.
#pragma once
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <toml.hpp>
#include <vector>

#include "core/scene.hpp"

namespace rd::scene_detail {


inline constexpr double kInf = std::numeric_limits<double>::infinity();

inline std::string show(const toml::value& v) {
  std::ostringstream s;
  s << v;
  std::string r = s.str();
  while (!r.empty() && (r.back() == '\n' || r.back() == ' ')) r.pop_back();
  return r;
}

inline std::string range_text(double lo, double hi, bool lo_open, const std::string& units) {
  const std::string a = lo == -kInf ? "(-inf" : fmt::format("{}{:g}", lo_open ? "(" : "[", lo);
  const std::string b = hi == kInf ? "inf)" : fmt::format("{:g}]", hi);
  return a + ", " + b + (units.empty() ? "" : " " + units);
}

// A TOML table with its dotted path; remembers the keys read so that unknown keys can be reported.
class Node {
 public:
  Node(const toml::value& v, std::string path, const std::string& file) : v_(&v), path_(std::move(path)), file_(&file) {
    if (!v.is_table()) fail_here(v, "must be a table");
  }

  [[noreturn]] void fail_here(const toml::value& v, const std::string& msg) const {
    const auto loc = v.location();
    throw SceneError(fmt::format("{}:{}: key '{}' = {}: {}", *file_, loc.line(), path_, show(v), msg));
  }
  [[noreturn]] void fail(const std::string& key, const std::string& msg) const {
    if (has(key)) {
      const auto& x = v_->at(key);
      throw SceneError(fmt::format("{}:{}: key '{}' = {}: {}", *file_, x.location().line(), full(key), show(x), msg));
    }
    throw SceneError(fmt::format("{}: key '{}': {}", *file_, full(key), msg));
  }

  bool has(const std::string& key) const { return v_->contains(key); }
  std::string full(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  const std::string& path() const { return path_; }

  const toml::value& get(const std::string& key) {
    used_.insert(key);
    if (!has(key)) throw SceneError(fmt::format("{}: key '{}' is missing", *file_, full(key)));
    return v_->at(key);
  }

  double number(const std::string& key, double lo, double hi, const std::string& units, bool lo_open = false) {
    const auto& x = get(key);
    double d;
    if (x.is_floating()) d = x.as_floating();
    else if (x.is_integer()) d = static_cast<double>(x.as_integer());
    else fail(key, fmt::format("must be a number ({})", range_text(lo, hi, lo_open, units)));
    if (!std::isfinite(d) || d < lo || d > hi || (lo_open && d == lo))
      fail(key, fmt::format("out of range: allowed {}", range_text(lo, hi, lo_open, units)));
    return d;
  }
  double number_or(const std::string& key, double dflt, double lo, double hi, const std::string& units, bool lo_open = false) {
    used_.insert(key);
    return has(key) ? number(key, lo, hi, units, lo_open) : dflt;
  }
  long long integer(const std::string& key, long long lo, long long hi) {
    const auto& x = get(key);
    if (!x.is_integer()) fail(key, fmt::format("must be an integer in [{}, {}]", lo, hi));
    const long long i = x.as_integer();
    if (i < lo || i > hi) fail(key, fmt::format("out of range: allowed [{}, {}]", lo, hi));
    return i;
  }
  long long integer_or(const std::string& key, long long dflt, long long lo, long long hi) {
    used_.insert(key);
    return has(key) ? integer(key, lo, hi) : dflt;
  }
  bool boolean_or(const std::string& key, bool dflt) {
    used_.insert(key);
    if (!has(key)) return dflt;
    const auto& x = get(key);
    if (!x.is_boolean()) fail(key, "must be true or false");
    return x.as_boolean();
  }
  std::string string(const std::string& key, const std::vector<std::string>& allowed = {}) {
    const auto& x = get(key);
    if (!x.is_string()) fail(key, "must be a string");
    std::string s = x.as_string().str;
    if (!allowed.empty()) {
      bool ok = false;
      std::string list;
      for (const auto& a : allowed) {
        ok = ok || a == s;
        list += (list.empty() ? "" : ", ") + a;
      }
      if (!ok) fail(key, "must be one of: " + list);
    }
    return s;
  }
  std::string string_or(const std::string& key, const std::string& dflt, const std::vector<std::string>& allowed = {}) {
    used_.insert(key);
    return has(key) ? string(key, allowed) : dflt;
  }
  // A vector of exactly n numbers.
  std::array<double, 3> vec(const std::string& key, int n, const std::string& units, double lo = -kInf, double hi = kInf) {
    const auto& x = get(key);
    if (!x.is_array() || static_cast<int>(x.as_array().size()) != n)
      fail(key, fmt::format("must be an array of {} numbers ({})", n, units));
    std::array<double, 3> r{0, 0, 0};
    for (int i = 0; i < n; ++i) {
      const auto& e = x.as_array()[i];
      if (e.is_floating()) r[i] = e.as_floating();
      else if (e.is_integer()) r[i] = static_cast<double>(e.as_integer());
      else fail(key, fmt::format("must be an array of {} numbers ({})", n, units));
      if (!std::isfinite(r[i]) || r[i] < lo || r[i] > hi)
        fail(key, fmt::format("component {} out of range: allowed {}", i, range_text(lo, hi, false, units)));
    }
    return r;
  }
  // An array of numbers, each in [lo, hi], with a length in [min_len, max_len].
  std::vector<double> numbers(const std::string& key, std::size_t min_len, std::size_t max_len, double lo, double hi, const std::string& units) {
    const auto& x = get(key);
    const std::string want = fmt::format("must be an array of {} to {} numbers in {}", min_len, max_len, range_text(lo, hi, false, units));
    if (!x.is_array() || x.as_array().size() < min_len || x.as_array().size() > max_len) fail(key, want);
    std::vector<double> r;
    for (const auto& e : x.as_array()) {
      double d = 0.0;
      if (e.is_floating()) d = e.as_floating();
      else if (e.is_integer()) d = static_cast<double>(e.as_integer());
      else fail(key, want);
      if (!std::isfinite(d) || d < lo || d > hi) fail(key, fmt::format("entry {} = {:g} out of range: allowed {}", r.size(), d, range_text(lo, hi, false, units)));
      r.push_back(d);
    }
    return r;
  }
  // An array of rows of `width` finite numbers each (row-major, flattened): explicit particles' positions.
  std::vector<double> rows(const std::string& key, int width, const std::string& units) {
    const auto& x = get(key);
    const std::string want = fmt::format("must be an array of rows of {} numbers ({})", width, units);
    if (!x.is_array() || x.as_array().empty()) fail(key, want);
    std::vector<double> r;
    for (std::size_t i = 0; i < x.as_array().size(); ++i) {
      const auto& row = x.as_array()[i];
      if (!row.is_array() || static_cast<int>(row.as_array().size()) != width) fail(key, fmt::format("row {}: {}", i, want));
      for (const auto& e : row.as_array()) {
        double d = 0.0;
        if (e.is_floating()) d = e.as_floating();
        else if (e.is_integer()) d = static_cast<double>(e.as_integer());
        else fail(key, fmt::format("row {}: {}", i, want));
        if (!std::isfinite(d)) fail(key, fmt::format("row {}: every number must be finite", i));
        r.push_back(d);
      }
    }
    return r;
  }
  // An array of exactly n booleans.
  std::vector<bool> booleans(const std::string& key, std::size_t n) {
    const auto& x = get(key);
    const std::string want = fmt::format("must be an array of {} booleans (one per particle)", n);
    if (!x.is_array() || x.as_array().size() != n) fail(key, want);
    std::vector<bool> r;
    for (const auto& e : x.as_array()) {
      if (!e.is_boolean()) fail(key, want);
      r.push_back(e.as_boolean());
    }
    return r;
  }
  std::array<double, 3> vec_or(const std::string& key, int n, const std::array<double, 3>& dflt, const std::string& units) {
    used_.insert(key);
    return has(key) ? vec(key, n, units) : dflt;
  }
  Node table(const std::string& key) { return Node(get(key), full(key), *file_); }
  std::vector<Node> tables(const std::string& key) {
    std::vector<Node> out;
    used_.insert(key);
    if (!has(key)) return out;
    const auto& x = get(key);
    if (!x.is_array()) fail(key, "must be an array of tables ([[" + key + "]])");
    for (std::size_t i = 0; i < x.as_array().size(); ++i) out.emplace_back(x.as_array()[i], fmt::format("{}[{}]", full(key), i), *file_);
    return out;
  }
  // Unknown keys are errors (a typo must not silently fall back to a default).
  void finish() const {
    for (const auto& kv : v_->as_table())
      if (!used_.count(kv.first)) {
        std::string known;
        for (const auto& u : used_) known += (known.empty() ? "" : ", ") + u;
        throw SceneError(fmt::format("{}:{}: unknown key '{}' (known here: {})", *file_, kv.second.location().line(), full(kv.first), known));
      }
  }

 private:
  const toml::value* v_;
  std::string path_;
  const std::string* file_;
  std::set<std::string> used_;
};

// Why `path` cannot be read as a data or scene file ("" when it can): devices and pipes are refused, since /dev/zero
// would be read without end, and so is a file over max_bytes.
inline std::string unreadable_file(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return fmt::format("{} is not a regular file", path.string());
  if (std::filesystem::file_size(path, ec) > max_bytes) return fmt::format("{} holds more than {} MiB", path.string(), max_bytes >> 20);
  std::ifstream probe(path);
  if (!probe) return fmt::format("cannot read {}", path.string());
  return "";
}

// The data file named by n's `key` (relative to the scene file's folder), read line by line: each(line, where) gets
// the lines that hold anything once '#' comments are cut, where = "FILE:LINE" for its messages.
template <class Each>
std::filesystem::path read_data_lines(Node& n, const std::string& key, const std::string& scene_path, Each&& each) {
  constexpr std::uintmax_t kMaxDataBytes = std::uintmax_t(1) << 30;
  std::filesystem::path file = n.string(key);
  if (file.is_relative()) file = std::filesystem::path(scene_path).parent_path() / file;
  const std::string bad = unreadable_file(file, kMaxDataBytes);
  if (!bad.empty()) n.fail(key, bad);
  std::ifstream in(file);
  std::string line;
  for (long long ln = 1; std::getline(in, line); ++ln) {
    line = line.substr(0, line.find('#'));
    if (line.find_first_not_of(" \t\r") != std::string::npos) each(line, fmt::format("{}:{}", file.string(), ln));
  }
  return file;
}

// v (D components, read from key) scaled to unit length. Components near the double range's ends are scaled by the
// largest first, so that [1e200, 1e200] does not square to inf and come out as a zero normal; others keep the
// plain arithmetic (the shipped scenes' walls bit for bit).
inline std::array<double, 3> unit_vector(Node& n, const std::string& key, std::array<double, 3> v, int D) {
  double big = 0;
  for (int d = 0; d < D; ++d) big = std::max(big, std::fabs(v[d]));
  if (!(big > 0)) n.fail(key, "must not be zero");
  if (big > 1e150 || big < 1e-150)
    for (int d = 0; d < D; ++d) v[d] /= big;
  double len = 0;
  for (int d = 0; d < D; ++d) len += v[d] * v[d];
  len = std::sqrt(len);
  for (int d = 0; d < D; ++d) v[d] /= len;
  return v;
}

inline int material_index(Node& n, const std::string& key, const std::vector<std::string>& names) {
  const std::string s = n.string(key);
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == s) return static_cast<int>(i);
  std::string list;
  for (const auto& a : names) list += (list.empty() ? "" : ", ") + a;
  n.fail(key, "unknown material (defined: " + list + ")");
}

// [particles.gradation] and [placement] (core/scene_specimen.cpp).
Gradation parse_gradation(Node& t);
PlacementSpec parse_placement(Node& pl);
// [[template]]: one clump template, or several (type random_outline with count), named with the entry's group.
std::vector<ClumpTemplate> parse_template(Node& t, const Scene& s);

// [[particles]] (core/scene_particles.cpp): every block into s.engine.blocks and s.prep, explicit ones into s.packing
void parse_particles(Node& top, Scene& s);
// [tamping] (core/scene_specimen.cpp), after [deposition] (its settle criterion) and the walls.
TampingSpec parse_tamping(Node& t, const Scene& s);
// [calibration] (core/scene_specimen.cpp), after the particles and walls: checks the specimen box against them.
CalibrationSpec parse_calibration(Node& c, const Scene& s);

// [roller]: the machine, its drum (or module) wall and its supports; adds the wall to s.engine.walls.
void parse_roller(Node& r, Scene& s);

}  // namespace rd::scene_detail
