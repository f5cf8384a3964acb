// One output series, declared and filled by one function: the function calls Row::add(name, units, description,
// value) once per column, in order; declare() collects the columns, append() the values, so adding a column is
// one edit in one place (core/series.cpp holds every series of a run).
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include "core/io/h5_writer.hpp"

namespace rd {

class Row {
 public:
  explicit Row(bool declaring) : declaring_(declaring) {}
  void add(std::string_view name, std::string_view units, std::string_view description, double value) {
    if (declaring_) columns_.push_back({std::string(name), std::string(units), std::string(description)});
    else values_.push_back(value);
  }
  bool declaring() const { return declaring_; }
  const std::vector<io::Column>& columns() const { return columns_; }
  const std::vector<double>& values() const { return values_; }

 private:
  bool declaring_;
  std::vector<io::Column> columns_;
  std::vector<double> values_;
};

// Declares /series/<name> with the columns `fill` adds (its values are ignored).
template <class Fill> void declare_series(io::H5Writer& h5, const std::string& name, Fill&& fill) {
  Row r(true);
  fill(r);
  h5.declare_series(name, r.columns());
}
// Appends one row of /series/<name>: the values `fill` adds, in the declared order.
template <class Fill> void append_row(io::H5Writer& h5, const std::string& name, Fill&& fill) {
  Row r(false);
  fill(r);
  h5.append(name, r.values());
}
// The values `fill` adds, without a file (rows kept in memory, e.g. the settlement per pass).
template <class Fill> std::vector<double> row_values(Fill&& fill) {
  Row r(false);
  fill(r);
  return r.values();
}

}  // namespace rd
