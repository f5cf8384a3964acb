// Walls that oscillate during the run phase ([[wall_motion]]: tamping plates, the peers' wiggle): their centre
// of motion and start time, and the wall state pushed to the engine at every step.
#pragma once
#include <array>
#include <vector>

#include "core/scene.hpp"
#include "kernels/engine.hpp"

namespace rd {

class WallMotions {
 public:
  // At the start of the run phase: each wall's centre of motion (a wall `at_bed_top` starts at the bed's top).
  void start(IEngine& e, const std::vector<WallMotion>& motions);
  // Position and velocity of every oscillating wall at the engine's present time.
  void move(IEngine& e, const std::vector<WallMotion>& motions) const;
  bool empty() const { return state_.empty(); }
  // Restarts: (p0 x, y, z, t0) per wall, and back.
  std::vector<double> saved() const;
  void restore(const std::vector<double>& s);

 private:
  struct State {
    std::array<double, 3> p0{};
    double t0 = 0.0;
  };
  std::vector<State> state_;
};

}  // namespace rd
