#include "core/scene.hpp"

#include "core/scene_node.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <toml.hpp>

namespace rd {

using namespace scene_detail;

namespace {

ContactParams parse_contact(Node& c, int dim) {
  ContactParams p;
  const std::string model = c.string("model", {"linear", "rolling", "hertz_mindlin"});
  if (model == "hertz_mindlin") {
    if (dim != 3) c.fail("model", "hertz_mindlin is available in 3D only");
    p.model = NormalModel::hertz_mindlin;
    const double young = c.number("young", 0.0, kInf, "Pa", true);
    const double nu = c.number("poisson", 0.0, 0.5, "", false);
    // Both bodies of the pair share E and nu: E* = E / (2 (1 - nu^2)), G* = E / (4 (2 - nu)(1 + nu)).
    p.e_eff = young / (2.0 * (1.0 - nu * nu));
    p.g_eff = young / (4.0 * (2.0 - nu) * (1.0 + nu));
  } else {
    const bool direct = c.has("kn");
    if (direct == c.has("emod"))
      c.fail(direct ? "emod" : "kn", "give either kn and ks (N/m) or emod and kappa (effective modulus, stiffness ratio)");
    if (direct) {
      p.kn = c.number("kn", 0.0, kInf, "N/m", true);
      p.ks = c.number("ks", 0.0, kInf, "N/m");
    } else {
      p.stiffness_from_modulus = true;
      p.emod = c.number("emod", 0.0, kInf, "Pa", true);
      p.kappa = c.number_or("kappa", 1.0, 0.0, kInf, "", true);
    }
  }
  p.mu = c.number_or("mu", 0.0, 0.0, 100.0, "");
  p.mu_r = model == "rolling" ? c.number("mu_r", 0.0, 100.0, "") : 0.0;
  const int forms = int(c.has("restitution")) + int(c.has("beta_n")) + int(c.has("gamma_n"));
  if (forms > 1) c.fail("restitution", "give one damping form: restitution, beta_n (+ beta_s) or gamma_n (+ gamma_t)");
  if (c.has("restitution")) {
    const double e = c.number("restitution", 0.0, 1.0, "", true);
    p.beta_n = p.beta_s = damping_ratio_from_restitution(e);
  } else if (c.has("gamma_n")) {
    p.damping = DampingForm::per_mass;
    p.gamma_n = c.number("gamma_n", 0.0, kInf, "1/s");
    p.gamma_t = c.number_or("gamma_t", 0.0, 0.0, kInf, "1/s");
  } else {
    p.beta_n = c.number_or("beta_n", 0.0, 0.0, 0.999, "");
    p.beta_s = c.number_or("beta_s", p.beta_n, 0.0, 0.999, "");
  }
  p.dashpot_mode = static_cast<int>(c.integer_or("dashpot_mode", 0, 0, 3));
  p.friction_on_total_normal = c.boolean_or("friction_on_total_normal", false);
  return p;
}

}  // namespace

double damping_ratio_from_restitution(double e) {
  const double l = std::log(e);
  return -l / std::sqrt(M_PI * M_PI + l * l);
}
double restitution_from_damping_ratio(double beta) { return std::exp(-M_PI * beta / std::sqrt(1.0 - beta * beta)); }

namespace {

// toml11 parses nested arrays and inline tables by recursion: thousands of '[' overflow the stack (a segfault,
// not an error). Arrays in scenes nest two deep (rows of numbers); refuse more than kMaxNesting before parsing. Not
// 32: toml11's formatting of a value for an error message doubles its time with each level (27 levels: 16 s).
constexpr int kMaxNesting = 8;
constexpr std::size_t kMaxSceneBytes = std::size_t(256) << 20;
// toml11 looks for each value's comments along its whole line: a line of L characters costs L per value on it, so
// checking grew as L^2 (an array of 80,000 numbers on one 400 kB line: 13 s; 32 kB lines keep a 1 MB file under 3 s).
constexpr std::size_t kMaxLineLength = 32768;

// Nesting depth and line length, before toml11 parses.
void check_structure(const std::string& text, const std::string& path) {
  enum class In { code, comment, basic, literal };
  In in = In::code;
  bool multi = false;  // inside a """...""" or '''...''' string
  int depth = 0, line = 1;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n' || i + 1 == text.size()) {
      if (i + 1 - line_start > kMaxLineLength)
        throw SceneError(fmt::format("{}:{}: a line of {} characters: at most {} (break a long array over several lines, or give the list in a "
                                     "file: positions and packings take `file = ...`)",
                                     path, line, i + 1 - line_start, kMaxLineLength));
      line_start = i + 1;
    }
    if (c == '\n') {
      ++line;
      if (in == In::comment || !multi) in = In::code;  // a comment ends; a one-line string left open: the parser names it
      continue;
    }
    switch (in) {
      case In::comment: break;
      case In::basic:
      case In::literal: {
        const char q = in == In::basic ? '"' : '\'';
        if (in == In::basic && c == '\\' && i + 1 < text.size() && text[i + 1] != '\n') ++i;  // an escaped quote or backslash
        else if (c == q && (!multi || text.compare(i, 3, std::string(3, q)) == 0)) {
          in = In::code;
          if (multi) i += 2;
        }
        break;
      }
      case In::code:
        if (c == '#') in = In::comment;
        else if (c == '"' || c == '\'') {
          in = c == '"' ? In::basic : In::literal;
          multi = text.compare(i, 3, std::string(3, c)) == 0;
          if (multi) i += 2;
        } else if (c == '[' || c == '{') {
          if (++depth > kMaxNesting)
            throw SceneError(fmt::format("{}:{}: arrays or inline tables nested more than {} deep: not a scene", path, line, kMaxNesting));
        } else if (c == ']' || c == '}') {
          depth = std::max(0, depth - 1);
        }
        break;
    }
  }
}

// toml11 turns a number beyond the double or 64-bit range into the largest one (1e999 -> 1.8e308,
// 99999999999999999999 -> 9.2e18) instead of failing: refuse those values wherever they are, naming the key.
void check_overflow(const toml::value& v, const std::string& key, const std::string& path) {
  auto fail = [&](const std::string& what) {
    throw SceneError(fmt::format("{}:{}: key '{}' = {}: {}", path, v.location().line(), key, show(v), what));
  };
  if (v.is_floating() && std::fabs(v.as_floating()) == std::numeric_limits<double>::max())
    fail("beyond the range of a double (|x| < 1.8e308)");
  if (v.is_integer() && (v.as_integer() == std::numeric_limits<long long>::max() || v.as_integer() == std::numeric_limits<long long>::min()))
    fail("beyond the range of a 64-bit integer");
  if (v.is_table())
    for (const auto& [k, x] : v.as_table()) check_overflow(x, key.empty() ? k : key + "." + k, path);
  if (v.is_array())
    for (std::size_t i = 0; i < v.as_array().size(); ++i) check_overflow(v.as_array()[i], fmt::format("{}[{}]", key, i), path);
}

toml::value parse_toml(const std::string& text, const std::string& path) {
  if (text.size() > kMaxSceneBytes)
    throw SceneError(fmt::format("{}: {} bytes: a scene file may hold at most {} MiB (particles in bulk go in a packing file)", path, text.size(),
                                 kMaxSceneBytes >> 20));
  check_structure(text, path);
  toml::value root;
  try {
    std::istringstream in(text);
    root = toml::parse(in, path);
  } catch (const std::exception& e) {
    throw SceneError(fmt::format("{}: not valid TOML: {}", path, e.what()));
  }
  check_overflow(root, "", path);
  return root;
}

}  // namespace

std::uint64_t fnv1a64(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::string fnv1a64_hex(const std::string& s) { return fmt::format("{:016x}", fnv1a64(s)); }

namespace {
// Keys sorted (toml11 keeps a hash map), full double precision; no comments, no layout.
std::string canonical(const toml::value& root) {
  std::function<std::string(const toml::value&)> canon = [&](const toml::value& v) -> std::string {
    if (v.is_table()) {
      std::map<std::string, const toml::value*> sorted;
      for (const auto& [k, x] : v.as_table()) sorted[k] = &x;
      std::string r = "{";
      for (const auto& [k, x] : sorted) r += k + "=" + canon(*x) + ";";
      return r + "}";
    }
    if (v.is_array()) {
      std::string r = "[";
      for (const auto& x : v.as_array()) r += canon(x) + ",";
      return r + "]";
    }
    if (v.is_floating()) return fmt::format("{:.17g}", v.as_floating());
    return show(v);
  };
  return canon(root);
}
}  // namespace

std::string specimen_text(const std::string& text, const std::string& path) {
  toml::value root = parse_toml(text, path);
  auto& t = root.as_table();
  for (const char* k : {"roller", "settlement", "measure", "layers", "output"}) t.erase(k);
  if (t.count("run") && t.at("run").is_table()) t.at("run").as_table().erase("time");
  return canonical(root);
}

std::string canonical_scene_text(const std::string& text, const std::string& path) { return canonical(parse_toml(text, path)); }

std::string set_scene_key(const std::string& text, const std::string& path, const std::string& key, const std::string& value) {
  toml::value root = parse_toml(text, path);
  toml::value parsed;
  const bool remove = value.empty();
  try {
    if (!remove) {
      std::istringstream in("v = " + value);
      parsed = toml::find(toml::parse(in, key), "v");
    }
  } catch (const std::exception& e) {
    throw SceneError(fmt::format("{}: sweep value '{}' for key '{}' is not a TOML value (a number, a string in quotes, a bool or an array)",
                                 path, value, key));
  }
  // walk "a.b[2].c": every part but the last must exist
  toml::value* cur = &root;
  std::size_t pos = 0;
  while (true) {
    const std::size_t dot = key.find('.', pos);
    std::string part = key.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos);
    long long index = -1;
    if (const auto br = part.find('['); br != std::string::npos && part.back() == ']') {
      try {
        index = std::stoll(part.substr(br + 1, part.size() - br - 2));
      } catch (const std::exception&) {
        throw SceneError(fmt::format("{}: sweep key '{}': bad index in '{}'", path, key, part));
      }
      part = part.substr(0, br);
    }
    if (!cur->is_table()) throw SceneError(fmt::format("{}: sweep key '{}': '{}' is not inside a table", path, key, part));
    auto& tab = cur->as_table();
    const bool last = dot == std::string::npos;
    if (last && index < 0) {
      if (remove) tab.erase(part);
      else tab[part] = parsed;
      break;
    }
    if (!tab.count(part)) throw SceneError(fmt::format("{}: sweep key '{}': the scene has no '{}'", path, key, part));
    cur = &tab.at(part);
    if (index >= 0) {
      if (!cur->is_array() || index >= static_cast<long long>(cur->as_array().size()))
        throw SceneError(fmt::format("{}: sweep key '{}': '{}' has no entry [{}]", path, key, part, index));
      cur = &cur->as_array()[static_cast<std::size_t>(index)];
    }
    if (last) {
      *cur = parsed;
      break;
    }
    pos = dot + 1;
  }
  std::ostringstream o;
  o << toml::format(root);
  return o.str();
}

Scene parse_scene(const std::string& text, const std::string& path) {
  Scene s;
  s.path = path;
  s.text = text;
  const toml::value root = parse_toml(text, path);
  Node top(root, "", path);
  EngineConfig& ec = s.engine;

  Node sc = top.table("scene");
  s.name = sc.string_or("name", "unnamed");
  ec.dim = static_cast<int>(sc.integer("dimension", 2, 3));
  const int D = ec.dim;
  ec.seed = static_cast<std::uint64_t>(sc.integer_or("seed", 1, 0, std::numeric_limits<long long>::max()));
  ec.thickness = D == 2 ? sc.number_or("thickness", 1.0, 0.0, kInf, "m", true) : 1.0;
  if (D == 3 && sc.has("thickness")) sc.fail("thickness", "only 2D scenes have an out-of-plane thickness");
  ec.gravity = sc.vec_or("gravity", D, D == 2 ? std::array<double, 3>{0, -9.81, 0} : std::array<double, 3>{0, 0, -9.81}, "m/s^2");
  ec.rotation_locked = !sc.boolean_or("rotation", true);
  sc.finish();

  Node dom = top.table("domain");
  ec.domain_lo = dom.vec("lo", D, "m");
  ec.domain_hi = dom.vec("hi", D, "m");
  for (int d = 0; d < D; ++d)
    if (!(ec.domain_hi[d] > ec.domain_lo[d])) dom.fail("hi", fmt::format("component {} must exceed domain.lo ({:g} m)", d, ec.domain_lo[d]));
  dom.finish();

  auto mats = top.tables("material");
  if (mats.empty()) throw SceneError(fmt::format("{}: key 'material' is missing: define at least one [[material]]", path));
  for (auto& m : mats) {
    const std::string name = m.string("name");
    for (const auto& other : s.materials)
      if (other == name) m.fail("name", "material defined twice");
    s.materials.push_back(name);
    ec.density.push_back(m.number("density", 0.0, kInf, "kg/m^3", true));
    m.finish();
  }
  ec.nmat = static_cast<int>(s.materials.size());
  ec.table.assign(ec.nmat * ec.nmat, ContactParams{});
  std::vector<char> set(ec.nmat * ec.nmat, 0);
  auto contacts = top.tables("contact");
  if (contacts.empty()) throw SceneError(fmt::format("{}: key 'contact' is missing: define at least one [[contact]]", path));
  for (auto& c : contacts) {
    const auto& pr = c.get("pair");
    if (!pr.is_array() || pr.as_array().size() != 2 || !pr.as_array()[0].is_string() || !pr.as_array()[1].is_string())
      c.fail("pair", "must be two material names, e.g. pair = [\"sand\", \"sand\"]");
    int ab[2];
    for (int k = 0; k < 2; ++k) {
      const std::string nm = pr.as_array()[k].as_string().str;
      ab[k] = -1;
      for (int i = 0; i < ec.nmat; ++i)
        if (s.materials[i] == nm) ab[k] = i;
      if (ab[k] < 0) c.fail("pair", "unknown material '" + nm + "'");
    }
    const ContactParams p = parse_contact(c, D);
    if (set[ab[0] * ec.nmat + ab[1]]) c.fail("pair", "this pair is defined twice");
    ec.table[ab[0] * ec.nmat + ab[1]] = p;
    ec.table[ab[1] * ec.nmat + ab[0]] = p;
    set[ab[0] * ec.nmat + ab[1]] = set[ab[1] * ec.nmat + ab[0]] = 1;
    c.finish();
  }

  for (auto& w : top.tables("wall")) {
    WallSpec ws;
    const std::string type = w.string("type", D == 2 ? std::vector<std::string>{"plane", "segment"} : std::vector<std::string>{"plane"});
    ws.material = material_index(w, "material", s.materials);
    ws.velocity = w.vec_or("velocity", D, {0, 0, 0}, "m/s");
    if (w.has("amplitude") || w.has("frequency") || w.has("at_bed_top") || w.has("phase")) {
      WallMotion m;
      m.wall = static_cast<int>(ec.walls.size());
      m.amplitude = w.number("amplitude", 0.0, kInf, "m");
      m.frequency = w.number("frequency", 0.0, kInf, "Hz", true);
      m.phase = w.number_or("phase", 0.0, -2.0 * M_PI, 2.0 * M_PI, "rad");
      m.at_bed_top = w.boolean_or("at_bed_top", false);
      if (type != "plane" && m.at_bed_top) w.fail("at_bed_top", "only a plane can be placed at the bed's top");
      s.wall_motions.push_back(m);
    }
    if (type == "plane") {
      ws.type = WallSpec::Type::plane;
      ws.point = w.vec("point", D, "m");
      ws.normal = unit_vector(w, "normal", w.vec("normal", D, "-"), D);
    } else {
      if (!s.wall_motions.empty() && s.wall_motions.back().wall == static_cast<int>(ec.walls.size()) && !w.has("direction"))
        w.fail("direction", "an oscillating segment needs its direction of motion");
      ws.type = WallSpec::Type::segment;
      ws.point = w.vec("p0", D, "m");
      ws.point2 = w.vec("p1", D, "m");
      if (ws.point == ws.point2) w.fail("p1", "a segment needs two different end points");
    }
    if (!s.wall_motions.empty() && s.wall_motions.back().wall == static_cast<int>(ec.walls.size())) {
      WallMotion& m = s.wall_motions.back();
      // default: along the plane's normal, towards the particles (the plate first presses into the bed)
      m.direction = unit_vector(w, "direction", w.vec_or("direction", D, ws.normal, "-"), D);
      if (m.at_bed_top && std::fabs(ws.normal[D - 1]) < 0.99)
        w.fail("at_bed_top", "the plane must face down (normal along minus the last axis) to rest on the bed");
    }
    w.finish();
    ec.walls.push_back(ws);
    if (ec.walls.size() > static_cast<std::size_t>(kMaxWalls)) w.fail("type", fmt::format("at most {} walls", kMaxWalls));
  }

  for (Node& t : top.tables("template")) {
    for (const auto& other : s.templates)
      if (t.has("name") && other.group == t.get("name").as_string().str) t.fail("name", "duplicate [[template]] name");
    for (auto& tp : parse_template(t, s)) s.templates.push_back(std::move(tp));
  }
  parse_particles(top, s);
  if (top.has("placement")) {
    Node pl = top.table("placement");
    s.placement = parse_placement(pl);
  }

  if (top.has("roller")) {
    Node r = top.table("roller");
    parse_roller(r, s);
  }
  if (top.has("calibration")) {
    Node c = top.table("calibration");
    s.calibration = parse_calibration(c, s);
  }

  {
    std::set<std::string> names;
    for (Node& m : top.tables("measure")) {
      MeasureSpec ms;
      ms.name = m.string_or("name", fmt::format("m{}", s.measures.size()));
      if (ms.name.empty() || ms.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") != std::string::npos)
        m.fail("name", "must be letters, digits and _");
      if (!names.insert(ms.name).second) m.fail("name", "duplicate measure name");
      const double radius = m.number("radius", 0.0, kInf, "m", true);
      if (m.has("centre") == m.has("from")) m.fail("centre", "give centre (one region) or from, to and count (a row)");
      if (m.has("centre")) {
        ms.regions.push_back(Region{m.vec("centre", D, "m"), radius});
      } else {
        const auto a = m.vec("from", D, "m"), b = m.vec("to", D, "m");
        const int n = static_cast<int>(m.integer("count", 1, 1000));
        for (int k = 0; k < n; ++k) {
          Region g;
          g.radius = radius;
          for (int d = 0; d < D; ++d) g.centre[d] = n == 1 ? a[d] : a[d] + (b[d] - a[d]) * k / (n - 1);
          ms.regions.push_back(g);
        }
      }
      for (const Region& g : ms.regions)
        for (int d = 0; d < D; ++d)
          if (g.centre[d] < ec.domain_lo[d] || g.centre[d] > ec.domain_hi[d])
            m.fail(m.has("centre") ? "centre" : "from", "every region centre must lie inside the domain");
      if (m.has("e_max") != m.has("e_min")) m.fail(m.has("e_max") ? "e_min" : "e_max", "give both e_max and e_min, or neither");
      if (m.has("e_max")) {
        ms.e_min = m.number("e_min", 0.0, kInf, "-", true);
        ms.e_max = m.number("e_max", ms.e_min, kInf, "-", true);
      }
      m.finish();
      s.measures.push_back(ms);
    }
  }

  if (top.has("layers")) {
    Node ly = top.table("layers");
    LayersSpec sp;
    const auto xr = ly.vec("x", 2, "m");
    if (!(xr[1] > xr[0])) ly.fail("x", "must be [x_min, x_max] with x_max > x_min (m)");
    sp.x = {xr[0], xr[1]};
    if (D == 3) {
      const auto yr = ly.vec("y", 2, "m");
      if (!(yr[1] > yr[0])) ly.fail("y", "must be [y_min, y_max] with y_max > y_min (m)");
      sp.y = {yr[0], yr[1]};
    }
    sp.bands = static_cast<int>(ly.integer_or("bands", 2, 1, kMaxBoxes));
    sp.bottom = ly.number_or("bottom", ec.domain_lo[D - 1], ec.domain_lo[D - 1], ec.domain_hi[D - 1], "m");
    double rmax = 0.0;
    for (const auto& g : ec.blocks) rmax = std::max(rmax, g.rmax());
    sp.column_width = ly.number_or("column_width", 4.0 * rmax, 0.0, kInf, "m", true);
    // the surface is found column by column: a width of 1e-9 m meant 1e9 columns and no progress
    const double columns = (sp.x[1] - sp.x[0]) / sp.column_width * (D == 3 ? (sp.y[1] - sp.y[0]) / sp.column_width : 1.0);
    if (columns > 1e5)
      ly.fail("column_width", fmt::format("gives {:.3g} columns over the layers' x{} range: allowed at most 1e5 (the surface is found per column)",
                                          columns, D == 3 ? " and y" : ""));
    ly.finish();
    s.layers = sp;
  }

  if (top.has("fields")) {
    Node fg = top.table("fields");
    FieldGrid g;
    g.lo = fg.vec("lo", D, "m");
    g.hi = fg.vec("hi", D, "m");
    for (int d = 0; d < D; ++d)
      if (!(g.hi[d] > g.lo[d])) fg.fail("hi", "must exceed lo on every axis (m)");
    const auto c = fg.vec("cells", D, "-", 1, 10000);
    for (int d = 0; d < D; ++d) {
      if (c[d] != std::floor(c[d])) fg.fail("cells", "must be whole numbers of cells, [1, 10000] per axis");
      g.cells[d] = static_cast<int>(c[d]);
    }
    if (g.count(D) > 4000000) fg.fail("cells", "at most 4e6 cells in all");
    fg.finish();
    s.fields = g;
  }

  if (top.has("settlement")) {
    Node st = top.table("settlement");
    SettlementSpec sp;
    const auto xr = st.vec("x", 2, "m");
    sp.x = {xr[0], xr[1]};
    if (!(xr[1] > xr[0])) st.fail("x", "must be [x_min, x_max] with x_max > x_min (m)");
    if (D == 3) {
      const auto yr = st.vec("y", 2, "m");
      sp.y = {yr[0], yr[1]};
      if (!(yr[1] > yr[0])) st.fail("y", "must be [y_min, y_max] with y_max > y_min (m)");
    }
    const auto& dv = st.get("depths");
    if (!dv.is_array() || dv.as_array().empty() || dv.as_array().size() > static_cast<std::size_t>(kMaxBoxes))
      st.fail("depths", fmt::format("must be an array of 1 to {} depths (m, >= 0)", kMaxBoxes));
    for (const auto& e : dv.as_array()) {
      const double d = e.is_floating() ? e.as_floating() : (e.is_integer() ? static_cast<double>(e.as_integer()) : -1.0);
      if (!(d >= 0.0)) st.fail("depths", "every depth must be a number >= 0 (m)");
      sp.depths.push_back(d);
    }
    sp.thickness = st.number("thickness", 0.0, kInf, "m", true);
    st.finish();
    if (!top.has("roller")) throw SceneError(fmt::format("{}: key 'settlement': needs a [roller] (it is recorded at the end of every pass)", path));
    s.settlement = sp;
  }

  if (top.has("deposition")) {
    Node dp = top.table("deposition");
    DepositionSpec& d = s.deposition;
    d.enabled = dp.boolean_or("enabled", true);
    d.max_time = dp.number_or("max_time", d.max_time, 0.0, kInf, "s", true);
    d.min_time = dp.number_or("min_time", d.min_time, 0.0, d.max_time, "s");
    d.ke_per_particle = dp.number_or("ke_per_particle", d.ke_per_particle, 0.0, kInf, "J", true);
    d.local_damping = dp.number_or("local_damping", d.local_damping, 0.0, 0.99, "-");
    d.check_interval = dp.number_or("check_interval", d.check_interval, 0.0, kInf, "s", true);
    if (dp.has("friction")) d.friction = dp.number("friction", 0.0, 100.0, "-");
    if (dp.has("dashpot_mode")) d.dashpot_mode = static_cast<int>(dp.integer("dashpot_mode", 0, 3));
    if (dp.has("target_porosity")) {
      if (d.friction) dp.fail("target_porosity", "the friction servo chooses the deposition friction: give friction or target_porosity");
      d.target_porosity = dp.number("target_porosity", 0.0, 1.0, "-", true);
      d.porosity_tolerance = dp.number_or("porosity_tolerance", d.porosity_tolerance, 0.0, 0.1, "-", true);
      const auto fr = dp.vec_or("friction_range", 2, {d.friction_range[0], d.friction_range[1], 0.0}, "-");
      if (!(fr[0] >= 0 && fr[1] > fr[0] && fr[1] <= 100)) dp.fail("friction_range", "must be [lo, hi] with 0 <= lo < hi <= 100");
      d.friction_range = {fr[0], fr[1]};
      d.max_trials = static_cast<int>(dp.integer_or("max_trials", d.max_trials, 3, 100));
    }
    dp.finish();
  }
  if (top.has("tamping")) {
    Node tp = top.table("tamping");
    s.tamping = parse_tamping(tp, s);
  }

  Node rn = top.table("run");
  s.run_time = rn.number("time", 0.0, kInf, "s");
  {
    const auto& dt = rn.get("dt");
    if (dt.is_string()) {
      if (dt.as_string().str != "auto") rn.fail("dt", "must be \"auto\" or a time step in s, (0, inf)");
      s.dt_auto = true;
    } else {
      s.dt_auto = false;
      s.dt_fixed = rn.number("dt", 0.0, kInf, "s", true);
    }
  }
  s.dt_safety = rn.number_or("safety", s.dt_safety, 0.0, 1.0, "-", true);
  ec.local_damping = rn.number_or("local_damping", 0.0, 0.0, 0.99, "-");
  ec.track_energy = rn.boolean_or("track_energy", true);
  {  // checked here so that a typo is named with its file and key: the menu's entries, and every space name
     // Kokkos has (one this build lacks is refused when the engine is made, listing the build's)
    std::vector<std::string> kernels = kernel_menu(), spaces = kokkos_space_names();
    spaces.insert(spaces.begin(), "default");
    kernels.insert(kernels.begin(), "auto");
    for (const auto& a : available_spaces())
      if (std::find(spaces.begin(), spaces.end(), a) == spaces.end()) spaces.push_back(a);
    ec.kernel = rn.string_or("kernel", "auto", kernels);
    ec.space = rn.string_or("space", "default", spaces);
  }
  s.check_interval = rn.number_or("check_interval", s.check_interval, 0.0, kInf, "s", true);
  s.hertz_velocity = rn.number_or("hertz_velocity", s.hertz_velocity, 0.0, kInf, "m/s", true);
  s.dt_limit_contact = rn.string_or("dt_limit", "dense-bed", {"dense-bed", "contact"}) == "contact";
  rn.finish();

  double rmin_all = kInf;
  for (const auto& g : ec.blocks) rmin_all = std::min(rmin_all, g.rmin());
  if (top.has("neighbor")) {
    Node nb = top.table("neighbor");
    ec.skin = nb.number_or("skin", 0.2 * rmin_all, 0.0, kInf, "m", true);
    ec.resort_every = static_cast<int>(nb.integer_or("resort_every", 20, 0, 1000000));
    ec.check_max = static_cast<int>(nb.integer_or("check_max", ec.check_max, 1, 1000));
    nb.finish();
  } else {
    ec.skin = 0.2 * rmin_all;
  }

  if (top.has("output")) {
    Node out = top.table("output");
    s.output_file = out.string_or("file", s.output_file);
    {  // the XDMF beside it takes the same name with .xdmf: a file named .xdmf would be overwritten by it
      const std::filesystem::path f(s.output_file);
      if (f.extension() != ".h5" || f.stem().empty())
        out.fail("file", "must be a file name ending in .h5 (inside the run's --out folder, with the XDMF of the same name beside it)");
    }
    s.series_interval = out.number_or("series_interval", s.series_interval, 0.0, kInf, "s", true);
    s.snapshot_interval = out.number_or("snapshot_interval", 0.0, 0.0, kInf, "s");
    s.contact_snapshots = out.boolean_or("contacts", true);
    s.progress_interval = out.number_or("progress_interval", s.progress_interval, 0.0, kInf, "s", true);
    s.flush_interval = out.number_or("flush_interval", s.flush_interval, 0.0, kInf, "s");
    out.finish();
  }
  top.finish();
  // Every pair of materials that can touch needs its law: a missing pair would have zero stiffness and let
  // particles pass through each other.
  std::vector<std::pair<int, std::string>> meets;  // material, what carries it
  for (std::size_t b = 0; b < ec.blocks.size(); ++b) meets.emplace_back(ec.blocks[b].material, fmt::format("particles[{}]", b));
  if (s.packing)
    for (int m : std::set<int>(s.packing->material.begin(), s.packing->material.end())) meets.emplace_back(m, "the listed particles");
  const std::size_t n_grains = meets.size();
  for (std::size_t w = 0; w < ec.walls.size(); ++w)
    meets.emplace_back(ec.walls[w].material, s.roller && static_cast<int>(w) == s.roller->wall ? "the roller" : fmt::format("wall[{}]", w));
  if (s.tamping) meets.emplace_back(s.tamping->material, "the tamping plate");
  if (s.calibration) meets.emplace_back(s.calibration->wall_material, "the calibration walls");
  for (std::size_t i = 0; i < n_grains; ++i)
    for (std::size_t j = 0; j < meets.size(); ++j) {
      const int a = meets[i].first, b = meets[j].first;
      if (!set[a * ec.nmat + b])
        throw SceneError(fmt::format("{}: key 'contact': no [[contact]] for the pair [\"{}\", \"{}\"] ({} against {}): every pair of materials "
                                     "that can touch needs one",
                                     path, s.materials[a], s.materials[b], meets[i].second, meets[j].second));
    }
  return s;
}

Scene load_scene(const std::string& path) {
  const std::string bad = unreadable_file(path, kMaxSceneBytes);
  if (!bad.empty()) throw SceneError(fmt::format("{}: cannot be a scene: {} (particles in bulk go in a packing file)", path, bad));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError(fmt::format("{}: cannot open the scene file", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scene(ss.str(), path);
}

}  // namespace rd
