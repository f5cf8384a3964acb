// Save and load of everything that carries over between steps, as named raw blocks (EngineState): a load into
// an engine of the same build, kernel and configuration continues bitwise identically. The per-particle
// arrays come from Particles::for_each_array (the same list the re-sort uses); scratch arrays of the list build
// are saved too (cheap next to the pair data, and nothing is left to reason about). A new member that carries
// over between steps is added to visit_state() (or to for_each_array), nowhere else.
#pragma once
#include <algorithm>
#include <cmath>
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

// A loaded state is checked before any kernel reads it (a state file with a valid checksum may still be hostile):
// every count against the arrays it indexes, every index against the range it points into. Device reductions.
template <class Space, class V> long long count_outside(const V& v, long long count, long long lo, long long hi) {
  if (count <= 0) return 0;
  long long bad = 0;
  Kokkos::parallel_reduce(
      "rd::state_check_range", Kokkos::RangePolicy<Space>(0, count),
      KOKKOS_LAMBDA(const long long k, long long& b) {
        const long long x = static_cast<long long>(v(k));
        b += (x < lo || x >= hi) ? 1 : 0;
      },
      bad);
  return bad;
}
template <class Space, class V> long long count_descents(const V& v, long long count) {  // k with v(k) > v(k + 1)
  if (count <= 1) return 0;
  long long bad = 0;
  Kokkos::parallel_reduce(
      "rd::state_check_order", Kokkos::RangePolicy<Space>(0, count - 1), KOKKOS_LAMBDA(const long long k, long long& b) { b += v(k) > v(k + 1) ? 1 : 0; },
      bad);
  return bad;
}
template <class V> long long last_of(const V& v) {
  long long x = 0;
  typename V::value_type h;
  Kokkos::deep_copy(h, Kokkos::subview(v, v.extent(0) - 1));
  x = static_cast<long long>(h);
  return x;
}

// "" when the loaded state is consistent, else what is wrong with it.
template <int D, class Space, class F> std::string loaded_state_problem(EngineData<D, Space, F>& e) {
  using std::to_string;
  const long long n = e.p.n;
  if (n < 0 || n > (1ll << 30)) return "particle count " + to_string(n);
  std::string why;
  auto need = [&](bool ok, const std::string& what) {
    if (!ok && why.empty()) why = what;
  };
  const std::size_t un = static_cast<std::size_t>(n);
  const int nwall = e.walls.n;
  e.p.for_each_array([&](const char* name, auto& v) {
    const std::string a = name;
    const bool optional = a == "x0" || a == "body" || a == "offset" || a == "solid" || a == "nvert" || a == "vert" || a == "angle" || a == "bond_slot";
    need(v.extent(0) == un || (optional && v.extent(0) == 0), "array " + a + " has " + to_string(v.extent(0)) + " rows for " + to_string(n) + " particles");
    if (a.rfind("wall_", 0) == 0 && static_cast<int>(std::decay_t<decltype(v)>::rank) > 2)
      need(static_cast<int>(v.extent(1)) >= std::max(nwall, 1), "array " + a + " has fewer columns than the " + to_string(nwall) + " walls");
  });
  need(e.p.index_of_id.extent(0) == un, "index_of_id has the wrong length");
  need(static_cast<int>(e.walls.host.extent(0)) == std::max(nwall, 1), "the state has " + to_string(e.walls.host.extent(0)) + " wall rows, the scene " + to_string(nwall) + " walls");
  need(static_cast<long long>(e.table.extent(0)) == static_cast<long long>(e.nmat) * e.nmat, "the contact table is not the scene's " + to_string(e.nmat) + " materials squared");
  if (!why.empty()) return why;
  // small host tables: the contact laws and the walls
  auto table = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), e.table);
  for (std::size_t k = 0; k < table.extent(0); ++k) {
    const ContactParams& c = table(k);
    need((c.model == NormalModel::linear || c.model == NormalModel::hertz_mindlin) &&
             (c.damping == DampingForm::ratio || c.damping == DampingForm::per_mass) && c.dashpot_mode >= 0 && c.dashpot_mode <= 3,
         "contact table entry " + to_string(k) + " has an unknown model, damping form or dashpot mode");
  }
  for (int w = 0; w < nwall; ++w) {
    const WallDev& d = e.walls.host(w);
    need(d.type >= 0 && d.type <= 3 && d.nvert >= 0 && d.nvert <= kMaxBodyVertices && d.material >= 0 && d.material < e.nmat,
         "wall " + to_string(w) + " has an unknown type, vertex count or material");
  }
  if (!why.empty()) return why;
  // particle indices
  need(count_outside<Space>(e.p.id, n, 0, n) == 0, "particle ids outside 0 .. n-1");
  need(count_outside<Space>(e.p.index_of_id, n, 0, n) == 0, "index_of_id outside 0 .. n-1");
  if (!why.empty()) return why;
  {
    long long bad = 0;
    auto id = e.p.id;
    auto ix = e.p.index_of_id;
    Kokkos::parallel_reduce(
        "rd::state_check_ids", Kokkos::RangePolicy<Space>(0, n), KOKKOS_LAMBDA(const long long i, long long& b) { b += ix(id(i)) == i ? 0 : 1; }, bad);
    need(bad == 0, "index_of_id is not the inverse of the ids");
  }
  need(count_outside<Space>(e.p.material, n, 0, e.nmat) == 0, "a particle's material outside the scene's " + to_string(e.nmat));
  need(count_outside<Space>(e.p.wall_mask, n, 0, nwall >= 32 ? (1ll << 32) : (1ll << nwall)) == 0, "a wall mask names a wall the scene lacks");
  const long long nb = e.bodies.n, nbond = e.bonds.n;
  need(nb >= 0 && nb <= n && nbond >= 0 && nbond <= 8 * n, "body or bond count out of range");
  if (!why.empty()) return why;
  if (e.p.body.extent(0) == un) need(count_outside<Space>(e.p.body, n, -1, nb) == 0, "a pebble's body outside 0 .. bodies-1");
  {  // flags: the known bits; a pebble (moved by its body) needs one (found by rollerdem_fuzz: a segfault in the kick)
    long long bad = 0;
    auto fl = e.p.flags;
    auto body = e.p.body;
    const bool has_body = e.p.body.extent(0) == un;
    Kokkos::parallel_reduce(
        "rd::state_check_flags", Kokkos::RangePolicy<Space>(0, n),
        KOKKOS_LAMBDA(const long long i, long long& b) {
          const unsigned f = fl(i);
          b += (f & ~(kFlagFixed | kFlagNoRotation | kFlagPebble)) ? 1 : 0;
          if (f & kFlagPebble) b += (!has_body || body(i) < 0) ? 1 : 0;
        },
        bad);
    need(bad == 0, "a particle's flags are unknown, or name it a pebble without a body");
  }
  if (e.p.nvert.extent(0) == un) {
    long long bad = 0;
    auto nv = e.p.nvert;
    Kokkos::parallel_reduce(
        "rd::state_check_nvert", Kokkos::RangePolicy<Space>(0, n),
        KOKKOS_LAMBDA(const long long i, long long& b) { b += (nv(i) == 0 || (nv(i) >= 3 && nv(i) <= kMaxPolygonVertices)) ? 0 : 1; }, bad);
    need(bad == 0, "a polygon's vertex count outside 3 .. " + to_string(kMaxPolygonVertices));
  }
  if (e.p.bond_slot.extent(0) == un) {
    for (int s = 0; s < kMaxBondsPerParticle; ++s)
      need(count_outside<Space>(Kokkos::subview(e.p.bond_slot, Kokkos::ALL, s), n, -1, nbond) == 0, "a bond slot outside 0 .. bonds-1");
  }
  e.bodies.for_each_array([&](const char* name, auto& v) {
    const long long want = std::string(name) == "body_start" ? nb + 1 : std::string(name) == "body_pid" ? -1 : nb;
    if (want >= 0 && nb > 0) need(static_cast<long long>(v.extent(0)) == want, std::string("array ") + name + " does not fit the body count");
  });
  if (nb > 0 && why.empty()) {
    const long long np = static_cast<long long>(e.bodies.pid.extent(0));
    need(count_outside<Space>(e.bodies.start, nb + 1, 0, np + 1) == 0 && count_descents<Space>(e.bodies.start, nb + 1) == 0 && last_of(e.bodies.start) == np,
         "the bodies' pebble ranges are not ordered within their pebble list");
    need(count_outside<Space>(e.bodies.pid, np, 0, n) == 0, "a body's pebble id outside 0 .. n-1");
  }
  e.bonds.for_each_array([&](const char* name, auto& v) {
    if (nbond > 0) need(static_cast<long long>(v.extent(0)) == nbond, std::string("array ") + name + " does not fit the bond count");
  });
  if (nbond > 0 && why.empty()) {
    for (int c = 0; c < 2; ++c) need(count_outside<Space>(Kokkos::subview(e.bonds.ids, Kokkos::ALL, c), nbond, 0, n) == 0, "a bond's particle id outside 0 .. n-1");
    need(count_outside<Space>(e.bonds.state, nbond, 0, 3) == 0, "a bond state outside 0 .. 2");
  }
  if (!why.empty()) return why;
  // the cell grid and the pair list (set up with the particles: an engine without them has neither)
  if (n == 0 && !e.has_particles) return why;
  auto& L = e.pairs;
  long long cells = 1;
  bool grid_ok = std::isfinite(L.grid.h) && L.grid.h > 0.0;
  for (int d = 0; d < D; ++d) {
    grid_ok = grid_ok && L.grid.ncell[d] >= 1 && std::isfinite(L.grid.lo[d]);
    cells = grid_ok ? std::min(cells * std::max(L.grid.ncell[d], 1), 1ll << 40) : cells;
  }
  need(grid_ok && cells == L.ncells && L.cell_start.extent(0) == static_cast<std::size_t>(L.ncells) + 1 &&
           L.cell_fill.extent(0) == static_cast<std::size_t>(L.ncells) && L.cell_list.extent(0) == un && L.cell_of.extent(0) == un && L.perm.extent(0) == un,
       "the cell grid does not fit its arrays");
  const long long m = L.npairs;
  need(m >= 0 && m <= (1ll << 30) && L.old_npairs >= 0, "pair count " + to_string(m));
  need(L.row_ptr.extent(0) == un + 1 && L.old_row_ptr.extent(0) == un + 1 && L.inc_ptr.extent(0) == un + 1, "the pair rows do not fit the particle count");
  if (!why.empty()) return why;
  const std::size_t um = static_cast<std::size_t>(m);
  need(L.partner.extent(0) >= um && L.owner.extent(0) >= um && L.partner_id.extent(0) >= um && L.hist_s.extent(0) >= um && L.hist_r.extent(0) >= um &&
           (!e.cfg.track_energy || L.hist_d.extent(0) >= um) && L.result.extent(0) >= um && L.aux.extent(0) >= um && L.inc.extent(0) >= 2 * um,
       "a pair array is shorter than the " + to_string(m) + " pairs");
  need(L.xref.extent(0) == un, "xref has the wrong length");
  if (!why.empty()) return why;
  need(count_outside<Space>(L.row_ptr, n + 1, 0, m + 1) == 0 && count_descents<Space>(L.row_ptr, n + 1) == 0 && last_of(L.row_ptr) == m,
       "the pair rows are not ordered within the pair count");
  need(count_outside<Space>(L.inc_ptr, n + 1, 0, 2 * m + 1) == 0 && count_descents<Space>(L.inc_ptr, n + 1) == 0 && last_of(L.inc_ptr) == 2 * m,
       "the incidence rows are not ordered within twice the pair count");
  need(count_outside<Space>(L.partner, m, 0, n) == 0 && count_outside<Space>(L.owner, m, 0, n) == 0 && count_outside<Space>(L.partner_id, m, 0, n) == 0,
       "a pair names a particle outside 0 .. n-1");
  need(count_outside<Space>(L.inc, 2 * m, 0, 2 * m) == 0, "an incidence entry outside the pairs");
  return why;
}

template <int D, class Space, class F> EngineState save_state(EngineData<D, Space, F>& e, const std::string& kernel) {
  EngineState st;
  st.kernel = kernel;
  st.dim = D;
  // the device's walls, not the host's mirror: a machine's step poses its wall on the device, and the host's own
  // first half may differ from it in the last bits (FMA contraction); every host edit is pushed at once
  Kokkos::deep_copy(e.walls.host, e.walls.dev);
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
      // the extents must account for the bytes before anything is allocated (a hostile file's extents asked for 15 GB)
      unsigned long long elems = 1;
      bool ok = true;
      for (long long ex : b.extents) {
        ok = ok && ex >= 0 && (ex == 0 || elems <= b.bytes.size() / static_cast<unsigned long long>(ex));
        elems = ok ? elems * static_cast<unsigned long long>(ex) : 0;
      }
      if (!ok || elems * sizeof(typename T::value_type) != b.bytes.size())
        throw std::runtime_error(std::string("engine: saved state block ") + name + " has extents that do not match its size");
      if constexpr (dyn == 1) m = T(Kokkos::ViewAllocateWithoutInitializing(label), b.extents[0]);
      else m = T(Kokkos::ViewAllocateWithoutInitializing(label), b.extents[0], b.extents[1]);
      auto h = Kokkos::create_mirror_view(m);
      bool same = b.bytes.size() == h.span() * sizeof(typename T::value_type);
      for (int r = 0; r < 3; ++r) same = same && static_cast<long long>(m.extent(r)) == b.extents[r];
      if (!same) throw std::runtime_error(std::string("engine: saved state block ") + name + " has the wrong size");
      if (!b.bytes.empty()) std::memcpy(h.data(), b.bytes.data(), b.bytes.size());
      Kokkos::deep_copy(m, h);
    } else {
      if (b.bytes.size() != sizeof(T)) throw std::runtime_error(std::string("engine: saved state block ") + name + " has the wrong size");
      std::memcpy(&m, b.bytes.data(), sizeof(T));
    }
  });
  if (const std::string why = loaded_state_problem(e); !why.empty()) throw std::runtime_error("engine: saved state is inconsistent: " + why);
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
