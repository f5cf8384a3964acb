// Reading a run's HDF5 output back in tests: one float64 dataset (a series column) as a vector; a string attribute.
#pragma once
#include <hdf5.h>

#include <string>
#include <vector>

namespace rd::test {

inline std::vector<double> read_series(const std::string& file, const std::string& path) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  const hid_t sp = H5Dget_space(d);
  // every element, row-major (a 2D dataset such as a snapshot's positions too)
  std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp)));
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}

// A variable-length string attribute `key` of object `obj` ("" if it cannot be read).
inline std::string read_string_attr(const std::string& file, const std::string& obj, const std::string& key) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t a = H5Aopen_by_name(f, obj.c_str(), key.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  const hid_t t = H5Aget_type(a);
  char* p = nullptr;
  std::string out;
  if (a >= 0 && H5Tis_variable_str(t) > 0 && H5Aread(a, t, &p) >= 0 && p) out = p;
  if (p) H5free_memory(p);
  H5Tclose(t);
  H5Aclose(a);
  H5Fclose(f);
  return out;
}

}  // namespace rd::test
