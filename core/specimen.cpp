#include "core/specimen.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "core/measurements.hpp"
#include "core/scene.hpp"
#include "core/grain_mesh.hpp"
#include "core/simulation.hpp"
#include "kernels/particles.hpp"  // hash_uniform
#include "kernels/shape.hpp"
#include "core/specimen_detail.hpp"

namespace rd {

using namespace specimen_detail;

namespace {

// The volume of a grain of diameter d (2D: area x thickness): the mass of unit density.
double grain_volume(double d, int dim, double thickness) {
  double v, inertia;
  ball_mass_inertia(dim, 1.0, 0.5 * d, thickness, v, inertia);
  return v;
}

}  // namespace

double wall_seconds_now() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

namespace specimen_detail {

void settle(IEngine& e, const Scene& s, const std::string& what, bool quiet) {
  const DepositionSpec& dep = s.deposition;
  const double dt = e.config().dt;
  const long long every = std::max<long long>(1, std::llround(dep.check_interval / dt));
  const long long end = e.steps_done() + std::llround(dep.max_time / dt);
  const double t0 = e.time();
  double next_print = wall_seconds_now() + s.progress_interval;
  for (;;) {
    const long long now = e.steps_done();
    const long long stop = std::min(end, (now / every + 1) * every);
    e.run(stop - now);
    const double ke = e.kinetic_energy() / std::max<long long>(1, e.num_particles());
    if (!quiet && wall_seconds_now() >= next_print) {
      next_print = wall_seconds_now() + s.progress_interval;
      fmt::print("[{}] t = {:.4f} / {:g} s, mean kinetic energy {:.3g} J per particle\n", what, e.time() - t0, dep.max_time, ke);
      std::fflush(stdout);  // a sweep's case log is a file: show progress as it comes
    }
    const Diagnosis dg = e.diagnose();
    if (!dg.ok) throw SimulationError(fmt::format("{}: {} became unstable at t = {:.4g} s (particle id {})", s.path, what, e.time(), dg.worst_id));
    if (stop % every == 0 && e.time() - t0 >= dep.min_time && ke < dep.ke_per_particle) return;
    if (e.steps_done() >= end)
      throw SimulationError(fmt::format("{}: {} did not settle within deposition.max_time = {:g} s (mean kinetic energy {:.3g} J per particle, "
                                        "threshold deposition.ke_per_particle = {:.3g} J)",
                                        s.path, what, dep.max_time, ke, dep.ke_per_particle));
  }
}


}  // namespace specimen_detail

std::vector<ContactParams> deposition_table(const Scene& s) {
  std::vector<ContactParams> table = s.engine.table;
  for (auto& c : table) {
    if (s.deposition.friction) c.mu = *s.deposition.friction;
    if (s.deposition.dashpot_mode) c.dashpot_mode = *s.deposition.dashpot_mode;
  }
  return table;
}

MeanGrain mean_grain(const Scene& s) {
  const EngineConfig& ec = s.engine;
  const GenerationSpec& g = ec.blocks[0];
  double volume = 0;
  long long count = 0;
  bool planned = true;
  for (const auto& bp : s.prep) {
    planned = planned && bp.plan.has_value();
    if (bp.plan)
      for (const auto& iv : bp.plan->intervals) {
        volume += iv.generated_volume;
        count += iv.count;
      }
  }
  MeanGrain m;
  m.density = ec.density[g.material];
  double v1, inertia;  // the volume of a grain of unit radius (2D: x thickness)
  ball_mass_inertia(ec.dim, 1.0, 1.0, ec.thickness, v1, inertia);
  const double r = planned && count > 0 ? std::pow(volume / count / v1, 1.0 / ec.dim) : 0.5 * (g.rmin() + g.rmax());
  m.diameter = 2.0 * r;
  m.mass = m.density * v1 * std::pow(r, ec.dim);
  return m;
}

std::vector<WallSpec> box_planes(const std::array<double, 3>& lo, const std::array<double, 3>& hi, int dim, int material) {
  std::vector<WallSpec> walls;
  for (int d = 0; d < dim; ++d)
    for (int side = 0; side < 2; ++side) {
      WallSpec w;
      w.type = WallSpec::Type::plane;
      w.point = side == 0 ? lo : hi;
      w.normal[d] = side == 0 ? 1.0 : -1.0;
      w.material = material;
      walls.push_back(w);
    }
  return walls;
}

GradationPlan plan_gradation(const Gradation& g, double target_volume, int dim, double thickness) {
  GradationPlan plan;
  plan.target_volume = target_volume;
  const std::size_t n = g.sieves.size();
  const double cut = g.drop_below > 0 ? g.drop_below : g.sieves.back();
  double kept = 0.0, p_cut = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    if (std::abs(g.sieves[k] - cut) <= 1e-12 * cut) p_cut = g.passing[k];
  plan.dropped = p_cut / 100.0;
  for (std::size_t k = n - 1; k >= 1; --k) {  // smallest interval first
    if (g.sieves[k] < cut * (1.0 - 1e-12)) continue;
    GradationInterval iv;
    iv.d_lo = g.sieves[k];
    iv.d_hi = g.sieves[k - 1];
    iv.p = (g.passing[k - 1] - g.passing[k]) / 100.0;  // eq. 1
    kept += iv.p;
    plan.intervals.push_back(iv);
  }
  for (auto& iv : plan.intervals) {
    if (g.renormalise && kept > 0) iv.p /= kept;
    iv.volume = target_volume * iv.p;                                                                  // eq. 2
    iv.mean_volume = 0.5 * (grain_volume(iv.d_hi, dim, thickness) + grain_volume(iv.d_lo, dim, thickness));  // eq. 3
    iv.n_eq4 = iv.volume / iv.mean_volume;                                                             // eq. 4
  }
  return plan;
}

void apply_gradation(const GradationPlan& plan, const Gradation& g, GenerationSpec& b) {
  b.nclasses = static_cast<int>(plan.intervals.size());
  b.exact_counts = true;
  b.within = g.within;
  b.count = 0;
  for (int c = 0; c < b.nclasses; ++c) {
    const auto& iv = plan.intervals[c];
    b.class_lo[c] = 0.5 * iv.d_lo;
    b.class_hi[c] = 0.5 * iv.d_hi;
    b.class_mean[c] = 0.25 * (iv.d_lo + iv.d_hi);
    b.class_sd[c] = 0.5 * g.deviation * (iv.d_hi - iv.d_lo);
    b.class_count[c] = iv.count > 0 ? iv.count : std::max<long long>(iv.volume > 0 ? 1 : 0, std::llround(iv.n_eq4));
    b.count += b.class_count[c];
    b.cum[c] = 0.0;
  }
  if (b.nclasses > 0) b.cum[b.nclasses - 1] = 1.0;
}

std::vector<PsdRow> psd_table(const GradationPlan& plan, const Gradation& g, int dim, double thickness) {
  std::vector<PsdRow> rows;
  double total = 0.0;
  for (const auto& iv : plan.intervals) total += iv.generated_volume;
  const double cut = plan.dropped * 100.0;
  // sieves from the largest kept one down to the cut
  double below = total;
  for (int c = static_cast<int>(plan.intervals.size()) - 1; c >= -1; --c) {
    PsdRow r;
    r.size = c >= 0 ? plan.intervals[c].d_hi : plan.intervals[0].d_lo;
    double table = 0.0;
    for (std::size_t k = 0; k < g.sieves.size(); ++k)
      if (std::abs(g.sieves[k] - r.size) <= 1e-12 * r.size) table = g.passing[k];
    r.target = (table - cut) / (100.0 - cut) * 100.0;
    r.generated = total > 0 ? std::max(0.0, below / total * 100.0) : 0.0;
    const double grain = c >= 0 ? grain_volume(plan.intervals[c].d_hi, dim, thickness) : 0.0;
    r.tolerance = std::max(1.0, total > 0 ? grain / total * 100.0 : 0.0);
    rows.push_back(r);
    if (c >= 0) below -= plan.intervals[c].generated_volume;
  }
  return rows;
}

std::uint64_t stage_seed(const Scene& s, int stage) { return s.engine.seed + static_cast<std::uint64_t>(stage) * 0x9E3779B97F4A7C15ull; }

void count_gradation(Scene& s, std::size_t k, std::uint64_t seed, long long first_id) {
  const EngineConfig& ec = s.engine;
  BlockPrep& bp = s.prep[k];
  GenerationSpec& g = s.engine.blocks[k];
  GradationPlan plan = plan_gradation(*bp.gradation, bp.fill_volume, ec.dim, ec.thickness);
  apply_gradation(plan, *bp.gradation, g);
  const long long block_first = first_id;
  for (int c = 0; c < g.nclasses; ++c) {
    std::vector<double> factors;  // the interval's grains' templates (none: discs)
    if (const std::vector<int>* t = bp.templates_at(0.5 * (plan.intervals[c].d_lo + plan.intervals[c].d_hi)))
      for (int j : *t) factors.push_back(s.templates[j].ball_ratio());
    if (bp.breakable) factors.push_back(bp.breakable->area_ratio);  // the mean outline's area over its circle's
    auto& iv = plan.intervals[c];
    // clumps: grain i of the block is template i % n, its solid factors[i % n] times the disc's (sphere's) of its size
    iv.count = count_to_volume(g, c, first_id, seed, ec.dim, ec.thickness, iv.volume, iv.generated_volume, factors, first_id - block_first);
    first_id += iv.count;
  }
  apply_gradation(plan, *bp.gradation, g);
  bp.plan = plan;
  if (!bp.dense && g.count > g.capacity(ec.dim))
    throw SceneError(fmt::format("{}: [[particles]] '{}': the gradation gives {} grains, more than the placement lattice's {} sites (spacing 2 r_max "
                                 "(1 + gap) = {:g} m): lower fill, enlarge the region or use placement = \"dense\"",
                                 s.path, bp.name, g.count, g.capacity(ec.dim), 2.0 * g.rmax() * (1.0 + g.gap)));
}

int stage_count(const Scene& s) {
  int n = 0;
  for (const auto& b : s.prep) n = std::max(n, b.stage + 1);
  return n;
}

void count_gradations(Scene& s) {
  const int nstages = stage_count(s);
  for (int stage = 0; stage < nstages; ++stage) {
    long long offset = 0;  // ids in the stage's generation, blocks in scene order (as prepare_specimen generates)
    for (std::size_t k = 0; k < s.prep.size(); ++k) {
      if (s.prep[k].stage != stage) continue;
      if (s.prep[k].gradation) count_gradation(s, k, stage_seed(s, stage), offset);
      offset += s.engine.blocks[k].count;
    }
  }
}

bool fit_polygon_step(Scene& s, const ParticleInput& in, double& limit, bool quiet) {
  EngineConfig probe = s.engine;
  probe.dt = std::numeric_limits<double>::min();
  auto e = make_engine(probe, needs_of(probe));
  e->set_particles(in);
  limit = e->polygon_step_limit();
  return apply_polygon_step(s, limit, quiet);
}

bool apply_polygon_step(Scene& s, double limit, bool quiet) {
  if (!std::isfinite(limit)) return false;  // no polygons
  double& dt = s.engine.dt;
  if (!s.dt_auto) {
    if (dt > limit)
      throw SceneError(fmt::format("{}: key 'run.dt' = {:g} s is above the hard stability limit {:.4g} s of the polygon grains' triangles (their mass "
                                   "and inertia against the contact and bond stiffness): lower it, or give dt = \"auto\"",
                                   s.path, dt, limit));
    return false;
  }
  const double factor = s.dt_safety * kPolygonStepFactor;
  if (dt <= factor * limit) return false;
  if (!quiet)
    fmt::print("time step: {:.4g} s, {:g} of the polygon grains' hard limit {:.4g} s (safety {:g} x {:g}; it was {:.4g} s)\n", factor * limit, factor,
               limit, s.dt_safety, kPolygonStepFactor, dt);
  dt = factor * limit;
  return true;
}

bool needs_preparation(const Scene& s) {
  if (s.tamping) return true;
  for (const auto& b : s.prep)
    if (b.stage > 0 || b.dense || b.gradation || b.breakable) return true;
  return false;
}

namespace {

// A stage's deposition engine (empty): the scene's container and step, the deposition's table and damping, and with
// [tamping] the plate, parked at the domain's top until the stage has settled (its wall index into `plate`).
std::unique_ptr<IEngine> stage_deposition_engine(const Scene& s, int& plate) {
  const EngineConfig& ec = s.engine;
  const int D = ec.dim;
  EngineConfig de = ec;
  de.kernel = "auto";
  de.table = deposition_table(s);
  de.local_damping = s.deposition.local_damping;
  de.track_energy = false;
  plate = static_cast<int>(de.walls.size());
  if (s.tamping) {
    WallSpec w;
    w.type = WallSpec::Type::plane;
    w.point = {0.5 * (ec.domain_lo[0] + ec.domain_hi[0]), 0.5 * (ec.domain_lo[1] + ec.domain_hi[1]), 0.0};
    w.point[D - 1] = ec.domain_hi[D - 1];
    w.normal[D - 1] = -1.0;
    w.material = s.tamping->material;
    de.walls.push_back(w);
  }
  return make_engine(de, needs_of(de));
}

}  // namespace

PreparedSpecimen prepare_specimen(Scene& s, bool quiet, const PreparationCheckpoint& ck) {
  const double w0 = wall_seconds_now();
  const EngineConfig& ec = s.engine;
  const int D = ec.dim;
  PreparedSpecimen out;
  const int nstages = stage_count(s);
  ParticleInput settled;  // every earlier stage, at rest
  count_gradations(s);
  int first_stage = 0;       // the first stage to prepare
  double wall_before = 0.0;  // s spent before the checkpoint went on
  {
    EngineState saved;
    const int done = read_stage_checkpoint(ck, s, nstages, out, saved, wall_before);
    if (done >= 0) {  // the stage's deposition engine as it was written, s.engine.dt restored first
      int plate = 0;
      auto eng = stage_deposition_engine(s, plate);
      eng->load_state(saved);
      out.stages_loaded = out.stages_done = done + 1;
      if (done == nstages - 1) {
        append(out.particles, *eng, D, 0u);
        out.wall_seconds = wall_before + wall_seconds_now() - w0;
        return out;
      }
      append(settled, *eng, D, kFlagFixed);
      first_stage = done + 1;
    }
  }
  for (int stage = first_stage; stage < nstages; ++stage) {
    const std::uint64_t seed = stage_seed(s, stage);
    EngineConfig gen = ec;
    gen.seed = seed;
    gen.walls.clear();
    gen.blocks.clear();
    std::vector<std::size_t> members;  // block indices of this stage
    long long offset = 0;
    for (std::size_t k = 0; k < s.prep.size(); ++k) {
      if (s.prep[k].stage != stage) continue;
      GenerationSpec& g = s.engine.blocks[k];
      BlockPrep& bp = s.prep[k];
      g.random_positions = bp.dense;
      offset += g.count;
      gen.blocks.push_back(g);
      members.push_back(k);
    }
    if (members.empty()) continue;
    auto ge = make_engine(gen, needs_of(gen));
    ge->generate();
    const HostSnapshot fresh = ge->snapshot();
    ge.reset();

    const long long n_old = static_cast<long long>(settled.radius.size());
    ParticleInput placed = settled;
    // breakable grains of a dense block are placed as the discs they are inscribed in, and meshed after the placement:
    // (index in placed, index in fresh, block)
    struct Pending {
      long long at, i;
      std::size_t m;
    };
    std::vector<Pending> pending;
    // grain i of the stage's generation: the outline on the disc's circle, about its centre (x, y)
    auto add_grain = [&](ParticleInput& to, std::size_t m, long long i, double x, double y) {
      const BlockPrep::Breakable& k = *s.prep[members[m]].breakable;
      const int span = k.corners_hi - k.corners_lo + 1;
      const int n = k.corners_lo + static_cast<int>(hash_uniform(seed, static_cast<std::uint64_t>(i), 198) * span) % span;
      pad_shapes(to);
      append_bonded_grain(to, mesh_grain(random_convex_outline(n, k.irregularity, fresh.radius[i], seed, i)), {x, y}, gen.blocks[m].material, k.k_normal,
                          k.k_shear, k.bond);
    };
    // where each block's particles begin in placed (pebbles of clumps, triangles of breakable grains), and end
    std::vector<long long> block_begin;
    {  // the stage's grains: discs (spheres) as generated, or clumps of the block's templates at the generated centres
      long long first = 0;
      for (std::size_t m = 0; m < members.size(); ++m) {
        block_begin.push_back(static_cast<long long>(placed.radius.size()));
        const BlockPrep& bp = s.prep[members[m]];
        const long long count = gen.blocks[m].count;
        for (long long i = first; i < first + count; ++i) {
          const std::vector<int>* t = bp.templates_at(2.0 * fresh.radius[i]);
          if (bp.breakable && bp.dense) {
            pending.push_back({static_cast<long long>(placed.radius.size()), i, m});
            append(placed, fresh, D, 0u, i, i + 1);
          } else if (bp.breakable) {
            add_grain(placed, m, i, fresh.x[i * D], fresh.x[i * D + 1]);
          } else if (!t)
            append(placed, fresh, D, 0u, i, i + 1);
          else
            append_clump(placed, s.templates[(*t)[(i - first) % static_cast<long long>(t->size())]], &fresh.x[i * D], 2.0 * fresh.radius[i],
                         gen.blocks[m].material, ec, seed, i);
        }
        first += count;
      }
      block_begin.push_back(static_cast<long long>(placed.radius.size()));
      pad_shapes(placed);
    }
    if (!placed.nvert.empty()) {  // settled polygon grains (or lattice ones) are in the placement: its step must suit them
      double limit = 0;
      out.step_changed = fit_polygon_step(s, placed, limit, quiet) || out.step_changed;
      out.polygon_step_limit = std::min(out.polygon_step_limit, limit);
    }
    bool any_dense = false;
    {
      // lattice blocks of the stage stay where they are while it is placed (a breakable block's grains are their
      // triangles)
      for (std::size_t m = 0; m < members.size(); ++m) {
        const bool dense = s.prep[members[m]].dense;
        any_dense = any_dense || dense;
        if (!dense) std::fill(placed.flags.begin() + block_begin[m], placed.flags.begin() + block_begin[m + 1], kFlagFixed);
      }
    }
    if (any_dense) {
      const DensePlacement dp = place_dense(s, gen, members, placed, n_old, seed, stage, quiet);
      IEngine* eng = dp.engine.get();
      const PlacementSpec& P = s.placement;
      const HostSnapshot done = eng->snapshot();
      for (long long i = n_old; i < done.n; ++i)
        for (int d = 0; d < D; ++d) placed.x[i * D + d] = done.x[i * D + d];
      if (!pending.empty()) {  // the placed discs of breakable blocks become their grains, after every other particle
        std::vector<char> is_pending(placed.radius.size(), 0);
        for (const Pending& p : pending) is_pending[p.at] = 1;
        ParticleInput meshed;
        keep_particles(meshed, placed, is_pending, D);
        for (const Pending& p : pending) add_grain(meshed, p.m, p.i, placed.x[p.at * D], placed.x[p.at * D + 1]);
        pad_shapes(meshed);
        placed = std::move(meshed);
        double limit = 0;
        out.step_changed = fit_polygon_step(s, placed, limit, quiet) || out.step_changed;
        out.polygon_step_limit = std::min(out.polygon_step_limit, limit);
      }
      if (placed.bodies.count() > 0) {  // and the clumps' poses (the pebbles' positions follow from them)
        const BodySnapshot bs = eng->bodies();
        placed.bodies.x = bs.x;
        placed.bodies.q = bs.q;
      }
      for (std::size_t m = 0; m < members.size(); ++m) {
        if (!s.prep[members[m]].dense) continue;
        PlacementReport r;
        r.block = s.prep[members[m]].name;
        r.stage = stage;
        r.particles = gen.blocks[m].count;
        Box box;  // every particle of the region, a mixture's both parts and earlier stages' included
        box.lo = gen.blocks[m].lo;
        box.hi = gen.blocks[m].hi;
        r.solid_fraction = 1.0 - eng->layer_porosity({box})[0];
        r.max_overlap = dp.overlap;
        r.cycles = dp.cycles + static_cast<long long>(P.increments) * P.cycles;
        r.dt = dp.dt;
        out.placements.push_back(r);
        if (!quiet)
          fmt::print("placement: {} (stage {}): {} particles at solid fraction {:.4f}, largest overlap {:.2g} of r_min after {} steps of {:.4g} s\n",
                     r.block, stage, r.particles, r.solid_fraction, r.max_overlap, r.cycles, r.dt);
      }
    }
    std::fill(placed.flags.begin(), placed.flags.end(), 0u);
    if (stage == nstages - 1 && !s.tamping) {
      out.particles = placed;
      break;
    }
    // settle this stage under gravity in the scene's container before the next one fills what it leaves free
    int plate = 0;
    auto eng = stage_deposition_engine(s, plate);
    eng->set_particles(placed);
    settle(*eng, s, fmt::format("stage {} deposition", stage), quiet);
    if (!quiet) fmt::print("stage {} settled at t = {:.4f} s ({} particles)\n", stage, eng->time(), eng->num_particles());
    if (s.tamping) out.tampings.push_back(tamp_layer(*eng, s, plate, tamping_footprint(s), container_floor(ec), stage, quiet));
    out.stage_settle_time.push_back(eng->time());
    out.stages_done = stage + 1;
    if (!ck.file.empty()) write_stage_checkpoint(ck, s, stage, out, *eng, wall_before + wall_seconds_now() - w0);
    if (stage == nstages - 1) {  // tamped: the run's deposition only settles it again
      out.particles = ParticleInput{};
      append(out.particles, *eng, D, 0u);
      break;
    }
    if (!ck.file.empty() && ck.stop_at_wall > 0.0 && wall_seconds_now() >= ck.stop_at_wall) {  // the stages so far, free
      out.stopped = true;
      append(out.particles, *eng, D, 0u);
      break;
    }
    settled = ParticleInput{};
    append(settled, *eng, D, kFlagFixed);
  }
  out.wall_seconds = wall_before + wall_seconds_now() - w0;
  return out;
}

FrictionSearch find_deposition_friction(IEngine& e, const Scene& s, bool quiet) {
  const DepositionSpec& dep = s.deposition;
  const EngineConfig& ec = e.config();
  const EngineState start = e.save_state();
  auto trial = make_engine(ec, needs_of(ec));
  const double target = *dep.target_porosity, tol = dep.porosity_tolerance;
  FrictionSearch out;
  // one deposition as the run makes it: its damping, table and settle checks at the same steps
  auto deposit = [&](double mu) {
    trial->load_state(start);
    trial->set_local_damping(dep.local_damping);
    std::vector<ContactParams> table = ec.table;
    for (auto& c : table) {
      c.mu = mu;
      if (dep.dashpot_mode) c.dashpot_mode = *dep.dashpot_mode;
    }
    trial->set_contact_table(table);
    const double t0 = trial->time();
    settle(*trial, s, fmt::format("deposition at friction {:.4g} (deposition.target_porosity)", mu), true);
    FrictionTrial t{mu, bed_porosity(*trial, s), trial->time() - t0};
    out.trials.push_back(t);
    if (!quiet)
      fmt::print("[porosity servo] trial {}: friction {:.4f} settles at porosity {:.4f} (target {:.4f} +- {:g}) in {:.3f} s\n", out.trials.size(), mu,
                 t.porosity, target, tol, t.settle_time);
    return t.porosity;
  };
  auto done = [&](double mu, double n) {
    out.friction = mu;
    out.porosity = n;
    return std::abs(n - target) <= tol;
  };
  double lo = dep.friction_range[0], hi = dep.friction_range[1];
  double n_lo = deposit(lo);
  if (done(lo, n_lo)) return out;
  if (target < n_lo)
    throw SimulationError(fmt::format("{}: deposition.target_porosity = {:g} is below the lowest porosity reached, {:.4f} at friction {:g} (the lower "
                                      "end of deposition.friction_range): the recipe cannot pack this bed that densely",
                                      s.path, target, n_lo, lo));
  double n_hi = deposit(hi);
  if (done(hi, n_hi)) return out;
  if (target > n_hi)
    throw SimulationError(fmt::format("{}: deposition.target_porosity = {:g} is above the highest porosity reached, {:.4f} at friction {:g} (the upper "
                                      "end of deposition.friction_range): raise it",
                                      s.path, target, n_hi, hi));
  for (int k = 2; k < dep.max_trials; ++k) {
    // regula falsi, kept off the ends of the bracket (the porosity is not a smooth function of the friction)
    const double f = std::clamp((target - n_lo) / (n_hi - n_lo), 0.2, 0.8);
    const double mu = lo + f * (hi - lo);
    const double n = deposit(mu);
    if (done(mu, n)) return out;
    if (n < target) {
      lo = mu;
      n_lo = n;
    } else {
      hi = mu;
      n_hi = n;
    }
  }
  const auto best = *std::min_element(out.trials.begin(), out.trials.end(), [&](const FrictionTrial& a, const FrictionTrial& b) {
    return std::abs(a.porosity - target) < std::abs(b.porosity - target);
  });
  throw SimulationError(fmt::format("{}: deposition.target_porosity = {:g} +- {:g} not reached in deposition.max_trials = {}: closest porosity {:.4f} at "
                                    "friction {:.4g}; the porosity between frictions {:.4g} ({:.4f}) and {:.4g} ({:.4f}) jumps past the target: "
                                    "raise porosity_tolerance or max_trials",
                                    s.path, target, tol, dep.max_trials, best.porosity, best.friction, lo, n_lo, hi, n_hi));
}

void write_packing(const std::string& path, const HostSnapshot& s, const std::vector<std::string>& materials, const std::string& origin) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(fmt::format("cannot write the packing file {}", path));
  const int D = s.dim;
  f << fmt::format("# rollerdem packing: {} particles, {}D, from {}\n# {} r (m) material\n", s.n, D, origin, D == 2 ? "x y" : "x y z");
  for (int i = 0; i < s.n; ++i) {
    for (int d = 0; d < D; ++d) f << fmt::format("{:.17g} ", s.x[static_cast<std::size_t>(i) * D + d]);
    f << fmt::format("{:.17g} {}\n", s.radius[i], materials.at(static_cast<std::size_t>(s.material[i])));
  }
  if (!f) throw std::runtime_error(fmt::format("writing the packing file {} failed", path));
}

}  // namespace rd
