// Breakable grains (issue 16 items 2 and 5): a convex outline meshed into rigid triangles, the bonds of their
// shared edges (kernels/contact/parallel_bond.hpp), the fragments a broken grain leaves, and Marsal's breakage ratio.
#pragma once
#include <array>
#include <vector>

#include "core/clump.hpp"
#include "kernels/engine.hpp"

namespace rd {

// The mesh rule: an inner ring at `inner` (0 < inner < 1) times each vertex's offset from the centroid; each
// quadrilateral between the outline and the ring split along its shorter diagonal, the ring fanned from the
// centroid. An outline of n vertices gives 3 n triangles (12-24 for n = 4-8) and 4 n shared edges.
struct GrainMesh {
  std::vector<std::array<Point2, 3>> triangles;  // counter-clockwise
  struct Shared {
    int a, b;    // the two triangles, a < b
    Point2 p, q; // the edge's ends
  };
  std::vector<Shared> shared;
  double min_angle_deg = 0;  // the smallest corner of any triangle
};
GrainMesh mesh_grain(const std::vector<Point2>& outline, double inner = 0.5);

// Appends the mesh's triangles as polygon particles of `material` at rest, placed by `offset` (m), and one bond per
// shared edge: half-width R_b half the edge, stiffness per area k / (2 R_b) (seed 000 Table 6: k = 1e9 N/m, normal
// and shear), the strengths and beta_m of `proto`. The particles' and bonds' ids continue the input's.
void append_bonded_grain(ParticleInput& in, const GrainMesh& m, const Point2& offset, int material, double k_normal, double k_shear,
                         const BondSpec& proto);

// The fragments: for each of the n particles, the smallest id of the group its intact bonds link it to.
std::vector<long long> fragment_of(long long n, const BondSnapshot& bonds);

// A fragment of polygon particles (the grains as meshed, or what their intact bonds still hold together): its triangle
// count, area (m^2), mass (kg, area x density x thickness as the engine has it), smallest width (the least caliper
// width of its vertices' convex hull, m: the opening of the square sieve it passes) and equal-area diameter
// sqrt(4 A / pi) (m). One triangle is the smallest fragment there is.
struct FragmentSize {
  long long root = 0;  // its smallest particle id
  int triangles = 0;
  double area = 0, mass = 0, feret_min = 0, d_area = 0;
};
// The fragments of snapshot s's polygon particles (id order; discs are left out) under bonds b; as_meshed: every
// bond counted intact, so the fragments are the grains as they were made.
std::vector<FragmentSize> fragment_sizes(const HostSnapshot& s, const BondSnapshot& b, bool as_meshed = false);

// The sieve set for seed 000's B_g, which the seed does not give (issue 16): 800, 400, 200, 100, 60, 40, 20, 10 and
// 5 mm, and the pan.
inline const std::vector<double> kRockfillSieves = {0.8, 0.4, 0.2, 0.1, 0.06, 0.04, 0.02, 0.01, 0.005};

// Marsal's breakage ratio B_g (%): the sum over sieve intervals of max(0, W_before - W_after), W the percentage of the
// total mass retained in the interval (not cumulative). `sieves` (m) in descending order; the intervals are above the
// first sieve, between consecutive sieves, and the pan below the last. Each sample: sizes (m) and masses (kg).
double marsal_breakage(const std::vector<double>& sieves, const std::vector<double>& size_before, const std::vector<double>& mass_before,
                       const std::vector<double>& size_after, const std::vector<double>& mass_after);

}  // namespace rd
