// Internal to the specimen's preparation (core/specimen.cpp, core/specimen_append.cpp, core/tamping.cpp).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/clump.hpp"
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
// The plate's area with [tamping]: the horizontal extent of every block's region (the container's cross-section).
Box tamping_footprint(const Scene& s);
// The container's bottom: the highest plane facing up, or the domain's bottom.
double container_floor(const EngineConfig& ec);

}  // namespace rd::specimen_detail
