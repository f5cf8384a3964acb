// Rigid bodies as walls (drum, rounded polygon module): the signed distance against a brute-force sampling of
// the surface, 3D end caps, contact force and torque on a face and a corner, and the towed module rolling on a
// support without slip (seed 004's impact roller), in 2D and 3D.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>

#include "core/roller.hpp"
#include "kernels/engine.hpp"
#include "kernels/walls.hpp"
#include "helpers.hpp"

using namespace rd;

namespace {

RollerSpec module_spec(double size, double rc) {
  RollerSpec r;
  r.shape = RollerSpec::Shape::polygon;
  r.sides = 4;
  r.size = size;
  r.radius = rc;
  r.mass = 3.64;
  return r;
}

WallSpec polygon_wall(const RollerSpec& r, double hw, double angle) {
  WallSpec w;
  w.type = WallSpec::Type::polygon;
  const auto v = r.core_vertices();
  w.nvert = r.sides;
  for (std::size_t k = 0; k < v.size(); ++k) w.vert[k] = v[k];
  w.radius = r.radius;
  w.half_width = hw;
  w.angle = angle;
  return w;
}

// Points on the boundary of the rounded polygon (body frame), spaced about h apart.
std::vector<std::array<double, 2>> boundary(const std::vector<double>& v, double rc, double h) {
  std::vector<std::array<double, 2>> pts;
  const int n = static_cast<int>(v.size() / 2);
  for (int k = 0; k < n; ++k) {
    const double au = v[2 * k], aw = v[2 * k + 1], bu = v[2 * ((k + 1) % n)], bw = v[2 * ((k + 1) % n) + 1];
    const double len = std::hypot(bu - au, bw - aw);
    const double nu = (bw - aw) / len, nw = -(bu - au) / len;
    const int m = static_cast<int>(len / h) + 1;
    for (int i = 0; i <= m; ++i) pts.push_back({au + (bu - au) * i / m + rc * nu, aw + (bw - aw) * i / m + rc * nw});
    // arc at b from this edge's normal to the next edge's
    const double cu = bu, cw = bw;
    const double nu2 = (v[2 * ((k + 2) % n) + 1] - bw), nw2 = -(v[2 * ((k + 2) % n)] - bu);
    const double a0 = std::atan2(nw, nu);
    double a1 = std::atan2(nw2, nu2);
    while (a1 < a0) a1 += 2 * M_PI;
    const int ma = static_cast<int>(rc * (a1 - a0) / h) + 1;
    for (int i = 0; i <= ma; ++i) {
      const double a = a0 + (a1 - a0) * i / ma;
      pts.push_back({cu + rc * std::cos(a), cw + rc * std::sin(a)});
    }
  }
  return pts;
}

}  // namespace

TEST_CASE("rounded polygon distance matches a brute-force sampling of the surface (2D, turned)", "[body]") {
  const RollerSpec r = module_spec(0.115, 0.01);
  const double angle = 0.37;
  const WallDev W = make_wall_dev(polygon_wall(r, 0.0, angle), 2);
  const auto pts = boundary(r.core_vertices(), r.radius, 2e-5);
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  double worst = 0.0;
  int tested = 0;
  for (int q = 0; q < 300; ++q) {
    const double x = u(gen), y = u(gen);
    // into the body frame: the inverse of a = c u - s w, b = s u + c w
    const double bu = std::cos(angle) * x + std::sin(angle) * y, bw = -std::sin(angle) * x + std::cos(angle) * y;
    double d, nu, nw;
    convex_distance(W.vert, W.nvert, bu, bw, d, nu, nw);
    if (d - r.radius <= 0.0) continue;  // inside: the sampling only gives distances outside
    double best = 1e300;
    for (const auto& p : pts) best = std::min(best, std::hypot(p[0] - bu, p[1] - bw));
    const WallHit<2> h = wall_hit<2>(W, Vec<2>{{x, y}}, 0.0);
    worst = std::max(worst, std::fabs(h.dist - best));
    // the nearest point lies on the surface at the distance, along the normal
    CHECK(std::hypot(h.c[0] - x, h.c[1] - y) == Approx(h.dist).epsilon(1e-9));
    ++tested;
  }
  INFO("largest difference " << worst << " m over " << tested << " points");
  CHECK(tested > 100);
  CHECK(worst < 2e-5);
}

TEST_CASE("3D module and drum: flat end caps and rounded end edges against brute force", "[body]") {
  const RollerSpec r = module_spec(0.115, 0.01);
  const double hw = 0.05;
  for (const bool drum : {false, true}) {
    WallSpec ws = polygon_wall(r, hw, 0.2);
    if (drum) {
      ws.type = WallSpec::Type::drum;
      ws.radius = 0.06;
    }
    const WallDev W = make_wall_dev(ws, 3);
    const std::vector<double> core = drum ? std::vector<double>{0.0, 0.0} : r.core_vertices();
    const double rc = drum ? 0.06 : r.radius;
    // surface samples: the lateral surface and both end caps (body frame u, y, w)
    std::vector<std::array<double, 3>> surf;
    std::vector<std::array<double, 2>> ring;
    if (drum)
      for (int i = 0; i < 600; ++i) ring.push_back({rc * std::cos(2 * M_PI * i / 600), rc * std::sin(2 * M_PI * i / 600)});
    else
      ring = boundary(core, rc, 5e-4);
    for (const auto& p : ring)
      for (int j = 0; j <= 100; ++j) surf.push_back({p[0], -hw + 2 * hw * j / 100, p[1]});
    for (int i = 0; i < 90; ++i)
      for (int k = 0; k < 90; ++k) {
        const double uu = -0.09 + 0.18 * (i + 0.5) / 90, ww = -0.09 + 0.18 * (k + 0.5) / 90;
        double d, nu, nw;
        convex_distance(core.data(), static_cast<int>(core.size() / 2), uu, ww, d, nu, nw);
        if (d - rc > 0.0) continue;
        surf.push_back({uu, hw, ww});
        surf.push_back({uu, -hw, ww});
      }
    std::mt19937 gen(5);
    std::uniform_real_distribution<double> u(-0.11, 0.11);
    double worst = 0.0;
    int tested = 0, beside = 0;
    for (int q = 0; q < 200; ++q) {
      const double x = u(gen), y = u(gen), z = u(gen);
      // body frame in 3D: a = c u + s w, b = -s u + c w (rotation about +y)
      const double c = std::cos(0.2), s = std::sin(0.2);
      const double bu = c * x - s * z, bw = s * x + c * z;
      double d, nu, nw;
      convex_distance(core.data(), static_cast<int>(core.size() / 2), bu, bw, d, nu, nw);
      if (d - rc <= 0.0 && std::fabs(y) <= hw) continue;
      double best = 1e300;
      for (const auto& p : surf) best = std::min(best, std::sqrt((p[0] - bu) * (p[0] - bu) + (p[1] - y) * (p[1] - y) + (p[2] - bw) * (p[2] - bw)));
      const WallHit<3> h = wall_hit<3>(W, Vec<3>{{x, y, z}}, 0.0);
      worst = std::max(worst, std::fabs(h.dist - best));
      if (std::fabs(y) > hw) ++beside;
      ++tested;
    }
    INFO((drum ? "drum" : "module") << ": largest difference " << worst << " m over " << tested << " points, " << beside << " beside the body");
    CHECK(beside > 20);
    CHECK(worst < 1.5e-3);  // the sampling spacing (1 mm across the width)
  }
}

TEST_CASE("3D drum rests on spheres beside its end faces without overlap", "[body][roller]") {
  // spheres straddling and beyond the drum's end faces: the resting height must keep every end edge clear of them
  EngineConfig c = test::config(3, test::linear(1e6, 1e6));
  WallSpec ws;
  ws.type = WallSpec::Type::drum;
  ws.radius = 0.1;
  ws.half_width = 0.05;
  c.walls = {ws};
  const double rp = 0.01;
  const std::vector<double> beyond = {-0.002, 0.003, 0.006, 0.0095, 0.012};  // centre past the end face, m
  for (std::size_t k = 0; k < beyond.size(); ++k) {
    ParticleInput in;
    // one sphere under the drum's middle, low, and one beside its end face, high: which one holds it up depends on e
    in.x = {0.0, 0.0, -0.05, 0.02, 0.05 + beyond[k], 0.0};
    in.v.assign(6, 0.0);
    in.w.assign(6, 0.0);
    in.radius = {rp, rp};
    in.material = {0, 0};
    in.flags = {kFlagFixed, kFlagFixed};
    auto e = test::engine(c);
    e->set_particles(in);
    const double h = e->rest_height(0, 0.0, 0.0);
    // brute force: the lowest centre height clear of both spheres, from the exact extrusion distance
    double lo = 0.0, hi = 0.5;  // at z = 0 the drum overlaps the low sphere; the overlap only shrinks upwards
    for (int it = 0; it < 80; ++it) {
      const double z = 0.5 * (lo + hi);
      e->set_wall_state(0, {0.0, 0.0, z}, {0, 0, 0}, {0, 0, 0}, 0.0);
      (e->wall_max_overlap(0) > 0.0 ? lo : hi) = z;
    }
    INFO("sphere centre " << beyond[k] << " m past the end face: rest height " << h << " m, brute force " << hi << " m");
    CHECK(h == Approx(hi).margin(1e-9));
    e->set_wall_state(0, {0.0, 0.0, h + 1e-12}, {0, 0, 0}, {0, 0, 0}, 0.0);
    CHECK(e->wall_max_overlap(0) <= 1e-9);
  }
}

TEST_CASE("particle on a module face and on a corner: force kn * overlap along the normal, torque about the centre", "[body]") {
  for (const int dim : {2, 3}) {
    const RollerSpec r = module_spec(0.1, 0.01);
    const ContactParams p = test::linear(1e5, 1e5, 0.0, 0.5);
    EngineConfig c = test::config(dim, p, 1000.0);
    const double angle = 0.3;
    c.walls = {polygon_wall(r, 0.05, angle)};
    const double rp = 0.005, delta = 1e-4;
    const double sg = dim == 2 ? 1.0 : -1.0;
    const double ca = std::cos(angle), sa = std::sin(angle);
    auto world = [&](double u, double w) { return std::array<double, 2>{ca * u - sg * sa * w, sg * sa * u + ca * w}; };
    struct Case {
      double u, w;    // particle centre, body frame
      double nu, nw;  // outward normal, body frame
    };
    const double far = 0.05 + rp - delta;  // face: inradius 0.05
    const double cc = 0.04 / std::sqrt(2.0) * std::sqrt(2.0);  // core corner at (0.04, 0.04)
    const double dg = (0.01 + rp - delta) / std::sqrt(2.0);
    const Case cases[] = {{0.02, -far, 0.0, -1.0}, {0.04 + dg, 0.04 + dg, 1 / std::sqrt(2.0), 1 / std::sqrt(2.0)}};
    (void)cc;
    for (const Case& k : cases) {
      const auto xw = world(k.u, k.w);
      const auto nwld = world(k.nu, k.nw);
      ParticleInput in;
      in.x = dim == 2 ? std::vector<double>{xw[0], xw[1]} : std::vector<double>{xw[0], 0.01, xw[1]};
      in.v.assign(dim, 0.0);
      in.w.assign(dim == 2 ? 1 : 3, 0.0);
      in.radius = {rp};
      in.material = {0};
      in.flags = {kFlagFixed | kFlagNoRotation};
      auto e = test::engine(c);
      e->set_particles(in);
      e->set_record_wall_forces(true);
      e->run(1);
      const auto L = e->wall_load(0);
      const int V = dim - 1;
      INFO("dim " << dim << " case u " << k.u << " w " << k.w << ": force " << L[0] << ", " << L[V] << " torque " << (dim == 2 ? L[5] : L[4]));
      // force of the particle on the body: -kn delta along the outward normal
      CHECK(L[0] == Approx(-p.kn * delta * nwld[0]).margin(1e-6));
      CHECK(L[V] == Approx(-p.kn * delta * nwld[1]).margin(1e-6));
      if (dim == 3) CHECK(L[1] == Approx(0.0).margin(1e-9));
      // torque about the centre: contact point (the particle centre less its radius along the normal) x force
      const double ax = xw[0] - (rp - 0.5 * delta) * nwld[0], bx = xw[1] - (rp - 0.5 * delta) * nwld[1];
      const double tq = sg * (ax * L[V] - bx * L[0]);
      CHECK((dim == 2 ? L[5] : L[4]) == Approx(tq).margin(1e-9));
    }
  }
}

namespace {
// A towed module on one long support, no particles near: rotation and lift from the support contact only. With
// step > 0 the support ends at x = 0.001 m and a second one, step higher, begins at x = 0 (the module meets its
// side, as a module sunk into a bed meets the far frame).
struct Towed {
  double rotation, x_travel, z_min, z_max;
  double vz_max = 0.0, force_max = 0.0;  // m/s, N
  double balance = 0.0, throughput = 0.0;  // the machine's energy: held - put in, and the largest work term (J)
};
// Each step's trace (TowStep): the machine's record, and the step's host traffic and list work, for the machine
// kernel's test below.
struct TowStep {
  std::uint64_t rec;    // FNV-1a of the machine's record, every number of it (the padding after `pass` aside)
  double x;             // m, along the lane
  HostTraffic traffic;  // this step's
  long long checks, builds;
};
std::uint64_t record_hash(const RollerRecord& r) {
  std::uint64_t h = 1469598103934665603ull;
  auto add = [&](const void* p, std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) h = (h ^ static_cast<const unsigned char*>(p)[k]) * 1099511628211ull;
  };
  add(&r, offsetof(RollerRecord, pass));
  add(&r.pass, sizeof(r.pass));
  return h;
}
Towed tow(int dim, double friction, double step = 0.0, bool kernel = false, int passes = 1, std::vector<TowStep>* trace = nullptr) {
  RollerSpec r = module_spec(0.115, 0.01);
  r.half_width = 0.05;
  r.x_start = step > 0.0 ? 0.2 : 0.0;
  r.x_end = -0.3;
  r.velocity = 0.299;
  r.passes = passes;
  r.roundtrip = false;
  SupportSpec sp;
  sp.x_min = -1.0;
  sp.x_max = 1.0;
  sp.height = 0.0;
  sp.stiffness = 1.86e6;
  sp.damping_ratio = 0.3;
  sp.friction = friction;
  r.supports = {sp};
  if (step > 0.0) {
    r.supports[0].x_min = 0.001;
    SupportSpec high = sp;
    high.x_max = 0.0;
    high.height = step;
    r.supports.push_back(high);
  }
  EngineConfig c = test::config(dim, test::linear(1e5, 1e5), 1000.0);
  c.dt = 5e-6;
  c.walls = {polygon_wall(r, 0.05, 0.0)};
  c.machine_kernel = c.deferred_check = kernel;  // as a device steps
  r.wall = 0;
  ParticleInput in;  // one fixed particle far away: the engine needs one
  in.x = dim == 2 ? std::vector<double>{0.9, -0.9} : std::vector<double>{0.9, 0.9, -0.9};
  in.radius = {0.001};
  in.material = {0};
  in.flags = {kFlagFixed};
  auto e = test::engine(c);
  e->set_particles(in);
  e->set_record_wall_forces(true);
  Roller m(r, dim, 9.81);
  m.place(*e, "test");
  Towed t{0, 0, 1e9, -1e9};
  const double z0 = m.record().z;
  while (!m.finished(e->time())) {
    const HostTraffic before = e->host_traffic();
    const NeighborStats list = e->neighbor_stats();
    e->step_begin();
    m.pre_force(*e);
    e->step_forces();
    m.post_force(*e);
    e->step_end();
    const RollerRecord& q = m.record();
    if (trace) {
      const HostTraffic after = e->host_traffic();
      const NeighborStats now = e->neighbor_stats();
      const HostTraffic step_traffic{after.round_trips - before.round_trips, after.bytes - before.bytes};
      trace->push_back({record_hash(q), q.x, step_traffic, now.checks - list.checks, now.rebuilds - list.rebuilds});
    }
    t.z_min = std::min(t.z_min, q.z - z0);
    t.z_max = std::max(t.z_max, q.z - z0);
    t.vz_max = std::max(t.vz_max, std::fabs(q.vz));
    t.force_max = std::max(t.force_max, std::hypot(q.f_support_x, q.f_support_z));
    if (q.pass == 0) t.rotation = q.angle;  // the end of a one-way pass sets the module back
  }
  t.x_travel = r.x_end - r.x_start;  // one-way pass: at the end the module is set back at x_start
  const RollerRecord& q = m.record();
  const double held = q.kinetic + q.support_energy + q.support_dissipated;
  const double input = q.work_drive + q.work_gravity + q.work_reposition + q.work_contact;
  t.balance = held - input;
  for (const double w : {q.work_drive, q.work_gravity, q.work_reposition, q.support_dissipated}) t.throughput = std::max(t.throughput, std::fabs(w));
  return t;
}
}  // namespace

TEST_CASE("towed square module rolls over its corners without slip on a rough support, slides on a smooth one", "[body][roller]") {
  const double a = 0.115, rc = 0.01;
  const double perimeter = 4.0 * (a - 2.0 * rc) + 2.0 * M_PI * rc;
  const double lift = (0.5 * a - rc) * std::sqrt(2.0) + rc - 0.5 * a;  // centre height over the corner minus on a face
  for (const int dim : {2, 3}) {
    const Towed rough = tow(dim, 2.0);
    // moving towards -x, the module turns about +z in 2D (counter-clockwise) and about -y in 3D
    const double expected = 2.0 * M_PI * std::fabs(rough.x_travel) / perimeter * (dim == 2 ? 1.0 : -1.0);
    INFO("dim " << dim << ": rotation " << rough.rotation << " rad (rolling without slip: " << expected << "), lift " << rough.z_min << " .. "
                << rough.z_max << " m (kinematic " << lift << ")");
    CHECK(rough.rotation == Approx(expected).epsilon(0.03));
    CHECK(rough.z_max == Approx(lift).epsilon(0.05));
    CHECK(rough.z_min > -2e-4);  // it sinks into the support by the spring's compression only
    const Towed smooth = tow(dim, 0.3);
    INFO("smooth support: rotation " << smooth.rotation << " rad");
    CHECK(std::fabs(smooth.rotation) < 0.1 * std::fabs(expected));
  }
}

TEST_CASE("towed module climbs onto a higher frame along the edge's normal, not thrown up by its top face", "[body][roller]") {
  // 15 mm up (a 3D bed settled by about that under the seed 004 module): the corner meets the frame's side first
  const double step = 0.015, lift = (0.5 * 0.115 - 0.01) * std::sqrt(2.0) + 0.01 - 0.5 * 0.115;
  // rough: it rolls over its corners, the next corner lands on the frame's top; smooth: it slides flat, and its
  // leading lower corner runs into the frame's side 15 mm below the top
  for (const int dim : {2, 3})
    for (const double friction : {2.0, 0.3}) {
    const Towed t = tow(dim, friction, step);
    INFO("dim " << dim << ", friction " << friction << ": rise " << t.z_min << " .. " << t.z_max << " m, largest |vz| " << t.vz_max << " m/s, support force up to "
                << t.force_max << " N, energy held - put in " << t.balance << " J of " << t.throughput << " J");
    CHECK(t.z_max > step);                 // it is up on the frame
    CHECK(t.z_max < step + lift + 0.005);  // over the frame on a corner at most, never thrown
    CHECK(t.vz_max < 1.0);                 // the tow's speed is 0.3 m/s
    CHECK(t.force_max < 200.0 * 3.64 * 9.81);
    CHECK(std::fabs(t.balance) < 0.01 * t.throughput);
  }
}

TEST_CASE("the machine's step in a kernel on its own copy (a device's path) gives the host's bits, one copy back a step", "[body][roller][machine]") {
  // a module on two frames over two one-way passes: corners on the supports, the climb, a set-down at x_start;
  // the device's path also reads each displacement check a step late, with the machine's copy back
  for (const int dim : {2, 3}) {
    std::vector<TowStep> host, kernel;
    tow(dim, 2.0, 0.015, false, 2, &host);
    tow(dim, 2.0, 0.015, true, 2, &kernel);
    REQUIRE(host.size() == kernel.size());
    const long long report = static_cast<long long>(sizeof(StepReport));
    long long differing = 0, plain = 0, other = 0, jumps = 0, device_plain = 0, device_checked = 0, device_other = 0;
    for (std::size_t k = 0; k < host.size(); ++k) {
      differing += host[k].rec != kernel[k].rec;
      const bool jump = k > 0 && std::fabs(host[k].x - host[k - 1].x) > 0.1;  // set back by 0.5 m
      jumps += jump;
      // the host's schedule: a step without a displacement check, a list build or a set-down copies the
      // machine's report alone
      if (host[k].checks == 0 && host[k].builds == 0 && !jump) {
        ++plain;
        other += host[k].traffic.round_trips != 1 || host[k].traffic.bytes != report;
      }
      // the device's: every step without a build or a set-down, a check's step too
      if (kernel[k].builds == 0 && !jump) {
        ++device_plain;
        device_checked += kernel[k].checks > 0;
        device_other += kernel[k].traffic.round_trips != 1 || kernel[k].traffic.bytes != report;
      }
    }
    INFO("dim " << dim << ": " << host.size() << " steps, " << plain << " without list work or set-down, " << jumps << " set-downs; device path: "
                << device_plain << " steps without a build or set-down, " << device_checked << " of them with a check; StepReport " << report
                << " bytes");
    CHECK(differing == 0);
    CHECK(jumps == 1);
    CHECK(plain > static_cast<long long>(host.size()) / 2);
    CHECK(other == 0);
    CHECK(device_plain > static_cast<long long>(host.size()) * 9 / 10);
    CHECK(device_checked > 10);
    CHECK(device_other == 0);
    CHECK(report < 512);
  }
}
