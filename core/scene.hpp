// The scene model: a TOML scene file, validated completely before a run starts.
//
// Every key, its unit and its allowed range is listed in apps/scenes/README.md. Unknown keys, missing keys,
// wrong types and out-of-range values raise SceneError naming the file, the line, the key, the value and
// the allowed range.
#pragma once
#include <stdexcept>
#include <string>
#include <vector>

#include <array>
#include <cstdint>
#include <optional>

#include "core/calibration.hpp"
#include "core/clump.hpp"
#include "core/roller.hpp"
#include "core/specimen.hpp"
#include "kernels/engine.hpp"

namespace rd {

class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DepositionSpec {
  bool enabled = false;
  double max_time = 5.0;          // s: the run is refused to go on if the bed has not settled by then
  double min_time = 0.0;          // s
  double ke_per_particle = 1e-6;  // J: settled when the mean kinetic energy falls below
  double local_damping = 0.0;     // alpha during deposition
  double check_interval = 0.01;   // s
  // Sliding friction of every contact pair while depositing (the PFC / YADE way to reach a target porosity:
  // less friction packs denser); the scene's friction is restored when deposition ends. Unset: unchanged.
  std::optional<double> friction;
  // PFC dashpot mode (0-3) of every pair while depositing; mode 2 drops the shear dashpot of sliding contacts,
  // whose uncapped viscous force (2 beta_s sqrt(m_c k_s) v_t, several particle weights at 1 cm/s) otherwise
  // makes a bed creep for seconds instead of settling. Unset: unchanged.
  std::optional<int> dashpot_mode;
  // Preparation to a target porosity (the friction servo PFC users run): the deposition is repeated from the same
  // bed at frictions found by bisection in friction_range until the settled porosity (bed_porosity, the one the run
  // prints) is within porosity_tolerance of target_porosity; that friction is then the deposition's
  // (core/specimen.hpp, find_deposition_friction).
  std::optional<double> target_porosity;
  double porosity_tolerance = 0.005;
  std::array<double, 2> friction_range{0.0, 1.0};
  int max_trials = 12;
};

// [settlement]: mean displacement of horizontal layers of particles, selected by their position when the
// roller is placed (seed 004 Table 3 and Fig. 6; seed 000's settlement), recorded at the end of every pass.
struct SettlementSpec {
  std::array<double, 2> x{}, y{};  // m: the region along the lane (and across it, 3D)
  std::vector<double> depths;      // m below the bed's top in the region; 0 is the surface layer
  double thickness = 0.0;          // m: layer thickness (the surface layer spans [top - thickness, top])
};

// [[measure]]: measurement circles (2D) / spheres (3D), one or a row of equally spaced ones.
struct MeasureSpec {
  std::string name;
  std::vector<Region> regions;
  // Void ratios of the loosest and densest packing (seed 004: 0.853 and 0.632) for the relative density
  // D_r = (e_max - e) / (e_max - e_min), e = n / (1 - n) with n the 3D porosity; 0: not recorded.
  double e_max = 0.0, e_min = 0.0;
};

// [layers]: porosity of equal horizontal bands between a bottom and the moving top surface (seed 000's upper and
// lower half; seed 001's upper / middle / bottom layers), recorded with every series row into /series/layers.
struct LayersSpec {
  std::array<double, 2> x{}, y{};  // m: region (y in 3D)
  int bands = 2;
  double bottom = 0.0;        // m
  double column_width = 0.0;  // m: the top is the mean over columns of this width of their highest particle top
};

// A wall that oscillates about its place during the run phase (a tamping plate; the peers' wiggle):
// position(t) = p0 + amplitude sin(2 pi frequency (t - t0) + phase) direction, t0 the start of the run phase.
// LAMMPS's fix wall/gran wiggle, lo + A (1 - cos(omega t)), is phase = -pi/2 with the wall starting at lo.
struct WallMotion {
  int wall = 0;
  double amplitude = 0.0, frequency = 0.0, phase = 0.0;  // m, Hz, rad
  std::array<double, 3> direction{};        // unit vector
  bool at_bed_top = false;  // a plane starting (at t0) at the bed's highest particle top (last axis)
};

struct Scene {
  std::string path, text, name;
  EngineConfig engine;
  // Explicit particles ([[particles]] file = ... or positions = ...; every block of the scene then has them): the
  // blocks' particles in block order; engine.blocks holds one block per [[particles]] block with its count and
  // radius range, for the time step and skin estimates. The engine takes them instead of generating.
  std::optional<ParticleInput> packing;
  std::vector<WallMotion> wall_motions;
  // per [[particles]] block (engine.blocks' order): name, stage, placement and gradation (core/specimen.hpp)
  std::vector<BlockPrep> prep;
  PlacementSpec placement;
  std::vector<ClumpTemplate> templates;  // [[template]] (core/clump.hpp), in scene order; random_outline gives several
  std::optional<TampingSpec> tamping;  // [tamping]: every deposition stage tamped by a plate (core/specimen.hpp)
  std::vector<std::string> materials;
  DepositionSpec deposition;
  double run_time = 0.0;            // s, after deposition
  bool dt_auto = true;
  double dt_fixed = 0.0, dt_safety = 0.5;
  // run.dt_limit = "contact": a fixed step is checked against one contact's hard limit instead of the dense-bed
  // limit (benchmarks that run a peer code's step; dense beds were measured unstable above the dense-bed limit)
  bool dt_limit_contact = false;
  double series_interval = 1e-3;    // s
  double snapshot_interval = 0.0;   // s (0: first and last only)
  bool contact_snapshots = true;    // the contacts (force chains) with every snapshot, /contacts
  double check_interval = 1e-3;     // s between stability checks
  double progress_interval = 5.0;   // wall seconds between progress lines
  double flush_interval = 10.0;     // wall seconds between HDF5 flushes of the series
  double hertz_velocity = 1.0;      // m/s: impact speed used to estimate Hertz stiffness for the time step
  std::string output_file = "rollerdem.h5";
  std::optional<SettlementSpec> settlement;
  std::vector<MeasureSpec> measures;
  std::optional<LayersSpec> layers;  // recorded with every series row into /series/regions
  std::optional<FieldGrid> fields;   // [fields]: displacement and velocity on a grid, with every snapshot
  std::optional<RollerSpec> roller;  // [roller]: a vibratory drum (its wall is the last of engine.walls)
  std::optional<CalibrationSpec> calibration;  // [calibration]: `rollerdem calibrate`'s biaxial / triaxial test
};

// Parses and validates; `path` names the file in error messages.
Scene parse_scene(const std::string& text, const std::string& path);
Scene load_scene(const std::string& path);

// What a sweep needs of a scene's text. The specimen text leaves out what does not shape the prepared bed
// ([roller], [settlement], [[measure]], [layers], [output], run.time), canonically (keys sorted, full
// precision): scenes with the same specimen text deposit bitwise identical beds.
std::string specimen_text(const std::string& text, const std::string& path);
// The whole scene in the same canonical form: what a checkpoint resumes (comments and layout may change between).
std::string canonical_scene_text(const std::string& text, const std::string& path);
// The text with one key set: key "roller.frequency" or "contact[1].mu", value in TOML ("25.0", "\"free\"").
// An empty value removes the key. The result is re-serialised TOML (comments dropped). SceneError naming the key
// if a table on its path is missing.
std::string set_scene_key(const std::string& text, const std::string& path, const std::string& key, const std::string& value);
std::uint64_t fnv1a64(const std::string& s);
std::string fnv1a64_hex(const std::string& s);  // the same, as the 16 hex digits files and folders are named by

// Damping ratio for a coefficient of restitution (seed 004 eq. 2): beta = -ln e / sqrt(pi^2 + ln^2 e).
double damping_ratio_from_restitution(double e);
// Restitution of a linear spring-dashpot pair with attraction allowed: e = exp(-pi beta / sqrt(1 - beta^2)).
double restitution_from_damping_ratio(double beta);

}  // namespace rd
