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

void pad_shapes(ParticleInput& in) {
  if (in.nvert.empty()) return;
  const std::size_t n = in.radius.size();
  in.nvert.resize(n, 0);
  in.angle.resize(n, 0.0);
  in.vertices.resize(n * 2 * kMaxPolygonVertices, 0.0);
}

void keep_particles(ParticleInput& to, const ParticleInput& from, const std::vector<char>& drop, int dim) {
  if (!from.body.empty()) throw std::logic_error("specimen: keep_particles takes no clumps");
  const int R = dim == 2 ? 1 : 3, K = 2 * kMaxPolygonVertices;
  const long long n = static_cast<long long>(from.radius.size());
  const bool shapes = !from.nvert.empty();
  if (shapes) pad_shapes(to);
  std::vector<long long> now(static_cast<std::size_t>(n), -1);  // the kept particles' new indices
  for (long long i = 0; i < n; ++i) {
    if (drop[i]) continue;
    now[i] = static_cast<long long>(to.radius.size());
    to.x.insert(to.x.end(), from.x.begin() + i * dim, from.x.begin() + (i + 1) * dim);
    to.v.insert(to.v.end(), from.v.begin() + i * dim, from.v.begin() + (i + 1) * dim);
    to.w.insert(to.w.end(), from.w.begin() + i * R, from.w.begin() + (i + 1) * R);
    to.radius.push_back(from.radius[i]);
    to.material.push_back(from.material[i]);
    to.flags.push_back(from.flags[i]);
    if (shapes) {
      to.nvert.push_back(from.nvert[i]);
      to.angle.push_back(from.angle.empty() ? 0.0 : from.angle[i]);
      to.vertices.insert(to.vertices.end(), from.vertices.begin() + i * K, from.vertices.begin() + (i + 1) * K);
    }
  }
  for (BondSpec b : from.bonds) {
    if (now[b.id_i] < 0 || now[b.id_j] < 0) continue;
    b.id_i = now[b.id_i];
    b.id_j = now[b.id_j];
    to.bonds.push_back(b);
  }
}

void append(ParticleInput& in, IEngine& e, int dim, unsigned flags) {
  const HostSnapshot s = e.snapshot();
  const std::size_t n0 = in.radius.size();
  const long long b0 = in.bodies.count();
  append(in, s, dim, flags);
  if (!s.nvert.empty()) {  // polygons in their present poses (body-frame vertices about the centroid, the angle)
    const int K = 2 * kMaxPolygonVertices;
    in.nvert.resize(n0, 0);
    in.angle.resize(n0, 0.0);
    in.vertices.resize(n0 * K, 0.0);
    for (int i = 0; i < s.n; ++i) {
      const double a = s.angle[i], c = std::cos(a), sn = std::sin(a), cx = s.x[2 * i], cy = s.x[2 * i + 1];
      in.nvert.push_back(s.nvert[i]);
      in.angle.push_back(a);
      for (int k = 0; k < kMaxPolygonVertices; ++k) {
        const bool used = k < s.nvert[i];
        const double dx = used ? s.vertices[i * K + 2 * k] - cx : 0.0, dy = used ? s.vertices[i * K + 2 * k + 1] - cy : 0.0;
        in.vertices.push_back(c * dx + sn * dy);  // R(-a) (world - centre)
        in.vertices.push_back(-sn * dx + c * dy);
      }
    }
    const BondSnapshot b = e.bond_snapshot();
    for (long long k = 0; k < b.n; ++k) {
      if (b.state[k] != kBondIntact) continue;
      BondSpec bs = b.spec[k];
      bs.id_i = static_cast<long long>(n0) + b.id_i[k];
      bs.id_j = static_cast<long long>(n0) + b.id_j[k];
      for (int d = 0; d < 2; ++d) {
        bs.point[d] = b.point[2 * k + d];
        bs.normal[d] = b.normal[2 * k + d];
      }
      in.bonds.push_back(bs);
    }
  } else {
    pad_shapes(in);
  }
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
