#include "core/io/state_file.hpp"

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <fstream>
#include <stdexcept>
#include <vector>

namespace rd::io {
namespace {

constexpr char kMagic[] = "rollerdem-state\n";
constexpr long long kFormat = 1;

std::uint64_t fnv1a(const unsigned char* p, std::size_t n, std::uint64_t h = 1469598103934665603ull) {
  for (std::size_t k = 0; k < n; ++k) h = (h ^ p[k]) * 1099511628211ull;
  return h;
}

struct Out {
  std::vector<unsigned char> buf;
  void raw(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    buf.insert(buf.end(), c, c + n);
  }
  void i64(long long v) { raw(&v, sizeof v); }
  void f64(double v) { raw(&v, sizeof v); }
  void str(const std::string& s) {
    i64(static_cast<long long>(s.size()));
    raw(s.data(), s.size());
  }
};

struct In {
  const std::vector<unsigned char>& buf;
  const std::string& path;
  std::size_t pos = 0;
  void raw(void* p, std::size_t n) {
    if (n > buf.size() - pos) throw std::runtime_error("state file '" + path + "': truncated");
    if (n == 0) return;  // (an empty block's data() may be null: memcpy from or to null is undefined even for 0 bytes)
    std::memcpy(p, buf.data() + pos, n);
    pos += n;
  }
  long long i64() {
    long long v;
    raw(&v, sizeof v);
    return v;
  }
  double f64() {
    double v;
    raw(&v, sizeof v);
    return v;
  }
  std::size_t count() {
    const long long n = i64();
    if (n < 0 || static_cast<unsigned long long>(n) > buf.size() - pos) throw std::runtime_error("state file '" + path + "': corrupt length");
    return static_cast<std::size_t>(n);
  }
  std::string str() {
    std::string s(count(), '\0');
    raw(s.data(), s.size());
    return s;
  }
};

}  // namespace

void write_state_file(const std::string& path, const SavedState& s) {
  static_assert(sizeof(long long) == 8 && sizeof(double) == 8);
  Out o;
  o.raw(kMagic, sizeof kMagic - 1);
  o.i64(kFormat);
  o.str(s.program_version);
  o.str(s.git_revision);
  o.str(s.engine.kernel);
  o.str(s.specimen_hash);
  o.i64(s.engine.dim);
  std::map<std::string, double> values = s.values;
  values["state_layout"] = static_cast<double>(s.layout > 0 ? s.layout : kStateLayout);
  o.i64(static_cast<long long>(values.size()));
  for (const auto& [k, v] : values) {
    o.str(k);
    o.f64(v);
  }
  o.i64(static_cast<long long>(s.arrays.size()));
  for (const auto& [k, v] : s.arrays) {
    o.str(k);
    o.i64(static_cast<long long>(v.size()));
    for (double x : v) o.f64(x);
  }
  o.i64(static_cast<long long>(s.engine.blocks.size()));
  for (const auto& [name, b] : s.engine.blocks) {
    o.str(name);
    for (long long e : b.extents) o.i64(e);
    o.i64(static_cast<long long>(b.bytes.size()));
    o.raw(b.bytes.data(), b.bytes.size());
  }
  const std::uint64_t h = fnv1a(o.buf.data(), o.buf.size());
  o.raw(&h, sizeof h);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("state file '" + path + "': cannot create '" + tmp + "'");
    f.write(reinterpret_cast<const char*>(o.buf.data()), static_cast<std::streamsize>(o.buf.size()));
    f.flush();
    if (!f) throw std::runtime_error("state file '" + path + "': cannot write '" + tmp + "'");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("state file '" + path + "': cannot rename '" + tmp + "': " + ec.message());
}

SavedState read_state_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("state file '" + path + "': cannot open");
  const std::vector<unsigned char> buf((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::size_t nm = sizeof kMagic - 1;
  if (buf.size() < nm + 16 || std::memcmp(buf.data(), kMagic, nm) != 0)
    throw std::runtime_error("state file '" + path + "': not a rollerdem state file");
  std::uint64_t stored;
  std::memcpy(&stored, buf.data() + buf.size() - sizeof stored, sizeof stored);
  if (fnv1a(buf.data(), buf.size() - sizeof stored) != stored) throw std::runtime_error("state file '" + path + "': checksum mismatch (corrupt file)");
  const std::vector<unsigned char> body(buf.begin(), buf.end() - sizeof stored);
  In in{body, path, nm};
  if (const long long v = in.i64(); v != kFormat)
    throw std::runtime_error("state file '" + path + "': file format version " + std::to_string(v) + ", this build reads version " + std::to_string(kFormat));
  SavedState s;
  s.program_version = in.str();
  s.git_revision = in.str();
  s.engine.kernel = in.str();
  s.specimen_hash = in.str();
  s.engine.dim = static_cast<int>(in.i64());
  for (std::size_t k = 0, n = in.count(); k < n; ++k) {
    const std::string key = in.str();
    s.values[key] = in.f64();
  }
  if (const auto lay = s.values.find("state_layout"); lay != s.values.end()) {
    s.layout = static_cast<long long>(lay->second);
    s.values.erase(lay);
  }
  for (std::size_t k = 0, n = in.count(); k < n; ++k) {
    const std::string key = in.str();
    std::vector<double>& v = s.arrays[key];
    v.resize(in.count());
    for (double& x : v) x = in.f64();
  }
  for (std::size_t k = 0, n = in.count(); k < n; ++k) {
    std::pair<std::string, StateBlock> b;
    b.first = in.str();
    for (long long& e : b.second.extents) e = in.i64();
    b.second.bytes.resize(in.count());
    in.raw(b.second.bytes.data(), b.second.bytes.size());
    s.engine.blocks.push_back(std::move(b));
  }
  return s;
}

}  // namespace rd::io
