#include "core/run_output.hpp"

#include <algorithm>
#include <filesystem>

#include "core/io/xdmf.hpp"
#include "core/series.hpp"
#include "rollerdem_version.hpp"

namespace rd {

RunOutput::RunOutput(const Scene& scene, const std::string& out_dir, IEngine& e, const TimestepReport& ts, bool keep_existing) {
  namespace fs = std::filesystem;
  const EngineConfig& ec = e.config();
  fs::create_directories(out_dir);
  const fs::path first = fs::path(out_dir) / scene.output_file;
  fs::path chosen = first;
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
  h5_->write_snapshot(e.time(), e.steps_done(), f);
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
