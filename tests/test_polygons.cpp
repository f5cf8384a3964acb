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

// A segment wall from a to b, and a module (a convex core, counter-clockwise about its centre, grown by rho).
WallSpec segment_wall(Point2 a, Point2 b) {
  WallSpec w;
  w.type = WallSpec::Type::segment;
  w.point = {a[0], a[1], 0};
  w.point2 = {b[0], b[1], 0};
  return w;
}
WallSpec module_wall(Point2 centre, const std::vector<Point2>& core, double rho, double turn = 0.0) {
  WallSpec w;
  w.type = WallSpec::Type::polygon;
  w.point = {centre[0], centre[1], 0};
  w.nvert = static_cast<int>(core.size());
  for (std::size_t k = 0; k < core.size(); ++k) {
    w.vert[2 * k] = core[k][0];
    w.vert[2 * k + 1] = core[k][1];
  }
  w.radius = rho;
  w.angle = turn;
  return w;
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
    if (e->count_contacts() > 0 || e->energies().elastic > 0.0) r.duration += c.dt;  // (a wall contact stores energy)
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

TEST_CASE("polygons: elastic impacts on a segment (middle, end) and on a module's corner keep their energy within 1 %", "[contact][polygon]") {
  const double kn = 1e6, side = 0.1, v = 0.1, gap = 1e-3;
  EngineConfig c = test::config(2, test::linear(kn, 0.5 * kn));
  c.dt = 1e-5;
  c.skin = 2e-3;
  struct Case {
    const char* name;
    WallSpec wall;
    std::vector<Point2> grain;
  };
  const double lift = side / std::sqrt(2.0);  // a square turned 45 degrees: its lowest corner below its centre
  const std::vector<Case> cases = {
      // a turned square's corner onto the segment's middle, off its centre line
      {"corner onto a segment's middle", segment_wall({-0.5, 0}, {0.5, 0}), square(0.01, std::cos(0.3) * lift + gap, side, 0.3 + M_PI / 4)},
      // a square's face onto the segment's end, 2 cm right of the square's centre
      {"face onto a segment's end", segment_wall({0.02, 0}, {1.0, 0}), square(0, side / 2 + gap, side)},
      // a square's face onto a module's rounded corner (a square core turned 45 degrees), 3 cm off centre
      {"face onto a module's corner", module_wall({0.03, -(0.1 * std::sqrt(2.0) + 0.02)}, {{-0.1, -0.1}, {0.1, -0.1}, {0.1, 0.1}, {-0.1, 0.1}}, 0.02, M_PI / 4),
       square(0, side / 2 + gap, side)},
  };
  for (const Case& k : cases) {
    c.walls = {k.wall};
    ParticleInput in;
    add_polygon(in, k.grain, 0.0, -v, 0.0);
    const Run r = run(c, in, 0.08);
    INFO(k.name << ": kinetic energy " << r.ke0 << " J before, " << r.ke1 << " J after, contact " << r.duration << " s");
    CHECK(r.duration > 0.002);     // it did hit
    CHECK(r.elastic1 == 0.0);      // and left
    CHECK(r.max_w > 1e-3);         // off-centre: it turns
    CHECK(r.v1[1] > 0.0);          // bounced (off-centre, part of it into spin)
    CHECK(r.ke1 <= 1.01 * r.ke0);  // gains at most 1 %
    CHECK(r.ke1 >= 0.99 * r.ke0);  // and loses at most 1 % (no dashpot, no friction)
  }
}

// The module's outline (kernels/shape.hpp's rounded_outline) and the segment's box (segment_box), which the flat formulation meets.
TEST_CASE("polygons: a module's outline is its rounded core, a segment's box lies behind it", "[contact][polygon]") {
  const double rho = 0.01, s = 0.3, step = M_PI / 8;
  // an arc step of angle h cuts rho^2 (h - sin h) / 2 off the rounded shape's area
  const double cut = 0.5 * rho * rho * (step - std::sin(step));
  struct Core {
    const char* name;
    std::vector<double> v;
    double exact;  // area of the core grown by rho, exactly
  };
  const std::vector<Core> cores = {
      {"square", {-s / 2, -s / 2, s / 2, -s / 2, s / 2, s / 2, -s / 2, s / 2}, s * s + 4 * s * rho + M_PI * rho * rho},
      {"segment", {-s / 2, 0.1, s / 2, 0.1}, 2 * s * rho + M_PI * rho * rho},
      {"triangle", {0, 0, s, 0, 0, s}, 0.5 * s * s + (2 + std::sqrt(2.0)) * s * rho + M_PI * rho * rho},
  };
  for (const Core& k : cores) {
    const int nc = static_cast<int>(k.v.size() / 2);
    double out[2 * poly::kMaxRoundedVertices];
    const int no = rounded_outline(k.v.data(), nc, rho, poly::kRoundedSteps, out);
    INFO(k.name << ": " << no << " points");
    CHECK(no <= poly::kMaxRoundedVertices);
    // every point on the rounded shape's boundary: rho from the core
    for (int j = 0; j < no; ++j) {
      double d, nu, nw;
      convex_distance(k.v.data(), nc, out[2 * j], out[2 * j + 1], d, nu, nw);
      CHECK(d == Approx(rho).epsilon(1e-12));
    }
    // convex and counter-clockwise; 16 arc steps in all (2 pi at pi/8)
    for (int j = 0; j < no; ++j) {
      const int j1 = (j + 1) % no, j2 = (j + 2) % no;
      const double cr = (out[2 * j1] - out[2 * j]) * (out[2 * j2 + 1] - out[2 * j1 + 1]) - (out[2 * j1 + 1] - out[2 * j + 1]) * (out[2 * j2] - out[2 * j1]);
      CHECK(cr > 0.0);
    }
    double area, polar;
    poly::area_moment(out, no, area, polar);
    CHECK(area == Approx(k.exact - 16 * cut).epsilon(1e-12));
  }
  // a segment's box: counter-clockwise, its area length x depth, behind the segment seen from the origin
  for (double side : {1.0, -1.0}) {
    double box[8];
    poly::segment_box(-0.2, side * 0.05, 0.3, side * 0.15, 0.1, box);
    double area, polar;
    poly::area_moment(box, 4, area, polar);
    CHECK(area == Approx(std::hypot(0.5, 0.1) * 0.1).epsilon(1e-12));
    double d, nu, nw;
    convex_distance(box, 4, 0.0, 0.0, d, nu, nw);
    CHECK(d > 0.0);  // the origin outside it
    // its centroid and the origin on opposite sides of the segment's line
    double cx, cy;
    poly::area_centroid(box, 4, cx, cy);
    const double ux = 0.5, uy = side * 0.1, ax = -0.2, ay = side * 0.05;
    CHECK((ux * (cy - ay) - uy * (cx - ax)) * (ux * (0.0 - ay) - uy * (0.0 - ax)) < 0.0);
  }
}

// The flat contacts' elastic force is -W'(delta) grad(delta) (kernels/polygon.hpp): the gradient it uses (n, Geom::c,
// Geom::dl) against central differences of delta itself, over random overlapping polygons, planes, segments and
// rounded modules.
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
  // the partners, as wall_contacts.hpp builds them: a polygon, a plane, a segment (its box), a module (the outline of
  // the rounded core b)
  enum Kind { kPair, kPlane, kSegment, kModule };
  const char* kind_name[] = {" (pair)", " (plane)", " (segment)", " (module)"};
  int count[4] = {0, 0, 0, 0};
  int checked = 0;
  double worst = 0.0;
  for (long long k = 0; k < 800; ++k) {
    const std::vector<Point2> a = centred(random_convex_outline(3 + k % 6, 0.5, r, 11, 2 * k)), b = centred(random_convex_outline(3 + (k / 6) % 6, 0.5, r, 11, 2 * k + 1));
    const Kind kind = k % 4 == 3 ? kPlane : (k % 8 == 1 ? kSegment : (k % 8 == 5 ? kModule : kPair));
    const double rho = kind == kModule ? 0.2 * r : 0.0;  // the module's rounding: b grown by it
    const double phi = 0.7 * k, dist = r * (1.2 + 0.6 * std::sin(1.3 * k)) + rho, turn = 0.37 * k;
    const std::vector<double> q = place(b, turn, dist * std::cos(phi), dist * std::sin(phi));
    const double mx = -std::cos(phi), my = -std::sin(phi), off = 0.5 * dist;  // the plane's normal, into the domain
    // the segment: across the line of centres at off, its middle shifted along it so that its ends often cut p
    const double shift = r * 1.5 * std::sin(2.1 * k), half = r * (0.4 + 0.5 * std::fabs(std::cos(0.9 * k)));
    const double sx = off * std::cos(phi) - my * shift, sy = off * std::sin(phi) + mx * shift;
    auto depth = [&](double x, double y, double t, poly::Geom& g) {
      g = poly::Geom{};
      // (p's vertices are about its own centre at (x, y); the plane's point and q are moved the other way)
      const std::vector<double> pl = place(a, t, 0, 0);
      std::vector<double> ql = q;
      for (std::size_t i = 0; i < ql.size(); i += 2) {
        ql[i] -= x;
        ql[i + 1] -= y;
      }
      const int na = static_cast<int>(a.size()), nb = static_cast<int>(b.size());
      const double r2 = poly::circumradius2(pl.data(), na);
      bool touch = false;
      if (kind == kPlane) {
        touch = poly::plane(pl.data(), na, off * std::cos(phi) - x, off * std::sin(phi) - y, mx, my, g);
      } else if (kind == kPair) {
        touch = poly::pair(pl.data(), na, ql.data(), nb, r2, g);
      } else if (kind == kSegment) {
        double box[8];
        poly::segment_box(sx + my * half - x, sy - mx * half - y, sx - my * half - x, sy + mx * half - y, 2.0 * std::sqrt(r2), box);
        touch = poly::pair<4>(pl.data(), na, box, 4, r2, g);
      } else {
        double outline[2 * poly::kMaxRoundedVertices];
        const int no = rounded_outline(ql.data(), nb, rho, poly::kRoundedSteps, outline);
        touch = poly::pair<poly::kMaxRoundedVertices>(pl.data(), na, outline, no, r2, g);
      }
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
    ++count[kind];
    for (int d = 0; d < 3; ++d) {
      const double scale = d < 2 ? 1.0 : r;
      const double err = std::fabs(fd[d] - grad[d]) / scale;
      worst = std::max(worst, err);
      INFO("case " << k << kind_name[kind] << ", coordinate " << d << ": gradient " << grad[d] << ", differences " << fd[d]);
      CHECK(err < 1e-5);
    }
  }
  INFO("checked " << count[kPair] << " pairs, " << count[kPlane] << " planes, " << count[kSegment] << " segments and " << count[kModule]
                  << " modules, worst relative error " << worst);
  CHECK(count[kPair] > 100);
  CHECK(count[kPlane] > 30);
  CHECK(count[kSegment] > 30);
  CHECK(count[kModule] > 30);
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

TEST_CASE("polygons: a square and a triangle resting on a floor (plane, segment, module face) carry their weight", "[contact][polygon]") {
  const double kn = 1e7, g = 9.81, rho = 2500;
  EngineConfig c = test::config(2, test::linear(kn, 0.5 * kn, 0.3, 0.5), rho);
  c.gravity = {0, -g, 0};
  c.dt = 2e-5;
  c.skin = 2e-3;
  // the floor y = 0: a plane, a segment, a module's flat face (a square core grown by 1 cm)
  const std::vector<WallSpec> floors = {test::plane({0, 0, 0}, {0, 1, 0}), segment_wall({-0.5, 0}, {0.5, 0}),
                                        module_wall({0, -0.21}, {{-0.2, -0.2}, {0.2, -0.2}, {0.2, 0.2}, {-0.2, 0.2}}, 0.01)};
  const char* floor_name[] = {"plane", "segment", "module"};
  for (int floor = 0; floor < 3; ++floor)
  for (int shape = 0; shape < 2; ++shape) {
    c.walls = {floors[floor]};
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
    INFO((shape == 0 ? "square" : "triangle") << " on a " << floor_name[floor] << ": floor force " << wf[1] << " N, weight " << weight << " N");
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

// The wall's work on a polygon through a module's flat formulation (force and moment about the module's centre,
// wall_contacts.hpp) against the energy the polygon gains; a disc beside it as the round formulation's reference.
TEST_CASE("polygons: a moving, turning module pushing a polygon: the energy balance closes", "[contact][polygon][energy]") {
  const double kn = 1e6;
  for (double dt : {1e-5, 2.5e-6}) {
    for (int grain = 0; grain < 2; ++grain) {
      EngineConfig c = test::config(2, test::linear(kn, 0.5 * kn));
      c.dt = dt;
      c.skin = 2e-3;
      c.track_energy = true;
      WallSpec m = module_wall({0.0, 0.2}, {{-0.1, -0.1}, {0.1, -0.1}, {0.1, 0.1}, {-0.1, 0.1}}, 0.02, 0.1);
      m.velocity = {0.01, -0.2, 0};
      m.omega = {0, 0, 0.8};
      c.walls = {m};
      ParticleInput in;
      if (grain == 0)
        add_polygon(in, square(0.02, 0.0, 0.06, 0.2));
      else
        add_disc(in, 0.02, 0.0, 0.03);
      auto e = test::engine(c);
      e->set_particles(in);
      e->run(static_cast<long long>(0.3 / dt));
      const EnergyReport er = e->energies();
      const double err = er.kinetic() + er.elastic + er.dissipated() - er.wall_work;
      INFO("dt " << dt << (grain == 0 ? " square" : " disc") << ": kinetic " << er.kinetic() << " J, elastic " << er.elastic << " J, wall work "
                 << er.wall_work << " J, error " << err << " J");
      CHECK(er.wall_work > 0.1);                       // it was pushed
      CHECK(std::fabs(err) < 1e-5 * er.wall_work);     // 3e-7 and 2e-8 of it measured for the square
    }
  }
}

}  // namespace rd
