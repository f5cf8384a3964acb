// Readings that roller users know, from a vibrating drum's record (issue 19 item 5): the compaction meter value
// CMV = C A_2f / A_f with C = 300 (Thurner & Sandstrom 1980), the resonant meter value RMV = C A_f/2 / A_f, which
// flags double jump (the usual definition; Adam & Kopf 2004), the roller-measured soil stiffness at the drum's
// largest downward displacement z_d in each excitation cycle (Anderegg & Kaufmann 2004; Mooney & Rinehart 2007 and
// 2009, seed 000 refs. [12] and [10]), and the operating mode. z_d is measured from the drum's mean position (an
// accelerometer's doubly integrated signal has no other zero), so k_s is the dynamic part of F_s over it,
// k_s = (F_s - (m_d + m_f) g) / z_d, which is Anderegg & Kaufmann's k_B = w^2 (m_d + m_0 e_0 cos(phi) / z_d) and
// gives a linear soil's spring stiffness. Like the roller makers' values it means something in continuous contact
// and periodic loss of contact; in double jump and chaotic motion (the mode says which) it is reported but not a
// soil property (it can even come out negative). A_q is the amplitude of the drum's vertical
// acceleration at q times the excitation frequency, from a least-squares fit of a mean, a linear drift and the
// harmonics of f/2 up to 3f over the window, which needs no whole number of samples per period.
//
// F_s, the force of the drum on the soil (downward positive), is computed two ways: from the summed contact
// forces of the particles on the drum, and as a roller does from accelerations,
//   F_s = F_e(t) + (m_d + m_f) g - m_d a_d - m_f a_f   (F_e, a_d, a_f downward positive),
// with m_f a_f only for a frame with inertia (a frame without inertia is a static load: (m_d + m_f) g stays).
// In 2D every force, and k_s, is per metre of the model's width (the record's forces over its thickness).
//
// The operating mode, following Adam & Kopf's classification (thresholds are rollerdem's):
//   continuous contact   the contact force stays above 1 % of the static load in at least 90 % of the cycles;
//   periodic loss        contact is lost (below that) in more cycles, and A_f/2 < 0.1 A_f;
//   double jump          contact is lost and A_f/2 >= 0.1 A_f (RMV >= 30);
//   chaotic              what the harmonics of f/2 leave unexplained exceeds 30 % of the acceleration's RMS.
#pragma once
#include <string>
#include <vector>

namespace rd {

// One sample of the drum during excitation: averages over the sampling interval (core/simulation.cpp).
struct DrumSample {
  double t = 0;          // s
  double z = 0;          // m, drum centre height (up positive)
  double a_drum = 0;     // m/s^2, up positive
  double a_frame = 0;    // m/s^2, up positive (0 without a frame with inertia)
  double f_contact = 0;  // N, vertical force of the particles on the drum, up positive
  double excitation = 0; // N, vertical excitation force on the drum, up positive
};

struct DrumMachine {
  double frequency = 0;     // Hz
  double drum_mass = 0;     // kg
  double frame_mass = 0;    // kg
  bool frame_inertia = false;
  double gravity = 9.81;    // m/s^2
  double per_width = 1.0;   // forces are divided by this (2D: the model's thickness, m; 3D: 1)
};

enum class OperatingMode : int { none = 0, continuous_contact = 1, periodic_loss = 2, double_jump = 3, chaotic = 4 };
const char* mode_name(OperatingMode m);

struct DrumReadings {
  int cycles = 0;              // whole excitation cycles in the window
  double a_f = 0, a_2f = 0, a_half = 0;  // m/s^2: acceleration amplitudes at f, 2f, f/2
  double cmv = 0, rmv = 0;     // 300 A_2f / A_f, 300 A_f/2 / A_f
  double k_s = 0;              // N/m (2D: N/m per m of width): median over the cycles of (F_s - static load) / z_d at max z_d
  double z_d = 0;              // m: median largest downward displacement per cycle (from the fit's mean and drift)
  double f_s_peak_contact = 0, f_s_peak_accel = 0;  // N (2D: N/m): mean over cycles of the largest F_s, both ways
  double f_s_difference = 0;   // RMS of (F_s accel - F_s contact) over RMS of F_s contact
  double loss_fraction = 0;    // cycles with a loss of contact
  double broadband = 0;        // RMS of the fit's residual over RMS of the acceleration about its mean
  OperatingMode mode = OperatingMode::none;
};

// Amplitudes |c_q| of y(t) at q * f / 2, q = 1 .. 6, from the least-squares fit of
// y = b0 + b1 t + sum_q (c_q cos + s_q sin)(pi q f t); also the fit's residual RMS (`residual`) and its mean and
// drift (`mean`, `drift`: y ~ mean + drift (t - t_mid)).
struct HarmonicFit {
  std::vector<double> amplitude;  // index q - 1
  double mean = 0, drift = 0, t_mid = 0, residual = 0;
};
HarmonicFit fit_harmonics(const std::vector<double>& t, const std::vector<double>& y, double frequency);

// The readings of one pass (leg) of the roller: its index and time span.
struct PassReadings {
  int pass = 0;
  double t_start = 0, t_end = 0;
  DrumReadings readings;
};

// The readings over samples spanning whole cycles (at least 4): fewer give cycles = 0 and mode none.
DrumReadings drum_readings(const std::vector<DrumSample>& s, const DrumMachine& m);

}  // namespace rd
