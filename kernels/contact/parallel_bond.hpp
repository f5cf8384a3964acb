// Linear parallel bond (Potyondy & Cundall 2004, IJRMMS 41: 1329-1364, as the PFC 5/6 manual's "Linear Parallel
// Bond Model" section writes it): an elastic beam of half-width R_b across a contact, acting beside the linear
// contact law (which still acts while the two shapes overlap, dashpots included, and alone once the bond breaks).
// Pure device functions over one bond; the pair loop (kernels/pair_forces.hpp) evaluates each bond with its pair.
//
// Section (2D, thickness t): A = 2 R_b t, I = (2/3) R_b^3 t. Increments each step from the relative motion at the
// bond's centre, the force on the first particle:
//   dF_n = k_n A dDelta_n (tension positive, dDelta_n the opening), dF_s = k_s A dDelta_s (the second particle's
//   tangential displacement relative to the first), dM = k_n I dTheta (its relative turn),
// with k_n, k_s in Pa/m (stiffness per unit area). Stresses at the bond's edge: sigma = F_n / A + beta_m |M| R_b / I
// (tension positive), tau = |F_s| / A. It breaks in tension when sigma > sigma_c, else in shear when
// tau > c - (F_n / A) tan(phi) (PFC's shear strength with the normal stress, compression positive, -F_n / A);
// a broken bond carries nothing.
#pragma once
#include "kernels/contact/linear.hpp"
#include "kernels/engine.hpp"
#include "kernels/vec.hpp"

namespace rd::contact {

// Area (m^2) and second moment (m^4) of a bond's section of half-width r (2D: per thickness t).
KOKKOS_FORCEINLINE_FUNCTION void bond_section(double r, double t, double& A, double& I) {
  A = 2.0 * r * t;
  I = 2.0 / 3.0 * r * r * r * t;
}

template <int D> struct BondResult {
  static constexpr int R = rot_dim(D);
  double fn;        // normal force on the first particle, N, tension positive (pulls it towards the second)
  Vec<D> fs;        // shear force on the first particle, N
  Vec<R> m;         // moment on the first particle, N m
  int state;        // BondState: kBondIntact, or how it broke at this evaluation
  double energy;    // stored strain energy, J (0 once broken)
  double released;  // strain energy it held when it broke at this evaluation, J
};

// One step of bond b with its stored forces (fn, fs, m), the unit normal n (first -> second particle), the second
// particle's velocity relative to the first at the bond's centre, and its turn rate relative to the first.
// dt = 0 evaluates without advancing.
template <int D>
KOKKOS_FORCEINLINE_FUNCTION BondResult<D> parallel_bond(const BondSpec& b, double thickness, double fn, const Vec<D>& fs_old, const Vec<rot_dim(D)>& m_old,
                                                        const Vec<D>& n, const Vec<D>& vrel, const Vec<rot_dim(D)>& wrel, double dt) {
  BondResult<D> r;
  double A, I;
  bond_section(b.half_width, thickness, A, I);
  const double vn = dot(vrel, n);
  r.fn = fn + b.kn * A * vn * dt;
  r.fs = rotate_into_plane(fs_old, n) + (b.ks * A * dt) * (vrel - vn * n);
  r.m = m_old + (b.kn * I * dt) * bending_part(wrel, n);
  r.energy = r.fn * r.fn / (2.0 * b.kn * A) + norm2(r.fs) / (2.0 * b.ks * A) + norm2(r.m) / (2.0 * b.kn * I);
  r.released = 0.0;
  const double sigma = r.fn / A + b.beta_m * compat::sqrt(norm2(r.m)) * b.half_width / I;
  const double tau = compat::sqrt(norm2(r.fs)) / A;
  r.state = sigma > b.tensile ? kBondTension : (tau > b.cohesion - r.fn / A * b.tan_phi ? kBondShear : kBondIntact);
  if (r.state != kBondIntact) {
    r.released = r.energy;
    r.energy = 0.0;
    r.fn = 0.0;
    r.fs = Vec<D>::zero();
    r.m = Vec<rot_dim(D)>::zero();
  }
  return r;
}

}  // namespace rd::contact
