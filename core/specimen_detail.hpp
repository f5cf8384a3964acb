// Internal to the specimen's preparation (core/specimen.cpp, core/specimen_append.cpp, core/specimen_placement.cpp,
// core/specimen_checkpoint.cpp, core/tamping.cpp).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/clump.hpp"
#include "core/io/state_file.hpp"
#include "core/scene.hpp"
#include "core/specimen.hpp"
#include "kernels/engine.hpp"

namespace rd::specimen_detail {

// Appends particles [begin, end) (id order; end < 0: all) of a snapshot to `in`, at rest, with the given flags, as
// free particles.
void append(ParticleInput& in, const HostSnapshot& s, int dim, unsigned flags, long long begin = 0, long long end = -1);
// Appends the engine's particles (id order) at rest with the given flags, and its clumps as bodies at rest in their
// present poses; polygon particles in their present poses, with their intact bonds made again at zero force in the
// present geometry (a settled stage's bonds carry its weight: that strain is not kept), broken ones left out.
void append(ParticleInput& in, IEngine& e, int dim, unsigned flags);
// Appends the particles of `from` whose `drop` is 0, in order, with their polygon arrays and the bonds between kept
// particles (renumbered); no clumps.
void keep_particles(ParticleInput& to, const ParticleInput& from, const std::vector<char>& drop, int dim);
// Discs appended beside polygon grains get the polygon arrays' empty entries (ParticleInput: nvert 0 for a disc).
void pad_shapes(ParticleInput& in);
// Appends a clump of template t at size d centred (centre of mass) at X, at rest, turned at random by (seed, id): 2D
// by an angle uniform in [0, 2 pi), 3D by a uniform random unit quaternion (Shoemake 1992).
void append_clump(ParticleInput& in, const ClumpTemplate& t, const double* X, double d, int material, const EngineConfig& ec, std::uint64_t seed,
                  long long id);
// Settles the engine's bed as the run's deposition does (Simulation::advance_to): settle checks at step multiples of
// deposition.check_interval, from min_time on, until the mean kinetic energy per particle is below ke_per_particle.
// Throws SimulationError naming `what` when it becomes unstable or has not settled within max_time.
void settle(IEngine& e, const Scene& s, const std::string& what, bool quiet);
// The volume of a block's region (2D: area x thickness).
double region_volume(const GenerationSpec& g, int dim, double thickness);
// The planes closing a block's region, appended to walls (SceneError naming the block beyond kMaxWalls).
void add_box_walls(std::vector<WallSpec>& walls, const GenerationSpec& g, int dim, const std::string& block);

// A stage's dense placement (placement = "dense", core/specimen_placement.cpp): the engine holding the placed
// particles, the largest overlap reached (of the smallest radius), the relaxation steps after the growth, and the
// step it ran at (the scene's, halved after each instability).
struct DensePlacement {
  std::unique_ptr<IEngine> engine;
  double overlap = 0.0, dt = 0.0;
  long long cycles = 0;
};
// Places `placed` (the earlier stages' grains, fixed, then the stage's generated ones from index n_old) in the stage's
// generation gen (blocks `members` of s.prep): the radii grow from placement.initial_scale with friction and gravity
// off, then relax until the largest overlap is below placement.overlap; a placement that goes non-finite starts
// again at half the step, up to three times. Throws SimulationError with the lowest porosity that does relax when it
// does not within placement.max_cycles.
DensePlacement place_dense(const Scene& s, const EngineConfig& gen, const std::vector<std::size_t>& members, const ParticleInput& placed, long long n_old,
                           std::uint64_t seed, int stage, bool quiet);

// Preparation checkpoints (core/specimen_checkpoint.cpp). A file's SavedState is one when is_preparation_checkpoint.
bool is_preparation_checkpoint(const io::SavedState& st);
// Writes ck.file after stage `stage` settled in engine settled_stage (its deposition engine), with out's reports and
// step and the preparation's wall seconds so far.
void write_stage_checkpoint(const PreparationCheckpoint& ck, const Scene& s, int stage, const PreparedSpecimen& out, IEngine& settled_stage,
                            double wall_seconds);
// Reads ck.file when it is there and holds this specimen: restores s.engine.dt and out's reports, the stage's
// engine state into `state` and the wall seconds spent; returns the stage it was written after, or -1 (no file, or
// not this specimen's or layout's: a note says so). Throws SimulationError on values out of range.
int read_stage_checkpoint(const PreparationCheckpoint& ck, Scene& s, int nstages, PreparedSpecimen& out, EngineState& state, double& wall_seconds);

// The plate's area with [tamping]: the horizontal extent of every block's region (the container's cross-section).
Box tamping_footprint(const Scene& s);
// The container's bottom: the highest plane facing up, or the domain's bottom.
double container_floor(const EngineConfig& ec);

}  // namespace rd::specimen_detail
