// Wall geometry on the device: the nearest point of a wall to a particle centre, for every wall type of
// WallSpec. Rigid bodies (drum, polygon) share one signed-distance function: a convex core polygon (one vertex
// for a drum) grown by a rounding radius, extruded along y in 3D with flat ends. The extrusion's distance
// sqrt(max(d_plane, 0)^2 + max(d_y, 0)^2) outside and max(d_plane, d_y) inside is exact, so a particle at an end
// edge of a drum or module meets the rounded edge where it really is.
#pragma once
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "kernels/engine.hpp"
#include "kernels/vec.hpp"
// after vec.hpp: shape.hpp then sees Kokkos and marks its functions for the device
#include "kernels/shape.hpp"

namespace rd {

struct WallDev {
  int type;
  int material;
  double p[3], n[3], p2[3], vel[3], omega[3];
  double radius, half_width;  // drum radius / rounding radius; 3D half-width
  int nvert;                  // rigid body core vertices (drum: one, at the centre)
  double vert[2 * kMaxBodyVertices];
  double angle, cos_a, sin_a;  // orientation at t_ref
  double bound;                // rigid body: radius of a sphere about the centre that holds it
  double t_ref;                // time at which p, p2, angle were set
};

// The device form of a wall (host side, at set-up).
inline WallDev make_wall_dev(const WallSpec& s, int dim) {
  WallDev d{};
  d.type = static_cast<int>(s.type);
  d.material = s.material;
  for (int c = 0; c < 3; ++c) {
    d.p[c] = s.point[c];
    d.n[c] = s.normal[c];
    d.p2[c] = s.point2[c];
    d.vel[c] = s.velocity[c];
    d.omega[c] = s.omega[c];
  }
  d.radius = s.radius;
  d.half_width = s.half_width;
  const bool drum = s.type == WallSpec::Type::drum;
  if (s.type == WallSpec::Type::polygon && (s.nvert < 1 || s.nvert > kMaxBodyVertices))
    throw std::runtime_error("engine: a polygon wall needs 1 to 8 vertices");
  d.nvert = drum ? 1 : s.nvert;
  for (int k = 0; k < 2 * kMaxBodyVertices; ++k) d.vert[k] = drum ? 0.0 : s.vert[k];
  d.angle = s.angle;
  d.cos_a = std::cos(s.angle);
  d.sin_a = std::sin(s.angle);
  d.t_ref = 0.0;
  double reach = 0.0;
  for (int k = 0; k < d.nvert; ++k) reach = std::max(reach, std::hypot(d.vert[2 * k], d.vert[2 * k + 1]));
  reach += d.radius;
  d.bound = dim == 3 ? std::hypot(reach, d.half_width) : reach;
  return d;
}

// A driven wall's pose from time `now` on: centre (or reference point), velocity and angular velocity, 3
// components each, and angle (IEngine::set_wall_state, and the machine's step on the device).
KOKKOS_INLINE_FUNCTION void pose_wall(WallDev& d, const double* pos, const double* vel, const double* om, double angle, double now) {
  for (int c = 0; c < 3; ++c) {
    d.p[c] = pos[c];
    d.vel[c] = vel[c];
    d.omega[c] = om[c];
  }
  d.angle = angle;
  d.cos_a = compat::cos(angle);
  d.sin_a = compat::sin(angle);
  d.t_ref = now;
}

template <int D> struct WallHit {
  double dist;  // signed distance of the particle centre from the wall surface (m)
  Vec<D> n;     // unit normal, particle -> wall
  Vec<D> c;     // nearest wall point
  Vec<D> vw;    // velocity of the wall's material at c
  Vec<D> cen;   // rigid body centre (zero for planes and segments)
};

// Angle convention: a body point with body-frame coordinates (u, w) in the (x, vertical) plane sits at
// a = cos u - s sin w, b = s sin u + cos w from the centre, with s = +1 in 2D (rotation about +z) and s = -1 in
// 3D (rotation about +y turns z towards x), so that d(a, b)/dt = omega x r for the axis component of omega.
template <int D> KOKKOS_FORCEINLINE_FUNCTION constexpr double axis_sign() { return D == 2 ? 1.0 : -1.0; }

// The wall's translation velocity and angular velocity (in 2D its z component), as set from the host.
template <int D> KOKKOS_FORCEINLINE_FUNCTION Vec<D> wall_velocity(const WallDev& W) {
  Vec<D> v;
  for (int d = 0; d < D; ++d) v[d] = W.vel[d];
  return v;
}
template <int D> KOKKOS_FORCEINLINE_FUNCTION Vec<rot_dim(D)> wall_omega(const WallDev& W) {
  Vec<rot_dim(D)> o;
  for (int d = 0; d < rot_dim(D); ++d) o[d] = W.omega[D == 2 ? 2 : d];
  return o;
}

template <int D> KOKKOS_FORCEINLINE_FUNCTION WallHit<D> wall_hit(const WallDev& W, const Vec<D>& xp, double tau) {
  WallHit<D> h;
  h.vw = wall_velocity<D>(W);
  h.cen = Vec<D>::zero();
  if (W.type == 0) {  // plane
    Vec<D> nw, pw;
    for (int d = 0; d < D; ++d) {
      nw[d] = W.n[d];
      pw[d] = W.p[d] + W.vel[d] * tau;
    }
    h.dist = dot(xp - pw, nw);
    h.n = -nw;
    h.c = xp + h.dist * h.n;
    return h;
  }
  if (W.type == 1) {  // segment (2D), or a line segment in 3D
    Vec<D> a, b;
    for (int d = 0; d < D; ++d) {
      a[d] = W.p[d] + W.vel[d] * tau;
      b[d] = W.p2[d] + W.vel[d] * tau;
    }
    const Vec<D> ab = b - a;
    double s = dot(xp - a, ab) / norm2(ab);
    s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
    h.c = a + s * ab;
    const Vec<D> dc = h.c - xp;
    h.dist = norm(dc);
    h.n = h.dist > 0.0 ? (1.0 / h.dist) * dc : Vec<D>::zero();
    return h;
  }
  // rigid body: drum or rounded polygon
  constexpr int V = D - 1;  // vertical axis
  constexpr double sg = axis_sign<D>();
  for (int d = 0; d < D; ++d) h.cen[d] = W.p[d] + W.vel[d] * tau;
  const double om = W.omega[D == 2 ? 2 : 1];
  double ca = W.cos_a, sa = W.sin_a;
  if (tau != 0.0 && om != 0.0) {
    const double th = W.angle + om * tau;
    ca = compat::cos(th);
    sa = compat::sin(th);
  }
  const Vec<D> r = xp - h.cen;
  const double ra = r[0], rb = r[V];
  const double pu = ca * ra + sg * sa * rb, pw = -sg * sa * ra + ca * rb;  // into the body frame
  double dc, nu, nw;
  convex_distance(W.vert, W.nvert, pu, pw, dc, nu, nw);
  const double d2 = dc - W.radius;
  const double na = ca * nu - sg * sa * nw, nb = sg * sa * nu + ca * nw;  // outward normal, world
  Vec<D> grad = Vec<D>::zero();
  if constexpr (D == 3) {
    const double dy = compat::fabs(r[1]) - W.half_width;
    const double sy = r[1] >= 0.0 ? 1.0 : -1.0;
    if (d2 > 0.0 && dy > 0.0) {
      h.dist = compat::sqrt(d2 * d2 + dy * dy);
      grad[0] = d2 * na / h.dist;
      grad[V] = d2 * nb / h.dist;
      grad[1] = dy * sy / h.dist;
    } else if (d2 >= dy) {
      h.dist = d2;
      grad[0] = na;
      grad[V] = nb;
    } else {
      h.dist = dy;
      grad[1] = sy;
    }
  } else {
    h.dist = d2;
    grad[0] = na;
    grad[V] = nb;
  }
  h.n = -grad;
  h.c = xp - h.dist * grad;
  h.vw += cross(wall_omega<D>(W), h.c - h.cen);
  return h;
}

}  // namespace rd
