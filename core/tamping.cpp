// [tamping]: a plate's strokes on each deposited layer (seed 004 sec. 3.1; core/specimen.hpp TampingSpec).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/measurements.hpp"
#include "core/simulation.hpp"
#include "core/specimen_detail.hpp"

namespace rd {

using namespace specimen_detail;

namespace specimen_detail {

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

double container_floor(const EngineConfig& ec) {
  const int V = ec.dim - 1;
  double floor = -std::numeric_limits<double>::infinity();
  for (const auto& w : ec.walls)
    if (w.type == WallSpec::Type::plane && w.normal[V] > 0.99) floor = std::max(floor, w.point[V]);
  return std::isfinite(floor) ? floor : ec.domain_lo[V];
}

}  // namespace specimen_detail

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
        std::fflush(stdout);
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

}  // namespace rd
