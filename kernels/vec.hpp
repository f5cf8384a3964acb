// Small fixed-size vectors for device code. D = 2 or 3 for positions and forces; angular quantities have
// R = rot_dim(D) components (1 in 2D: the z component only, 3 in 3D).
#pragma once
#include "backends/compat.hpp"

namespace rd {

KOKKOS_FORCEINLINE_FUNCTION constexpr int rot_dim(int D) { return D == 2 ? 1 : 3; }

template <int N> struct Vec {
  double v[N];
  KOKKOS_FORCEINLINE_FUNCTION double& operator[](int i) { return v[i]; }
  KOKKOS_FORCEINLINE_FUNCTION double operator[](int i) const { return v[i]; }
  KOKKOS_FORCEINLINE_FUNCTION static Vec zero() {
    Vec r;
    for (int i = 0; i < N; ++i) r.v[i] = 0.0;
    return r;
  }
};

#define RD_VEC_BINOP(OP)                                                                  \
  template <int N> KOKKOS_FORCEINLINE_FUNCTION Vec<N> operator OP(const Vec<N>& a, const Vec<N>& b) { \
    Vec<N> r;                                                                             \
    for (int i = 0; i < N; ++i) r.v[i] = a.v[i] OP b.v[i];                                \
    return r;                                                                             \
  }
RD_VEC_BINOP(+)
RD_VEC_BINOP(-)
#undef RD_VEC_BINOP

template <int N> KOKKOS_FORCEINLINE_FUNCTION Vec<N> operator*(double s, const Vec<N>& a) {
  Vec<N> r;
  for (int i = 0; i < N; ++i) r.v[i] = s * a.v[i];
  return r;
}
template <int N> KOKKOS_FORCEINLINE_FUNCTION Vec<N> operator-(const Vec<N>& a) { return -1.0 * a; }
template <int N> KOKKOS_FORCEINLINE_FUNCTION Vec<N>& operator+=(Vec<N>& a, const Vec<N>& b) {
  for (int i = 0; i < N; ++i) a.v[i] += b.v[i];
  return a;
}
template <int N> KOKKOS_FORCEINLINE_FUNCTION Vec<N>& operator-=(Vec<N>& a, const Vec<N>& b) {
  for (int i = 0; i < N; ++i) a.v[i] -= b.v[i];
  return a;
}
template <int N> KOKKOS_FORCEINLINE_FUNCTION double dot(const Vec<N>& a, const Vec<N>& b) {
  double s = 0.0;
  for (int i = 0; i < N; ++i) s += a.v[i] * b.v[i];
  return s;
}
template <int N> KOKKOS_FORCEINLINE_FUNCTION double norm2(const Vec<N>& a) { return dot(a, a); }
template <int N> KOKKOS_FORCEINLINE_FUNCTION double norm(const Vec<N>& a) { return compat::sqrt(dot(a, a)); }

// w x r: angular velocity (z in 2D) crossed with an in-plane vector.
KOKKOS_FORCEINLINE_FUNCTION Vec<2> cross(const Vec<1>& w, const Vec<2>& r) { return Vec<2>{{-w.v[0] * r.v[1], w.v[0] * r.v[0]}}; }
// r x f in 2D: the z component.
KOKKOS_FORCEINLINE_FUNCTION Vec<1> cross(const Vec<2>& r, const Vec<2>& f) { return Vec<1>{{r.v[0] * f.v[1] - r.v[1] * f.v[0]}}; }
KOKKOS_FORCEINLINE_FUNCTION Vec<3> cross(const Vec<3>& a, const Vec<3>& b) {
  return Vec<3>{{a.v[1] * b.v[2] - a.v[2] * b.v[1], a.v[2] * b.v[0] - a.v[0] * b.v[2], a.v[0] * b.v[1] - a.v[1] * b.v[0]}};
}

// Part of an angular vector that bends the contact (perpendicular to n). In 2D every rotation bends.
KOKKOS_FORCEINLINE_FUNCTION Vec<1> bending_part(const Vec<1>& w, const Vec<2>&) { return w; }
KOKKOS_FORCEINLINE_FUNCTION Vec<3> bending_part(const Vec<3>& w, const Vec<3>& n) { return w - dot(w, n) * n; }

// Load / store a row of a rank-2 view (N x C) into a Vec<C>.
template <int C, class V> KOKKOS_FORCEINLINE_FUNCTION Vec<C> load(const V& view, int i) {
  Vec<C> r;
  for (int c = 0; c < C; ++c) r.v[c] = view(i, c);
  return r;
}
template <int C, class V> KOKKOS_FORCEINLINE_FUNCTION void store(const V& view, int i, const Vec<C>& a) {
  for (int c = 0; c < C; ++c) view(i, c) = a.v[c];
}
// The same for columns [Off, Off + C) of a wider row (several vectors packed per row).
template <int C, int Off, class V> KOKKOS_FORCEINLINE_FUNCTION Vec<C> load_at(const V& view, int i) {
  Vec<C> r;
  for (int c = 0; c < C; ++c) r.v[c] = view(i, Off + c);
  return r;
}
template <int C, int Off, class V> KOKKOS_FORCEINLINE_FUNCTION void store_at(const V& view, int i, const Vec<C>& a) {
  for (int c = 0; c < C; ++c) view(i, Off + c) = a.v[c];
}

}  // namespace rd
