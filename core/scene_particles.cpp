// The [[particles]] blocks of a scene: generated (radius range, size classes, a gradation; lattice or dense;
// stages; mixtures; clump shapes) or explicit (listed positions, a packing file). Keys in apps/scenes/README.md.
#include "core/scene_node.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include "core/clump.hpp"

namespace rd::scene_detail {

namespace {

// Explicit particles (a packing file or a `positions` list): each one's centre inside the domain, radius > 0, and
// the block's count, radius range and bounding box for the time-step and skin estimates.
struct ExplicitParticles {
  ParticleInput p;
  double rmin = kInf, rmax = 0.0;
  std::array<double, 3> lo{kInf, kInf, kInf}, hi{-kInf, -kInf, -kInf};
  // adds one particle; `where` names it in errors (returned, empty when it is fine)
  std::string add(const EngineConfig& ec, const double* x, double r, int mat, const double* v, const double* w, unsigned flags, const std::string& where) {
    const int D = ec.dim, R = D == 2 ? 1 : 3;
    if (!(r > 0) || !std::isfinite(r)) return fmt::format("{}: radius {:g} m must be > 0", where, r);
    for (int d = 0; d < D; ++d)
      if (!std::isfinite(x[d]) || x[d] < ec.domain_lo[d] || x[d] > ec.domain_hi[d])
        return fmt::format("{}: the particle's centre (axis {}: {:g} m) lies outside the domain [{:g}, {:g}] m", where, d, x[d], ec.domain_lo[d],
                           ec.domain_hi[d]);
    for (int d = 0; d < D; ++d) {
      p.x.push_back(x[d]);
      p.v.push_back(v ? v[d] : 0.0);
      lo[d] = std::min(lo[d], x[d] - r);
      hi[d] = std::max(hi[d], x[d] + r);
    }
    for (int d = 0; d < R; ++d) p.w.push_back(w ? w[d] : 0.0);
    p.radius.push_back(r);
    p.material.push_back(mat);
    p.flags.push_back(flags);
    rmin = std::min(rmin, r);
    rmax = std::max(rmax, r);
    return "";
  }
  void describe(GenerationSpec& g) const {
    g.count = static_cast<long long>(p.radius.size());
    g.nclasses = 1;
    g.class_lo[0] = rmin;
    g.class_hi[0] = rmax;
    g.cum[0] = 1.0;
    g.lo = lo;
    g.hi = hi;
  }
};

// A packing as text, one particle per line: x y r (2D) or x y z r (3D), in m, optionally followed by a material name
// (else the block's `material`) and then, optionally, the velocity (D numbers, m/s), the angular velocity (2D: 1,
// 3D: 3 numbers, rad/s) and the flags (bit 1 fixed: translation prescribed; bit 2 rotation locked); '#' starts a
// comment (core/specimen.hpp write_packing writes the first five columns). Relative paths are read from the scene
// file's folder.
ParticleInput read_packing(Node& b, const std::string& scene_path, const EngineConfig& ec, GenerationSpec& g,
                           const std::vector<std::string>& materials) {
  const int D = ec.dim, R = D == 2 ? 1 : 3;
  ExplicitParticles ep;
  const std::filesystem::path file = read_data_lines(b, "file", scene_path, [&](const std::string& line, const std::string& where) {
    std::istringstream ss(line);
    double c[4];
    int got = 0;
    while (got < D + 1 && ss >> c[got]) ++got;
    std::string name;
    std::vector<double> extra;
    bool extra_ok = true;
    if (ss >> name) {
      std::string tok;
      while (ss >> tok) {
        try {
          std::size_t used = 0;
          extra.push_back(std::stod(tok, &used));
          extra_ok = extra_ok && used == tok.size();
        } catch (const std::exception&) {
          extra_ok = false;
        }
      }
    }
    const std::size_t nx = extra.size();
    if (got != D + 1 || !extra_ok || (nx != 0 && nx != static_cast<std::size_t>(D + R) && nx != static_cast<std::size_t>(D + R + 1)))
      b.fail("file", fmt::format("{}: expected {} numbers ({}, r in m), optionally a material name, then optionally {} numbers (velocity in "
                                 "m/s, angular velocity in rad/s) and the flags (0-3), got '{}'",
                                 where, D + 1, D == 2 ? "x y" : "x y z", D + R, line));
    int mat = g.material;
    if (!name.empty()) {
      const auto it = std::find(materials.begin(), materials.end(), name);
      if (it == materials.end()) b.fail("file", fmt::format("{}: unknown material '{}'", where, name));
      mat = static_cast<int>(it - materials.begin());
    }
    unsigned flags = 0;
    if (nx == static_cast<std::size_t>(D + R + 1)) {
      const double f = extra.back();
      if (f != 0 && f != 1 && f != 2 && f != 3) b.fail("file", fmt::format("{}: flags {:g} must be 0-3 (1 fixed, 2 rotation locked)", where, f));
      flags = static_cast<unsigned>(f);
    }
    const std::string err = ep.add(ec, c, c[D], mat, nx ? extra.data() : nullptr, nx ? extra.data() + D : nullptr, flags, where);
    if (!err.empty()) b.fail("file", err);
  });
  if (ep.p.radius.empty()) b.fail("file", fmt::format("{} holds no particles", file.string()));
  ep.describe(g);
  return ep.p;
}

// Particles listed in the scene, as LAMMPS, LIGGGHTS and YADE users write benchmark cases: positions (one row per
// particle, m), radius (one for all) or radii, and optionally velocities (m/s), angular_velocities (rad/s), fixed
// (translation prescribed: it keeps its velocity) and rotation_locked, one entry per particle.
ParticleInput read_listed(Node& b, const EngineConfig& ec, GenerationSpec& g) {
  const int D = ec.dim, R = D == 2 ? 1 : 3;
  const std::vector<double> x = b.rows("positions", D, "m");
  const std::size_t n = x.size() / D;
  std::vector<double> r;
  if (b.has("radius") == b.has("radii")) b.fail("radius", "give radius (one for every particle, m) or radii (one per particle, m)");
  if (b.has("radius")) r.assign(n, b.number("radius", 0.0, kInf, "m", true));
  else r = b.numbers("radii", n, n, 0.0, kInf, "m");
  std::vector<double> v, w;
  if (b.has("velocities")) {
    v = b.rows("velocities", D, "m/s");
    if (v.size() != x.size()) b.fail("velocities", fmt::format("must give one row per particle ({} positions)", n));
  }
  if (b.has("angular_velocities")) {
    w = b.rows("angular_velocities", R, "rad/s");
    if (w.size() != n * R) b.fail("angular_velocities", fmt::format("must give one row of {} per particle ({} positions)", R, n));
  }
  const std::vector<bool> fixed = b.has("fixed") ? b.booleans("fixed", n) : std::vector<bool>(n, false);
  const std::vector<bool> locked = b.has("rotation_locked") ? b.booleans("rotation_locked", n) : std::vector<bool>(n, false);
  ExplicitParticles ep;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned flags = (fixed[i] ? kFlagFixed : 0u) | (locked[i] ? kFlagNoRotation : 0u);
    const std::string err = ep.add(ec, &x[i * D], r[i], g.material, v.empty() ? nullptr : &v[i * D], w.empty() ? nullptr : &w[i * R], flags,
                                   fmt::format("particle {}", i));
    if (!err.empty()) b.fail("positions", err);
  }
  ep.describe(g);
  return ep.p;
}

}  // namespace

void parse_particles(Node& top, Scene& s) {
  const std::string& path = s.path;
  EngineConfig& ec = s.engine;
  const int D = ec.dim;
  auto blocks = top.tables("particles");
  if (blocks.empty()) throw SceneError(fmt::format("{}: key 'particles' is missing: a scene needs at least one [[particles]] block", path));
  for (auto& b : blocks) {
    GenerationSpec g;
    BlockPrep bp;
    bp.name = b.string_or("name", fmt::format("particles[{}]", ec.blocks.size()));
    for (const auto& other : s.prep)
      if (other.name == bp.name) b.fail("name", "duplicate [[particles]] name");
    g.material = material_index(b, "material", s.materials);
    if (b.has("file") || b.has("positions")) {  // explicit particles: every block of the scene lists or reads them
      const std::string key = b.has("file") ? "file" : "positions";
      if (b.has("file") && b.has("positions")) b.fail("positions", "give the particles in `file` or as `positions`, not both");
      for (const auto& other : blocks)
        if (!other.has("file") && !other.has("positions"))
          b.fail(key, "explicit particles (file or positions) and generated [[particles]] blocks do not mix in one scene");
      const ParticleInput p = key == "file" ? read_packing(b, path, ec, g, s.materials) : read_listed(b, ec, g);
      if (!s.packing) s.packing = ParticleInput{};
      auto cat = [](auto& to, const auto& from) { to.insert(to.end(), from.begin(), from.end()); };
      cat(s.packing->x, p.x);
      cat(s.packing->v, p.v);
      cat(s.packing->w, p.w);
      cat(s.packing->radius, p.radius);
      cat(s.packing->material, p.material);
      cat(s.packing->flags, p.flags);
      b.finish();
      ec.blocks.push_back(g);
      s.prep.push_back(bp);
      continue;
    }
    bp.stage = static_cast<int>(b.integer_or("stage", 0, 0, 15));
    bp.dense = b.string_or("placement", "lattice", {"lattice", "dense"}) == "dense";
    g.lo = b.vec("region_lo", D, "m");
    g.hi = b.vec("region_hi", D, "m");
    for (int d = 0; d < D; ++d) {
      if (!(g.hi[d] > g.lo[d])) b.fail("region_hi", fmt::format("component {} must exceed region_lo", d));
      if (g.lo[d] < ec.domain_lo[d] || g.hi[d] > ec.domain_hi[d])
        b.fail("region_hi", fmt::format("the region [{:g}, {:g}] m (axis {}) lies outside the domain [{:g}, {:g}] m", g.lo[d], g.hi[d], d,
                                        ec.domain_lo[d], ec.domain_hi[d]));
    }
    double mean_vol = 0.0;  // mean particle volume (area x thickness in 2D), m^3
    auto vol_moment = [&](double a, double c) {  // mean of r^D over U[a, c]
      return c > a ? (std::pow(c, D + 1) - std::pow(a, D + 1)) / ((D + 1) * (c - a)) : std::pow(a, D);
    };
    const double shape = D == 2 ? M_PI * ec.thickness : 4.0 * M_PI / 3.0;
    double region = D == 2 ? ec.thickness : 1.0;
    for (int d = 0; d < D; ++d) region *= g.hi[d] - g.lo[d];
    if (b.has("gradation")) {
      if (b.has("size_classes") || b.has("radius_min") || b.has("radius_max"))
        b.fail("gradation", "give one of gradation, size_classes or radius_min/radius_max");
      if (!b.has("fill")) b.fail("fill", "a gradation needs fill, the solid fraction of the region its grains make up (V = fill x region)");
      Node t = b.table("gradation");
      Gradation gr = parse_gradation(t);
      const double cap = bp.dense ? (D == 2 ? 0.95 : 0.74) : 0.9;
      const double f = b.number("fill", 0.0, cap, "-", true);
      bp.fill_volume = f * region;
      const GradationPlan plan = plan_gradation(gr, bp.fill_volume, D, ec.thickness);
      if (plan.intervals.empty()) t.fail("drop_below", "leaves no size interval");
      double kept = 0;
      for (const auto& iv : plan.intervals) kept += iv.p;
      if (!(kept > 0)) t.fail("passing", "leaves no mass above drop_below");
      apply_gradation(plan, gr, g);
      bp.gradation = gr;
    } else if (b.has("size_classes")) {
      if (b.has("radius_min") || b.has("radius_max")) b.fail("size_classes", "give either size_classes or radius_min/radius_max");
      const auto& t = b.get("size_classes");
      if (!t.is_array() || t.as_array().empty() || t.as_array().size() > static_cast<std::size_t>(kMaxSizeClasses))
        b.fail("size_classes", fmt::format("must be 1 to {} rows [r_lo (m), r_hi (m), fraction]", kMaxSizeClasses));
      const std::string basis = b.string_or("fraction_basis", "mass", {"mass", "number"});
      std::vector<double> frac;
      g.nclasses = static_cast<int>(t.as_array().size());
      for (int c = 0; c < g.nclasses; ++c) {
        const auto& row = t.as_array()[c];
        double r3[3] = {0, 0, 0};
        bool ok = row.is_array() && row.as_array().size() == 3;
        for (int k = 0; ok && k < 3; ++k) {
          const auto& e = row.as_array()[k];
          ok = e.is_floating() || e.is_integer();
          if (ok) r3[k] = e.is_floating() ? e.as_floating() : static_cast<double>(e.as_integer());
        }
        if (!ok || !(r3[0] > 0) || r3[1] < r3[0] || !(r3[2] >= 0))
          b.fail("size_classes", fmt::format("row {} must be [r_lo > 0, r_hi >= r_lo, fraction >= 0] (m, m, -)", c));
        g.class_lo[c] = r3[0];
        g.class_hi[c] = r3[1];
        // mass fractions become number fractions through each class's mean particle volume
        frac.push_back(basis == "mass" ? r3[2] / vol_moment(r3[0], r3[1]) : r3[2]);
      }
      double tot = 0;
      for (double f : frac) tot += f;
      if (!(tot > 0)) b.fail("size_classes", "fractions must not all be zero");
      double cum = 0;
      for (int c = 0; c < g.nclasses; ++c) {
        cum += frac[c] / tot;
        g.cum[c] = cum;
        mean_vol += frac[c] / tot * shape * vol_moment(g.class_lo[c], g.class_hi[c]);
      }
      g.cum[g.nclasses - 1] = 1.0;
    } else {
      g.nclasses = 1;
      g.class_lo[0] = b.number("radius_min", 0.0, kInf, "m", true);
      g.class_hi[0] = b.number("radius_max", g.class_lo[0], kInf, "m");
      g.cum[0] = 1.0;
      mean_vol = shape * vol_moment(g.class_lo[0], g.class_hi[0]);
    }
    {  // clump grains: `templates` for every size, or [[particles.shape]] tables by size range
      std::string known;
      for (const auto& t : s.templates)
        if (known.find("'" + t.group + "'") == std::string::npos) known += (known.empty() ? "'" : ", '") + t.group + "'";
      auto names = [&](Node& n) {
        const auto& x = n.get("templates");
        if (!x.is_array() || x.as_array().empty()) n.fail("templates", "must be an array of [[template]] names");
        std::vector<int> out;
        for (const auto& e : x.as_array()) {
          if (!e.is_string()) n.fail("templates", "must be an array of [[template]] names");
          const std::string want = e.as_string().str;
          bool found = false;
          for (std::size_t k = 0; k < s.templates.size(); ++k)
            if (s.templates[k].group == want) out.push_back(static_cast<int>(k)), found = true;
          if (!found) n.fail("templates", fmt::format("unknown template '{}' (defined: {})", want, known.empty() ? "none" : known));
        }
        return out;
      };
      if (b.has("templates") && b.has("shape")) b.fail("shape", "give templates (every size) or [[particles.shape]] tables (by size), not both");
      if (b.has("templates")) bp.shapes.push_back({0.0, std::numeric_limits<double>::infinity(), names(b)});
      for (Node& sh : b.tables("shape")) {
        BlockPrep::Shape x;
        const auto range = sh.vec("sizes", 2, "m (grain sizes d = 2 r, [d_lo, d_hi))", 0.0);
        x.d_lo = range[0];
        x.d_hi = range[1];
        if (!(x.d_hi > x.d_lo)) sh.fail("sizes", "must be [d_lo, d_hi] with d_hi > d_lo");
        for (const auto& o : bp.shapes)
          if (x.d_lo < o.d_hi && o.d_lo < x.d_hi) sh.fail("sizes", "overlaps another shape's size range");
        x.templates = names(sh);
        sh.finish();
        bp.shapes.push_back(x);
      }
      if (bp.clumps()) {
        if (!bp.dense)
          b.fail(b.has("templates") ? "templates" : "shape",
                 "clump grains are placed by placement = \"dense\" (random centres and orientations, grown from half size without overlaps)");
        if (!bp.gradation && (bp.shapes.size() > 1 || bp.shapes[0].d_lo > 2.0 * g.rmin() || bp.shapes[0].d_hi <= 2.0 * g.rmax()))
          b.fail("shape", "a block without a gradation takes one shape for all its sizes (`templates`, or one [[particles.shape]] covering them)");
        if (bp.gradation)  // each interval must lie in one shape's range or in none: the counts use its grains' solid
          for (std::size_t k = 0; k + 1 < bp.gradation->sieves.size(); ++k) {
            const double hi = bp.gradation->sieves[k], lo = bp.gradation->sieves[k + 1], mid = 0.5 * (lo + hi);
            if (lo < bp.gradation->drop_below * (1 - 1e-12)) break;
            const std::vector<int>* t = bp.templates_at(mid);
            if (bp.templates_at(lo) != t || bp.templates_at(hi * (1 - 1e-12)) != t)
              b.fail("shape", fmt::format("the sieve interval {:g}-{:g} m straddles a shape's size range: ranges must end on sieves", lo, hi));
          }
        if (!bp.gradation) {  // one shape for every size: the mean grain's solid over the disc's (sphere's) of its size
          const auto& all = bp.shapes[0].templates;
          double factor = 0;
          for (int k : all) factor += s.templates[k].ball_ratio() / static_cast<double>(all.size());
          mean_vol *= factor;
        }
      }
    }
    if (b.has("breakable")) {  // seed 000's breakable grains: random convex outlines meshed into bonded triangles
      Node t = b.table("breakable");
      if (D != 2) b.fail("breakable", "breakable grains are 2D (rigid triangles)");
      if (bp.clumps()) b.fail("breakable", "a block's grains are clumps (templates) or breakable, not both");
      BlockPrep::Breakable k;
      // the mesh has 3 N triangles: N in 4-6 keeps it within the seed's 12-20
      const std::string mesh = "an integer or [lo, hi] in 4-6 (the mesh's 3 N triangles within seed 000's 12-20)";
      const auto& c = t.get("corners");
      if (c.is_integer()) {
        k.corners_lo = k.corners_hi = static_cast<int>(c.as_integer());
      } else if (c.is_array() && c.as_array().size() == 2 && c.as_array()[0].is_integer() && c.as_array()[1].is_integer()) {
        k.corners_lo = static_cast<int>(c.as_array()[0].as_integer());
        k.corners_hi = static_cast<int>(c.as_array()[1].as_integer());
      } else {
        t.fail("corners", "must be " + mesh);
      }
      if (k.corners_lo < 4 || k.corners_hi > 6 || k.corners_hi < k.corners_lo) t.fail("corners", "must be " + mesh);
      k.irregularity = t.number_or("irregularity", 0.5, -1.0, 1.0, "-");
      if (!(std::fabs(k.irregularity) < 1.0)) t.fail("irregularity", "must lie in (-1, 1) (|c| < 1: seed 000 eq. 3)");
      k.k_normal = t.number("bond_kn", 0.0, kInf, "N/m", true);
      k.k_shear = t.number("bond_ks", 0.0, kInf, "N/m", true);
      k.bond.tensile = t.number("tensile_strength", 0.0, kInf, "Pa", true);
      k.bond.cohesion = t.number("cohesion", 0.0, kInf, "Pa", true);
      k.bond.tan_phi = std::tan(t.number_or("friction_angle", 0.0, 0.0, 89.0, "degrees") * M_PI / 180.0);
      k.bond.beta_m = t.number_or("moment_factor", 1.0, 0.0, 1.0, "-");
      t.finish();
      // the mean outline's area over its circle's, over 256 outlines of the block's corners (what fill counts with)
      double ratio = 0;
      for (int i = 0; i < 256; ++i) {
        const int n = k.corners_lo + i % (k.corners_hi - k.corners_lo + 1);
        ratio += polygon_props(random_convex_outline(n, k.irregularity, 1.0, ec.seed, i)).area / M_PI / 256.0;
      }
      k.area_ratio = ratio;
      if (!bp.gradation) mean_vol *= ratio;  // (a gradation counts with it interval by interval: count_gradation)
      bp.breakable = k;
    }
    g.gap = b.number_or("gap", 0.05, 0.0, 10.0, "-");
    g.random_velocity = b.number_or("random_velocity", 0.0, 0.0, kInf, "m/s");
    if (bp.gradation) {
      if (b.has("count")) b.fail("count", "a gradation is generated until each interval's volume is reached: give fill, not count");
    } else if (b.has("count") == b.has("fill")) {
      b.fail("count", "give either count (particles) or fill (solid fraction of the region)");
    } else if (b.has("count")) {
      g.count = b.integer("count", 1, 2000000000LL);
    } else {
      const double f = b.number("fill", 0.0, bp.dense ? (D == 2 ? 0.95 : 0.74) : 0.9, "-", true);
      g.count = std::max(1LL, static_cast<long long>(std::llround(f * region / mean_vol)));
      bp.fill_volume = f * region;
    }
    if (bp.dense && !bp.gradation) bp.fill_volume = g.count * mean_vol;
    if (bp.stage > 0 && !bp.dense) b.fail("stage", "a later stage fills the space the settled ones leave free: it needs placement = \"dense\"");
    const long long cap = bp.dense ? std::numeric_limits<long long>::max() : g.capacity(D);
    if (g.count > cap)
      b.fail(b.has("count") ? "count" : "fill",
             fmt::format("{} particles do not fit the region without overlap: the placement lattice (spacing 2 r_max (1 + gap) = {:g} m) has "
                         "{} sites; enlarge the region or lower the count",
                         g.count, 2.0 * g.rmax() * (1.0 + g.gap), cap));
    // [particles.mixture] (seed 003): a second material mixed at random into the block, a volume fraction of its solid
    std::optional<std::pair<GenerationSpec, BlockPrep>> mixed;
    if (b.has("mixture")) {
      if (!bp.gradation || !bp.dense) b.fail("mixture", "a mixture needs a gradation and placement = \"dense\" (the grains are mixed at random)");
      Node t = b.table("mixture");
      const int mat = material_index(t, "material", s.materials);
      if (mat == g.material) t.fail("material", "must differ from the block's material");
      const double f = t.number("volume_fraction", 0.0, 1.0, "-");
      const double ratio = t.number_or("size_ratio", 1.0, 0.0, 10.0, "-", true);
      t.finish();
      const double V = bp.fill_volume;
      if (f > 0.0) {
        BlockPrep mp = bp;
        mp.name = bp.name + "+" + s.materials[mat];
        for (double& sv : mp.gradation->sieves) sv *= ratio;
        if (mp.gradation->drop_below > 0) mp.gradation->drop_below *= ratio;
        mp.fill_volume = f * V;
        GenerationSpec mg = g;
        mg.material = mat;
        apply_gradation(plan_gradation(*mp.gradation, mp.fill_volume, D, ec.thickness), *mp.gradation, mg);
        mixed.emplace(mg, mp);
      }
      bp.fill_volume = (1.0 - f) * V;
      apply_gradation(plan_gradation(*bp.gradation, bp.fill_volume, D, ec.thickness), *bp.gradation, g);
    }
    b.finish();
    // blocks of one stage are placed together: their regions must not overlap (a mixture's two parts share theirs)
    for (std::size_t k = 0; k < ec.blocks.size(); ++k) {
      if (s.prep[k].stage != bp.stage || s.packing) continue;
      bool apart = false;
      for (int d = 0; d < D; ++d) apart = apart || g.lo[d] >= ec.blocks[k].hi[d] || ec.blocks[k].lo[d] >= g.hi[d];
      if (!apart)
        b.fail("region_lo", fmt::format("the regions of [[particles]] '{}' and '{}' overlap in stage {}: blocks placed together need disjoint regions "
                                        "(or put one into a later stage)",
                                        s.prep[k].name, bp.name, bp.stage));
    }
    ec.blocks.push_back(g);
    s.prep.push_back(bp);
    if (mixed) {
      mixed->second.mixed_with = static_cast<int>(s.prep.size()) - 1;
      ec.blocks.push_back(mixed->first);
      s.prep.push_back(mixed->second);
    }
  }
  for (std::size_t k = 0; k < s.prep.size(); ++k) {
    if (!s.prep[k].breakable) continue;
    for (std::size_t j = 0; j < s.prep.size(); ++j)
      if (s.prep[j].clumps())
        throw SceneError(fmt::format("{}: [[particles]] '{}': breakable grains and clumps ('{}') do not mix in one scene", path, s.prep[k].name,
                                     s.prep[j].name));
  }
  for (std::size_t k = 0; k < s.prep.size(); ++k) {
    if (!s.prep[k].clumps()) continue;
    for (std::size_t j = 0; j < s.prep.size(); ++j)
      if (s.prep[j].stage != 0 || !s.prep[j].dense)
        throw SceneError(fmt::format("{}: [[particles]] '{}': a scene with clump grains (templates) places every block at once, in stage 0 with placement = "
                                     "\"dense\"; '{}' is {}",
                                     path, s.prep[k].name, s.prep[j].name, s.prep[j].dense ? fmt::format("in stage {}", s.prep[j].stage) : std::string("a lattice block")));
  }
}

}  // namespace rd::scene_detail
