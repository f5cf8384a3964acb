// The engine's data: one struct of Kokkos Views (structure of arrays) that every kernel room reads and writes.
// Engine<D, Space, F> (kernels/engine_impl.hpp) owns one EngineData and calls the rooms' functions on it:
//   particles.hpp     set-up (generation, explicit particles, masses) and the spatial re-sort
//   pair_list.hpp     cell grid, Verlet pair list, incidence rows, contact-history transfer
//   pair_forces.hpp   one contact-law evaluation per listed pair
//   wall_contacts.hpp the walls a particle may touch (near mask) and its wall contacts
//   body_forces.hpp   gravity and local damping
//   bodies.hpp        clumps: set-up, the per-body reduction, gravity and damping, the rigid-body integration
//   gather.hpp        per-particle sum of pair results, wall contacts and body forces; energy channels
//   integrate.hpp     velocity Verlet half-kicks and drift
//   measure.hpp       pure measurement queries (regions, layers, boxes, grid fields, wall loads)
//   queries.hpp       snapshots, contact export, energies, hash, diagnosis
//   state_io.hpp      save/load of everything that carries over between steps
// docs/architecture.md says what goes where and what each room must not touch.
#pragma once
#include <Kokkos_Core.hpp>
#include <array>
#include <string>

#include "backends/spaces.hpp"
#include "kernels/contact/contact.hpp"
#include "kernels/engine.hpp"
#include "kernels/machine.hpp"
#include "kernels/neighbor.hpp"
#include "kernels/reduce.hpp"
#include "kernels/walls.hpp"

namespace rd {

// Energy channels accumulated per particle by the gather: the columns of Particles::acc (cumulative, J).
enum EnergyChannel : int { kLossNormal = 0, kLossShear, kLossFriction, kLossRolling, kLossLocal, kWallWork, kChannels };
// Per pair, the last evaluation's losses (J) and stored spring energy (J): the columns of PairList::aux.
enum PairAuxColumn : int { kAuxNormal = 0, kAuxShear, kAuxSlip, kAuxRolling, kAuxEnergy, kAuxColumns };

template <int D, class Space> struct ViewTypes {
  static constexpr int R = rot_dim(D);
  using Mem = typename Space::memory_space;
  using Policy = Kokkos::RangePolicy<Space>;
  template <class T> using V1 = Kokkos::View<T*, Mem>;
  // per-pair data (springs, results, losses): ROLLERDEM_PAIR_PRECISION; always computed and summed in double
#if defined(ROLLERDEM_PAIR_FLOAT)
  using PairReal = float;
#else
  using PairReal = double;
#endif
  using VPD = Kokkos::View<PairReal* [D], Kokkos::LayoutRight, Mem>;
  using VPRot = Kokkos::View<PairReal* [R], Kokkos::LayoutRight, Mem>;
  // the last evaluation's dashpot forces: normal (column 0), tangential (1..D); contact::pending_dashpot_loss
  using VPDash = Kokkos::View<PairReal* [D + 1], Kokkos::LayoutRight, Mem>;
  using VD = Kokkos::View<double* [D], Kokkos::LayoutRight, Mem>;
  using VR = Kokkos::View<double* [R], Kokkos::LayoutRight, Mem>;
  using VWD = Kokkos::View<double** [D], Kokkos::LayoutRight, Mem>;
  using VWR = Kokkos::View<double** [R], Kokkos::LayoutRight, Mem>;
  // per particle and wall, of the last evaluation: VPDash's columns, the energy stored in the contact (kWdEnergy)
  // and the moment of the wall's force on the particle about the wall's centre (kWdMoment, R columns)
  using VWDash = Kokkos::View<double** [D + 2 + R], Kokkos::LayoutRight, Mem>;
  enum : int { kWdEnergy = D + 1, kWdMoment = D + 2 };  // (enumerators: usable in device code by value, unlike static members)
  using VAcc = Kokkos::View<double* [kChannels], Kokkos::LayoutRight, Mem>;
  using VAux = Kokkos::View<PairReal* [kAuxColumns], Kokkos::LayoutRight, Mem>;
  // per pair: force on the owner (D), torques on owner and partner (R each), in one row so that the gather
  // reads one or two cache lines per contact instead of three
  using VPR = Kokkos::View<PairReal* [D + 2 * R], Kokkos::LayoutRight, Mem>;
  static constexpr int kTi = D, kTj = D + R;  // column offsets of the torques in a VPR row
};

// Per-particle arrays. for_each_array() is the one list of them: the re-sort permutes exactly these, and
// state_io saves them. A new per-particle array is added here and nowhere else.
template <int D, class Space> struct Particles : ViewTypes<D, Space> {
  using T = ViewTypes<D, Space>;
  long long n = 0;
  typename T::template V1<long long> id;
  typename T::VD x, v, f;
  typename T::VR w, t;  // angular velocity, torque
  typename T::template V1<double> radius, mass, inv_mass, inertia;
  typename T::template V1<int> material;
  typename T::template V1<unsigned> flags;
  typename T::VAcc acc;                        // energy channels (EnergyChannel), cumulative
  typename T::template V1<double> wall_e;      // elastic energy stored in the particle's wall contacts
  typename T::VWD wall_hs, wall_f;             // per wall: shear spring, recorded force on the wall
  typename T::VWR wall_hr, wall_t;             // per wall: rolling spring, recorded torque on the wall
  typename T::VWDash wall_hd;                  // per wall: the last evaluation's dashpot forces and stored energy (VWDash)
  typename T::template V1<unsigned> wall_mask; // bit w: touched wall w at the last force evaluation
  typename T::VD x0;                           // measurement reference (empty until set_reference)
  // clumps (empty without them): the body of each pebble (-1: a free particle), its offset in the body frame, and its
  // share of solid: the body's solid (the template's outline or pebble union) over the sum of its pebbles', so that
  // porosities count a clump's solid once (1 for a free particle)
  typename T::template V1<int> body;
  typename T::VD offset;
  typename T::template V1<double> solid;
  // polygons (2D, empty without them; kernels/polygon.hpp): vertex count (0: a disc), the vertices in the body
  // frame about the centroid x (u0, w0, u1, ...), and the orientation (rad), which the drift advances with w
  typename T::template V1<int> nvert;
  Kokkos::View<double* [2 * kMaxPolygonVertices], Kokkos::LayoutRight, typename T::Mem> vert;
  typename T::template V1<double> angle;
  // bonds (empty without them): the bonds of each particle (indices into Bonds, -1: none), which pair_forces looks
  // its partner's id up in
  Kokkos::View<int* [kMaxBondsPerParticle], Kokkos::LayoutRight, typename T::Mem> bond_slot;
  // index_of_id(id(i)) = i, refilled after every re-sort (refresh_index_of_id). Not in for_each_array: the re-sort
  // moves particles, not this map. Sums that feed back into the motion run in id order through it (sum_by_id).
  typename T::template V1<int> index_of_id;

  template <class Fn> void for_each_array(Fn&& fn) {
    fn("id", id);
    fn("x", x);
    fn("v", v);
    fn("f", f);
    fn("w", w);
    fn("t", t);
    fn("radius", radius);
    fn("mass", mass);
    fn("inv_mass", inv_mass);
    fn("inertia", inertia);
    fn("material", material);
    fn("flags", flags);
    fn("acc", acc);
    fn("wall_e", wall_e);
    fn("wall_hs", wall_hs);
    fn("wall_f", wall_f);
    fn("wall_hr", wall_hr);
    fn("wall_t", wall_t);
    fn("wall_hd", wall_hd);
    fn("wall_mask", wall_mask);
    fn("x0", x0);
    fn("body", body);
    fn("offset", offset);
    fn("solid", solid);
    fn("nvert", nvert);
    fn("vert", vert);
    fn("angle", angle);
    fn("bond_slot", bond_slot);
  }

  void allocate(long long count, int nwall) {
    n = count;
    id = decltype(id)("rd::id", n);
    x = decltype(x)("rd::x", n);
    v = decltype(v)("rd::v", n);
    f = decltype(f)("rd::f", n);
    w = decltype(w)("rd::w", n);
    t = decltype(t)("rd::t", n);
    radius = decltype(radius)("rd::radius", n);
    mass = decltype(mass)("rd::mass", n);
    inv_mass = decltype(inv_mass)("rd::inv_mass", n);
    inertia = decltype(inertia)("rd::inertia", n);
    material = decltype(material)("rd::material", n);
    flags = decltype(flags)("rd::flags", n);
    acc = decltype(acc)("rd::energy_acc", n);
    wall_e = decltype(wall_e)("rd::wall_energy", n);
    const int nw = nwall > 0 ? nwall : 1;
    wall_hs = decltype(wall_hs)("rd::wall_shear", n, nw);
    wall_hr = decltype(wall_hr)("rd::wall_rolling", n, nw);
    wall_f = decltype(wall_f)("rd::wall_force", n, nw);
    wall_t = decltype(wall_t)("rd::wall_torque", n, nw);
    wall_hd = decltype(wall_hd)("rd::wall_dashpot", n, nw);
    wall_mask = decltype(wall_mask)("rd::wall_mask", n);
    index_of_id = decltype(index_of_id)("rd::index_of_id", n);
    x0 = decltype(x0)();
    body = decltype(body)();
    offset = decltype(offset)();
    solid = decltype(solid)();
    nvert = decltype(nvert)();
    vert = decltype(vert)();
    angle = decltype(angle)();
    bond_slot = decltype(bond_slot)();
  }
  bool has_polygons() const { return nvert.extent(0) == static_cast<std::size_t>(n) && n > 0; }
  bool has_reference() const { return x0.extent(0) == static_cast<std::size_t>(n); }
};

// The Verlet pair list and the cell grid behind it. Only pair_list.hpp writes it; the other rooms read npairs,
// the owner/partner arrays, the incidence rows, and write (pair_forces.hpp) the per-pair result, spring and loss arrays.
template <int D, class Space> struct PairList : ViewTypes<D, Space> {
  using T = ViewTypes<D, Space>;
  template <class X> using V1 = typename T::template V1<X>;
  Grid<D> grid{};
  int ncells = 0;
  long long nlarge = 0, rebuilds = 0;
  V1<int> cell_of, cell_start, cell_fill, cell_list, perm;
  typename T::VD xref;  // positions at the last build
  V1<int> row_ptr, old_row_ptr, partner, owner, inc_ptr, inc;
  V1<long long> partner_id, old_partner_id;
  typename T::VPD hist_s, old_hist_s;     // shear springs (this list, the previous one)
  typename T::VPRot hist_r, old_hist_r;   // rolling springs
  typename T::VPDash hist_d, old_hist_d;  // the last evaluation's dashpot forces (energy bookkeeping)
  typename T::VPR result;                 // force and torques of the last evaluation (kTi, kTj)
  typename T::VAux aux;                   // losses and stored energy of the last evaluation (PairAuxColumn)
  long long npairs = 0, old_npairs = 0;
  // the displacement check's schedule (engine_impl.hpp step_begin): steps to the next check, the interval that
  // led to it, and the checks after an interval of several steps that found a particle past half the skin
  int until_check = 0, interval = 1;
  long long checks = 0, dangerous = 0;
  double wall_speed = 0.0;  // the fastest point of any wall so far (m/s)
  // The deferred schedule (a device, or EngineConfig::deferred_check: engine_impl.hpp deferred, step_begin_deferred): a check's
  // least time is left in `check` and read at the next step, brought by the machine's copy back when a machine ran
  // (delivered, delivered_t); covered: the steps whose positions the last read check's prediction still covers.
  bool pending = false, delivered = false;
  int covered = 0;
  double delivered_t = 0.0;
  Kokkos::View<double, typename Space::memory_space> check;

  void allocate(long long n) {
    until_check = 0;
    interval = 1;
    wall_speed = 0.0;
    pending = delivered = false;
    covered = 0;
    xref = decltype(xref)("rd::xref", n);
    row_ptr = V1<int>("rd::row_ptr", n + 1);
    old_row_ptr = V1<int>("rd::old_row_ptr", n + 1);
    inc_ptr = V1<int>("rd::inc_ptr", n + 1);
    cell_of = V1<int>("rd::cell_of", n);
    perm = V1<int>("rd::perm", n);
    npairs = 0;
    old_npairs = 0;
  }
};

// Walls driven from the host (planes, segments, drums, polygons) and the near-wall mask (wall_contacts.hpp).
template <int D, class Space> struct Walls : ViewTypes<D, Space> {
  using T = ViewTypes<D, Space>;
  int n = 0;
  typename T::template V1<WallDev> dev;
  typename T::template V1<WallDev>::HostMirror host;  // the mirror the host edits; copied to dev on change
  // derived, not saved: the walls each particle may touch, and the wall poses the mask was made at
  typename T::template V1<unsigned> near;
  bool near_valid = false;
  std::array<std::array<double, 3>, kMaxWalls> near_pos{};
  double near_angle[kMaxWalls] = {};
  long long pushes = 0, pushed_bytes = 0;  // HostTraffic
  void push() {
    Kokkos::deep_copy(dev, host);
    ++pushes;
    pushed_bytes += n * static_cast<long long>(sizeof(WallDev));
  }
  // wall w alone (a machine moves one wall per step)
  void push(int w) {
    Kokkos::deep_copy(Kokkos::subview(dev, w), Kokkos::subview(host, w));
    ++pushes;
    pushed_bytes += static_cast<long long>(sizeof(WallDev));
  }
};

// The roller machines, one per case (one today), where the kernels run (kernels/machine_step.hpp): used on a
// device, or on a host space with EngineConfig::machine_kernel; else the step runs on the host's own copy.
template <int D, class Space> struct Machines : ViewTypes<D, Space> {
  using T = ViewTypes<D, Space>;
  typename T::template V1<MachineParams> params;
  typename T::template V1<StepReport> state;
  // HostTraffic, counted as a device copies on every space: the state copied back once a step, machine_set's copies
  long long copies = 0, copied_bytes = 0;
};

// Rigid bodies of several particles (clumps; kernels/bodies.hpp), indexed by body, never permuted: the pebbles'
// `body` index is the link. The body frame is the principal frame. 3D rotation is NO_SQUISH's (Miller et al. 2002):
// q the orientation quaternion (w, x, y, z; body to world), pi its conjugate momentum, pi = 2 q (0, L_body);
// 2D: q(b, 0) the angle. w the world angular velocity, derived from pi after every update.
template <int D, class Space> struct Bodies : ViewTypes<D, Space> {
  using T = ViewTypes<D, Space>;
  long long n = 0;
  typename T::VD x, v, f;
  typename T::VR w, t;
  Kokkos::View<double* [4], Kokkos::LayoutRight, typename T::Mem> q, pi;
  Kokkos::View<double* [3], Kokkos::LayoutRight, typename T::Mem> inertia;
  typename T::template V1<double> mass;
  // the pebbles of body b are the particle ids pid[start(b), start(b+1)), ascending; Particles::index_of_id maps
  // each to its present index, so the sums run in id order: deterministic
  typename T::template V1<int> start;
  typename T::template V1<long long> pid;

  template <class Fn> void for_each_array(Fn&& fn) {
    fn("body_x", x);
    fn("body_v", v);
    fn("body_f", f);
    fn("body_w", w);
    fn("body_t", t);
    fn("body_q", q);
    fn("body_pi", pi);
    fn("body_inertia", inertia);
    fn("body_mass", mass);
    fn("body_start", start);
    fn("body_pid", pid);
  }
};

// Bonds by bond index, never permuted (kernels/contact/parallel_bond.hpp; evaluated with their pair in
// pair_forces.hpp). anchor: the bond's centre in i's body frame (0, 1) and in j's (2, 3); axis: its normal (i -> j)
// in i's frame (0, 1) and in j's (2, 3); force: the force on i, normal (0, tension positive), shear (1..D), moment
// (D + 1); state: BondState; crack: when and where it broke (time, then D coordinates); released: the strain
// energy it held when it broke (J; 0 while intact), which energies() sums as dissipated.
template <int D, class Space> struct Bonds : ViewTypes<D, Space> {
  using T = ViewTypes<D, Space>;
  long long n = 0;
  Kokkos::View<long long* [2], Kokkos::LayoutRight, typename T::Mem> ids;
  typename T::template V1<BondSpec> spec;
  Kokkos::View<double* [4], Kokkos::LayoutRight, typename T::Mem> anchor, axis;
  Kokkos::View<double* [D + 1 + rot_dim(D)], Kokkos::LayoutRight, typename T::Mem> force;
  typename T::template V1<int> state;
  Kokkos::View<double* [D + 1], Kokkos::LayoutRight, typename T::Mem> crack;
  typename T::template V1<double> released;

  template <class Fn> void for_each_array(Fn&& fn) {
    fn("bond_ids", ids);
    fn("bond_spec", spec);
    fn("bond_anchor", anchor);
    fn("bond_axis", axis);
    fn("bond_force", force);
    fn("bond_state", state);
    fn("bond_crack", crack);
    fn("bond_released", released);
  }
};

template <int D, class Space, class F> struct EngineData : ViewTypes<D, Space> {
  using Feat = F;
  EngineConfig cfg;
  long long step = 0;
  double time = 0.0;
  double gravity[3] = {0, 0, 0};
  double alpha = 0.0;  // local damping
  int nmat = 1;
  // some contact of the table has a tangential dashpot (set with the table): its force rides along as history
  // for the energy bookkeeping only then (a kernel without shear springs has a viscous tangential force anyway)
  bool shear_dashpot = true;
  bool forces_valid = false, profiling = false, record_walls = false, has_particles = false;
  PhaseTimes times;
  HostTraffic traffic;  // the scalar results (the step's displacement check, the list's size); bsum and walls count theirs
  BlockSum<Space> bsum;
  typename ViewTypes<D, Space>::template V1<ContactParams> table;
  typename ViewTypes<D, Space>::template V1<double> density;
  Particles<D, Space> p;
  Bodies<D, Space> bodies;
  Bonds<D, Space> bonds;
  PairList<D, Space> pairs;
  Walls<D, Space> walls;
  Machines<D, Space> machines;
};

// Whether listed pair k (particles i, j) is a contact: the bounding circles overlap; with polygons (poly), whose
// shapes may not touch inside them, whether the last evaluation gave the pair a force.
template <int D, class VD, class VR, class VP>
KOKKOS_INLINE_FUNCTION bool pair_touching(const VD& x, const VR& rad, const VP& result, bool poly, int i, int j, long long k) {
  double d2 = 0.0;
  for (int d = 0; d < D; ++d) d2 += (x(j, d) - x(i, d)) * (x(j, d) - x(i, d));
  const double rs = rad(i) + rad(j);
  if (!(d2 < rs * rs && d2 > 0.0)) return false;
  if (!poly) return true;
  for (int d = 0; d < D; ++d)
    if (result(k, d) != 0.0) return true;
  return false;
}

// The contact parameters of a material pair: the table entry, or entry 0 in a kernel without a pair table.
template <class F, class Table> KOKKOS_FORCEINLINE_FUNCTION ContactParams pick_params(const Table& table, int nmat, int a, int b) {
  if constexpr (F::pair_table) return table(a * nmat + b);
  else return table(0);
}

// A deterministic sum (BlockSum) over the particles in id order, whatever their order in memory: a re-sort, whose
// moments depend on the skin and on neighbor.resort_every, then changes no sum, neither those that feed back into
// the motion (a drum's load, a servo wall's force, the deposition's kinetic energy) nor a measurement. f(i, acc).
template <int K, int D, class Space, class F, class Fn> std::vector<double> sum_by_id(EngineData<D, Space, F>& e, const char* label, const Fn& f) {
  auto idx = e.p.index_of_id;
  return e.bsum.template sum<K>(label, e.p.n, KOKKOS_LAMBDA(const long long k, double* acc) { f(static_cast<long long>(idx(k)), acc); });
}
// The same sum left where the space computes (BlockSum::sum_in_place), for a kernel to read.
template <int K, int D, class Space, class F, class Fn>
typename BlockSum<Space>::Total sum_by_id_in_place(EngineData<D, Space, F>& e, const char* label, const Fn& f) {
  auto idx = e.p.index_of_id;
  return e.bsum.template sum_in_place<K>(label, e.p.n, KOKKOS_LAMBDA(const long long k, double* acc) { f(static_cast<long long>(idx(k)), acc); });
}

}  // namespace rd
