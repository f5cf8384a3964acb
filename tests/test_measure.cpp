// Measurement circles and spheres: porosity from exact lens areas / volumes, coordination, mean velocity and
// the contact stress tensor, against hand-computed configurations.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/simulation.hpp"
#include "kernels/engine.hpp"
#include "kernels/geometry.hpp"
#include "helpers.hpp"

using namespace rd;

namespace {

EngineConfig lattice_config(int dim, double kn) {
  EngineConfig c = test::config(dim, test::linear(kn, kn), 1000.0);
  c.thickness = 0.5;
  c.skin = 1e-4;
  return c;
}

// A square (2D) or simple cubic (3D) lattice of n^dim fixed particles of radius r at spacing s about the origin.
ParticleInput lattice(int dim, int n, double r, double s, double vx) {
  ParticleInput in;
  const int nz = dim == 3 ? n : 1;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < nz; ++k) {
        in.x.push_back((i - 0.5 * (n - 1)) * s);
        in.x.push_back((j - 0.5 * (n - 1)) * s);
        if (dim == 3) in.x.push_back((k - 0.5 * (n - 1)) * s);
        for (int d = 0; d < dim; ++d) in.v.push_back(d == 0 ? vx : 0.0);
        for (int d = 0; d < (dim == 2 ? 1 : 3); ++d) in.w.push_back(0.0);
        in.radius.push_back(r);
        in.material.push_back(0);
        in.flags.push_back(kFlagFixed | kFlagNoRotation);
      }
  return in;
}

}  // namespace

TEST_CASE("measurement region: a disc wholly inside and one half inside", "[measure]") {
  for (const int dim : {2, 3}) {
    EngineConfig c = lattice_config(dim, 1e5);
    ParticleInput in;
    const double r = 0.01, R = 0.5;
    // one particle at the centre, one on the boundary (centre at distance R), far apart
    in.x = dim == 2 ? std::vector<double>{0.0, 0.0, R, 0.0} : std::vector<double>{0.0, 0.0, 0.0, R, 0.0, 0.0};
    in.v.assign(2 * dim, 0.0);
    in.v[0] = 0.3;
    in.radius = {r, r};
    in.material = {0, 0};
    in.flags = {kFlagFixed, kFlagFixed};
    auto e = test::engine(c);
    e->set_particles(in);
    const RegionStats s = e->region_stats({Region{{0, 0, 0}, R}})[0];
    const double part = dim == 2 ? M_PI * r * r : 4.0 / 3.0 * M_PI * r * r * r;
    const double region = dim == 2 ? M_PI * R * R : 4.0 / 3.0 * M_PI * R * R * R;
    INFO("dim " << dim << ": porosity " << s.porosity);
    // whole disc + half a disc (the boundary's curvature takes O(r/R) of the half away)
    CHECK(1.0 - s.porosity == Approx(1.5 * part / region).epsilon(0.02));
    CHECK(1.0 - s.porosity < 1.5 * part / region);
    CHECK(s.particles == 1);  // the boundary particle's centre is not inside
    CHECK(s.velocity[0] == Approx(0.3));
    CHECK(s.coordination == 0.0);
  }
}

TEST_CASE("measurement region on a compressed square / cubic lattice: porosity, coordination, stress", "[measure]") {
  for (const int dim : {2, 3}) {
    const double kn = 1e5, r = 0.01, delta = 1e-5, s = 2 * r - delta;
    EngineConfig c = lattice_config(dim, kn);
    const int n = dim == 2 ? 41 : 17;
    auto e = test::engine(c);
    e->set_particles(lattice(dim, n, r, s, 0.0));
    e->run(0);  // the forces of this state: measurements only read them
    const double R = (dim == 2 ? 15 : 6) * s;
    const RegionStats st = e->region_stats({Region{{0.3 * s, 0.2 * s, 0.1 * s}, R}})[0];
    // solid fraction of the lattice: pi r^2 / s^2, or 4/3 pi r^3 / s^3 (overlaps of 1e-5 r counted twice: negligible)
    const double solid = dim == 2 ? M_PI * r * r / (s * s) : 4.0 / 3.0 * M_PI * r * r * r / (s * s * s);
    // stress: each cell of volume s^D (x thickness in 2D) holds one contact per axis, of force kn delta and branch s
    const double sigma = kn * delta * s / (dim == 2 ? s * s * c.thickness : s * s * s);
    INFO("dim " << dim << ": porosity " << st.porosity << " (lattice " << 1 - solid << "), coordination " << st.coordination << ", sxx "
                << st.stress[0] << " syy " << st.stress[4] << " sxy " << st.stress[1] << " (analytic " << sigma << ")");
    CHECK(st.porosity == Approx(1.0 - solid).epsilon(0.02));
    CHECK(st.coordination == Approx(2.0 * dim));  // every particle inside is interior to the lattice
    CHECK(st.stress[0] == Approx(sigma).epsilon(0.03));
    CHECK(st.stress[4] == Approx(sigma).epsilon(0.03));
    if (dim == 3) CHECK(st.stress[8] == Approx(sigma).epsilon(0.03));
    CHECK(std::fabs(st.stress[1]) < 1e-9 * sigma);
    CHECK(st.stress[1] == st.stress[3]);
  }
}

TEST_CASE("2D <-> 3D porosity conversion of seed 001 eq. 9 and its inverse", "[measure]") {
  CHECK(porosity_2d_from_3d(0.3) == Approx(0.42 * 0.09 + 0.25 * 0.3));
  for (double n3 : {0.2, 0.3, 0.426, 0.5}) CHECK(porosity_3d_from_2d(porosity_2d_from_3d(n3)) == Approx(n3).epsilon(1e-12));
  // a 2D porosity of 0.16 (dense discs) stands for about 0.40 in 3D
  CHECK(porosity_3d_from_2d(0.16) == Approx((std::sqrt(0.0625 + 1.68 * 0.16) - 0.25) / 0.84));
}

TEST_CASE("layer porosity splits particles by area: bands on a square / cubic lattice", "[measure]") {
  for (const int dim : {2, 3}) {
    const double r = 0.01, s = 2 * r;  // touching
    EngineConfig c = lattice_config(dim, 1e5);
    const int n = dim == 2 ? 21 : 11;
    auto e = test::engine(c);
    e->set_particles(lattice(dim, n, r, s, 0.0));
    const double half = 0.5 * (n - 1) * s;  // outermost centres at +-half
    const double solid = dim == 2 ? M_PI * r * r / (s * s) : 4.0 / 3.0 * M_PI * r * r * r / (s * s * s);
    const int V = dim - 1;
    auto band = [&](double lo, double hi) {
      Box b;
      for (int d = 0; d < dim - 1; ++d) {
        b.lo[d] = -half - 0.5 * s;  // whole cells across: centres inside
        b.hi[d] = half + 0.5 * s;
      }
      b.lo[V] = lo;
      b.hi[V] = hi;
      return b;
    };
    // cell-aligned (boundaries between rows), row-centre to row-centre (every disc cut in half), and an
    // arbitrary band through the discs: all hold the lattice's solid fraction exactly when whole periods
    const auto p = e->layer_porosity({band(-2.5 * s, 2.5 * s), band(-2 * s, 1 * s), band(-1.3 * s, 0.7 * s), band(-0.25 * s, 0.25 * s)});
    INFO("dim " << dim << ": " << p[0] << " " << p[1] << " " << p[2] << " " << p[3] << " (lattice " << 1 - solid << ")");
    CHECK(p[0] == Approx(1 - solid).epsilon(1e-9));
    CHECK(p[1] == Approx(1 - solid).epsilon(1e-9));
    CHECK(p[2] == Approx(1 - solid).epsilon(1e-9));
    // a thin band through the row centres: each particle's central slab, exactly
    const double h = 0.25 * s;
    const double slab = dim == 2 ? geom::disc_area_below(r, h) - geom::disc_area_below(r, -h)
                                 : geom::sphere_volume_below(r, h) - geom::sphere_volume_below(r, -h);
    CHECK(p[3] == Approx(1.0 - slab / (std::pow(s, dim - 1) * 2 * h)).epsilon(1e-9));
    CHECK(p[3] < 1 - solid);  // denser than average through the centres
  }
}

TEST_CASE("contact snapshot of a compressed lattice: every overlapping pair, with kn x overlap", "[measure][contacts]") {
  for (const int dim : {2, 3}) {
    const double kn = 1e5, r = 0.01, delta = 1e-5, s = 2 * r - delta;
    EngineConfig c = lattice_config(dim, kn);
    const int n = dim == 2 ? 9 : 5;
    auto e = test::engine(c);
    e->set_particles(lattice(dim, n, r, s, 0.0));
    e->run(1);  // forces at rest: springs only
    const ContactSnapshot cs = e->contacts();
    // nearest neighbours along each axis: dim n^(dim-1) (n-1) pairs; diagonals (spacing s sqrt 2) do not touch
    const long long expected = dim * static_cast<long long>(std::pow(n, dim - 1)) * (n - 1);
    CHECK(cs.n == expected);
    REQUIRE(cs.normal_force.size() == static_cast<std::size_t>(cs.n));
    const HostSnapshot h = e->snapshot();
    for (long long k = 0; k < cs.n; ++k) {
      CHECK(cs.normal_force[k] == Approx(kn * delta).epsilon(1e-6));  // compression positive
      double l2 = 0, along = 0;
      for (int d = 0; d < dim; ++d) {
        // end points are the two particles' centres, by id
        CHECK(cs.endpoints[(2 * k) * dim + d] == h.x[cs.id_i[k] * dim + d]);
        CHECK(cs.endpoints[(2 * k + 1) * dim + d] == h.x[cs.id_j[k] * dim + d]);
        const double l = h.x[cs.id_j[k] * dim + d] - h.x[cs.id_i[k] * dim + d];
        l2 += l * l;
        along += cs.force[k * dim + d] * l;
        // contact point halfway between equal spheres
        CHECK(cs.point[k * dim + d] == Approx(0.5 * (h.x[cs.id_i[k] * dim + d] + h.x[cs.id_j[k] * dim + d])).margin(1e-12));
      }
      CHECK(l2 == Approx(s * s));
      CHECK(along / std::sqrt(l2) == Approx(kn * delta).epsilon(1e-6));  // the force of i pushes j away
      CHECK(cs.connectivity[2 * k] == 2 * k);
      CHECK(cs.connectivity[2 * k + 1] == 2 * k + 1);
    }
  }
}

TEST_CASE("snapshot displacement counts from set_reference", "[measure]") {
  for (const int dim : {2, 3}) {
    EngineConfig c = lattice_config(dim, 1e5);
    c.dt = 1e-4;
    auto e = test::engine(c);
    e->set_particles(lattice(dim, 3, 0.01, 0.05, 0.2));  // fixed particles moving at 0.2 m/s along x
    CHECK(e->snapshot().displacement[0] == 0.0);        // no reference yet
    e->run(10);
    e->set_reference();
    e->run(50);
    const HostSnapshot h = e->snapshot();
    for (int i = 0; i < h.n; ++i) {
      CHECK(h.displacement[i * dim] == Approx(0.2 * 50 * c.dt).epsilon(1e-9));
      CHECK(h.displacement[i * dim + 1] == 0.0);
    }
  }
}

TEST_CASE("relative density from the void ratios (seed 004 sec. 4.4)", "[measure]") {
  // seed 004: e_max 0.853, e_min 0.632; its specimen porosity 0.426 is e = 0.742, D_r = 0.50
  CHECK(relative_density(0.853 / 1.853, 0.632, 0.853) == Approx(0.0).margin(1e-12));
  CHECK(relative_density(0.632 / 1.632, 0.632, 0.853) == Approx(1.0));
  CHECK(relative_density(0.426, 0.632, 0.853) == Approx((0.853 - 0.426 / 0.574) / (0.853 - 0.632)));
  CHECK(relative_density(0.426, 0.632, 0.853) == Approx(0.501).margin(0.001));
}

TEST_CASE("grid fields: particles per cell, mean displacement and velocity", "[measure]") {
  for (const int dim : {2, 3}) {
    EngineConfig c = lattice_config(dim, 1e5);
    c.dt = 1e-4;
    auto e = test::engine(c);
    const int n = 4;
    e->set_particles(lattice(dim, n, 0.01, 0.05, 0.2));  // centres at -0.075, -0.025, 0.025, 0.075 (+ drift)
    e->set_reference();
    e->run(100);  // 2 mm along x
    FieldGrid g;
    for (int d = 0; d < dim; ++d) {
      g.lo[d] = -0.1;
      g.hi[d] = 0.1;
      g.cells[d] = 2;  // halves: two lattice rows per cell and axis
    }
    g.hi[0] = 0.05;  // the last column (x = 0.077) lies outside
    const GridFields f = e->grid_fields(g);
    REQUIRE(f.count.size() == static_cast<std::size_t>(g.count(dim)));
    double total = 0;
    for (double k : f.count) total += k;
    CHECK(total == std::pow(n, dim - 1) * 3);  // three of four columns inside
    // cell 0 (x in [-0.1, -0.025)): one column; cell 1 (x in [-0.025, 0.05)): two
    CHECK(f.count[0] == std::pow(2, dim - 1) * 1);
    CHECK(f.count[1] == std::pow(2, dim - 1) * 2);
    for (std::size_t k = 0; k < f.count.size(); ++k) {
      CHECK(f.velocity[k * dim] == Approx(0.2));
      CHECK(f.displacement[k * dim] == Approx(0.2 * 100 * c.dt));
      CHECK(f.displacement[k * dim + 1] == 0.0);
    }
  }
}

TEST_CASE("measurement region: a wall contact inside adds the particle's half, f on the wall (x) centre -> contact point", "[measure]") {
  for (const int dim : {2, 3}) {
    EngineConfig c = lattice_config(dim, 1e5);
    const double r = 0.01, delta = 1e-5;
    c.walls.push_back(test::plane({0, 0, 0}, dim == 2 ? std::array<double, 3>{0, 1, 0} : std::array<double, 3>{0, 0, 1}));
    ParticleInput in;
    in.x.assign(dim, 0.0);
    in.x[dim - 1] = r - delta;  // pressed delta into the floor
    in.v.assign(dim, 0.0);
    in.w.assign(dim == 2 ? 1 : 3, 0.0);
    in.radius = {r};
    in.material = {0};
    in.flags = {kFlagFixed | kFlagNoRotation};
    auto e = test::engine(c);
    e->set_particles(in);
    e->set_record_wall_forces(true);
    e->run(0);
    const double f = -e->wall_forces()[dim - 1];  // the particle pushes the floor down
    REQUIRE(f > 0.0);
    const double R = 2 * r;
    const RegionStats st = e->region_stats({Region{{0, 0, 0}, R}})[0];  // about the contact point
    const double volume = dim == 2 ? M_PI * R * R * c.thickness : 4.0 / 3.0 * M_PI * R * R * R;
    const int vv = (dim - 1) * 3 + (dim - 1);  // the vertical component
    INFO("dim " << dim << ": s_vv " << st.stress[vv] << ", expected " << f * (r - 0.5 * delta) / volume);
    CHECK(st.stress[vv] == Approx(f * (r - 0.5 * delta) / volume).epsilon(1e-9));
    CHECK(st.stress[0] == Approx(0.0).margin(1e-12 * st.stress[vv]));
    // a region that holds the particle's centre but not the contact point: nothing from the wall
    std::array<double, 3> high{0, 0, 0};
    high[dim - 1] = 1.6 * r;
    const RegionStats above = e->region_stats({Region{high, 0.9 * r}})[0];
    CHECK(above.stress[vv] == 0.0);
  }
}
