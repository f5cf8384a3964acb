// The specimen keys of a scene: [particles.gradation], [placement] (core/specimen.hpp) and [calibration]
// (core/calibration.hpp); keys in apps/scenes/README.md.
#include "core/scene_node.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/clump.hpp"

namespace rd::scene_detail {

Gradation parse_gradation(Node& t) {
  Gradation gr;
  gr.sieves = t.numbers("sieves", 2, kMaxSizeClasses + 1, 0.0, kInf, "m");
  gr.passing = t.numbers("passing", 2, kMaxSizeClasses + 1, 0.0, 100.0, "%");
  if (gr.passing.size() != gr.sieves.size())
    t.fail("passing", fmt::format("must give one value per sieve ({} sieves, {} values)", gr.sieves.size(), gr.passing.size()));
  for (std::size_t k = 0; k < gr.sieves.size(); ++k) {
    if (!(gr.sieves[k] > 0)) t.fail("sieves", fmt::format("entry {} must be > 0 m", k));
    if (k > 0 && !(gr.sieves[k] < gr.sieves[k - 1])) t.fail("sieves", fmt::format("must decrease strictly (largest first): entry {} = {:g} m follows {:g} m", k, gr.sieves[k], gr.sieves[k - 1]));
    if (k > 0 && gr.passing[k] > gr.passing[k - 1]) t.fail("passing", fmt::format("must not increase from one sieve to the next smaller one: entry {} = {:g} % follows {:g} %", k, gr.passing[k], gr.passing[k - 1]));
  }
  if (gr.passing[0] != 100.0) t.fail("passing", "must be 100 % at the largest sieve");
  gr.drop_below = t.number_or("drop_below", 0.0, 0.0, kInf, "m");
  if (gr.drop_below > 0) {
    bool found = false;
    for (double sv : gr.sieves) found = found || std::abs(sv - gr.drop_below) <= 1e-12 * sv;
    if (!found) t.fail("drop_below", "must be one of the sieves (the smallest size generated)");
    if (std::abs(gr.drop_below - gr.sieves[0]) <= 1e-12 * gr.sieves[0]) t.fail("drop_below", "must be below the largest sieve");
  }
  gr.renormalise = t.boolean_or("renormalise", true);
  gr.within = t.string_or("within", "uniform", {"uniform", "normal"}) == "normal" ? GenerationSpec::Within::normal : GenerationSpec::Within::uniform;
  gr.deviation = t.number_or("deviation", 0.25, 0.0, 10.0, "-", true);
  t.finish();
  return gr;
}

PlacementSpec parse_placement(Node& pl) {
  PlacementSpec P;
  P.initial_scale = pl.number_or("initial_scale", P.initial_scale, 0.05, 1.0, "-");
  P.increments = static_cast<int>(pl.integer_or("increments", P.increments, 1, 1000));
  P.cycles = pl.integer_or("cycles", P.cycles, 1, 100000000);
  P.overlap = pl.number_or("overlap", P.overlap, 0.0, 1.0, "-", true);
  P.local_damping = pl.number_or("local_damping", P.local_damping, 0.0, 0.99, "-");
  P.max_cycles = pl.integer_or("max_cycles", P.max_cycles, 0, 2000000000LL);
  pl.finish();
  return P;
}

std::vector<ClumpTemplate> parse_template(Node& t, const Scene& s) {
  const int D = s.engine.dim;
  const std::string name = t.string("name");
  const std::string type = t.string("type", {"two_disc", "pebbles", "outline", "random_outline"});
  std::vector<ClumpTemplate> out;
  auto guard = [&](const std::string& key, auto&& fn) {  // a geometric failure named with the key that caused it
    try {
      return fn();
    } catch (const std::runtime_error& e) {
      t.fail(key, e.what());
    }
  };
  if (type == "two_disc") {
    const double ratio = t.number_or("radius_ratio", 1.0, 0.0, 1.0, "-", true);
    const double spacing = t.number("spacing", 0.0, 1.0, "-", true);
    out.push_back(guard("spacing", [&] { return two_disc_template(name, D, ratio, spacing); }));
  } else if (type == "pebbles") {
    const std::vector<double> rows = t.rows("pebbles", D + 1, D == 2 ? "x, y, r (any length unit)" : "x, y, z, r (any length unit)");
    std::vector<std::array<double, 3>> c;
    std::vector<double> r;
    for (std::size_t i = 0; i < rows.size(); i += D + 1) {
      c.push_back({rows[i], rows[i + 1], D == 3 ? rows[i + 2] : 0.0});
      r.push_back(rows[i + D]);
      if (!(r.back() > 0)) t.fail("pebbles", fmt::format("row {}: the radius must be > 0", i / (D + 1)));
    }
    out.push_back(guard("pebbles", [&] { return make_template(name, D, c, r, {}, false); }));
  } else {
    if (D != 2) t.fail("type", "outlines and the bubble pack are 2D: a 3D template lists its pebbles (type = \"pebbles\") or is a two_disc");
    std::vector<std::vector<Point2>> outlines;
    // at most 1000: an outline a thousand times longer than wide (2^31 asked for 1e9 pebbles: a length_error, unnamed)
    const double unit_area = t.number_or("unit_area", 0.0, 0.0, 1000.0, "- (area at unit least width)");
    if (type == "outline") {
      // the vertices listed, or read from a file (a digitised outline): one `x y` per line, # comments
      if (t.has("vertices") == t.has("vertices_file")) t.fail("vertices", "give the outline as vertices = [[x, y], ...] or vertices_file = \"FILE\" (one of them)");
      const std::string key = t.has("vertices") ? "vertices" : "vertices_file";
      std::vector<Point2> o;
      if (key == "vertices") {
        const std::vector<double> v = t.rows("vertices", 2, "x, y (any length unit)");
        for (std::size_t i = 0; i < v.size(); i += 2) o.push_back({v[i], v[i + 1]});
      } else {
        read_data_lines(t, key, s.path, [&](const std::string& line, const std::string& where) {
          std::istringstream ls(line);
          double x, y;
          std::string rest;
          if (!(ls >> x) || !(ls >> y) || (ls >> rest) || !std::isfinite(x) || !std::isfinite(y))
            t.fail(key, where + ": expected two finite numbers, x y");
          o.push_back({x, y});
          if (o.size() > 100000) t.fail(key, where + ": more than 100,000 vertices");
        });
      }
      const std::string bad = polygon_problem(o);
      if (!bad.empty()) t.fail(key, bad);
      outlines.push_back(guard("unit_area", [&] { return fit_outline(o, unit_area); }));
    } else {
      const int n = static_cast<int>(t.integer("corners", 3, 64));
      const double c = t.number("irregularity", -1.0, 1.0, "-");
      if (!(std::fabs(c) < 1.0)) t.fail("irregularity", "must satisfy |c| < 1 (seed 000 eq. 3)");
      const long long count = t.integer_or("count", 1, 1, 1000);
      const auto seed = static_cast<std::uint64_t>(t.integer_or("seed", static_cast<long long>(s.engine.seed), 0, std::numeric_limits<long long>::max()));
      for (long long k = 0; k < count; ++k)
        outlines.push_back(guard("unit_area", [&] { return fit_outline(random_convex_outline(n, c, 1.0, seed, k), unit_area); }));
    }
    const double distance = t.number_or("distance", 150.0, 0.0, 180.0, "degrees", true);
    if (!(distance < 180.0)) t.fail("distance", "must be below 180 degrees (coincident discs)");
    const double ratio = t.number_or("ratio", 0.5, 0.0, 1.0, "-", true);
    const int resolution = static_cast<int>(t.integer_or("resolution", 120, 20, 2000));
    const int max_pebbles = static_cast<int>(t.integer_or("max_pebbles", 64, 1, 1000));
    const double min_coverage = t.number_or("min_coverage", 0.8, 0.0, 1.0, "-");
    const bool from_outline = t.string_or("mass", "outline", {"outline", "pebbles"}) == "outline";
    for (std::size_t k = 0; k < outlines.size(); ++k) {
      const BubblePack b = bubble_pack(outlines[k], distance, ratio, resolution, max_pebbles);
      if (b.covered_fraction < min_coverage)
        t.fail("distance", fmt::format("the bubble pack (distance {:g}, ratio {:g}) covers only {:.3f} of outline {} ({} pebbles), below min_coverage = {:g}: "
                                       "raise distance or lower ratio",
                                       distance, ratio, b.covered_fraction, k, b.r.size(), min_coverage));
      std::vector<std::array<double, 3>> c;
      for (const auto& p : b.c) c.push_back({p[0], p[1], 0.0});
      const std::string tn = outlines.size() > 1 ? fmt::format("{}/{}", name, k + 1) : name;
      out.push_back(guard("vertices", [&] { return make_template(tn, D, c, b.r, outlines[k], from_outline); }));
    }
  }
  if (t.has("mass") && type != "outline" && type != "random_outline") t.fail("mass", "only an outline gives the mass (two_disc and pebbles: their union)");
  for (auto& x : out) x.group = name;
  t.finish();
  return out;
}

TampingSpec parse_tamping(Node& t, const Scene& s) {
  const EngineConfig& ec = s.engine;
  TampingSpec T;
  T.stroke = t.number_or("stroke", T.stroke, 0.0, kInf, "m", true);
  T.speed = t.number_or("speed", T.speed, 0.0, 100.0, "m/s", true);
  T.duration = t.number_or("duration", T.duration, 0.0, kInf, "s", true);
  T.max_pressure = t.number_or("max_pressure", 0.0, 0.0, 1e12, "Pa");
  T.material = t.has("material") ? material_index(t, "material", s.materials) : ec.blocks.at(0).material;
  for (const auto& g : ec.blocks) {
    const ContactParams& kc = ec.table[static_cast<std::size_t>(T.material) * ec.nmat + g.material];
    if (!(kc.kn > 0 || kc.emod > 0 || kc.e_eff > 0))
      t.fail(t.has("material") ? "material" : "stroke", "needs a [[contact]] pair between the plate's material and every block's material");
  }
  if (!s.deposition.enabled) t.fail("stroke", "tamps each deposited stage: needs [deposition] (its settle criterion ends each stage)");
  if (s.packing) t.fail("stroke", "tamps the stages a scene generates, not a packing read from a file");
  if (!s.calibration && ec.walls.size() + 1 > static_cast<std::size_t>(kMaxWalls))
    t.fail("stroke", fmt::format("the plate is one more wall: at most {} walls in all", kMaxWalls));
  t.finish();
  return T;
}

CalibrationSpec parse_calibration(Node& c, const Scene& s) {
  const EngineConfig& ec = s.engine;
  CalibrationSpec C;
  const std::string test = c.string("test", {"biaxial", "triaxial"});
  C.test = test == "biaxial" ? CalibrationSpec::Test::biaxial : CalibrationSpec::Test::triaxial;
  if ((C.test == CalibrationSpec::Test::biaxial) != (ec.dim == 2)) c.fail("test", "biaxial is the 2D test, triaxial the 3D one: it must match scene.dimension");
  if (s.roller) c.fail("test", "a calibration scene has no [roller]");
  if (!ec.walls.empty()) c.fail("test", "the calibration's walls are the servo box around the particles' region: leave out [[wall]]");
  if (ec.blocks.empty() || s.packing) c.fail("test", "needs one generated [[particles]] block (its region is the specimen box)");
  for (std::size_t k = 1; k < ec.blocks.size(); ++k)
    if (ec.blocks[k].lo != ec.blocks[0].lo || ec.blocks[k].hi != ec.blocks[0].hi || s.prep[k].stage != 0)
      c.fail("test", "every [[particles]] block must fill the same region (the specimen box) in stage 0");
  for (int d = 0; d < ec.dim; ++d)
    if (ec.blocks[0].lo[d] <= ec.domain_lo[d] || ec.blocks[0].hi[d] >= ec.domain_hi[d])
      c.fail("test", "the specimen box (the particles' region) must lie inside the domain, with room for the walls to move out");
  C.pressures = c.numbers("pressures", 1, 16, 0.0, 1e10, "Pa");
  for (double p : C.pressures)
    if (!(p > 0)) c.fail("pressures", "every confining pressure must be > 0 Pa");
  C.specimens = static_cast<int>(c.integer_or("specimens", 1, 1, 100));
  C.wall_material = c.has("wall_material") ? material_index(c, "wall_material", s.materials) : ec.blocks[0].material;
  const ContactParams& kc = ec.table[static_cast<std::size_t>(C.wall_material) * ec.nmat + ec.blocks[0].material];
  if (!(kc.kn > 0 || kc.emod > 0 || kc.e_eff > 0))
    c.fail(c.has("wall_material") ? "wall_material" : "test", "needs a [[contact]] pair between the wall material and the grains' material");
  if (c.has("platen_velocity") == c.has("strain_rate"))
    c.fail("platen_velocity", "give either platen_velocity (m/s, constant) or strain_rate (1/s of the present height)");
  C.platen_velocity = c.number_or("platen_velocity", 0.0, 0.0, 100.0, "m/s", true);
  C.strain_rate = c.number_or("strain_rate", 0.0, 0.0, 1e4, "1/s", true);
  C.max_axial_strain = c.number_or("max_axial_strain", C.max_axial_strain, 0.0, 0.6, "-", true);
  C.record_strain = c.number_or("record_strain", C.record_strain, 0.0, C.max_axial_strain, "-", true);
  C.residual_from = c.number_or("residual_from", 0.0, 0.0, C.max_axial_strain, "-");
  if (C.residual_from >= C.max_axial_strain) c.fail("residual_from", "must be below max_axial_strain");
  C.tolerance = c.number_or("tolerance", C.tolerance, 0.0, 0.5, "-", true);
  C.ke_per_particle = c.number_or("ke_per_particle", 0.0, 0.0, kInf, "J");
  C.check_interval = c.number_or("check_interval", C.check_interval, 0.0, kInf, "s", true);
  C.max_consolidation_time = c.number_or("max_consolidation_time", C.max_consolidation_time, 0.0, kInf, "s", true);
  C.consolidation_friction = c.number_or("consolidation_friction", -1.0, 0.0, 10.0, "-");
  C.measure_radius = c.number_or("measure_radius", C.measure_radius, 0.0, 0.5, "-", true);
  if (c.has("servo")) {
    Node sv = c.table("servo");
    C.servo.alpha = sv.number_or("alpha", C.servo.alpha, 0.0, 1.0, "-", true);
    if (C.servo.alpha >= 1.0) sv.fail("alpha", "must be below 1 (PFC: at most 0.5): the servo overshoots otherwise");
    C.servo.max_velocity = sv.number_or("max_velocity", C.servo.max_velocity, 0.0, 100.0, "m/s", true);
    C.servo.integral_steps = sv.number_or("integral_steps", 0.0, 0.0, 1e9, "steps");
    if (C.servo.integral_steps > 0 && C.servo.integral_steps < 10) sv.fail("integral_steps", "must be 0 (PFC's proportional rule) or at least 10 steps");
    sv.finish();
  }
  c.finish();
  return C;
}

}  // namespace rd::scene_detail
