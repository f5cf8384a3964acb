// Save and load of everything that carries over between steps, as named raw blocks (EngineState): a load into
// an engine of the same build, kernel and configuration continues bitwise identically. The per-particle
// arrays come from Particles::for_each_array (the same list the re-sort uses); scratch arrays of the list build
// are saved too (cheap next to the pair data, and nothing is left to reason about). A new member that carries
// over between steps is added to visit_state() (or to for_each_array), nowhere else.
#pragma once
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "kernels/state.hpp"

namespace rd {

template <int D, class Space, class F, class Fn> void visit_state(EngineData<D, Space, F>& e, Fn&& fn) {
  fn("n", e.p.n);
  fn("step", e.step);
  fn("time", e.time);
  fn("gravity", e.gravity);
  fn("alpha", e.alpha);
  fn("forces_valid", e.forces_valid);
  fn("has_particles", e.has_particles);
  fn("record_walls", e.record_walls);
  fn("table", e.table);
  fn("walls", e.walls.host);
  e.p.for_each_array(fn);
  fn("index_of_id", e.p.index_of_id);
  fn("nbodies", e.bodies.n);
  e.bodies.for_each_array(fn);
  fn("nbonds", e.bonds.n);
  e.bonds.for_each_array(fn);
  auto& L = e.pairs;
  fn("grid", L.grid);
  fn("ncells", L.ncells);
  fn("nlarge", L.nlarge);
  fn("rebuilds", L.rebuilds);
  fn("until_check", L.until_check);
  fn("check_interval", L.interval);
  fn("checks", L.checks);
  fn("dangerous", L.dangerous);
  fn("wall_speed", L.wall_speed);
  fn("npairs", L.npairs);
  fn("old_npairs", L.old_npairs);
  fn("xref", L.xref);
  fn("cell_of", L.cell_of);
  fn("cell_start", L.cell_start);
  fn("cell_fill", L.cell_fill);
  fn("cell_list", L.cell_list);
  fn("perm", L.perm);
  fn("row_ptr", L.row_ptr);
  fn("old_row_ptr", L.old_row_ptr);
  fn("partner", L.partner);
  fn("owner", L.owner);
  fn("inc_ptr", L.inc_ptr);
  fn("inc", L.inc);
  fn("partner_id", L.partner_id);
  fn("old_partner_id", L.old_partner_id);
  fn("hist_s", L.hist_s);
  fn("old_hist_s", L.old_hist_s);
  fn("pair_r", L.result);
  fn("hist_r", L.hist_r);
  fn("old_hist_r", L.old_hist_r);
  fn("hist_d", L.hist_d);
  fn("old_hist_d", L.old_hist_d);
  fn("pair_aux", L.aux);
}

template <class T> constexpr bool is_view_v = Kokkos::is_view<T>::value;

template <int D, class Space, class F> EngineState save_state(EngineData<D, Space, F>& e, const std::string& kernel) {
  EngineState st;
  st.kernel = kernel;
  st.dim = D;
  visit_state(e, [&](const char* name, auto& m) {
    using T = std::remove_cv_t<std::remove_reference_t<decltype(m)>>;
    StateBlock b;
    if constexpr (is_view_v<T>) {
      auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), m);
      for (int r = 0; r < 3; ++r) b.extents[r] = static_cast<long long>(m.extent(r));
      b.bytes.resize(h.span() * sizeof(typename T::value_type));
      if (!b.bytes.empty()) std::memcpy(b.bytes.data(), h.data(), b.bytes.size());
    } else {
      static_assert(std::is_trivially_copyable_v<T>);
      b.bytes.resize(sizeof(T));
      std::memcpy(b.bytes.data(), &m, sizeof(T));
    }
    st.blocks.emplace_back(name, std::move(b));
  });
  return st;
}

// Throws std::runtime_error if the state is from another kernel or dimension or lacks a block.
template <int D, class Space, class F> void load_state(EngineData<D, Space, F>& e, const EngineState& st, const std::string& kernel) {
  if (st.kernel != kernel || st.dim != D)
    throw std::runtime_error("engine: saved state is of kernel " + st.kernel + " (" + std::to_string(st.dim) + "D), this engine runs " + kernel +
                             " (" + std::to_string(D) + "D)");
  std::size_t k = 0;
  visit_state(e, [&](const char* name, auto& m) {
    using T = std::remove_cv_t<std::remove_reference_t<decltype(m)>>;
    if (k >= st.blocks.size() || st.blocks[k].first != name) throw std::runtime_error(std::string("engine: saved state lacks block ") + name);
    const StateBlock& b = st.blocks[k++].second;
    if constexpr (is_view_v<T>) {
      constexpr int dyn = static_cast<int>(T::rank_dynamic);
      const std::string label = std::string("rd::") + name;
      if constexpr (dyn == 1) m = T(Kokkos::ViewAllocateWithoutInitializing(label), b.extents[0]);
      else m = T(Kokkos::ViewAllocateWithoutInitializing(label), b.extents[0], b.extents[1]);
      auto h = Kokkos::create_mirror_view(m);
      if (b.bytes.size() != h.span() * sizeof(typename T::value_type))
        throw std::runtime_error(std::string("engine: saved state block ") + name + " has the wrong size");
      if (!b.bytes.empty()) std::memcpy(h.data(), b.bytes.data(), b.bytes.size());
      Kokkos::deep_copy(m, h);
    } else {
      if (b.bytes.size() != sizeof(T)) throw std::runtime_error(std::string("engine: saved state block ") + name + " has the wrong size");
      std::memcpy(&m, b.bytes.data(), sizeof(T));
    }
  });
  e.walls.near = typename ViewTypes<D, Space>::template V1<unsigned>("rd::wall_near", e.p.n);
  e.walls.near_valid = false;
  // keep walls.host the mirror of walls.dev (the same memory on a host space)
  const auto loaded = e.walls.host;
  e.walls.dev = typename ViewTypes<D, Space>::template V1<WallDev>("rd::walls", loaded.extent(0));
  e.walls.host = Kokkos::create_mirror_view(e.walls.dev);
  Kokkos::deep_copy(e.walls.host, loaded);
  e.walls.push();
}

}  // namespace rd
