// The run's measurements, over the engine's pure queries: [[measure]] circles / spheres, [layers] with their
// moving top, [settlement] layers, and the porosity conversions and relative density the seeds use.
#pragma once
#include <array>
#include <utility>
#include <vector>

#include "core/scene.hpp"
#include "kernels/engine.hpp"

namespace rd {

// Seed 001 eq. 9, both ways: n_2d = 0.42 n_3d^2 + 0.25 n_3d.
double porosity_3d_from_2d(double n2d);
double porosity_2d_from_3d(double n3d);
// Relative density (seed 004 sec. 4.4): (e_max - e) / (e_max - e_min) with the void ratio e = n / (1 - n).
double relative_density(double n3d, double e_min, double e_max);
// The stress components a series records: xx, yy, xy (2D); xx, yy, zz, xy, xz, yz (3D).
std::vector<std::pair<int, int>> stress_components(int dim);

// The full height of the domain over a horizontal extent (x, and y in 3D).
Box column_region(const EngineConfig& ec, const std::array<double, 2>& x, const std::array<double, 2>& y);

// Every circle / sphere of the scene's [[measure]] rows, in scene order (in chunks of kMaxBoxes).
std::vector<RegionStats> measure_regions(IEngine& e, const std::vector<MeasureSpec>& measures);
// [layers]: the moving top (mean over columns of their highest particle top, by present position), then the
// porosity of each band between layers.bottom and the top.
// With clumps, `pebbles` holds the pebble-sum porosities beside (a clump's overlaps counted twice); else empty.
struct LayerPorosity {
  double top = 0.0;
  std::vector<double> porosity, pebbles;
};
LayerPorosity layer_porosities(IEngine& e, const LayersSpec& spec);

// The bed's porosity (2D: of the plane) at rest: the mean of the [layers] bands when the scene has them, else of
// one band over the blocks' horizontal extent from their lowest region bottom to the moving top (columns 4 r_max
// wide).
double bed_porosity(IEngine& e, const Scene& s);
// The bands bed_porosity averages, with the pebble-sum ones beside when the bed has clumps.
LayerPorosity bed_layer_porosities(IEngine& e, const Scene& s);
double mean_of(const std::vector<double>& v);  // 1 (no solid) when empty

// [settlement]: layers at the given depths below the region's top when the roller is placed, selected by the
// particles' reference positions (set by place()), and their mean downward displacement since.
struct SettlementLayers {
  std::vector<Box> layers;
  double top = 0.0;  // m, the region's highest particle top at placement
  // Sets the engine's reference; throws SceneError naming scene_path when no particle lies in the region.
  void place(IEngine& e, const SettlementSpec& spec, const std::string& scene_path);
  std::vector<double> now(IEngine& e) const;  // m, downward positive, one value per depth
};

}  // namespace rd
