// Tests for rd::io::H5Writer and rd::io::write_xdmf (core/io).
// Catch2 v2; main() comes from tests/catch_main.cpp.
#include <catch2/catch.hpp>

#include "core/io/h5_journal.hpp"
#include "core/io/h5_writer.hpp"
#include "core/io/xdmf.hpp"

#include <hdf5.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using rd::io::Column;
using rd::io::Field;
using rd::io::H5Writer;
using rd::io::RunMeta;

namespace {

// ------------------------------------------------------------ test helpers --

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "rd_h5_test_XXXXXX").string();
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    REQUIRE(mkdtemp(buf.data()) != nullptr);
    path = buf.data();
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

// Silences HDF5 error printing while the tests probe objects that may not exist.
struct QuietH5 {
  H5E_auto2_t f = nullptr;
  void* d = nullptr;
  QuietH5() {
    H5Eget_auto2(H5E_DEFAULT, &f, &d);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietH5() { H5Eset_auto2(H5E_DEFAULT, f, d); }
};

// Read-only view of an HDF5 file through the C API.
class Reader {
 public:
  // HDF5's default driver, as any reader; `writer_driver`: the writer's own (h5_journal.hpp), so that a file this
  // process is still writing is shared, not opened again against the writer's lock
  explicit Reader(const std::string& path, bool writer_driver = false) {
    QuietH5 q;
    const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (writer_driver) rd::io::detail::set_journaled_driver(fapl);
    id_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl);
    H5Pclose(fapl);
  }
  ~Reader() {
    if (id_ >= 0) H5Fclose(id_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  bool ok() const { return id_ >= 0; }
  hid_t id() const { return id_; }

  bool exists(const std::string& obj) const {
    QuietH5 q;
    const hid_t o = H5Oopen(id_, obj.c_str(), H5P_DEFAULT);
    if (o < 0) return false;
    H5Oclose(o);
    return true;
  }

  std::vector<hsize_t> dims(const std::string& ds) const {
    QuietH5 q;
    std::vector<hsize_t> out;
    const hid_t d = H5Dopen2(id_, ds.c_str(), H5P_DEFAULT);
    if (d < 0) return out;
    const hid_t s = H5Dget_space(d);
    const int rank = H5Sget_simple_extent_ndims(s);
    if (rank >= 0) {
      out.resize(static_cast<std::size_t>(rank));
      H5Sget_simple_extent_dims(s, out.data(), nullptr);
    }
    H5Sclose(s);
    H5Dclose(d);
    return out;
  }

  // Datatype class and size of a dataset (class H5T_NO_CLASS if missing).
  std::pair<H5T_class_t, std::size_t> type(const std::string& ds) const {
    QuietH5 q;
    const hid_t d = H5Dopen2(id_, ds.c_str(), H5P_DEFAULT);
    if (d < 0) return {H5T_NO_CLASS, 0};
    const hid_t t = H5Dget_type(d);
    std::pair<H5T_class_t, std::size_t> r{H5Tget_class(t), H5Tget_size(t)};
    H5Tclose(t);
    H5Dclose(d);
    return r;
  }

  template <class T>
  std::vector<T> read(const std::string& ds, hid_t mem_type) const {
    QuietH5 q;
    std::vector<T> out;
    const hid_t d = H5Dopen2(id_, ds.c_str(), H5P_DEFAULT);
    REQUIRE(d >= 0);
    const hid_t s = H5Dget_space(d);
    const hssize_t n = H5Sget_simple_extent_npoints(s);
    REQUIRE(n >= 0);
    out.resize(static_cast<std::size_t>(n));
    herr_t r = 0;
    if (n > 0) r = H5Dread(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
    H5Sclose(s);
    H5Dclose(d);
    REQUIRE(r >= 0);
    return out;
  }
  std::vector<double> f64(const std::string& ds) const { return read<double>(ds, H5T_NATIVE_DOUBLE); }
  std::vector<long long> i64(const std::string& ds) const { return read<long long>(ds, H5T_NATIVE_LLONG); }
  std::vector<int> i32(const std::string& ds) const { return read<int>(ds, H5T_NATIVE_INT); }

  std::string str_dataset(const std::string& ds) const {
    QuietH5 q;
    const hid_t d = H5Dopen2(id_, ds.c_str(), H5P_DEFAULT);
    REQUIRE(d >= 0);
    const hid_t t = H5Dget_type(d);
    REQUIRE(H5Tget_class(t) == H5T_STRING);
    REQUIRE(H5Tis_variable_str(t) > 0);
    char* p = nullptr;
    const herr_t r = H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, &p);
    std::string out = p ? p : "";
    if (p) H5free_memory(p);
    H5Tclose(t);
    H5Dclose(d);
    REQUIRE(r >= 0);
    return out;
  }

  bool has_attr(const std::string& obj, const std::string& key) const {
    QuietH5 q;
    return H5Aexists_by_name(id_, obj.c_str(), key.c_str(), H5P_DEFAULT) > 0;
  }

  H5T_class_t attr_class(const std::string& obj, const std::string& key) const {
    QuietH5 q;
    const hid_t a = H5Aopen_by_name(id_, obj.c_str(), key.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0) return H5T_NO_CLASS;
    const hid_t t = H5Aget_type(a);
    const H5T_class_t c = H5Tget_class(t);
    H5Tclose(t);
    H5Aclose(a);
    return c;
  }

  std::string attr_str(const std::string& obj, const std::string& key) const {
    QuietH5 q;
    const hid_t a = H5Aopen_by_name(id_, obj.c_str(), key.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    INFO(obj << " @" << key);
    REQUIRE(a >= 0);
    const hid_t t = H5Aget_type(a);
    REQUIRE(H5Tget_class(t) == H5T_STRING);
    REQUIRE(H5Tis_variable_str(t) > 0);
    char* p = nullptr;
    const herr_t r = H5Aread(a, t, &p);
    std::string out = p ? p : "";
    if (p) H5free_memory(p);
    H5Tclose(t);
    H5Aclose(a);
    REQUIRE(r >= 0);
    return out;
  }

  std::vector<std::string> attr_str_array(const std::string& obj, const std::string& key) const {
    QuietH5 q;
    const hid_t a = H5Aopen_by_name(id_, obj.c_str(), key.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(a >= 0);
    const hid_t t = H5Aget_type(a);
    const hid_t s = H5Aget_space(a);
    const hssize_t n = H5Sget_simple_extent_npoints(s);
    std::vector<char*> ptrs(static_cast<std::size_t>(n), nullptr);
    const herr_t r = n > 0 ? H5Aread(a, t, ptrs.data()) : 0;
    std::vector<std::string> out;
    for (char* p : ptrs) {
      out.emplace_back(p ? p : "");
      if (p) H5free_memory(p);
    }
    H5Sclose(s);
    H5Tclose(t);
    H5Aclose(a);
    REQUIRE(r >= 0);
    return out;
  }

  template <class T>
  T attr_num(const std::string& obj, const std::string& key, hid_t mem_type) const {
    QuietH5 q;
    const hid_t a = H5Aopen_by_name(id_, obj.c_str(), key.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    INFO(obj << " @" << key);
    REQUIRE(a >= 0);
    T v{};
    const herr_t r = H5Aread(a, mem_type, &v);
    H5Aclose(a);
    REQUIRE(r >= 0);
    return v;
  }
  double attr_f64(const std::string& obj, const std::string& key) const {
    REQUIRE(attr_class(obj, key) == H5T_FLOAT);
    return attr_num<double>(obj, key, H5T_NATIVE_DOUBLE);
  }
  long long attr_i64(const std::string& obj, const std::string& key) const {
    REQUIRE(attr_class(obj, key) == H5T_INTEGER);
    return attr_num<long long>(obj, key, H5T_NATIVE_LLONG);
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// ------------------------------------------------- reference file contents --

constexpr int kEnergyRows = 2500;  // > 2 chunks of 1024, not a multiple of 1024
constexpr std::size_t kN = 4;      // particles per snapshot
const char* const kSceneText = "# scene\nparticles: 4\nradius: 1.5e-3 # m, \xC2\xB5-level tolerance\n";

double e_time(int i) { return i * 1e-3; }
double e_kin(int i) { return 0.5 * i; }
double e_pot(int i) { return -1.0 * i + 0.25; }

// Snapshot k (k = 0, 1): deterministic per-particle values.
struct SnapData {
  std::vector<double> pos, vel, radius;
  std::vector<long long> id;
  std::vector<int> material;
  explicit SnapData(int k) {
    for (std::size_t i = 0; i < kN; ++i) {
      pos.push_back(0.01 * i + k);
      pos.push_back(-0.02 * i + 10.0 * k);
      vel.push_back(1.0 + i + 100.0 * k);
      vel.push_back(-2.0 - i);
      radius.push_back(1e-3 * (1 + i));
      id.push_back(1000000000000LL + static_cast<long long>(i) + 10 * k);
      material.push_back(static_cast<int>(i % 2) + k);
    }
  }
  std::vector<Field> fields() const {
    std::vector<Field> f(5);
    f[0].name = "position"; f[0].units = "m"; f[0].f64 = pos.data(); f[0].n = kN; f[0].ncomp = 2;
    f[1].name = "velocity"; f[1].units = "m/s"; f[1].f64 = vel.data(); f[1].n = kN; f[1].ncomp = 2;
    f[2].name = "radius"; f[2].units = "m"; f[2].f64 = radius.data(); f[2].n = kN;
    f[3].name = "id"; f[3].units = "1"; f[3].i64 = id.data(); f[3].n = kN;
    f[4].name = "material"; f[4].units = "1"; f[4].i32 = material.data(); f[4].n = kN;
    return f;
  }
};
const double kSnapTime[2] = {0.0, 0.125};
const long long kSnapStep[2] = {0, 1250};

RunMeta test_meta(int dim = 2) {
  RunMeta m;
  m.program_version = "0.1.0-test";
  m.git_revision = "deadbeef";
  m.backend = "Serial";
  m.scene_path = "scenes/test.yaml";
  m.scene_text = kSceneText;
  m.seed = 18446744073709551557ULL;  // > 2^63: must survive as unsigned 64-bit
  m.dimension = dim;
  return m;
}

void write_reference_file(const std::string& path) {
  H5Writer w(path, test_meta());
  w.declare_series("energy", {{"time", "s", "simulation time"},
                              {"kinetic", "J", "total kinetic energy"},
                              {"potential", "J", "gravitational potential energy"}});
  w.declare_series("contacts", {{"n_contacts", "1", "number of active contacts"}});
  for (int i = 0; i < kEnergyRows; ++i) w.append("energy", {e_time(i), e_kin(i), e_pot(i)});
  for (int i = 0; i < 3; ++i) w.append("contacts", {static_cast<double>(7 * i)});
  for (int k = 0; k < 2; ++k) {
    SnapData s(k);
    w.write_snapshot(kSnapTime[k], kSnapStep[k], s.fields());
  }
  w.set_attr("/", "dt", 1e-4);
  w.set_attr("/", "dt", 2e-4);  // overwrite in place
  w.set_attr("/series/energy", "stride", 10);
  w.set_attr("/series/energy", "stride_sz", std::size_t{20});
  w.set_attr("/snapshots/000001", "note", "last");
  w.set_attr("/snapshots/000001/radius", "note", std::string("radius, not diameter"));
  w.set_attr("/", "dt", std::string("now a string"));  // type change: replaced
  CHECK(w.snapshot_count() == 2);
  CHECK(w.path() == path);
  // destructor closes (and writes the 2500 % 1024 buffered rows)
}

// Returns true if `cmd` exits with status 0.
bool run_ok(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return rc != -1 && WIFEXITED(rc) && WEXITSTATUS(rc) == 0;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Value of attribute `key` inside the XML start tag `tag` (empty if absent).
std::string xml_attr(const std::string& tag, const std::string& key) {
  const std::string pat = " " + key + "=\"";
  const auto p = tag.find(pat);
  if (p == std::string::npos) return {};
  const auto b = p + pat.size();
  const auto e = tag.find('"', b);
  return tag.substr(b, e - b);
}

std::size_t count_of(const std::string& s, const std::string& pat) {
  std::size_t n = 0;
  for (auto p = s.find(pat); p != std::string::npos; p = s.find(pat, p + 1)) ++n;
  return n;
}

struct DataItemRef {
  std::string tag;  // the start tag
  std::string file, dataset;
  std::vector<hsize_t> dims;
};

std::vector<DataItemRef> parse_data_items(const std::string& xml) {
  std::vector<DataItemRef> out;
  for (auto p = xml.find("<DataItem"); p != std::string::npos; p = xml.find("<DataItem", p + 1)) {
    const auto tag_end = xml.find('>', p);
    REQUIRE(tag_end != std::string::npos);
    DataItemRef r;
    r.tag = xml.substr(p, tag_end - p + 1);
    const auto close = xml.find("</DataItem>", tag_end);
    REQUIRE(close != std::string::npos);
    std::string body = xml.substr(tag_end + 1, close - tag_end - 1);
    const auto b = body.find_first_not_of(" \t\r\n");
    const auto e = body.find_last_not_of(" \t\r\n");
    body = b == std::string::npos ? std::string() : body.substr(b, e - b + 1);
    const auto colon = body.find(':');
    REQUIRE(colon != std::string::npos);
    r.file = body.substr(0, colon);
    r.dataset = body.substr(colon + 1);
    std::istringstream ds(xml_attr(r.tag, "Dimensions"));
    for (hsize_t d; ds >> d;) r.dims.push_back(d);
    out.push_back(std::move(r));
  }
  return out;
}

// Checks that every DataItem of `xml` names an existing dataset of `h5` whose
// shape and number type match; returns the number of DataItems.
std::size_t check_data_items(const std::string& xml, const std::string& h5, const std::string& expected_ref) {
  Reader r(h5, true);  // the 3D section's file is still open
  REQUIRE(r.ok());
  const auto items = parse_data_items(xml);
  for (const auto& it : items) {
    INFO("DataItem " << it.tag << " -> " << it.file << ":" << it.dataset);
    CHECK(xml_attr(it.tag, "Format") == "HDF");
    CHECK(it.file == expected_ref);
    REQUIRE(r.exists(it.dataset));
    CHECK(r.dims(it.dataset) == it.dims);
    const auto [cls, size] = r.type(it.dataset);
    const std::string nt = xml_attr(it.tag, "NumberType");
    if (cls == H5T_FLOAT) CHECK(nt == "Float");
    else CHECK(nt == "Int");
    CHECK(xml_attr(it.tag, "Precision") == std::to_string(size));
  }
  return items.size();
}

// Runs f() with fd 2 redirected into a file; returns what was written to stderr.
template <class F>
std::string capture_stderr(const TempDir& dir, F&& f) {
  const std::string path = dir.file("stderr.txt");
  std::fflush(stderr);
  const int saved = dup(2);
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  REQUIRE(saved >= 0);
  REQUIRE(fd >= 0);
  dup2(fd, 2);
  ::close(fd);
  try {
    f();
  } catch (...) {
    std::fflush(stderr);
    dup2(saved, 2);
    ::close(saved);
    throw;
  }
  std::fflush(stderr);
  dup2(saved, 2);
  ::close(saved);
  return slurp(path);
}

}  // namespace

// ================================================================== tests ==

TEST_CASE("H5Writer writes meta, series and snapshots that read back exactly", "[io][h5]") {
  TempDir dir;
  const std::string path = dir.file("run.h5");
  write_reference_file(path);

  Reader r(path);
  REQUIRE(r.ok());

  SECTION("root and /meta") {
    CHECK(r.attr_str("/", "format") == "rollerdem-h5");
    CHECK(r.attr_i64("/", "format_version") == 1);
    CHECK(r.attr_str("/meta", "program_version") == "0.1.0-test");
    CHECK(r.attr_str("/meta", "git_revision") == "deadbeef");
    CHECK(r.attr_str("/meta", "backend") == "Serial");
    CHECK(r.attr_str("/meta", "scene_path") == "scenes/test.yaml");
    CHECK(r.attr_num<unsigned long long>("/meta", "seed", H5T_NATIVE_ULLONG) == 18446744073709551557ULL);
    CHECK(r.attr_i64("/meta", "dimension") == 2);
    CHECK(r.attr_str("/meta", "created_utc").size() == 20);  // YYYY-MM-DDTHH:MM:SSZ
    CHECK(r.attr_str("/meta", "hdf5_version").find('.') != std::string::npos);
    CHECK(r.str_dataset("/meta/scene_text") == kSceneText);
    CHECK(r.has_attr("/meta/scene_text", "units"));
  }

  SECTION("series: shape, values, units, chunking") {
    CHECK(r.attr_str_array("/series/energy", "columns") == std::vector<std::string>{"time", "kinetic", "potential"});
    const std::map<std::string, std::string> units{{"time", "s"}, {"kinetic", "J"}, {"potential", "J"}};
    for (const auto& [col, u] : units) {
      const std::string ds = "/series/energy/" + col;
      INFO(ds);
      CHECK(r.dims(ds) == std::vector<hsize_t>{kEnergyRows});
      CHECK(r.attr_str(ds, "units") == u);
      CHECK(!r.attr_str(ds, "description").empty());
      CHECK(r.type(ds) == std::pair<H5T_class_t, std::size_t>{H5T_FLOAT, 8});

      // chunked, 1024 rows, unlimited, no filters
      const hid_t d = H5Dopen2(r.id(), ds.c_str(), H5P_DEFAULT);
      REQUIRE(d >= 0);
      const hid_t dcpl = H5Dget_create_plist(d);
      CHECK(H5Pget_layout(dcpl) == H5D_CHUNKED);
      hsize_t chunk = 0;
      CHECK(H5Pget_chunk(dcpl, 1, &chunk) == 1);
      CHECK(chunk == 1024);
      CHECK(H5Pget_nfilters(dcpl) == 0);
      const hid_t s = H5Dget_space(d);
      hsize_t cur = 0, mx = 0;
      H5Sget_simple_extent_dims(s, &cur, &mx);
      CHECK(mx == H5S_UNLIMITED);
      H5Sclose(s);
      H5Pclose(dcpl);
      H5Dclose(d);
    }
    CHECK(r.attr_str("/series/energy/kinetic", "description") == "total kinetic energy");
    const auto t = r.f64("/series/energy/time");
    const auto k = r.f64("/series/energy/kinetic");
    const auto p = r.f64("/series/energy/potential");
    REQUIRE(t.size() == static_cast<std::size_t>(kEnergyRows));
    bool all_equal = true;
    for (int i = 0; i < kEnergyRows; ++i)
      all_equal = all_equal && t[i] == e_time(i) && k[i] == e_kin(i) && p[i] == e_pot(i);
    CHECK(all_equal);
    CHECK(k[2499] == 1249.5);
    CHECK(p[1024] == -1023.75);

    CHECK(r.f64("/series/contacts/n_contacts") == std::vector<double>{0.0, 7.0, 14.0});
    CHECK(r.attr_str("/series/contacts/n_contacts", "units") == "1");
  }

  SECTION("snapshots: count, attributes, shapes, types, values, units") {
    CHECK(r.attr_i64("/snapshots", "count") == 2);
    for (int k = 0; k < 2; ++k) {
      char g[64];
      std::snprintf(g, sizeof g, "/snapshots/%06d", k);
      const std::string gs = g;
      INFO(gs);
      const SnapData s(k);
      CHECK(r.attr_f64(gs, "time") == kSnapTime[k]);
      CHECK(r.attr_str(gs, "time_units") == "s");
      CHECK(r.attr_i64(gs, "step") == kSnapStep[k]);
      CHECK(r.attr_i64(gs, "n_particles") == static_cast<long long>(kN));

      CHECK(r.dims(gs + "/position") == std::vector<hsize_t>{kN, 2});
      CHECK(r.dims(gs + "/velocity") == std::vector<hsize_t>{kN, 2});
      CHECK(r.dims(gs + "/radius") == std::vector<hsize_t>{kN});
      CHECK(r.dims(gs + "/id") == std::vector<hsize_t>{kN});
      CHECK(r.dims(gs + "/material") == std::vector<hsize_t>{kN});
      CHECK(r.type(gs + "/position") == std::pair<H5T_class_t, std::size_t>{H5T_FLOAT, 8});
      CHECK(r.type(gs + "/id") == std::pair<H5T_class_t, std::size_t>{H5T_INTEGER, 8});
      CHECK(r.type(gs + "/material") == std::pair<H5T_class_t, std::size_t>{H5T_INTEGER, 4});

      CHECK(r.f64(gs + "/position") == s.pos);  // row-major (n, 2): x0 y0 x1 y1 ...
      CHECK(r.f64(gs + "/velocity") == s.vel);
      CHECK(r.f64(gs + "/radius") == s.radius);
      CHECK(r.i64(gs + "/id") == s.id);
      CHECK(r.i32(gs + "/material") == s.material);

      CHECK(r.attr_str(gs + "/position", "units") == "m");
      CHECK(r.attr_str(gs + "/velocity", "units") == "m/s");
      CHECK(r.attr_str(gs + "/radius", "units") == "m");
      CHECK(r.attr_str(gs + "/id", "units") == "1");
      CHECK(r.attr_str(gs + "/material", "units") == "1");
    }
    CHECK(r.f64("/snapshots/000001/position")[2 * 2 + 1] == Approx(10.0 - 0.04));
    CHECK_FALSE(r.exists("/snapshots/000002"));
  }

  SECTION("set_attr") {
    CHECK(r.attr_str("/", "dt") == "now a string");
    CHECK(r.attr_i64("/series/energy", "stride") == 10);
    CHECK(r.attr_i64("/series/energy", "stride_sz") == 20);
    CHECK(r.attr_str("/snapshots/000001", "note") == "last");
    CHECK(r.attr_str("/snapshots/000001/radius", "note") == "radius, not diameter");
  }
}

TEST_CASE("H5Writer: a second writer of a file being written is refused and leaves it intact, in another process too", "[io][h5]") {
  TempDir dir;
  const std::string path = dir.file("run.h5");
  {
    H5Writer w(path, test_meta());
    w.declare_series("energy", {{"time", "s", ""}});
    for (int i = 0; i < 10; ++i) w.append("energy", {0.1 * i});
    w.flush();
    const auto size = fs::file_size(path);
    // in this process (another open file description)
    REQUIRE_THROWS_WITH(H5Writer(path, test_meta()), Catch::Matchers::Contains("another run is writing this file") && Catch::Matchers::Contains(path));
    // and from a second run: a child process, as `rollerdem run` given the same --out
    const pid_t pid = fork();
    if (pid == 0) {
      int code = 1;
      try {
        H5Writer other(path, test_meta());
      } catch (const std::runtime_error& e) {
        code = std::string(e.what()).find("another run is writing this file") != std::string::npos ? 0 : 2;
      }
      _exit(code);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
    CHECK(fs::file_size(path) == size);  // not truncated (HDF5's own lock refused only after truncating)
    for (int i = 10; i < 20; ++i) w.append("energy", {0.1 * i});
  }
  {
    Reader r(path);
    REQUIRE(r.ok());
    CHECK(r.dims("/series/energy/time") == std::vector<hsize_t>{20});
  }
  // the writer gone, the file can be written again
  CHECK_NOTHROW(H5Writer(path, test_meta()));
}

TEST_CASE("H5Writer errors are exceptions naming the file and the object", "[io][h5]") {
  using Catch::Matchers::Contains;
  TempDir dir;

  SECTION("file cannot be created; HDF5 prints nothing") {
    const std::string bad = dir.file("no/such/dir/run.h5");
    const std::string err = capture_stderr(dir, [&] {
      REQUIRE_THROWS_WITH(H5Writer(bad, test_meta()), Contains(bad) && Contains("cannot create file"));
    });
    CHECK(err.empty());
  }

  SECTION("invalid dimension") {
    REQUIRE_THROWS_WITH(H5Writer(dir.file("d.h5"), test_meta(4)), Contains("dimension"));
  }

  SECTION("misuse of an open writer leaves it usable") {
    const std::string path = dir.file("run.h5");
    {
      H5Writer w(path, test_meta());
      w.declare_series("energy", {{"kinetic", "J", ""}, {"potential", "J", ""}});

      REQUIRE_THROWS_WITH(w.append("nosuch", {1.0}), Contains("/series/nosuch") && Contains(path));
      REQUIRE_THROWS_WITH(w.append("energy", {1.0}),
                          Contains("/series/energy") && Contains("expected 2") && Contains(path));
      REQUIRE_THROWS_WITH(w.append("energy", {1.0, 2.0, 3.0}), Contains("expected 2"));
      REQUIRE_THROWS_WITH(w.declare_series("energy", {{"x", "", ""}}), Contains("already declared"));
      REQUIRE_THROWS_WITH(w.declare_series("a/b", {{"x", "", ""}}), Contains("invalid series name"));
      REQUIRE_THROWS_WITH(w.declare_series("dup", {{"x", "", ""}, {"x", "", ""}}), Contains("duplicate column"));
      REQUIRE_THROWS_WITH(w.declare_series("empty", {}), Contains("without columns"));

      const std::vector<double> pos{0, 0, 1, 1};
      const std::vector<int> ids{1, 2};
      Field both;
      both.name = "x"; both.f64 = pos.data(); both.i32 = ids.data(); both.n = 2;
      REQUIRE_THROWS_WITH(w.write_snapshot(0.0, 0, {both}), Contains("exactly one") && Contains("/snapshots/000000"));
      Field p3;
      p3.name = "position"; p3.f64 = pos.data(); p3.n = 1; p3.ncomp = 3;
      REQUIRE_THROWS_WITH(w.write_snapshot(0.0, 0, {p3}), Contains("ncomp == dimension"));
      Field p2;
      p2.name = "position"; p2.f64 = pos.data(); p2.n = 2; p2.ncomp = 2;
      Field id1;
      id1.name = "id"; id1.i32 = ids.data(); id1.n = 1;
      REQUIRE_THROWS_WITH(w.write_snapshot(0.0, 0, {p2, id1}), Contains("has n = 1"));
      REQUIRE_THROWS_WITH(w.write_snapshot(0.0, 0, {p2, p2}), Contains("duplicate"));
      REQUIRE_THROWS_WITH(w.set_attr("/nope", "k", 1.0), Contains("/nope") && Contains(path));

      // still usable after all of that
      w.append("energy", {1.5, -2.5});
      Field id2;
      id2.name = "id"; id2.i32 = ids.data(); id2.n = 2;
      w.write_snapshot(0.5, 5, {p2, id2});
      CHECK(w.snapshot_count() == 1);
      w.close();
      w.close();  // idempotent
      REQUIRE_THROWS_WITH(w.append("energy", {1.0, 2.0}), Contains("closed"));
      REQUIRE_THROWS_WITH(w.flush(), Contains("closed"));
    }
    Reader r(path);
    REQUIRE(r.ok());
    CHECK(r.f64("/series/energy/kinetic") == std::vector<double>{1.5});
    CHECK(r.f64("/series/energy/potential") == std::vector<double>{-2.5});
    CHECK(r.attr_i64("/snapshots", "count") == 1);
    CHECK(r.i32("/snapshots/000000/id") == std::vector<int>{1, 2});
    CHECK_FALSE(r.exists("/series/dup"));
  }

  SECTION("write_xdmf on a missing file") {
    const std::string missing = dir.file("missing.h5");
    REQUIRE_THROWS_WITH(rd::io::write_xdmf(missing, dir.file("m.xdmf")), Contains(missing));
  }
}

TEST_CASE("write_xdmf indexes every snapshot dataset with its exact shape", "[io][xdmf]") {
  TempDir dir;

  SECTION("2D reference file") {
    const std::string h5 = dir.file("run.h5");
    write_reference_file(h5);
    const std::string xdmf_path = dir.file("run.xdmf");
    rd::io::write_xdmf(h5, xdmf_path);
    const std::string xml = slurp(xdmf_path);
    INFO(xml);
    CHECK_FALSE(fs::exists(xdmf_path + ".tmp"));
    CHECK(xml.find("<Xdmf Version=\"3.0\"") != std::string::npos);
    CHECK(xml.find("CollectionType=\"Temporal\"") != std::string::npos);
    CHECK(count_of(xml, "GridType=\"Uniform\"") == 2);
    CHECK(xml.find("<Time Value=\"0\"/>") != std::string::npos);
    CHECK(xml.find("<Time Value=\"0.125\"/>") != std::string::npos);
    CHECK(count_of(xml, "TopologyType=\"Polyvertex\" NumberOfElements=\"4\"") == 2);
    CHECK(count_of(xml, "GeometryType=\"XY\"") == 2);
    CHECK(count_of(xml, "<Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">") == 2);
    CHECK(count_of(xml, "<Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">") == 2);
    CHECK(count_of(xml, "<Attribute Name=\"id\" AttributeType=\"Scalar\"") == 2);
    CHECK(count_of(xml, "<Attribute Name=\"material\" AttributeType=\"Scalar\"") == 2);
    CHECK(count_of(xml, "<Attribute Name=\"position\"") == 0);  // geometry, not an attribute
    CHECK(count_of(xml, "<Attribute") == 8);

    // every dataset a DataItem names exists with that shape: 2 x (position + 4 attributes)
    CHECK(check_data_items(xml, h5, "run.h5") == 10);
    const auto items = parse_data_items(xml);
    REQUIRE(items.size() == 10);
    CHECK(items[0].dataset == "/snapshots/000000/position");
    CHECK(items[0].dims == std::vector<hsize_t>{4, 2});
    CHECK(xml_attr(items[0].tag, "NumberType") == "Float");
    CHECK(xml_attr(items[0].tag, "Precision") == "8");
    for (const auto& it : items) {
      if (it.dataset == "/snapshots/000001/id") CHECK(xml_attr(it.tag, "Precision") == "8");
      if (it.dataset == "/snapshots/000001/material") CHECK(xml_attr(it.tag, "Precision") == "4");
      if (it.dataset == "/snapshots/000001/material") CHECK(xml_attr(it.tag, "NumberType") == "Int");
    }

    // XDMF in another directory: the reference is relative to it
    fs::create_directories(dir.path / "viz");
    rd::io::write_xdmf(h5, dir.file("viz/run.xdmf"));
    CHECK(check_data_items(slurp(dir.file("viz/run.xdmf")), h5, "../run.h5") == 10);
  }

  SECTION("3D file, written while the writer is still open; empty snapshots are skipped") {
    const std::string h5 = dir.file("run3d.h5");
    H5Writer w(h5, test_meta(3));
    const std::vector<double> pos{0, 0, 0, 1, 1, 1, 2, 2, 2};
    const std::vector<double> omega{0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9};
    const std::vector<double> stress(3 * 6, 1.0);
    Field fp; fp.name = "position"; fp.units = "m"; fp.f64 = pos.data(); fp.n = 3; fp.ncomp = 3;
    Field fo; fo.name = "angular_velocity"; fo.units = "rad/s"; fo.f64 = omega.data(); fo.n = 3; fo.ncomp = 3;
    Field fs6; fs6.name = "stress"; fs6.units = "Pa"; fs6.f64 = stress.data(); fs6.n = 3; fs6.ncomp = 6;
    w.write_snapshot(1.0, 10, {fp, fo, fs6});
    Field e; e.name = "position"; e.units = "m"; e.n = 0; e.ncomp = 3;  // no particles, null data
    w.write_snapshot(2.0, 20, {e});
    w.write_snapshot(3.0, 30, {fp, fo, fs6});
    w.flush();
    const std::string xdmf_path = dir.file("run3d.xdmf");
    rd::io::write_xdmf(h5, xdmf_path);
    const std::string xml = slurp(xdmf_path);
    INFO(xml);
    CHECK(count_of(xml, "GridType=\"Uniform\"") == 2);  // snapshot 000001 (n = 0) left out
    CHECK(xml.find("/snapshots/000001/") == std::string::npos);
    CHECK(count_of(xml, "GeometryType=\"XYZ\"") == 2);
    CHECK(count_of(xml, "<Attribute Name=\"angular_velocity\" AttributeType=\"Vector\"") == 2);
    CHECK(count_of(xml, "<Attribute Name=\"stress\" AttributeType=\"Tensor6\"") == 2);
    CHECK(xml.find("<Time Value=\"3\"/>") != std::string::npos);
    CHECK(check_data_items(xml, h5, "run3d.h5") == 6);
    const auto items = parse_data_items(xml);
    CHECK(items.at(0).dims == std::vector<hsize_t>{3, 3});
    CHECK(items.at(2).dims == std::vector<hsize_t>{3, 6});
    w.close();
    Reader r(h5);
    CHECK(r.dims("/snapshots/000001/position") == std::vector<hsize_t>{0, 3});
  }
}

TEST_CASE("write_xdmf shows contact groups as line cells (force chains)", "[io][xdmf]") {
  TempDir dir;
  const std::string h5 = dir.file("chains.h5");
  H5Writer w(h5, test_meta(2));
  const std::vector<double> pos{0, 0, 1, 0, 2, 0};
  Field fp; fp.name = "position"; fp.units = "m"; fp.f64 = pos.data(); fp.n = 3; fp.ncomp = 2;
  w.write_snapshot(0.5, 5, {fp});
  // two contacts: 0-1 and 1-2, end points 2 x 2 rows
  const std::vector<double> ends{0, 0, 1, 0, 1, 0, 2, 0};
  const std::vector<long long> conn{0, 1, 2, 3};
  const std::vector<double> fn{3.0, 4.0}, force{3, 0, 4, 0};
  Field fe; fe.name = "endpoints"; fe.units = "m"; fe.f64 = ends.data(); fe.n = 4; fe.ncomp = 2;
  Field fc; fc.name = "connectivity"; fc.units = "1"; fc.i64 = conn.data(); fc.n = 2; fc.ncomp = 2;
  Field ff; ff.name = "force"; ff.units = "N"; ff.f64 = force.data(); ff.n = 2; ff.ncomp = 2;
  Field fnn; fnn.name = "normal_force"; fnn.units = "N"; fnn.f64 = fn.data(); fnn.n = 2; fnn.ncomp = 1;
  w.write_contacts(0.5, 5, 2, {fe, fc, ff, fnn});
  w.close();
  const std::string xdmf_path = dir.file("chains.xdmf");
  rd::io::write_xdmf(h5, xdmf_path);
  const std::string xml = slurp(xdmf_path);
  INFO(xml);
  CHECK(count_of(xml, "<Grid Name=\"contacts\" GridType=\"Collection\" CollectionType=\"Temporal\">") == 1);
  CHECK(count_of(xml, "TopologyType=\"Polyline\" NumberOfElements=\"2\" NodesPerElement=\"2\"") == 1);
  CHECK(count_of(xml, "<Attribute Name=\"normal_force\" AttributeType=\"Scalar\" Center=\"Cell\">") == 1);
  CHECK(count_of(xml, "<Attribute Name=\"force\" AttributeType=\"Vector\" Center=\"Cell\">") == 1);
  // snapshot position + contacts connectivity, endpoints, force, normal_force: each exists with its shape
  CHECK(check_data_items(xml, h5, "chains.h5") == 5);
  Reader r(h5);
  CHECK(r.dims("/contacts/000000/endpoints") == std::vector<hsize_t>{4, 2});
  CHECK(r.dims("/contacts/000000/connectivity") == std::vector<hsize_t>{2, 2});
}

TEST_CASE("h5py reads the file (skipped without python3 + h5py)", "[io][h5][python]") {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("RD_PYTHON")) candidates.emplace_back(env);
  candidates.emplace_back("python3");
  candidates.emplace_back("/usr/bin/python3");
  std::string python;
  for (const auto& c : candidates) {
    if (run_ok("'" + c + "' -c 'import h5py' >/dev/null 2>&1")) {
      python = c;
      break;
    }
  }
  if (python.empty()) {
    WARN("python3 with h5py not found (tried $RD_PYTHON, python3, /usr/bin/python3): h5py check skipped");
    return;
  }

  TempDir dir;
  const std::string h5 = dir.file("run.h5");
  write_reference_file(h5);
  const std::string script = dir.file("check.py");
  {
    std::ofstream py(script);
    py << R"PY(import sys
import h5py
with h5py.File(sys.argv[1], "r") as f:
    m = f["/meta"].attrs
    assert m["backend"] == "Serial", repr(m["backend"])
    assert isinstance(m["git_revision"], str), type(m["git_revision"])
    assert int(m["seed"]) == 18446744073709551557, m["seed"]
    assert int(m["dimension"]) == 2
    assert f["/meta/scene_text"].asstr()[()].startswith("# scene\nparticles: 4\n")
    k = f["/series/energy/kinetic"]
    assert k.shape == (2500,), k.shape
    assert k.attrs["units"] == "J", repr(k.attrs["units"])
    assert k[1234] == 617.0, k[1234]
    assert [str(c) for c in f["/series/energy"].attrs["columns"]] == ["time", "kinetic", "potential"]
    s = f["/snapshots"]
    assert int(s.attrs["count"]) == 2
    g = s["000001"]
    assert float(g.attrs["time"]) == 0.125 and g.attrs["time_units"] == "s"
    assert list(g.keys()) == ["position", "velocity", "radius", "id", "material"], list(g.keys())
    p = g["position"]
    assert p.shape == (4, 2) and p.attrs["units"] == "m"
    assert abs(p[2, 1] - 9.96) < 1e-12, p[2, 1]
    assert int(g["id"][3]) == 1000000000013
    print("h5py ok: kinetic[1234] =", k[1234])
)PY";
  }
  INFO("python: " << python);
  CHECK(run_ok("'" + python + "' '" + script + "' '" + h5 + "'"));
}

// Crash safety (HDF5 1.10, no SWMR): after flush() the file must be readable
// even if the process dies without closing it.
TEST_CASE("H5Writer: a killed process leaves the flushed rows readable", "[io][h5][crash]") {
  TempDir dir;
  const std::string path = dir.file("crash.h5");
  auto value = [](int i) { return 3.0 * i + 0.5; };

  enum class Mode { ExitAfterBufferedRows, KillAfterUnflushedHdf5Writes };
  Mode mode = Mode::ExitAfterBufferedRows;
  SECTION("_exit(0) with 5 appended rows after the flush") { mode = Mode::ExitAfterBufferedRows; }
  SECTION("SIGKILL after 3000 more rows and a snapshot reached HDF5 unflushed") {
    mode = Mode::KillAfterUnflushedHdf5Writes;
  }

  std::fflush(nullptr);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    // Child: never returns into Catch.
    try {
      H5Writer w(path, test_meta());
      w.declare_series("s", {{"i", "1", "row index"}, {"v", "m", "3 i + 0.5"}});
      for (int i = 0; i < 100; ++i) w.append("s", {double(i), value(i)});
      const SnapData snap(0);
      w.write_snapshot(0.0, 0, snap.fields());
      w.flush();
      if (mode == Mode::ExitAfterBufferedRows) {
        for (int i = 100; i < 105; ++i) w.append("s", {double(i), value(i)});
        _exit(0);
      }
      // 3000 rows: the writer hands 2 x 1024 rows to HDF5 (extent changes,
      // new chunks, dirty metadata in the cache), then a second snapshot.
      for (int i = 100; i < 3100; ++i) w.append("s", {double(i), value(i)});
      const SnapData snap1(1);
      w.write_snapshot(1.0, 1, snap1.fields());
      raise(SIGKILL);
      _exit(3);
    } catch (...) {
      _exit(2);
    }
  }

  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  if (mode == Mode::ExitAfterBufferedRows) {
    REQUIRE(WIFEXITED(status));
    REQUIRE(WEXITSTATUS(status) == 0);
  } else {
    REQUIRE(WIFSIGNALED(status));
    REQUIRE(WTERMSIG(status) == SIGKILL);
  }

  Reader r(path);
  REQUIRE(r.ok());
  const auto idx = r.f64("/series/s/i");
  const auto v = r.f64("/series/s/v");
  INFO("rows readable after the crash: " << idx.size());
  REQUIRE(idx.size() >= 100);
  REQUIRE(v.size() == idx.size());
  bool flushed_ok = true;
  for (int i = 0; i < 100; ++i) flushed_ok = flushed_ok && idx[i] == i && v[i] == value(i);
  CHECK(flushed_ok);
  CHECK(r.attr_str("/series/s/v", "units") == "m");
  if (mode == Mode::ExitAfterBufferedRows) CHECK(idx.size() == 100);  // the 5 rows were still buffered

  const long long count = r.attr_i64("/snapshots", "count");
  REQUIRE(count >= 1);
  const SnapData s0(0);
  CHECK(r.f64("/snapshots/000000/position") == s0.pos);
  CHECK(r.i64("/snapshots/000000/id") == s0.id);

  // The rollback journal returns it to exactly the flushed state: what reached HDF5 after the flush is undone.
  REQUIRE(fs::exists(rd::io::journal_path(path)));
  const auto rec = rd::io::recover_output(path);
  CHECK(rec.journal_found);
  CHECK_FALSE(fs::exists(rd::io::journal_path(path)));
  Reader back(path);
  REQUIRE(back.ok());
  CHECK(back.f64("/series/s/i").size() == 100);
  CHECK(back.attr_i64("/snapshots", "count") == 1);
  CHECK_FALSE(back.exists("/snapshots/000001"));
}

// The kill-during-flush window (HDF5 1.10 updates metadata in place; 2 damaged files in 591 timed kills before the
// journal): a child is killed at each write of its second flush and close in turn, before the write or halfway
// through it. Every file must read, after recover_output, exactly what the first flush held.
TEST_CASE("H5Writer: a kill at any write of a flush is rolled back to the last flush", "[io][h5][crash]") {
  TempDir dir;
  const std::string path = dir.file("window.h5");
  auto value = [](int i) { return 3.0 * i + 0.5; };
  // child: flush A (100 rows, snapshot 0), then 3000 rows, snapshot 1 and an attribute, armed, flush B and close
  auto child = [&](long kill_at, bool torn) {
    try {
      H5Writer w(path, test_meta());
      w.declare_series("s", {{"i", "1", "row index"}, {"v", "m", "3 i + 0.5"}});
      w.declare_series("t", {{"x", "1", "a second series"}});
      for (int i = 0; i < 100; ++i) {
        w.append("s", {double(i), value(i)});
        w.append("t", {double(i)});
      }
      const SnapData snap(0);
      w.write_snapshot(0.0, 0, snap.fields());
      w.flush();
      for (int i = 100; i < 3100; ++i) {
        w.append("s", {double(i), value(i)});
        w.append("t", {double(i)});
      }
      const SnapData snap1(1);
      w.write_snapshot(1.0, 1, snap1.fields());
      w.set_attr("/", "progress", 0.5);
      w.set_attr("/snapshots/000000", "note", std::string("an attribute added after the first flush"));
      const long before = rd::io::detail::writes_done();
      rd::io::detail::kill_at_write(kill_at, torn);
      w.flush();
      const long in_flush = rd::io::detail::writes_done() - before;
      w.close();
      std::FILE* out = std::fopen((path + ".writes").c_str(), "w");
      if (out == nullptr) _exit(4);
      std::fprintf(out, "%ld %ld\n", in_flush, rd::io::detail::writes_done() - before);
      std::fclose(out);
      _exit(0);
    } catch (...) {
      _exit(2);
    }
  };
  auto run_child = [&](long kill_at, bool torn) {
    std::fflush(nullptr);
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) child(kill_at, torn);
    int status = 0;
    REQUIRE(waitpid(pid, &status, 0) == pid);
    return status;
  };

  const int clean = run_child(0, false);
  REQUIRE(WIFEXITED(clean));
  REQUIRE(WEXITSTATUS(clean) == 0);
  CHECK_FALSE(fs::exists(rd::io::journal_path(path)));  // a clean close leaves no journal
  long in_flush = 0, writes = 0;
  {
    std::ifstream in(path + ".writes");
    in >> in_flush >> writes;
  }
  INFO("writes in the second flush: " << in_flush << ", with the close: " << writes);
  REQUIRE(in_flush >= 5);
  REQUIRE(writes >= in_flush);
  {
    Reader r(path);
    REQUIRE(r.ok());
    CHECK(r.f64("/series/s/i").size() == 3100);
    CHECK(r.attr_i64("/snapshots", "count") == 2);
  }

  const SnapData s0(0);
  int kills = 0, damaged_before = 0, bad_after = 0;
  for (long k = 1; k <= writes; ++k) {
    for (const bool torn : {false, true}) {
      const int status = run_child(k, torn);
      REQUIRE(WIFSIGNALED(status));
      REQUIRE(WTERMSIG(status) == SIGKILL);
      ++kills;
      {
        // without the rollback, what HDF5 alone leaves: read in a child (a damaged file may crash HDF5, and a failed
        // open leaves HDF5's memory pools in use)
        std::fflush(nullptr);
        const pid_t pid = fork();
        REQUIRE(pid >= 0);
        if (pid == 0) {
          H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
          const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
          const hid_t d = f >= 0 ? H5Dopen2(f, "/series/s/i", H5P_DEFAULT) : -1;
          const bool ok = d >= 0 && H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, std::vector<double>(4000).data()) >= 0;
          _exit(ok ? 0 : 1);
        }
        int st = 0;
        REQUIRE(waitpid(pid, &st, 0) == pid);
        if (!(WIFEXITED(st) && WEXITSTATUS(st) == 0)) ++damaged_before;
      }
      rd::io::recover_output(path);
      // a kill in the close, after the flush's commit, returns to the second flush
      const bool second = k > in_flush;
      const int rows = second ? 3100 : 100;
      std::vector<double> v;
      for (int i = 0; i < rows; ++i) v.push_back(value(i));
      Reader r(path);
      const bool good = r.ok() && r.f64("/series/s/i").size() == std::size_t(rows) && r.f64("/series/s/v") == v &&
                        r.f64("/series/t/x").size() == std::size_t(rows) && r.attr_i64("/snapshots", "count") == (second ? 2 : 1) &&
                        r.exists("/snapshots/000001") == second && r.f64("/snapshots/000000/position") == s0.pos &&
                        r.i64("/snapshots/000000/id") == s0.id && r.i32("/snapshots/000000/material") == s0.material;
      if (!good) {
        ++bad_after;
        UNSCOPED_INFO("kill at write " << k << (torn ? " (torn)" : "") << ": not the " << (second ? "second" : "first") << " flush's state");
      }
    }
  }
  INFO(kills << " kills; " << damaged_before << " left a file HDF5 could not read before the rollback");
  CHECK(bad_after == 0);
  WARN("kill-during-flush: " << kills << " kills at the " << writes << " writes of a flush and close, "
                             << damaged_before << " unreadable without the rollback, " << bad_after << " after it");
}
