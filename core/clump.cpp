// Clump templates: polygon and disc-union geometry, seed 000's random convex outlines, the bubble pack (core/clump.hpp).
#include "core/clump.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "kernels/particles.hpp"  // hash_uniform

namespace rd {
namespace {

constexpr double kPi = 3.14159265358979323846;

double cross(const Point2& o, const Point2& a, const Point2& b) { return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]); }

double signed_area(const std::vector<Point2>& v) {
  double a = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Point2& p = v[i];
    const Point2& q = v[(i + 1) % v.size()];
    a += p[0] * q[1] - q[0] * p[1];
  }
  return 0.5 * a;
}

// Whether the closed segments ab and cd share a point.
bool segments_meet(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  const double d1 = cross(a, b, c), d2 = cross(a, b, d), d3 = cross(c, d, a), d4 = cross(c, d, b);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  auto on = [](const Point2& p, const Point2& q, const Point2& r, double side) {  // r on segment pq, given collinear
    return side == 0 && std::min(p[0], q[0]) <= r[0] && r[0] <= std::max(p[0], q[0]) && std::min(p[1], q[1]) <= r[1] && r[1] <= std::max(p[1], q[1]);
  };
  return on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4);
}

double segment_distance(const Point2& p, const Point2& a, const Point2& b) {
  const double ux = b[0] - a[0], uy = b[1] - a[1];
  const double l2 = ux * ux + uy * uy;
  double t = l2 > 0 ? ((p[0] - a[0]) * ux + (p[1] - a[1]) * uy) / l2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(p[0] - a[0] - t * ux, p[1] - a[1] - t * uy);
}

std::vector<Point2> convex_hull(std::vector<Point2> p) {
  std::sort(p.begin(), p.end());
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  std::vector<Point2> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;
}

// Width of the pebbles' union across direction n (unit).
double pebble_width(const std::vector<std::array<double, 3>>& c, const std::vector<double>& r, const double n[3]) {
  double hi = -std::numeric_limits<double>::infinity(), lo = -hi;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const double s = c[i][0] * n[0] + c[i][1] * n[1] + c[i][2] * n[2];
    hi = std::max(hi, s + r[i]);
    lo = std::min(lo, s - r[i]);
  }
  return hi - lo;
}

// Least and largest width of the pebbles' union over all directions (2D: in the plane): a dense sweep of directions,
// then a local refinement of the least one.
std::array<double, 2> pebble_widths(const std::vector<std::array<double, 3>>& c, const std::vector<double>& r, int dim) {
  double wmin = std::numeric_limits<double>::infinity(), wmax = 0;
  double best[2] = {0, 0};
  auto dir = [&](double th, double ph, double n[3]) {
    if (dim == 2) {
      n[0] = std::cos(th), n[1] = std::sin(th), n[2] = 0;
    } else {
      n[0] = std::sin(ph) * std::cos(th), n[1] = std::sin(ph) * std::sin(th), n[2] = std::cos(ph);
    }
  };
  const int nt = dim == 2 ? 3600 : 360, np = dim == 2 ? 1 : 180;
  for (int a = 0; a < nt; ++a)
    for (int b = 0; b < np; ++b) {
      const double th = kPi * a / nt, ph = dim == 2 ? 0.0 : kPi * (b + 0.5) / np;
      double n[3];
      dir(th, ph, n);
      const double w = pebble_width(c, r, n);
      wmax = std::max(wmax, w);
      if (w < wmin) wmin = w, best[0] = th, best[1] = ph;
    }
  // pattern searches about the best directions: down from the least width, up from the largest
  double top[2] = {0, 0};
  for (int a = 0; a < nt; ++a)
    for (int b = 0; b < np; ++b) {
      const double th = kPi * a / nt, ph = dim == 2 ? 0.0 : kPi * (b + 0.5) / np;
      double n[3];
      dir(th, ph, n);
      if (pebble_width(c, r, n) == wmax) top[0] = th, top[1] = ph;
    }
  for (int sense = -1; sense <= 1; sense += 2) {
    double* at = sense < 0 ? best : top;
    double& w0 = sense < 0 ? wmin : wmax;
    for (double step = kPi / nt; step > 1e-12; step *= 0.5)
      for (bool moved = true; moved;) {
        moved = false;
        for (int k = 0; k < (dim == 2 ? 2 : 4); ++k) {
          const double th = at[0] + (k == 0 ? step : k == 1 ? -step : 0), ph = at[1] + (k == 2 ? step : k == 3 ? -step : 0);
          double n[3];
          dir(th, ph, n);
          const double w = pebble_width(c, r, n);
          if (sense * (w - w0) > 1e-15) w0 = w, at[0] = th, at[1] = ph, moved = true;
        }
      }
  }
  return {wmin, wmax};
}

}  // namespace

void symmetric_eigen3(double a[3][3], double l[3], double E[3][3]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) E[i][j] = i == j;
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    if (off < 1e-30 * (a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2])) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0) continue;
        const double th = 0.5 * (a[q][q] - a[p][p]) / a[p][q];
        const double t = (th >= 0 ? 1.0 : -1.0) / (std::fabs(th) + std::sqrt(th * th + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < 3; ++k) {  // a = J^T a J
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double ekp = E[k][p], ekq = E[k][q];
          E[k][p] = c * ekp - s * ekq;
          E[k][q] = s * ekp + c * ekq;
        }
      }
  }
  for (int i = 0; i < 3; ++i) l[i] = a[i][i];
}

namespace {

// Volume, centre of mass and inertia tensor (unit density, about the centre) of a union of spheres: midpoint
// quadrature on a grid of n cells along the longest side of the bounding box.
void sphere_union_props(const std::vector<std::array<double, 3>>& c, const std::vector<double>& r, int n, double& vol, double com[3],
                        double I[3][3]) {
  double lo[3], hi[3];
  for (int d = 0; d < 3; ++d) lo[d] = std::numeric_limits<double>::infinity(), hi[d] = -lo[d];
  for (std::size_t i = 0; i < r.size(); ++i)
    for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], c[i][d] - r[i]), hi[d] = std::max(hi[d], c[i][d] + r[i]);
  const double h = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]}) / n;
  int m[3];
  for (int d = 0; d < 3; ++d) m[d] = static_cast<int>(std::ceil((hi[d] - lo[d]) / h));
  double s0 = 0, s1[3] = {0, 0, 0}, s2[3][3] = {};
  for (int i = 0; i < m[0]; ++i)
    for (int j = 0; j < m[1]; ++j)
      for (int k = 0; k < m[2]; ++k) {
        const double p[3] = {lo[0] + (i + 0.5) * h, lo[1] + (j + 0.5) * h, lo[2] + (k + 0.5) * h};
        bool in = false;
        for (std::size_t q = 0; q < r.size() && !in; ++q) {
          const double dx = p[0] - c[q][0], dy = p[1] - c[q][1], dz = p[2] - c[q][2];
          in = dx * dx + dy * dy + dz * dz < r[q] * r[q];
        }
        if (!in) continue;
        s0 += 1;
        for (int a = 0; a < 3; ++a) {
          s1[a] += p[a];
          for (int b = 0; b < 3; ++b) s2[a][b] += p[a] * p[b];
        }
      }
  const double cell = h * h * h;
  vol = s0 * cell;
  for (int a = 0; a < 3; ++a) com[a] = s1[a] / s0;
  double cov[3][3];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) cov[a][b] = (s2[a][b] - s0 * com[a] * com[b]) * cell;
  const double tr = cov[0][0] + cov[1][1] + cov[2][2];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) I[a][b] = (a == b ? tr : 0.0) - cov[a][b];
}

}  // namespace

std::string polygon_problem(const std::vector<Point2>& v) {
  const std::size_t n = v.size();
  if (n < 3) return fmt::format("an outline needs at least 3 vertices, it has {}", n);
  double ext = 0;
  for (const auto& p : v) ext = std::max({ext, std::fabs(p[0] - v[0][0]), std::fabs(p[1] - v[0][1])});
  for (std::size_t i = 0; i < n; ++i)
    if (v[i] == v[(i + 1) % n]) return fmt::format("vertices {} and {} coincide", i, (i + 1) % n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      if (j == i + 1 || (i == 0 && j == n - 1)) continue;  // neighbours share a vertex
      if (segments_meet(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]))
        return fmt::format("edges {} and {} cross or touch: the outline is not a simple polygon", i, j);
    }
  if (!(std::fabs(signed_area(v)) > 1e-12 * ext * ext)) return "the outline encloses no area";
  return {};
}

std::vector<Point2> counter_clockwise(std::vector<Point2> v) {
  if (signed_area(v) < 0) std::reverse(v.begin(), v.end());
  return v;
}

PlanarProps polygon_props(const std::vector<Point2>& vin) {
  const std::vector<Point2> v = counter_clockwise(vin);
  double a = 0, cx = 0, cy = 0, sxx = 0, syy = 0, sxy = 0;  // about the origin: integrals of x^2, y^2, xy
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double x0 = v[i][0], y0 = v[i][1], x1 = v[(i + 1) % v.size()][0], y1 = v[(i + 1) % v.size()][1];
    const double c = x0 * y1 - x1 * y0;
    a += c;
    cx += (x0 + x1) * c;
    cy += (y0 + y1) * c;
    sxx += (x0 * x0 + x0 * x1 + x1 * x1) * c;
    syy += (y0 * y0 + y0 * y1 + y1 * y1) * c;
    sxy += (x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0) * c;
  }
  PlanarProps p;
  p.area = 0.5 * a;
  p.centroid = {cx / (3 * a), cy / (3 * a)};
  p.iyy = sxx / 12 - p.area * p.centroid[0] * p.centroid[0];
  p.ixx = syy / 12 - p.area * p.centroid[1] * p.centroid[1];
  p.ixy = sxy / 24 - p.area * p.centroid[0] * p.centroid[1];
  return p;
}

double distance_to_outline(const std::vector<Point2>& v, const Point2& p) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < v.size(); ++i) d = std::min(d, segment_distance(p, v[i], v[(i + 1) % v.size()]));
  return d;
}

bool inside_polygon(const std::vector<Point2>& v, const Point2& p) {
  bool in = false;
  for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i++)
    if ((v[i][1] > p[1]) != (v[j][1] > p[1]) && p[0] < (v[j][0] - v[i][0]) * (p[1] - v[i][1]) / (v[j][1] - v[i][1]) + v[i][0]) in = !in;
  return in;
}

double polygon_min_width(const std::vector<Point2>& v, Point2* across) {
  const std::vector<Point2> h = convex_hull(v);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < h.size(); ++i) {
    const Point2& a = h[i];
    const Point2& b = h[(i + 1) % h.size()];
    const double len = std::hypot(b[0] - a[0], b[1] - a[1]);
    const Point2 n{-(b[1] - a[1]) / len, (b[0] - a[0]) / len};
    double w = 0;
    for (const auto& p : h) w = std::max(w, std::fabs((p[0] - a[0]) * n[0] + (p[1] - a[1]) * n[1]));
    if (w < best) {
      best = w;
      if (across) *across = n;
    }
  }
  return best;
}

PlanarProps disc_union_props(const std::vector<Point2>& c, const std::vector<double>& r) {
  // 8-point Gauss-Legendre on [-1, 1]
  static const double gx[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
                               0.1834346424956498,  0.5255324099163290,  0.7966664774136267,  0.9602898564975363};
  static const double gw[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
                               0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};
  const std::size_t n = r.size();
  double A = 0, Sx = 0, Sy = 0, Sxx = 0, Syy = 0, Sxy = 0;  // integrals of 1, x, y, x^2, y^2, xy
  for (std::size_t i = 0; i < n; ++i) {
    bool hidden = false;
    std::vector<std::pair<double, double>> cov;  // covered angle intervals of circle i, in [0, 2 pi)
    for (std::size_t j = 0; j < n && !hidden; ++j) {
      if (j == i) continue;
      const double dx = c[j][0] - c[i][0], dy = c[j][1] - c[i][1], d = std::hypot(dx, dy);
      if (d >= r[i] + r[j]) continue;
      const bool i_in_j = d + r[i] <= r[j], j_in_i = d + r[j] <= r[i];
      if (i_in_j && (!j_in_i || j < i)) hidden = true;  // of two equal circles the first is kept
      if (i_in_j || j_in_i) continue;
      const double phi = std::atan2(dy, dx);
      const double half = std::acos(std::clamp((r[i] * r[i] + d * d - r[j] * r[j]) / (2 * r[i] * d), -1.0, 1.0));
      double a = std::fmod(phi - half + 4 * kPi, 2 * kPi), b = a + 2 * half;
      if (b > 2 * kPi) {
        cov.push_back({a, 2 * kPi});
        cov.push_back({0.0, b - 2 * kPi});
      } else {
        cov.push_back({a, b});
      }
    }
    if (hidden) continue;
    std::sort(cov.begin(), cov.end());
    std::vector<std::pair<double, double>> open;  // the uncovered arcs
    double at = 0;
    for (const auto& iv : cov) {
      if (iv.first > at) open.push_back({at, iv.first});
      at = std::max(at, iv.second);
    }
    if (at < 2 * kPi) open.push_back({at, 2 * kPi});
    const double cx = c[i][0], cy = c[i][1], R = r[i];
    for (const auto& arc : open) {
      const int pieces = std::max(1, static_cast<int>(std::ceil((arc.second - arc.first) / (kPi / 8))));
      const double hw = 0.5 * (arc.second - arc.first) / pieces;
      for (int k = 0; k < pieces; ++k) {
        const double mid = arc.first + (2 * k + 1) * hw;
        for (int g = 0; g < 8; ++g) {
          const double t = mid + hw * gx[g], w = hw * gw[g];
          const double x = cx + R * std::cos(t), y = cy + R * std::sin(t);
          const double dxdt = -R * std::sin(t), dydt = R * std::cos(t);
          A += w * x * dydt;
          Sx += w * 0.5 * x * x * dydt;
          Sy -= w * 0.5 * y * y * dxdt;
          Sxx += w * x * x * x / 3.0 * dydt;
          Syy -= w * y * y * y / 3.0 * dxdt;
          Sxy += w * 0.5 * x * x * y * dydt;
        }
      }
    }
  }
  PlanarProps p;
  p.area = A;
  p.centroid = {Sx / A, Sy / A};
  p.iyy = Sxx - A * p.centroid[0] * p.centroid[0];
  p.ixx = Syy - A * p.centroid[1] * p.centroid[1];
  p.ixy = Sxy - A * p.centroid[0] * p.centroid[1];
  return p;
}

bool pebbles_connected(const std::vector<std::array<double, 3>>& c, const std::vector<double>& r, int dim) {
  const std::size_t n = r.size();
  std::vector<std::size_t> root(n);
  std::iota(root.begin(), root.end(), std::size_t{0});
  auto find = [&](std::size_t a) {
    while (root[a] != a) a = root[a] = root[root[a]];
    return a;
  };
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      double d2 = 0;
      for (int d = 0; d < dim; ++d) d2 += (c[i][d] - c[j][d]) * (c[i][d] - c[j][d]);
      if (d2 < (r[i] + r[j]) * (r[i] + r[j])) root[find(i)] = find(j);
    }
  for (std::size_t i = 1; i < n; ++i)
    if (find(i) != find(0)) return false;
  return true;
}

std::vector<Point2> random_convex_outline(int n, double c, double radius, std::uint64_t seed, long long index) {
  if (n < 3) throw std::runtime_error("random_convex_outline: at least 3 vertices");
  if (!(std::fabs(c) < 1.0)) throw std::runtime_error("random_convex_outline: |c| < 1");
  const auto id = static_cast<std::uint64_t>(index);
  std::vector<double> beta(n);
  double sum = 0;
  for (int k = 0; k < n; ++k) {
    const double b = hash_uniform(seed, id, 200 + static_cast<std::uint64_t>(k));
    beta[k] = 2 * kPi * (1 + (2 * b - 1) * c) / n;
    sum += beta[k];
  }
  // eq. 2 prints delta_k = sum_{i<k} theta_i for k >= 2 without alpha; the phase is added to every vertex here, so that
  // it turns the polygon (as a phase does) instead of moving its first vertex alone
  const double alpha = 0.5 * kPi * hash_uniform(seed, id, 199);
  std::vector<Point2> v(n);
  double delta = alpha;
  for (int k = 0; k < n; ++k) {
    v[k] = {radius * std::cos(delta), radius * std::sin(delta)};
    delta += beta[k] * (2 * kPi / sum);
  }
  return v;
}

std::vector<Point2> fit_outline(const std::vector<Point2>& v0, double unit_area) {
  const std::vector<Point2> v = counter_clockwise(v0);
  Point2 n{};
  const double w = polygon_min_width(v, &n);
  // rotate n onto y: x' = (x, y) . (n_y, -n_x), y' = (x, y) . n
  std::vector<Point2> out;
  for (const auto& p : v) out.push_back({(p[0] * n[1] - p[1] * n[0]) / w, (p[0] * n[0] + p[1] * n[1]) / w});
  if (unit_area > 0) {
    const double a = polygon_props(out).area, f = unit_area / a;
    for (auto& p : out) p[0] *= f;
    const double w2 = polygon_min_width(out);
    if (std::fabs(w2 - 1.0) > 1e-9)
      throw std::runtime_error(fmt::format("an area of {:g} at unit least width needs a stretch of {:g}, which makes the least width {:g}: give a larger "
                                           "unit_area or a more elongated outline",
                                           unit_area, f, w2));
  }
  return out;
}

double tangent_angle_deg(double a, double b, double s) {
  if (s >= a + b || s <= std::fabs(a - b)) return -1.0;
  // gamma: the angle at a crossing point between the two radii; the tangents' angle is 180 - gamma
  const double cg = std::clamp((a * a + b * b - s * s) / (2 * a * b), -1.0, 1.0);
  return 180.0 - std::acos(cg) * 180.0 / kPi;
}

BubblePack bubble_pack(const std::vector<Point2>& outline_in, double distance_deg, double ratio, int resolution, int max_pebbles) {
  const std::vector<Point2> v = counter_clockwise(outline_in);
  const double width = polygon_min_width(v);
  const double h = width / resolution;
  double lo[2] = {v[0][0], v[0][1]}, hi[2] = {v[0][0], v[0][1]};
  for (const auto& p : v)
    for (int d = 0; d < 2; ++d) lo[d] = std::min(lo[d], p[d]), hi[d] = std::max(hi[d], p[d]);
  const int nx = static_cast<int>(std::ceil((hi[0] - lo[0]) / h)), ny = static_cast<int>(std::ceil((hi[1] - lo[1]) / h));
  auto gx = [&](int i) { return lo[0] + (i + 0.5) * h; };
  auto gy = [&](int j) { return lo[1] + (j + 0.5) * h; };
  // grid points: inside (their distance to the outline) and not yet covered; per-row prefix sums of the uncovered
  std::vector<double> dist(static_cast<std::size_t>(nx) * ny, -1.0);
  std::vector<char> open(dist.size(), 0);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const Point2 p{gx(i), gy(j)};
      if (inside_polygon(v, p)) dist[j * nx + i] = distance_to_outline(v, p), open[j * nx + i] = 1;
    }
  std::vector<int> pre(static_cast<std::size_t>(nx + 1) * ny);
  auto prefix = [&] {
    for (int j = 0; j < ny; ++j) {
      pre[j * (nx + 1)] = 0;
      for (int i = 0; i < nx; ++i) pre[j * (nx + 1) + i + 1] = pre[j * (nx + 1) + i] + open[j * nx + i];
    }
  };
  auto open_in_disc = [&](double cx, double cy, double r) {
    long long cnt = 0;
    const int j0 = std::max(0, static_cast<int>(std::ceil((cy - r - lo[1]) / h - 0.5))), j1 = std::min(ny - 1, static_cast<int>(std::floor((cy + r - lo[1]) / h - 0.5)));
    for (int j = j0; j <= j1; ++j) {
      const double dy = gy(j) - cy, hw2 = r * r - dy * dy;
      if (hw2 < 0) continue;
      const double hw = std::sqrt(hw2);
      const int i0 = std::max(0, static_cast<int>(std::ceil((cx - hw - lo[0]) / h - 0.5))), i1 = std::min(nx - 1, static_cast<int>(std::floor((cx + hw - lo[0]) / h - 0.5)));
      if (i1 >= i0) cnt += pre[j * (nx + 1) + i1 + 1] - pre[j * (nx + 1) + i0];
    }
    return cnt;
  };
  BubblePack out;
  // the largest inscribed disc: the grid's best point, refined by a pattern search on the distance to the outline
  std::size_t best = 0;
  for (std::size_t k = 1; k < dist.size(); ++k)
    if (dist[k] > dist[best]) best = k;
  Point2 c0{gx(static_cast<int>(best % nx)), gy(static_cast<int>(best / nx))};
  double r0 = dist[best];
  for (double step = h; step > 1e-12 * width; step *= 0.5)
    for (bool moved = true; moved;) {
      moved = false;
      for (int k = 0; k < 4; ++k) {
        const Point2 p{c0[0] + (k == 0 ? step : k == 1 ? -step : 0), c0[1] + (k == 2 ? step : k == 3 ? -step : 0)};
        const double d = inside_polygon(v, p) ? distance_to_outline(v, p) : -1;
        if (d > r0) r0 = d, c0 = p, moved = true;
      }
    }
  out.r_max = r0;
  const double rmin = ratio * r0;
  const double phi_max = distance_deg;
  auto admissible = [&](const Point2& p, double r, double* worst, int* worst_k) {
    bool crosses = false;
    *worst = -1;
    for (std::size_t k = 0; k < out.r.size(); ++k) {
      const double s = std::hypot(p[0] - out.c[k][0], p[1] - out.c[k][1]);
      if (s >= r + out.r[k]) continue;
      if (s <= std::fabs(r - out.r[k])) return false;  // one inside the other
      const double phi = tangent_angle_deg(r, out.r[k], s);
      if (phi > phi_max * (1 + 1e-12)) return false;
      crosses = true;
      if (phi > *worst) *worst = phi, *worst_k = static_cast<int>(k);
    }
    return crosses;
  };
  auto place = [&](const Point2& p, double r) {
    out.c.push_back(p);
    out.r.push_back(r);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (open[j * nx + i] && std::hypot(gx(i) - p[0], gy(j) - p[1]) < r) open[j * nx + i] = 0;
    prefix();
  };
  place(c0, r0);
  long long inside = 0;
  for (double d : dist) inside += d >= 0;
  // a disc must add at least a thousandth of the outline's area: smaller gains are slivers along the outline
  const long long min_gain = std::max<long long>(1, inside / 1000);
  while (static_cast<int>(out.r.size()) < max_pebbles) {
    long long gain_best = 0;
    Point2 pb{};
    double rb = 0;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double d = dist[j * nx + i];
        if (d < rmin) continue;
        const double r = std::min(d, r0);
        const Point2 p{gx(i), gy(j)};
        double worst;
        int wk;
        if (!admissible(p, r, &worst, &wk)) continue;
        const long long g = open_in_disc(p[0], p[1], r);
        if (g > gain_best) gain_best = g, pb = p, rb = r;
      }
    if (gain_best < min_gain) break;
    // move the centre towards the disc it crosses most until they meet at exactly `distance`
    double worst;
    int wk = -1;
    admissible(pb, rb, &worst, &wk);
    const Point2 ck = out.c[wk];
    const double s0 = std::hypot(pb[0] - ck[0], pb[1] - ck[1]);
    const Point2 u{(pb[0] - ck[0]) / s0, (pb[1] - ck[1]) / s0};
    auto at = [&](double s, double* r) {
      const Point2 p{ck[0] + s * u[0], ck[1] + s * u[1]};
      const double d = inside_polygon(v, p) ? distance_to_outline(v, p) : -1;
      *r = std::min(d, r0);
      return p;
    };
    auto angle_at = [&](double s) {
      double r;
      at(s, &r);
      return r >= rmin ? tangent_angle_deg(r, out.r[wk], s) : -2.0;
    };
    double s_lo = s0, s_hi = s0;
    for (int k = 0; k < 64; ++k) {  // step towards ck until the angle exceeds `distance`
      s_lo -= h;
      const double a = angle_at(s_lo);
      if (a > phi_max || a < -1.5 || s_lo <= 0) break;
    }
    const double a_lo = angle_at(s_lo);
    if (s_lo > 0 && a_lo > phi_max) {
      for (int k = 0; k < 80; ++k) {
        const double m = 0.5 * (s_lo + s_hi);
        const double a = angle_at(m);
        if (a > phi_max || a < -1.5) s_lo = m;
        else s_hi = m;
      }
      double r;
      const Point2 p = at(s_hi, &r);
      double w2;
      int k2;
      if (r >= rmin && admissible(p, r, &w2, &k2)) pb = p, rb = r;
    }
    place(pb, rb);
  }
  out.covered_fraction = disc_union_props(out.c, out.r).area / polygon_props(v).area;
  return out;
}

ClumpTemplate make_template(const std::string& name, int dim, const std::vector<std::array<double, 3>>& centres, const std::vector<double>& radii,
                            const std::vector<Point2>& outline_in, bool mass_from_outline) {
  if (centres.empty() || centres.size() != radii.size()) throw std::runtime_error(fmt::format("template '{}': it has no pebbles", name));
  for (double r : radii)
    if (!(r > 0) || !std::isfinite(r)) throw std::runtime_error(fmt::format("template '{}': every pebble radius must be > 0", name));
  if (!pebbles_connected(centres, radii, dim))
    throw std::runtime_error(fmt::format("template '{}': its pebbles do not overlap into one body (some pebble, or group, touches none of the rest)", name));
  ClumpTemplate t;
  t.name = name;
  t.dim = dim;
  std::vector<Point2> outline;
  if (!outline_in.empty()) {
    if (dim != 2) throw std::runtime_error(fmt::format("template '{}': an outline is a 2D template's", name));
    const std::string bad = polygon_problem(outline_in);
    if (!bad.empty()) throw std::runtime_error(fmt::format("template '{}': {}", name, bad));
    outline = counter_clockwise(outline_in);
  } else if (mass_from_outline) {
    throw std::runtime_error(fmt::format("template '{}': mass from the outline needs an outline", name));
  }
  // least and largest width: the outline's when there is one
  double wmin, wmax;
  if (!outline.empty()) {
    wmin = polygon_min_width(outline);
    std::vector<std::array<double, 3>> vc;
    for (const auto& p : outline) vc.push_back({p[0], p[1], 0.0});
    wmax = pebble_widths(vc, std::vector<double>(vc.size(), 0.0), 2)[1];
    for (std::size_t i = 0; i < radii.size(); ++i) {
      const Point2 p{centres[i][0], centres[i][1]};
      if (!inside_polygon(outline, p) || distance_to_outline(outline, p) < radii[i] - 1e-9 * wmin)
        throw std::runtime_error(fmt::format("template '{}': pebble {} crosses the outline", name, i));
    }
  } else {
    const auto w = pebble_widths(centres, radii, dim);
    wmin = w[0], wmax = w[1];
  }
  const double s = 1.0 / wmin;
  std::vector<std::array<double, 3>> c(centres.size());
  std::vector<double> r(radii.size());
  for (std::size_t i = 0; i < radii.size(); ++i) {
    for (int d = 0; d < 3; ++d) c[i][d] = d < dim ? centres[i][d] * s : 0.0;
    r[i] = radii[i] * s;
  }
  for (auto& p : outline) p = {p[0] * s, p[1] * s};
  t.aspect_ratio = wmax / wmin;
  double com[3] = {0, 0, 0};
  if (dim == 2) {
    std::vector<Point2> pc;
    for (const auto& q : c) pc.push_back({q[0], q[1]});
    const PlanarProps u = disc_union_props(pc, r);
    const PlanarProps m = mass_from_outline ? polygon_props(outline) : u;
    t.volume = m.area;
    com[0] = m.centroid[0], com[1] = m.centroid[1];
    t.inertia = {m.polar(), 0.0, 0.0};
    t.mass_from = mass_from_outline ? "outline" : "pebbles";
    if (!outline.empty()) t.covered_fraction = u.area / polygon_props(outline).area;
    for (auto& q : c) q = {q[0] - com[0], q[1] - com[1], 0.0};
    for (auto& p : outline) p = {p[0] - com[0], p[1] - com[1]};
    t.outline = outline;
    for (double ri : r) t.pebble_volume += kPi * ri * ri;
  } else {
    double vol, I[3][3];
    sphere_union_props(c, r, 200, vol, com, I);
    double l[3], E[3][3];
    symmetric_eigen3(I, l, E);
    // a right-handed principal frame
    const double det = E[0][0] * (E[1][1] * E[2][2] - E[1][2] * E[2][1]) - E[0][1] * (E[1][0] * E[2][2] - E[1][2] * E[2][0]) +
                       E[0][2] * (E[1][0] * E[2][1] - E[1][1] * E[2][0]);
    if (det < 0)
      for (int k = 0; k < 3; ++k) E[k][2] = -E[k][2];
    t.volume = vol;
    t.inertia = {l[0], l[1], l[2]};
    for (auto& q : c) {
      const double d[3] = {q[0] - com[0], q[1] - com[1], q[2] - com[2]};
      for (int a = 0; a < 3; ++a) q[a] = E[0][a] * d[0] + E[1][a] * d[1] + E[2][a] * d[2];
    }
    for (double ri : r) t.pebble_volume += 4.0 / 3.0 * kPi * ri * ri * ri;
  }
  t.offset = c;
  t.radius = r;
  t.min_radius = *std::min_element(r.begin(), r.end());
  t.max_radius = *std::max_element(r.begin(), r.end());
  for (std::size_t i = 0; i < r.size(); ++i)
    t.bounding_radius = std::max(t.bounding_radius, std::sqrt(c[i][0] * c[i][0] + c[i][1] * c[i][1] + c[i][2] * c[i][2]) + r[i]);
  return t;
}

ClumpTemplate two_disc_template(const std::string& name, int dim, double radius_ratio, double spacing) {
  if (!(radius_ratio > 0 && radius_ratio <= 1)) throw std::runtime_error(fmt::format("template '{}': radius_ratio must be in (0, 1]", name));
  const double d = spacing * (1 + radius_ratio);
  if (!(spacing < 1) || !(d > 1 - radius_ratio))
    throw std::runtime_error(fmt::format("template '{}': spacing must be in ({:g}, 1): the discs overlap and the smaller is not inside the larger", name,
                                         (1 - radius_ratio) / (1 + radius_ratio)));
  return make_template(name, dim, {{0.0, 0.0, 0.0}, {d, 0.0, 0.0}}, {1.0, radius_ratio}, {}, false);
}

}  // namespace rd
