// Cell grid for the Verlet pair list.
//
// Scheme (chosen for radius ratios up to ~20 in one bed, seed 000): one uniform grid whose cell size h is set
// by the *small* particles, h = 2 r_th + skin. A particle with r <= r_th is "small" and scans the 3^D cells
// around its own; a "large" particle (r > r_th) scans every cell within r + r_max + skin, so it finds all its
// partners itself. Each pair is owned by exactly one of its particles: the large one if the classes differ,
// else the one with the lower id, so a small particle never scans for large partners and the grid is never
// coarsened by the few large ones. r_th is chosen at start from the radius histogram by minimising the
// expected number of candidates (small: (3h)^D, large: (2(r + r_max + skin) + h)^D, times the number
// density); with a narrow distribution r_th = r_max and every particle is small (plain cell list).
//
// Rows (pairs of one owner) are sorted by the partner's id, and every cell's members by id, so the list and
// everything computed from it are independent of thread count and of the particles' order in memory.
#pragma once
#include "kernels/vec.hpp"

namespace rd {

template <int D> struct Grid {
  double lo[D];
  int ncell[D];
  double h = 1.0;
  double r_th = 0.0;   // small/large threshold radius (m)
  double r_max = 0.0;  // largest radius (m)
  double skin = 0.0;   // m

  KOKKOS_INLINE_FUNCTION int coord(double x, int d) const {
    int c = static_cast<int>((x - lo[d]) / h);
    if (!(c >= 0)) c = 0;  // also catches NaN
    if (c >= ncell[d]) c = ncell[d] - 1;
    return c;
  }
  KOKKOS_INLINE_FUNCTION int cell_of(const Vec<D>& x) const {
    int c = coord(x[D - 1], D - 1);
    for (int d = D - 2; d >= 0; --d) c = c * ncell[d] + coord(x[d], d);
    return c;
  }
  int total() const {
    long long t = 1;
    for (int d = 0; d < D; ++d) t *= ncell[d];
    return static_cast<int>(t);
  }
  KOKKOS_INLINE_FUNCTION bool large(double r) const { return r > r_th; }
  KOKKOS_INLINE_FUNCTION double reach(double r) const { return r + (large(r) ? r_max : r_th) + skin; }

  // Pair ownership rule (see above); i != j.
  KOKKOS_INLINE_FUNCTION bool owns(double ri, long long idi, double rj, long long idj) const {
    const bool li = large(ri), lj = large(rj);
    if (li != lj) return li;
    return idi < idj;
  }

  // Calls f(j) for every particle j in the cells within `reach` of x.
  template <class CellStart, class CellList, class Fn>
  KOKKOS_INLINE_FUNCTION void visit(const Vec<D>& x, double reach_, const CellStart& start, const CellList& list, Fn&& f) const {
    int a[3] = {0, 0, 0}, b[3] = {0, 0, 0};
    for (int d = 0; d < D; ++d) {
      a[d] = coord(x[d] - reach_, d);
      b[d] = coord(x[d] + reach_, d);
    }
    const int nz = D == 3 ? b[2] : 0;
    const int z0 = D == 3 ? a[2] : 0;
    for (int cz = z0; cz <= nz; ++cz)
      for (int cy = a[1]; cy <= b[1]; ++cy) {
        const int base = D == 3 ? (cz * ncell[1] + cy) * ncell[0] : cy * ncell[0];
        for (int cx = a[0]; cx <= b[0]; ++cx) {
          const int c = base + cx;
          for (int s = start(c); s < start(c + 1); ++s) f(list(s));
        }
      }
  }
};

// Sorts v[b..e) in place by key(v) (insertion sort: rows and cells are short).
template <class V, class Key> KOKKOS_INLINE_FUNCTION void sort_segment(const V& v, int b, int e, const Key& key) {
  for (int s = b + 1; s < e; ++s) {
    const auto item = v(s);
    const auto k = key(item);
    int t = s - 1;
    while (t >= b && key(v(t)) > k) {
      v(t + 1) = v(t);
      --t;
    }
    v(t + 1) = item;
  }
}

}  // namespace rd
