// Clump templates (issue 14 item 2): rigid grains made of overlapping discs (spheres in 3D), their pebbles.
//
// A template is kept at unit size, centred on its centre of mass and turned to its principal frame. Its size is its
// smallest width (the least caliper width, of the outline when it has one, else of the pebbles' union): the width a
// square sieve passes, so a grain of gradation size d is the template scaled by d, its area (3D volume) the unit
// one times d^2 (d^3), its pebbles' radii and offsets times d.
//
// Mass properties come from the outline (polygon area and second moment, as PFC does when a clump has one) or from
// the union of the pebbles (exact in 2D, by the boundary arcs; in 3D a midpoint quadrature on a grid). The outline's
// pebbles come from bubble_pack, a filler in the manner of PFC's `clump template ... bubblepack` (see there);
// outlines themselves may come from random_convex_outline, seed 000 eq. 1-3 (the project's one generator of random
// convex polygons).
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace rd {

using Point2 = std::array<double, 2>;

// Area, centroid and second moments about the centroid (unit density) of a polygon or of a union of discs.
struct PlanarProps {
  double area = 0;
  Point2 centroid{};
  double ixx = 0, iyy = 0, ixy = 0;  // integrals of (y - yc)^2, (x - xc)^2 and (x - xc)(y - yc) over the shape
  double polar() const { return ixx + iyy; }
};

// Empty if the vertices make a simple polygon (at least 3 vertices, non-zero area, no two edges crossing or touching
// except neighbours at their shared vertex), else what is wrong with them.
std::string polygon_problem(const std::vector<Point2>& v);
// The vertices counter-clockwise (reversed if they were clockwise).
std::vector<Point2> counter_clockwise(std::vector<Point2> v);
PlanarProps polygon_props(const std::vector<Point2>& v);
// Distance from p to the polygon's boundary, and whether p lies inside.
double distance_to_outline(const std::vector<Point2>& v, const Point2& p);
bool inside_polygon(const std::vector<Point2>& v, const Point2& p);
// The least caliper width of a polygon (at an edge normal of its convex hull), and the direction across it.
double polygon_min_width(const std::vector<Point2>& v, Point2* across = nullptr);

// The union of discs, exactly: Green's theorem over the arcs of each circle no other disc covers (Gauss-Legendre on
// each arc piece, exact to rounding for these trigonometric integrands).
PlanarProps disc_union_props(const std::vector<Point2>& c, const std::vector<double>& r);
// Whether the discs (spheres) overlap into one connected body (every pair linked by a chain of overlapping ones).
bool pebbles_connected(const std::vector<std::array<double, 3>>& c, const std::vector<double>& r, int dim);

// Seed 000 eq. 1-3: n vertices on the circle of radius `radius` about the origin, the first at a phase alpha uniform
// in (0, pi/2), the edges' angles theta_k = beta_k 2 pi / sum(beta), beta_k = 2 pi (1 + (2 b_k - 1) c) / n with b_k
// uniform on [0, 1] and |c| < 1 the angle irregularity. Random numbers are counter-based on (seed, index): the same
// polygon on every machine.
std::vector<Point2> random_convex_outline(int n, double c, double radius, std::uint64_t seed, long long index);

// The outline turned so that its least width lies along y, scaled to unit least width and, if unit_area > 0,
// stretched along x until its area is unit_area (seed 002 Table 1: a stone's area at size 1). Throws if the stretch
// would make the x extent the least width (unit_area below what width 1 allows).
std::vector<Point2> fit_outline(const std::vector<Point2>& v, double unit_area);

// The bubble pack (PFC's `bubblepack distance ratio`, Taghavi 2011): discs inside the outline, the first the largest
// inscribed disc of radius r_max; then, again and again, of the candidate centres (a grid of `resolution` points
// across the outline's least width) the one whose disc adds the most uncovered area, where a candidate's radius is
// min(its distance to the outline, r_max), must be at least ratio r_max, and its disc may meet no placed disc at a
// tangent angle above `distance` (degrees; the angle between the two circles' tangents where they cross: 0 touching,
// 180 coincident). The chosen centre is then moved away from the disc it overlaps most until the two meet at exactly
// `distance`. It stops when no candidate adds area or after max_pebbles.
struct BubblePack {
  std::vector<Point2> c;
  std::vector<double> r;
  double r_max = 0;
  double covered_fraction = 0;  // the discs' union (exact) over the outline's area
};
BubblePack bubble_pack(const std::vector<Point2>& outline, double distance_deg, double ratio, int resolution = 120, int max_pebbles = 64);
// The tangent angle (degrees) at which circles of radii a, b with centres s apart cross (0 touching, 180 coincident;
// -1 if they do not cross).
double tangent_angle_deg(double a, double b, double s);

// Symmetric 3x3 eigen-decomposition (Jacobi rotations): a = E diag(l) E^T, the columns of E the eigenvectors. a is
// overwritten.
void symmetric_eigen3(double a[3][3], double l[3], double E[3][3]);

struct ClumpTemplate {
  std::string name;
  std::string group;  // the scene's [[template]] name it belongs to (random_outline makes several)
  int dim = 2;
  std::vector<std::array<double, 3>> offset;  // unit size, principal frame, about the centre of mass
  std::vector<double> radius;                 // unit size
  double volume = 0;                          // the grain's solid at unit size: area (2D) or volume (3D)
  double pebble_volume = 0;                   // the sum of the pebbles' areas (volumes) at unit size
  std::array<double, 3> inertia{};            // principal moments per unit density at unit size (2D: [0] polar)
  double bounding_radius = 0;                 // max |offset| + radius
  double min_radius = 0, max_radius = 0;      // of the pebbles
  std::string mass_from = "pebbles";          // "outline" or "pebbles"
  std::vector<Point2> outline;                // unit size, template frame (2D; empty without one)
  double covered_fraction = 0;                // bubble pack: pebbles' union over the outline's area
  double aspect_ratio = 0;                    // largest over least caliper width
  // the grain's solid over the disc's (sphere's) of the same size d, the template's least width
  double ball_ratio() const { return volume * (dim == 2 ? 4.0 / 3.14159265358979323846 : 6.0 / 3.14159265358979323846); }
};

// Builds a template from pebbles (centres in any frame, any size) and, optionally, an outline that gives the mass
// properties: normalises to unit least width, centres on the centre of mass and turns to the principal frame.
// Throws std::runtime_error naming the problem (pebbles not one body, outline not simple, a pebble outside it).
ClumpTemplate make_template(const std::string& name, int dim, const std::vector<std::array<double, 3>>& centres, const std::vector<double>& radii,
                            const std::vector<Point2>& outline, bool mass_from_outline);
// Two overlapping discs (spheres): radii 1 and radius_ratio (<= 1), centres spacing (r1 + r2) apart, 0 < spacing < 1
// and the smaller not inside the larger.
ClumpTemplate two_disc_template(const std::string& name, int dim, double radius_ratio, double spacing);

}  // namespace rd
