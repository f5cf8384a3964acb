// The rows the run loop writes, shared by core/simulation.cpp and core/simulation_machine.cpp (private to them).
#pragma once
#include <string>
#include <vector>

#include "core/measurements.hpp"
#include "core/recorder.hpp"
#include "core/series.hpp"
#include "core/simulation.hpp"

namespace rd {

template <class Fill> void Simulation::emit(const std::string& name, Fill&& fill) {
  if (out_) append_row(out_->h5(), name, fill);
  if (!opt_.keep_series) return;
  SeriesTable& t = kept_[name];
  if (t.columns.empty()) {
    Row r(true);
    fill(r);
    t.columns = r.columns();
  }
  t.rows.push_back(row_values(fill));
}

// The [layers] and [[measure]] rows of the present state, as each(series name, fill): "layers" and "regions",
// written at every series row and, prefixed "pass_", at every pass's end.
template <class Each> void Simulation::measures_now(Each&& each) {
  const double t = engine_->time();
  const int dim = scene_.engine.dim;
  if (scene_.layers) {
    const LayerPorosity lp = layer_porosities(*engine_, *scene_.layers);
    each(std::string("layers"), [&](Row& r) { series::layers(r, t, dim, *scene_.layers, lp); });
  }
  if (!scene_.measures.empty()) {
    const std::vector<RegionStats> stats = measure_regions(*engine_, scene_.measures);
    each(std::string("regions"), [&](Row& r) { series::regions(r, t, dim, scene_.measures, stats, engine_->num_bodies() > 0); });
  }
}

}  // namespace rd
