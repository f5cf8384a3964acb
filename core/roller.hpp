// A vibratory drum roller on a particle bed: the drum is a machine-driven wall of the engine (contact with
// particles through the same kernels as everything else); its vertical motion, rotation and the frame are
// integrated by velocity Verlet in lockstep with the particles (IEngine::step_begin / step_forces / step_end),
// by kernels/machine.hpp's equations where the particles are (IEngine::machine_pre / machine_post). Horizontal
// motion follows the schedule, here on the host, with a one-way pass's set-down and the placement.
//
// The same machine carries seed 004's impact roller: a rounded polygon module towed at a prescribed
// horizontal speed, free to lift and to turn about its corners, which rolls on rigid supports (the timber
// frames at both ends of the chamber) before and after the bed.
//
// Vertical axis is the last one (y in 2D, z in 3D); the lane runs along x; in 3D the drum axis is along y.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "kernels/engine.hpp"
#include "kernels/machine.hpp"  // RollerRecord, and the per-step equations

namespace rd {

// A rigid horizontal support for the machine itself (not for particles): the top of a frame at `height` over
// [x_min, x_max], touched by the module's corners through a spring-dashpot with regularised Coulomb friction.
struct SupportSpec {
  double x_min = 0.0, x_max = 0.0, height = 0.0;  // m
  bool height_from_surface = false;               // height = the bed's highest particle top at placement
  double stiffness = 1e6;                         // N/m
  double damping_ratio = 0.1;                     // -
  double friction = 0.3;                          // -
};

struct RollerSpec {
  enum class Shape { drum, polygon };
  Shape shape = Shape::drum;
  int wall = -1;                  // index of the drum in EngineConfig::walls (set by the scene parser)
  double radius = 0.76;           // m: drum radius; polygon: corner rounding radius
  int sides = 4;                  // polygon: number of sides (regular)
  double size = 0.0;              // polygon: flat-to-flat width (m)
  double inertia = 0.0;           // kg m^2 about the axis; 0: uniform body of the shape
  double start_angle = 0.0;       // rad (0: a polygon rests on a face)
  std::vector<SupportSpec> supports;
  double half_width = 0.0;        // m, 3D
  double lane_y = 0.0;            // m, 3D: drum centre across the lane
  double mass = 7600;             // kg (2D: of the modelled slice)
  double frame_mass = 0.0;        // kg
  bool frame_inertia = true;      // false: the frame's weight is a static load on the drum (earlier studies)
  double k_df = 0.0, c_df = 0.0;  // N/m, kg/s: drum-frame coupling (seed 000 Table 8 style)
  double force_amplitude = 0.0;   // N (seed 000 eq. 8), or:
  double eccentric_moment = 0.0;  // kg m: F_e = M_e (2 pi f)^2 (seeds 001/003 eq. 10-12)
  double frequency = 0.0;         // Hz; 0 = static rolling
  double ramp_time = 0.0;         // s: excitation amplitude ramped linearly from 0
  bool rotation_free = true;      // else prescribed w = v / (D/2) (seed 000 eq. 9)
  // schedule: settle at x_start, then `passes` legs between x_start and x_end (alternating when roundtrip),
  // at `velocity`; operating_time > 0 stops the motion after that time instead (legs repeat as needed)
  double x_start = 0.0, x_end = 1.0, velocity = 1.0;
  int passes = 1;
  bool roundtrip = true;
  double settle_time = 0.0;
  double operating_time = 0.0;
  bool vibrate_while_settling = false;
  // single-point vibration (seed 002): when vibration_time > 0 the legs are static rolling (no excitation),
  // then the drum rolls statically to vibration_x and vibrates there for vibration_time
  double vibration_x = 0.0, vibration_time = 0.0;
  double overlap_tolerance = 1e-3;  // m: largest initial drum-particle overlap accepted
  double start_height = -1.0;       // m: drum centre height; < 0: rest it on the bed

  double excitation_amplitude() const;  // N
  double schedule_end() const;          // s after the start of the roller phase
  // polygon: the core vertices (u, w) in the body frame, counter-clockwise, a face down at angle 0; the shape is
  // the core grown by `radius`. Drum: one vertex at the centre.
  std::vector<double> core_vertices() const;
  double reach() const;  // largest distance of the surface from the centre (m)
  double shape_inertia() const;  // kg m^2: `inertia`, or that of a uniform body of the shape
};

class Roller {
 public:
  Roller(const RollerSpec& spec, int dim, double gravity);
  // Places the drum on the bed (or checks start_height against the bed) and its frame at equilibrium.
  // Throws std::runtime_error naming the key when the initial overlap exceeds the tolerance.
  void place(IEngine& e, const std::string& scene_path);
  // Between IEngine::step_begin and step_forces: advance the machine to the engine's new time.
  void pre_force(IEngine& e);
  // After step_forces: read the drum's load and finish the machine's step.
  void post_force(IEngine& e);
  bool finished(double t) const { return t >= t0_ + spec_.schedule_end(); }
  // Position and velocity along the lane, leg index, and whether the excitation is on, at time tau after
  // the roller was placed.
  struct SchedulePoint {
    double x, vx;
    int pass;
    bool vibrating;
  };
  SchedulePoint schedule(double tau) const;
  const RollerRecord& record() const { return s_.rec; }
  // The machine's state during a run (restarts): every value that changes, including the supports' heights (p_.sup)
  // resolved at placement, as numbers; set_state() takes what state() gave, in the same build, and gives it to the
  // engine (whose walls came with its own state).
  std::vector<double> state() const;
  void set_state(const std::vector<double>& s, IEngine& e);
  const RollerSpec& spec() const { return spec_; }

 private:
  double excitation(double t) const;
  void push_state(IEngine& e);
  void reposition(IEngine& e, double z_old, double zf_old);
  double rest_on_support(double x) const;  // polygon: centre height resting at the present angle; NaN if no support

  const RollerSpec spec_;  // as the scene wrote it; what placement resolves lives in p_
  double t0_ = 0;
  MachineParams p_;  // set at construction and placement
  MachineState s_;   // the step's state: the engine's copy after each machine_post
  template <class Fn> void visit_state(Fn&& fn);
};

}  // namespace rd
