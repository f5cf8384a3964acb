// Per-material-pair contact parameters, as plain data usable on host and device. One table entry per
// (material a, material b); walls have a material too, so particle-wall contacts read the same table.
#pragma once
#include <tuple>
#include <utility>

namespace rd {

enum class NormalModel : int { linear = 0, hertz_mindlin = 1 };
// How the dashpot coefficient is given: a critical damping ratio beta (PFC), or gamma per unit effective
// mass, F_d = gamma m_c v (LAMMPS gran/hooke, LIGGGHTS hooke/stiffness).
enum class DampingForm : int { ratio = 0, per_mass = 1 };

struct ContactParams {
  NormalModel model = NormalModel::linear;
  // linear stiffness: either given (kn, ks in N/m) or from an effective modulus (PFC "deformability"):
  // kn = A emod / L, ks = kn / kappa, A and L per contact (see contact/linear.hpp).
  bool stiffness_from_modulus = false;
  double kn = 0.0, ks = 0.0;      // N/m
  double emod = 0.0, kappa = 1.0; // Pa, -
  // Hertz-Mindlin: effective Young and shear moduli E*, G* of the pair (Pa).
  double e_eff = 0.0, g_eff = 0.0;
  double mu = 0.0;    // sliding friction coefficient
  double mu_r = 0.0;  // rolling resistance coefficient (rolling-resistance linear model)
  DampingForm damping = DampingForm::ratio;
  double beta_n = 0.0, beta_s = 0.0;    // critical damping ratios
  double gamma_n = 0.0, gamma_t = 0.0;  // 1/s, per unit effective mass
  int dashpot_mode = 0;                 // PFC modes 0-3: bit 1 = no tension, bit 2 = no shear dashpot while sliding
  bool friction_on_total_normal = false; // Coulomb limit on the total normal force (LAMMPS) instead of the elastic part (PFC)

  // Every field, in declaration order: equality (which picks the kernel) is derived from this, and a
  // static_assert below fails to compile when a field is added to the struct but not here.
  auto fields() const {
    return std::tie(model, stiffness_from_modulus, kn, ks, emod, kappa, e_eff, g_eff, mu, mu_r, damping, beta_n, beta_s, gamma_n, gamma_t,
                    dashpot_mode, friction_on_total_normal);
  }
  bool operator==(const ContactParams& o) const { return fields() == o.fields(); }
  bool operator!=(const ContactParams& o) const { return !(*this == o); }
};

namespace detail {
// The number of fields of an aggregate: the most initialisers T{...} accepts.
struct AnyField {
  template <class T> constexpr operator T() const { return T{}; }
};
template <class T, class... A> constexpr auto brace_initialisable(int) -> decltype(T{std::declval<A>()...}, true) { return true; }
template <class T, class... A> constexpr bool brace_initialisable(...) { return false; }
template <class T, class... A> constexpr int field_count() {
  if constexpr (brace_initialisable<T, A..., AnyField>(0)) return field_count<T, A..., AnyField>();
  else return static_cast<int>(sizeof...(A));
}
}  // namespace detail
#if !defined(__CUDACC__) && !defined(__HIPCC__)  // the host compiler checks it; nvcc's aggregate SFINAE differs
static_assert(detail::field_count<ContactParams>() == std::tuple_size_v<decltype(std::declval<ContactParams>().fields())>,
              "ContactParams::fields() must list every field");
#endif


}  // namespace rd
