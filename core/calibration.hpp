// Calibration tests (`rollerdem calibrate`): a 2D biaxial or a 3D triaxial test of a specimen in a box of servo
// walls, PFC style. Stages: the scene's [[particles]] block placed in its region (its own recipe: gradation,
// dense placement); isotropic consolidation, every wall servo-controlled to the confining pressure, until at rest;
// strain-controlled loading, the two platens (the faces normal to the last axis) approaching each other at the
// loading rate, the lateral walls servo-controlled to the confining pressure. Gravity is off in both stages (the
// specimen's own weight is left out). Keys: apps/scenes/README.md, "[calibration]".
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/specimen.hpp"
#include "kernels/engine.hpp"

namespace rd {

struct Scene;

// PFC's servo: each servo wall moves along its normal at v = G (sigma_measured - sigma_target) (away from the
// specimen while it pushes harder than the target), G = alpha A / (k_n N_c dt), A the wall's area (2D: length x
// thickness), N_c its contacts, k_n their stiffness; |v| <= max_velocity; a wall without contacts approaches at
// max_velocity. The gain's k_n dt is the change of a contact's force per m/s of wall velocity over a step; this servo
// adds the dashpot's c_n to it (core/calibration.cpp, ServoBox::response).
struct ServoSpec {
  double alpha = 0.5;         // - (stable for alpha < 1; PFC: at most 0.5)
  double max_velocity = 0.1;  // m/s
  // > 0: an integral term added to PFC's proportional rule, v += sum of G (sigma_t - sigma_m) / integral_steps over
  // the steps so far (capped at max_velocity): a wall that must keep moving (the lateral walls of a dilating
  // specimen) then needs no standing stress error to do so. 0: PFC's rule alone.
  double integral_steps = 0;
};

struct CalibrationSpec {
  enum class Test { biaxial, triaxial };  // 2D, 3D
  Test test = Test::biaxial;
  std::vector<double> pressures;  // Pa: confining pressure of each test
  int specimens = 1;              // random specimens per pressure: generation seeds scene.seed + k
  int wall_material = 0;
  // loading: the platens approach each other at platen_velocity (m/s, constant), or at strain_rate times the
  // present height (1/s: slower as the specimen shortens, seed 002 sec. 2.2); exactly one is set (> 0)
  double platen_velocity = 0.0, strain_rate = 0.0;
  double max_axial_strain = 0.2;  // -
  double record_strain = 0.002;   // -: a curve row every this much axial strain
  double residual_from = 0.0;     // -: the residual friction angle is the mean over axial strain >= this (0: 0.8 x max)
  // consolidation: at rest when every wall's stress is within `tolerance` of the pressure and the mean kinetic
  // energy per particle is below ke_per_particle (J; 0: 1e-3 F^2 / (2 k_n), F = p d^(D-1) (x thickness in 2D) the
  // contact force of a grain of the mean diameter d under the pressure p), checked every check_interval
  double tolerance = 0.01;
  double ke_per_particle = 0.0;
  double check_interval = 1e-3;         // s
  double max_consolidation_time = 2.0;  // s: a specimen not at rest by then stops the test with a diagnosis
  // sliding friction of every particle pair during consolidation (PFC's way to set the density before loading);
  // < 0: the scene's
  double consolidation_friction = -1.0;
  ServoSpec servo;
  double measure_radius = 0.4;  // measurement circle / sphere at the centre: radius over the smallest box side
};

// One row of a test's curve. Stresses compression positive (Pa), strains compression positive (-).
struct CalibrationRow {
  double time = 0;
  double axial_strain = 0, volumetric_strain = 0;
  double sigma_1 = 0, sigma_3 = 0;  // platens' mean, lateral walls' mean
  double deviator = 0, mean_stress = 0, sin_phi = 0;  // q = s1 - s3; p = (s1 + s3) / 2 (2D) or (s1 + 2 s3) / 3 (3D)
  double region_sigma_1 = 0, region_sigma_3 = 0;  // the measurement circle's axial and mean lateral stress
  double porosity = 0;
  double inertial_number = 0;  // rate d sqrt(rho / sigma_3), d and rho the grains' mean diameter and density
};

struct CalibrationTest {
  double pressure = 0;  // Pa
  int specimen = 0;
  std::uint64_t seed = 0;
  long long particles = 0;
  double porosity_placed = 0, porosity_consolidated = 0;
  // [tamping] (seed 004 sec. 2.2): the specimen was pluviated into the box under gravity and tamped by a cap before
  // consolidation (prepare_specimen); porosity_placed is then the tamped specimen's, the box closed on its top
  bool tamped = false;
  TampingReport tamping;
  double consolidation_time = 0;  // s simulated
  std::array<double, 6> consolidated_stress{};  // each wall's stress at the end of consolidation (Pa)
  double consolidation_error = 0;  // largest |stress - pressure| / pressure over the walls then
  double lateral_error_mean = 0, lateral_error_max = 0;  // |sigma_3 - pressure| / pressure over the loading rows
  std::vector<CalibrationRow> rows;
  double peak_deviator = 0, peak_strain = 0;
  double phi_peak = 0, phi_residual = 0;  // degrees
  // max of -d eps_v / d eps_a (over 1 % of axial strain; negative when the specimen only contracted); its angle
  // psi = asin(d / (2 + d)) (degrees)
  double dilatancy_peak = 0, psi_peak = 0;
  double max_inertial_number = 0;
  double wall_seconds = 0;
};

struct CalibrationOptions {
  std::string out_dir;  // empty: no files
  bool quiet = false;
  std::string kernel, space;
};

struct CalibrationResult {
  std::vector<CalibrationTest> tests;
  double dt = 0;
  std::string h5_path;
};

// Runs every test (pressures x specimens). Throws SimulationError with a diagnosis (the stresses and kinetic energy
// reached) when a specimen does not consolidate in time or becomes unstable; the files of the tests done are kept.
CalibrationResult run_calibration(const Scene& scene, const CalibrationOptions& opt);

// The summary in words: per pressure the specimens' peak deviators, friction angles and dilatancy, and their mean.
std::string describe_calibration(const Scene& scene, const CalibrationResult& r);

}  // namespace rd
