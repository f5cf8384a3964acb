#include "core/calibration.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/io/h5_writer.hpp"
#include "core/recorder.hpp"
#include "core/scene.hpp"
#include "core/scene_checks.hpp"
#include "core/simulation.hpp"
#include "core/specimen.hpp"
#include "kernels/shape.hpp"
#include "rollerdem_version.hpp"

namespace rd {

namespace {

constexpr double kDeg = 180.0 / M_PI;

// The servo walls of a specimen box: wall 2a is the lower face along axis a (inward normal +e_a), 2a + 1 the upper.
class ServoBox {
 public:
  ServoBox(IEngine& e, const CalibrationSpec& c, const ContactParams& wall_contact, double mean_radius, double mean_mass)
      : e_(e), c_(c), kc_(wall_contact), r_(mean_radius), m_(mean_mass), dim_(e.config().dim), nw_(2 * e.config().dim) {}

  // The box the walls close now (m).
  Box box() const {
    Box b;
    for (int a = 0; a < dim_; ++a) {
      b.lo[a] = e_.wall_position(2 * a)[a];
      b.hi[a] = e_.wall_position(2 * a + 1)[a];
    }
    return b;
  }
  // Box extents along each axis (m).
  std::array<double, 3> extents() const {
    std::array<double, 3> L{1, 1, 1};
    for (int a = 0; a < dim_; ++a) L[a] = e_.wall_position(2 * a + 1)[a] - e_.wall_position(2 * a)[a];
    return L;
  }
  double area(int w, const std::array<double, 3>& L) const {
    const int a = w / 2;
    double A = dim_ == 2 ? e_.config().thickness : 1.0;
    for (int b = 0; b < dim_; ++b)
      if (b != a) A *= L[b];
    return A;
  }
  // Each wall's compressive stress at the last force evaluation (Pa), and its contact count into counts_.
  std::array<double, 6> stresses() {
    const std::vector<double> f = e_.wall_forces();
    counts_ = e_.wall_contact_counts();
    const auto L = extents();
    std::array<double, 6> s{};
    for (int w = 0; w < nw_; ++w) {
      const double inward = w % 2 == 0 ? 1.0 : -1.0;
      s[w] = -inward * f[3 * w + w / 2] / area(w, L);
    }
    return s;
  }
  // Sets every wall's velocity for the next step: servo walls toward `target` (Pa); when `platens` is false the
  // two faces of the last axis approach each other at `approach` (m/s) instead.
  void control(double target, bool platens, double approach) {
    const std::array<double, 6> s = stresses();
    const auto L = extents();
    const double dt = e_.config().dt;
    for (int w = 0; w < nw_; ++w) {
      const int a = w / 2;
      const double inward = w % 2 == 0 ? 1.0 : -1.0;
      double v;  // m/s toward the specimen
      if (!platens && a == dim_ - 1) {
        v = 0.5 * approach;
      } else {
        const long long nc = counts_[w];
        const double A = area(w, L);
        if (nc == 0) {
          v = c_.servo.max_velocity;
        } else {
          const double G = c_.servo.alpha * A / (response(s[w] * A / nc, dt) * nc);
          const double vp = G * (target - s[w]), vmax = c_.servo.max_velocity;
          if (c_.servo.integral_steps > 0) integral_[w] = std::clamp(integral_[w] + vp / c_.servo.integral_steps, -vmax, vmax);
          v = std::clamp(vp + integral_[w], -vmax, vmax);
        }
      }
      std::array<double, 3> vel{};
      vel[a] = inward * v;
      e_.set_wall_velocity(w, vel);
    }
  }
  // The change of a wall contact's normal force (N) per m/s of wall velocity over one step: k_n dt from its spring
  // and c_n from its dashpot (c_n = 2 beta_n sqrt(m k_n), or gamma_n m; m the mean grain's mass). PFC's gain
  // G = alpha A / (k_n N_c dt) has the spring alone; with the seeds' dashpots (beta 0.7 in seed 002) the dashpot's
  // c_n is a hundred times k_n dt, and the spring-only gain makes the wall chatter between +-max_velocity.
  double response(double force, double dt) const {
    const double k = stiffness(force);
    const double c = kc_.damping == DampingForm::per_mass ? kc_.gamma_n * m_ : 2.0 * kc_.beta_n * std::sqrt(m_ * k);
    return k * dt + c;
  }
  // k_n of a wall contact carrying `force` (N): the linear law's (contact/linear.hpp's deformability rule for a
  // grain of the mean radius), or Hertz's tangent stiffness 2 E* sqrt(R delta) at that force.
  double stiffness(double force) const {
    if (kc_.model == NormalModel::hertz_mindlin) {
      const double f = std::max(force, 1e-12);
      const double delta = std::pow(3.0 * f / (4.0 * kc_.e_eff * std::sqrt(r_)), 2.0 / 3.0);
      return 2.0 * kc_.e_eff * std::sqrt(r_ * delta);
    }
    if (kc_.stiffness_from_modulus) {
      const double A = dim_ == 2 ? 2.0 * r_ * e_.config().thickness : M_PI * r_ * r_;
      return A * kc_.emod / r_;
    }
    return kc_.kn;
  }

 private:
  IEngine& e_;
  const CalibrationSpec& c_;
  ContactParams kc_;
  double r_, m_;
  int dim_, nw_;
  std::vector<long long> counts_;
  std::array<double, 6> integral_{};  // m/s: the servo's integral term per wall
};

// One curve row: the columns and their values (core/recorder.hpp), also the CSV header.
void curve_row(Row& r, double pressure, int specimen, const CalibrationRow& c) {
  r.add("pressure", "Pa", "confining pressure of the test", pressure);
  r.add("specimen", "1", "specimen index (generation seed = scene seed + index)", specimen);
  r.add("time", "s", "simulated time since the start of loading", c.time);
  r.add("axial_strain", "1", "(H0 - H) / H0, H the platens' distance, H0 at the end of consolidation", c.axial_strain);
  r.add("volumetric_strain", "1", "(V0 - V) / V0 of the box (2D: area), compression positive", c.volumetric_strain);
  r.add("sigma_1", "Pa", "mean stress of the two platens", c.sigma_1);
  r.add("sigma_3", "Pa", "mean stress of the lateral walls", c.sigma_3);
  r.add("deviator", "Pa", "sigma_1 - sigma_3", c.deviator);
  r.add("mean_stress", "Pa", "(sigma_1 + sigma_3) / 2 in 2D, (sigma_1 + 2 sigma_3) / 3 in 3D", c.mean_stress);
  r.add("sin_phi", "1", "(sigma_1 - sigma_3) / (sigma_1 + sigma_3)", c.sin_phi);
  r.add("region_sigma_1", "Pa", "axial stress of the measurement circle / sphere at the centre (its contacts)", c.region_sigma_1);
  r.add("region_sigma_3", "Pa", "mean lateral stress of the measurement circle / sphere", c.region_sigma_3);
  r.add("porosity", "1", "porosity of the box", c.porosity);
  r.add("inertial_number", "1", "strain rate x d sqrt(rho / sigma_3), d and rho the grains' mean diameter and density", c.inertial_number);
}

void test_row(Row& r, const CalibrationTest& t) {
  r.add("pressure", "Pa", "confining pressure", t.pressure);
  r.add("specimen", "1", "specimen index", t.specimen);
  r.add("seed", "1", "generation seed", static_cast<double>(t.seed));
  r.add("particles", "1", "grains", static_cast<double>(t.particles));
  r.add("porosity_placed", "1", "porosity of the box after the placement", t.porosity_placed);
  r.add("porosity_consolidated", "1", "porosity at the end of consolidation", t.porosity_consolidated);
  r.add("tamping_porosity_before", "1", "[tamping]: bed porosity when pluviated, before the cap's strokes (0: not tamped)", t.tamped ? t.tamping.porosity_before : 0.0);
  r.add("tamping_min_pressure", "Pa", "[tamping]: least of the strokes' largest cap pressures", t.tamping.min_peak_pressure);
  r.add("tamping_inertial_number", "1", "[tamping]: seed 004 eq. 3 at the least cap pressure", t.tamping.max_inertial_number);
  r.add("consolidation_time", "s", "simulated consolidation time", t.consolidation_time);
  r.add("consolidation_error", "1", "largest |wall stress - pressure| / pressure at the end of consolidation", t.consolidation_error);
  r.add("lateral_error_mean", "1", "mean |sigma_3 - pressure| / pressure over the loading rows", t.lateral_error_mean);
  r.add("lateral_error_max", "1", "largest |sigma_3 - pressure| / pressure over the loading rows", t.lateral_error_max);
  r.add("peak_deviator", "Pa", "largest sigma_1 - sigma_3", t.peak_deviator);
  r.add("peak_strain", "1", "axial strain at the peak deviator", t.peak_strain);
  r.add("phi_peak", "deg", "peak friction angle, sin phi = (s1 - s3) / (s1 + s3)", t.phi_peak);
  r.add("phi_residual", "deg", "mean friction angle over axial strain >= residual_from", t.phi_residual);
  r.add("dilatancy_peak", "1", "largest -d eps_v / d eps_a over 1 % of axial strain (negative: only contracted)", t.dilatancy_peak);
  r.add("psi_peak", "deg", "peak dilatancy angle, sin psi = d / (2 + d), d = -d eps_v / d eps_a", t.psi_peak);
  r.add("max_inertial_number", "1", "largest inertial number while loading", t.max_inertial_number);
  r.add("wall_seconds", "s", "wall time of the test", t.wall_seconds);
}

// Peak, residual and dilatancy from the curve.
void summarise(CalibrationTest& t, const CalibrationSpec& c) {
  const auto& rows = t.rows;
  double sin_peak = 0, res_sum = 0;
  int res_n = 0;
  const double from = c.residual_from > 0 ? c.residual_from : 0.8 * c.max_axial_strain;
  double lat_sum = 0;
  for (const auto& r : rows) {
    if (r.deviator > t.peak_deviator) {
      t.peak_deviator = r.deviator;
      t.peak_strain = r.axial_strain;
    }
    sin_peak = std::max(sin_peak, r.sin_phi);
    if (r.axial_strain >= from - 1e-12) {
      res_sum += r.sin_phi;
      ++res_n;
    }
    const double err = std::abs(r.sigma_3 - t.pressure) / t.pressure;
    lat_sum += err;
    t.lateral_error_max = std::max(t.lateral_error_max, err);
    t.max_inertial_number = std::max(t.max_inertial_number, r.inertial_number);
  }
  t.lateral_error_mean = rows.empty() ? 0 : lat_sum / rows.size();
  t.phi_peak = std::asin(std::clamp(sin_peak, -1.0, 1.0)) * kDeg;
  t.phi_residual = res_n > 0 ? std::asin(std::clamp(res_sum / res_n, -1.0, 1.0)) * kDeg : 0.0;
  // dilatancy over a window of 1 % axial strain (at least one row each side)
  const int w = std::max(1, std::min(static_cast<int>(std::lround(0.005 / c.record_strain)), (static_cast<int>(rows.size()) - 1) / 2));
  double dmax = -std::numeric_limits<double>::infinity();  // negative: the specimen only contracted
  for (int k = w; k + w < static_cast<int>(rows.size()); ++k) {
    const double de = rows[k + w].axial_strain - rows[k - w].axial_strain;
    if (de <= 0) continue;
    dmax = std::max(dmax, -(rows[k + w].volumetric_strain - rows[k - w].volumetric_strain) / de);
  }
  t.dilatancy_peak = std::isfinite(dmax) ? dmax : 0.0;
  t.psi_peak = std::asin(std::clamp(t.dilatancy_peak / (2.0 + t.dilatancy_peak), -1.0, 1.0)) * kDeg;
}

// Writes a CSV of rows made by `fill` (header: name [units]).
template <class Fill> void write_csv(const std::string& path, std::size_t n, Fill&& fill) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(fmt::format("cannot write {}", path));
  Row head(true);
  fill(head, 0);
  for (std::size_t k = 0; k < head.columns().size(); ++k)
    f << (k ? "," : "") << head.columns()[k].name << (head.columns()[k].units.empty() ? "" : " [" + head.columns()[k].units + "]");
  f << "\n";
  for (std::size_t i = 0; i < n; ++i) {
    Row r(false);
    fill(r, i);
    for (std::size_t k = 0; k < r.values().size(); ++k) f << (k ? "," : "") << fmt::format("{:.10g}", r.values()[k]);
    f << "\n";
  }
}

}  // namespace

CalibrationResult run_calibration(const Scene& scene, const CalibrationOptions& opt) {
  if (!scene.calibration) throw SceneError(fmt::format("{}: `rollerdem calibrate` needs a [calibration] table", scene.path));
  const CalibrationSpec& C = *scene.calibration;
  Scene base = scene;
  EngineConfig& bc = base.engine;
  if (!opt.kernel.empty()) bc.kernel = opt.kernel;
  if (!opt.space.empty()) bc.space = opt.space;
  const GenerationSpec& g0 = bc.blocks[0];
  bc.walls = box_planes(g0.lo, g0.hi, bc.dim, C.wall_material);
  const TimestepChoice tc = check_scene(base);
  bc.dt = tc.dt;
  if (!opt.quiet) fmt::print("{}", describe(base, tc));
  const int D = bc.dim, V = D - 1;

  CalibrationResult res;
  res.dt = bc.dt;
  std::unique_ptr<io::H5Writer> h5;
  if (!opt.out_dir.empty()) {
    std::filesystem::create_directories(opt.out_dir);
    res.h5_path = (std::filesystem::path(opt.out_dir) / "calibration.h5").string();
    io::RunMeta meta;
    meta.program_version = ROLLERDEM_VERSION;
    meta.git_revision = ROLLERDEM_GIT_REVISION;
    meta.backend = bc.space;
    meta.scene_path = scene.path;
    meta.scene_text = scene.text;
    meta.seed = bc.seed;
    meta.dimension = D;
    h5 = std::make_unique<io::H5Writer>(res.h5_path, meta);
    h5->set_attr("/", "calibration_test", C.test == CalibrationSpec::Test::biaxial ? "biaxial" : "triaxial");
    h5->set_attr("/meta", "dt", bc.dt);
    h5->set_attr("/meta", "dt_units", "s");
    declare_series(*h5, "curves", [&](Row& r) { curve_row(r, 0, 0, CalibrationRow{}); });
    declare_series(*h5, "tests", [&](Row& r) { test_row(r, CalibrationTest{}); });
  }

  for (int k = 0; k < C.specimens; ++k) {
    // one specimen, placed once, for every pressure
    Scene sc = base;
    sc.engine.seed = scene.engine.seed + static_cast<std::uint64_t>(k);
    ParticleInput particles;
    const bool generated = !needs_preparation(sc);
    const double w_prep = wall_seconds_now();
    std::optional<TampingReport> tamping;
    if (!generated) {
      PreparedSpecimen ps = prepare_specimen(sc, opt.quiet);
      particles = std::move(ps.particles);
      if (!ps.tampings.empty()) tamping = ps.tampings.back();
    }
    const double prep_seconds = wall_seconds_now() - w_prep;
    const MeanGrain grain = mean_grain(sc);
    for (double p : C.pressures) {
      const double w0 = wall_seconds_now() - (p == C.pressures.front() ? prep_seconds : 0.0);
      CalibrationTest t;
      t.pressure = p;
      t.specimen = k;
      t.seed = sc.engine.seed;
      EngineConfig ec = sc.engine;
      ec.gravity = {0.0, 0.0, 0.0};
      ec.track_energy = false;
      auto eng = make_engine(ec, needs_of(ec));
      if (h5 && res.tests.empty()) h5->set_attr("/meta", "backend", eng->space_name());  // the space "default" resolved to
      if (generated) eng->generate();
      else eng->set_particles(particles);
      eng->set_record_wall_forces(true);
      if (tamping) {  // the box's top wall (a lid while it was pluviated) closed on the tamped specimen's top
        t.tamped = true;
        t.tamping = *tamping;
        Box all;
        all.lo = ec.domain_lo;
        all.hi = ec.domain_hi;
        std::array<double, 3> lid = ec.walls[2 * V + 1].point;
        lid[V] = eng->box_stats({all}, true)[0].top;
        eng->set_wall_state(2 * V + 1, lid, {0, 0, 0}, {0, 0, 0});
      }
      eng->run(0);
      t.particles = eng->num_particles();
      const ContactParams& kc = ec.table[static_cast<std::size_t>(C.wall_material) * ec.nmat + g0.material];
      ServoBox servo(*eng, C, kc, 0.5 * grain.diameter, grain.mass);
      t.porosity_placed = eng->layer_porosity({servo.box()})[0];

      // consolidation
      if (C.consolidation_friction >= 0) {
        std::vector<ContactParams> tab = ec.table;
        for (auto& cp : tab) cp.mu = C.consolidation_friction;
        eng->set_contact_table(tab);
      }
      double ke_limit = C.ke_per_particle;
      if (ke_limit <= 0) {
        const double F = p * std::pow(grain.diameter, D - 1) * (D == 2 ? ec.thickness : 1.0);
        ke_limit = 1e-3 * F * F / (2.0 * servo.stiffness(F));
      }
      const long long check_every = std::max<long long>(1, std::llround(C.check_interval / ec.dt));
      const std::string label = fmt::format("{}: {} at {:g} kPa, specimen {}", scene.path, C.test == CalibrationSpec::Test::biaxial ? "biaxial" : "triaxial", 1e-3 * p, k);
      auto check_stable = [&](const char* stage) {
        const Diagnosis dg = eng->diagnose();
        if (!dg.ok)
          throw SimulationError(fmt::format("{}: became unstable while {} at t = {:.4g} s ({} non-finite, {} outside the domain; particle id {}): "
                                            "lower calibration.servo.alpha or max_velocity, or the time step",
                                            label, stage, eng->time(), dg.non_finite, dg.outside, dg.worst_id));
      };
      double next_print = wall_seconds_now() + scene.progress_interval;
      const double t0 = eng->time();
      for (;;) {
        for (long long s = 0; s < check_every; ++s) {
          servo.control(p, true, 0.0);
          eng->run(1);
        }
        check_stable("consolidating");
        const auto st = servo.stresses();
        double err = 0;
        for (int w = 0; w < 2 * D; ++w) err = std::max(err, std::abs(st[w] - p) / p);
        const double ke = eng->kinetic_energy() / t.particles;
        if (err <= C.tolerance && ke <= ke_limit) {
          t.consolidation_error = err;
          t.consolidated_stress = st;
          break;
        }
        if (eng->time() - t0 > C.max_consolidation_time) {
          std::string walls;
          for (int w = 0; w < 2 * D; ++w) walls += fmt::format("{}{:.4g}", w ? ", " : "", 1e-3 * st[w]);
          throw SimulationError(fmt::format(
              "{}: not at rest within calibration.max_consolidation_time = {:g} s: wall stresses {} kPa against {:g} kPa (largest error {:.2f} %, "
              "tolerance {:g} %), mean kinetic energy {:.3g} J per particle (limit {:.3g} J); porosity {:.4f}: raise max_consolidation_time or "
              "servo.max_velocity, or check that the specimen can carry the pressure",
              label, C.max_consolidation_time, walls, 1e-3 * p, 100 * err, 100 * C.tolerance, ke, ke_limit, eng->layer_porosity({servo.box()})[0]));
        }
        if (!opt.quiet && wall_seconds_now() >= next_print) {
          next_print = wall_seconds_now() + scene.progress_interval;
          fmt::print("[consolidation] {}: t = {:.4f} s, largest wall stress error {:.2f} %, kinetic energy {:.3g} J per particle (limit {:.3g})\n",
                     label, eng->time() - t0, 100 * err, ke, ke_limit);
        }
      }
      t.consolidation_time = eng->time() - t0;
      t.porosity_consolidated = eng->layer_porosity({servo.box()})[0];
      if (C.consolidation_friction >= 0) eng->set_contact_table(sc.engine.table);
      if (!opt.quiet)
        fmt::print("{}: {} grains consolidated in {:.4f} s, porosity {:.4f} (placed {:.4f}), wall stress error {:.3f} %\n", label, t.particles,
                   t.consolidation_time, t.porosity_consolidated, t.porosity_placed, 100 * t.consolidation_error);

      // loading
      const auto L0 = servo.extents();
      double V0 = 1;
      for (int a = 0; a < D; ++a) V0 *= L0[a];
      Region region;
      const Box box = servo.box();
      for (int a = 0; a < D; ++a) region.centre[a] = 0.5 * (box.lo[a] + box.hi[a]);
      region.radius = C.measure_radius * *std::min_element(L0.begin(), L0.begin() + D);
      const double t_load = eng->time();
      auto record = [&](double approach) {
        const auto st = servo.stresses();
        const auto L = servo.extents();
        CalibrationRow r;
        r.time = eng->time() - t_load;
        double vol = 1;
        for (int a = 0; a < D; ++a) vol *= L[a];
        r.axial_strain = (L0[V] - L[V]) / L0[V];
        r.volumetric_strain = (V0 - vol) / V0;
        r.sigma_1 = 0.5 * (st[2 * V] + st[2 * V + 1]);
        double lat = 0;
        for (int w = 0; w < 2 * V; ++w) lat += st[w];
        r.sigma_3 = lat / (2 * V);
        r.deviator = r.sigma_1 - r.sigma_3;
        r.mean_stress = D == 2 ? 0.5 * (r.sigma_1 + r.sigma_3) : (r.sigma_1 + 2 * r.sigma_3) / 3.0;
        r.sin_phi = r.sigma_1 + r.sigma_3 > 0 ? r.deviator / (r.sigma_1 + r.sigma_3) : 0.0;
        const RegionStats rs = eng->region_stats({region})[0];
        r.region_sigma_1 = rs.stress[V * 3 + V];
        r.region_sigma_3 = D == 2 ? rs.stress[0] : 0.5 * (rs.stress[0] + rs.stress[4]);
        r.porosity = eng->layer_porosity({servo.box()})[0];
        r.inertial_number = approach / L[V] * grain.diameter * std::sqrt(grain.density / std::max(r.sigma_3, 1e-12));
        t.rows.push_back(r);
      };
      auto approach_now = [&] { return C.platen_velocity > 0 ? C.platen_velocity : C.strain_rate * servo.extents()[V]; };
      record(approach_now());
      double next_row = C.record_strain;
      long long steps = 0;
      for (;;) {
        const double v = approach_now();
        servo.control(p, false, v);
        eng->run(1);
        if (++steps % check_every == 0) {
          check_stable("loading");
          if (!opt.quiet && wall_seconds_now() >= next_print) {
            next_print = wall_seconds_now() + scene.progress_interval;
            const auto& b = t.rows.back();
            fmt::print("[loading] {}: axial strain {:.4f} / {:g}, deviator {:.4g} kPa, volumetric strain {:.4f}\n", label, b.axial_strain,
                       C.max_axial_strain, 1e-3 * b.deviator, b.volumetric_strain);
          }
        }
        const auto L = servo.extents();
        const double eps = (L0[V] - L[V]) / L0[V];
        if (eps >= next_row - 1e-12 * C.record_strain) {
          record(v);
          next_row += C.record_strain;
        }
        if (eps >= C.max_axial_strain) break;
      }
      summarise(t, C);
      t.wall_seconds = wall_seconds_now() - w0;
      if (!opt.quiet)
        fmt::print("{}: peak deviator {:.4g} kPa at axial strain {:.4f}; phi peak {:.2f} deg, residual {:.2f} deg; peak dilatancy {:.3f} (psi {:.2f} "
                   "deg); lateral stress error mean {:.3f} %, max {:.3f} %; {:.0f} s\n",
                   label, 1e-3 * t.peak_deviator, t.peak_strain, t.phi_peak, t.phi_residual, t.dilatancy_peak, t.psi_peak, 100 * t.lateral_error_mean,
                   100 * t.lateral_error_max, t.wall_seconds);
      res.tests.push_back(t);
      if (h5) {
        for (const auto& r : t.rows) append_row(*h5, "curves", [&](Row& row) { curve_row(row, p, k, r); });
        append_row(*h5, "tests", [&](Row& row) { test_row(row, t); });
        h5->flush();
        std::vector<std::pair<const CalibrationTest*, const CalibrationRow*>> all;
        for (const auto& tt : res.tests)
          for (const auto& r : tt.rows) all.emplace_back(&tt, &r);
        write_csv((std::filesystem::path(opt.out_dir) / "curves.csv").string(), all.size(),
                  [&](Row& row, std::size_t i) { curve_row(row, all[i].first->pressure, all[i].first->specimen, i < all.size() ? *all[i].second : CalibrationRow{}); });
        write_csv((std::filesystem::path(opt.out_dir) / "tests.csv").string(), res.tests.size(),
                  [&](Row& row, std::size_t i) { test_row(row, i < res.tests.size() ? res.tests[i] : CalibrationTest{}); });
      }
    }
  }
  if (h5) h5->close();
  return res;
}

std::string describe_calibration(const Scene& scene, const CalibrationResult& r) {
  const CalibrationSpec& C = *scene.calibration;
  std::string s = fmt::format("\n{} test, {} specimen(s) per pressure, dt {:.4g} s\n", C.test == CalibrationSpec::Test::biaxial ? "biaxial" : "triaxial",
                              C.specimens, r.dt);
  s += fmt::format("{:>10} {:>8} {:>9} {:>9} {:>12} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}\n", "p (kPa)", "specimen", "grains", "porosity",
                   "q_peak (kPa)", "eps_peak", "phi_p", "phi_res", "dilat.", "psi_p", "sig3 err%", "I_max");
  for (double p : C.pressures) {
    double q = 0, fp = 0, fr = 0;
    int n = 0;
    for (const auto& t : r.tests) {
      if (t.pressure != p) continue;
      s += fmt::format("{:>10.4g} {:>8} {:>9} {:>9.4f} {:>12.4g} {:>9.4f} {:>9.2f} {:>9.2f} {:>9.3f} {:>9.2f} {:>9.3f} {:>9.2e}\n", 1e-3 * p, t.specimen,
                       t.particles, t.porosity_consolidated, 1e-3 * t.peak_deviator, t.peak_strain, t.phi_peak, t.phi_residual, t.dilatancy_peak,
                       t.psi_peak, 100 * t.lateral_error_mean, t.max_inertial_number);
      q += t.peak_deviator;
      fp += t.phi_peak;
      fr += t.phi_residual;
      ++n;
    }
    if (n > 1)
      s += fmt::format("{:>10.4g} {:>8} {:>9} {:>9} {:>12.4g} {:>9} {:>9.2f} {:>9.2f}\n", 1e-3 * p, "mean", "", "", 1e-3 * q / n, "", fp / n, fr / n);
  }
  for (const auto& t : r.tests)
    if (t.tamped && t.pressure == C.pressures.front())
      s += fmt::format("specimen {}: pluviated to porosity {:.4f}, tamped by the cap ({} strokes, cap pressure at the turn {:.4g}-{:.4g} kPa, inertial "
                       "number {:.3g}) to {:.4f}\n",
                       t.specimen, t.tamping.porosity_before, t.tamping.strokes, 1e-3 * t.tamping.min_peak_pressure, 1e-3 * t.tamping.max_peak_pressure,
                       t.tamping.max_inertial_number, t.porosity_placed);
  s += "phi from sin phi = (s1 - s3) / (s1 + s3) (peak: its largest value; residual: its mean over the last part of the loading); dilatancy "
       "-d eps_v / d eps_a over 1 % of axial strain, psi = asin(d / (2 + d)); sig3 err: mean |sigma_3 - p| / p while loading\n";
  return s;
}

}  // namespace rd
