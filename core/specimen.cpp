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
#include "core/simulation.hpp"
#include "kernels/particles.hpp"  // hash_uniform
#include "kernels/shape.hpp"

namespace rd {

namespace {

// The volume of a grain of diameter d (2D: area x thickness): the mass of unit density.
double grain_volume(double d, int dim, double thickness) {
  double v, inertia;
  ball_mass_inertia(dim, 1.0, 0.5 * d, thickness, v, inertia);
  return v;
}

double wall_seconds_now() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

double region_volume(const GenerationSpec& g, int dim, double thickness) {
  double v = dim == 2 ? thickness : 1.0;
  for (int d = 0; d < dim; ++d) v *= g.hi[d] - g.lo[d];
  return v;
}

// Appends particles [begin, end) (id order; end < 0: all) of a snapshot to `in`, at rest, with the given flags, as
// free particles.
void append(ParticleInput& in, const HostSnapshot& s, int dim, unsigned flags, long long begin = 0, long long end = -1) {
  if (end < 0) end = s.n;
  const auto n = static_cast<std::size_t>(end - begin);
  in.x.insert(in.x.end(), s.x.begin() + begin * dim, s.x.begin() + end * dim);
  in.v.resize(in.v.size() + n * dim, 0.0);
  in.w.resize(in.w.size() + n * (dim == 2 ? 1 : 3), 0.0);
  in.radius.insert(in.radius.end(), s.radius.begin() + begin, s.radius.begin() + end);
  in.material.insert(in.material.end(), s.material.begin() + begin, s.material.begin() + end);
  in.flags.resize(in.flags.size() + n, flags);
  if (!in.body.empty()) in.body.resize(in.radius.size(), -1);
}

// Appends the engine's particles (id order) at rest with the given flags, and its clumps as bodies at rest in their
// present poses.
void append(ParticleInput& in, IEngine& e, int dim, unsigned flags) {
  const HostSnapshot s = e.snapshot();
  const std::size_t n0 = in.radius.size();
  const long long b0 = in.bodies.count();
  append(in, s, dim, flags);
  if (s.body.empty()) return;
  if (flags & kFlagFixed) throw std::logic_error("specimen: clumps cannot be held fixed");
  in.body.resize(n0, -1);
  for (long long b : s.body) in.body.push_back(b < 0 ? -1 : b + b0);
  const BodySnapshot bs = e.bodies();
  const int R = dim == 2 ? 1 : 3;
  BodyInput& B = in.bodies;
  B.x.insert(B.x.end(), bs.x.begin(), bs.x.end());
  B.v.resize(B.v.size() + bs.n * dim, 0.0);
  B.q.insert(B.q.end(), bs.q.begin(), bs.q.end());
  B.w.resize(B.w.size() + bs.n * R, 0.0);
  B.mass.insert(B.mass.end(), bs.mass.begin(), bs.mass.end());
  B.inertia.insert(B.inertia.end(), bs.inertia.begin(), bs.inertia.end());
}

// Appends a clump of template t at size d centred (centre of mass) at X, at rest, turned at random by (seed, id): 2D
// by an angle uniform in [0, 2 pi), 3D by a uniform random unit quaternion (Shoemake 1992).
void append_clump(ParticleInput& in, const ClumpTemplate& t, const double* X, double d, int material, const EngineConfig& ec, std::uint64_t seed,
                  long long id) {
  const int D = ec.dim, R = D == 2 ? 1 : 3;
  const auto u = [&](std::uint64_t stream) { return hash_uniform(seed, static_cast<std::uint64_t>(id), stream); };
  double q[4] = {0, 0, 0, 0}, rot[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  if (D == 2) {
    q[0] = 2.0 * M_PI * u(300);
    rot[0][0] = rot[1][1] = std::cos(q[0]);
    rot[1][0] = std::sin(q[0]);
    rot[0][1] = -rot[1][0];
  } else {
    const double u1 = u(300), u2 = 2.0 * M_PI * u(301), u3 = 2.0 * M_PI * u(302);
    const double w = std::sqrt(u1) * std::cos(u3), x = std::sqrt(1 - u1) * std::sin(u2), y = std::sqrt(1 - u1) * std::cos(u2), z = std::sqrt(u1) * std::sin(u3);
    q[0] = w, q[1] = x, q[2] = y, q[3] = z;
    const double m[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                            {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                            {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) rot[a][b] = m[a][b];
  }
  const long long body = in.bodies.count();
  in.body.resize(in.radius.size(), -1);
  for (std::size_t k = 0; k < t.radius.size(); ++k) {
    for (int a = 0; a < D; ++a) {
      double o = 0;
      for (int b = 0; b < D; ++b) o += rot[a][b] * t.offset[k][b];
      in.x.push_back(X[a] + d * o);
    }
    in.v.resize(in.v.size() + D, 0.0);
    in.w.resize(in.w.size() + R, 0.0);
    in.radius.push_back(d * t.radius[k]);
    in.material.push_back(material);
    in.flags.push_back(0u);
    in.body.push_back(body);
  }
  const double rho = ec.density[material] * (D == 2 ? ec.thickness : 1.0);
  BodyInput& B = in.bodies;
  B.x.insert(B.x.end(), X, X + D);
  B.v.resize(B.v.size() + D, 0.0);
  B.q.insert(B.q.end(), q, q + 4);
  B.w.resize(B.w.size() + R, 0.0);
  B.mass.push_back(rho * t.volume * std::pow(d, D));
  for (int a = 0; a < 3; ++a) B.inertia.push_back(rho * t.inertia[a] * std::pow(d, D + 2));
}

// Settles the engine's bed as the run's deposition does (Simulation::advance_to): settle checks at step multiples of
// deposition.check_interval, from min_time on, until the mean kinetic energy per particle is below ke_per_particle.
// Throws SimulationError naming `what` when it becomes unstable or has not settled within max_time.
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

// The planes closing a block's region.
void add_box_walls(std::vector<WallSpec>& walls, const GenerationSpec& g, int dim, const std::string& block) {
  for (const WallSpec& w : box_planes(g.lo, g.hi, dim, g.material)) walls.push_back(w);
  if (walls.size() > static_cast<std::size_t>(kMaxWalls))
    throw SceneError(fmt::format("[[particles]] '{}': the dense placement closes each dense block of a stage by {} planes, at most {} in all: "
                                 "put dense blocks into fewer stages' blocks or merge their regions",
                                 block, 2 * dim, kMaxWalls));
}

// The plate's area with [tamping]: the horizontal extent of every block's region (the container's cross-section).
Box tamping_footprint(const Scene& s) {
  Box b;
  const int V = s.engine.dim - 1;
  for (int a = 0; a < V; ++a) {
    b.lo[a] = std::numeric_limits<double>::infinity();
    b.hi[a] = -b.lo[a];
    for (const auto& g : s.engine.blocks) {
      b.lo[a] = std::min(b.lo[a], g.lo[a]);
      b.hi[a] = std::max(b.hi[a], g.hi[a]);
    }
  }
  return b;
}

// The container's bottom: the highest plane facing up, or the domain's bottom.
double container_floor(const EngineConfig& ec) {
  const int V = ec.dim - 1;
  double floor = -std::numeric_limits<double>::infinity();
  for (const auto& w : ec.walls)
    if (w.type == WallSpec::Type::plane && w.normal[V] > 0.99) floor = std::max(floor, w.point[V]);
  return std::isfinite(floor) ? floor : ec.domain_lo[V];
}

}  // namespace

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

TampingReport tamp_layer(IEngine& e, const Scene& s, int plate, const Box& footprint, double floor, int stage, bool quiet) {
  const TampingSpec& T = *s.tamping;
  const EngineConfig& ec = e.config();
  const int D = ec.dim, V = D - 1;
  const double dt = ec.dt;
  double area = D == 2 ? ec.thickness : 1.0;
  for (int a = 0; a < V; ++a) area *= footprint.hi[a] - footprint.lo[a];
  Box column = footprint;  // the container's whole height
  column.lo[V] = ec.domain_lo[V];
  column.hi[V] = ec.domain_hi[V];
  TampingReport r;
  r.stage = stage;
  r.top_before = e.box_stats({column}, true)[0].top;
  r.porosity_before = bed_porosity(e, s);
  r.bed_height = r.top_before - floor;
  const double t0 = e.time();
  const std::string what = fmt::format("stage {} tamping", stage);
  std::array<double, 3> pos = ec.walls[plate].point, vel{};
  pos[V] = r.top_before;
  // the plate turns down at z_up and up at z_low; with max_pressure, z_low is where the pressure reaches it and the
  // next z_up is stroke above that
  double z = r.top_before, z_up = r.top_before, dir = -1.0, peak = 0.0;
  const bool capped = T.max_pressure > 0;
  r.min_peak_pressure = std::numeric_limits<double>::infinity();
  const long long every = std::max<long long>(1, std::llround(s.check_interval / dt));
  double next_print = wall_seconds_now() + s.progress_interval;
  auto pressure = [&] { return e.wall_forces()[3 * plate + V] / area; };  // the particles push the plate up
  auto stroke_done = [&] {
    ++r.strokes;
    if (peak > 0) {  // strokes that touched the bed
      r.min_peak_pressure = std::min(r.min_peak_pressure, peak);
      r.max_peak_pressure = std::max(r.max_peak_pressure, peak);
    }
    peak = 0.0;
  };
  e.set_record_wall_forces(true);
  for (long long step = 1;; ++step) {
    const double p = step > 1 ? pressure() : 0.0;
    peak = std::max(peak, p);
    if (dir < 0 && (capped ? p >= T.max_pressure || z <= floor : z <= z_up - T.stroke)) {
      dir = 1.0;
      if (capped) z_up = z + T.stroke;
      stroke_done();
    } else if (dir > 0 && z >= z_up) {
      if (e.time() - t0 >= T.duration) break;
      dir = -1.0;
    }
    z = std::clamp(z + dir * T.speed * dt, capped ? floor : z_up - T.stroke, z_up);
    pos[V] = z;
    vel[V] = dir * T.speed;
    e.set_wall_state(plate, pos, vel, {0, 0, 0});
    e.run(1);
    if (step % every == 0) {
      const Diagnosis dg = e.diagnose();
      if (!dg.ok)
        throw SimulationError(fmt::format("{}: {} became unstable at t = {:.4g} s ({} non-finite, {} outside the domain; particle id {}): lower "
                                          "tamping.speed or tamping.max_pressure, or the time step",
                                          s.path, what, e.time(), dg.non_finite, dg.outside, dg.worst_id));
      if (!quiet && wall_seconds_now() >= next_print) {
        next_print = wall_seconds_now() + s.progress_interval;
        fmt::print("[{}] t = {:.3f} / {:g} s, stroke {}, plate {:.2f} mm below the start, pressure {:.4g} kPa\n", what, e.time() - t0, T.duration,
                   r.strokes + 1, 1e3 * (r.top_before - z), 1e-3 * p);
      }
    }
  }
  if (!std::isfinite(r.min_peak_pressure)) r.min_peak_pressure = 0.0;
  pos[V] = ec.domain_hi[V];  // parked out of the way
  e.set_wall_state(plate, pos, {0, 0, 0}, {0, 0, 0});
  settle(e, s, fmt::format("stage {} settling after tamping", stage), quiet);
  r.time = e.time() - t0;
  r.top_after = e.box_stats({column}, true)[0].top;
  r.porosity = bed_porosity(e, s);
  const MeanGrain g = mean_grain(s);
  if (r.min_peak_pressure > 0 && r.bed_height > 0)
    // 3D: m / (p d) as eq. 3 prints it; 2D: m / (p t), the disc's mass per its thickness t over the pressure
    r.max_inertial_number = T.speed / r.bed_height * std::sqrt(g.mass / (r.min_peak_pressure * (D == 3 ? g.diameter : ec.thickness)));
  if (!quiet)
    fmt::print("stage {} tamped: {} strokes, peak plate pressure {:.4g}-{:.4g} kPa, inertial number at the least {:.3g}; top {:.2f} -> {:.2f} mm, "
               "porosity {:.4f} -> {:.4f}\n",
               stage, r.strokes, 1e-3 * r.min_peak_pressure, 1e-3 * r.max_peak_pressure, r.max_inertial_number, 1e3 * r.top_before, 1e3 * r.top_after,
               r.porosity_before, r.porosity);
  return r;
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
      for (int k : *t) factors.push_back(s.templates[k].ball_ratio());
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

void count_gradations(Scene& s) {
  int nstages = 0;
  for (const auto& b : s.prep) nstages = std::max(nstages, b.stage + 1);
  for (int stage = 0; stage < nstages; ++stage) {
    long long offset = 0;  // ids in the stage's generation, blocks in scene order (as prepare_specimen generates)
    for (std::size_t k = 0; k < s.prep.size(); ++k) {
      if (s.prep[k].stage != stage) continue;
      if (s.prep[k].gradation) count_gradation(s, k, stage_seed(s, stage), offset);
      offset += s.engine.blocks[k].count;
    }
  }
}

bool needs_preparation(const Scene& s) {
  if (s.tamping) return true;
  for (const auto& b : s.prep)
    if (b.stage > 0 || b.dense || b.gradation) return true;
  return false;
}

PreparedSpecimen prepare_specimen(Scene& s, bool quiet) {
  const double w0 = wall_seconds_now();
  const EngineConfig& ec = s.engine;
  const int D = ec.dim;
  PreparedSpecimen out;
  int nstages = 0;
  for (const auto& b : s.prep) nstages = std::max(nstages, b.stage + 1);
  ParticleInput settled;  // every earlier stage, at rest
  count_gradations(s);
  for (int stage = 0; stage < nstages; ++stage) {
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
    {  // the stage's grains: discs (spheres) as generated, or clumps of the block's templates at the generated centres
      long long first = 0;
      for (std::size_t m = 0; m < members.size(); ++m) {
        const BlockPrep& bp = s.prep[members[m]];
        const long long count = gen.blocks[m].count;
        for (long long i = first; i < first + count; ++i) {
          const std::vector<int>* t = bp.templates_at(2.0 * fresh.radius[i]);
          if (!t) append(placed, fresh, D, 0u, i, i + 1);
          else
            append_clump(placed, s.templates[(*t)[(i - first) % static_cast<long long>(t->size())]], &fresh.x[i * D], 2.0 * fresh.radius[i],
                         gen.blocks[m].material, ec, seed, i);
        }
        first += count;
      }
    }
    bool any_dense = false;
    {
      auto first = placed.flags.begin() + n_old;  // lattice blocks of the stage stay where they are while it is placed
      for (std::size_t m = 0; m < members.size(); ++m) {
        const bool dense = s.prep[members[m]].dense;
        any_dense = any_dense || dense;
        if (!dense) std::fill(first, first + gen.blocks[m].count, kFlagFixed);
        if (s.prep[members[m]].clumps()) break;  // the parser allows clumps only with every block dense
        first += gen.blocks[m].count;
      }
    }
    if (any_dense) {
      EngineConfig pe = ec;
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
      auto eng = make_engine(pe, needs_of(pe));
      eng->set_particles(placed);
      double rmin = std::numeric_limits<double>::infinity();  // the smallest disc, or pebble at the smallest grain size
      for (std::size_t m = 0; m < members.size(); ++m) {
        double f = 1.0;
        for (const auto& sh : s.prep[members[m]].shapes)
          for (int k : sh.templates) f = std::min(f, 2.0 * s.templates[k].min_radius);
        rmin = std::min(rmin, f * gen.blocks[m].rmin());
      }
      const PlacementSpec& P = s.placement;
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
          throw SimulationError(fmt::format("{}: stage {}: the dense placement became unstable while {} ({} particles non-finite; particle id "
                                            "{}): raise placement.initial_scale (smaller initial overlaps) or lower the time step",
                                            s.path, stage, what, dg.non_finite, dg.worst_id));
        if (!quiet && wall_seconds_now() >= next_print) {
          next_print = wall_seconds_now() + s.progress_interval;
          fmt::print("[placement] stage {}: {}, step {}, largest overlap {:.3g} of r_min\n", stage, what, eng->steps_done(), worst());
        }
      };
      eng->scale_radii(P.initial_scale);
      const double f = std::pow(1.0 / P.initial_scale, 1.0 / P.increments);
      for (int k = 0; k < P.increments; ++k) {
        cycle("growing");
        // the last increment sets the scale to 1 up to rounding; the radii handed on are the generated ones
        eng->scale_radii(f);
      }
      long long cycles = 0;
      double ov = worst();
      while (ov >= P.overlap) {
        if (cycles >= P.max_cycles) {
          double fill = 0.0;
          for (std::size_t m = 0; m < members.size(); ++m) fill = std::max(fill, s.prep[members[m]].fill_volume / region_volume(gen.blocks[m], D, ec.thickness));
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
              ov < P.overlap ? fmt::format("the lowest porosity reached with the criterion met is {:.4f} (solid fraction {:.4f}, radii shrunk by {:.1f} %)",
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
      const HostSnapshot done = eng->snapshot();
      for (long long i = n_old; i < done.n; ++i)
        for (int d = 0; d < D; ++d) placed.x[i * D + d] = done.x[i * D + d];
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
        r.max_overlap = ov;
        r.cycles = cycles + static_cast<long long>(P.increments) * P.cycles;
        out.placements.push_back(r);
        if (!quiet)
          fmt::print("placement: {} (stage {}): {} particles at solid fraction {:.4f}, largest overlap {:.2g} of r_min after {} steps\n",
                     r.block, stage, r.particles, r.solid_fraction, r.max_overlap, r.cycles);
      }
    }
    std::fill(placed.flags.begin(), placed.flags.end(), 0u);
    if (stage == nstages - 1 && !s.tamping) {
      out.particles = placed;
      break;
    }
    // settle this stage under gravity in the scene's container before the next one fills what it leaves free
    EngineConfig de = ec;
    de.kernel = "auto";
    de.table = deposition_table(s);
    de.local_damping = s.deposition.local_damping;
    de.track_energy = false;
    const int plate = static_cast<int>(de.walls.size());
    if (s.tamping) {  // parked at the domain's top until the stage has settled
      WallSpec w;
      w.type = WallSpec::Type::plane;
      w.point = {0.5 * (ec.domain_lo[0] + ec.domain_hi[0]), 0.5 * (ec.domain_lo[1] + ec.domain_hi[1]), 0.0};
      w.point[D - 1] = ec.domain_hi[D - 1];
      w.normal[D - 1] = -1.0;
      w.material = s.tamping->material;
      de.walls.push_back(w);
    }
    auto eng = make_engine(de, needs_of(de));
    eng->set_particles(placed);
    settle(*eng, s, fmt::format("stage {} deposition", stage), quiet);
    if (!quiet) fmt::print("stage {} settled at t = {:.4f} s ({} particles)\n", stage, eng->time(), eng->num_particles());
    if (s.tamping) out.tampings.push_back(tamp_layer(*eng, s, plate, tamping_footprint(s), container_floor(ec), stage, quiet));
    out.stage_settle_time.push_back(eng->time());
    if (stage == nstages - 1) {  // tamped: the run's deposition only settles it again
      out.particles = ParticleInput{};
      append(out.particles, *eng, D, 0u);
      break;
    }
    settled = ParticleInput{};
    append(settled, *eng, D, kFlagFixed);
  }
  out.wall_seconds = wall_seconds_now() - w0;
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
