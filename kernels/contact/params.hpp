// Per-material-pair contact parameters, as plain data usable on host and device. One table entry per
// (material a, material b); walls have a material too, so particle-wall contacts read the same table.
#pragma once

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
};


}  // namespace rd
