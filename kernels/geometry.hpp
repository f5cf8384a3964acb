// Exact overlap of a particle with a circular (2D) or spherical (3D) measurement region: the lens between
// two circles or two spheres. Used for porosity (solid fraction) inside measurement circles and spheres.
#pragma once
#include "backends/compat.hpp"

namespace rd::geom {

// Area of the intersection of circles of radii a, b whose centres are d apart.
KOKKOS_INLINE_FUNCTION double circle_lens_area(double a, double b, double d) {
  constexpr double pi = 3.14159265358979323846;
  if (d >= a + b) return 0.0;
  const double m = a < b ? a : b;
  if (d <= compat::fabs(a - b)) return pi * m * m;
  const double ca = (d * d + a * a - b * b) / (2.0 * d * a);
  const double cb = (d * d + b * b - a * a) / (2.0 * d * b);
  const double k = (-d + a + b) * (d + a - b) * (d - a + b) * (d + a + b);
  return a * a * compat::acos(ca) + b * b * compat::acos(cb) - 0.5 * compat::sqrt(k > 0.0 ? k : 0.0);
}

// Volume of the intersection of spheres of radii a, b whose centres are d apart.
KOKKOS_INLINE_FUNCTION double sphere_lens_volume(double a, double b, double d) {
  constexpr double pi = 3.14159265358979323846;
  if (d >= a + b) return 0.0;
  const double m = a < b ? a : b;
  if (d <= compat::fabs(a - b)) return 4.0 / 3.0 * pi * m * m * m;
  const double s = a + b - d;
  return pi * s * s * (d * d + 2.0 * d * (a + b) - 3.0 * (a - b) * (a - b)) / (12.0 * d);
}

// Area of a disc of radius r below the line at height h above its centre (h clamped to [-r, r]).
KOKKOS_INLINE_FUNCTION double disc_area_below(double r, double h) {
  constexpr double pi = 3.14159265358979323846;
  if (h <= -r) return 0.0;
  if (h >= r) return pi * r * r;
  return r * r * (pi - compat::acos(h / r)) + h * compat::sqrt(r * r - h * h);
}

// Volume of a sphere of radius r below the plane at height h above its centre: a cap of height r + h.
KOKKOS_INLINE_FUNCTION double sphere_volume_below(double r, double h) {
  constexpr double pi = 3.14159265358979323846;
  if (h <= -r) return 0.0;
  if (h >= r) return 4.0 / 3.0 * pi * r * r * r;
  return pi * (r + h) * (r + h) * (2.0 * r - h) / 3.0;
}

}  // namespace rd::geom
