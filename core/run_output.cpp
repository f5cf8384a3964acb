#include "core/run_output.hpp"

#include "core/io/h5_journal.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <filesystem>

#include "core/io/xdmf.hpp"
#include "core/series.hpp"
#include "kernels/shape.hpp"
#include "rollerdem_version.hpp"

namespace rd {

namespace {

// The walls as ParaView draws them (/geometry): points and XDMF Mixed cells (2: a polyline, 3: a polygon, each
// "type, node count, nodes"), one or more cells per wall; `wall` (its index) and `kind` (WallSpec::Type) per cell.
// A plane: its line across the domain (2D) or its polygon in the domain box (3D), both clipped to the domain; a
// segment: its line; a drum or a module: its outline (kernels/shape.hpp's rounded_outline: the drum 96 points, the
// module's corners arcs of pi/32 steps), in 3D extruded along y over +-half_width (side quadrilaterals and the
// two end faces).
struct WallDrawing {
  std::vector<double> points;  // n x dim
  std::vector<long long> cells, wall, kind;  // kind: WallSpec::Type (0 plane, 1 segment, 2 drum, 3 module)
};

void draw_wall(const WallSpec& s, int w, int dim, const std::array<double, 3>& lo, const std::array<double, 3>& hi, WallDrawing& out) {
  const auto base = static_cast<long long>(out.points.size() / dim);
  auto add_point = [&](double x, double y, double z) {
    out.points.push_back(x);
    out.points.push_back(y);
    if (dim == 3) out.points.push_back(z);
  };
  auto add_cell = [&](int type, const std::vector<long long>& nodes) {
    out.cells.push_back(type);
    out.cells.push_back(static_cast<long long>(nodes.size()));
    for (long long k : nodes) out.cells.push_back(k);
    out.wall.push_back(w);
    out.kind.push_back(static_cast<long long>(s.type));
  };
  const int V = dim - 1;  // the vertical axis
  double diag = 0.0;
  for (int c = 0; c < dim; ++c) diag += (hi[c] - lo[c]) * (hi[c] - lo[c]);
  diag = std::sqrt(diag);
  if (s.type == WallSpec::Type::segment) {
    add_point(s.point[0], s.point[1], s.point[2]);
    add_point(s.point2[0], s.point2[1], s.point2[2]);
    add_cell(2, {base, base + 1});
    return;
  }
  if (s.type == WallSpec::Type::plane) {
    std::array<double, 3> n = s.normal, mid{};
    double proj = 0.0;
    for (int c = 0; c < dim; ++c) mid[c] = 0.5 * (lo[c] + hi[c]);
    for (int c = 0; c < dim; ++c) proj += (mid[c] - s.point[c]) * n[c];
    for (int c = 0; c < dim; ++c) mid[c] -= proj * n[c];  // the domain centre's foot on the plane
    if (dim == 2) {  // the line clipped to the domain (Liang-Barsky; a line that misses it keeps the diagonal's length)
      const double tx = -n[1], ty = n[0];
      double s0 = -diag, s1 = diag;
      const double dir[2] = {tx, ty};
      for (int c = 0; c < 2; ++c) {
        if (std::fabs(dir[c]) < 1e-300) continue;
        double a = (lo[c] - mid[c]) / dir[c], b = (hi[c] - mid[c]) / dir[c];
        if (a > b) std::swap(a, b);
        s0 = std::max(s0, a);
        s1 = std::min(s1, b);
      }
      if (!(s1 > s0)) s0 = -diag, s1 = diag;
      add_point(mid[0] + s0 * tx, mid[1] + s0 * ty, 0.0);
      add_point(mid[0] + s1 * tx, mid[1] + s1 * ty, 0.0);
      add_cell(2, {base, base + 1});
    } else {
      // two unit vectors in the plane: n x (the axis least along n), then n x that
      const int least = std::fabs(n[0]) <= std::fabs(n[1]) && std::fabs(n[0]) <= std::fabs(n[2]) ? 0 : (std::fabs(n[1]) <= std::fabs(n[2]) ? 1 : 2);
      std::array<double, 3> e{}, a{}, b{};
      e[least] = 1.0;
      a = {n[1] * e[2] - n[2] * e[1], n[2] * e[0] - n[0] * e[2], n[0] * e[1] - n[1] * e[0]};
      const double la = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
      for (double& c : a) c /= la;
      b = {n[1] * a[2] - n[2] * a[1], n[2] * a[0] - n[0] * a[2], n[0] * a[1] - n[1] * a[0]};
      // a square the diagonal wide, clipped to the domain box (Sutherland-Hodgman against its six faces)
      const double h = diag;
      std::vector<std::array<double, 3>> poly;
      for (const auto& [sa, sb] : {std::pair{-1, -1}, std::pair{1, -1}, std::pair{1, 1}, std::pair{-1, 1}})
        poly.push_back({mid[0] + h * (sa * a[0] + sb * b[0]), mid[1] + h * (sa * a[1] + sb * b[1]), mid[2] + h * (sa * a[2] + sb * b[2])});
      for (int c = 0; c < 3 && poly.size() >= 3; ++c)
        for (int side = 0; side < 2; ++side) {
          auto inside = [&](const std::array<double, 3>& q) { return side == 0 ? q[c] >= lo[c] - 1e-12 * diag : q[c] <= hi[c] + 1e-12 * diag; };
          const double bound = side == 0 ? lo[c] : hi[c];
          std::vector<std::array<double, 3>> next;
          for (std::size_t k = 0; k < poly.size(); ++k) {
            const auto& p0 = poly[k];
            const auto& p1 = poly[(k + 1) % poly.size()];
            if (inside(p0)) next.push_back(p0);
            if (inside(p0) != inside(p1)) {
              const double f = (bound - p0[c]) / (p1[c] - p0[c]);
              next.push_back({p0[0] + f * (p1[0] - p0[0]), p0[1] + f * (p1[1] - p0[1]), p0[2] + f * (p1[2] - p0[2])});
            }
          }
          poly = next;
        }
      if (poly.size() < 3) return;  // the plane misses the domain: nothing to draw
      std::vector<long long> nodes;
      for (const auto& q : poly) {
        nodes.push_back(base + static_cast<long long>(nodes.size()));
        add_point(q[0], q[1], q[2]);
      }
      add_cell(3, nodes);
    }
    return;
  }
  // a drum or a module: the outline in the body frame (u, w), then turned (walls.hpp's convention) and placed
  std::vector<double> ring(2 * (96 + 2 * kMaxBodyVertices));  // (u, w) pairs, counter-clockwise
  const double centre[2] = {0.0, 0.0};
  const int nr = s.type == WallSpec::Type::drum ? rounded_outline(centre, 1, s.radius, 96, ring.data())
                                                : rounded_outline(s.vert.data(), s.nvert, s.radius, 64, ring.data());
  ring.resize(2 * static_cast<std::size_t>(nr));
  const double sg = dim == 2 ? 1.0 : -1.0, ca = std::cos(s.angle), sa = std::sin(s.angle);
  const auto m = static_cast<long long>(ring.size() / 2);
  std::vector<double> xa(m), xb(m);
  for (long long k = 0; k < m; ++k) {
    const double u = ring[2 * k], wv = ring[2 * k + 1];
    xa[k] = s.point[0] + ca * u - sg * sa * wv;
    xb[k] = s.point[V] + sg * sa * u + ca * wv;
  }
  std::vector<long long> face(m), other(m);
  if (dim == 2) {
    for (long long k = 0; k < m; ++k) {
      add_point(xa[k], xb[k], 0.0);
      face[k] = base + k;
    }
    add_cell(3, face);
    return;
  }
  for (int end = 0; end < 2; ++end)
    for (long long k = 0; k < m; ++k) add_point(xa[k], s.point[1] + (end == 0 ? -1 : 1) * s.half_width, xb[k]);
  for (long long k = 0; k < m; ++k) {
    face[k] = base + k;
    other[k] = base + m + k;
    add_cell(3, {base + k, base + (k + 1) % m, base + m + (k + 1) % m, base + m + k});
  }
  add_cell(3, face);
  add_cell(3, other);
}

}  // namespace

RunOutput::RunOutput(const Scene& scene, const std::string& out_dir, IEngine& e, const TimestepReport& ts, bool keep_existing) {
  namespace fs = std::filesystem;
  const EngineConfig& ec = e.config();
  fs::create_directories(out_dir);
  const fs::path first = fs::path(out_dir) / scene.output_file;
  fs::path chosen = first;
  if (keep_existing && fs::exists(first)) {  // the run resumed was killed: its file goes back to its last flush
    const io::Recovery r = io::recover_output(first.string());
    if (r.journal_found) fmt::print("{}\n", io::describe(r, first.string()));
  }
  for (int k = 1; keep_existing && fs::exists(chosen); ++k)
    chosen = first.parent_path() / (first.stem().string() + ".resumed-" + std::to_string(k) + first.extension().string());
  h5_path_ = chosen.string();
  xdmf_path_ = std::filesystem::path(h5_path_).replace_extension(".xdmf").string();
  nwall_ = static_cast<int>(ec.walls.size());
  dim_ = ec.dim;
  io::RunMeta meta;
  meta.program_version = ROLLERDEM_VERSION;
  meta.git_revision = ROLLERDEM_GIT_REVISION;
  meta.backend = e.space_name();
  meta.scene_path = scene.path;
  meta.scene_text = scene.text;
  meta.seed = ec.seed;
  meta.dimension = ec.dim;
  h5_ = std::make_unique<io::H5Writer>(h5_path_, meta);
  auto& h5 = *h5_;
  h5.set_attr("/meta", "kernel", e.kernel_name());
  h5.set_attr("/meta", "dt", ec.dt);
  h5.set_attr("/meta", "dt_hard_limit", ts.hard_limit);
  h5.set_attr("/meta", "dt_bed_limit", ts.bed_limit);
  h5.set_attr("/meta", "dt_recommended", ts.recommended);
  h5.set_attr("/meta", "dt_seed004_eq8", ts.seed004);
  h5.set_attr("/meta", "dt_units", "s");
  h5.set_attr("/meta", "n_particles", e.num_particles());
  declare_series(h5, "energy", [&](Row& r) { series::energy(r, 0.0, 0, true, EnergyReport{}, EnergyLedger{}); });
  if (const BondSnapshot b = e.bond_snapshot(); b.n > 0) {  // the crack map (issue 16): a row per bond as it breaks
    BondSnapshot one = b;  // (a row's shape: any bond's)
    one.broke_at.assign(b.n, 0.0);
    declare_series(h5, "cracks", [&](Row& r) { series::crack(r, one, 0); });
    crack_written_.assign(static_cast<std::size_t>(b.n), 0);
  }
  if (nwall_ > 0) declare_series(h5, "walls", [&](Row& r) { series::walls(r, 0.0, dim_, std::vector<double>(3 * nwall_, 0.0)); });
  if (scene.layers)
    declare_series(h5, "layers", [&](Row& r) {
      LayerPorosity lp{0.0, std::vector<double>(scene.layers->bands, 0.0), {}};
      if (e.num_bodies() > 0) lp.pebbles = lp.porosity;
      series::layers(r, 0.0, dim_, *scene.layers, lp);
    });
  if (!scene.measures.empty()) {
    std::size_t n = 0;
    for (const MeasureSpec& m : scene.measures) n += m.regions.size();
    declare_series(h5, "regions", [&](Row& r) { series::regions(r, 0.0, dim_, scene.measures, std::vector<RegionStats>(n), e.num_bodies() > 0); });
  }
}

void RunOutput::snapshot(IEngine& e, const Scene& scene) {
  const HostSnapshot h = e.snapshot();
  const auto n = static_cast<std::size_t>(h.n), d = static_cast<std::size_t>(h.dim);
  std::vector<io::Field> f = {{"position", "m", h.x.data(), nullptr, nullptr, n, d},
                              {"velocity", "m/s", h.v.data(), nullptr, nullptr, n, d},
                              {"angular_velocity", "rad/s", h.w.data(), nullptr, nullptr, n, d == 2 ? 1u : 3u},
                              {"radius", "m", h.radius.data(), nullptr, nullptr, n, 1},
                              {"mass", "kg", h.mass.data(), nullptr, nullptr, n, 1},
                              {"displacement", "m", h.displacement.data(), nullptr, nullptr, n, d},
                              {"material", "1", nullptr, h.material.data(), nullptr, n, 1},
                              {"id", "1", nullptr, nullptr, h.id.data(), n, 1}};
  if (!h.body.empty()) f.push_back({"body_id", "1", nullptr, nullptr, h.body.data(), n, 1});  // -1: a free particle
  if (!h.nvert.empty()) f.push_back({"nvert", "1", nullptr, h.nvert.data(), nullptr, n, 1});  // 0: a disc; else drawn from /polygons
  f.push_back({"contact_force", "N", h.contact_force.data(), nullptr, nullptr, n, d});
  f.push_back({"coordination", "1", nullptr, h.coordination.data(), nullptr, n, 1});
  f.push_back({"contact_count", "1", nullptr, h.contact_count.data(), nullptr, n, 1});
  h5_->write_snapshot(e.time(), e.steps_done(), f);
  if (nwall_ > 0) {  // the walls as drawn, moving with the snapshots
    WallDrawing wd;
    for (int w = 0; w < nwall_; ++w) draw_wall(e.wall_now(w), w, dim_, e.config().domain_lo, e.config().domain_hi, wd);
    const std::size_t np = wd.points.size() / d, nc = wd.wall.size();
    h5_->write_geometry(e.time(), e.steps_done(), static_cast<long long>(nc),
                        {{"points", "m", wd.points.data(), nullptr, nullptr, np, d},
                         {"cells", "1", nullptr, nullptr, wd.cells.data(), wd.cells.size(), 1},
                         {"wall", "1", nullptr, nullptr, wd.wall.data(), nc, 1},
                         {"kind", "1", nullptr, nullptr, wd.kind.data(), nc, 1}});
  }
  if (!h.nvert.empty()) {  // the polygons: /polygons/NNNNNN, their world vertices and XDMF Mixed cells (type 3: polygon)
    std::vector<double> vertices, vel, angle;
    std::vector<long long> cells, ids;
    std::vector<int> material;
    for (std::size_t i = 0; i < n; ++i) {
      const int nv = h.nvert[i];
      if (nv == 0) continue;
      cells.push_back(3);
      cells.push_back(nv);
      for (int k = 0; k < nv; ++k) {
        cells.push_back(static_cast<long long>(vertices.size() / 2));
        vertices.push_back(h.vertices[i * 2 * kMaxPolygonVertices + 2 * k]);
        vertices.push_back(h.vertices[i * 2 * kMaxPolygonVertices + 2 * k + 1]);
      }
      ids.push_back(h.id[i]);
      vel.insert(vel.end(), {h.v[2 * i], h.v[2 * i + 1]});
      angle.push_back(h.angle[i]);
      material.push_back(h.material[i]);
    }
    const std::size_t np = ids.size();
    h5_->write_polygons(e.time(), e.steps_done(), static_cast<long long>(np),
                        {{"vertices", "m", vertices.data(), nullptr, nullptr, vertices.size() / 2, 2},
                         {"cells", "1", nullptr, nullptr, cells.data(), cells.size(), 1},
                         {"id", "1", nullptr, nullptr, ids.data(), np, 1},
                         {"velocity", "m/s", vel.data(), nullptr, nullptr, np, 2},
                         {"angle", "rad", angle.data(), nullptr, nullptr, np, 1},
                         {"material", "1", nullptr, material.data(), nullptr, np, 1}});
  }
  record_cracks(e);
  if (e.num_bodies() > 0) {  // the clumps: /bodies/NNNNNN, the same NNNNNN and time as the particle snapshot
    const BodySnapshot b = e.bodies();
    const auto nb = static_cast<std::size_t>(b.n);
    std::vector<long long> ids(nb), pebbles = b.pebbles;
    for (std::size_t k = 0; k < nb; ++k) ids[k] = static_cast<long long>(k);
    std::vector<double> angle;  // 2D: the angle alone (rad); 3D: the quaternion w, x, y, z
    if (d == 2)
      for (std::size_t k = 0; k < nb; ++k) angle.push_back(b.q[4 * k]);
    h5_->write_bodies(e.time(), e.steps_done(), b.n,
                      {{"position", "m", b.x.data(), nullptr, nullptr, nb, d},
                       {"velocity", "m/s", b.v.data(), nullptr, nullptr, nb, d},
                       {d == 2 ? "angle" : "orientation", d == 2 ? "rad" : "1", d == 2 ? angle.data() : b.q.data(), nullptr, nullptr, nb, d == 2 ? 1u : 4u},
                       {"angular_velocity", "rad/s", b.w.data(), nullptr, nullptr, nb, d == 2 ? 1u : 3u},
                       {"mass", "kg", b.mass.data(), nullptr, nullptr, nb, 1},
                       {"inertia", "kg*m^2", b.inertia.data(), nullptr, nullptr, nb, 3},
                       {"pebbles", "1", nullptr, nullptr, pebbles.data(), nb, 1},
                       {"id", "1", nullptr, nullptr, ids.data(), nb, 1}});
  }
  if (scene.fields) {
    const FieldGrid& g = *scene.fields;
    const GridFields gf = e.grid_fields(g);
    const std::size_t nc = gf.count.size();
    std::vector<double> centre(nc * d);
    for (std::size_t c = 0; c < nc; ++c) {  // cells, not particles
      std::size_t rest = c;
      for (std::size_t a = 0; a < d; ++a) {
        const std::size_t i = rest % static_cast<std::size_t>(g.cells[a]);
        rest /= static_cast<std::size_t>(g.cells[a]);
        centre[c * d + a] = g.lo[a] + (i + 0.5) * (g.hi[a] - g.lo[a]) / g.cells[a];
      }
    }
    h5_->write_fields(e.time(), e.steps_done(), static_cast<long long>(nc),
                      {{"position", "m", centre.data(), nullptr, nullptr, nc, d},
                       {"particles", "1", gf.count.data(), nullptr, nullptr, nc, 1},
                       {"displacement", "m", gf.displacement.data(), nullptr, nullptr, nc, d},
                       {"velocity", "m/s", gf.velocity.data(), nullptr, nullptr, nc, d}});
  }
  if (scene.contact_snapshots) {
    const ContactSnapshot c = e.contacts();
    const auto m = static_cast<std::size_t>(c.n);
    h5_->write_contacts(e.time(), e.steps_done(), c.n,
                        {{"endpoints", "m", c.endpoints.data(), nullptr, nullptr, 2 * m, d},
                         {"connectivity", "1", nullptr, nullptr, c.connectivity.data(), m, 2},
                         {"id_i", "1", nullptr, nullptr, c.id_i.data(), m, 1},
                         {"id_j", "1", nullptr, nullptr, c.id_j.data(), m, 1},
                         {"point", "m", c.point.data(), nullptr, nullptr, m, d},
                         {"force", "N", c.force.data(), nullptr, nullptr, m, d},
                         {"normal_force", "N", c.normal_force.data(), nullptr, nullptr, m, 1}});
  }
  h5_->flush();
}

void RunOutput::record_cracks(IEngine& e) {
  if (crack_written_.empty()) return;
  const BondSnapshot b = e.bond_snapshot();
  // in the order they broke (ties: bond order)
  std::vector<long long> fresh;
  for (long long k = 0; k < b.n; ++k)
    if (b.state[k] != kBondIntact && !crack_written_[k]) fresh.push_back(k);
  std::stable_sort(fresh.begin(), fresh.end(), [&](long long a, long long c) { return b.broke_at[a] < b.broke_at[c]; });
  for (long long k : fresh) {
    append_row(*h5_, "cracks", [&](Row& r) { series::crack(r, b, k); });
    crack_written_[k] = 1;
  }
}

void RunOutput::close(const std::string& status, double wall_seconds) {
  h5_->set_attr("/", "status", status);
  h5_->set_attr("/meta", "wall_seconds", wall_seconds);
  h5_->close();
  io::write_xdmf(h5_path_, xdmf_path_);
}

}  // namespace rd
