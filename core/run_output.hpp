// A run's output file: the HDF5 file with its metadata and series (core/series.hpp fills the rows), snapshots
// of particles, grid fields and contacts, and the XDMF written beside it at the end (layout: core/io/README.md).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "core/io/h5_writer.hpp"
#include "core/scene.hpp"
#include "core/timestep.hpp"
#include "kernels/engine.hpp"

namespace rd {

class RunOutput {
 public:
  // Creates out_dir/<scene output file> with /meta and declares the series every run has (energy, walls,
  // layers, regions as the scene asks). keep_existing (a resumed run): if that file exists it is left alone and
  // the output goes to <stem>.resumed-N.h5 (N = 1, 2, ...: the first free), so that the records before the
  // checkpoint are not lost.
  RunOutput(const Scene& scene, const std::string& out_dir, IEngine& e, const TimestepReport& ts, bool keep_existing = false);
  io::H5Writer& h5() { return *h5_; }
  // Particles, and the scene's grid fields and contact network, at the engine's present state; flushed.
  void snapshot(IEngine& e, const Scene& scene);
  // Appends to /series/cracks the bonds that broke since the last call (a run with bonds; snapshot() calls it: it
  // copies every bond to the host).
  void record_cracks(IEngine& e);
  // Closes the file with its status and wall time and writes the XDMF beside it.
  void close(const std::string& status, double wall_seconds);
  const std::string& h5_path() const { return h5_path_; }
  const std::string& xdmf_path() const { return xdmf_path_; }
  int nwall() const { return nwall_; }
  int dim() const { return dim_; }

 private:
  std::unique_ptr<io::H5Writer> h5_;
  std::string h5_path_, xdmf_path_;
  int nwall_ = 0, dim_ = 2;
  std::vector<char> crack_written_;  // per bond: in /series/cracks already (empty: no bonds)
};

}  // namespace rd
