// Specimens as the seeds build them: gradations by seed 002 eq. 1-4, dense placement by radius expansion, and
// deposition in stages (seed 000's class-by-class recipe). The scene keys are in apps/scenes/README.md
// ("[[particles]] gradation", "[placement]"); the run calls prepare_specimen() instead of IEngine::generate()
// when a block asks for any of it.
#pragma once
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "kernels/engine.hpp"

namespace rd {

struct Scene;

// A sieve table: sizes are grain diameters (the 2D or 3D equivalent: 2 r), percentages passing by mass.
struct Gradation {
  std::vector<double> sieves;   // m, strictly decreasing
  std::vector<double> passing;  // %, non-increasing, same length
  double drop_below = 0.0;      // m: no grains below this sieve (seed 002: 0.25 mm); 0: the smallest sieve
  // true: the kept intervals' fractions p_i are divided by their sum, so the generated grains make up the whole
  // target volume; false: V_i = V p_i with p_i of the whole table, and the generated volume falls short by the
  // dropped fraction.
  bool renormalise = true;
  GenerationSpec::Within within = GenerationSpec::Within::uniform;
  // within = normal: the diameter is normal about each interval's centre with this standard deviation, as a
  // fraction of the interval's width, truncated to the interval (seed 004: 6-10 mm, mean 8 mm)
  double deviation = 0.25;
};

// One size interval between consecutive kept sieves (seed 002 eq. 1-4), smallest first.
struct GradationInterval {
  double d_lo = 0, d_hi = 0;        // m, diameters
  double p = 0;                     // eq. 1: mass fraction of the interval (renormalised when asked)
  double volume = 0;                // eq. 2: V_i = V p_i, m^3 (2D: area x thickness)
  double mean_volume = 0;           // eq. 3 as printed: (V_i,max + V_i,min) / 2, m^3
  double n_eq4 = 0;                 // eq. 4: N_i = V_i / mean_volume
  long long count = 0;              // generated until V_i is reached
  double generated_volume = 0;      // m^3
};

struct GradationPlan {
  std::vector<GradationInterval> intervals;
  double target_volume = 0;   // V, m^3
  double dropped = 0;         // mass fraction below drop_below in the table
};

// Eq. 1-4 for a target solid volume V (counts not yet generated).
GradationPlan plan_gradation(const Gradation& g, double target_volume, int dim, double thickness);
// The block's classes from the plan (radii d/2, normal law parameters); counts from eq. 4 as an estimate.
void apply_gradation(const GradationPlan& plan, const Gradation& g, GenerationSpec& block);

// % passing at each sieve: the table's (renormalised over the kept sizes when asked) and the generated one,
// with the tolerance the tests apply: max(1 % of the total mass, one grain of the interval's largest size).
struct PsdRow {
  double size = 0;                          // m
  double target = 0, generated = 0, tolerance = 0;  // %
};
std::vector<PsdRow> psd_table(const GradationPlan& plan, const Gradation& g, int dim, double thickness);

// What a [[particles]] block asks of the preparation.
struct BlockPrep {
  std::string name;      // its `name`, or "particles[k]"
  int stage = 0;         // deposition stage: stage k is placed in the space stages < k leave after settling
  bool dense = false;    // placement = "dense": radius expansion with friction off
  double fill_volume = 0;  // m^3: the target solid volume V, fill x the region's volume (2D: area x thickness)
  std::optional<Gradation> gradation;
  std::optional<GradationPlan> plan;  // filled by prepare_specimen
  int mixed_with = -1;  // a mixture's second material: the index of the block it is mixed into (same region)
  // Clump grains (`templates`, or [[particles.shape]] by size): a grain of size d = 2 r (the radius its sizes give) in
  // a shape's range [d_lo, d_hi) is a clump of Scene::templates[k] for k in its list, used in turn (grain i of the
  // block takes list[i % size]), the template scaled by d and randomly oriented; a grain in no range is a disc
  // (sphere).
  struct Shape {
    double d_lo = 0.0, d_hi = std::numeric_limits<double>::infinity();  // m
    std::vector<int> templates;
  };
  std::vector<Shape> shapes;
  // the templates of a grain of size d (m), or nullptr: a disc (sphere)
  const std::vector<int>* templates_at(double d) const {
    for (const auto& sh : shapes)
      if (d >= sh.d_lo && d < sh.d_hi) return &sh.templates;
    return nullptr;
  }
  bool clumps() const { return !shapes.empty(); }
  // [particles.breakable] (seed 000, issue 16): each grain a random convex outline (seed 000 eq. 1-3, core/clump.hpp)
  // of `corners` vertices on the circle its radius gives, centred where the generator put the disc, meshed into
  // 3 corners bonded triangles (core/grain_mesh.hpp: one linear parallel bond per shared edge)
  struct Breakable {
    int corners_lo = 5, corners_hi = 6;  // drawn per grain, uniform
    double irregularity = 0.5;           // c, |c| < 1
    double k_normal = 0, k_shear = 0;    // N/m: the bonds' stiffness per area k / (2 R_b) (Table 6)
    BondSpec bond;                       // strengths (Pa), tan phi_b, beta_m
    double area_ratio = 0;               // the mean outline's area over its circle's (what fill counts with)
  };
  std::optional<Breakable> breakable;
};

// [placement]: the radius expansion of dense blocks (PFC's way): centres at random in the block's region, radii
// scaled by initial_scale, grown back in `increments` equal factors with `cycles` steps after each, friction and
// rolling resistance off, no gravity, local damping `local_damping`, the region closed by planes; then relaxed
// until the largest overlap (pair or box plane) is below `overlap` times the smallest radius of the stage.
struct PlacementSpec {
  double initial_scale = 0.5;
  int increments = 20;
  long long cycles = 200;
  double overlap = 0.01;
  double local_damping = 0.7;
  long long max_cycles = 200000;  // relaxation steps after the growth before the placement gives up
};

struct PlacementReport {
  std::string block;
  int stage = 0;
  long long particles = 0;
  double solid_fraction = 0;  // 1 - porosity of the block's region at the end (every particle in it)
  double max_overlap = 0;     // largest overlap / smallest radius of the stage at the end
  long long cycles = 0;
  double dt = 0;  // s: the step it ran at (the scene's, halved after each instability)
};

// [tamping]: seed 004's plate compaction of every deposited layer (sec. 3.1; its triaxial specimens' cap, sec. 2.2).
// After a stage has settled, a rigid plate (a plane facing down, spanning the whole container) is set on the bed's
// top (its highest particle top) and driven up and down at `speed` for `duration`; the stroke under way when the
// time is up is completed. Without max_pressure the plate moves between that start and `stroke` below it (the
// seed's words, displacement control). With max_pressure a stroke turns back up where the plate's pressure reaches
// it (a tamper of that force) and rises `stroke` above that point before it comes down again. Then the plate is
// parked at the domain's top and the bed settles again by the deposition's criterion.
struct TampingSpec {
  double stroke = 0.015;      // m
  double speed = 0.15;        // m/s
  double duration = 1.0;      // s of strokes per layer
  double max_pressure = 0.0;  // Pa
  int material = 0;           // the plate's material (its [[contact]] pair with the grains)
};

struct TampingReport {
  int stage = 0;
  int strokes = 0;
  double top_before = 0, top_after = 0;  // m: the bed's top before the strokes and after it settled again
  double bed_height = 0;                 // m: top_before - the floor, the height the plate strains
  // Pa: each stroke's largest plate pressure (force / the container's cross-section), the least and most of them
  // over the strokes that touched the bed
  double min_peak_pressure = 0, max_peak_pressure = 0;
  // seed 004 eq. 3, I = (speed / bed_height) sqrt(m / (p d)) at p = min_peak_pressure, m and d the mean grain's
  // mass and diameter (2D: m / (p t), t the thickness): the seed's "maximum inertial number" with its "minimum
  // pressure"
  double max_inertial_number = 0;
  double porosity_before = 0;  // the bed's when the stage had settled, before the strokes (bed_porosity)
  double porosity = 0;         // the bed's after settling again
  double time = 0;      // s simulated: the strokes and the settling after them
};

struct PreparedSpecimen {
  ParticleInput particles;  // every stage's, at rest; the last stage as placed (the run deposits it)
  std::vector<PlacementReport> placements;
  std::vector<double> stage_settle_time;  // s, simulated deposition of each stage but the last (with [tamping]: every stage)
  std::vector<TampingReport> tampings;    // [tamping]: one per stage
  double wall_seconds = 0;
  // polygon grains (breakable): their hard step limit (s; +inf without them), and whether s.engine.dt was lowered to
  // it (fit_polygon_step): the run's engine is then made again
  double polygon_step_limit = std::numeric_limits<double>::infinity();
  bool step_changed = false;
  // PreparationCheckpoint: the stages read from its file (0: prepared from the first), and whether the preparation
  // stopped at its wall-clock limit (`particles` then holds the stages settled so far, at rest)
  int stages_loaded = 0, stages_done = 0;
  bool stopped = false;
};

// Checkpoints of a multi-stage preparation (core/specimen_checkpoint.cpp): after every stage that settles (and is
// tamped), the settled bed and the reports so far go to `file` (replaced each time); a preparation that finds a
// readable one of the same specimen goes on after its stage, and ends bitwise as the uninterrupted one does (with the
// build that wrote it). With stop_at_wall > 0 (a wall_seconds_now() value) the preparation stops after the first
// stage it settles past that time, its checkpoint written.
struct PreparationCheckpoint {
  std::string file;      // empty: none
  std::string specimen;  // the specimen hash the file must carry (fnv1a64 of specimen_text, as prepared specimens)
  double stop_at_wall = 0.0;
  bool quiet = false;
};

// Polygon grains' step (issue 16): their hard limit in `in`. With an automatic step, s.engine.dt becomes
// s.dt_safety x kPolygonStepFactor (core/timestep.hpp) of it where it is larger (returns true); a fixed step above
// the limit is refused naming run.dt.
bool fit_polygon_step(Scene& s, const ParticleInput& in, double& limit, bool quiet);

// Seconds of a steady clock (wall time), for the preparation's and the run's timings.
double wall_seconds_now();
// Its second half, for a known hard limit (s; +inf: no polygons), e.g. a loaded state's: a fixed run.dt above it is
// refused (SceneError), an automatic one lowered to safety x kPolygonStepFactor of it; true when dt changed.
bool apply_polygon_step(Scene& s, double limit, bool quiet);

// The contact table while depositing (and tamping): the scene's with [deposition] friction and dashpot_mode.
std::vector<ContactParams> deposition_table(const Scene& s);

// The mean grain: the diameter of the mean generated grain volume (gradation blocks; otherwise the first block's
// mean radius), the first block's density and the grain's mass (2D: x thickness).
struct MeanGrain {
  double diameter = 0, density = 0, mass = 0;  // m, kg/m^3, kg
};
MeanGrain mean_grain(const Scene& s);

// Tamps the engine's settled bed with wall `plate` (a plane facing down) by s.tamping, then settles it by the
// deposition's criterion. footprint: the container's cross-section (its horizontal axes; the plate's area);
// floor: the height of the container's bottom (m). Throws SimulationError when the bed becomes unstable.
TampingReport tamp_layer(IEngine& e, const Scene& s, int plate, const Box& footprint, double floor, int stage, bool quiet);

// The random seed of a deposition stage's generation.
std::uint64_t stage_seed(const Scene& s, int stage);
// Counts block k's gradation (its plan, into s.prep[k].plan, and its exact class counts, into s.engine.blocks[k]) as
// prepare_specimen generates it when the block's first particle has id first_id in its stage's generation.
void count_gradation(Scene& s, std::size_t k, std::uint64_t seed, long long first_id);

// count_gradation for every gradation block, stage by stage (what `rollerdem check` prints and a run generates).
void count_gradations(Scene& s);

// The preparation's stages: one more than the highest `stage` of the scene's blocks (0 without blocks).
int stage_count(const Scene& s);

// Whether the scene's blocks need prepare_specimen (a gradation, a dense block, more than one stage or [tamping]).
bool needs_preparation(const Scene& s);
// Generates, places and (stage by stage) deposits; with [tamping] every stage, the last included, is deposited and
// tamped here (the run's deposition then only settles it again). Scene.engine.dt must be set. Fills each
// BlockPrep's plan.
// Throws SimulationError with a diagnosis when a placement does not reach its overlap criterion or a stage does
// not settle. `checkpoint`: see PreparationCheckpoint.
PreparedSpecimen prepare_specimen(Scene& s, bool quiet, const PreparationCheckpoint& checkpoint = {});

// The friction servo of [deposition] target_porosity: deposits the engine's present bed again and again (in an engine
// of its own, from the engine's saved state) at frictions bisected in friction_range, each until the run's settle
// criterion holds, until bed_porosity is within the tolerance of the target. Throws SimulationError naming the
// lowest (highest) porosity reached when the target lies below (above) what the range gives, or the closest trial
// when max_trials run out.
struct FrictionTrial {
  double friction = 0, porosity = 0, settle_time = 0;  // -, -, s
};
struct FrictionSearch {
  double friction = 0, porosity = 0;
  std::vector<FrictionTrial> trials;
};
FrictionSearch find_deposition_friction(IEngine& e, const Scene& s, bool quiet);

// The planes closing the box [lo, hi], normals inward: wall 2a is the lower face along axis a, 2a + 1 the upper.
std::vector<WallSpec> box_planes(const std::array<double, 3>& lo, const std::array<double, 3>& hi, int dim, int material);

// A packing file ([[particles]] file = ..., apps/scenes/README.md): one particle per line, x y (z) r and its
// material's name, in id order, every number with 17 significant digits, so that reading it back gives the same
// doubles. Throws std::runtime_error if the file cannot be written.
void write_packing(const std::string& path, const HostSnapshot& s, const std::vector<std::string>& materials, const std::string& origin);

}  // namespace rd
