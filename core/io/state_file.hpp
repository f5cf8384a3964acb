// A saved engine state with the host-side values a run needs to continue from it (restarts, and the prepared
// specimens a sweep's cases start from). Binary, little-endian: the header carries the program version and git
// revision; a load refuses a file of another state layout (kStateLayout), kernel or specimen.
//
// Layout: "rollerdem-state\n", format version (int64), then length-prefixed strings program_version,
// git_revision, kernel, specimen_hash, then dim (int64), the host values (count, then name + float64 each), the
// host arrays (count, then name, length and float64 values each),
// the engine blocks (count, then name, 3 int64 extents, byte count, bytes each) and an FNV-1a 64 checksum of
// everything before it. Written to PATH.tmp and renamed, so a killed writer never leaves a partial file.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "kernels/engine.hpp"

namespace rd::io {

// The meaning of what a state holds: the engine's blocks (kernels/state_io.hpp) and the run values and arrays
// (core/restart.cpp, core/simulation.cpp). Bump it when one of them changes meaning; a build reads the states of
// any build with the same layout (a code change alone does not invalidate saved specimens and checkpoints, though
// only the build that saved one continues it bitwise). Written as the host value "state_layout".
constexpr long long kStateLayout = 4;  // 2: clump blocks (pebble body and offset, the bodies); 3: the pebbles' solid share;
                                       // 4: polygon blocks (vertex counts, vertices, angles)

struct SavedState {
  std::string program_version, git_revision, specimen_hash;
  // the layout the state is in: read from the file (0: from before layouts were versioned); written as is, 0 as
  // this build's kStateLayout
  long long layout = 0;
  std::map<std::string, double> values;  // host-side values (energy reference, deposition time, ...)
  std::map<std::string, std::vector<double>> arrays;  // host-side arrays (machine state, settlement rows, ...)
  EngineState engine;
};

void write_state_file(const std::string& path, const SavedState& s);
// Throws std::runtime_error naming the file when it is unreadable, truncated or corrupt.
SavedState read_state_file(const std::string& path);

}  // namespace rd::io
