// The dense placement of one preparation stage (core/specimen_detail.hpp place_dense): radius growth with friction
// off, then relaxation until the largest overlap is below placement.overlap of the smallest radius; started again
// at half the step when it goes non-finite.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/simulation.hpp"
#include "core/specimen.hpp"
#include "core/specimen_detail.hpp"

namespace rd::specimen_detail {

namespace {

// A dense placement that went non-finite: placed again at half the step, kPlacementRetries times.
struct UnstablePlacement : std::runtime_error {
  using std::runtime_error::runtime_error;
};
constexpr int kPlacementRetries = 3;

// One attempt at step dt; throws UnstablePlacement when particles go non-finite (last_try: with the advice).
DensePlacement place_once(const Scene& s, const EngineConfig& gen, const std::vector<std::size_t>& members, const ParticleInput& placed, long long n_old,
                          std::uint64_t seed, int stage, double dt, bool last_try, bool quiet) {
  const EngineConfig& ec = s.engine;
  const int D = ec.dim;
  const PlacementSpec& P = s.placement;
  EngineConfig pe = ec;
  pe.dt = dt;
  pe.walls.clear();
  pe.gravity = {0.0, 0.0, 0.0};
  pe.track_energy = false;
  pe.local_damping = s.placement.local_damping;
  for (auto& c : pe.table) {
    c.mu = 0.0;
    c.mu_r = 0.0;
  }
  for (std::size_t m = 0; m < members.size(); ++m)  // a mixture's second part shares its block's box
    if (s.prep[members[m]].dense && s.prep[members[m]].mixed_with < 0) add_box_walls(pe.walls, gen.blocks[m], D, s.prep[members[m]].name);
  pe.blocks = gen.blocks;
  pe.kernel = "auto";
  DensePlacement out;
  out.dt = dt;
  std::unique_ptr<IEngine>& eng = out.engine;
  eng = make_engine(pe, needs_of(pe));
  eng->set_particles(placed);
  double rmin = std::numeric_limits<double>::infinity();  // the smallest disc, or pebble at the smallest grain size
  for (std::size_t m = 0; m < members.size(); ++m) {
    double f = 1.0;
    for (const auto& sh : s.prep[members[m]].shapes)
      for (int k : sh.templates) f = std::min(f, 2.0 * s.templates[k].min_radius);
    rmin = std::min(rmin, f * gen.blocks[m].rmin());
  }
  if (n_old > 0 || placed.flags.end() != std::find(placed.flags.begin(), placed.flags.end(), kFlagFixed)) {
    // centres drawn inside a fixed grain, or in a pore between fixed grains too small for the grown radius, could
    // never get out: draw those again (at the full radius) until none is left
    std::vector<Box> regions;
    std::vector<long long> id_end;
    long long end = n_old;
    for (std::size_t m = 0; m < members.size(); ++m) {
      end += gen.blocks[m].count;
      Box b;
      b.lo = gen.blocks[m].lo;
      b.hi = gen.blocks[m].hi;
      regions.push_back(b);
      id_end.push_back(end);
    }
    long long left = 1;
    for (int round = 0; round < 1000 && left > 0; ++round) left = eng->redraw_blocked(regions, id_end, seed, round);
    if (left > 0)
      throw SimulationError(fmt::format("{}: stage {}: {} grains find no free place beside the fixed ones after 1000 draws: the space left "
                                        "free is too small for the stage's fill",
                                        s.path, stage, left));
  }
  auto worst = [&] { return eng->max_free_overlap() / rmin; };
  // P.cycles steps, checked for instability, with a progress line every scene progress interval
  double next_print = wall_seconds_now() + s.progress_interval;
  auto cycle = [&](const char* what) {
    eng->run(P.cycles);
    // a grain shot out of the region while the radii grow is pushed back by its planes (the end's overlap
    // criterion holds only with every grain inside), so only non-finite values are an instability here
    const Diagnosis dg = eng->diagnose();
    if (dg.non_finite > 0)
      throw UnstablePlacement(fmt::format(
          "{}: stage {}: the dense placement became unstable while {} at a step of {:.4g} s ({} particles non-finite; particle id {}){}", s.path,
          stage, what, pe.dt, dg.non_finite, dg.worst_id,
          last_try ? "" : ": raise placement.initial_scale (smaller initial overlaps) or lower the time step"));
    if (!quiet && wall_seconds_now() >= next_print) {
      next_print = wall_seconds_now() + s.progress_interval;
      fmt::print("[placement] stage {}: {}, step {}, largest overlap {:.3g} of r_min\n", stage, what, eng->steps_done(), worst());
      std::fflush(stdout);  // a sweep's case log is a file: show progress as it comes
    }
  };
  eng->scale_radii(P.initial_scale);
  const double f = std::pow(1.0 / P.initial_scale, 1.0 / P.increments);
  for (int k = 0; k < P.increments; ++k) {
    cycle("growing");
    // the last increment sets the scale to 1 up to rounding; the radii handed on are the generated ones
    eng->scale_radii(f);
  }
  long long& cycles = out.cycles;
  double& ov = out.overlap;
  ov = worst();
  while (ov >= P.overlap) {
    if (cycles >= P.max_cycles) {
      double fill = 0.0;
      for (std::size_t m = 0; m < members.size(); ++m)
        fill = std::max(fill, s.prep[members[m]].fill_volume / region_volume(gen.blocks[m], D, ec.thickness));
      // the densest state that does relax: shrink every radius by 0.5 % at a time (a radius servo) until it does
      const double ov_end = ov;
      double scale = 1.0;
      for (int k = 0; k < 100 && ov >= P.overlap; ++k) {
        eng->scale_radii(0.995);
        scale *= 0.995;
        cycle("shrinking");
        ov = worst() / scale;
      }
      const std::string reached =
          ov < P.overlap
              ? fmt::format("the lowest porosity reached with the criterion met is {:.4f} (solid fraction {:.4f}, radii shrunk by {:.1f} %)",
                            1.0 - fill * std::pow(scale, D), fill * std::pow(scale, D), 100.0 * (1.0 - scale))
              : std::string("shrinking the radii by 40 % did not relax it either");
      throw SimulationError(fmt::format(
          "{}: stage {}: the dense placement did not relax within placement.max_cycles = {} steps: largest overlap {:.3g} of the smallest "
          "radius ({:.3g} m), criterion placement.overlap = {:g}, at the solid fraction asked, up to {:.4f} (porosity {:.4f}); {}: lower "
          "`fill` or raise placement.max_cycles",
          s.path, stage, P.max_cycles, ov_end, rmin, P.overlap, fill, 1.0 - fill, reached));
    }
    cycle("relaxing");
    cycles += P.cycles;
    ov = worst();
  }
  return out;
}

}  // namespace

double region_volume(const GenerationSpec& g, int dim, double thickness) {
  double v = dim == 2 ? thickness : 1.0;
  for (int d = 0; d < dim; ++d) v *= g.hi[d] - g.lo[d];
  return v;
}

// The planes closing a block's region.
void add_box_walls(std::vector<WallSpec>& walls, const GenerationSpec& g, int dim, const std::string& block) {
  for (const WallSpec& w : box_planes(g.lo, g.hi, dim, g.material)) walls.push_back(w);
  if (walls.size() > static_cast<std::size_t>(kMaxWalls))
    throw SceneError(fmt::format("[[particles]] '{}': the dense placement closes each dense block of a stage by {} planes, at most {} in all: "
                                 "put dense blocks into fewer stages' blocks or merge their regions",
                                 block, 2 * dim, kMaxWalls));
}

DensePlacement place_dense(const Scene& s, const EngineConfig& gen, const std::vector<std::size_t>& members, const ParticleInput& placed, long long n_old,
                           std::uint64_t seed, int stage, bool quiet) {
  // The placement's grains overlap far more than a bed's at the scene's step (growth packs several partners onto
  // each pebble of a clump), so a step fit for the run can be unstable here: then the stage's placement is started
  // again at half the step, up to kPlacementRetries times.
  for (int attempt = 0;; ++attempt) {
    try {
      return place_once(s, gen, members, placed, n_old, seed, stage, s.engine.dt / static_cast<double>(1 << attempt), attempt >= kPlacementRetries, quiet);
    } catch (const UnstablePlacement& u) {
      if (attempt >= kPlacementRetries) throw SimulationError(u.what());
      if (!quiet) fmt::print("{}: placed again at half the step\n", u.what());
    }
  }
}

}  // namespace rd::specimen_detail
