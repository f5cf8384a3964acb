// Time step estimates (shared notes "contact-models.md", section Time step):
//  (a) hard_limit: central-difference stability of the stiffest single-contact mode, 2/omega scaled by
//      sqrt(1 + beta^2) - beta, over the normal mode and the coupled tangential-rotational mode
//      (sqrt(3) faster than the normal one for discs, sqrt(3.5) for spheres when k_s = k_n);
//  (b) recommended: PFC's per-body rule sqrt(m / sum k) with a typical coordination (4 in 2D, 6 in 3D),
//      translation and rotation;
//  (c) seed 004 eq. 8: TSSFAC 0.2 pi sqrt(m / k_n), TSSFAC = 0.9;
//  (d) bed_limit: kDenseBedFactor x the hard limit. A dense bed's highest modes lie above a single pair's (each
//      grain on several springs): `rollerdem verify stability` measured the energy balance of dense beds and drums
//      on beds growing by more than 1 % per 100 periods from 0.58 x the hard limit, and blowing up from 0.878 x
//      it (docs/stability.md). The largest step a scene may set (run.dt_limit = "contact": the hard limit).
// Evaluated for the smallest and largest particle of every generation block against every block and wall.
#pragma once
#include <string>
#include <vector>

#include "core/clump.hpp"
#include "kernels/engine.hpp"

namespace rd {

struct TimestepReport {
  double hard_limit = 0, recommended = 0, seed004 = 0;
  double bed_limit = 0;  // the dense-bed limit (d)
  std::string limiting;  // which pair and mode sets the hard limit
};

// Central-difference stability limit of one spring-dashpot mode: 2 / omega x (sqrt(1 + beta^2) - beta).
double stability_limit(double omega, double beta);
// Under the lowest step / hard limit at which the stability table measured a bed's balance growing by 1 % per 100
// periods (0.583: 2D, rotation free, beta 0.3; `rollerdem verify stability --only 2D --unstable-growth 0.01`).
inline constexpr double kDenseBedFactor = 0.55;
// Polygon grains' automatic step: the scene's safety factor times this times their hard limit (0.05 of it at the
// default safety 0.5). Their contacts' force has kinks where a corner lifts off a face, and the energy error grows
// fast with the step: a meshed grain crushed between plates (tests/test_grain_mesh.cpp, hard limit 8.1e-6 s) closes
// to 0.22 %, 0.54 % and 1.4 % at 0.06, 0.12 and 0.25 of the limit; 8 bonded grains deposited without dashpots at 0.5
// of it gained 13 J on gravity's 6 J, and with them did not settle in 3 s; at 0.05 they settle in 0.6 s with 0.3 % of
// gravity's work unaccounted.
inline constexpr double kPolygonStepFactor = 0.1;

// Clump grains of a block for the estimate: its templates (at their least and largest grain size d = 2 r) and
// whether some of its sizes are discs (spheres).
struct BlockClumps {
  struct Entry {
    const ClumpTemplate* t = nullptr;
    double d_lo = 0, d_hi = 0;  // m: the grain sizes it takes in the block
  };
  std::vector<Entry> templates;
  bool discs = true;
};
// Radii ranges come from cfg.blocks; hertz_velocity is the impact speed used for Hertz's stiffness. clumps[b] names
// block b's clump templates: the highest mode of each template's clump on a plane (2D exact over its resting states,
// 3D a trace bound) at its mass and least principal moment, added to the partner's (core/timestep.cpp).
TimestepReport estimate_timestep(const EngineConfig& cfg, double hertz_velocity, const std::vector<BlockClumps>& clumps = {});
}  // namespace rd
