#include "core/io/h5_export.hpp"

#include "core/io/h5_handle.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <utility>

namespace rd::io {
namespace {

using Id = detail::Handle;
using Quiet = detail::ErrorSilencer;

[[noreturn]] void fail(const std::string& file, const std::string& what) { throw std::runtime_error("export: " + what + " [file '" + file + "']"); }

hid_t need(hid_t id, const std::string& file, const std::string& what) {
  if (id < 0) fail(file, what);
  return id;
}

std::string string_attr(hid_t obj, const char* key) {
  if (H5Aexists(obj, key) <= 0) return {};
  Id a(H5Aopen(obj, key, H5P_DEFAULT), H5Aclose);
  Id t(H5Aget_type(a.get()), H5Tclose);
  std::string out;
  if (H5Tis_variable_str(t.get()) > 0) {
    char* p = nullptr;
    if (H5Aread(a.get(), t.get(), &p) >= 0 && p) out = p;
    if (p) H5free_memory(p);
  }
  return out;
}

std::vector<std::string> strings_attr(hid_t obj, const char* key, const std::string& file) {
  Id a(need(H5Aopen(obj, key, H5P_DEFAULT), file, std::string("no attribute '") + key + "'"), H5Aclose);
  Id t(H5Aget_type(a.get()), H5Tclose);
  Id s(H5Aget_space(a.get()), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(s.get());
  std::vector<char*> p(static_cast<std::size_t>(std::max<hssize_t>(n, 0)), nullptr);
  if (n > 0 && H5Aread(a.get(), t.get(), p.data()) < 0) fail(file, std::string("cannot read attribute '") + key + "'");
  std::vector<std::string> out;
  for (char* c : p) {
    out.emplace_back(c ? c : "");
    if (c) H5free_memory(c);
  }
  return out;
}

double double_attr(hid_t obj, const char* key) {
  if (H5Aexists(obj, key) <= 0) return 0.0;
  Id a(H5Aopen(obj, key, H5P_DEFAULT), H5Aclose);
  double v = 0.0;
  H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v);
  return v;
}

// A dataset's values as doubles (integers as they are: exact below 2^53), its shape (rows, components).
struct Data {
  std::vector<double> v;
  hsize_t rows = 0, comps = 1;
  bool integer = false;
  std::string units;
};
Data read_data(hid_t loc, const std::string& name, const std::string& file) {
  Id d(need(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), file, "cannot open dataset '" + name + "'"), H5Dclose);
  Id s(H5Dget_space(d.get()), H5Sclose);
  Id t(H5Dget_type(d.get()), H5Tclose);
  Data out;
  const int rank = H5Sget_simple_extent_ndims(s.get());
  hsize_t dims[2] = {0, 1};
  if (rank < 1 || rank > 2 || H5Sget_simple_extent_dims(s.get(), dims, nullptr) < 0) fail(file, "dataset '" + name + "' is not a table");
  out.rows = dims[0];
  out.comps = rank == 2 ? dims[1] : 1;
  out.integer = H5Tget_class(t.get()) == H5T_INTEGER;
  out.v.resize(static_cast<std::size_t>(out.rows * out.comps));
  if (!out.v.empty() && H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.v.data()) < 0)
    fail(file, "cannot read dataset '" + name + "'");
  out.units = string_attr(d.get(), "units");
  return out;
}

std::string number(double x, bool integer) {
  char buf[40];
  if (integer) std::snprintf(buf, sizeof buf, "%.0f", x);
  else std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

std::string header_cell(const std::string& name, const std::string& units) {
  std::string h = units.empty() ? name : name + " [" + units + "]";
  if (h.find_first_of(",\"") != std::string::npos) {
    std::string q = "\"";
    for (char c : h) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    h = q + "\"";
  }
  return h;
}

Id open_file(const std::string& h5) {
  Quiet q;
  if (!std::filesystem::is_regular_file(h5)) fail(h5, "no such file");
  return Id(need(H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), h5, "cannot open (not an HDF5 file, or being written by a run)"), H5Fclose);
}

// The members of a group, in name order.
std::vector<std::string> link_names(hid_t g, const std::string& file, const std::string& where) {
  H5G_info_t info;
  if (H5Gget_info(g, &info) < 0) fail(file, "cannot list " + where);
  std::vector<std::string> names;
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    const ssize_t len = H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, nullptr, 0, H5P_DEFAULT);
    if (len <= 0) continue;
    std::string name(static_cast<std::size_t>(len) + 1, '\0');
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, name.data(), name.size(), H5P_DEFAULT);
    name.resize(static_cast<std::size_t>(len));
    names.push_back(name);
  }
  return names;
}

std::ofstream open_out(const std::string& path) {
  std::ofstream out(path, std::ios::trunc);
  if (!out) throw std::runtime_error("export: cannot write '" + path + "'");
  return out;
}

}  // namespace

std::vector<std::string> series_names(const std::string& h5) {
  Id f = open_file(h5);
  Quiet q;
  if (H5Lexists(f.get(), "series", H5P_DEFAULT) <= 0) return {};
  Id g(need(H5Gopen2(f.get(), "series", H5P_DEFAULT), h5, "cannot open /series"), H5Gclose);
  return link_names(g.get(), h5, "/series");
}

std::vector<std::string> export_series_csv(const std::string& h5, const std::vector<std::string>& wanted, const std::string& dir) {
  const std::vector<std::string> all = series_names(h5);
  std::vector<std::string> names = wanted.empty() ? all : wanted;
  for (const std::string& n : names)
    if (std::find(all.begin(), all.end(), n) == all.end()) {
      std::string there;
      for (const auto& a : all) there += (there.empty() ? "" : ", ") + a;
      fail(h5, "no series '" + n + "' (there: " + (there.empty() ? std::string("none") : there) + ")");
    }
  std::filesystem::create_directories(dir);
  Id f = open_file(h5);
  Quiet q;
  std::vector<std::string> written;
  for (const std::string& name : names) {
    Id g(need(H5Gopen2(f.get(), ("series/" + name).c_str(), H5P_DEFAULT), h5, "cannot open /series/" + name), H5Gclose);
    const std::vector<std::string> cols = strings_attr(g.get(), "columns", h5);
    std::vector<Data> data;
    hsize_t rows = 0;
    for (const std::string& c : cols) {
      data.push_back(read_data(g.get(), c, h5));
      rows = data.size() == 1 ? data.back().rows : std::min(rows, data.back().rows);
    }
    const std::string path = (std::filesystem::path(dir) / (name + ".csv")).string();
    std::ofstream out = open_out(path);
    for (std::size_t c = 0; c < cols.size(); ++c) out << (c ? "," : "") << header_cell(cols[c], data[c].units);
    out << "\n";
    for (hsize_t r = 0; r < rows; ++r) {
      for (std::size_t c = 0; c < cols.size(); ++c) out << (c ? "," : "") << number(data[c].v[r], data[c].integer);
      out << "\n";
    }
    if (!out) throw std::runtime_error("export: cannot write '" + path + "'");
    written.push_back(path);
  }
  return written;
}

std::string export_snapshot_csv(const std::string& h5, long long index, const std::string& dir) {
  Id f = open_file(h5);
  Quiet q;
  if (H5Lexists(f.get(), "snapshots", H5P_DEFAULT) <= 0) fail(h5, "no /snapshots");
  Id root(need(H5Gopen2(f.get(), "snapshots", H5P_DEFAULT), h5, "cannot open /snapshots"), H5Gclose);
  const auto count = static_cast<long long>(double_attr(root.get(), "count"));
  if (count <= 0) fail(h5, "no snapshot written");
  if (index < 0) index = count - 1;
  if (index >= count) fail(h5, "snapshot " + std::to_string(index) + " of " + std::to_string(count) + " (0 .. " + std::to_string(count - 1) + ")");
  char gname[32];
  std::snprintf(gname, sizeof gname, "%06lld", index);
  Id g(need(H5Gopen2(root.get(), gname, H5P_DEFAULT), h5, std::string("cannot open /snapshots/") + gname), H5Gclose);
  std::vector<std::pair<std::string, Data>> fields;
  for (const std::string& name : link_names(g.get(), h5, std::string("/snapshots/") + gname)) fields.emplace_back(name, read_data(g.get(), name, h5));
  // id first, then position, then the rest by name
  auto rank = [](const std::string& n) { return n == "id" ? 0 : n == "position" ? 1 : 2; };
  std::stable_sort(fields.begin(), fields.end(), [&](const auto& a, const auto& b) { return rank(a.first) < rank(b.first); });
  hsize_t rows = fields.empty() ? 0 : fields[0].second.rows;
  for (const auto& fd : fields) rows = std::min(rows, fd.second.rows);
  std::filesystem::create_directories(dir);
  const std::string path = (std::filesystem::path(dir) / (std::string("snapshot_") + gname + ".csv")).string();
  std::ofstream out = open_out(path);
  out << "# " << h5 << " /snapshots/" << gname << ": time " << number(double_attr(g.get(), "time"), false) << " s, step "
      << number(double_attr(g.get(), "step"), true) << "\n";
  const char* axes[] = {"_x", "_y", "_z"};
  bool first = true;
  for (const auto& [name, d] : fields)
    for (hsize_t c = 0; c < d.comps; ++c) {
      const std::string col = d.comps == 1 ? name : d.comps <= 3 ? name + axes[c] : name + "_" + std::to_string(c);
      out << (first ? "" : ",") << header_cell(col, d.units);
      first = false;
    }
  out << "\n";
  for (hsize_t r = 0; r < rows; ++r) {
    first = true;
    for (const auto& [name, d] : fields)
      for (hsize_t c = 0; c < d.comps; ++c) {
        out << (first ? "" : ",") << number(d.v[r * d.comps + c], d.integer);
        first = false;
      }
    out << "\n";
  }
  if (!out) throw std::runtime_error("export: cannot write '" + path + "'");
  return path;
}

}  // namespace rd::io
