#include "core/measurements.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace rd {

namespace {
constexpr double kHuge = 1e300;
}

double relative_density(double n3d, double e_min, double e_max) {
  const double e = n3d / (1.0 - n3d);
  return (e_max - e) / (e_max - e_min);
}
// eq. 9 solved for n_3d: the 3D porosity a 2D run stands for
double porosity_3d_from_2d(double n2) { return (std::sqrt(0.0625 + 1.68 * n2) - 0.25) / 0.84; }
double porosity_2d_from_3d(double n3) { return 0.42 * n3 * n3 + 0.25 * n3; }

std::vector<std::pair<int, int>> stress_components(int dim) {
  if (dim == 2) return {{0, 0}, {1, 1}, {0, 1}};
  return {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
}

Box column_region(const EngineConfig& ec, const std::array<double, 2>& x, const std::array<double, 2>& y) {
  Box b;
  b.lo = ec.domain_lo;
  b.hi = ec.domain_hi;
  b.lo[0] = x[0];
  b.hi[0] = x[1];
  if (ec.dim == 3) {
    b.lo[1] = y[0];
    b.hi[1] = y[1];
  }
  return b;
}

std::vector<RegionStats> measure_regions(IEngine& e, const std::vector<MeasureSpec>& measures) {
  std::vector<Region> all;
  for (const MeasureSpec& m : measures) all.insert(all.end(), m.regions.begin(), m.regions.end());
  std::vector<RegionStats> out;
  for (std::size_t k = 0; k < all.size(); k += kMaxBoxes) {
    const std::vector<Region> part(all.begin() + k, all.begin() + std::min(all.size(), k + kMaxBoxes));
    const auto st = e.region_stats(part);
    out.insert(out.end(), st.begin(), st.end());
  }
  return out;
}

LayerPorosity layer_porosities(IEngine& e, const LayersSpec& sp) {
  const EngineConfig& ec = e.config();
  const int V = ec.dim - 1;
  const Box region = column_region(ec, sp.x, sp.y);
  const int ncol = std::max(1, static_cast<int>(std::floor((sp.x[1] - sp.x[0]) / sp.column_width)));
  std::vector<Box> cols;
  for (int c = 0; c < ncol; ++c) {
    Box b = region;
    b.lo[0] = sp.x[0] + (sp.x[1] - sp.x[0]) * c / ncol;
    b.hi[0] = sp.x[0] + (sp.x[1] - sp.x[0]) * (c + 1) / ncol;
    cols.push_back(b);
  }
  double sum = 0.0;
  int used = 0;
  for (std::size_t k = 0; k < cols.size(); k += kMaxBoxes) {
    const std::vector<Box> part(cols.begin() + k, cols.begin() + std::min(cols.size(), k + kMaxBoxes));
    for (const BoxStats& b : e.box_stats(part, true))
      if (b.count > 0) {
        sum += b.top;
        ++used;
      }
  }
  const double top = used > 0 ? sum / used : sp.bottom;
  std::vector<Box> bands;
  for (int k = 0; k < sp.bands; ++k) {
    Box b = region;
    b.lo[V] = sp.bottom + (top - sp.bottom) * k / sp.bands;
    b.hi[V] = sp.bottom + (top - sp.bottom) * (k + 1) / sp.bands;
    bands.push_back(b);
  }
  LayerPorosity out{top, std::vector<double>(sp.bands, 1.0), {}};
  if (e.num_bodies() > 0) out.pebbles = out.porosity;
  if (top > sp.bottom) {
    out.porosity = e.layer_porosity(bands);
    if (e.num_bodies() > 0) out.pebbles = e.layer_porosity(bands, true);
  }
  return out;
}

LayerPorosity bed_layer_porosities(IEngine& e, const Scene& s) {
  LayersSpec sp;
  if (s.layers) {
    sp = *s.layers;
  } else {
    const EngineConfig& ec = e.config();
    const int V = ec.dim - 1;
    sp.x = {kHuge, -kHuge};
    sp.y = {kHuge, -kHuge};
    sp.bottom = kHuge;
    double rmax = 0.0;
    for (const auto& g : ec.blocks) {
      sp.x = {std::min(sp.x[0], g.lo[0]), std::max(sp.x[1], g.hi[0])};
      if (ec.dim == 3) sp.y = {std::min(sp.y[0], g.lo[1]), std::max(sp.y[1], g.hi[1])};
      sp.bottom = std::min(sp.bottom, g.lo[V]);
      rmax = std::max(rmax, g.rmax());
    }
    sp.bands = 1;
    sp.column_width = std::min(4.0 * rmax, sp.x[1] - sp.x[0]);
  }
  return layer_porosities(e, sp);
}

double mean_of(const std::vector<double>& v) {
  double m = 0.0;
  for (double p : v) m += p;
  return v.empty() ? 1.0 : m / static_cast<double>(v.size());
}

double bed_porosity(IEngine& e, const Scene& s) { return mean_of(bed_layer_porosities(e, s).porosity); }

void SettlementLayers::place(IEngine& e, const SettlementSpec& sp, const std::string& scene_path) {
  const EngineConfig& ec = e.config();
  const int V = ec.dim - 1;
  const Box region = column_region(ec, sp.x, sp.y);
  e.set_reference();
  const BoxStats all = e.box_stats({region})[0];
  if (all.count == 0)
    throw SceneError(fmt::format("{}: key 'settlement.x': no particle lies in the settlement region when the roller is placed", scene_path));
  layers.clear();
  for (double d : sp.depths) {
    Box b = region;
    b.hi[V] = d == 0.0 ? all.top : all.top - d + 0.5 * sp.thickness;
    b.lo[V] = d == 0.0 ? all.top - sp.thickness : all.top - d - 0.5 * sp.thickness;
    layers.push_back(b);
  }
  top = all.top;
}

std::vector<double> SettlementLayers::now(IEngine& e) const {
  const int V = e.config().dim - 1;
  std::vector<double> out;
  for (const BoxStats& b : e.box_stats(layers)) out.push_back(-b.displacement[V]);
  return out;
}

}  // namespace rd
