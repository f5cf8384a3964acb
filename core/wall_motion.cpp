#include "core/wall_motion.hpp"

#include <cmath>

namespace rd {

void WallMotions::start(IEngine& e, const std::vector<WallMotion>& motions) {
  state_.clear();
  const EngineConfig& ec = e.config();
  const int V = ec.dim - 1;
  for (const WallMotion& m : motions) {
    State st;
    st.p0 = ec.walls[m.wall].point;
    st.t0 = e.time();
    if (m.at_bed_top) {
      Box all;
      all.lo = ec.domain_lo;
      all.hi = ec.domain_hi;
      // the wall starts at the top: p0 is the centre of its motion
      st.p0[V] = e.box_stats({all}, true)[0].top - m.amplitude * std::sin(m.phase) * m.direction[V];
    }
    state_.push_back(st);
  }
  move(e, motions);
}

void WallMotions::move(IEngine& e, const std::vector<WallMotion>& motions) const {
  for (std::size_t k = 0; k < state_.size(); ++k) {
    const WallMotion& m = motions[k];
    const double om = 2.0 * M_PI * m.frequency, ph = om * (e.time() - state_[k].t0) + m.phase;
    std::array<double, 3> pos = state_[k].p0, vel{};
    for (int d = 0; d < 3; ++d) {
      pos[d] += m.amplitude * std::sin(ph) * m.direction[d];
      vel[d] = m.amplitude * om * std::cos(ph) * m.direction[d];
    }
    e.set_wall_state(m.wall, pos, vel, {0, 0, 0});
  }
}

std::vector<double> WallMotions::saved() const {
  std::vector<double> s;
  for (const State& m : state_) s.insert(s.end(), {m.p0[0], m.p0[1], m.p0[2], m.t0});
  return s;
}

void WallMotions::restore(const std::vector<double>& s) {
  state_.clear();
  for (std::size_t k = 0; k + 4 <= s.size(); k += 4) state_.push_back({{s[k], s[k + 1], s[k + 2]}, s[k + 3]});
}

}  // namespace rd
