// The roller machine's step where the particles are (kernels/machine.hpp's equations; IEngine::machine_set,
// machine_pre, machine_post). A host space runs it on the host's copy. A device (or EngineConfig::machine_kernel)
// also runs it on its own copy in a one-thread kernel: the first half there poses the machine's wall on the
// device, the second half reads the wall's load summed on the device, and only the state comes back, with the
// step's displacement check (the deferred schedule), so a step sends nothing and copies one StepReport (issue 15
// item 5). The host's copy runs the same first half, for its
// mirror of the wall (the near-wall mask's travel, the list's wall speed), and takes the device's state after the
// second half.
#pragma once
#include "kernels/machine.hpp"
#include "kernels/measure.hpp"
#include "kernels/state.hpp"
#include "kernels/walls.hpp"

namespace rd {

// Whether the machine steps in a kernel on its own copy (always on a device).
template <class Space> bool machine_in_kernel(const EngineConfig& cfg) {
  return cfg.machine_kernel || !host_reaches<Space>;
}

template <int D, class Space, class F> void machine_set(EngineData<D, Space, F>& e, const MachineParams& P, const MachineState& S) {
  auto& M = e.machines;
  ++M.copies;
  M.copied_bytes += static_cast<long long>(sizeof(MachineParams) + sizeof(StepReport));  // (what is sent: the state in its report)
  if (!machine_in_kernel<Space>(e.cfg)) return;
  if (M.params.extent(0) < 1) {
    M.params = decltype(M.params)("rd::machine_params", 1);
    M.state = decltype(M.state)("rd::machine_state", 1);
  }
  MachineParams p = P;
  StepReport s;
  s.machine = S;
  Kokkos::deep_copy(Kokkos::subview(M.params, 0), Kokkos::View<MachineParams, Kokkos::HostSpace, Kokkos::MemoryTraits<Kokkos::Unmanaged>>(&p));
  Kokkos::deep_copy(Kokkos::subview(M.state, 0), Kokkos::View<StepReport, Kokkos::HostSpace, Kokkos::MemoryTraits<Kokkos::Unmanaged>>(&s));
}

template <int D, class Space, class F>
void machine_pre(EngineData<D, Space, F>& e, const MachineParams& P, MachineState& S, double x, double vx, int pass) {
  machine_pre_step(P, S, x, vx, pass);
  double pos[3], vel[3], om[3];
  machine_pose(P, S, pos, vel, om);
  pose_wall(e.walls.host(P.wall), pos, vel, om, S.angle, e.time);
  const auto& M = e.machines;
  if (!machine_in_kernel<Space>(e.cfg)) return;
  auto mp = M.params;
  auto ms = M.state;
  auto walls = e.walls.dev;
  const int w = P.wall;
  const double now = e.time;
  Kokkos::parallel_for(
      "rd::machine_pre", Kokkos::RangePolicy<Space>(0, 1), KOKKOS_LAMBDA(const int) {
        MachineState& s = ms(0).machine;
        machine_pre_step(mp(0), s, x, vx, pass);
        double p3[3], v3[3], o3[3];
        machine_pose(mp(0), s, p3, v3, o3);
        pose_wall(walls(w), p3, v3, o3, s.angle, now);
      });
}

template <int D, class Space, class F>
void machine_post(EngineData<D, Space, F>& e, const MachineParams& P, MachineState& S, double exc, bool vibrating) {
  auto& M = e.machines;
  auto& L = e.pairs;
  ++M.copies;
  M.copied_bytes += static_cast<long long>(sizeof(StepReport));
  const double now = e.time;
  const bool loaded = e.record_walls;
  // the deferred schedule's check of this step comes back with the state (PairList::pending; engine_impl.hpp step_begin_deferred)
  const bool take = L.pending && !L.delivered;
  typename BlockSum<Space>::Total total;
  if (loaded) total = sum_by_id_in_place<6>(e, "rd::machine_load", wall_load_term(e, P.wall));
  if (!machine_in_kernel<Space>(e.cfg)) {
    double load[6] = {0, 0, 0, 0, 0, 0};
    for (int k = 0; k < 6 && loaded; ++k) load[k] = total(k);
    machine_post_step(P, S, exc, load, vibrating, now);
    if (take) {
      Kokkos::deep_copy(L.delivered_t, L.check);  // (a host space: no copy, as a device's comes with the state)
      L.delivered = true;
    }
    return;
  }
  auto mp = M.params;
  auto ms = M.state;
  auto chk = L.check;
  Kokkos::parallel_for(
      "rd::machine_post", Kokkos::RangePolicy<Space>(0, 1), KOKKOS_LAMBDA(const int) {
        double load[6];
        for (int k = 0; k < 6; ++k) load[k] = loaded ? total(k) : 0.0;
        machine_post_step(mp(0), ms(0).machine, exc, load, vibrating, now);
        ms(0).check = take ? chk() : 0.0;
      });
  StepReport r;
  Kokkos::deep_copy(Kokkos::View<StepReport, Kokkos::HostSpace, Kokkos::MemoryTraits<Kokkos::Unmanaged>>(&r), Kokkos::subview(ms, 0));
  S = r.machine;
  if (take) {
    L.delivered_t = r.check;
    L.delivered = true;
  }
}

}  // namespace rd
