// `rollerdem export`: a run's HDF5 series and particle snapshots as CSV, for spreadsheets and scripts that do not
// read HDF5 (core/io/README.md has the h5py recipe for each series). One file per series, DIR/<series>.csv: a header
// row "name [unit]" per column in the file's column order (the group's `columns` attribute), then one row per
// record, every number with 17 significant digits (it reads back to the same double). A snapshot: DIR/snapshot_NNNNNN.csv,
// one row per particle, a column per component ("position_x", ...), its time in a leading comment line.
#pragma once
#include <string>
#include <vector>

namespace rd::io {

// The series of a run file (/series/<name>), in name order. Throws std::runtime_error naming the file.
std::vector<std::string> series_names(const std::string& h5);
// Writes DIR/<name>.csv for each name (all series when names is empty); returns the paths written. An unknown name
// throws, listing the ones there.
std::vector<std::string> export_series_csv(const std::string& h5, const std::vector<std::string>& names, const std::string& dir);
// Writes snapshot `index` (-1: the last) of /snapshots to DIR/snapshot_NNNNNN.csv; returns the path.
std::string export_snapshot_csv(const std::string& h5, long long index, const std::string& dir);

}  // namespace rd::io
