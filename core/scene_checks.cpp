#include "core/scene_checks.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/roller.hpp"

namespace rd {

TimestepChoice check_scene(const Scene& scene) {
  const EngineConfig& ec = scene.engine;
  TimestepChoice c;
  std::vector<BlockClumps> clumps(scene.prep.size());
  for (std::size_t b = 0; b < scene.prep.size() && b < ec.blocks.size(); ++b) {
    const BlockPrep& bp = scene.prep[b];
    // every template at the least and largest size of the block's grains its shape takes
    const double dlo = 2.0 * ec.blocks[b].rmin(), dhi = 2.0 * ec.blocks[b].rmax();
    for (const auto& sh : bp.shapes) {
      const double lo = std::max(dlo, sh.d_lo), hi = std::min(dhi, sh.d_hi);
      if (!(hi >= lo)) continue;
      for (int k : sh.templates) clumps[b].templates.push_back({&scene.templates[k], lo, hi});
    }
    // discs too unless one shape covers every size of the block
    clumps[b].discs = !(bp.templates_at(dlo) && bp.templates_at(dhi * (1 - 1e-12)) && bp.shapes.size() == 1);
  }
  c.report = estimate_timestep(ec, scene.hertz_velocity, clumps);
  const TimestepReport& ts = c.report;
  c.summary = fmt::format(
      "dense-bed limit {:.4g} s ({:.3g} x the hard stability limit of one contact, {:.4g} s, set by {}), recommended {:.4g} s (PFC per-body "
      "rule, typical coordination), seed 004 eq. 8 {:.4g} s",
      ts.bed_limit, ts.bed_limit / ts.hard_limit, ts.hard_limit, ts.limiting, ts.recommended, ts.seed004);
  if (scene.dt_auto) {
    c.dt = scene.dt_safety * std::min(ts.recommended, ts.bed_limit);
  } else {
    c.dt = scene.dt_fixed;
    if (scene.dt_limit_contact && c.dt > ts.hard_limit)
      throw SceneError(fmt::format("{}: key 'run.dt' = {:g} s is above the hard stability limit of one contact ({}); use run.dt <= {:.4g} s or \"auto\"",
                                   scene.path, c.dt, c.summary, ts.hard_limit));
    if (!scene.dt_limit_contact && c.dt > ts.bed_limit)
      throw SceneError(fmt::format("{}: key 'run.dt' = {:g} s is above the {}; the energy of dense beds was measured growing from 0.58 x the "
                                   "hard limit (docs/stability.md); use run.dt <= {:.4g} s or \"auto\" (or run.dt_limit = \"contact\" to accept it)",
                                   scene.path, c.dt, c.summary, ts.bed_limit));
  }
  // A step that is not a number, or a run of no steps or of more than anyone can wait for, is refused here
  // instead of "done" after 0 steps (an overflowing time / dt rounds to zero steps).
  if (!(c.dt > 0.0) || !std::isfinite(c.dt))
    throw SceneError(fmt::format("{}: the time step is {:g} s, not a usable step ({}): check the densities, radii and stiffnesses{}", scene.path,
                                 c.dt, c.summary, scene.dt_auto ? "" : " and run.dt"));
  // subject: the key and the duration it sets, as the message shows them
  auto steps_of = [&](double t, const std::string& subject, const std::string& what) {
    const double n = t / c.dt;
    if (!(n <= kMaxSteps))
      throw SceneError(fmt::format("{}: {} is {:.3g} steps of {:.4g} s: allowed at most {:.0e} steps ({})", scene.path, subject, n, c.dt, kMaxSteps,
                                   what));
    if (t > 0.0 && n < 1.0)
      throw SceneError(fmt::format("{}: {} is shorter than one time step ({:.4g} s): it would run no step", scene.path, subject, c.dt));
  };
  auto key_is = [](const std::string& key, double t) { return fmt::format("key '{}' = {:g} s", key, t); };
  steps_of(scene.run_time, key_is("run.time", scene.run_time), "the run after deposition");
  if (scene.deposition.enabled) steps_of(scene.deposition.max_time, key_is("deposition.max_time", scene.deposition.max_time), "the deposition");
  if (scene.roller)
    steps_of(scene.roller->schedule_end(), fmt::format("key 'roller.velocity': the roller's schedule of {:g} s", scene.roller->schedule_end()),
             "its legs at this velocity");
  if (c.dt > ts.recommended)
    c.warnings.push_back(fmt::format("run.dt = {:.4g} s is above the recommended {:.4g} s: stable, but contacts are resolved coarsely", c.dt,
                                     ts.recommended));
  if (scene.roller && scene.roller->frame_mass > 0 && scene.roller->frame_inertia) {
    // the drum-frame coupling is one more spring-dashpot: its own stability limit
    const RollerSpec& r = *scene.roller;
    const double inv = 1.0 / r.mass + 1.0 / r.frame_mass;
    const double omega = std::sqrt(r.k_df * inv);
    const double beta = r.c_df * inv / (2.0 * omega);
    const double limit = stability_limit(omega, beta);
    if (c.dt > limit)
      throw SceneError(fmt::format("{}: key 'roller.coupling_stiffness' = {:g} N/m: the drum-frame spring needs dt <= {:.4g} s, the run uses {:.4g} s",
                                   scene.path, r.k_df, limit, c.dt));
  }
  if (scene.roller) {
    // a corner on a support: a spring-dashpot against the body's mass, reduced by its rotation about the centre
    const RollerSpec& r = *scene.roller;
    const double l = r.reach(), inertia = r.shape_inertia();
    const double m_eff = 1.0 / (1.0 / r.mass + l * l / inertia);
    for (std::size_t k = 0; k < r.supports.size(); ++k) {
      const SupportSpec& sp = r.supports[k];
      const double omega = std::sqrt(sp.stiffness / m_eff);
      const double beta = sp.damping_ratio * std::sqrt(r.mass / m_eff);
      const double limit = stability_limit(omega, beta);
      if (c.dt > limit)
        throw SceneError(fmt::format("{}: key 'roller.support[{}].stiffness' = {:g} N/m: the support contact needs dt <= {:.4g} s, the run uses {:.4g} s",
                                     scene.path, k, sp.stiffness, limit, c.dt));
    }
  }
  return c;
}

std::string describe(const Scene& scene, const TimestepChoice& c) {
  std::string s = fmt::format("time step: {:.4g} s ({}); {}\n", c.dt, scene.dt_auto ? fmt::format("auto, safety {:g}", scene.dt_safety) : "fixed",
                              c.summary);
  for (const std::string& w : c.warnings) s += fmt::format("warning: {}\n", w);
  for (const ClumpTemplate& t : scene.templates) {
    s += fmt::format("template {}: {} pebbles (radii {:.4g}-{:.4g} of the least width), solid {:.5g} at unit size from the {}, pebbles' sum {:.5g}, "
                     "aspect ratio {:.3f}",
                     t.name, t.radius.size(), t.min_radius, t.max_radius, t.volume, t.mass_from, t.pebble_volume, t.aspect_ratio);
    if (!t.outline.empty()) s += fmt::format(", pebbles cover {:.4f} of the outline", t.covered_fraction);
    s += "\n";
  }
  return s;
}

}  // namespace rd
