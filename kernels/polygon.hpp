// Contact geometry of rigid convex polygons in 2D (issue 16): pure functions over world-frame vertices
// (counter-clockwise), no views. pair_forces.hpp and wall_contacts.hpp call them; a scene without polygons never
// does.
//
// Two formulations, one per kind of partner:
// - flat against flat (polygon-polygon, polygon-plane, polygon-segment, polygon-module: segment_box and
//   rounded_outline give the last two as outlines): an overlap-area formulation after Feng, Han & Owen (2012,
//   CMAME 205-208: 79-99). The normal n is perpendicular to the chord AB joining the two points where the first
//   polygon's boundary enters and leaves the second shape; the depth fed to the normal law is the equivalent depth
//   delta = S / L (S the overlap area, L = |AB|), and the elastic force is the exact gradient of the law's energy
//   W(delta) (1/2 k_n delta^2 for the linear law) over the relative pose, so that what the report stores is the
//   work done: -W'(delta) grad(delta), grad(S / L) = grad(S) / L - (S / L^2) grad(L). grad(S) is L n under a
//   translation and -1/2 (|B|^2 - |A|^2) under a turn (the boundary inside the other shape, A to B, about the turn's
//   centre); it acts as W' n at a point on the line along n through the chord's middle (Geom::c). grad(L) moves A
//   and B along the partner's sides (slide()) and acts as the extra force and torque Geom::dl.
//   Face to face over a length L, S = L d: delta = d and F_n = k_n d, so the linear law's k_n (N/m) needs no
//   conversion. A corner pressed a depth p into a face has delta = p / 2 and W = k_n p^2 / 8, a force k_n p / 4.
//   A face contact tilted about its middle keeps S and L: it resists no tilt until a corner lifts (Feng et al.'s
//   model does the same); its rocking is damped by rocking_dashpot(), c_n L^2 / 12 times the relative turn rate,
//   the dashpot of an elastic foundation of c_n / L per unit length, without which a square sliding on a floor
//   rocks on without end.
// - round against polygon (a disc particle, a drum): the distance from the round shape's centre to the polygon,
//   depth r - d along the normal at the polygon's nearest point, contact point in the middle of the overlap, as a
//   disc meets a flat wall: the elastic force derives from the potential k_n (r - d)^2 / 2.
#pragma once
#include "kernels/engine.hpp"
#include "kernels/shape.hpp"
#include "kernels/vec.hpp"

namespace rd::poly {

struct Geom {
  double overlap;  // m, > 0 in contact (the equivalent depth for flat contacts, the depth for round ones)
  double n[2];     // unit normal, from the polygon (first shape) towards the partner
  double c[2];     // contact point, world (m)
  double length;   // the chord |AB| of a flat contact (m; 0 for round or deep ones): the rocking dashpot's
  // the elastic force's part from the chord's change of length (flat contacts; 0 otherwise): on the first shape a
  // force W' (dl[0], dl[1]) (N) and a torque W' dl[2] (N m) about its centre, W' the normal law's elastic force (N);
  // dl = (delta / L) dL/d(x, y, theta) of the first shape (dimensionless, dimensionless, m)
  double dl[3];
};

// World vertices out[2k], out[2k + 1] = x + R(angle) v_k of body-frame vertices v_k (about the centroid).
KOKKOS_INLINE_FUNCTION void world_vertices(const double* vb, int nv, double x, double y, double ca, double sa, double* out) {
  for (int k = 0; k < nv; ++k) {
    out[2 * k] = x + ca * vb[2 * k] - sa * vb[2 * k + 1];
    out[2 * k + 1] = y + sa * vb[2 * k] + ca * vb[2 * k + 1];
  }
}

// Area (m^2) and polar second moment about the origin (m^4) of a counter-clockwise polygon.
KOKKOS_INLINE_FUNCTION void area_moment(const double* v, int nv, double& area, double& polar) {
  area = 0.0;
  polar = 0.0;
  for (int k = 0; k < nv; ++k) {
    const int k1 = (k + 1) % nv;
    const double x0 = v[2 * k], y0 = v[2 * k + 1], x1 = v[2 * k1], y1 = v[2 * k1 + 1];
    const double cr = x0 * y1 - x1 * y0;
    area += 0.5 * cr;
    polar += cr * (x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1) / 12.0;
  }
}

// The part t in [t0, t1] of the segment a + t (b - a), t in [0, 1], inside the convex polygon q (Cyrus-Beck);
// false when none of it is. e0, e1: the edges of q it enters and leaves through (-1 where an end is inside q).
KOKKOS_INLINE_FUNCTION bool clip_segment(const double* q, int nq, double ax, double ay, double bx, double by, double& t0, double& t1, int& e0,
                                         int& e1) {
  t0 = 0.0;
  t1 = 1.0;
  e0 = e1 = -1;
  const double dx = bx - ax, dy = by - ay;
  for (int k = 0; k < nq; ++k) {
    const int k1 = (k + 1) % nq;
    const double mx = q[2 * k1 + 1] - q[2 * k + 1], my = -(q[2 * k1] - q[2 * k]);  // outward (unnormalised)
    const double num = (ax - q[2 * k]) * mx + (ay - q[2 * k + 1]) * my, den = dx * mx + dy * my;
    // parallel to the edge (to rounding: a side of one square along a side of a square beside it): inside when on
    // or inside its line, so that both polygons count the shared piece and pair() cancels it
    const double tol = 1e-9 * (compat::fabs(mx) + compat::fabs(my)) * (compat::fabs(dx) + compat::fabs(dy));
    if (compat::fabs(den) <= tol) {
      if (num > tol) return false;
      continue;
    }
    const double t = -num / den;
    if (den > 0.0 && t < t1) {  // leaving through this edge
      t1 = t;
      e1 = k;
    }
    if (den < 0.0 && t > t0) {  // entering
      t0 = t;
      e0 = k;
    }
    if (t1 <= t0) return false;
  }
  return true;
}

// Area of the convex polygon p clipped by the half-plane (x - o) . m <= 0 (Sutherland-Hodgman, one plane), with the
// points where p's counter-clockwise boundary enters (a, on p's edge ea) and leaves (b, on edge eb) the half-plane.
// Returns the clipped vertex count into out (at most nv + 1); entered: whether a and b were found.
KOKKOS_INLINE_FUNCTION int clip_halfplane(const double* p, int nv, double ox, double oy, double mx, double my, double* out, double* a, double* b,
                                          int& ea, int& eb, bool& entered) {
  int m = 0;
  ea = eb = -1;
  bool got_a = false, got_b = false;
  for (int k = 0; k < nv; ++k) {
    const int k1 = (k + 1) % nv;
    const double s0 = (p[2 * k] - ox) * mx + (p[2 * k + 1] - oy) * my, s1 = (p[2 * k1] - ox) * mx + (p[2 * k1 + 1] - oy) * my;
    if (s0 <= 0.0) {
      out[2 * m] = p[2 * k];
      out[2 * m + 1] = p[2 * k + 1];
      ++m;
    }
    if ((s0 <= 0.0) != (s1 <= 0.0)) {
      const double t = s0 / (s0 - s1);
      const double x = p[2 * k] + t * (p[2 * k1] - p[2 * k]), y = p[2 * k + 1] + t * (p[2 * k1 + 1] - p[2 * k + 1]);
      out[2 * m] = x;
      out[2 * m + 1] = y;
      ++m;
      double* to = s0 > 0.0 ? a : b;  // from outside to inside: the boundary enters
      to[0] = x;
      to[1] = y;
      (s0 > 0.0 ? got_a : got_b) = true;
      (s0 > 0.0 ? ea : eb) = k;
    }
  }
  entered = got_a && got_b;
  return m;
}

// Area (m^2) and centroid of a counter-clockwise polygon (its vertex mean when the area vanishes).
KOKKOS_INLINE_FUNCTION double area_centroid(const double* v, int nv, double& cx, double& cy) {
  double s = 0.0, sx = 0.0, sy = 0.0, mx = 0.0, my = 0.0;
  for (int k = 0; k < nv; ++k) {
    const int k1 = (k + 1) % nv;
    const double cr = v[2 * k] * v[2 * k1 + 1] - v[2 * k1] * v[2 * k + 1];
    s += cr;
    sx += (v[2 * k] + v[2 * k1]) * cr;
    sy += (v[2 * k + 1] + v[2 * k1 + 1]) * cr;
    mx += v[2 * k] / nv;
    my += v[2 * k + 1] / nv;
  }
  if (s > 0.0) {
    cx = sx / (3.0 * s);
    cy = sy / (3.0 * s);
  } else {
    cx = mx;
    cy = my;
  }
  return 0.5 * s;
}

// Overlaps below this fraction of the first polygon's squared circumradius are rounding (two triangles of a grain
// along their shared side: S ~ 1e-16 R^2 with a chord of the same noise) and no contact: their depth, below
// 1e-12 R^2 / L, would carry nothing, but the chord's noise would turn the force at random.
constexpr double kMinOverlapArea = 1e-12;
// (pair() is given it: Particles::radius; plane() computes it)
KOKKOS_INLINE_FUNCTION double circumradius2(const double* p, int np) {
  double r2 = 0.0;
  for (int k = 0; k < np; ++k) {
    const double d2 = p[2 * k] * p[2 * k] + p[2 * k + 1] * p[2 * k + 1];
    if (d2 > r2) r2 = d2;
  }
  return r2;
}

// How the point X where a fixed line (direction u) crosses a line of the first shape (normal m) slides along u per
// unit of the shape's motion, x, y and a turn about the origin: dX = u (V(X) . m) / (u . m), V the shape's velocity
// at X. Its part along the chord c, sign dX . c, is linear in c: adds the coefficients of c_x to cx_part and of c_y
// to cy_part (so that the chord need not be known yet: dl = c_x cx_part + c_y cy_part).
KOKKOS_INLINE_FUNCTION void slide(double ux, double uy, double mx, double my, double X, double Y, double sign, double* cx_part, double* cy_part) {
  const double um = ux * mx + uy * my;
  if (!(compat::fabs(um) > 1e-9 * compat::sqrt((ux * ux + uy * uy) * (mx * mx + my * my)))) return;  // parallel (as clip_segment's)
  const double w[3] = {mx, my, X * my - Y * mx};
  for (int k = 0; k < 3; ++k) {
    cx_part[k] += sign * ux / um * w[k];
    cy_part[k] += sign * uy / um * w[k];
  }
}

// A flat contact's chord v (the first shape's boundary inside the second, exit less entry), its area S, centroid c,
// dS/dtheta (turning the first shape about the origin) and dv . v / |v| per unit of motion (dl, to be scaled):
// the normal, the equivalent depth, the point and Geom::dl. False when the chord vanishes.
KOKKOS_INLINE_FUNCTION bool flat_contact(double vx, double vy, double s, double ds_dtheta, double* dl, Geom& g) {
  const double len = compat::sqrt(vx * vx + vy * vy);
  if (!(len > 1e-9 * compat::sqrt(s))) return false;
  g.n[0] = vy / len;  // the chord turned clockwise: out of the first shape (counter-clockwise)
  g.n[1] = -vx / len;
  g.overlap = s / len;
  g.length = len;
  // W' n acts on the line along n where its moment about the origin, -W' (c x n), is -W' dS/dtheta / L: the
  // point on it nearest the overlap's centroid
  const double shift = (g.c[0] * g.n[1] - g.c[1] * g.n[0]) - ds_dtheta / len;
  g.c[0] -= shift * g.n[1];
  g.c[1] += shift * g.n[0];
  const double f = g.overlap / (len * len);  // (delta / L) (dL = dv . v / L)
  for (int k = 0; k < 3; ++k) g.dl[k] = f * dl[k];
  return true;
}

// Polygon p (np vertices) against polygon q (nq): false when they do not overlap. Coordinates are best given
// relative to p's centre: Geom::dl's turn is about the origin. p_r2: p's squared circumradius (the scale of
// kMinOverlapArea). When p's boundary enters q more than once (deep overlaps only) the chords' vectors are summed.
// MaxQ: the most vertices q may have (a wall's outline has more than a particle's).
template <int MaxQ = kMaxPolygonVertices>
KOKKOS_INLINE_FUNCTION bool pair(const double* p, int np, const double* q, int nq, double p_r2, Geom& g) {
  // the overlap: p clipped by each edge of q (each clip adds at most one vertex)
  double buf[2][2 * (kMaxPolygonVertices + MaxQ)];
  int m = np;
  for (int k = 0; k < 2 * np; ++k) buf[0][k] = p[k];
  int cur = 0;
  for (int e = 0; e < nq && m > 0; ++e) {
    const int e1 = (e + 1) % nq;
    const double mx = q[2 * e1 + 1] - q[2 * e + 1], my = -(q[2 * e1] - q[2 * e]);
    double a[2], b[2];
    int ea, eb;
    bool entered;
    m = clip_halfplane(buf[cur], m, q[2 * e], q[2 * e + 1], mx, my, buf[1 - cur], a, b, ea, eb, entered);
    cur = 1 - cur;
  }
  if (m < 3) return false;
  const double s = area_centroid(buf[cur], m, g.c[0], g.c[1]);
  if (!(s > kMinOverlapArea * p_r2)) return false;
  for (int k = 0; k < 3; ++k) g.dl[k] = 0.0;
  // The chord AB: p's boundary inside q runs from A to B, q's inside p from B to A, so the sums of their pieces'
  // vectors are B - A and A - B (each run telescopes). Their half difference treats both alike: a piece of a side
  // that lies along a side of the other counts in both sums and cancels, where one sum alone would tilt the
  // chord by depth / length. dS/dtheta likewise: -1/2 (|B|^2 - |A|^2) from p's pieces, +1/2 from q's.
  // dL, from p's pieces alone (the crossings are the same points seen from q's): the crossings on p's sides slide
  // along q's (which stay), an exit adding and an entry subtracting, along the chord (slide()).
  double vx = 0.0, vy = 0.0, ds_dtheta = 0.0;
  double dl_cx[3] = {0.0, 0.0, 0.0}, dl_cy[3] = {0.0, 0.0, 0.0};
  for (int side = 0; side < 2; ++side) {
    const double* a = side == 0 ? p : q;
    const double* b = side == 0 ? q : p;
    const int na = side == 0 ? np : nq, nb = side == 0 ? nq : np;
    const double sign = side == 0 ? 0.5 : -0.5;
    for (int k = 0; k < na; ++k) {
      const int k1 = (k + 1) % na;
      double t0, t1;
      int e0, e1;
      if (!clip_segment(b, nb, a[2 * k], a[2 * k + 1], a[2 * k1], a[2 * k1 + 1], t0, t1, e0, e1)) continue;
      const double dx = a[2 * k1] - a[2 * k], dy = a[2 * k1 + 1] - a[2 * k + 1];
      vx += sign * (t1 - t0) * dx;
      vy += sign * (t1 - t0) * dy;
      const double x0 = a[2 * k] + t0 * dx, y0 = a[2 * k + 1] + t0 * dy, x1 = a[2 * k] + t1 * dx, y1 = a[2 * k + 1] + t1 * dy;
      ds_dtheta -= 0.5 * sign * (x1 * x1 + y1 * y1 - x0 * x0 - y0 * y0);
      if (side != 0) continue;
      if (e1 >= 0) {  // the exit, through q's side e1
        const int f1 = (e1 + 1) % nq;
        slide(q[2 * f1] - q[2 * e1], q[2 * f1 + 1] - q[2 * e1 + 1], dy, -dx, x1, y1, 1.0, dl_cx, dl_cy);
      }
      if (e0 >= 0) {  // the entry
        const int f0 = (e0 + 1) % nq;
        slide(q[2 * f0] - q[2 * e0], q[2 * f0 + 1] - q[2 * e0 + 1], dy, -dx, x0, y0, -1.0, dl_cx, dl_cy);
      }
    }
  }
  double dl[3];
  for (int k = 0; k < 3; ++k) dl[k] = vx * dl_cx[k] + vy * dl_cy[k];
  if (flat_contact(vx, vy, s, ds_dtheta, dl, g)) return true;
  // one holds the other whole (no chord; deep overlaps only): along the line of the centroids, depth sqrt(S)
  double px, py, qx, qy;
  area_centroid(p, np, px, py);
  area_centroid(q, nq, qx, qy);
  const double dx = qx - px, dy = qy - py, l = compat::sqrt(dx * dx + dy * dy);
  g.n[0] = l > 0.0 ? dx / l : 1.0;
  g.n[1] = l > 0.0 ? dy / l : 0.0;
  g.overlap = compat::sqrt(s);
  g.length = 0.0;
  for (int k = 0; k < 3; ++k) g.dl[k] = 0.0;
  return true;
}

// Polygon p against the half-plane (x - o) . m < 0 of a plane wall (m its unit normal, pointing into the domain):
// the chord lies on the plane, so the normal is -m. Coordinates about p's centre, as for pair().
KOKKOS_INLINE_FUNCTION bool plane(const double* p, int np, double ox, double oy, double mx, double my, Geom& g) {
  double out[2 * kMaxPolygonVertices + 2], a[2], b[2];
  int ea, eb;
  bool entered;
  const int m = clip_halfplane(p, np, ox, oy, mx, my, out, a, b, ea, eb, entered);
  if (m < 3) return false;
  const double s = area_centroid(out, m, g.c[0], g.c[1]);
  if (!(s > kMinOverlapArea * circumradius2(p, np))) return false;
  for (int k = 0; k < 3; ++k) g.dl[k] = 0.0;
  if (entered) {
    // the chord from a to b along the plane; a and b slide along it as p's sides move
    const double vx = b[0] - a[0], vy = b[1] - a[1];
    double dl_cx[3] = {0.0, 0.0, 0.0}, dl_cy[3] = {0.0, 0.0, 0.0}, dl[3];
    const int fa = (ea + 1) % np, fb = (eb + 1) % np;
    slide(my, -mx, p[2 * fb + 1] - p[2 * eb + 1], -(p[2 * fb] - p[2 * eb]), b[0], b[1], 1.0, dl_cx, dl_cy);
    slide(my, -mx, p[2 * fa + 1] - p[2 * ea + 1], -(p[2 * fa] - p[2 * ea]), a[0], a[1], -1.0, dl_cx, dl_cy);
    for (int k = 0; k < 3; ++k) dl[k] = vx * dl_cx[k] + vy * dl_cy[k];
    const double ds_dtheta = -0.5 * (b[0] * b[0] + b[1] * b[1] - a[0] * a[0] - a[1] * a[1]);
    if (!flat_contact(vx, vy, s, ds_dtheta, dl, g)) return false;
    g.n[0] = -mx;  // (the chord's normal to rounding)
    g.n[1] = -my;
    return true;
  }
  // all of it beyond the plane: the depth of its deepest vertex
  g.overlap = 0.0;
  g.length = 0.0;
  for (int k = 0; k < np; ++k) {
    const double dk = -((p[2 * k] - ox) * mx + (p[2 * k + 1] - oy) * my);
    if (dk > g.overlap) g.overlap = dk;
  }
  g.n[0] = -mx;
  g.n[1] = -my;
  return true;
}

// Polygon p against a disc of radius r centred at (cx, cy) (a disc particle, a drum): normal from p's nearest
// boundary point towards the centre (p's outward normal there when the centre is inside p).
KOKKOS_INLINE_FUNCTION bool round(const double* p, int np, double cx, double cy, double r, Geom& g) {
  double d, nx, ny;
  convex_distance(p, np, cx, cy, d, nx, ny);
  const double overlap = r - d;
  if (!(overlap > 0.0)) return false;
  g.overlap = overlap;
  g.length = 0.0;
  for (int k = 0; k < 3; ++k) g.dl[k] = 0.0;
  g.n[0] = nx;
  g.n[1] = ny;
  // the middle of the overlap: from the nearest point q = centre - d n, half the overlap into p
  g.c[0] = cx - (d + 0.5 * overlap) * nx;
  g.c[1] = cy - (d + 0.5 * overlap) * ny;
  return true;
}

// The walls a polygon meets with the flat formulation, as convex outlines for pair() (coordinates about the
// polygon's centre, counter-clockwise):
// - a segment wall (two-sided for discs) as the rectangle of depth `depth` behind it, on the side away from the
//   polygon's centre: its ends are the corners a thin plate has, and a polygon that slides off an end loses the
//   contact continuously. depth: twice the polygon's circumradius, which no overlap of a polygon whose centre is
//   in front can reach. (A polygon whose centre crosses the segment's line, possible only beyond an end or at an
//   overlap of half its size, meets the other side's rectangle.)
KOKKOS_INLINE_FUNCTION void segment_box(double ax, double ay, double bx, double by, double depth, double* out) {
  const double ux = bx - ax, uy = by - ay, l = compat::sqrt(ux * ux + uy * uy);
  double mx = -uy / l, my = ux / l;         // a unit normal of the segment
  if (-ax * mx - ay * my < 0.0) mx = -mx, my = -my;  // towards the polygon's centre (the origin)
  const double box[8] = {ax, ay, bx, by, bx - depth * mx, by - depth * my, ax - depth * mx, ay - depth * my};
  // a, b, then behind: counter-clockwise when the centre is on the right of a -> b, which m points to
  const bool ccw = ux * my - uy * mx < 0.0;
  for (int k = 0; k < 4; ++k) {
    const int j = ccw ? k : 3 - k;
    out[2 * k] = box[2 * j];
    out[2 * k + 1] = box[2 * j + 1];
  }
}

// - a rounded convex body (seed 004's module: a convex core polygon grown by a rounding radius rho) as a polygon:
//   kernels/shape.hpp's rounded_outline at kRoundedSteps steps a turn, points at most pi/8 apart along each corner's
//   arc (the chord of an arc step lies within rho (1 - cos(pi/16)) = 0.019 rho of it). A drum (one core vertex) is
//   met by round() instead.
constexpr int kRoundedSteps = 16;
constexpr int kMaxRoundedVertices = kRoundedSteps + 2 * kMaxBodyVertices;

// Particle i's shape against particle j's, each a polygon (n > 0 vertices v in its body frame, turned by angle a)
// or a disc, r their circumradius or radius, j's centre at (dx, dy) from i's: the contact geometry about i's
// centre, its normal from i to j; false when they do not touch. (pair_forces.hpp and measure.hpp's one reading.)
KOKKOS_INLINE_FUNCTION bool shapes(const double* vi, int ni, double ai, double ri, const double* vj, int nj, double aj, double rj, double dx, double dy,
                                   Geom& g) {
  double pi_[2 * kMaxPolygonVertices], pj_[2 * kMaxPolygonVertices];
  if (ni > 0) world_vertices(vi, ni, 0.0, 0.0, compat::cos(ai), compat::sin(ai), pi_);
  if (nj > 0) world_vertices(vj, nj, dx, dy, compat::cos(aj), compat::sin(aj), pj_);
  if (ni > 0 && nj > 0) return pair(pi_, ni, pj_, nj, ri * ri, g);
  if (ni > 0) return round(pi_, ni, dx, dy, rj, g);
  const bool touch = round(pj_, nj, 0.0, 0.0, ri, g);
  g.n[0] = -g.n[0];  // (round's is from j to i)
  g.n[1] = -g.n[1];
  return touch;
}

// The elastic force's normal part over the law's W': 1 - dl . n (1 face to face, 1/2 for a corner in a face). The
// Coulomb limit is mu times the normal force, and the law takes W' for it: the callers scale mu by this.
KOKKOS_INLINE_FUNCTION double normal_share(const Geom& g) {
  const double s = 1.0 - (g.dl[0] * g.n[0] + g.dl[1] * g.n[1]);
  return s > 0.0 ? s : 0.0;
}

// The rocking dashpot of a flat contact: c_n L^2 / 12 (N m s), c_n the normal dashpot's coefficient (N s/m) and L
// the chord (Geom::length). Its moment on the first shape is this times the partner's turn rate less its own.
KOKKOS_INLINE_FUNCTION double rocking_dashpot(double c_n, double length) { return c_n * length * length / 12.0; }

}  // namespace rd::poly
