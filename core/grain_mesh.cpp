#include "core/grain_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <stdexcept>

namespace rd {

namespace {
double corner_deg(const Point2& a, const Point2& b, const Point2& c) {  // the angle at a
  const double ux = b[0] - a[0], uy = b[1] - a[1], vx = c[0] - a[0], vy = c[1] - a[1];
  return std::atan2(std::fabs(ux * vy - uy * vx), ux * vx + uy * vy) * 180.0 / M_PI;
}
}  // namespace

GrainMesh mesh_grain(const std::vector<Point2>& outline, double inner) {
  if (!(inner > 0.0 && inner < 1.0)) throw std::invalid_argument("mesh_grain: the inner ring's scale must lie in (0, 1)");
  const std::vector<Point2> v = counter_clockwise(outline);
  const int n = static_cast<int>(v.size());
  if (n < 3) throw std::invalid_argument("mesh_grain: an outline needs 3 vertices or more");
  const Point2 c = polygon_props(v).centroid;
  // points: 0 the centroid, 1 + k the ring, 1 + n + k the outline
  std::vector<Point2> pt{c};
  for (int k = 0; k < n; ++k) pt.push_back({c[0] + inner * (v[k][0] - c[0]), c[1] + inner * (v[k][1] - c[1])});
  for (int k = 0; k < n; ++k) pt.push_back(v[k]);
  auto dist = [&](int a, int b) { return std::hypot(pt[a][0] - pt[b][0], pt[a][1] - pt[b][1]); };
  std::vector<std::array<int, 3>> tri;
  for (int k = 0; k < n; ++k) {
    const int k1 = (k + 1) % n, qa = 1 + k, qb = 1 + k1, va = 1 + n + k, vb = 1 + n + k1;
    tri.push_back({0, qa, qb});
    if (dist(va, qb) <= dist(vb, qa)) {
      tri.push_back({va, vb, qb});
      tri.push_back({va, qb, qa});
    } else {
      tri.push_back({va, vb, qa});
      tri.push_back({vb, qb, qa});
    }
  }
  GrainMesh m;
  m.min_angle_deg = 180.0;
  std::map<std::pair<int, int>, int> first;  // an edge (sorted point ids) -> the first triangle that has it
  for (std::size_t t = 0; t < tri.size(); ++t) {
    const auto& T = tri[t];
    m.triangles.push_back({pt[T[0]], pt[T[1]], pt[T[2]]});
    for (int e = 0; e < 3; ++e) {
      m.min_angle_deg = std::min(m.min_angle_deg, corner_deg(pt[T[e]], pt[T[(e + 1) % 3]], pt[T[(e + 2) % 3]]));
      const std::pair<int, int> key = std::minmax(T[e], T[(e + 1) % 3]);
      const auto it = first.find(key);
      if (it == first.end()) {
        first[key] = static_cast<int>(t);
      } else {
        m.shared.push_back({it->second, static_cast<int>(t), pt[key.first], pt[key.second]});
      }
    }
  }
  return m;
}

void append_bonded_grain(ParticleInput& in, const GrainMesh& m, const Point2& offset, int material, double k_normal, double k_shear,
                         const BondSpec& proto) {
  constexpr int K = 2 * kMaxPolygonVertices;
  const long long base = static_cast<long long>(in.radius.size());
  std::vector<Point2> centre;
  for (const auto& t : m.triangles) {
    const Point2 c = polygon_props({t[0], t[1], t[2]}).centroid;
    centre.push_back(c);
    in.x.insert(in.x.end(), {c[0] + offset[0], c[1] + offset[1]});
    in.v.insert(in.v.end(), {0.0, 0.0});
    in.w.push_back(0.0);
    in.radius.push_back(0.0);
    in.material.push_back(material);
    in.flags.push_back(0u);
    in.nvert.push_back(3);
    in.angle.push_back(0.0);
    for (int k = 0; k < kMaxPolygonVertices; ++k) {
      in.vertices.push_back(k < 3 ? t[k][0] - c[0] : 0.0);
      in.vertices.push_back(k < 3 ? t[k][1] - c[1] : 0.0);
    }
  }
  (void)K;
  for (const auto& s : m.shared) {
    BondSpec b = proto;
    b.id_i = base + s.a;
    b.id_j = base + s.b;
    const double ex = s.q[0] - s.p[0], ey = s.q[1] - s.p[1], len = std::hypot(ex, ey);
    double nx = ey / len, ny = -ex / len;  // across the edge, turned to point from a's centroid to b's
    if (nx * (centre[s.b][0] - centre[s.a][0]) + ny * (centre[s.b][1] - centre[s.a][1]) < 0) {
      nx = -nx;
      ny = -ny;
    }
    b.point[0] = 0.5 * (s.p[0] + s.q[0]) + offset[0];
    b.point[1] = 0.5 * (s.p[1] + s.q[1]) + offset[1];
    b.normal[0] = nx;
    b.normal[1] = ny;
    b.half_width = 0.5 * len;
    b.kn = k_normal / len;  // k / (2 R_b)
    b.ks = k_shear / len;
    in.bonds.push_back(b);
  }
}

std::vector<long long> fragment_of(long long n, const BondSnapshot& bonds) {
  std::vector<long long> up(n);
  std::iota(up.begin(), up.end(), 0LL);
  auto root = [&](long long a) {
    while (up[a] != a) a = up[a] = up[up[a]];
    return a;
  };
  for (long long b = 0; b < bonds.n; ++b) {
    if (bonds.state[b] != kBondIntact) continue;
    const long long a = root(bonds.id_i[b]), c = root(bonds.id_j[b]);
    if (a != c) up[std::max(a, c)] = std::min(a, c);  // the smaller id is the root
  }
  std::vector<long long> out(n);
  for (long long i = 0; i < n; ++i) out[i] = root(i);
  return out;
}

std::vector<FragmentSize> fragment_sizes(const HostSnapshot& s, const BondSnapshot& b, bool as_meshed) {
  std::vector<FragmentSize> out;
  if (s.nvert.empty()) return out;
  BondSnapshot intact = b;
  if (as_meshed) intact.state.assign(static_cast<std::size_t>(b.n), kBondIntact);
  const std::vector<long long> root = fragment_of(s.n, intact);
  std::vector<long long> slot(static_cast<std::size_t>(s.n), -1);  // root -> index in out
  std::vector<std::vector<Point2>> points;
  for (long long i = 0; i < s.n; ++i) {
    const int nv = s.nvert[i];
    if (nv == 0) continue;
    const long long r = root[i];
    if (slot[r] < 0) {
      slot[r] = static_cast<long long>(out.size());
      out.push_back({});
      out.back().root = r;
      points.emplace_back();
    }
    FragmentSize& f = out[slot[r]];
    std::vector<Point2> v;
    for (int k = 0; k < nv; ++k) v.push_back({s.vertices[(2 * i) * kMaxPolygonVertices + 2 * k], s.vertices[(2 * i) * kMaxPolygonVertices + 2 * k + 1]});
    f.triangles += 1;
    f.area += polygon_props(v).area;
    f.mass += s.mass[i];
    points[slot[r]].insert(points[slot[r]].end(), v.begin(), v.end());
  }
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k].feret_min = polygon_min_width(points[k]);
    out[k].d_area = std::sqrt(4.0 * out[k].area / M_PI);
  }
  return out;
}

double marsal_breakage(const std::vector<double>& sieves, const std::vector<double>& size_before, const std::vector<double>& mass_before,
                       const std::vector<double>& size_after, const std::vector<double>& mass_after) {
  for (std::size_t k = 1; k < sieves.size(); ++k)
    if (!(sieves[k] < sieves[k - 1])) throw std::invalid_argument("marsal_breakage: sieves must be in descending order");
  auto retained = [&](const std::vector<double>& size, const std::vector<double>& mass) {
    std::vector<double> w(sieves.size() + 1, 0.0);
    double total = 0.0;
    for (std::size_t i = 0; i < size.size(); ++i) {
      std::size_t k = 0;  // the first sieve it does not pass (size >= sieve), or the pan
      while (k < sieves.size() && size[i] < sieves[k]) ++k;
      w[k] += mass[i];
      total += mass[i];
    }
    for (double& x : w) x *= 100.0 / total;
    return w;
  };
  const std::vector<double> b = retained(size_before, mass_before), a = retained(size_after, mass_after);
  double bg = 0.0;
  for (std::size_t k = 0; k < b.size(); ++k) bg += std::max(0.0, b[k] - a[k]);
  return bg;
}

}  // namespace rd
