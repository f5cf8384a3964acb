// rollerdem — XDMF 3 index writer for H5Writer snapshot files. See xdmf.hpp.
#include "core/io/xdmf.hpp"

#include "core/io/h5_handle.hpp"
#include "core/io/h5_journal.hpp"

#include <hdf5.h>

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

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

namespace fs = std::filesystem;

using detail::ErrorSilencer;
using detail::Handle;

std::string hdf5_error_detail() {
  std::string innermost;
  auto cb = [](unsigned, const H5E_error2_t* e, void* p) -> herr_t {
    auto* s = static_cast<std::string*>(p);
    if (s->empty() && e->desc != nullptr && e->desc[0] != '\0') *s = e->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, cb, &innermost);
  H5Eclear2(H5E_DEFAULT);
  return innermost.empty() ? std::string() : " (HDF5: " + innermost + ")";
}

[[noreturn]] void fail(const std::string& file, const std::string& what, bool hdf5 = true) {
  std::string msg = "rd::io::write_xdmf: " + what + " [file '" + file + "']";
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

std::string xml_escape(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&apos;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string fmt_double(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip, locale independent
  return std::string(buf, r.ptr);
}

struct DatasetInfo {
  std::string name;
  std::vector<hsize_t> dims;
  const char* number_type = "Float";  // XDMF NumberType
  std::size_t precision = 8;          // bytes
};

struct SnapshotInfo {
  std::string group;  // "snapshots/000000"
  std::string name;   // "000000"
  double time = 0.0;
  std::vector<DatasetInfo> datasets;  // creation order (name order for foreign files)
};

double read_double_attr(hid_t obj, const char* key, const std::string& file, const std::string& where) {
  const std::string what = "cannot read attribute '" + std::string(key) + "' of '" + where + "'";
  Handle a = own(H5Aopen(obj, key, H5P_DEFAULT), H5Aclose, file, what);
  double v = 0.0;
  check(H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v), file, what);
  return v;
}

long long read_ll_attr(hid_t obj, const char* key, const std::string& file, const std::string& where) {
  const std::string what = "cannot read attribute '" + std::string(key) + "' of '" + where + "'";
  Handle a = own(H5Aopen(obj, key, H5P_DEFAULT), H5Aclose, file, what);
  long long v = 0;
  check(H5Aread(a.get(), H5T_NATIVE_LLONG, &v), file, what);
  return v;
}

herr_t collect_name(hid_t, const char* name, const H5L_info_t*, void* p) {
  static_cast<std::vector<std::string>*>(p)->emplace_back(name);
  return 0;
}

std::vector<std::string> member_names(hid_t g, const std::string& file, const std::string& where) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  if (H5Literate(g, H5_INDEX_CRT_ORDER, H5_ITER_INC, &idx, collect_name, &names) < 0) {
    // Group without creation-order index (file not written by H5Writer): name order.
    H5Eclear2(H5E_DEFAULT);
    names.clear();
    idx = 0;
    check(H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_name, &names), file,
          "cannot list members of '" + where + "'");
  }
  return names;
}

SnapshotInfo read_snapshot(hid_t g_snaps, long long i, const std::string& file, const std::string& root = "snapshots") {
  SnapshotInfo s;
  char gname[32];
  std::snprintf(gname, sizeof gname, "%06lld", i);
  s.group = root + "/" + gname;
  const std::string gpath = "/" + s.group;
  Handle g = own(H5Gopen2(g_snaps, gname, H5P_DEFAULT), H5Gclose, file, "cannot open group '" + gpath + "'");
  s.name = gname;
  s.time = read_double_attr(g.get(), "time", file, gpath);

  for (const auto& name : member_names(g.get(), file, gpath)) {
    const std::string dpath = gpath + "/" + name;
    const std::string what = "cannot inspect '" + dpath + "'";
    Handle o = own(H5Oopen(g.get(), name.c_str(), H5P_DEFAULT), H5Oclose, file, what);
    if (H5Iget_type(o.get()) != H5I_DATASET) continue;
    DatasetInfo d;
    d.name = name;
    Handle sp = own(H5Dget_space(o.get()), H5Sclose, file, what);
    const int rank = H5Sget_simple_extent_ndims(sp.get());
    if (rank < 0) fail(file, what);
    if (rank < 1 || rank > 2) continue;  // not a per-particle array
    d.dims.resize(static_cast<std::size_t>(rank));
    if (H5Sget_simple_extent_dims(sp.get(), d.dims.data(), nullptr) < 0) fail(file, what);
    Handle t = own(H5Dget_type(o.get()), H5Tclose, file, what);
    const H5T_class_t cls = H5Tget_class(t.get());
    const std::size_t size = H5Tget_size(t.get());
    if (size == 0) fail(file, what);
    if (cls == H5T_FLOAT) {
      d.number_type = "Float";
    } else if (cls == H5T_INTEGER) {
      const H5T_sign_t sign = H5Tget_sign(t.get());
      d.number_type = sign == H5T_SGN_NONE ? "UInt" : "Int";
    } else {
      continue;  // strings etc. are not visualisable
    }
    d.precision = size;
    s.datasets.push_back(std::move(d));
  }
  return s;
}

void write_data_item(std::ostream& os, const std::string& h5ref, const std::string& group, const DatasetInfo& d,
                     const char* indent) {
  os << indent << "<DataItem Format=\"HDF\" NumberType=\"" << d.number_type << "\" Precision=\"" << d.precision
     << "\" Dimensions=\"";
  for (std::size_t k = 0; k < d.dims.size(); ++k) os << (k ? " " : "") << d.dims[k];
  os << "\">" << xml_escape(h5ref) << ":/" << group << "/" << xml_escape(d.name) << "</DataItem>\n";
}

const char* attribute_type(hsize_t ncomp) {
  switch (ncomp) {
    case 1: return "Scalar";
    case 2:
    case 3: return "Vector";
    case 6: return "Tensor6";
    case 9: return "Tensor";
    default: return "Matrix";
  }
}

// Path of the h5 file as written into the XDMF: relative to the XDMF's directory.
std::string h5_reference(const std::string& h5_path, const std::string& xdmf_path) {
  std::error_code ec;
  const fs::path h5 = fs::absolute(h5_path, ec).lexically_normal();
  if (ec) return fs::path(h5_path).filename().string();
  const fs::path dir = fs::absolute(xdmf_path, ec).lexically_normal().parent_path();
  if (ec) return fs::path(h5_path).filename().string();
  const fs::path rel = h5.lexically_relative(dir);
  return rel.empty() ? h5.string() : rel.generic_string();
}

void write_attribute(std::ostream& os, const std::string& h5ref, const std::string& group, const DatasetInfo& d, const char* center) {
  const hsize_t ncomp = d.dims.size() == 2 ? d.dims[1] : 1;
  os << "        <Attribute Name=\"" << xml_escape(d.name) << "\" AttributeType=\"" << attribute_type(ncomp) << "\" Center=\"" << center
     << "\">\n";
  write_data_item(os, h5ref, group, d, "          ");
  os << "        </Attribute>\n";
}

// One temporal collection of point clouds: per group a Polyvertex topology on its "position" and every other
// dataset with a row per point as a Node-centred attribute.
void write_points(std::ostream& os, const char* name, const std::vector<SnapshotInfo>& snaps, const std::string& h5ref,
                  const std::string& h5_path) {
  os << "    <Grid Name=\"" << name << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& s : snaps) {
    const std::string gpath = "/" + s.group;
    const DatasetInfo* pos = nullptr;
    for (const auto& d : s.datasets)
      if (d.name == "position") pos = &d;
    if (pos == nullptr) fail(h5_path, "snapshot '" + gpath + "' has no dataset 'position'", false);
    if (pos->dims.size() != 2 || (pos->dims[1] != 2 && pos->dims[1] != 3) || pos->number_type[0] != 'F')
      fail(h5_path, "dataset '" + gpath + "/position' must be float (n, 2) or (n, 3)", false);
    const hsize_t n = pos->dims[0];
    if (n == 0) continue;

    os << "      <Grid Name=\"" << s.name << "\" GridType=\"Uniform\">\n"
       << "        <Time Value=\"" << fmt_double(s.time) << "\"/>\n"
       << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
       << "\" NodesPerElement=\"1\"/>\n"
       << "        <Geometry GeometryType=\"" << (pos->dims[1] == 2 ? "XY" : "XYZ") << "\">\n";
    write_data_item(os, h5ref, s.group, *pos, "          ");
    os << "        </Geometry>\n";
    for (const auto& d : s.datasets)
      if (&d != pos && d.dims[0] == n) write_attribute(os, h5ref, s.group, d, "Node");  // per-point data only
    os << "      </Grid>\n";
  }
  os << "    </Grid>\n";
}

// One temporal collection of cells: per group the topology in dataset `cells` on the points of dataset `points`,
// and every dataset with a row per cell (as many rows as `per_cell`) on the cells. A one-column `cells` is XDMF's
// Mixed topology (type, node count, nodes per cell); a two-column one (`connectivity`, the contacts) two-node lines.
void write_cells(std::ostream& os, const char* name, const std::vector<SnapshotInfo>& groups, const char* points, const char* cells_name,
                 const char* per_cell, const std::string& h5ref, const std::string& h5_path) {
  os << "    <Grid Name=\"" << name << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& s : groups) {
    const DatasetInfo *verts = nullptr, *cells = nullptr, *rows = nullptr;
    for (const auto& d : s.datasets) {
      if (d.name == points) verts = &d;
      if (d.name == cells_name) cells = &d;
      if (d.name == per_cell) rows = &d;
    }
    if (verts == nullptr || cells == nullptr || rows == nullptr || verts->dims.size() != 2 || (verts->dims[1] != 2 && verts->dims[1] != 3) ||
        !(cells->dims.size() == 1 || (cells->dims.size() == 2 && cells->dims[1] == 2)))
      fail(h5_path, std::string("group '/") + s.group + "' needs datasets " + points + " (n, 2 or 3), " + cells_name + " (m, or m x 2) and " + per_cell +
                        " (a row per cell)", false);
    const hsize_t m = rows->dims[0];
    if (m == 0) continue;
    os << "      <Grid Name=\"" << s.name << "\" GridType=\"Uniform\">\n"
       << "        <Time Value=\"" << fmt_double(s.time) << "\"/>\n";
    if (cells->dims.size() == 1)
      os << "        <Topology TopologyType=\"Mixed\" NumberOfElements=\"" << m << "\">\n";
    else
      os << "        <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << m << "\" NodesPerElement=\"2\">\n";
    write_data_item(os, h5ref, s.group, *cells, "          ");
    os << "        </Topology>\n"
       << "        <Geometry GeometryType=\"" << (verts->dims[1] == 2 ? "XY" : "XYZ") << "\">\n";
    write_data_item(os, h5ref, s.group, *verts, "          ");
    os << "        </Geometry>\n";
    for (const auto& d : s.datasets)
      if (&d != verts && &d != cells && d.dims[0] == m) write_attribute(os, h5ref, s.group, d, "Cell");
    os << "      </Grid>\n";
  }
  os << "    </Grid>\n";
}

}  // namespace

void write_xdmf(const std::string& h5_path, const std::string& xdmf_path) {
  ErrorSilencer quiet;
  std::vector<SnapshotInfo> snaps, contacts, fields, bodies, polygons, geometry;
  {
    Handle fapl = own(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, h5_path, "cannot create file access property list");
#if RD_IO_HAVE_FILE_LOCKING_PROP
    check(H5Pset_file_locking(fapl.get(), 1, 1), h5_path, "cannot set file locking property");
#endif
    // the writer's driver (reads only here): HDF5 then finds a file this process is still writing open already and
    // shares it, instead of opening it again and meeting the writer's lock
    check(detail::set_journaled_driver(fapl.get()), h5_path, "cannot select the journaled file driver");
    Handle f = own(H5Fopen(h5_path.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose, h5_path,
                   "cannot open file for reading");
    Handle g = own(H5Gopen2(f.get(), "snapshots", H5P_DEFAULT), H5Gclose, h5_path, "cannot open group '/snapshots'");
    const long long count = read_ll_attr(g.get(), "count", h5_path, "/snapshots");
    for (long long i = 0; i < count; ++i) snaps.push_back(read_snapshot(g.get(), i, h5_path));
    if (H5Lexists(f.get(), "contacts", H5P_DEFAULT) > 0) {
      Handle gc = own(H5Gopen2(f.get(), "contacts", H5P_DEFAULT), H5Gclose, h5_path, "cannot open group '/contacts'");
      const long long nc = read_ll_attr(gc.get(), "count", h5_path, "/contacts");
      for (long long i = 0; i < nc; ++i) contacts.push_back(read_snapshot(gc.get(), i, h5_path, "contacts"));
    }
    if (H5Lexists(f.get(), "fields", H5P_DEFAULT) > 0) {
      Handle gf = own(H5Gopen2(f.get(), "fields", H5P_DEFAULT), H5Gclose, h5_path, "cannot open group '/fields'");
      const long long nf = read_ll_attr(gf.get(), "count", h5_path, "/fields");
      for (long long i = 0; i < nf; ++i) fields.push_back(read_snapshot(gf.get(), i, h5_path, "fields"));
    }
    if (H5Lexists(f.get(), "bodies", H5P_DEFAULT) > 0) {
      Handle gb = own(H5Gopen2(f.get(), "bodies", H5P_DEFAULT), H5Gclose, h5_path, "cannot open group '/bodies'");
      const long long nb = read_ll_attr(gb.get(), "count", h5_path, "/bodies");
      for (long long i = 0; i < nb; ++i) bodies.push_back(read_snapshot(gb.get(), i, h5_path, "bodies"));
    }
    if (H5Lexists(f.get(), "geometry", H5P_DEFAULT) > 0) {
      Handle gg = own(H5Gopen2(f.get(), "geometry", H5P_DEFAULT), H5Gclose, h5_path, "cannot open group '/geometry'");
      const long long ng = read_ll_attr(gg.get(), "count", h5_path, "/geometry");
      for (long long i = 0; i < ng; ++i) geometry.push_back(read_snapshot(gg.get(), i, h5_path, "geometry"));
    }
    if (H5Lexists(f.get(), "polygons", H5P_DEFAULT) > 0) {
      Handle gp = own(H5Gopen2(f.get(), "polygons", H5P_DEFAULT), H5Gclose, h5_path, "cannot open group '/polygons'");
      const long long np = read_ll_attr(gp.get(), "count", h5_path, "/polygons");
      for (long long i = 0; i < np; ++i) polygons.push_back(read_snapshot(gp.get(), i, h5_path, "polygons"));
    }
  }

  const std::string h5ref = h5_reference(h5_path, xdmf_path);
  std::ostringstream os;
  os << "<?xml version=\"1.0\" ?>\n"
     << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
     << "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
     << "  <Domain>\n";
  write_points(os, "particles", snaps, h5ref, h5_path);
  if (!fields.empty()) write_points(os, "fields", fields, h5ref, h5_path);
  if (!bodies.empty()) write_points(os, "bodies", bodies, h5ref, h5_path);  // clumps' centres of mass
  // Force chains: one two-node line per contact between the centres, per-contact data on the cells.
  if (!contacts.empty()) write_cells(os, "contacts", contacts, "endpoints", "connectivity", "connectivity", h5ref, h5_path);
  // Polygon particles: a Mixed topology of polygons (cells: 3, vertex count, vertex indices) on their world
  // vertices, per-polygon data on the cells; the walls as drawn (geometry: polylines and polygons), likewise.
  if (!polygons.empty()) write_cells(os, "polygons", polygons, "vertices", "cells", "id", h5ref, h5_path);
  if (!geometry.empty()) write_cells(os, "geometry", geometry, "points", "cells", "wall", h5ref, h5_path);
  os << "  </Domain>\n"
     << "</Xdmf>\n";

  const std::string tmp = xdmf_path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) fail(xdmf_path, "cannot create '" + tmp + "'", false);
    out << os.str();
    out.flush();
    if (!out) fail(xdmf_path, "cannot write '" + tmp + "'", false);
  }
  std::error_code ec;
  fs::rename(tmp, xdmf_path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    fail(xdmf_path, "cannot rename '" + tmp + "' to '" + xdmf_path + "'", false);
  }
}

}  // namespace rd::io
