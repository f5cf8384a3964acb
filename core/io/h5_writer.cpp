// rollerdem — host-side HDF5 output, HDF5 C API. See h5_writer.hpp / README.md.
#include "core/io/h5_writer.hpp"

#include "core/io/h5_handle.hpp"
#include "core/io/h5_journal.hpp"

#include <hdf5.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <map>
#include <set>
#include <stdexcept>
#include <utility>

#include <fcntl.h>
#include <unistd.h>

// H5Pset_file_locking exists in 1.10.7+ and 1.12.1+ (not in 1.12.0).
#if (H5_VERS_MAJOR == 1 && H5_VERS_MINOR == 10 && H5_VERS_RELEASE >= 7) || \
    (H5_VERS_MAJOR == 1 && H5_VERS_MINOR == 12 && H5_VERS_RELEASE >= 1) || \
    (H5_VERS_MAJOR == 1 && H5_VERS_MINOR >= 13) || (H5_VERS_MAJOR > 1)
#define RD_IO_HAVE_FILE_LOCKING_PROP 1
#else
#define RD_IO_HAVE_FILE_LOCKING_PROP 0
#endif

namespace rd::io {
namespace {

using detail::ErrorSilencer;
using detail::Handle;

// HDF5 closes whatever is still open at exit (H5_term_library, its atexit handler). After a file's close has
// failed (a full disk) that crashed in H5F__close_cb, after the run had named the error: so the library is closed
// by our own handler, and not at all once a close has failed (every file is closed or given up by then; only the
// library's memory is left to the operating system).
bool g_close_failed = false;
const bool g_own_atexit = [] {
  if (H5dont_atexit() < 0) return false;  // the library was initialised already: its handler stays
  std::atexit([] {
    if (!g_close_failed) H5close();
  });
  return true;
}();

constexpr hsize_t kSeriesChunkRows = 1024;
constexpr long long kFormatVersion = 1;

// ---------------------------------------------------------------- helpers --

// Most specific description on the current HDF5 error stack (empty if none).
std::string hdf5_error_detail() {
  struct Acc {
    std::string innermost, api;
  } acc;
  auto cb = [](unsigned, const H5E_error2_t* e, void* p) -> herr_t {
    auto* a = static_cast<Acc*>(p);
    if (a->innermost.empty() && e->desc != nullptr && e->desc[0] != '\0') a->innermost = e->desc;
    if (e->func_name != nullptr) a->api = e->func_name;  // last one = outermost (API call)
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, cb, &acc);
  H5Eclear2(H5E_DEFAULT);
  if (acc.innermost.empty() && acc.api.empty()) return {};
  std::string s = " (HDF5";
  if (!acc.api.empty()) s += " " + acc.api;
  if (!acc.innermost.empty()) s += ": " + acc.innermost;
  return s + ")";
}

[[noreturn]] void fail(const std::string& file, const std::string& what, bool hdf5 = true) {
  std::string msg = "rd::io::H5Writer: " + what + " [file '" + file + "']";
  if (hdf5) msg += hdf5_error_detail();
  throw std::runtime_error(msg);
}

Handle own(hid_t id, Handle::Closer c, const std::string& file, const std::string& what) {
  if (id < 0) fail(file, what);
  return Handle(id, c);
}

void check(herr_t r, const std::string& file, const std::string& what) {
  if (r < 0) fail(file, what);
}

bool valid_name(const std::string& s) {
  if (s.empty() || s[0] == '.') return false;
  for (char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.' || c == '+';
    if (!ok) return false;
  }
  return true;
}

// Variable-length UTF-8 string type (h5py reads attributes of this type as str).
Handle vlen_string_type(const std::string& file) {
  Handle t = own(H5Tcopy(H5T_C_S1), H5Tclose, file, "cannot create string type");
  check(H5Tset_size(t.get(), H5T_VARIABLE), file, "cannot create string type");
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), file, "cannot create string type");
  return t;
}

// Group creation property list that tracks link creation order, so readers
// (h5py, write_xdmf) can list members in the order they were written.
Handle ordered_gcpl(const std::string& file) {
  Handle p = own(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, file, "cannot create group property list");
  check(H5Pset_link_creation_order(p.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED), file,
        "cannot set link creation order");
  return p;
}

Handle create_group(hid_t parent, const std::string& name, const std::string& file,
                    const std::string& full) {
  Handle gcpl = ordered_gcpl(file);
  return own(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose, file,
             "cannot create group '" + full + "'");
}

// Removes attribute `key` of `obj` if present.
void delete_attr_if_exists(hid_t obj, const std::string& key, const std::string& file,
                           const std::string& where) {
  const htri_t ex = H5Aexists(obj, key.c_str());
  if (ex < 0) fail(file, "cannot query attribute '" + key + "' of '" + where + "'");
  if (ex > 0) check(H5Adelete(obj, key.c_str()), file, "cannot replace attribute '" + key + "' of '" + where + "'");
}

// Scalar numeric attribute; overwritten in place when an attribute of the same
// type already exists (keeps the object header from churning), else replaced.
void write_attr_scalar(hid_t obj, const std::string& key, hid_t file_type, hid_t mem_type, const void* v,
                       const std::string& file, const std::string& where) {
  const std::string what = "cannot write attribute '" + key + "' of '" + where + "'";
  const htri_t ex = H5Aexists(obj, key.c_str());
  if (ex < 0) fail(file, what);
  if (ex > 0) {
    Handle a = own(H5Aopen(obj, key.c_str(), H5P_DEFAULT), H5Aclose, file, what);
    Handle t = own(H5Aget_type(a.get()), H5Tclose, file, what);
    Handle s = own(H5Aget_space(a.get()), H5Sclose, file, what);
    const htri_t same = H5Tequal(t.get(), file_type);
    if (same > 0 && H5Sget_simple_extent_type(s.get()) == H5S_SCALAR) {
      check(H5Awrite(a.get(), mem_type, v), file, what);
      return;
    }
    a.reset();
    check(H5Adelete(obj, key.c_str()), file, what);
  }
  Handle s = own(H5Screate(H5S_SCALAR), H5Sclose, file, what);
  Handle a = own(H5Acreate2(obj, key.c_str(), file_type, s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, file, what);
  check(H5Awrite(a.get(), mem_type, v), file, what);
}

void write_attr(hid_t obj, const std::string& key, double v, const std::string& file, const std::string& where) {
  write_attr_scalar(obj, key, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v, file, where);
}
void write_attr(hid_t obj, const std::string& key, long long v, const std::string& file, const std::string& where) {
  write_attr_scalar(obj, key, H5T_STD_I64LE, H5T_NATIVE_LLONG, &v, file, where);
}
void write_attr(hid_t obj, const std::string& key, int v, const std::string& file, const std::string& where) {
  write_attr_scalar(obj, key, H5T_STD_I32LE, H5T_NATIVE_INT, &v, file, where);
}
void write_attr(hid_t obj, const std::string& key, unsigned long long v, const std::string& file,
                const std::string& where) {
  write_attr_scalar(obj, key, H5T_STD_U64LE, H5T_NATIVE_ULLONG, &v, file, where);
}
void write_attr(hid_t obj, const std::string& key, const std::string& v, const std::string& file,
                const std::string& where) {
  const std::string what = "cannot write attribute '" + key + "' of '" + where + "'";
  delete_attr_if_exists(obj, key, file, where);
  Handle t = vlen_string_type(file);
  Handle s = own(H5Screate(H5S_SCALAR), H5Sclose, file, what);
  Handle a = own(H5Acreate2(obj, key.c_str(), t.get(), s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, file, what);
  const char* p = v.c_str();
  check(H5Awrite(a.get(), t.get(), &p), file, what);
}
// 1-D array of strings.
void write_attr(hid_t obj, const std::string& key, const std::vector<std::string>& v, const std::string& file,
                const std::string& where) {
  const std::string what = "cannot write attribute '" + key + "' of '" + where + "'";
  delete_attr_if_exists(obj, key, file, where);
  Handle t = vlen_string_type(file);
  const hsize_t dims[1] = {static_cast<hsize_t>(v.size())};
  Handle s = own(H5Screate_simple(1, dims, nullptr), H5Sclose, file, what);
  Handle a = own(H5Acreate2(obj, key.c_str(), t.get(), s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, file, what);
  std::vector<const char*> ptrs;
  ptrs.reserve(v.size());
  for (const auto& x : v) ptrs.push_back(x.c_str());
  if (!ptrs.empty()) check(H5Awrite(a.get(), t.get(), ptrs.data()), file, what);
}

std::string utc_now_iso8601() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  if (gmtime_r(&t, &tm) == nullptr) return {};
  char buf[32];
  if (std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm) == 0) return {};
  return buf;
}

std::string hdf5_version_string() {
  unsigned maj = 0, min = 0, rel = 0;
  if (H5get_libversion(&maj, &min, &rel) < 0) return {};
  return std::to_string(maj) + "." + std::to_string(min) + "." + std::to_string(rel);
}

}  // namespace

// ------------------------------------------------------------------- Impl --

// An open-file-description lock on the output (Linux OFD locks: neither HDF5's own flock nor a close of another
// descriptor of the file in this process releases it), taken before the file is truncated: a second run given
// the same --out is refused with the first run's file intact. Released when the writer goes, or the process dies.
struct OutputLock {
  int fd = -1;
  OutputLock() = default;
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  ~OutputLock() {
    if (fd >= 0) ::close(fd);
  }
  void take(const std::string& path) {
    fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) fail(path, std::string("cannot create file: ") + std::strerror(errno), false);
    struct flock fl {};
    fl.l_type = F_WRLCK;
    fl.l_whence = SEEK_SET;
    if (::fcntl(fd, F_OFD_SETLK, &fl) != 0) {
      const int err = errno;
      ::close(fd);
      fd = -1;
      if (err == EAGAIN || err == EACCES)
        fail(path, "another run is writing this file (its lock is held): give this run another --out, or wait for that one", false);
      // a file system without OFD locks: go on unprotected, as HDF5 does without its own locks
    }
  }
};

struct H5Writer::Impl {
  OutputLock lock;  // first: released after the file is closed
  struct Series {
    std::vector<Handle> dsets;                  // one per column
    std::vector<std::string> cols;              // column names, declaration order
    std::vector<std::vector<double>> pending;   // per column, rows not yet in HDF5
    hsize_t rows_in_file = 0;
  };

  std::string path;
  int dimension = 2;
  Handle file;
  Handle g_series;
  Handle g_snapshots;
  Handle g_contacts;  // created at the first write_contacts
  Handle g_fields;    // created at the first write_fields
  Handle g_bodies;    // created at the first write_bodies
  Handle g_polygons;  // created at the first write_polygons
  Handle g_geometry;  // created at the first write_geometry
  std::map<std::string, Series> series;
  long long snap_count = 0, contact_count = 0, field_count = 0, body_count = 0, polygon_count = 0, geometry_count = 0;

  [[noreturn]] void fail_(const std::string& what, bool hdf5 = true) const { fail(path, what, hdf5); }
  void require_open(const char* op) const {
    if (!file.valid()) fail(path, std::string(op) + ": writer is closed", false);
  }

  void write_pending(const std::string& name, Series& s) {
    const std::size_t nrows = s.pending.empty() ? 0 : s.pending[0].size();
    if (nrows == 0) return;
    const hsize_t start = s.rows_in_file;
    const hsize_t count = static_cast<hsize_t>(nrows);
    const hsize_t new_size = start + count;
    for (std::size_t c = 0; c < s.dsets.size(); ++c) {
      const std::string where = "/series/" + name + "/" + s.cols[c];
      const std::string what = "cannot append to dataset '" + where + "'";
      const hid_t d = s.dsets[c].get();
      check(H5Dset_extent(d, &new_size), path, what);
      Handle fs = own(H5Dget_space(d), H5Sclose, path, what);
      check(H5Sselect_hyperslab(fs.get(), H5S_SELECT_SET, &start, nullptr, &count, nullptr), path, what);
      Handle ms = own(H5Screate_simple(1, &count, nullptr), H5Sclose, path, what);
      check(H5Dwrite(d, H5T_NATIVE_DOUBLE, ms.get(), fs.get(), H5P_DEFAULT, s.pending[c].data()), path, what);
    }
    s.rows_in_file = new_size;
    for (auto& p : s.pending) p.clear();
  }

  // A flush, then the journal's commit: the file as it is now is what a rollback returns to.
  void commit() {
    check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), path, "cannot flush file");
    const std::string err = detail::journal_commit(file.get());
    if (!err.empty()) fail_(err, false);
  }

  void write_all_pending() {
    for (auto& [name, s] : series) write_pending(name, s);
  }

  // /<root>/NNNNNN with attributes time, time_units, step, and n_particles (snapshots: every field has n rows)
  // or n_contacts; one dataset per field; the root's count is bumped last.
  void write_group(Handle& parent, const std::string& root, long long& count, double time_s, long long step,
                   const std::vector<Field>& fields, bool snapshot, const char* n_name = "", long long n_items = 0) {
    char gname[32];
    std::snprintf(gname, sizeof gname, "%06lld", count);
    const std::string gpath = "/" + root + "/" + gname;

    // Validate everything before touching the file.
    std::set<std::string> seen;
    const std::size_t n = fields.empty() ? 0 : fields[0].n;
    for (const auto& f : fields) {
      const std::string where = "field '" + f.name + "' of '" + gpath + "'";
      if (!valid_name(f.name)) fail_("invalid " + where + " (allowed: [A-Za-z0-9_.+-])", false);
      if (!seen.insert(f.name).second) fail_("duplicate " + where, false);
      const int nonnull = (f.f64 != nullptr) + (f.i32 != nullptr) + (f.i64 != nullptr);
      if (nonnull > 1 || (nonnull == 0 && f.n != 0))
        fail_(where + ": exactly one of f64/i32/i64 must be non-null", false);
      if (f.ncomp == 0) fail_(where + ": ncomp must be >= 1", false);
      if (snapshot && f.n != n)
        fail_(where + ": has n = " + std::to_string(f.n) + ", other fields have n = " + std::to_string(n), false);
      if (snapshot && f.name == "position" && f.ncomp != static_cast<std::size_t>(dimension))
        fail_(where + ": position must have ncomp == dimension (" + std::to_string(dimension) + "), got " +
                    std::to_string(f.ncomp),
                false);
    }

    Handle g = create_group(parent.get(), gname, path, gpath);
    write_attr(g.get(), "time", time_s, path, gpath);
    write_attr(g.get(), "time_units", std::string("s"), path, gpath);
    write_attr(g.get(), "step", step, path, gpath);
    if (snapshot)
      write_attr(g.get(), "n_particles", static_cast<long long>(n), path, gpath);
    else
      write_attr(g.get(), n_name, n_items, path, gpath);

    for (const auto& f : fields) {
      const std::string dpath = gpath + "/" + f.name;
      const std::string what = "cannot write dataset '" + dpath + "'";
      hid_t ftype = H5T_IEEE_F64LE, mtype = H5T_NATIVE_DOUBLE;
      const void* data = f.f64;
      if (f.i32 != nullptr) {
        ftype = H5T_STD_I32LE;
        mtype = H5T_NATIVE_INT;
        data = f.i32;
      } else if (f.i64 != nullptr) {
        ftype = H5T_STD_I64LE;
        mtype = H5T_NATIVE_LLONG;
        data = f.i64;
      }
      const hsize_t dims[2] = {static_cast<hsize_t>(f.n), static_cast<hsize_t>(f.ncomp)};
      const int rank = f.ncomp == 1 ? 1 : 2;
      Handle space = own(H5Screate_simple(rank, dims, nullptr), H5Sclose, path, what);
      Handle d = own(H5Dcreate2(g.get(), f.name.c_str(), ftype, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                     H5Dclose, path, what);
      if (f.n > 0) check(H5Dwrite(d.get(), mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), path, what);
      write_attr(d.get(), "units", f.units, path, dpath);
    }
    g.reset();

    // The count is bumped last: readers only trust snapshots < count.
    write_attr(parent.get(), "count", count + 1, path, "/" + root);
    ++count;
  }
};

// ------------------------------------------------------------ H5Writer API --

H5Writer::H5Writer(const std::string& path, const RunMeta& meta) : impl_(std::make_unique<Impl>()), path_(path) {
  ErrorSilencer quiet;
  Impl& m = *impl_;
  m.path = path;
  if (meta.dimension != 2 && meta.dimension != 3)
    fail(path, "RunMeta::dimension must be 2 or 3, got " + std::to_string(meta.dimension), false);
  m.dimension = meta.dimension;

  Handle fapl = own(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, path, "cannot create file access property list");
#if RD_IO_HAVE_FILE_LOCKING_PROP
  // Keep HDF5's file locking, but do not fail on file systems without lock support.
  check(H5Pset_file_locking(fapl.get(), 1, 1), path, "cannot set file locking property");
#endif
  // Through the journaled driver: a kill at any moment, in a flush too, leaves a file that recover_output()
  // returns to its last flush (h5_journal.hpp).
  check(detail::set_journaled_driver(fapl.get()), path, "cannot select the journaled file driver");
  m.lock.take(path);
  ::unlink(journal_path(path).c_str());  // a crashed run's journal: this run truncates the file it belonged to
  m.file = own(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose, path,
               "cannot create file");

  const hid_t root = m.file.get();
  write_attr(root, "format", std::string("rollerdem-h5"), path, "/");
  write_attr(root, "format_version", kFormatVersion, path, "/");

  Handle g_meta = create_group(root, "meta", path, "/meta");
  write_attr(g_meta.get(), "program_version", meta.program_version, path, "/meta");
  write_attr(g_meta.get(), "git_revision", meta.git_revision, path, "/meta");
  write_attr(g_meta.get(), "backend", meta.backend, path, "/meta");
  write_attr(g_meta.get(), "scene_path", meta.scene_path, path, "/meta");
  write_attr(g_meta.get(), "seed", meta.seed, path, "/meta");
  write_attr(g_meta.get(), "dimension", meta.dimension, path, "/meta");
  write_attr(g_meta.get(), "created_utc", utc_now_iso8601(), path, "/meta");
  write_attr(g_meta.get(), "hdf5_version", hdf5_version_string(), path, "/meta");
  {
    const std::string what = "cannot write dataset '/meta/scene_text'";
    Handle t = vlen_string_type(path);
    Handle s = own(H5Screate(H5S_SCALAR), H5Sclose, path, what);
    Handle d = own(H5Dcreate2(g_meta.get(), "scene_text", t.get(), s.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                   H5Dclose, path, what);
    const char* p = meta.scene_text.c_str();
    check(H5Dwrite(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p), path, what);
    write_attr(d.get(), "units", std::string(), path, "/meta/scene_text");
  }

  m.g_series = create_group(root, "series", path, "/series");
  m.g_snapshots = create_group(root, "snapshots", path, "/snapshots");
  write_attr(m.g_snapshots.get(), "count", 0LL, path, "/snapshots");

  // A process killed after this first flush still leaves a valid (empty) file.
  m.commit();
}

H5Writer::~H5Writer() {
  if (!impl_) return;
  try {
    close();
  } catch (...) {
    // Destructor never throws; release what is left.
    g_close_failed = true;
    ErrorSilencer quiet;
    impl_->series.clear();
    impl_->g_series.reset();
    impl_->g_snapshots.reset();
    impl_->g_contacts.reset();
    impl_->g_fields.reset();
    impl_->g_bodies.reset();
    impl_->g_polygons.reset();
    impl_->g_geometry.reset();
    impl_->file.reset();
  }
}

H5Writer::H5Writer(H5Writer&&) noexcept = default;

H5Writer& H5Writer::operator=(H5Writer&& o) noexcept {
  if (this != &o) {
    if (impl_) {
      try {
        close();
      } catch (...) {
      }
    }
    impl_ = std::move(o.impl_);
    path_ = std::move(o.path_);
  }
  return *this;
}

const std::string& H5Writer::path() const { return path_; }

long long H5Writer::snapshot_count() const { return impl_ ? impl_->snap_count : 0; }

void H5Writer::declare_series(const std::string& name, const std::vector<Column>& cols) {
  if (!impl_) fail(path_, "declare_series on a moved-from writer", false);
  ErrorSilencer quiet;
  Impl& m = *impl_;
  m.require_open("declare_series");
  const std::string gpath = "/series/" + name;
  if (!valid_name(name)) m.fail_("invalid series name '" + name + "' (allowed: [A-Za-z0-9_.+-])", false);
  if (m.series.count(name) != 0) m.fail_("series '" + gpath + "' already declared", false);
  if (cols.empty()) m.fail_("series '" + gpath + "' declared without columns", false);
  std::set<std::string> seen;
  for (const auto& c : cols) {
    if (!valid_name(c.name)) m.fail_("invalid column name '" + c.name + "' in series '" + gpath + "'", false);
    if (!seen.insert(c.name).second) m.fail_("duplicate column '" + c.name + "' in series '" + gpath + "'", false);
  }

  Impl::Series s;
  Handle g = create_group(m.g_series.get(), name, m.path, gpath);
  const hsize_t zero = 0, unlimited = H5S_UNLIMITED, chunk = kSeriesChunkRows;
  for (const auto& c : cols) {
    const std::string dpath = gpath + "/" + c.name;
    const std::string what = "cannot create dataset '" + dpath + "'";
    Handle space = own(H5Screate_simple(1, &zero, &unlimited), H5Sclose, m.path, what);
    Handle dcpl = own(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, m.path, what);
    check(H5Pset_chunk(dcpl.get(), 1, &chunk), m.path, what);
    Handle d = own(H5Dcreate2(g.get(), c.name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, dcpl.get(),
                              H5P_DEFAULT),
                   H5Dclose, m.path, what);
    write_attr(d.get(), "units", c.units, m.path, dpath);
    write_attr(d.get(), "description", c.description, m.path, dpath);
    s.dsets.push_back(std::move(d));
    s.cols.push_back(c.name);
    s.pending.emplace_back();
    s.pending.back().reserve(kSeriesChunkRows);
  }
  write_attr(g.get(), "columns", s.cols, m.path, gpath);
  m.series.emplace(name, std::move(s));
}

void H5Writer::append(const std::string& name, const std::vector<double>& row) {
  if (!impl_) fail(path_, "append on a moved-from writer", false);
  Impl& m = *impl_;
  m.require_open("append");
  auto it = m.series.find(name);
  if (it == m.series.end()) m.fail_("append to unknown series '/series/" + name + "'", false);
  Impl::Series& s = it->second;
  if (row.size() != s.cols.size())
    m.fail_("append to series '/series/" + name + "': row has " + std::to_string(row.size()) + " values, expected " +
                std::to_string(s.cols.size()),
            false);
  for (std::size_t c = 0; c < row.size(); ++c) s.pending[c].push_back(row[c]);
  if (s.pending[0].size() >= kSeriesChunkRows) {
    ErrorSilencer quiet;
    m.write_pending(name, s);
  }
}

void H5Writer::write_snapshot(double time_s, long long step, const std::vector<Field>& fields) {
  if (!impl_) fail(path_, "write_snapshot on a moved-from writer", false);
  ErrorSilencer quiet;
  impl_->require_open("write_snapshot");
  impl_->write_group(impl_->g_snapshots, "snapshots", impl_->snap_count, time_s, step, fields, true);
}

void H5Writer::write_contacts(double time_s, long long step, long long n_contacts, const std::vector<Field>& fields) {
  write_extra("contacts", "n_contacts", n_contacts, time_s, step, fields);
}

void H5Writer::write_fields(double time_s, long long step, long long n_cells, const std::vector<Field>& fields) {
  write_extra("fields", "n_cells", n_cells, time_s, step, fields);
}

void H5Writer::write_bodies(double time_s, long long step, long long n_bodies, const std::vector<Field>& fields) {
  write_extra("bodies", "n_bodies", n_bodies, time_s, step, fields);
}

void H5Writer::write_polygons(double time_s, long long step, long long n_polygons, const std::vector<Field>& fields) {
  write_extra("polygons", "n_polygons", n_polygons, time_s, step, fields);
}

void H5Writer::write_geometry(double time_s, long long step, long long n_cells, const std::vector<Field>& fields) {
  write_extra("geometry", "n_cells", n_cells, time_s, step, fields);
}

// /contacts, /fields, /bodies, /polygons or /geometry: created at the first write, then like the snapshots.
void H5Writer::write_extra(const char* root, const char* n_name, long long n_items, double time_s, long long step,
                           const std::vector<Field>& fields) {
  const std::string op = std::string("write_") + root;
  if (!impl_) fail(path_, op + " on a moved-from writer", false);
  ErrorSilencer quiet;
  Impl& m = *impl_;
  m.require_open(op.c_str());
  const std::string which = root;
  Handle& g = which == "contacts"   ? m.g_contacts
              : which == "fields"   ? m.g_fields
              : which == "polygons" ? m.g_polygons
              : which == "geometry" ? m.g_geometry
                                    : m.g_bodies;
  long long& count = which == "contacts"   ? m.contact_count
                     : which == "fields"   ? m.field_count
                     : which == "polygons" ? m.polygon_count
                     : which == "geometry" ? m.geometry_count
                                           : m.body_count;
  if (!g.valid()) {
    g = create_group(m.file.get(), root, m.path, std::string("/") + root);
    write_attr(g.get(), "count", 0LL, m.path, std::string("/") + root);
  }
  m.write_group(g, root, count, time_s, step, fields, false, n_name, n_items);
}

namespace {
Handle open_object(hid_t file, const std::string& object_path, const std::string& fname) {
  return own(H5Oopen(file, object_path.c_str(), H5P_DEFAULT), H5Oclose, fname,
             "set_attr: cannot open object '" + object_path + "'");
}
}  // namespace

void H5Writer::set_attr(const std::string& object_path, const std::string& key, double v) {
  if (!impl_) fail(path_, "set_attr on a moved-from writer", false);
  ErrorSilencer quiet;
  impl_->require_open("set_attr");
  Handle o = open_object(impl_->file.get(), object_path, impl_->path);
  write_attr(o.get(), key, v, impl_->path, object_path);
}

void H5Writer::set_attr(const std::string& object_path, const std::string& key, const std::string& v) {
  if (!impl_) fail(path_, "set_attr on a moved-from writer", false);
  ErrorSilencer quiet;
  impl_->require_open("set_attr");
  Handle o = open_object(impl_->file.get(), object_path, impl_->path);
  write_attr(o.get(), key, v, impl_->path, object_path);
}

void H5Writer::set_attr_i64(const std::string& object_path, const std::string& key, long long v) {
  if (!impl_) fail(path_, "set_attr on a moved-from writer", false);
  ErrorSilencer quiet;
  impl_->require_open("set_attr");
  Handle o = open_object(impl_->file.get(), object_path, impl_->path);
  write_attr(o.get(), key, v, impl_->path, object_path);
}

void H5Writer::flush() {
  if (!impl_) fail(path_, "flush on a moved-from writer", false);
  ErrorSilencer quiet;
  impl_->require_open("flush");
  impl_->write_all_pending();
  impl_->commit();
}

void H5Writer::close() {
  if (!impl_) return;
  Impl& m = *impl_;
  if (!m.file.valid()) return;
  ErrorSilencer quiet;
  try {
    m.write_all_pending();
  } catch (...) {
    g_close_failed = true;
    m.series.clear();
    m.g_series.reset();
    m.g_snapshots.reset();
    m.g_contacts.reset();
    m.g_fields.reset();
    m.g_bodies.reset();
    m.g_polygons.reset();
    m.g_geometry.reset();
    m.file.reset();
    throw;
  }
  m.series.clear();  // closes the series datasets
  m.g_series.reset();
  m.g_snapshots.reset();
  m.g_contacts.reset();
  m.g_fields.reset();
  m.g_bodies.reset();
  m.g_polygons.reset();
  m.g_geometry.reset();
  if (m.file.close_checked() < 0) {
    g_close_failed = true;
    fail(m.path, "cannot close file");  // the journal stays: recover_output()
  }
  ::unlink(journal_path(m.path).c_str());
}

}  // namespace rd::io
