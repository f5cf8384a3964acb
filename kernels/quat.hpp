// Unit quaternions as double[4] (w, x, y, z), body to world: the rotations of the clumps' kernels
// (kernels/bodies.hpp) and of the host code that places them (core/specimen_append.cpp).
#pragma once
#include "backends/compat.hpp"  // compat::cos, compat::sin

namespace rd {

namespace quat {
// Quaternions as double[4], (w, x, y, z).
KOKKOS_INLINE_FUNCTION void mul(const double a[4], const double b[4], double o[4]) {
  o[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  o[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  o[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  o[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}
// o = R(q) v (body to world) and its transpose.
KOKKOS_INLINE_FUNCTION void rotate(const double q[4], const double v[3], double o[3]) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  o[0] = (1 - 2 * (y * y + z * z)) * v[0] + 2 * (x * y - w * z) * v[1] + 2 * (x * z + w * y) * v[2];
  o[1] = 2 * (x * y + w * z) * v[0] + (1 - 2 * (x * x + z * z)) * v[1] + 2 * (y * z - w * x) * v[2];
  o[2] = 2 * (x * z - w * y) * v[0] + 2 * (y * z + w * x) * v[1] + (1 - 2 * (x * x + y * y)) * v[2];
}
KOKKOS_INLINE_FUNCTION void rotate_back(const double q[4], const double v[3], double o[3]) {
  const double c[4] = {q[0], -q[1], -q[2], -q[3]};
  rotate(c, v, o);
}
// NO_SQUISH's permutation P_k (k = 1, 2, 3) of a quaternion: P_k q is q times the unit quaternion of axis k.
KOKKOS_INLINE_FUNCTION void permute(int k, const double a[4], double o[4]) {
  if (k == 1) {
    o[0] = -a[1]; o[1] = a[0]; o[2] = a[3]; o[3] = -a[2];
  } else if (k == 2) {
    o[0] = -a[2]; o[1] = -a[3]; o[2] = a[0]; o[3] = a[1];
  } else {
    o[0] = -a[3]; o[1] = a[2]; o[2] = -a[1]; o[3] = a[0];
  }
}
// The free rotation about principal axis k over h: q and pi turn by zeta = h (pi . P_k q) / (4 I_k) in the planes
// (q, P_k q) and (pi, P_k pi), an exact solution of that part of the free rotor's Hamiltonian.
KOKKOS_INLINE_FUNCTION void free_rotate(int k, double h, double q[4], double p[4], const double I[3]) {
  double kq[4], kp[4];
  permute(k, q, kq);
  permute(k, p, kp);
  const double Ik = I[k - 1];
  const double z = Ik > 0 ? h * (p[0] * kq[0] + p[1] * kq[1] + p[2] * kq[2] + p[3] * kq[3]) / (4.0 * Ik) : 0.0;
  const double c = compat::cos(z), s = compat::sin(z);
  for (int a = 0; a < 4; ++a) {
    q[a] = c * q[a] + s * kq[a];
    p[a] = c * p[a] + s * kp[a];
  }
}
// Body-frame angular velocity from pi: w_k = (pi . P_k q) / (2 I_k).
KOKKOS_INLINE_FUNCTION void omega_body(const double q[4], const double p[4], const double I[3], double wb[3]) {
  for (int k = 1; k <= 3; ++k) {
    double kq[4];
    permute(k, q, kq);
    const double Ik = I[k - 1];
    wb[k - 1] = Ik > 0 ? (p[0] * kq[0] + p[1] * kq[1] + p[2] * kq[2] + p[3] * kq[3]) / (2.0 * Ik) : 0.0;
  }
}
}  // namespace quat

}  // namespace rd
