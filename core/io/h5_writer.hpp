// rollerdem — host-side HDF5 output (time series + per-particle snapshots).
//
// Host only: no Kokkos, no device views. The caller copies device data into
// host buffers and hands pointers to them; the writer copies nothing it does
// not need and never keeps the pointers past the call.
//
// File layout, units and crash-safety guarantees: see core/io/README.md.
//
// Error handling: every failure (file cannot be created, unknown series, wrong
// row length, invalid field, any failing HDF5 call) throws std::runtime_error
// whose message names the file and the HDF5 object involved. HDF5's own error
// printing is suppressed while rd::io code runs (the previous setting is
// restored afterwards). The destructor never throws.
//
// Not thread-safe: use one H5Writer from one thread (serial HDF5 build).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

namespace rd::io {

/// One column of a time series: /series/<series>/<name>.
struct Column {
  std::string name;         ///< [A-Za-z0-9_.+-], not starting with '.'
  std::string units;        ///< stored as attribute "units" ("" = not applicable, "1" = dimensionless)
  std::string description;  ///< stored as attribute "description"
};

/// One per-particle dataset of a snapshot: host data, row-major (n x ncomp).
/// Exactly one of f64 / i32 / i64 must be non-null (all may be null if n == 0;
/// the dataset is then an empty double dataset).
struct Field {
  std::string name;   ///< dataset name, same rules as Column::name; "position" is the geometry
  std::string units;  ///< attribute "units"
  const double* f64 = nullptr;
  const int* i32 = nullptr;
  const long long* i64 = nullptr;
  std::size_t n = 0;      ///< rows (particles); all fields of one snapshot must share n
  std::size_t ncomp = 1;  ///< components per particle; ncomp == 1 -> dataset shape (n), else (n, ncomp)
};

/// Run provenance, written once to /meta.
struct RunMeta {
  std::string program_version;
  std::string git_revision;
  std::string backend;     ///< e.g. "Serial", "OpenMP", "Cuda"
  std::string scene_path;
  std::string scene_text;  ///< full scene file contents -> dataset /meta/scene_text
  unsigned long long seed = 0;
  int dimension = 2;       ///< 2 or 3; a "position" field must have ncomp == dimension
};

class H5Writer {
 public:
  /// Creates (truncates) `path` and writes the root attributes, /meta
  /// attributes and /meta/scene_text. Throws if the file cannot be created.
  H5Writer(const std::string& path, const RunMeta& meta);
  /// Writes buffered series rows and closes the file. Never throws (errors are
  /// swallowed; call close() first if you need to see them).
  ~H5Writer();

  H5Writer(H5Writer&&) noexcept;
  H5Writer& operator=(H5Writer&&) noexcept;
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;

  /// Creates group /series/<name> with one chunked (1024 rows), unlimited,
  /// uncompressed 1-D double dataset per column (attributes units,
  /// description) and group attribute "columns" (column names, in order).
  /// Throws on duplicate series / column names or invalid names.
  void declare_series(const std::string& name, const std::vector<Column>& cols);

  /// Appends one row: one value per column, in declaration order. Rows are
  /// buffered and reach HDF5 every 1024 rows, on flush() and on close.
  /// Throws on unknown series or wrong row length (nothing is appended).
  void append(const std::string& name, const std::vector<double>& row);

  /// Writes group /snapshots/NNNNNN (NNNNNN = 000000, 000001, ...) with
  /// attributes time (double), time_units = "s", step, n_particles, and one
  /// dataset per field (attribute "units"); then sets /snapshots attribute
  /// "count" to the number of complete snapshots. Field names must be unique.
  void write_snapshot(double time_s, long long step, const std::vector<Field>& fields);
  /// Writes group /contacts/NNNNNN (force chains) like a snapshot, with attribute n_contacts instead of
  /// n_particles; fields may have different row counts (e.g. 2 n line end points and n forces). /contacts
  /// (attribute count) is created at the first call.
  void write_contacts(double time_s, long long step, long long n_contacts, const std::vector<Field>& fields);
  /// Writes group /fields/NNNNNN (fields on a grid: a "position" of the cell centres and per-cell data) like
  /// a snapshot, with attribute n_cells.
  void write_fields(double time_s, long long step, long long n_cells, const std::vector<Field>& fields);
  /// Writes group /bodies/NNNNNN (clumps: each body's pose, velocities and mass properties, with the particle
  /// snapshot of the same time) like a snapshot, with attribute n_bodies.
  void write_bodies(double time_s, long long step, long long n_bodies, const std::vector<Field>& fields);
  /// Writes group /polygons/NNNNNN (polygon particles: the world `vertices`, the XDMF Mixed `cells` and
  /// per-polygon data, with the particle snapshot of the same time) like a snapshot, with attribute n_polygons.
  void write_polygons(double time_s, long long step, long long n_polygons, const std::vector<Field>& fields);
  /// Writes group /geometry/NNNNNN (the walls, drum and module as drawn at the particle snapshot of the same time:
  /// `points`, XDMF Mixed `cells`, per-cell data) like a snapshot, with attribute n_cells.
  void write_geometry(double time_s, long long step, long long n_cells, const std::vector<Field>& fields);

  /// Sets (creates or overwrites) attribute `key` on the group or dataset at
  /// `object_path` (absolute, e.g. "/", "/series/energy", "/snapshots/000003").
  void set_attr(const std::string& object_path, const std::string& key, double v);
  void set_attr(const std::string& object_path, const std::string& key, const std::string& v);
  void set_attr(const std::string& object_path, const std::string& key, const char* v) {
    set_attr(object_path, key, std::string(v));
  }
  /// Any integer type (int, long, std::size_t, bool, ...) -> 64-bit signed attribute.
  template <class T, std::enable_if_t<std::is_integral_v<T>, int> = 0>
  void set_attr(const std::string& object_path, const std::string& key, T v) {
    set_attr_i64(object_path, key, static_cast<long long>(v));
  }

  /// Writes buffered series rows, then H5Fflush(H5F_SCOPE_GLOBAL), then commits
  /// the rollback journal: a process that dies afterwards, at any moment (in a
  /// later flush too), leaves a file that recover_output() (h5_journal.hpp)
  /// returns to exactly this point (README.md, "Buffering and crash safety").
  void flush();

  /// Flushes and closes the file, then removes the rollback journal; throws on
  /// error (the journal then stays). Idempotent. Any other call after close() throws.
  void close();

  const std::string& path() const;
  /// Number of snapshots written so far.
  long long snapshot_count() const;

 private:
  void write_extra(const char* root, const char* n_name, long long n_items, double time_s, long long step, const std::vector<Field>& fields);
  void set_attr_i64(const std::string& object_path, const std::string& key, long long v);
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
};

}  // namespace rd::io
