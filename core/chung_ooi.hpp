// `rollerdem verify chung-ooi`: the eight benchmark tests of Chung & Ooi (2011, Granular Matter 13: 643-656) for
// the linear and Hertz-Mindlin laws, each impact run in the engine (one or two particles, or one on a rigid plane)
// and set beside the analytic value where one exists:
//   tests 1-3: Hertz's maximum overlap (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), its maximum force and contact time
//     (the linear law: v sqrt(m*/k), k v sqrt(m*/k), pi sqrt(m*/k)), the restitution the damping was set for (dashpot
//     mode 0) and that of the contact's own equation of motion (every mode: restitution_ode);
//   tests 4-8: in gross sliding (the contact point slips throughout: slip speed >= 3.5 mu (1 + e) v_n for spheres,
//     3 mu (1 + e) v_n for discs, with effective masses for two bodies) the rigid-body impulses J_n = m* (1 + e) v_n,
//     J_t = mu J_n; below it the contact sticks, which has no closed form: plotted, and the transition located by
//     bisection and compared with the rigid-body one.
// The inputs the issue quotes (the paper itself is not at hand here) and the ones chosen where it gives none are
// listed in chung_ooi.cpp's header and in the report.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "kernels/contact/params.hpp"

namespace rd {

// One body of an impact. The normal is x: body a lies on the +x side and moves towards -x, body b (or the rigid
// plane x = 0, normal +x) on the -x side. Tangential motion along y, spin about z (2D: the disc's only axis).
struct ImpactBody {
  double radius = 0.0;   // m
  double density = 0.0;  // kg/m^3
  std::array<double, 3> v{}, w{};  // m/s, rad/s (2D: w[2] is the disc's spin)
};

struct ImpactCase {
  int dim = 3;
  bool plane = false;  // b is the rigid plane x = 0
  ImpactBody a, b;
  ContactParams law;   // a-b (or a-plane) contact
  double dt = 0.0;     // s; 0: the contact time estimate / 2000
};

struct ImpactResult {
  double max_overlap = 0.0;   // m
  double max_force = 0.0;     // N, normal, from a's momentum change per step
  double contact_time = 0.0;  // s, steps with overlap > 0 times dt
  std::array<double, 3> va{}, wa{}, vb{}, wb{};  // after separation
  double dt = 0.0;
};

// Runs the impact in the engine (the Serial space) until the bodies separate.
ImpactResult simulate_impact(const ImpactCase& c);

// Rigid-body outcome of the impact with restitution e and friction mu (Coulomb, impulse form): J_n from e; J_t =
// mu J_n when the initial slip exceeds what it can stop (gross sliding), else the slip it stops exactly.
struct RigidImpact {
  std::array<double, 3> va{}, wa{}, vb{}, wb{};
  double slip0 = 0.0;       // m/s: initial tangential slip of a's contact point against b's (along y)
  double slip_limit = 0.0;  // m/s: mu J_n C_t, the slip that sliding throughout just stops
  double j_normal = 0.0, j_tangent = 0.0;  // N s, on a (normal +x, tangential opposing the slip)
  bool gross_sliding = false;
};
RigidImpact rigid_impact(const ImpactCase& c, double e, double mu);
double body_mass(int dim, const ImpactBody& b);     // kg (2D: per metre of thickness)
double body_inertia(int dim, const ImpactBody& b);  // kg m^2: 2/5 m R^2 (sphere), 1/2 m R^2 (disc)

// The restitution of one normal contact with damping ratio beta, from its dimensionless equation of motion (RK4),
// independent of the impact speed: linear x'' = -x - 2 beta x'; Hertz-Mindlin with Tsuji et al.'s dashpot as
// kernels/contact/hertz_mindlin.hpp has it, x'' = -x^1.5 - 2 sqrt(5/4) beta x^(1/4) x'. Until the overlap is zero,
// or with no_tension (dashpot modes 1, 3) until the force is; 0 if the body is not out after 50 time units (some 15
// contact times: overdamped). With beta = -ln e / sqrt(pi^2 + ln^2 e) both give e back (Hertz to 1e-6; test 3).
double restitution_ode(NormalModel model, double beta, bool no_tension = false);

struct ChungOoiRow {
  int test = 0;          // 1..8
  std::string law;       // "linear", "hertz_mindlin"
  int dim = 3;
  std::string setting;   // material, damping map, dashpot mode, ...
  std::string x_name;    // the swept input ("-" for a single case)
  double x = 0.0;
  std::string quantity;  // what was measured, with its unit
  double measured = 0.0;
  double reference = 0.0;  // analytic; NaN where the regime has no closed form
  bool relative = true;    // error relative (values) or absolute (transition angles, deg)
  double tolerance = 0.0;  // asserted when > 0
  double error() const;
  bool asserted() const { return tolerance > 0.0; }
  bool ok() const;
};

struct ChungOoiOptions {
  bool quick = false;     // fewer sample points (the CI test): every analytic check, coarser curves
  std::string only;       // "" or a test number "1".."8"
  bool progress = false;  // a line per test to stdout
};

std::vector<ChungOoiRow> run_chung_ooi(const ChungOoiOptions& o);
std::string chung_ooi_csv(const std::vector<ChungOoiRow>& rows);
std::string chung_ooi_markdown(const std::vector<ChungOoiRow>& rows);  // the asserted rows, the inputs, the verdict

}  // namespace rd
