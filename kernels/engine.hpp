// Host-facing interface of the particle engine. core/ talks to an IEngine only; the implementation
// Engine<D, Space, Features> (kernels/engine_impl.hpp) is instantiated once per (dimension, execution space,
// menu entry) by kernels/menu/ and picked at run time by make_engine().
//
// Nothing here exposes Kokkos types, so core/ and apps/ do not need to be compiled by a device compiler.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "kernels/contact/params.hpp"
#include "kernels/menu/features.hpp"

namespace rd {

struct MachineParams;  // kernels/machine.hpp
struct MachineState;

constexpr int kMaxSizeClasses = 16;
constexpr int kMaxWalls = 16;
constexpr int kMaxBodyVertices = 8;
constexpr int kMaxBoxes = 16;
constexpr int kMaxPolygonVertices = 8;  // a polygon particle's vertices (2D)

struct WallSpec {
  // Rigid bodies driven from the host each step (set_wall_state) by a roller machine, centre at `point`:
  // drum: a disc (2D) or a cylinder with its axis along y (3D, flat end caps at +-half_width);
  // polygon: a convex polygon (vertices in the body frame, counter-clockwise in the (x, vertical) plane)
  // with corners rounded by `radius` (the shape is the polygon grown by `radius`), extruded along y over
  // +-half_width in 3D; turned by `angle` about the axis (z in 2D, y in 3D).
  enum class Type : int { plane = 0, segment = 1, drum = 2, polygon = 3 };
  Type type = Type::plane;
  std::array<double, 3> point{};     // plane: a point on it; segment: first end (m)
  std::array<double, 3> normal{};    // plane: unit normal pointing to the particles' side
  std::array<double, 3> point2{};    // segment: second end (m)
  std::array<double, 3> velocity{};  // prescribed velocity (m/s); position(t) = point + velocity t
  std::array<double, 3> omega{};     // drum: angular velocity (rad/s), z in 2D, y in 3D
  double radius = 0.0, half_width = 0.0;  // drum radius / polygon rounding radius, 3D half-width (m)
  int nvert = 0;                            // polygon
  std::array<double, 2 * kMaxBodyVertices> vert{};  // polygon vertices (u, w) in the body frame (m)
  double angle = 0.0;                       // rad, about the axis
  int material = 0;
};

// An axis-aligned box (m) for measurements; in 2D the third components are ignored.
struct Box {
  std::array<double, 3> lo{}, hi{};
};
// A regular grid of cells over a box (fields: cells[2] ignored in 2D), row-major with x fastest.
struct FieldGrid {
  std::array<double, 3> lo{}, hi{};
  std::array<int, 3> cells{1, 1, 1};
  long long count(int dim) const { return static_cast<long long>(cells[0]) * cells[1] * (dim == 3 ? cells[2] : 1); }
};
// Per cell: particles whose centre lies inside, their mean displacement since set_reference() (m) and mean
// velocity (m/s), n x D each (0 in empty cells).
struct GridFields {
  std::vector<double> count, displacement, velocity;
};

// A measurement circle (2D) or sphere (3D), PFC style.
struct Region {
  std::array<double, 3> centre{};
  double radius = 0.0;  // m
};
struct RegionStats {
  double porosity = 1.0;       // 1 - (exact particle area / volume inside) / region area / volume
  double porosity_pebbles = 1.0;  // the same with each pebble's whole disc (sphere): a clump's overlaps twice
  long long particles = 0;     // particles whose centre lies inside
  double coordination = 0.0;   // mean number of particle contacts of those particles
  std::array<double, 3> velocity{};  // their mean velocity (m/s)
  // average stress from the contacts whose contact point lies inside (Pa, compression positive): sigma = (1/V)
  // sum f (x) l, for particle pairs f the force on the partner and l the branch owner -> partner, for contacts with
  // walls (the drum, plates, the box) f the force on the wall and l the branch particle centre -> contact point; V
  // the region's volume (2D: area x thickness). Row-major 3 x 3; in 2D only xx, xy, yx, yy are set.
  std::array<double, 9> stress{};
};

struct BoxStats {
  long long count = 0;                   // particles whose reference position lies in the box
  std::array<double, 3> displacement{};  // their mean displacement since set_reference() (m)
  double top = 0.0;                      // highest particle top (centre + radius, last axis) among them now (m)
};

// One block of generated particles: random radii on a jittered lattice inside [lo, hi], never overlapping, or
// (random_positions) at uniformly random centres, overlapping, for the dense placement (core/specimen.hpp).
struct GenerationSpec {
  int material = 0;
  std::array<double, 3> lo{}, hi{};
  long long count = 0;
  // size classes by number: radius uniform in [class_lo[c], class_hi[c]] with cumulative number fraction cum[c]
  int nclasses = 1;
  std::array<double, kMaxSizeClasses> class_lo{}, class_hi{}, cum{};
  // exact_counts (a gradation, core/specimen.hpp): class c holds exactly class_count[c] particles, the classes
  // one after the other in id order, instead of each particle's class drawn by the number fractions.
  bool exact_counts = false;
  std::array<long long, kMaxSizeClasses> class_count{};
  // Radius law inside a class: uniform, or normal with mean class_mean[c] and deviation class_sd[c] (m of
  // radius) truncated to the class.
  enum class Within : int { uniform = 0, normal = 1 };
  Within within = Within::uniform;
  std::array<double, kMaxSizeClasses> class_mean{}, class_sd{};
  bool random_positions = false;
  double gap = 0.05;               // lattice spacing = 2 r_max (1 + gap)
  double random_velocity = 0.0;    // amplitude of a uniform random initial velocity per component (m/s)
  double rmax() const;
  double rmin() const;
  long long capacity(int dim) const;  // lattice sites available in the region
};

struct EngineConfig {
  int dim = 2;
  double thickness = 1.0;  // 2D out-of-plane thickness (m)
  std::array<double, 3> gravity{};
  std::array<double, 3> domain_lo{}, domain_hi{};
  double dt = 1e-5;
  double skin = 1e-3;          // Verlet skin (m)
  int resort_every = 20;       // spatial re-sort every N list rebuilds (0 = never)
  int check_max = 50;          // the displacement check's longest interval in steps (1: every step)
  double local_damping = 0.0;  // PFC local damping alpha, particles only
  bool track_energy = true;
  bool rotation_locked = false;  // every particle's rotation locked (seed 004)
  int nmat = 1;
  std::vector<ContactParams> table;  // nmat x nmat, symmetric
  std::vector<double> density;       // kg/m^3 per material
  std::vector<WallSpec> walls;
  std::vector<GenerationSpec> blocks;
  std::uint64_t seed = 1;
  std::string kernel = "auto";  // a menu entry name, or "auto"
  std::string space = "default";
  // Evaluate only the walls near each particle (kernels/wall_contacts.hpp); false tests every particle against
  // every wall each step, with the same results (a diagnostic of the near-wall mask).
  bool wall_culling = true;
  // Run the machine's step in a one-thread kernel on its own copy, as a device does, on a host space too (a
  // diagnostic: tests/test_body.cpp, test_determinism.cpp and test_restart.cpp find the same bits both ways).
  bool machine_kernel = false;
  // Read each displacement check a step late, with the step's one copy back (the machine's), as a device does, on
  // a host space too (a diagnostic: tests/test_body.cpp and test_determinism.cpp find the same bits both ways).
  bool deferred_check = false;
};

// Rigid bodies (clumps) of several particles, its pebbles: host arrays, row-major, one row per body. The body
// frame is the principal frame: `inertia` holds the principal moments (2D: inertia[0] about the out-of-plane axis),
// `q` the orientation, body to world (3D: unit quaternion w, x, y, z; 2D: q[0] the angle in rad, the rest unused).
// The pebbles' offsets in the body frame follow from their positions and the pose given.
struct BodyInput {
  std::vector<double> x, v;  // nb*D: centre of mass (m), its velocity (m/s)
  std::vector<double> q;     // nb*4
  std::vector<double> w;     // nb*R: angular velocity in the world frame (rad/s)
  std::vector<double> mass;  // nb (kg)
  std::vector<double> inertia;  // nb*3: principal moments (kg m^2; 2D: x thickness, like the discs')
  long long count() const { return static_cast<long long>(mass.size()); }
};

// A linear parallel bond (kernels/contact/parallel_bond.hpp) between particles id_i and id_j (their input rows), made
// at set-up with zero force in the geometry given: its centre `point` (m) and unit normal `normal` (i -> j) follow
// the two particles from then on (the engine keeps them in each one's body frame). 2D, between polygons or discs.
enum BondState : int { kBondIntact = 0, kBondTension = 1, kBondShear = 2 };  // a bond's state; how it broke
struct BondSpec {
  long long id_i = -1, id_j = -1;
  double point[3] = {0, 0, 0}, normal[3] = {0, 0, 0};
  double half_width = 0.0;         // R_b (m): A = 2 R_b t, I = (2/3) R_b^3 t
  double kn = 0.0, ks = 0.0;       // stiffness per unit area (Pa/m)
  double tensile = 0.0;            // sigma_c (Pa)
  double cohesion = 0.0;           // c (Pa): the shear strength at zero normal stress
  double tan_phi = 0.0;            // tan of the friction angle of the shear strength
  double beta_m = 1.0;             // moment-contribution factor of the tensile stress
};

// Explicit particles (tests, restarts): host arrays, row-major.
struct ParticleInput {
  std::vector<double> x, v, w;  // n*D, n*D, n*R
  std::vector<double> radius;
  std::vector<int> material;
  std::vector<unsigned> flags;  // bit 0 fixed (translation prescribed), bit 1 rotation locked
  // clumps: body[i] the body particle i is a pebble of (-1: a free particle; empty: no clumps); a pebble's
  // velocity, angular velocity and flags come from its body (bodies are free: neither fixed nor locked)
  std::vector<long long> body;
  BodyInput bodies;
  // polygon particles (2D; empty: none): nvert[i] vertices of particle i (0: a disc, else 3 to kMaxPolygonVertices),
  // counter-clockwise in its body frame about its centroid, the centre x, at vertices[i * 2 * kMaxPolygonVertices
  // ...] (m); angle[i] its orientation (rad, empty: 0). The engine derives a polygon's radius (its bounding circle
  // about the centroid, the neighbour search's), mass and inertia from them (radius[i] is not read).
  std::vector<int> nvert;
  std::vector<double> vertices, angle;
  // bonds (2D; empty: none), at most kMaxBondsPerParticle per particle
  std::vector<BondSpec> bonds;
};
constexpr int kMaxBondsPerParticle = 8;
constexpr unsigned kFlagFixed = 1u, kFlagNoRotation = 2u, kFlagPebble = 4u;

// The engine's complete state between two steps, as named raw blocks (restarts, sweeps): a load into an engine
// of the same build, kernel and configuration continues bitwise identically to the run that saved it
// (particle order, neighbour list, contact and wall histories, list reference positions, energy accumulators).
struct StateBlock {
  std::array<long long, 3> extents{};  // of the array (0 for scalars)
  std::vector<unsigned char> bytes;
};
struct EngineState {
  std::string kernel;
  int dim = 0;
  std::vector<std::pair<std::string, StateBlock>> blocks;  // in a fixed order
};

struct EnergyReport {
  double kinetic_translation = 0, kinetic_rotation = 0;  // J
  double elastic = 0;            // stored in contact springs (normal, shear, rolling), J
  double gravity_potential = 0;  // -sum m g.x, J
  double diss_normal = 0, diss_shear = 0, diss_friction = 0, diss_rolling = 0, diss_local = 0;  // cumulative, J
  double diss_bond = 0;          // strain energy the bonds held when they broke, cumulative, J
  double wall_work = 0;          // cumulative work of moving walls on the particles, J
  double kinetic() const { return kinetic_translation + kinetic_rotation; }
  double dissipated() const { return diss_normal + diss_shear + diss_friction + diss_rolling + diss_local + diss_bond; }
};

// The bodies (clumps) by body index: pose, velocities, mass properties.
struct BodySnapshot {
  long long n = 0;
  int dim = 2;
  std::vector<double> x, v;  // n*D
  std::vector<double> q;     // n*4 (2D: angle, 0, 0, 0)
  std::vector<double> w;     // n*R, world frame
  std::vector<double> mass, inertia;  // n, n*3 (principal)
  std::vector<long long> pebbles;     // n: pebble count
};

struct HostSnapshot {  // ordered by particle id
  int n = 0, dim = 2;
  std::vector<long long> id;
  std::vector<long long> body;  // empty without clumps, else the body of each particle (-1: free)
  std::vector<double> x, v, w, radius, mass;
  std::vector<double> displacement;  // n*D: x minus the set_reference() position (0 before any reference), m
  std::vector<int> material;
  // polygon particles (empty without them): orientation (rad), vertex count (0: a disc) and world vertices
  // (n * 2 * kMaxPolygonVertices, m; the unused slots 0)
  std::vector<double> angle, vertices;
  std::vector<int> nvert;
  // at the last force evaluation (zero before the first): the resultant of the particle's contact forces from
  // other particles and from walls (n*D, N: no gravity, no damping), its contacts with particles (coordination;
  // a bonded pair while its bond or contact carries force) and those plus its wall contacts (contact_count)
  std::vector<double> contact_force;
  std::vector<int> coordination, contact_count;
};

// The bonds by bond index (their input order): centre (m) and normal now, or where and when they broke.
struct BondSnapshot {
  long long n = 0;
  int dim = 2;
  double time = 0.0;                  // s, of the snapshot
  std::vector<long long> id_i, id_j;
  std::vector<double> point, normal;  // n*D: the bond's centre (m) and unit normal i -> j; frozen when it broke
  std::vector<double> normal_force;   // n: on i, tension positive (N)
  std::vector<double> shear_force;    // n*D: on i (N)
  std::vector<double> moment;         // n*R: on i (N m)
  std::vector<int> state;             // n: BondState (0 intact, 1 broke in tension, 2 in shear)
  std::vector<double> broke_at;       // n: time it broke (s), -1 while intact
  std::vector<BondSpec> spec;         // n: as set up (ids, the initial centre and normal, R_b, stiffness, strengths)
};

// The particle-particle contacts in force at the last force evaluation (force chains), row-major.
struct ContactSnapshot {
  long long n = 0;
  int dim = 2;
  std::vector<long long> id_i, id_j;  // the pair's particle ids
  std::vector<double> endpoints;      // 2n*D: row 2k the centre of i, row 2k+1 that of j (m)
  std::vector<long long> connectivity;  // 2n: 2k, 2k+1 (the line cells of ParaView's force chains)
  std::vector<double> point;          // n*D: contact point, at the middle of the overlap (m)
  std::vector<double> force;          // n*D: force of i on j (N)
  std::vector<double> normal_force;   // n: its component along the branch i -> j, compression positive (N)
};

// The Verlet pair list: each listed pair once, as particle ids (owner, partner), with every particle's position
// at the list's last build (id order, n*D) and the skin it was built with.
struct NeighborList {
  int dim = 2;
  double skin = 0.0;  // m
  std::vector<long long> id_i, id_j;
  std::vector<double> x_build;
};

struct Diagnosis {
  bool ok = true;
  long long non_finite = 0, outside = 0;
  double max_speed = 0.0;
  long long worst_id = -1;  // a particle outside the domain or non-finite
};

struct PhaseTimes { double neighbor = 0, pair = 0, gather = 0, integrate = 0; };

// One per-particle array as the engine holds it (zero-copy readers: the Python module): rows in the engine's
// present order (a re-sort reorders them: the "id" array says which particle each row is), `cols` values per row,
// row-major. `keep` holds the allocation, so the memory outlives a later re-allocation (the data then goes stale,
// it is never freed under a reader). On a device space `host` is false and `data` a device address: copy instead.
struct ParticleArray {
  const void* data = nullptr;
  long long rows = 0;
  int cols = 1;
  char kind = 'd';  // 'd' double, 'i' int, 'u' unsigned, 'q' long long
  bool host = false;
  std::shared_ptr<void> keep;
};

// Results the host waited for from the execution space, and parameters it sent (walls): on a device each is a copy
// and a synchronisation, on a host space only the synchronisation. Counted since the engine was made.
struct HostTraffic {
  long long round_trips = 0, bytes = 0;
  void add(long long b) {
    ++round_trips;
    bytes += b;
  }
};

struct NeighborStats {
  long long pairs = 0, rebuilds = 0;
  // displacement checks; those that found a particle past half the skin after a longer interval (read a step late: any)
  long long checks = 0, dangerous = 0;
  double cell_size = 0, large_threshold = 0;
  long long large_particles = 0;
};

class IEngine {
 public:
  virtual ~IEngine() = default;
  virtual void generate() = 0;                            // particles from config().blocks
  virtual void set_particles(const ParticleInput& in) = 0;
  virtual void run(long long steps) = 0;  // steps x (step_begin, step_forces, step_end)
  // One velocity-Verlet step in three parts, so that a machine can be integrated in lockstep:
  // step_begin: first half-kick, drift, list rebuild if needed, time += dt; step_forces: all forces at the
  // new positions; step_end: second half-kick.
  virtual void step_begin() = 0;
  virtual void step_forces() = 0;
  virtual void step_end() = 0;
  // A machine-driven wall: its position, velocity and angular velocity now (the position then advances
  // with the velocity until the next call).
  // The angle (drum, polygon: rad about the axis) then advances with the axis component of omega.
  virtual void set_wall_state(int wall, const std::array<double, 3>& pos, const std::array<double, 3>& vel,
                              const std::array<double, 3>& omega, double angle = 0.0) = 0;
  // The roller machine (kernels/machine.hpp; one case today: docs/architecture.md, "The machine per case"). Its
  // step runs where the particles are, on its own copy on a device: machine_set gives that copy the host's (after
  // placement, a set-down or a restart); machine_pre, between step_begin and step_forces, advances the first half
  // (x, vx, pass: the schedule now) and poses the machine's wall p.wall, on both copies, with no copy between
  // them; machine_post, after step_forces, sums the wall's load where it was computed, finishes the step (exc: the
  // excitation now, N; vibrating: it is on) and copies the state back to s: a machine step's one host round trip.
  virtual void machine_set(const MachineParams& p, const MachineState& s) = 0;
  virtual void machine_pre(const MachineParams& p, MachineState& s, double x, double vx, int pass) = 0;
  virtual void machine_post(const MachineParams& p, MachineState& s, double exc, bool vibrating) = 0;
  // Largest overlap of any particle with the wall at its present state (m; <= 0: no contact).
  virtual double wall_max_overlap(int wall) = 0;
  // Measurement reference: the present positions; box_stats() selects particles by these.
  virtual void set_reference() = 0;
  // at most kMaxBoxes; particles selected by their reference position (set_reference() must have been called;
  // else std::logic_error), or by their present one (select_now)
  virtual std::vector<BoxStats> box_stats(const std::vector<Box>& boxes, bool select_now = false) = 0;
  // Porosity of horizontal layers: for each box, the particles whose centre lies inside its horizontal extent,
  // with the exact part of each that lies between the box's bottom and top (particles crossing them are split
  // by area / volume), over the box's area (2D) or volume. At most kMaxBoxes. A clump's pebbles count their
  // share of its solid, or with pebble_sum their whole discs (spheres), a clump's overlaps counted twice.
  virtual std::vector<double> layer_porosity(const std::vector<Box>& boxes, bool pebble_sum = false) = 0;
  // Measurement circles / spheres at the last force evaluation (contacts: none before the first); at most
  // kMaxBoxes per call. Like every measurement below, a pure read: it evaluates no forces.
  virtual std::vector<RegionStats> region_stats(const std::vector<Region>& regions) = 0;
  virtual GridFields grid_fields(const FieldGrid& grid) = 0;  // displacement 0 before any set_reference()
  // Force (0-2) and torque about the wall point (3-5) of the particles on one wall at the last force
  // evaluation; needs set_record_wall_forces(true).
  virtual std::array<double, 6> wall_load(int wall) = 0;
  // Energy stored in the wall's contacts at the last force evaluation, J (0 without energy tracking).
  virtual double wall_stored_energy(int wall) = 0;
  // Lowest height (last axis) of wall w's centre above horizontal position x (3D: lateral centre y) at which the
  // wall touches no particle; -inf when no particle lies under it. Round walls (drums); others throw.
  virtual double rest_height(int wall, double x, double y) = 0;
  virtual double time() const = 0;
  virtual long long steps_done() const = 0;
  virtual long long num_particles() const = 0;
  virtual EnergyReport energies() = 0;
  virtual double kinetic_energy() = 0;
  virtual long long count_contacts() = 0;
  virtual std::vector<double> wall_forces() = 0;  // force of the particles on each wall (nwalls x 3), last step
  virtual std::vector<long long> wall_contact_counts() = 0;  // particles touching each wall at the last force evaluation
  virtual void set_record_wall_forces(bool on) = 0;
  virtual HostSnapshot snapshot() = 0;
  virtual BodySnapshot bodies() = 0;  // empty without clumps
  virtual BondSnapshot bond_snapshot() = 0;  // empty without bonds
  // The polygon particles' hard step limit (s; +inf without them): set_particles refuses a dt above it, and a scene
  // with an automatic step takes its safety factor of it (core/simulation.cpp)
  virtual double polygon_step_limit() = 0;
  virtual long long num_bodies() const = 0;
  virtual EngineState save_state() = 0;
  // Throws std::runtime_error if the state is from another kernel or dimension or lacks a block.
  virtual void load_state(const EngineState& s) = 0;
  virtual ContactSnapshot contacts() = 0;
  virtual std::uint64_t state_hash() = 0;         // order-independent hash of x, v, w bits
  virtual Diagnosis diagnose() = 0;
  virtual void set_gravity(const std::array<double, 3>& g) = 0;
  virtual void set_local_damping(double alpha) = 0;
  // Replaces the contact parameters (nmat x nmat, as EngineConfig::table; e.g. a preparation friction). The
  // kernel stays the one chosen for config().table, so the new table must need no more features.
  virtual void set_contact_table(const std::vector<ContactParams>& table) = 0;
  virtual void set_wall_velocity(int wall, const std::array<double, 3>& v) = 0;
  virtual void set_velocity_all(const std::array<double, 3>& v) = 0;  // every particle's velocity (m/s)
  // Between steps, by particle id: what = "v" (velocity, D values per id, m/s), "w" (angular velocity, R values
  // per id, rad/s) or "flags" (one value per id: kFlagFixed | kFlagNoRotation). A clump's pebble moves with its
  // body and refuses all three. Throws std::runtime_error (naming the id) on an unknown id or a pebble.
  virtual void set_particle_values(const std::string& what, const std::vector<long long>& ids, const std::vector<double>& values) = 0;
  // The per-particle array `name` (one of Particles::for_each_array's names); throws std::runtime_error otherwise.
  virtual ParticleArray particle_array(const std::string& name) = 0;
  virtual std::array<double, 3> wall_position(int wall) const = 0;
  // Wall `wall` as it is now: its spec with the point (and a segment's second end) moved, the angle turned and
  // the velocities as last set (drawing: core/run_output.cpp).
  virtual WallSpec wall_now(int wall) const = 0;
  virtual void force_rebuild(bool resort) = 0;  // a pair-list build now (with a spatial re-sort); results unchanged
  // Dense placement (radius expansion): every particle that is not fixed gets radius *= factor (factor <= 1 after
  // the set-up keeps the grid valid: its cells were sized for the set-up radii); masses, inertias and the time
  // step stay those of the set-up radii. The pair list is rebuilt and the forces evaluated anew.
  virtual void scale_radii(double factor) = 0;
  // Dense placement beside fixed particles: every free particle overlapping a fixed one gets a new random centre in
  // its region (regions[b] holds the free particles with ids below id_end[b] and not below id_end[b - 1]); a new
  // `round` draws anew. Returns how many were moved.
  virtual long long redraw_blocked(const std::vector<Box>& regions, const std::vector<long long>& id_end, std::uint64_t seed, int round) = 0;
  // Largest overlap of a particle that is not fixed with another particle or a wall at the present state (m; <= 0:
  // no contact; -inf without pairs or walls). Fixed particles against each other or a wall are left out.
  virtual double max_free_overlap() = 0;
  virtual NeighborList neighbor_list() = 0;
  virtual NeighborStats neighbor_stats() const = 0;
  virtual HostTraffic host_traffic() const = 0;
  virtual PhaseTimes phase_times() const = 0;
  virtual void set_profiling(bool on) = 0;  // fence and time each phase
  virtual std::string kernel_name() const = 0;
  virtual std::string space_name() const = 0;
  virtual const EngineConfig& config() const = 0;
};

// Chooses the smallest menu entry that fits `needs` (or cfg.kernel when it names one) and the execution space
// (cfg.space: "default", "serial", "openmp", "cuda", "hip"). Throws std::runtime_error on unknown names.
std::unique_ptr<IEngine> make_engine(const EngineConfig& cfg, const FeatureNeeds& needs);
// The menu entry make_engine() would pick, without building an engine.
std::string choose_kernel(const EngineConfig& cfg, const FeatureNeeds& needs);
std::vector<std::string> kernel_menu();
std::vector<std::string> available_spaces();
std::vector<std::string> kokkos_space_names();  // every name Kokkos has, built here or not
int device_count();  // GPUs the build's device space (CUDA or HIP) sees; 0 without one
FeatureNeeds needs_of(const EngineConfig& cfg);  // from the contact table and particle flags
// The table entry a kernel without a pair table uses for every contact: the first one that can be read.
int representative_entry(const EngineConfig& cfg);
// Generation until a volume is reached (a gradation interval, seed 002 eq. 2): the number N of particles of class
// c of block g, the first with id first_id, whose summed volume (2D: pi r^2 thickness) comes closest to target
// (m^3); the radii are the ones generate() gives those ids. `volume` receives their summed volume.
// factors (clump grains): candidate k's volume is the disc's (sphere's) times factors[(phase + k) % size], the solid of
// the template it becomes over the disc's; empty: 1.
long long count_to_volume(const GenerationSpec& g, int c, long long first_id, std::uint64_t seed, int dim, double thickness, double target,
                          double& volume, const std::vector<double>& factors = {}, long long phase = 0);

}  // namespace rd
