// Contact geometry of rigid convex polygons in 2D (issue 16): pure functions over world-frame vertices
// (counter-clockwise), no views. pair_forces.hpp and wall_contacts.hpp call them; a scene without polygons never
// does.
//
// Two formulations, one per kind of partner:
// - flat against flat (polygon-polygon, polygon-plane): the overlap-area formulation of Feng, Han & Owen (2012,
//   CMAME 205-208: 79-99) for the normal and the depth: the normal is perpendicular to the chord AB joining the two
//   points where the first polygon's boundary enters and leaves the second shape, and the depth fed to the linear
//   law is the equivalent depth delta = S / |AB| (S the overlap area). For a face-to-face contact of depth d over a
//   length L, S = L d and |AB| = L, so delta = d and F_n = k_n d exactly: the linear law's k_n (N/m) needs no
//   conversion. A corner pressed into a face has delta = half its penetration. The contact point is the overlap's
//   centroid: a face contact tilted by theta then carries the moment
//   k_n theta L^2 / 12 of an elastic foundation of k_n / L per unit length (at the chord's midpoint, Feng et al.'s
//   choice, a face contact resists no tilt until a corner lifts). The force is not derived from a potential: an
//   elastic impact returns its energy to 0.25 % (tests/test_polygons.cpp), but the reported 1/2 k_n delta^2 is the
//   work done only face-to-face, and crushing a meshed grain makes energy (docs/architecture.md, "Energy").
//   The normal dashpot acts at that point too, so it does not see a face contact's rocking (a turn about the
//   point): rocking_dashpot() adds the moment c_n L^2 / 12 times the relative turn rate, the foundation's dashpot
//   of c_n / L per unit length, without which a square sliding on a floor rocks on without end.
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
// false when none of it is.
KOKKOS_INLINE_FUNCTION bool clip_segment(const double* q, int nq, double ax, double ay, double bx, double by, double& t0, double& t1) {
  t0 = 0.0;
  t1 = 1.0;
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
    if (den > 0.0 && t < t1) t1 = t;  // leaving through this edge
    if (den < 0.0 && t > t0) t0 = t;  // entering
    if (t1 <= t0) return false;
  }
  return true;
}

// Area of the convex polygon p clipped by the half-plane (x - o) . m <= 0 (Sutherland-Hodgman, one plane), with the
// points where p's counter-clockwise boundary enters (a) and leaves (b) the half-plane. Returns the clipped vertex
// count into out (at most nv + 1); entered: whether a and b were found.
KOKKOS_INLINE_FUNCTION int clip_halfplane(const double* p, int nv, double ox, double oy, double mx, double my, double* out, double* a, double* b,
                                          bool& entered) {
  int m = 0;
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

// Polygon p (np vertices) against polygon q (nq): false when they do not overlap. Coordinates are best given
// relative to a point near both (the callers pass them about p's centre). When p's boundary enters q more than
// once (deep overlaps only) the chords' vectors are summed.
KOKKOS_INLINE_FUNCTION bool pair(const double* p, int np, const double* q, int nq, Geom& g) {
  // the overlap: p clipped by each edge of q
  double buf[2][4 * kMaxPolygonVertices];
  int m = np;
  for (int k = 0; k < 2 * np; ++k) buf[0][k] = p[k];
  int cur = 0;
  for (int e = 0; e < nq && m > 0; ++e) {
    const int e1 = (e + 1) % nq;
    const double mx = q[2 * e1 + 1] - q[2 * e + 1], my = -(q[2 * e1] - q[2 * e]);
    double a[2], b[2];
    bool entered;
    m = clip_halfplane(buf[cur], m, q[2 * e], q[2 * e + 1], mx, my, buf[1 - cur], a, b, entered);
    cur = 1 - cur;
  }
  if (m < 3) return false;
  const double s = area_centroid(buf[cur], m, g.c[0], g.c[1]);
  if (!(s > 0.0)) return false;
  // The chord AB: p's boundary inside q runs from A to B, q's inside p from B to A, so the sums of their pieces'
  // vectors are B - A and A - B (each run telescopes). Their half difference treats both alike: a piece of a side
  // that lies along a side of the other counts in both sums and cancels, where one sum alone would tilt the
  // chord by depth / length.
  double vx = 0.0, vy = 0.0;
  for (int side = 0; side < 2; ++side) {
    const double* a = side == 0 ? p : q;
    const double* b = side == 0 ? q : p;
    const int na = side == 0 ? np : nq, nb = side == 0 ? nq : np;
    const double sign = side == 0 ? 0.5 : -0.5;
    for (int k = 0; k < na; ++k) {
      const int k1 = (k + 1) % na;
      double t0, t1;
      if (!clip_segment(b, nb, a[2 * k], a[2 * k + 1], a[2 * k1], a[2 * k1 + 1], t0, t1)) continue;
      vx += sign * (t1 - t0) * (a[2 * k1] - a[2 * k]);
      vy += sign * (t1 - t0) * (a[2 * k1 + 1] - a[2 * k + 1]);
    }
  }
  const double len = compat::sqrt(vx * vx + vy * vy);
  // one holds the other whole (no chord; deep overlaps only): along the line of the centroids, depth sqrt(S)
  double px, py, qx, qy;
  const double size = compat::sqrt(s);
  if (!(len > 1e-9 * size)) {
    area_centroid(p, np, px, py);
    area_centroid(q, nq, qx, qy);
    const double dx = qx - px, dy = qy - py, l = compat::sqrt(dx * dx + dy * dy);
    g.n[0] = l > 0.0 ? dx / l : 1.0;
    g.n[1] = l > 0.0 ? dy / l : 0.0;
    g.overlap = size;
    g.length = 0.0;
    return true;
  }
  g.n[0] = vy / len;  // the chord turned clockwise: out of p (counter-clockwise)
  g.n[1] = -vx / len;
  g.overlap = s / len;
  g.length = len;
  return true;
}

// Polygon p against the half-plane (x - o) . m < 0 of a plane wall (m its unit normal, pointing into the domain):
// the chord lies on the plane, so the normal is -m.
KOKKOS_INLINE_FUNCTION bool plane(const double* p, int np, double ox, double oy, double mx, double my, Geom& g) {
  double out[2 * kMaxPolygonVertices + 2], a[2], b[2];
  bool entered;
  const int m = clip_halfplane(p, np, ox, oy, mx, my, out, a, b, entered);
  if (m < 3) return false;
  const double s = area_centroid(out, m, g.c[0], g.c[1]);
  if (!(s > 0.0)) return false;
  if (entered) {
    const double len = compat::sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]));
    if (!(len > 0.0)) return false;
    g.overlap = s / len;
    g.length = len;
  } else {  // all of it beyond the plane: the depth of its deepest vertex
    g.overlap = 0.0;
    g.length = 0.0;
    for (int k = 0; k < np; ++k) {
      const double dk = -((p[2 * k] - ox) * mx + (p[2 * k + 1] - oy) * my);
      if (dk > g.overlap) g.overlap = dk;
    }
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
  g.n[0] = nx;
  g.n[1] = ny;
  // the middle of the overlap: from the nearest point q = centre - d n, half the overlap into p
  g.c[0] = cx - (d + 0.5 * overlap) * nx;
  g.c[1] = cy - (d + 0.5 * overlap) * ny;
  return true;
}

// The rocking dashpot of a flat contact: c_n L^2 / 12 (N m s), c_n the normal dashpot's coefficient (N s/m) and L
// the chord (Geom::length). Its moment on the first shape is this times the partner's turn rate less its own.
KOKKOS_INLINE_FUNCTION double rocking_dashpot(double c_n, double length) { return c_n * length * length / 12.0; }

}  // namespace rd::poly
