// Every time series a run writes (/series/<name>, core/io/README.md): one fill function each, which names each
// column (units, description) and gives its value in the same call (core/recorder.hpp). A new column is one
// add() here; a new series is one function here plus its declare and append where the run produces it.
#pragma once
#include <vector>

#include "core/energy_ledger.hpp"
#include "core/grain_mesh.hpp"
#include "core/measurements.hpp"
#include "core/readings.hpp"
#include "core/recorder.hpp"
#include "core/roller.hpp"
#include "core/scene.hpp"
#include "kernels/engine.hpp"

namespace rd::series {

// /series/energy: energy bookkeeping of the particles.
void energy(Row& r, double t, long long step, bool deposition, const EnergyReport& e, const EnergyLedger& l);
// /series/walls: force of the particles on each wall.
void walls(Row& r, double t, int dim, const std::vector<double>& wall_forces /* nwalls x 3 */);
// /series/layers: the moving top and the porosity of each band ([layers]).
void layers(Row& r, double t, int dim, const LayersSpec& spec, const LayerPorosity& lp);
// /series/regions: every measurement circle / sphere of [[measure]], in scene order.
// clumps: the pebble-sum porosity beside each porosity
void regions(Row& r, double t, int dim, const std::vector<MeasureSpec>& measures, const std::vector<RegionStats>& stats, bool clumps);
// /series/machine: the roller's state, loads and works.
void machine(Row& r, const RollerRecord& m);

// /series/readings: a vibrating drum's CMV, RMV, k_s, F_s both ways and operating mode per pass (core/readings.hpp).
void readings(Row& r, int dim, const PassReadings& p);

// /series/passes: one row per pass (leg) of the roller.
struct PassRow {
  int pass = 0;
  double t_start = 0, t_end = 0, work_excitation = 0, work_drive = 0, work_gravity = 0, bed_dissipated = 0, sinkage = 0;
};
void passes(Row& r, const PassRow& p);

// /series/settlement: mean settlement of each [settlement] layer after each pass.
void settlement(Row& r, const SettlementSpec& spec, double passes, double t, const std::vector<double>& settlement);
// /series/relative_settlement: seed 000 eq. 10 per layer after each pass.
void relative_settlement(Row& r, const SettlementSpec& spec, double passes, const std::vector<double>& ratio);

// /series/gradation: one row per size interval of every gradation block (seed 002 eq. 1-4), smallest first.
void gradation(Row& r, int block, const GradationInterval& iv);
// /series/psd: % passing at every kept sieve of every gradation block, the table's and the generated one.
void psd(Row& r, int block, const PsdRow& p);
// /series/placement: one row per dense block (core/specimen.hpp).
void placement(Row& r, int block, const PlacementReport& p);
// /series/tamping: one row per tamped stage ([tamping], core/specimen.hpp).
void tamping(Row& r, const TampingReport& t);
// /series/cracks: one row per bond when it broke (bond k of the snapshot): time, place, the particles' ids and the mode
void crack(Row& r, const BondSnapshot& b, long long k);
// /series/fragments: one row per fragment, the grains as meshed (stage 0) then the fragments at the end (stage 1)
void fragment(Row& r, int stage, const FragmentSize& f);

}  // namespace rd::series
