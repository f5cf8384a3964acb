// Particles and clumps appended to a specimen's ParticleInput (core/specimen_detail.hpp).
#include <cmath>
#include <stdexcept>

#include "core/specimen_detail.hpp"
#include "kernels/particles.hpp"  // hash_uniform
#include "kernels/quat.hpp"

namespace rd::specimen_detail {

void append(ParticleInput& in, const HostSnapshot& s, int dim, unsigned flags, long long begin, long long end) {
  if (end < 0) end = s.n;
  const auto n = static_cast<std::size_t>(end - begin);
  in.x.insert(in.x.end(), s.x.begin() + begin * dim, s.x.begin() + end * dim);
  in.v.resize(in.v.size() + n * dim, 0.0);
  in.w.resize(in.w.size() + n * (dim == 2 ? 1 : 3), 0.0);
  in.radius.insert(in.radius.end(), s.radius.begin() + begin, s.radius.begin() + end);
  in.material.insert(in.material.end(), s.material.begin() + begin, s.material.begin() + end);
  in.flags.resize(in.flags.size() + n, flags);
  if (!in.body.empty()) in.body.resize(in.radius.size(), -1);
}

void append(ParticleInput& in, IEngine& e, int dim, unsigned flags) {
  const HostSnapshot s = e.snapshot();
  const std::size_t n0 = in.radius.size();
  const long long b0 = in.bodies.count();
  append(in, s, dim, flags);
  if (s.body.empty()) return;
  if (flags & kFlagFixed) throw std::logic_error("specimen: clumps cannot be held fixed");
  in.body.resize(n0, -1);
  for (long long b : s.body) in.body.push_back(b < 0 ? -1 : b + b0);
  const BodySnapshot bs = e.bodies();
  const int R = dim == 2 ? 1 : 3;
  BodyInput& B = in.bodies;
  B.x.insert(B.x.end(), bs.x.begin(), bs.x.end());
  B.v.resize(B.v.size() + bs.n * dim, 0.0);
  B.q.insert(B.q.end(), bs.q.begin(), bs.q.end());
  B.w.resize(B.w.size() + bs.n * R, 0.0);
  B.mass.insert(B.mass.end(), bs.mass.begin(), bs.mass.end());
  B.inertia.insert(B.inertia.end(), bs.inertia.begin(), bs.inertia.end());
}

void append_clump(ParticleInput& in, const ClumpTemplate& t, const double* X, double d, int material, const EngineConfig& ec, std::uint64_t seed,
                  long long id) {
  const int D = ec.dim, R = D == 2 ? 1 : 3;
  const auto u = [&](std::uint64_t stream) { return hash_uniform(seed, static_cast<std::uint64_t>(id), stream); };
  double q[4] = {0, 0, 0, 0};
  if (D == 2) {
    q[0] = 2.0 * M_PI * u(300);
  } else {
    const double u1 = u(300), u2 = 2.0 * M_PI * u(301), u3 = 2.0 * M_PI * u(302);
    q[0] = std::sqrt(u1) * std::cos(u3);
    q[1] = std::sqrt(1 - u1) * std::sin(u2);
    q[2] = std::sqrt(1 - u1) * std::cos(u2);
    q[3] = std::sqrt(u1) * std::sin(u3);
  }
  const double c = D == 2 ? std::cos(q[0]) : 1.0, sn = D == 2 ? std::sin(q[0]) : 0.0;  // 2D: the turn by q[0]
  const long long body = in.bodies.count();
  in.body.resize(in.radius.size(), -1);
  for (std::size_t k = 0; k < t.radius.size(); ++k) {
    double o[3] = {t.offset[k][0], t.offset[k][1], t.offset[k][2]};
    if (D == 2) {
      o[0] = c * t.offset[k][0] - sn * t.offset[k][1];
      o[1] = sn * t.offset[k][0] + c * t.offset[k][1];
    } else {
      quat::rotate(q, t.offset[k].data(), o);
    }
    for (int a = 0; a < D; ++a) in.x.push_back(X[a] + d * o[a]);
    in.v.resize(in.v.size() + D, 0.0);
    in.w.resize(in.w.size() + R, 0.0);
    in.radius.push_back(d * t.radius[k]);
    in.material.push_back(material);
    in.flags.push_back(0u);
    in.body.push_back(body);
  }
  const double rho = ec.density[material] * (D == 2 ? ec.thickness : 1.0);
  BodyInput& B = in.bodies;
  B.x.insert(B.x.end(), X, X + D);
  B.v.resize(B.v.size() + D, 0.0);
  B.q.insert(B.q.end(), q, q + 4);
  B.w.resize(B.w.size() + R, 0.0);
  B.mass.push_back(rho * t.volume * std::pow(d, D));
  for (int a = 0; a < 3; ++a) B.inertia.push_back(rho * t.inertia[a] * std::pow(d, D + 2));
}

}  // namespace rd::specimen_detail
