#include "core/readings.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rd {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr int kHarmonics = 6;         // q f / 2 for q = 1 .. 6: f/2, f, 3f/2, 2f, 5f/2, 3f
constexpr double kMeterConstant = 300.0;  // C of CMV and RMV (Thurner & Sandstrom 1980)
constexpr double kContactLost = 0.01;     // of the static load
constexpr double kContinuousCycles = 0.1, kJumpRatio = 0.1, kChaoticResidual = 0.3;

// Solves the n x n system a x = b in place (Gaussian elimination with partial pivoting); false if singular.
bool solve(std::vector<double>& a, std::vector<double>& b, int n) {
  for (int c = 0; c < n; ++c) {
    int p = c;
    for (int r = c + 1; r < n; ++r)
      if (std::fabs(a[r * n + c]) > std::fabs(a[p * n + c])) p = r;
    if (std::fabs(a[p * n + c]) < 1e-300) return false;
    if (p != c) {
      for (int k = 0; k < n; ++k) std::swap(a[c * n + k], a[p * n + k]);
      std::swap(b[c], b[p]);
    }
    for (int r = c + 1; r < n; ++r) {
      const double f = a[r * n + c] / a[c * n + c];
      for (int k = c; k < n; ++k) a[r * n + k] -= f * a[c * n + k];
      b[r] -= f * b[c];
    }
  }
  for (int c = n - 1; c >= 0; --c) {
    for (int k = c + 1; k < n; ++k) b[c] -= a[c * n + k] * b[k];
    b[c] /= a[c * n + c];
  }
  return true;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}
}  // namespace

const char* mode_name(OperatingMode m) {
  switch (m) {
    case OperatingMode::continuous_contact: return "continuous contact";
    case OperatingMode::periodic_loss: return "periodic loss of contact";
    case OperatingMode::double_jump: return "double jump";
    case OperatingMode::chaotic: return "chaotic";
    default: return "none";
  }
}

HarmonicFit fit_harmonics(const std::vector<double>& t, const std::vector<double>& y, double frequency) {
  const int n = 2 + 2 * kHarmonics;
  HarmonicFit fit;
  fit.amplitude.assign(kHarmonics, 0.0);
  if (t.size() != y.size() || t.size() < static_cast<std::size_t>(n) || !(frequency > 0)) return fit;
  fit.t_mid = 0.5 * (t.front() + t.back());
  const double half = std::max(0.5 * (t.back() - t.front()), 1e-300);  // the drift's basis scaled to [-1, 1]
  std::vector<double> ata(n * n, 0.0), aty(n, 0.0), row(n);
  auto basis = [&](double ti) {
    row[0] = 1.0;
    row[1] = (ti - fit.t_mid) / half;
    for (int q = 1; q <= kHarmonics; ++q) {
      const double ph = kPi * q * frequency * (ti - fit.t_mid);
      row[2 * q] = std::cos(ph);
      row[2 * q + 1] = std::sin(ph);
    }
  };
  for (std::size_t k = 0; k < t.size(); ++k) {
    basis(t[k]);
    for (int i = 0; i < n; ++i) {
      aty[i] += row[i] * y[k];
      for (int j = 0; j < n; ++j) ata[i * n + j] += row[i] * row[j];
    }
  }
  if (!solve(ata, aty, n)) return fit;
  fit.mean = aty[0];
  fit.drift = aty[1] / half;
  for (int q = 1; q <= kHarmonics; ++q) fit.amplitude[q - 1] = std::hypot(aty[2 * q], aty[2 * q + 1]);
  double r2 = 0.0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    basis(t[k]);
    double model = 0.0;
    for (int i = 0; i < n; ++i) model += row[i] * aty[i];
    r2 += (y[k] - model) * (y[k] - model);
  }
  fit.residual = std::sqrt(r2 / static_cast<double>(t.size()));
  return fit;
}

DrumReadings drum_readings(const std::vector<DrumSample>& s, const DrumMachine& m) {
  DrumReadings out;
  if (s.size() < 2 || !(m.frequency > 0) || !(m.per_width > 0)) return out;
  const double period = 1.0 / m.frequency;
  const double t0 = s.front().t;
  const int cycles = static_cast<int>(std::floor((s.back().t - t0) / period + 1e-9));
  if (cycles < 4) return out;
  std::vector<double> t, a, z, fc, fa;
  const double load = (m.drum_mass + m.frame_mass) * m.gravity;
  for (const DrumSample& d : s) {
    if (d.t >= t0 + cycles * period) break;
    t.push_back(d.t);
    a.push_back(d.a_drum);
    z.push_back(d.z);
    fc.push_back(d.f_contact / m.per_width);
    fa.push_back((load - d.excitation + m.drum_mass * d.a_drum + (m.frame_inertia ? m.frame_mass * d.a_frame : 0.0)) / m.per_width);
  }
  const HarmonicFit fa_fit = fit_harmonics(t, a, m.frequency);
  const HarmonicFit fz_fit = fit_harmonics(t, z, m.frequency);
  out.cycles = cycles;
  out.a_half = fa_fit.amplitude[0];
  out.a_f = fa_fit.amplitude[1];
  out.a_2f = fa_fit.amplitude[3];
  if (out.a_f > 0) {
    out.cmv = kMeterConstant * out.a_2f / out.a_f;
    out.rmv = kMeterConstant * out.a_half / out.a_f;
  }
  double var = 0.0;
  for (double v : a) var += (v - fa_fit.mean) * (v - fa_fit.mean);
  const double rms = std::sqrt(var / static_cast<double>(a.size()));
  out.broadband = rms > 0 ? fa_fit.residual / rms : 0.0;
  double diff2 = 0.0, fc2 = 0.0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    diff2 += (fa[k] - fc[k]) * (fa[k] - fc[k]);
    fc2 += fc[k] * fc[k];
  }
  out.f_s_difference = fc2 > 0 ? std::sqrt(diff2 / fc2) : 0.0;
  std::vector<double> down(t.size());
  for (std::size_t k = 0; k < t.size(); ++k) down[k] = -(z[k] - (fz_fit.mean + fz_fit.drift * (t[k] - fz_fit.t_mid)));
  std::vector<double> ks, zd;
  int lost = 0;
  std::size_t k = 0;
  for (int c = 0; c < cycles; ++c) {
    const double end = t0 + (c + 1) * period;
    double peak_c = -1e300, peak_a = -1e300;
    std::size_t at = k;
    bool loss = false;
    for (; k < t.size() && t[k] < end; ++k) {
      if (down[k] > down[at]) at = k;
      peak_c = std::max(peak_c, fc[k]);
      peak_a = std::max(peak_a, fa[k]);
      if (fc[k] * m.per_width < kContactLost * load) loss = true;
    }
    // the largest displacement between samples: the parabola through the highest sample and its neighbours, and
    // F_s on the parabola through theirs at the same place (40 samples per period leave the dashpot's force at the
    // highest sample otherwise: up to c w / k x pi / 40 of k_s)
    double best = down[at], f_at = fa[at];
    if (at > 0 && at + 1 < t.size()) {
      const double curv = down[at - 1] - 2.0 * down[at] + down[at + 1];
      if (curv < 0.0) {
        const double u = std::clamp(0.5 * (down[at - 1] - down[at + 1]) / curv, -0.5, 0.5);
        best = down[at] - 0.25 * (down[at - 1] - down[at + 1]) * u;
        f_at = fa[at] + 0.5 * u * (fa[at + 1] - fa[at - 1]) + 0.5 * u * u * (fa[at + 1] - 2.0 * fa[at] + fa[at - 1]);
      }
    }
    if (best > 0) {
      ks.push_back((f_at - load / m.per_width) / best);  // the dynamic force over the dynamic displacement
      zd.push_back(best);
    }
    out.f_s_peak_contact += peak_c / cycles;
    out.f_s_peak_accel += peak_a / cycles;
    lost += loss ? 1 : 0;
  }
  out.k_s = median(ks);
  out.z_d = median(zd);
  out.loss_fraction = static_cast<double>(lost) / cycles;
  if (out.a_f <= 0) out.mode = OperatingMode::none;
  else if (out.broadband > kChaoticResidual) out.mode = OperatingMode::chaotic;
  else if (out.loss_fraction <= kContinuousCycles) out.mode = OperatingMode::continuous_contact;
  else if (out.a_half >= kJumpRatio * out.a_f) out.mode = OperatingMode::double_jump;
  else out.mode = OperatingMode::periodic_loss;
  return out;
}

}  // namespace rd
