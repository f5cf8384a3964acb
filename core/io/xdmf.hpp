// rollerdem — XDMF 3 index for the snapshots of an rd::io::H5Writer file.
#pragma once

#include <string>

namespace rd::io {

/// Reads the complete snapshots of `h5_path` (/snapshots attribute "count")
/// and writes `xdmf_path`: an XDMF 3.0 Temporal Collection with one Uniform
/// Grid per snapshot: Time = attribute "time", Polyvertex topology, Geometry
/// XY (position has 2 components) or XYZ (3), and every other dataset of the
/// snapshot as a Node-centred Attribute (1 comp: Scalar, 2/3: Vector, 6:
/// Tensor6, 9: Tensor, otherwise Matrix). Snapshots with 0 particles are left
/// out (readers reject empty HDF DataItems).
///
/// When the file has /fields (H5Writer::write_fields), a Temporal Collection
/// "fields" of point clouds at the cell centres follows, built like the
/// particles'. When the file has /contacts (H5Writer::write_contacts), a Temporal
/// Collection "contacts" follows: per contact group a Polyline topology of
/// two-node lines (dataset connectivity (n, 2) into endpoints (2n, D), the
/// geometry) and every other (n, ...) dataset as a Cell-centred Attribute.
///
/// The HDF5 path inside the XDMF is relative to the directory of `xdmf_path`
/// (just the basename when both live in the same directory), so the pair can be
/// moved together. The XDMF is written to `xdmf_path`.tmp and renamed into
/// place. The h5 file may still be open in an H5Writer of this process (call
/// flush() first); it cannot be read while another process holds it open for
/// writing (HDF5 file locking).
///
/// Throws std::runtime_error naming the file and object on any error (file
/// not readable, snapshot without "position", unsupported position shape).
void write_xdmf(const std::string& h5_path, const std::string& xdmf_path);

}  // namespace rd::io
