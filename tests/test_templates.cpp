// Clump templates (issue 14 item 2): polygon and disc-union mass properties against exact values and fine-grid counts,
// seed 000's random convex outlines, the bubble pack's rules, two-disc templates and the errors bad templates get.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "core/clump.hpp"
#include "kernels/geometry.hpp"

using namespace rd;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Area, centroid and polar moment of the union of discs by counting the points of an n x n grid over [lo, hi]^2.
PlanarProps grid_union(const std::vector<Point2>& c, const std::vector<double>& r, double lo, double hi, int n) {
  const double h = (hi - lo) / n;
  double a = 0, sx = 0, sy = 0, sxx = 0, syy = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = lo + (i + 0.5) * h, y = lo + (j + 0.5) * h;
      bool in = false;
      for (std::size_t k = 0; k < r.size() && !in; ++k) in = std::hypot(x - c[k][0], y - c[k][1]) < r[k];
      if (!in) continue;
      a += 1, sx += x, sy += y, sxx += x * x, syy += y * y;
    }
  PlanarProps p;
  p.area = a * h * h;
  p.centroid = {sx / a, sy / a};
  p.iyy = (sxx - a * p.centroid[0] * p.centroid[0]) * h * h;
  p.ixx = (syy - a * p.centroid[1] * p.centroid[1]) * h * h;
  return p;
}

// A reconstructed stone: seed 000's generator (8 vertices, c = 0.3), fitted to unit least width and `area` there.
std::vector<Point2> stone(long long index, double area) { return fit_outline(random_convex_outline(8, 0.3, 1.0, 7, index), area); }

}  // namespace

TEST_CASE("polygon mass properties are the exact ones of a rectangle and a triangle, wherever they lie", "[template]") {
  // a 2 x 1 rectangle centred at (3, -1), turned by 30 degrees, given clockwise
  const double th = kPi / 6, c = std::cos(th), s = std::sin(th);
  std::vector<Point2> rect;
  for (const auto& q : std::vector<Point2>{{-1, -0.5}, {-1, 0.5}, {1, 0.5}, {1, -0.5}}) rect.push_back({3 + c * q[0] - s * q[1], -1 + s * q[0] + c * q[1]});
  const PlanarProps p = polygon_props(rect);
  CHECK(p.area == Approx(2.0).epsilon(1e-14));
  CHECK(p.centroid[0] == Approx(3.0).epsilon(1e-14));
  CHECK(p.centroid[1] == Approx(-1.0).epsilon(1e-14));
  CHECK(p.polar() == Approx(2.0 * (4.0 + 1.0) / 12.0).epsilon(1e-13));  // b h (b^2 + h^2) / 12
  // a right triangle with legs 3 (x) and 2 (y): centroid (1, 2/3), I_x about it = b h^3 / 36
  const PlanarProps t = polygon_props({{0, 0}, {3, 0}, {0, 2}});
  CHECK(t.area == Approx(3.0).epsilon(1e-14));
  CHECK(t.centroid[0] == Approx(1.0).epsilon(1e-14));
  CHECK(t.centroid[1] == Approx(2.0 / 3.0).epsilon(1e-14));
  CHECK(t.ixx == Approx(3.0 * 8.0 / 36.0).epsilon(1e-13));
  CHECK(t.iyy == Approx(2.0 * 27.0 / 36.0).epsilon(1e-13));
  CHECK(t.ixy == Approx(-3.0 * 3.0 * 4.0 / 72.0).epsilon(1e-13));  // -b^2 h^2 / 72
  CHECK(polygon_min_width(rect) == Approx(1.0).epsilon(1e-13));
}

TEST_CASE("the union of discs: exact area of two, and three against a fine grid", "[template]") {
  const PlanarProps two = disc_union_props({{0, 0}, {1, 0}}, {1.0, 1.0});
  CHECK(two.area == Approx(2 * kPi - geom::circle_lens_area(1, 1, 1)).epsilon(1e-13));
  CHECK(two.centroid[0] == Approx(0.5).epsilon(1e-13));
  CHECK(std::fabs(two.centroid[1]) < 1e-13);
  // a disc inside another adds nothing; two equal discs count once
  CHECK(disc_union_props({{0, 0}, {0.2, 0}}, {1.0, 0.5}).area == Approx(kPi).epsilon(1e-13));
  CHECK(disc_union_props({{0, 0}, {0, 0}}, {1.0, 1.0}).area == Approx(kPi).epsilon(1e-13));
  CHECK(disc_union_props({{0, 0}}, {1.0}).polar() == Approx(kPi / 2).epsilon(1e-13));
  const std::vector<Point2> c{{0, 0}, {0.9, 0.3}, {0.2, 0.8}};
  const std::vector<double> r{0.7, 0.5, 0.45};
  const PlanarProps e = disc_union_props(c, r);
  const PlanarProps g = grid_union(c, r, -1.0, 1.6, 2600);
  CHECK(e.area == Approx(g.area).epsilon(2e-5));
  CHECK(e.centroid[0] == Approx(g.centroid[0]).epsilon(1e-4));
  CHECK(e.centroid[1] == Approx(g.centroid[1]).epsilon(1e-4));
  CHECK(e.polar() == Approx(g.polar()).epsilon(1e-4));
}

TEST_CASE("seed 000 eq. 1-3: random convex outlines on their circle, counter-clockwise, the same on every call", "[template]") {
  for (long long k = 0; k < 25; ++k) {
    const auto v = random_convex_outline(9, 0.4, 2.0, 11, k);
    REQUIRE(v.size() == 9);
    CHECK(polygon_problem(v).empty());
    const double alpha = std::atan2(v[0][1], v[0][0]);
    CHECK(alpha > 0.0);
    CHECK(alpha < kPi / 2);
    double turn = 0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      CHECK(std::hypot(v[i][0], v[i][1]) == Approx(2.0).epsilon(1e-14));
      const Point2& a = v[i];
      const Point2& b = v[(i + 1) % v.size()];
      const Point2& q = v[(i + 2) % v.size()];
      CHECK((b[0] - a[0]) * (q[1] - b[1]) - (b[1] - a[1]) * (q[0] - b[0]) > 0);  // convex, counter-clockwise
      double d = std::atan2(b[1], b[0]) - std::atan2(a[1], a[0]);
      if (d < 0) d += 2 * kPi;
      turn += d;
      // eq. 3: each edge's angle lies within (1 +- c) 2 pi / N, renormalised to sum 2 pi
      CHECK(d > 2 * kPi * 0.6 / 9 * 0.5);
    }
    CHECK(turn == Approx(2 * kPi).epsilon(1e-12));
    CHECK(random_convex_outline(9, 0.4, 2.0, 11, k) == v);
  }
  CHECK(random_convex_outline(9, 0.4, 2.0, 11, 0) != random_convex_outline(9, 0.4, 2.0, 11, 1));
}

TEST_CASE("bubble pack: pebbles inside the outline, radii in [ratio r_max, r_max], neighbours at the tangent angle, coverage exact",
          "[template]") {
  for (long long k = 0; k < 2; ++k) {
    const double unit_area = k == 0 ? 1.4282 : 1.6685;  // seed 002 Table 1 at size 1
    const auto v = stone(k, unit_area);
    CHECK(polygon_props(v).area == Approx(unit_area).epsilon(1e-12));
    CHECK(polygon_min_width(v) == Approx(1.0).epsilon(1e-12));
    const double distance = 150.0, ratio = 0.5;
    const BubblePack b = bubble_pack(v, distance, ratio);
    INFO("stone " << k + 1 << ": " << b.r.size() << " pebbles, covered " << b.covered_fraction);
    CHECK(b.r.size() >= 3);
    for (std::size_t i = 0; i < b.r.size(); ++i) {
      CHECK(inside_polygon(v, b.c[i]));
      CHECK(distance_to_outline(v, b.c[i]) >= b.r[i] - 1e-9);
      CHECK(b.r[i] <= b.r_max * (1 + 1e-12));
      CHECK(b.r[i] >= ratio * b.r_max * (1 - 1e-12));
    }
    // every pebble after the first meets an earlier one at the tangent angle; none crosses another above it
    for (std::size_t i = 1; i < b.r.size(); ++i) {
      double closest = 1e9;
      for (std::size_t j = 0; j < i; ++j) {
        const double a = tangent_angle_deg(b.r[i], b.r[j], std::hypot(b.c[i][0] - b.c[j][0], b.c[i][1] - b.c[j][1]));
        CHECK(a <= distance + 1e-9);
        if (a >= 0) closest = std::min(closest, std::fabs(a - distance));
      }
      CHECK(closest < 1e-6);
    }
    // the covered fraction against a fine grid count of the discs' union inside the outline
    const int n = 2000;
    double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
    for (const auto& p : v)
      for (int d = 0; d < 2; ++d) lo[d] = std::min(lo[d], p[d]), hi[d] = std::max(hi[d], p[d]);
    long long in_outline = 0, covered = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const Point2 p{lo[0] + (i + 0.5) * (hi[0] - lo[0]) / n, lo[1] + (j + 0.5) * (hi[1] - lo[1]) / n};
        if (!inside_polygon(v, p)) continue;
        ++in_outline;
        for (std::size_t q = 0; q < b.r.size(); ++q)
          if (std::hypot(p[0] - b.c[q][0], p[1] - b.c[q][1]) < b.r[q]) {
            ++covered;
            break;
          }
      }
    CHECK(b.covered_fraction == Approx(static_cast<double>(covered) / in_outline).epsilon(0.005));
  }
  // a circle (a 256-gon) is its own largest inscribed disc: one pebble
  std::vector<Point2> circle;
  for (int k = 0; k < 256; ++k) circle.push_back({std::cos(2 * kPi * k / 256), std::sin(2 * kPi * k / 256)});
  CHECK(bubble_pack(circle, 150.0, 0.5).r.size() == 1);
}

TEST_CASE("templates: unit least width, mass from the outline or the pebbles, two-disc aspect ratio, principal 3D frame", "[template]") {
  // two equal discs, centres one radius apart: width 2r, length 3r, aspect 1.5; area 2 pi r^2 - lens
  const ClumpTemplate two = two_disc_template("pair", 2, 1.0, 0.5);
  CHECK(two.aspect_ratio == Approx(1.5).epsilon(1e-9));
  CHECK(two.radius[0] == Approx(0.5).epsilon(1e-9));
  CHECK(two.volume == Approx(0.25 * (2 * kPi - geom::circle_lens_area(1, 1, 1))).epsilon(1e-9));
  CHECK(two.offset[0][0] == Approx(-0.25).epsilon(1e-9));
  CHECK(two.offset[1][0] == Approx(0.25).epsilon(1e-9));
  CHECK(two.bounding_radius == Approx(0.75).epsilon(1e-9));
  // mass from the outline: the stone's polygon; from the pebbles: their union
  const auto v = stone(0, 1.4282);
  const BubblePack b = bubble_pack(v, 150.0, 0.5);
  std::vector<std::array<double, 3>> c;
  for (const auto& p : b.c) c.push_back({p[0], p[1], 0.0});
  const ClumpTemplate by_outline = make_template("stone1", 2, c, b.r, v, true);
  CHECK(by_outline.volume == Approx(1.4282).epsilon(1e-9));
  CHECK(by_outline.inertia[0] == Approx(polygon_props(v).polar()).epsilon(1e-9));
  const ClumpTemplate by_pebbles = make_template("stone1", 2, c, b.r, v, false);
  CHECK(by_pebbles.volume == Approx(b.covered_fraction * 1.4282).epsilon(1e-9));
  CHECK(by_outline.covered_fraction == Approx(b.covered_fraction).epsilon(1e-12));
  // the centre of mass at the origin: the first moments of the outline about it vanish
  const PlanarProps po = polygon_props(by_outline.outline);
  CHECK(std::fabs(po.centroid[0]) < 1e-12);
  CHECK(std::fabs(po.centroid[1]) < 1e-12);
  // 3D: two equal spheres one radius apart, volume exact within the quadrature's 1e-3; axis moment the smallest
  const ClumpTemplate s = two_disc_template("pair3", 3, 1.0, 0.5);
  CHECK(s.volume == Approx(0.125 * (8.0 / 3.0 * kPi - geom::sphere_lens_volume(1, 1, 1))).epsilon(1e-3));
  CHECK(s.inertia[1] == Approx(s.inertia[2]).epsilon(1e-3));  // the two moments across the axis
  CHECK(s.inertia[0] < 0.8 * s.inertia[1]);
  CHECK(std::fabs(s.offset[0][0]) == Approx(0.25).epsilon(2e-3));  // the axis is the principal x axis
  CHECK(std::fabs(s.offset[0][1]) < 1e-3);
  CHECK(s.aspect_ratio == Approx(1.5).epsilon(1e-6));
}

TEST_CASE("bad templates: a crossing outline, pebbles that are not one body, a pebble outside, an impossible two-disc", "[template]") {
  CHECK_THAT(polygon_problem({{0, 0}, {1, 1}, {1, 0}, {0, 1}}), Catch::Contains("not a simple polygon"));
  CHECK_THAT(polygon_problem({{0, 0}, {1, 0}}), Catch::Contains("at least 3"));
  CHECK_THAT(polygon_problem({{0, 0}, {1, 0}, {2, 0}}), Catch::Contains("no area"));
  CHECK_THROWS_WITH(make_template("t", 2, {{0, 0, 0}, {3, 0, 0}}, {1.0, 1.0}, {}, false), Catch::Contains("one body"));
  CHECK_THROWS_WITH(make_template("t", 2, {{0, 0, 0}}, {1.0}, {{-1, -1}, {0.5, -1}, {0.5, 1}, {-1, 1}}, true), Catch::Contains("crosses the outline"));
  CHECK_THROWS_WITH(two_disc_template("t", 2, 0.5, 0.2), Catch::Contains("spacing must be in"));
  CHECK_THROWS_WITH(fit_outline({{0, 0}, {1, 0}, {1, 1}, {0, 1}}, 0.5), Catch::Contains("least width"));
}
