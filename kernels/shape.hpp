// Rigid-body shape geometry shared by the device kernels (kernels/walls.hpp) and the host-side machine
// (core/roller.cpp: inertia, supports). Free of Kokkos so that core/ need not include it: when Kokkos is
// already included, the functions are marked for the device as well.
#pragma once
#include <cmath>

#ifdef KOKKOS_INLINE_FUNCTION
#define RD_HOST_DEVICE KOKKOS_INLINE_FUNCTION
#else
#define RD_HOST_DEVICE inline
#endif

namespace rd {

// Signed distance from (pu, pw) to a convex polygon (counter-clockwise; 1 vertex: a point, 2: a segment), with
// the outward unit normal at the nearest boundary point.
RD_HOST_DEVICE void convex_distance(const double* vt, int nv, double pu, double pw, double& d, double& nu, double& nw) {
  double best = 1e300, qu = vt[0], qw = vt[1], eu_n = 0.0, ew_n = 1.0;
  bool inside = nv >= 3;
  const int edges = nv >= 3 ? nv : (nv == 2 ? 1 : 0);
  if (edges == 0) {
    best = ::sqrt((pu - qu) * (pu - qu) + (pw - qw) * (pw - qw));
  }
  for (int k = 0; k < edges; ++k) {
    const double au = vt[2 * k], aw = vt[2 * k + 1];
    const int k1 = (k + 1) % nv;
    const double bu = vt[2 * k1], bw = vt[2 * k1 + 1];
    const double eu = bu - au, ew = bw - aw;
    const double len2 = eu * eu + ew * ew;
    double t = ((pu - au) * eu + (pw - aw) * ew) / len2;
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    const double cu = au + t * eu, cw = aw + t * ew;
    const double dd = ::sqrt((pu - cu) * (pu - cu) + (pw - cw) * (pw - cw));
    if (eu * (pw - aw) - ew * (pu - au) < 0.0) inside = false;  // right of a counter-clockwise edge
    if (dd < best) {
      best = dd;
      qu = cu;
      qw = cw;
      const double il = 1.0 / ::sqrt(len2);
      eu_n = ew * il;  // outward normal of a counter-clockwise edge
      ew_n = -eu * il;
    }
  }
  if (inside) {
    d = -best;
    nu = eu_n;
    nw = ew_n;
  } else {
    d = best;
    if (best > 0.0) {
      nu = (pu - qu) / best;
      nw = (pw - qw) / best;
    } else {
      nu = eu_n;
      nw = ew_n;
    }
  }
}

// The outline of a rounded convex body, a convex core (counter-clockwise; two vertices: a segment, one: a point)
// grown by rho, as a polygon: the core's sides moved out by rho and each corner's arc by points at most
// 2 pi / steps_per_turn apart, both ends included (one point where a corner does not turn). At most steps_per_turn
// + 2 nc points into out (pairs); the count. rho = 0: the core itself. The contact of a polygon with a module
// (kernels/polygon.hpp) and the drawing of the walls (core/run_output.cpp) take it, at 16 and 64 steps a turn.
RD_HOST_DEVICE int rounded_outline(const double* core, int nc, double rho, int steps_per_turn, double* out) {
  const double two_pi = 2.0 * 3.14159265358979323846, step = two_pi / steps_per_turn;
  if (!(rho > 0.0)) {
    for (int k = 0; k < 2 * nc; ++k) out[k] = core[k];
    return nc;
  }
  if (nc == 1) {  // a disc about the point
    for (int j = 0; j < steps_per_turn; ++j) {
      out[2 * j] = core[0] + rho * ::cos(step * j);
      out[2 * j + 1] = core[1] + rho * ::sin(step * j);
    }
    return steps_per_turn;
  }
  int m = 0;
  for (int k = 0; k < nc; ++k) {
    const int kp = (k + nc - 1) % nc, kn = (k + 1) % nc;
    // outward normals of the sides into and out of corner k (two vertices: both sides of the segment, each
    // corner's arc a half turn)
    double ix = core[2 * k + 1] - core[2 * kp + 1], iy = -(core[2 * k] - core[2 * kp]);
    double ox = core[2 * kn + 1] - core[2 * k + 1], oy = -(core[2 * kn] - core[2 * k]);
    const double li = ::sqrt(ix * ix + iy * iy), lo = ::sqrt(ox * ox + oy * oy);
    ix /= li, iy /= li, ox /= lo, oy /= lo;
    double turn = ::atan2(ix * oy - iy * ox, ix * ox + iy * oy);
    if (turn < 0.0) turn += two_pi;  // a segment's ends: exactly a half turn
    const double want = turn / step - 1e-9;  // steps: its ceiling (turn >= 0)
    int steps = want > 0.0 ? static_cast<int>(want) : 0;
    if (steps < want) ++steps;
    const double phi0 = ::atan2(iy, ix);
    for (int j = 0; j <= steps; ++j) {
      const double phi = steps > 0 ? phi0 + turn * j / steps : phi0;
      out[2 * m] = core[2 * k] + rho * ::cos(phi);
      out[2 * m + 1] = core[2 * k + 1] + rho * ::sin(phi);
      ++m;
    }
  }
  return m;
}

}  // namespace rd

namespace rd {

// Mass (kg) and moment of inertia about the centre (kg m^2) of a disc of thickness `thickness` (dim 2) or a
// sphere (dim 3) of radius r and density rho: the one definition the kernels and the time-step estimate share.
RD_HOST_DEVICE void ball_mass_inertia(int dim, double rho, double r, double thickness, double& m, double& inertia) {
  if (dim == 2) {
    m = rho * 3.14159265358979323846 * r * r * thickness;
    inertia = 0.5 * m * r * r;
  } else {
    m = rho * (4.0 / 3.0) * 3.14159265358979323846 * r * r * r;
    inertia = 0.4 * m * r * r;
  }
}

}  // namespace rd
