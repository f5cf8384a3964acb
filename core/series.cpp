#include "core/series.hpp"

#include <fmt/format.h>

#include "core/measurements.hpp"

namespace rd::series {

void energy(Row& r, double t, long long step, bool deposition, const EnergyReport& e, const EnergyLedger& l) {
  r.add("time", "s", "simulated time", t);
  r.add("step", "1", "time step number", static_cast<double>(step));
  r.add("phase", "1", "0 deposition, 1 run", deposition ? 0.0 : 1.0);
  r.add("kinetic_translation", "J", "sum of m v^2 / 2", e.kinetic_translation);
  r.add("kinetic_rotation", "J", "sum of I w^2 / 2", e.kinetic_rotation);
  r.add("elastic", "J", "energy stored in normal, shear and rolling springs (pairs and walls)", e.elastic);
  r.add("gravity_potential", "J", "-sum m g.x", e.gravity_potential);
  r.add("dissipated_normal_dashpot", "J", "cumulative", e.diss_normal);
  r.add("dissipated_shear_dashpot", "J", "cumulative", e.diss_shear);
  r.add("dissipated_friction", "J", "cumulative sliding loss", e.diss_friction);
  r.add("dissipated_rolling", "J", "cumulative rolling-spring loss", e.diss_rolling);
  r.add("dissipated_local_damping", "J", "cumulative", e.diss_local);
  r.add("released_bond_breakage", "J", "cumulative strain energy of the bonds when they broke", e.diss_bond);
  r.add("wall_work", "J", "cumulative work of moving walls on the particles", e.wall_work);
  r.add("balance_input", "J", "energy put in since generation: gravity on the bed, moving walls or the machine's works (core/energy_ledger.hpp)",
        l.input());
  r.add("balance_error", "J", "energy held or dissipated minus energy put in since generation, bed and machine (core/energy_ledger.hpp)", l.error());
}

void crack(Row& r, const BondSnapshot& b, long long k) {
  r.add("time", "s", "simulated time the bond broke", b.broke_at[k]);
  r.add("x", "m", "the bond's centre when it broke, x", b.point[b.dim * k]);
  r.add("y", "m", "the bond's centre when it broke, y", b.point[b.dim * k + 1]);
  r.add("id_i", "1", "the bond's first particle (id)", static_cast<double>(b.id_i[k]));
  r.add("id_j", "1", "the bond's second particle (id)", static_cast<double>(b.id_j[k]));
  r.add("mode", "1", "0: tension, 1: shear", b.state[k] == kBondTension ? 0.0 : 1.0);
  r.add("normal_x", "1", "the bond's unit normal (first -> second particle) when recorded, x", b.normal[b.dim * k]);
  r.add("normal_y", "1", "the bond's unit normal when recorded, y", b.normal[b.dim * k + 1]);
  r.add("half_width", "m", "the bond's half-width R_b (half the shared edge): the crack runs R_b either side of x, y across the normal",
        b.spec[k].half_width);
}

void fragment(Row& r, int stage, const FragmentSize& f) {
  r.add("stage", "1", "0: the grains as meshed (every bond intact), 1: the fragments at the end", stage);
  r.add("root", "1", "its smallest particle id", static_cast<double>(f.root));
  r.add("triangles", "1", "its polygon particles", f.triangles);
  r.add("mass", "kg", "area x density x thickness", f.mass);
  r.add("feret_min", "m", "smallest width (least caliper width of its convex hull): the square sieve it passes", f.feret_min);
  r.add("d_area", "m", "equal-area diameter sqrt(4 A / pi)", f.d_area);
}

void walls(Row& r, double t, int dim, const std::vector<double>& wf) {
  const char* ax = "xyz";
  r.add("time", "s", "simulated time", t);
  const int nwall = static_cast<int>(wf.size() / 3);
  for (int k = 0; k < nwall; ++k)
    for (int d = 0; d < dim; ++d)
      r.add(fmt::format("wall{}_f{}", k, ax[d]), "N", fmt::format("force of the particles on wall {}, {} component", k, ax[d]), wf[3 * k + d]);
}

void layers(Row& r, double t, int dim, const LayersSpec& spec, const LayerPorosity& lp) {
  r.add("time", "s", "simulated time", t);
  r.add("top", "m", "moving top surface: mean over columns of the highest particle top", lp.top);
  for (int k = 0; k < spec.bands; ++k) {
    const double n = lp.porosity[k];
    r.add(fmt::format("band{}_porosity", k), "1",
          r.declaring() ? fmt::format("band {} of {} from the bottom: equal bands between layers.bottom and the top; particles split by area", k,
                                      spec.bands)
                        : std::string(),
          n);
    if (dim == 2) r.add(fmt::format("band{}_porosity_3d", k), "1", "the 3D porosity it stands for (seed 001 eq. 9 inverted)", porosity_3d_from_2d(n));
    if (!lp.pebbles.empty())
      r.add(fmt::format("band{}_porosity_pebbles", k), "1", "the same from the pebbles' whole discs (spheres): a clump's overlaps counted twice",
            lp.pebbles[k]);
  }
}

void regions(Row& r, double t, int dim, const std::vector<MeasureSpec>& measures, const std::vector<RegionStats>& stats, bool clumps) {
  const char* ax = "xyz";
  r.add("time", "s", "simulated time", t);
  std::size_t q = 0;
  for (const MeasureSpec& m : measures)
    for (std::size_t k = 0; k < m.regions.size(); ++k) {
      const RegionStats& st = stats[q++];
      const std::string p = fmt::format("{}_{}_", m.name, k);
      const Region& g = m.regions[k];
      const std::string where = !r.declaring() ? std::string()
                                : dim == 2     ? fmt::format("circle r = {:g} m at ({:g}, {:g})", g.radius, g.centre[0], g.centre[1])
                                               : fmt::format("sphere r = {:g} m at ({:g}, {:g}, {:g})", g.radius, g.centre[0], g.centre[1], g.centre[2]);
      r.add(p + "porosity", "1", "1 - exact particle area (volume) inside / region area (volume), a clump's solid once, " + where, st.porosity);
      if (clumps) r.add(p + "porosity_pebbles", "1", "the same from the pebbles' whole discs (spheres): a clump's overlaps counted twice", st.porosity_pebbles);
      const double n3 = dim == 2 ? porosity_3d_from_2d(st.porosity) : st.porosity;
      if (dim == 2) r.add(p + "porosity_3d", "1", "the 3D porosity this 2D porosity stands for, seed 001 eq. 9 inverted", n3);
      if (m.e_max > 0.0)
        r.add(p + "relative_density", "1",
              r.declaring() ? fmt::format("(e_max - e) / (e_max - e_min), e = n / (1 - n) of the 3D porosity, e_max = {:g}, e_min = {:g}", m.e_max,
                                          m.e_min)
                            : std::string(),
              relative_density(n3, m.e_min, m.e_max));
      r.add(p + "coordination", "1", "mean particle contacts of the particles whose centre is inside", st.coordination);
      r.add(p + "particles", "1", "particles whose centre is inside", static_cast<double>(st.particles));
      for (const auto& [a, b] : stress_components(dim))
        r.add(fmt::format("{}s{}{}", p, ax[a], ax[b]), "Pa", "contact stress (1/V) sum f (x) l over the particle and wall contacts inside, compression positive", st.stress[3 * a + b]);
      for (int d = 0; d < dim; ++d) r.add(fmt::format("{}v{}", p, ax[d]), "m/s", "mean velocity of the particles inside", st.velocity[d]);
    }
}

void machine(Row& r, const RollerRecord& m) {
  r.add("time", "s", "simulated time", m.t);
  r.add("x", "m", "drum centre, along the lane", m.x);
  r.add("z", "m", "drum centre height", m.z);
  r.add("vz", "m/s", "drum vertical velocity", m.vz);
  r.add("az", "m/s^2", "drum vertical acceleration", m.az);
  r.add("z_frame", "m", "frame height (2-DOF model)", m.z_frame);
  r.add("v_frame", "m/s", "frame vertical velocity", m.v_frame);
  r.add("a_frame", "m/s^2", "frame vertical acceleration (0 without a frame with inertia)", m.a_frame);
  r.add("omega", "rad/s", "drum angular velocity", m.omega);
  r.add("contact_force_x", "N", "force of the particles on the drum, along the lane", m.f_contact_x);
  r.add("contact_force_z", "N", "force of the particles on the drum, vertical", m.f_contact_z);
  r.add("contact_torque", "N m", "torque of the particles on the drum about its axis", m.torque);
  r.add("excitation", "N", "vertical excitation force F(t)", m.excitation);
  r.add("work_excitation", "J", "cumulative", m.work_excitation);
  r.add("work_drive", "J", "cumulative work of the horizontal drive (and of a prescribed rotation)", m.work_drive);
  r.add("work_gravity", "J", "cumulative work of gravity on drum and frame", m.work_gravity);
  r.add("kinetic", "J", "machine kinetic energy (vertical and rotation)", m.kinetic);
  r.add("coupling_energy", "J", "drum-frame spring", m.coupling_energy);
  r.add("coupling_dissipated", "J", "cumulative, drum-frame dashpot", m.coupling_dissipated);
  r.add("sinkage", "m", "drop of the drum centre since it was placed", m.sinkage);
  r.add("pass", "1", "index of the current pass (leg)", static_cast<double>(m.pass));
  r.add("angle", "rad", "rotation of the drum or module about its axis", m.angle);
  r.add("support_force_x", "N", "force of the rigid supports (frames) on the machine, along the lane", m.f_support_x);
  r.add("support_force_z", "N", "force of the rigid supports on the machine, vertical", m.f_support_z);
  r.add("support_energy", "J", "spring energy of the support contacts", m.support_energy);
  r.add("support_dissipated", "J", "cumulative, support dashpots and friction", m.support_dissipated);
  r.add("work_reposition", "J", "cumulative: energy added setting the machine back at x_start between one-way passes", m.work_reposition);
  r.add("reposition_released", "J", "cumulative: energy stored in the machine's contacts with the bed when set back at x_start", m.reposition_released);
  r.add("work_contact", "J", "cumulative: work of the particles' forces and torques on the machine", m.work_contact);
}

void readings(Row& r, int dim, const PassReadings& p) {
  const DrumReadings& d = p.readings;
  const bool w = dim == 2;  // 2D: per metre of the model's width
  r.add("pass", "1", "index of the pass (leg) that ended", static_cast<double>(p.pass));
  r.add("t_start", "s", "", p.t_start);
  r.add("t_end", "s", "", p.t_end);
  r.add("cycles", "1", "whole excitation cycles sampled while vibrating (0: no reading)", d.cycles);
  r.add("a_f", "m/s^2", "drum vertical acceleration amplitude at the excitation frequency f", d.a_f);
  r.add("a_2f", "m/s^2", "amplitude at 2f", d.a_2f);
  r.add("a_half", "m/s^2", "amplitude at f/2", d.a_half);
  r.add("cmv", "1", "compaction meter value 300 A_2f / A_f (Thurner & Sandstrom 1980)", d.cmv);
  r.add("rmv", "1", "resonant meter value 300 A_f/2 / A_f", d.rmv);
  r.add("k_s", w ? "N/m/m" : "N/m", "soil stiffness (F_s - static load) / z_d at the largest displacement, median over cycles (Anderegg & Kaufmann 2004)", d.k_s);
  r.add("z_d", "m", "largest downward drum displacement per cycle from its mean position, median", d.z_d);
  r.add("f_s_peak_contact", w ? "N/m" : "N", "largest F_s per cycle from the contact forces, mean over cycles", d.f_s_peak_contact);
  r.add("f_s_peak_accel", w ? "N/m" : "N", "largest F_s per cycle from the accelerations, mean over cycles", d.f_s_peak_accel);
  r.add("f_s_difference", "1", "RMS difference of the two F_s over the RMS of the contact one", d.f_s_difference);
  r.add("loss_fraction", "1", "cycles in which the contact force fell below 1 % of the static load", d.loss_fraction);
  r.add("broadband", "1", "RMS of the acceleration the harmonics of f/2 leave unexplained over its RMS", d.broadband);
  r.add("mode", "1", "0 none, 1 continuous contact, 2 periodic loss of contact, 3 double jump, 4 chaotic", static_cast<double>(d.mode));
}

void passes(Row& r, const PassRow& p) {
  const double dt = p.t_end - p.t_start;
  r.add("pass", "1", "index of the pass (leg) that ended", static_cast<double>(p.pass));
  r.add("t_start", "s", "", p.t_start);
  r.add("t_end", "s", "", p.t_end);
  r.add("work_excitation", "J", "during the pass", p.work_excitation);
  r.add("work_drive", "J", "during the pass", p.work_drive);
  r.add("work_gravity", "J", "on the machine, during the pass", p.work_gravity);
  r.add("bed_dissipated", "J", "energy dissipated in the bed during the pass", p.bed_dissipated);
  r.add("sinkage", "m", "drum sinkage at the end of the pass", p.sinkage);
  r.add("power_excitation", "W", "work / time", dt > 0 ? p.work_excitation / dt : 0.0);
  r.add("power_drive", "W", "work / time", dt > 0 ? p.work_drive / dt : 0.0);
  r.add("power", "W", "(excitation + drive work) / time: seeds 001/003's energy consumption",
        dt > 0 ? (p.work_excitation + p.work_drive) / dt : 0.0);
}

void settlement(Row& r, const SettlementSpec& spec, double passes, double t, const std::vector<double>& settlement) {
  r.add("passes", "1", "passes completed", passes);
  r.add("time", "s", "simulated time", t);
  for (std::size_t k = 0; k < spec.depths.size(); ++k) {
    const double d = spec.depths[k];
    r.add(fmt::format("settlement_{:g}mm", 1e3 * d), "m",
          r.declaring() ? fmt::format("mean downward displacement of the particles {:g} m below the top (layer {:g} m thick) since placement", d,
                                      spec.thickness)
                        : std::string(),
          settlement[k]);
  }
}

void relative_settlement(Row& r, const SettlementSpec& spec, double passes, const std::vector<double>& ratio) {
  r.add("passes", "1", "passes completed", passes);
  for (std::size_t k = 0; k < spec.depths.size(); ++k)
    r.add(fmt::format("rsr_{:g}mm", 1e3 * spec.depths[k]), "1", "relative settlement ratio (u_final - u_i) / u_final (seed 000 eq. 10)", ratio[k]);
}

void gradation(Row& r, int block, const GradationInterval& iv) {
  r.add("block", "1", "[[particles]] block index", block);
  r.add("d_lo", "m", "interval's smaller sieve (diameter)", iv.d_lo);
  r.add("d_hi", "m", "interval's larger sieve (diameter)", iv.d_hi);
  r.add("p", "1", "eq. 1: mass fraction of the interval (renormalised over the kept intervals when gradation.renormalise)", iv.p);
  r.add("target_volume", "m^3", "eq. 2: V_i = V p_i (2D: area x thickness)", iv.volume);
  r.add("mean_volume_eq3", "m^3", "eq. 3 as printed: (V_i,max + V_i,min) / 2", iv.mean_volume);
  r.add("count_eq4", "1", "eq. 4: N_i = V_i / mean_volume_eq3", iv.n_eq4);
  r.add("count", "1", "grains generated until V_i was reached", static_cast<double>(iv.count));
  r.add("generated_volume", "m^3", "their summed volume", iv.generated_volume);
}

void psd(Row& r, int block, const PsdRow& p) {
  r.add("block", "1", "[[particles]] block index", block);
  r.add("size", "m", "sieve size (grain diameter)", p.size);
  r.add("target", "%", "passing by mass in the table, over the kept sizes (above drop_below)", p.target);
  r.add("generated", "%", "passing by mass among the generated grains", p.generated);
  r.add("tolerance", "%", "max(1 % of the mass, one grain of the size below the sieve)", p.tolerance);
}

void placement(Row& r, int block, const PlacementReport& p) {
  r.add("block", "1", "[[particles]] block index", block);
  r.add("stage", "1", "deposition stage", p.stage);
  r.add("particles", "1", "particles placed", static_cast<double>(p.particles));
  r.add("solid_fraction", "1", "1 - porosity of the block's region at the end of the placement (every particle in it)", p.solid_fraction);
  r.add("max_overlap", "1", "largest overlap at the end of the placement / smallest radius of the stage", p.max_overlap);
  r.add("steps", "1", "steps of growth and relaxation", static_cast<double>(p.cycles));
  r.add("dt", "s", "time step of the placement (the scene's, halved after each instability)", p.dt);
}

void tamping(Row& r, const TampingReport& t) {
  r.add("stage", "1", "deposition stage", t.stage);
  r.add("strokes", "1", "plate strokes", t.strokes);
  r.add("top_before", "m", "bed top (highest particle top) before the strokes", t.top_before);
  r.add("top_after", "m", "bed top after the strokes and settling again", t.top_after);
  r.add("bed_height", "m", "top_before - the container's floor", t.bed_height);
  r.add("min_peak_pressure", "Pa", "least over the strokes of each stroke's largest plate pressure", t.min_peak_pressure);
  r.add("max_peak_pressure", "Pa", "largest plate pressure of any stroke", t.max_peak_pressure);
  r.add("max_inertial_number", "1", "seed 004 eq. 3: (speed / bed_height) sqrt(m / (p d)) at p = min_peak_pressure", t.max_inertial_number);
  r.add("porosity_before", "1", "bed porosity when the stage had settled, before the strokes", t.porosity_before);
  r.add("porosity", "1", "bed porosity after the strokes and settling again", t.porosity);
  r.add("time", "s", "simulated time of the strokes and the settling after them", t.time);
}

}  // namespace rd::series
