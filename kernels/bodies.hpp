// Clumps: rigid bodies of several particles, their pebbles (docs/architecture.md, "Rigid bodies"). Pebbles stay
// Particles rows (the pair list, the contact laws and the pair part of the gather do not change; pebbles of one
// body are never paired). After the gather, body_reduce sums each body's pebble forces and torques about its
// centre of mass in pebble-id order (one thread per body, no atomics) and adds gravity and PFC's local damping to
// the body's resultant force and moment, per component (Itasca, PFC 6 manual, "Local damping": a clump is damped
// as one body). The body then moves by velocity Verlet; its 3D rotation by NO_SQUISH (Miller, Eleftheriou, Pattnaik,
// Ndirango, Newns & Martyna 2002, J. Chem. Phys. 116: 8649): a torque half-kick of the quaternion's conjugate
// momentum, the free rotor split into rotations about the principal axes 3, 2, 1, 2, 3, the second half-kick. It
// carries the gyroscopic term exactly and keeps |q| = 1 up to rounding. 2D: the disc's update with the body's
// scalar inertia. Pebbles take their pose from the body: x = X + R offset, v = V + w x (x - X), w = w_body.
// A scene without clumps (bodies.n == 0) runs none of this: the engine skips every call.
#pragma once
#include "kernels/body_forces.hpp"
#include "kernels/quat.hpp"
#include "kernels/neighbor.hpp"
#include "kernels/state.hpp"

namespace rd {

// Whether bodies rotate in this engine (rotation-locked scenes and kernels translate them only).
template <int D, class Space, class F> bool bodies_rotate(const EngineData<D, Space, F>& e) { return F::rotation && !e.cfg.rotation_locked; }

// The body state's rotational part of body b from its q and pi: the world angular velocity w.
template <int D, class W, class Q, class P, class I> KOKKOS_INLINE_FUNCTION void body_omega(const W& w, const Q& q, const P& pi, const I& inertia, long long b) {
  if constexpr (D == 3) {
    const double qq[4] = {q(b, 0), q(b, 1), q(b, 2), q(b, 3)}, pp[4] = {pi(b, 0), pi(b, 1), pi(b, 2), pi(b, 3)};
    const double Ib[3] = {inertia(b, 0), inertia(b, 1), inertia(b, 2)};
    double wb[3], ww[3];
    quat::omega_body(qq, pp, Ib, wb);
    quat::rotate(qq, wb, ww);
    for (int d = 0; d < 3; ++d) w(b, d) = ww[d];
  }
}

// Body b's orientation as its pebbles take it, read once per body: 3D the quaternion, 2D the cosine and sine of
// the angle (two transcendental calls per body, not per pebble: they were most of a clump bed's integration).
struct BodyTurn {
  double q[4] = {1.0, 0.0, 0.0, 0.0};
  double c = 1.0, s = 0.0;
};
template <int D, class E> KOKKOS_INLINE_FUNCTION BodyTurn body_turn(const E& k, long long b) {
  BodyTurn t;
  if constexpr (D == 3) {
    for (int a = 0; a < 4; ++a) t.q[a] = k.q(b, a);
  } else {
    t.c = compat::cos(k.q(b, 0));
    t.s = compat::sin(k.q(b, 0));
  }
  return t;
}

// Pebble i of body b takes the body's position and turn.
template <int D, class E> KOKKOS_INLINE_FUNCTION void pebble_position(const E& k, long long b, int i, const BodyTurn& turn) {
  double o[3] = {k.off(i, 0), k.off(i, 1), D == 3 ? k.off(i, D - 1) : 0.0}, r[3];
  if constexpr (D == 3) {
    quat::rotate(turn.q, o, r);
  } else {
    r[0] = turn.c * o[0] - turn.s * o[1];
    r[1] = turn.s * o[0] + turn.c * o[1];
  }
  for (int d = 0; d < D; ++d) k.x(i, d) = k.bx(b, d) + r[d];
}

// Pebble i of body b takes the body's velocities at its position: v = V + w x (x - X), w = w_body.
template <int D, class E> KOKKOS_INLINE_FUNCTION void pebble_velocity(const E& k, long long b, int i, bool rot) {
  Vec<D> r;
  for (int d = 0; d < D; ++d) r[d] = k.x(i, d) - k.bx(b, d);
  Vec<D> v = load<D>(k.bv, b);
  if (rot) {
    const Vec<rot_dim(D)> om = load<rot_dim(D)>(k.bw, b);
    v += cross(om, r);
    for (int d = 0; d < rot_dim(D); ++d) k.w(i, d) = om[d];
  }
  store<D>(k.v, i, v);
}

// The views the body kernels share, captured by value.
template <int D, class Space> struct BodyViews {
  using T = ViewTypes<D, Space>;
  typename T::VD x, v, off, bx, bv, bf;
  typename T::VR w, bw, bt;
  Kokkos::View<double* [4], Kokkos::LayoutRight, typename T::Mem> q, pi;
  Kokkos::View<double* [3], Kokkos::LayoutRight, typename T::Mem> inertia;
  typename T::template V1<double> mass;
  typename T::template V1<int> start, idx;
  typename T::template V1<long long> pid;
  template <class F> explicit BodyViews(EngineData<D, Space, F>& e)
      : x(e.p.x), v(e.p.v), off(e.p.offset), bx(e.bodies.x), bv(e.bodies.v), bf(e.bodies.f), w(e.p.w), bw(e.bodies.w), bt(e.bodies.t),
        q(e.bodies.q), pi(e.bodies.pi), inertia(e.bodies.inertia), mass(e.bodies.mass), start(e.bodies.start), idx(e.p.index_of_id),
        pid(e.bodies.pid) {}
};

// NO_SQUISH's torque half-kick of body b (3D) at orientation q: d pi / dt = 2 q (0, T_body), so half a step adds
// dt q (0, T_body) to pi.
template <class K> KOKKOS_INLINE_FUNCTION void torque_half_kick(const K& k, long long b, const double q[4], double dt, double pi[4]) {
  const double tw[3] = {k.bt(b, 0), k.bt(b, 1), k.bt(b, 2)};
  double tb[3], kick[4];
  quat::rotate_back(q, tw, tb);
  const double T4[4] = {0.0, tb[0], tb[1], tb[2]};
  quat::mul(q, T4, kick);
  for (int a = 0; a < 4; ++a) pi[a] += dt * kick[a];
}

// Set-up after set_masses (ids = input order): the bodies from the input, each pebble's body, flags, mass (the
// body's, so that the contact laws' m_c is the body's), offset in the body frame and velocities; the pebble lists.
template <int D, class Space, class F> void setup_bodies(EngineData<D, Space, F>& e, const ParticleInput& in) {
  using T = ViewTypes<D, Space>;
  using Policy = typename T::Policy;
  constexpr int R = rot_dim(D);
  auto& B = e.bodies;
  B.n = in.bodies.count();
  const long long n = e.p.n, nb = B.n;
  if (nb == 0) return;
  if (static_cast<long long>(in.body.size()) != n) throw std::runtime_error("engine: ParticleInput::body needs one entry per particle");
  using U = Kokkos::MemoryUnmanaged;
  auto copy = [&](auto& view, const std::vector<double>& src, std::size_t per, const char* what) {
    if (src.size() != static_cast<std::size_t>(nb) * per) throw std::runtime_error(std::string("engine: BodyInput::") + what + " has the wrong size");
    using V = std::remove_reference_t<decltype(view)>;
    view = V(std::string("rd::body_") + what, nb);
    auto h = Kokkos::create_mirror_view(view);
    for (std::size_t k = 0; k < src.size(); ++k) h.data()[k] = src[k];
    Kokkos::deep_copy(view, h);
  };
  copy(B.x, in.bodies.x, D, "x");
  copy(B.v, in.bodies.v, D, "v");
  copy(B.q, in.bodies.q, 4, "q");
  copy(B.w, in.bodies.w, R, "w");
  copy(B.mass, in.bodies.mass, 1, "mass");
  copy(B.inertia, in.bodies.inertia, 3, "inertia");
  B.f = typename T::VD("rd::body_f", nb);
  B.t = typename T::VR("rd::body_t", nb);
  B.pi = decltype(B.pi)("rd::body_pi", nb);
  e.p.body = typename T::template V1<int>("rd::body", n);
  e.p.offset = typename T::VD("rd::offset", n);
  {
    std::vector<int> b32(in.body.size());
    for (std::size_t k = 0; k < in.body.size(); ++k) {
      if (in.body[k] < -1 || in.body[k] >= nb) throw std::runtime_error("engine: ParticleInput::body names a body that does not exist");
      b32[k] = static_cast<int>(in.body[k]);
    }
    Kokkos::deep_copy(e.p.body, Kokkos::View<const int*, Kokkos::HostSpace, U>(b32.data(), n));
  }
  // the pebble lists: counts, offsets, ids (ascending: particle i has id i here)
  B.start = typename T::template V1<int>("rd::body_start", nb + 1);
  auto body = e.p.body;
  auto start = B.start;
  Kokkos::parallel_for(
      "rd::body_count", Policy(0, n), KOKKOS_LAMBDA(const long long i) {
        if (body(i) >= 0) Kokkos::atomic_add(&start(body(i) + 1), 1);  // integer counts: order-free
      });
  Kokkos::parallel_scan(
      "rd::body_scan", Policy(0, nb + 1), KOKKOS_LAMBDA(const long long b, int& upd, const bool final) {
        const int c = start(b);
        upd += c;
        if (final) start(b) = upd;
      });
  int npeb = 0;
  Kokkos::deep_copy(npeb, Kokkos::subview(start, nb));
  B.pid = typename T::template V1<long long>("rd::body_pid", npeb > 0 ? npeb : 1);
  typename T::template V1<int> fill("rd::body_fill", nb);
  auto pid = B.pid;
  auto id = e.p.id;
  Kokkos::parallel_for(
      "rd::body_fill", Policy(0, n), KOKKOS_LAMBDA(const long long i) {
        if (body(i) >= 0) pid(start(body(i)) + Kokkos::atomic_fetch_add(&fill(body(i)), 1)) = id(i);
      });
  Kokkos::parallel_for(
      "rd::body_sort", Policy(0, nb), KOKKOS_LAMBDA(const long long b) { sort_segment(pid, start(b), start(b + 1), [&](long long p) { return p; }); });
  // a body without pebbles, or a pebble count of zero, is a caller's error
  {
    int empty = 0;
    Kokkos::parallel_reduce(
        "rd::body_check", Policy(0, nb), KOKKOS_LAMBDA(const long long b, int& c) { c += start(b + 1) == start(b) ? 1 : 0; }, empty);
    if (empty > 0) throw std::runtime_error("engine: a body has no pebbles");
  }
  // pebbles: flags, the body's mass, offsets in the body frame; bodies: pi from w; pebbles' velocities
  const BodyViews<D, Space> k(e);
  auto flags = e.p.flags;
  auto pm = e.p.mass, pim = e.p.inv_mass, pin = e.p.inertia;
  const bool rot = bodies_rotate(e);
  Kokkos::parallel_for(
      "rd::body_pebbles", Policy(0, n), KOKKOS_LAMBDA(const long long i) {
        const int b = body(i);
        if (b < 0) return;
        flags(i) = (flags(i) & ~kFlagFixed) | kFlagPebble;
        pm(i) = k.mass(b);
        pim(i) = 1.0 / k.mass(b);
        pin(i) = (k.inertia(b, 0) + k.inertia(b, 1) + k.inertia(b, 2)) / (D == 3 ? 3.0 : 1.0);
        double r[3] = {0, 0, 0}, o[3];
        for (int d = 0; d < D; ++d) r[d] = k.x(i, d) - k.bx(b, d);
        if constexpr (D == 3) {
          const double qq[4] = {k.q(b, 0), k.q(b, 1), k.q(b, 2), k.q(b, 3)};
          quat::rotate_back(qq, r, o);
        } else {
          const double c = compat::cos(k.q(b, 0)), s = compat::sin(k.q(b, 0));
          o[0] = c * r[0] + s * r[1];
          o[1] = -s * r[0] + c * r[1];
        }
        for (int d = 0; d < D; ++d) k.off(i, d) = o[d];
      });
  Kokkos::parallel_for(
      "rd::body_momentum", Policy(0, nb), KOKKOS_LAMBDA(const long long b) {
        (void)k;  // nvcc: an extended lambda may not first-capture a variable inside if constexpr
        (void)rot;
        if constexpr (D == 3) {
          const double qq[4] = {k.q(b, 0), k.q(b, 1), k.q(b, 2), k.q(b, 3)};
          double ww[3] = {k.bw(b, 0), k.bw(b, 1), k.bw(b, 2)}, wb[3];
          if (!rot) ww[0] = ww[1] = ww[2] = 0.0;
          quat::rotate_back(qq, ww, wb);
          const double L[4] = {0.0, k.inertia(b, 0) * wb[0], k.inertia(b, 1) * wb[1], k.inertia(b, 2) * wb[2]};
          double p[4];
          quat::mul(qq, L, p);
          for (int a = 0; a < 4; ++a) k.pi(b, a) = 2.0 * p[a];
          body_omega<D>(k.bw, k.q, k.pi, k.inertia, b);
        } else {
          if (!rot) k.bw(b, 0) = 0.0;
        }
      });
  Kokkos::parallel_for(
      "rd::body_pebble_velocity", Policy(0, nb), KOKKOS_LAMBDA(const long long b) {
        for (int s = k.start(b); s < k.start(b + 1); ++s) pebble_velocity<D>(k, b, k.idx(k.pid(s)), rot);
      });
  // each pebble's share of solid: the body's (its mass over the first pebble's density; 2D: per thickness) over the sum
  // of its pebbles' discs (spheres)
  e.p.solid = typename T::template V1<double>("rd::solid", n);
  Kokkos::deep_copy(e.p.solid, 1.0);
  auto solid = e.p.solid;
  auto rad = e.p.radius;
  auto mat = e.p.material;
  auto dens = e.density;
  const double thick = D == 2 ? e.cfg.thickness : 1.0;
  Kokkos::parallel_for(
      "rd::body_solid", Policy(0, nb), KOKKOS_LAMBDA(const long long b) {
        constexpr double pi = 3.14159265358979323846;
        double sum = 0.0;
        for (int s = k.start(b); s < k.start(b + 1); ++s) {
          const double r = rad(k.idx(k.pid(s)));
          sum += D == 2 ? pi * r * r : 4.0 / 3.0 * pi * r * r * r;
        }
        const double share = k.mass(b) / (dens(mat(k.idx(k.pid(k.start(b))))) * thick) / sum;
        for (int s = k.start(b); s < k.start(b + 1); ++s) solid(k.idx(k.pid(s))) = share;
      });
}

// Per body: the sum of its pebbles' forces and of their torques about the centre of mass, in pebble-id order;
// then gravity and local damping on the resultant (loss booked on the body's first pebble). After the gather.
template <int D, class Space, class F> void body_reduce(EngineData<D, Space, F>& e, double dt) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  constexpr int R = rot_dim(D);
  const BodyViews<D, Space> k(e);
  auto pf = e.p.f;
  auto pt = e.p.t;
  auto acc = e.p.acc;
  const double alpha = e.alpha;
  const double g0 = e.gravity[0], g1 = e.gravity[1], g2 = e.gravity[2];
  const bool energy = e.cfg.track_energy, rot = bodies_rotate(e);
  Kokkos::parallel_for(
      "rd::body_reduce", Policy(0, e.bodies.n), KOKKOS_LAMBDA(const long long b) {
        Vec<D> fs = Vec<D>::zero();
        Vec<R> ts = Vec<R>::zero();
        const Vec<D> xb = load<D>(k.bx, b);
        for (int s = k.start(b); s < k.start(b + 1); ++s) {
          const int i = k.idx(k.pid(s));
          const Vec<D> fi = load<D>(pf, i);
          fs += fi;
          if (rot) ts += cross(load<D>(k.x, i) - xb, fi) + load<R>(pt, i);
        }
        const double m = k.mass(b);
        add_gravity<D>(fs, m, g0, g1, g2);
        if (alpha > 0.0) {
          // as the gather books a particle's: -F_d . v dt at the full-step velocity
          const Vec<D> vb = load<D>(k.bv, b);
          const Vec<D> fd = local_damping<D>(fs, [&](int d) { return vb[d]; }, alpha);
          double loss = -dot(fd, vb + (0.5 * dt / m) * fs) * dt;
          if (rot) {
            const Vec<R> wb = load<R>(k.bw, b);
            const Vec<R> td = local_damping<R>(ts, [&](int d) { return wb[d]; }, alpha);
            // the full-step angular velocity to first order: w + (dt / 2) I^-1 T with the mean principal moment
            const double Im = D == 3 ? (k.inertia(b, 0) + k.inertia(b, 1) + k.inertia(b, 2)) / 3.0 : k.inertia(b, 0);
            loss -= dot(td, wb + (0.5 * dt / Im) * ts) * dt;
          }
          if (energy) acc(k.idx(k.pid(k.start(b))), kLossLocal) += loss;
        }
        store<D>(k.bf, b, fs);
        store<R>(k.bt, b, ts);
      });
}

// Half-kick, drift and rotation of the bodies; the pebbles follow (before the particles' first half, which then
// measures the pebbles' displacement since the list build with the others').
template <int D, class Space, class F> void bodies_first_half(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  const BodyViews<D, Space> k(e);
  const double dt = e.cfg.dt;
  const bool rot = bodies_rotate(e);
  Kokkos::parallel_for(
      "rd::bodies_first_half", Policy(0, e.bodies.n), KOKKOS_LAMBDA(const long long b) {
        const double hm = 0.5 * dt / k.mass(b);
        for (int d = 0; d < D; ++d) {
          k.bv(b, d) += hm * k.bf(b, d);
          k.bx(b, d) += dt * k.bv(b, d);
        }
        if (rot) {
          if constexpr (D == 3) {
            double qq[4] = {k.q(b, 0), k.q(b, 1), k.q(b, 2), k.q(b, 3)}, pp[4] = {k.pi(b, 0), k.pi(b, 1), k.pi(b, 2), k.pi(b, 3)};
            const double Ib[3] = {k.inertia(b, 0), k.inertia(b, 1), k.inertia(b, 2)};
            torque_half_kick(k, b, qq, dt, pp);
            quat::free_rotate(3, 0.5 * dt, qq, pp, Ib);
            quat::free_rotate(2, 0.5 * dt, qq, pp, Ib);
            quat::free_rotate(1, dt, qq, pp, Ib);
            quat::free_rotate(2, 0.5 * dt, qq, pp, Ib);
            quat::free_rotate(3, 0.5 * dt, qq, pp, Ib);
            for (int a = 0; a < 4; ++a) {
              k.q(b, a) = qq[a];
              k.pi(b, a) = pp[a];
            }
            body_omega<D>(k.bw, k.q, k.pi, k.inertia, b);
          } else {
            k.bw(b, 0) += 0.5 * dt / k.inertia(b, 0) * k.bt(b, 0);
            k.q(b, 0) += dt * k.bw(b, 0);
          }
        }
        const BodyTurn turn = body_turn<D>(k, b);
        for (int s = k.start(b); s < k.start(b + 1); ++s) {
          const int i = k.idx(k.pid(s));
          pebble_position<D>(k, b, i, turn);
          pebble_velocity<D>(k, b, i, rot);
        }
      });
}

template <int D, class Space, class F> void bodies_second_half(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  const BodyViews<D, Space> k(e);
  const double dt = e.cfg.dt;
  const bool rot = bodies_rotate(e);
  Kokkos::parallel_for(
      "rd::bodies_second_half", Policy(0, e.bodies.n), KOKKOS_LAMBDA(const long long b) {
        const double hm = 0.5 * dt / k.mass(b);
        for (int d = 0; d < D; ++d) k.bv(b, d) += hm * k.bf(b, d);
        if (rot) {
          if constexpr (D == 3) {
            const double qq[4] = {k.q(b, 0), k.q(b, 1), k.q(b, 2), k.q(b, 3)};
            double pp[4] = {k.pi(b, 0), k.pi(b, 1), k.pi(b, 2), k.pi(b, 3)};
            torque_half_kick(k, b, qq, dt, pp);
            for (int a = 0; a < 4; ++a) k.pi(b, a) = pp[a];
            body_omega<D>(k.bw, k.q, k.pi, k.inertia, b);
          } else {
            k.bw(b, 0) += 0.5 * dt / k.inertia(b, 0) * k.bt(b, 0);
          }
        }
        for (int s = k.start(b); s < k.start(b + 1); ++s) pebble_velocity<D>(k, b, k.idx(k.pid(s)), rot);
      });
}

}  // namespace rd
