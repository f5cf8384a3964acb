// Rigid convex polygons in 2D (issue 16 item 1; kernels/polygon.hpp): elastic impacts against their energy, a
// face-on impact against the analytic spring-dashpot, weight carried by a floor, sliding on an incline, contacts
// with discs and drums against their exact depth, a restart.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "core/clump.hpp"
#include "core/scene.hpp"
#include "helpers.hpp"
#include "kernels/polygon.hpp"

namespace rd {
namespace {

constexpr int K = 2 * kMaxPolygonVertices;

// A polygon particle from its world vertices (counter-clockwise), moving at v (m/s) and w (rad/s).
void add_polygon(ParticleInput& in, const std::vector<Point2>& world, double vx = 0, double vy = 0, double w = 0) {
  const PlanarProps pp = polygon_props(world);
  in.x.insert(in.x.end(), {pp.centroid[0], pp.centroid[1]});
  in.v.insert(in.v.end(), {vx, vy});
  in.w.push_back(w);
  in.radius.push_back(0.0);  // (derived by the engine)
  in.nvert.push_back(static_cast<int>(world.size()));
  in.angle.push_back(0.0);
  for (int k = 0; k < kMaxPolygonVertices; ++k) {
    const bool used = k < static_cast<int>(world.size());
    in.vertices.push_back(used ? world[k][0] - pp.centroid[0] : 0.0);
    in.vertices.push_back(used ? world[k][1] - pp.centroid[1] : 0.0);
  }
}
void add_disc(ParticleInput& in, double x, double y, double r, double vx = 0, double vy = 0) {
  in.x.insert(in.x.end(), {x, y});
  in.v.insert(in.v.end(), {vx, vy});
  in.w.push_back(0.0);
  in.radius.push_back(r);
  in.nvert.push_back(0);
  in.angle.push_back(0.0);
  in.vertices.insert(in.vertices.end(), K, 0.0);
}
std::vector<Point2> square(double cx, double cy, double side, double turn = 0.0) {
  std::vector<Point2> v;
  for (int k = 0; k < 4; ++k) {
    const double a = turn + M_PI / 4 + k * M_PI / 2, r = side / std::sqrt(2.0);
    v.push_back({cx + r * std::cos(a), cy + r * std::sin(a)});
  }
  return v;
}

struct Run {
  double ke0 = 0, ke1 = 0, elastic1 = 0, max_w = 0;
  double duration = 0;  // s in contact (any contact)
  std::vector<double> v1;  // velocities at the end (n * 2)
};
// Runs for `time` with step dt; records the kinetic energy at the start and the end and how long a contact lasted.
Run run(const EngineConfig& c, const ParticleInput& in, double time) {
  auto e = test::engine(c);
  e->set_particles(in);
  Run r;
  e->run(0);
  r.ke0 = e->energies().kinetic();
  const long long steps = static_cast<long long>(std::llround(time / c.dt));
  for (long long s = 0; s < steps; ++s) {
    e->run(1);
    if (e->count_contacts() > 0) r.duration += c.dt;
  }
  const EnergyReport er = e->energies();
  r.ke1 = er.kinetic();
  r.elastic1 = er.elastic;
  const HostSnapshot sn = e->snapshot();
  for (double w : sn.w) r.max_w = std::max(r.max_w, std::fabs(w));
  r.v1 = sn.v;
  return r;
}

}  // namespace

TEST_CASE("polygons: elastic impacts keep their energy within 1 % (face-on, corner-on)", "[contact][polygon]") {
  const double kn = 1e6, side = 0.1, v = 0.1;
  EngineConfig c = test::config(2, test::linear(kn, 0.5 * kn));
  c.dt = 1e-5;
  c.skin = 2e-3;
  struct Case {
    const char* name;
    std::vector<Point2> a, b;
  };
  const double gap = 1e-3;
  const std::vector<Case> cases = {
      // faces parallel, offset by 30 % of a side: the off-centre force turns both squares
      {"face-on, offset", square(0, 0, side), square(side + gap, 0.03, side)},
      // a corner of a square turned 45 degrees into a face, off-centre
      {"corner-on, offset", square(0, 0, side, M_PI / 4), square(side / std::sqrt(2.0) + side / 2 + gap, 0.02, side)},
      // a triangle's corner into a triangle's face
      {"triangle corner into a triangle face", {{-0.05, -0.04}, {0.06, 0.005}, {-0.05, 0.04}}, {{0.043, 0.03}, {0.102, -0.05}, {0.112, 0.06}}},
  };
  for (const Case& k : cases) {
    ParticleInput in;
    add_polygon(in, k.a, v, 0.0);
    add_polygon(in, k.b);
    const Run r = run(c, in, 0.08);
    INFO(k.name << ": kinetic energy " << r.ke0 << " J before, " << r.ke1 << " J after, contact " << r.duration << " s");
    CHECK(r.duration > 0.002);       // they did collide
    CHECK(r.elastic1 == 0.0);        // and separated
    CHECK(r.max_w > 1e-3);           // off-centre: they turn
    CHECK(r.ke1 <= 1.01 * r.ke0);    // gains at most 1 %
    CHECK(r.ke1 >= 0.99 * r.ke0);    // and loses at most 1 % (no dashpot, no friction)
  }
}

// The flat contacts' elastic force is -W'(delta) grad(delta) (kernels/polygon.hpp): the gradient it uses (n, Geom::c,
// Geom::dl) against central differences of delta itself, over random overlapping polygons and planes.
TEST_CASE("polygons: the flat contact's force is the gradient of its depth (finite differences)", "[contact][polygon]") {
  const double r = 0.05, h = 1e-7 * r;
  // world vertices of outline o turned by a and moved by (x, y), about the origin (the first shape's centre)
  auto place = [](const std::vector<Point2>& o, double a, double x, double y) {
    std::vector<double> out;
    for (const Point2& v : o) out.insert(out.end(), {x + std::cos(a) * v[0] - std::sin(a) * v[1], y + std::sin(a) * v[0] + std::cos(a) * v[1]});
    return out;
  };
  auto centred = [](std::vector<Point2> o) {
    const PlanarProps pp = polygon_props(o);
    for (Point2& v : o) v = {v[0] - pp.centroid[0], v[1] - pp.centroid[1]};
    return o;
  };
  int checked = 0, pairs = 0, planes = 0;
  double worst = 0.0;
  for (long long k = 0; k < 400; ++k) {
    const std::vector<Point2> a = centred(random_convex_outline(3 + k % 6, 0.5, r, 11, 2 * k)), b = centred(random_convex_outline(3 + (k / 6) % 6, 0.5, r, 11, 2 * k + 1));
    const double phi = 0.7 * k, dist = r * (1.2 + 0.6 * std::sin(1.3 * k)), turn = 0.37 * k;
    const bool wall = k % 4 == 3;
    const std::vector<double> q = place(b, turn, dist * std::cos(phi), dist * std::sin(phi));
    const double mx = -std::cos(phi), my = -std::sin(phi), off = 0.5 * dist;  // the plane's normal, into the domain
    auto depth = [&](double x, double y, double t, poly::Geom& g) {
      const std::vector<double> pw = place(a, t, x, y);
      g = poly::Geom{};
      // (p's vertices are about its own centre at (x, y); the plane's point and q are moved the other way)
      std::vector<double> pl = place(a, t, 0, 0), ql = q;
      for (std::size_t i = 0; i < ql.size(); i += 2) {
        ql[i] -= x;
        ql[i + 1] -= y;
      }
      const bool touch = wall ? poly::plane(pl.data(), static_cast<int>(a.size()), off * std::cos(phi) - x, off * std::sin(phi) - y, mx, my, g)
                              : poly::pair(pl.data(), static_cast<int>(a.size()), ql.data(), static_cast<int>(b.size()),
                                           poly::circumradius2(pl.data(), static_cast<int>(a.size())), g);
      (void)pw;
      return touch && g.length > 0.0 ? g.overlap : -1.0;
    };
    poly::Geom g0, gp, gm;
    if (depth(0, 0, 0, g0) <= 0.0) continue;
    const double grad[3] = {g0.n[0] - g0.dl[0], g0.n[1] - g0.dl[1], g0.c[0] * g0.n[1] - g0.c[1] * g0.n[0] - g0.dl[2]};
    const double step[3][3] = {{h, 0, 0}, {0, h, 0}, {0, 0, h / r}};
    bool smooth = true;
    double fd[3];
    for (int d = 0; d < 3; ++d) {
      const double up = depth(step[d][0], step[d][1], step[d][2], gp), down = depth(-step[d][0], -step[d][1], -step[d][2], gm);
      smooth = smooth && up > 0.0 && down > 0.0;
      fd[d] = (up - down) / (2.0 * (d < 2 ? h : h / r));
    }
    if (!smooth) continue;
    ++checked;
    (wall ? planes : pairs)++;
    for (int d = 0; d < 3; ++d) {
      const double scale = d < 2 ? 1.0 : r;
      const double err = std::fabs(fd[d] - grad[d]) / scale;
      worst = std::max(worst, err);
      INFO("case " << k << (wall ? " (plane)" : " (pair)") << ", coordinate " << d << ": gradient " << grad[d] << ", differences " << fd[d]);
      CHECK(err < 1e-5);
    }
  }
  INFO("checked " << pairs << " pairs and " << planes << " planes, worst relative error " << worst);
  CHECK(pairs > 100);
  CHECK(planes > 30);
}

TEST_CASE("polygons: face-on impact has the analytic restitution and duration", "[contact][polygon]") {
  const double kn = 1e6, side = 0.1, v = 0.1, rho = 2500;
  for (double beta : {0.0, 0.2, 0.5}) {
    EngineConfig c = test::config(2, test::linear(kn, 0.5 * kn, beta), rho);
    const double m = rho * side * side, mc = m / 2, omega = std::sqrt(kn / mc);
    const double tc = M_PI / (omega * std::sqrt(1 - beta * beta));
    c.dt = tc / 2000;
    c.skin = 2e-3;
    ParticleInput in;
    add_polygon(in, square(0, 0, side), v, 0.0);
    add_polygon(in, square(side + 1e-4, 0, side));
    const Run r = run(c, in, 1e-4 / v + 2 * tc);
    INFO("beta " << beta);
    const double e_measured = (r.v1[2] - r.v1[0]) / v;
    CHECK(e_measured == Approx(restitution_from_damping_ratio(beta)).epsilon(0.01));
    CHECK(r.duration == Approx(tc).epsilon(0.01));
    CHECK(r.max_w < 1e-9);  // head-on: no turn
  }
}

TEST_CASE("polygons: a square and a triangle resting on a floor carry their weight", "[contact][polygon]") {
  const double kn = 1e7, g = 9.81, rho = 2500;
  EngineConfig c = test::config(2, test::linear(kn, 0.5 * kn, 0.3, 0.5), rho);
  c.gravity = {0, -g, 0};
  c.dt = 2e-5;
  c.skin = 2e-3;
  c.walls = {test::plane({0, 0, 0}, {0, 1, 0})};
  for (int shape = 0; shape < 2; ++shape) {
    ParticleInput in;
    const std::vector<Point2> tri = {{-0.06, 0.0005}, {0.06, 0.0005}, {0.0, 0.09}};
    add_polygon(in, shape == 0 ? square(0, 0.0505, 0.1) : tri);
    auto e = test::engine(c);
    e->set_particles(in);
    e->set_record_wall_forces(true);
    e->run(static_cast<long long>(0.5 / c.dt));
    const double area = shape == 0 ? 0.01 : polygon_props(tri).area, weight = rho * area * g;
    const std::vector<double> wf = e->wall_forces();
    const HostSnapshot s = e->snapshot();
    INFO((shape == 0 ? "square" : "triangle") << ": floor force " << wf[1] << " N, weight " << weight << " N");
    CHECK(-wf[1] == Approx(weight).epsilon(1e-4));
    CHECK(std::fabs(wf[0]) < 1e-6 * weight);
    CHECK(std::fabs(s.angle[0]) < 1e-6);  // it stays flat on its face
    // the equivalent depth of a flat face is its depth: weight / k_n
    const double lowest = std::min({s.vertices[1], s.vertices[3], s.vertices[5]});
    CHECK(-lowest == Approx(weight / kn).epsilon(1e-3));
  }
}

TEST_CASE("polygons: a square slides down an incline at g (sin - mu cos) and sticks above tan", "[contact][polygon]") {
  const double kn = 1e7, g = 9.81, rho = 2500, theta = 20.0 * M_PI / 180.0;
  for (double mu : {0.2, 0.5}) {
    ContactParams p = test::linear(kn, 0.5 * kn, 0.3, mu);
    // no shear dashpot while sliding (its viscous force would slow the slide, as PFC's dashpot mode 0 does); one
    // to settle the shear spring of the square that sticks
    if (mu < std::tan(theta)) p.beta_s = 0.0;
    EngineConfig c = test::config(2, p, rho);
    c.gravity = {g * std::sin(theta), -g * std::cos(theta), 0};  // the incline as a floor, gravity turned
    c.dt = 2e-5;
    c.skin = 2e-3;
    c.domain_lo = {-1, -1, -1};
    c.domain_hi = {3, 1, 1};
    c.walls = {test::plane({0, 0, 0}, {0, 1, 0})};
    ParticleInput in;
    add_polygon(in, square(0, 0.05 - 1e-5, 0.1));
    auto e = test::engine(c);
    e->set_particles(in);
    e->run(static_cast<long long>(0.1 / c.dt));
    const double v1 = e->snapshot().v[0];
    e->run(static_cast<long long>(0.2 / c.dt));
    const double v2 = e->snapshot().v[0];
    const double a = (v2 - v1) / 0.2;
    INFO("mu " << mu << ": acceleration " << a << " m/s^2");
    if (mu < std::tan(theta)) {
      CHECK(a == Approx(g * (std::sin(theta) - mu * std::cos(theta))).epsilon(0.01));
    } else {
      // (sliding at mu = 0.2 it is at 0.45 m/s by now); it creeps at 0.8 mm/s, rocking on its corner region
      CHECK(std::fabs(v2) < 1e-3);
    }
    // slides or sticks on its face, not tumbling: a face contact has no rocking stiffness until a corner lifts, so
    // the friction's moment tilts it onto its downhill corner region, by about twice its depth over its side (a few
    // 1e-4 rad), where it rocks by a few 1e-6 rad (docs/architecture.md, "Energy")
    const HostSnapshot sn = e->snapshot();
    CHECK(std::fabs(sn.angle[0]) < 1e-3);
    CHECK(std::fabs(sn.w[0]) < 2e-2);
  }
}

TEST_CASE("polygons: discs and drums meet a polygon at their exact depth", "[contact][polygon]") {
  const double kn = 1e7;
  EngineConfig c = test::config(2, test::linear(kn, 0.5 * kn));
  c.dt = 1e-6;
  c.skin = 2e-3;
  SECTION("a disc pressed into a triangle's face") {
    ParticleInput in;
    add_polygon(in, {{-0.05, -0.05}, {0.05, -0.05}, {0.0, 0.05}});
    // the face from (0.05, -0.05) to (0, 0.05): outward normal (2, 1) / sqrt(5); the disc 0.2 mm into it
    const double nx = 2 / std::sqrt(5.0), ny = 1 / std::sqrt(5.0), r = 0.02, depth = 2e-4;
    add_disc(in, 0.025 + (r - depth) * nx, 0.0 + (r - depth) * ny, r);
    in.flags = {kFlagFixed, kFlagFixed};
    auto e = test::engine(c);
    e->set_particles(in);
    e->run(0);
    const ContactSnapshot cs = e->contacts();
    REQUIRE(cs.n == 1);
    const double f = std::hypot(cs.force[0], cs.force[1]);
    CHECK(f == Approx(kn * depth).epsilon(1e-9));
    // along the face's normal
    CHECK(std::fabs(cs.force[0] * ny - cs.force[1] * nx) < 1e-9 * f);
  }
  SECTION("a drum pressed onto a square's top face and onto a corner") {
    for (double turn : {0.0, M_PI / 4}) {
      EngineConfig cd = c;
      WallSpec d;
      d.type = WallSpec::Type::drum;
      d.radius = 0.3;
      const double top = turn == 0.0 ? 0.05 : 0.05 * std::sqrt(2.0), depth = 3e-4;
      d.point = {0.0, top + d.radius - depth, 0};
      cd.walls = {d};
      ParticleInput in;
      add_polygon(in, square(0, 0, 0.1, turn));
      in.flags = {kFlagFixed};
      auto e = test::engine(cd);
      e->set_particles(in);
      e->set_record_wall_forces(true);
      e->run(0);
      const std::vector<double> wf = e->wall_forces();
      INFO("turn " << turn);
      CHECK(wf[1] == Approx(kn * depth).epsilon(1e-9));
      CHECK(std::fabs(wf[0]) < 1e-9 * wf[1]);
    }
  }
}

namespace {
// The largest step set_particles accepts for in (bisection on its refusal).
double accepted_step(EngineConfig c, const ParticleInput& in) {
  double lo = 1e-9, hi = 1e-2;
  for (int k = 0; k < 40; ++k) {
    c.dt = std::sqrt(lo * hi);
    bool ok = true;
    try {
      test::engine(c)->set_particles(in);
    } catch (const std::runtime_error& e) {
      REQUIRE(std::string(e.what()).find("above the hard stability limit") != std::string::npos);
      ok = false;
    }
    (ok ? lo : hi) = c.dt;
  }
  return lo;
}
}  // namespace

TEST_CASE("polygons: a step above the hard limit is refused, and a sliver sets it", "[contact][polygon][timestep]") {
  const double kn = 1e7;
  EngineConfig c = test::config(2, test::linear(kn, 0.5 * kn));
  c.skin = 2e-3;
  c.walls = {test::plane({0, -0.05, 0}, {0, 1, 0})};
  // an equilateral triangle and a sliver (a 2 degree corner) of the same size (two sides of 0.1 m): the sliver has
  // 1/25 of the mass, as a mesh's slivers do beside their neighbours
  const double s = 0.1, a = 2.0 * M_PI / 180, len = s;
  ParticleInput eq, sliver;
  add_polygon(eq, {{0, 0}, {s, 0}, {s / 2, s * std::sqrt(3.0) / 2}});
  add_polygon(sliver, {{0, 0}, {len, 0}, {len * std::cos(a), len * std::sin(a)}}, 0.0, -0.5, 0.0);
  const double dt_eq = accepted_step(c, eq), dt_sliver = accepted_step(c, sliver);
  INFO("hard limits: equilateral " << dt_eq << " s, sliver " << dt_sliver << " s");
  CHECK(dt_sliver < 0.3 * dt_eq);  // its small mass and inertia set it
  // at 0.95 of it the sliver's elastic fall onto the floor (corner, then face) keeps its energy
  c.dt = 0.95 * dt_sliver;
  auto e = test::engine(c);
  e->set_particles(sliver);
  e->run(0);
  const double e0 = e->energies().kinetic();
  e->run(static_cast<long long>(0.1 / c.dt));
  const EnergyReport r = e->energies();
  CHECK(r.kinetic() + r.elastic <= 1.01 * e0);
  CHECK(r.kinetic() + r.elastic >= 0.9 * e0);
}

TEST_CASE("polygons: a saved state continues bitwise", "[polygon][restart]") {
  EngineConfig c = test::config(2, test::linear(1e6, 5e5, 0.2, 0.5));
  c.gravity = {0, -9.81, 0};
  c.dt = 2e-5;
  c.skin = 2e-3;
  c.walls = {test::plane({0, -0.5, 0}, {0, 1, 0})};
  ParticleInput in;
  for (int k = 0; k < 6; ++k) add_polygon(in, square(0.15 * (k % 3) + 0.01 * k, -0.4 + 0.15 * (k / 3), 0.1, 0.3 * k), 0.0, -0.2, 1.0 - 0.3 * k);
  add_disc(in, 0.1, -0.1, 0.03);
  auto a = test::engine(c);
  a->set_particles(in);
  a->run(15000);
  const EngineState st = a->save_state();
  a->run(3000);
  auto b = test::engine(c);
  b->load_state(st);
  b->run(3000);
  CHECK(a->count_contacts() >= 1);          // the disc on a square
  CHECK(a->wall_contact_counts()[0] >= 3);  // squares on the floor
  CHECK(a->state_hash() == b->state_hash());
  CHECK(a->snapshot().angle == b->snapshot().angle);
}

}  // namespace rd
