// A deposited bed at rest: the vertical forces on all walls add up to the bed's weight, and the porosity
// inside a measurement circle / sphere in the bed's interior is that of a random frictional packing.
#include <catch2/catch.hpp>
#include <cmath>
#include <numeric>

#include "core/scene.hpp"
#include "core/simulation.hpp"
#include "kernels/geometry.hpp"

using namespace rd;

namespace {

std::string scene_text(int dim) {
  const bool d2 = dim == 2;
  const std::string v = d2 ? "[%X, %Y]" : "[%X, %Y, %Z]";
  auto vec = [&](double x, double y, double z) {
    char b[128];
    if (d2) std::snprintf(b, sizeof b, "[%g, %g]", x, y);
    else std::snprintf(b, sizeof b, "[%g, %g, %g]", x, y, z);
    return std::string(b);
  };
  const double w = d2 ? 0.3 : 0.08;
  std::string s = "[scene]\ndimension = " + std::to_string(dim) + "\nseed = 5\n";
  s += "[domain]\nlo = " + vec(0, 0, 0) + "\nhi = " + vec(w, d2 ? 0.6 : w, 0.4) + "\n";
  s += "[[material]]\nname = \"sand\"\ndensity = 2650.0\n";
  s += "[[contact]]\npair = [\"sand\", \"sand\"]\nmodel = \"linear\"\nkn = " + std::string(d2 ? "1e6" : "1e5") +
       "\nks = " + std::string(d2 ? "1e6" : "1e5") + "\nmu = " + std::string(d2 ? "0.5" : "0.3") + "\nbeta_n = 0.3\nbeta_s = 0.3\n";
  auto plane = [&](std::array<double, 3> p, std::array<double, 3> n) {
    return "[[wall]]\ntype = \"plane\"\npoint = " + vec(p[0], p[1], p[2]) + "\nnormal = " + vec(n[0], n[1], n[2]) + "\nmaterial = \"sand\"\n";
  };
  if (d2) {
    s += plane({0, 0, 0}, {0, 1, 0}) + plane({0, 0, 0}, {1, 0, 0}) + plane({w, 0, 0}, {-1, 0, 0});
  } else {
    s += plane({0, 0, 0}, {0, 0, 1}) + plane({0, 0, 0}, {1, 0, 0}) + plane({w, 0, 0}, {-1, 0, 0}) + plane({0, 0, 0}, {0, 1, 0}) +
         plane({0, w, 0}, {0, -1, 0});
  }
  s += "[[particles]]\nmaterial = \"sand\"\nregion_lo = " + vec(0, 0, 0) + "\nregion_hi = " + vec(w, d2 ? 0.6 : w, 0.4) + "\n";
  s += d2 ? "radius_min = 0.003\nradius_max = 0.006\ncount = 800\n" : "radius_min = 0.003\nradius_max = 0.0045\ncount = 1100\n";
  s += "random_velocity = 0.3\n";
  s += "[deposition]\nmax_time = 4.0\nmin_time = 0.3\nke_per_particle = 1e-9\nlocal_damping = 0.7\n";
  // no local damping at rest: it would carry part of the weight of a creeping bed
  s += "[run]\ntime = 0.05\ndt = \"auto\"\nsafety = 0.5\nlocal_damping = 0.0\n";
  return s;
}

}  // namespace

TEST_CASE("deposited bed at rest: wall forces carry the weight, porosity of a random packing", "[bed]") {
  for (int dim : {2, 3}) {
    Scene scene = parse_scene(scene_text(dim), dim == 2 ? "bed2d.toml" : "bed3d.toml");
    RunOptions opt;
    opt.write_output = false;
    opt.quiet = true;
    Simulation sim(scene, opt);
    const RunSummary sum = sim.run();
    IEngine& e = sim.engine();
    const HostSnapshot h = e.snapshot();
    const double weight = 9.81 * std::accumulate(h.mass.begin(), h.mass.end(), 0.0);
    const std::vector<double> wf = e.wall_forces();
    double vertical = 0;
    for (std::size_t w = 0; w < scene.engine.walls.size(); ++w) vertical += wf[3 * w + dim - 1];
    // porosity in a measurement circle / sphere well inside the bed
    double top = 0;
    for (int i = 0; i < h.n; ++i) top = std::max(top, h.x[i * dim + dim - 1]);
    const double width = scene.engine.domain_hi[0];
    const double rc = dim == 2 ? 0.08 : 0.022;
    std::array<double, 3> centre{0.5 * width, 0.5 * width, 0};
    centre[dim - 1] = 0.5 * top;
    double solid = 0;
    for (int i = 0; i < h.n; ++i) {
      double d2 = 0;
      for (int d = 0; d < dim; ++d) d2 += (h.x[i * dim + d] - centre[d]) * (h.x[i * dim + d] - centre[d]);
      solid += dim == 2 ? geom::circle_lens_area(h.radius[i], rc, std::sqrt(d2)) : geom::sphere_lens_volume(h.radius[i], rc, std::sqrt(d2));
    }
    const double region = dim == 2 ? M_PI * rc * rc : 4.0 / 3.0 * M_PI * rc * rc * rc;
    const double porosity = 1.0 - solid / region;
    INFO("dim " << dim << ": settled at " << sum.deposition_time << " s, bed top " << top << " m, wall force " << vertical << " N, weight "
                << weight << " N, porosity " << porosity << ", " << sum.contacts << " contacts");
    CHECK(centre[dim - 1] - rc > 0.01);
    CHECK(top - centre[dim - 1] - rc > 0.01);
    CHECK(-vertical == Approx(weight).epsilon(0.01));
    if (dim == 2) {
      CHECK(porosity > 0.14);
      CHECK(porosity < 0.25);
    } else {
      CHECK(porosity > 0.36);
      CHECK(porosity < 0.45);
    }
  }
}

TEST_CASE("lens area and volume against hand values", "[geometry]") {
  // a unit disc centred on the edge of a large circle: about half inside
  // (the large circle's edge is nearly straight: its sagitta over the unit disc is ~5e-4)
  CHECK(geom::circle_lens_area(1.0, 1e3, 1e3) == Approx(M_PI / 2).epsilon(1e-3));
  CHECK(geom::circle_lens_area(1.0, 3.0, 1.0) == Approx(M_PI));   // contained
  CHECK(geom::circle_lens_area(1.0, 1.0, 2.0) == 0.0);            // touching
  // two unit circles at distance 1: 2 pi/3 - sqrt(3)/2
  CHECK(geom::circle_lens_area(1.0, 1.0, 1.0) == Approx(2 * M_PI / 3 - std::sqrt(3.0) / 2).epsilon(1e-12));
  // two unit spheres at distance 1: 5 pi / 12
  CHECK(geom::sphere_lens_volume(1.0, 1.0, 1.0) == Approx(5 * M_PI / 12).epsilon(1e-12));
  CHECK(geom::sphere_lens_volume(1.0, 1e3, 1e3) == Approx(2 * M_PI / 3).epsilon(1e-3));  // nearly a hemisphere
}
