// The specimen keys of a scene: [particles.gradation] and [placement] (core/specimen.hpp; keys in
// apps/scenes/README.md).
#include "core/scene_node.hpp"

namespace rd::scene_detail {

Gradation parse_gradation(Node& t) {
  Gradation gr;
  gr.sieves = t.numbers("sieves", 2, kMaxSizeClasses + 1, 0.0, kInf, "m");
  gr.passing = t.numbers("passing", 2, kMaxSizeClasses + 1, 0.0, 100.0, "%");
  if (gr.passing.size() != gr.sieves.size())
    t.fail("passing", fmt::format("must give one value per sieve ({} sieves, {} values)", gr.sieves.size(), gr.passing.size()));
  for (std::size_t k = 0; k < gr.sieves.size(); ++k) {
    if (!(gr.sieves[k] > 0)) t.fail("sieves", fmt::format("entry {} must be > 0 m", k));
    if (k > 0 && !(gr.sieves[k] < gr.sieves[k - 1])) t.fail("sieves", fmt::format("must decrease strictly (largest first): entry {} = {:g} m follows {:g} m", k, gr.sieves[k], gr.sieves[k - 1]));
    if (k > 0 && gr.passing[k] > gr.passing[k - 1]) t.fail("passing", fmt::format("must not increase from one sieve to the next smaller one: entry {} = {:g} % follows {:g} %", k, gr.passing[k], gr.passing[k - 1]));
  }
  if (gr.passing[0] != 100.0) t.fail("passing", "must be 100 % at the largest sieve");
  gr.drop_below = t.number_or("drop_below", 0.0, 0.0, kInf, "m");
  if (gr.drop_below > 0) {
    bool found = false;
    for (double sv : gr.sieves) found = found || std::abs(sv - gr.drop_below) <= 1e-12 * sv;
    if (!found) t.fail("drop_below", "must be one of the sieves (the smallest size generated)");
    if (std::abs(gr.drop_below - gr.sieves[0]) <= 1e-12 * gr.sieves[0]) t.fail("drop_below", "must be below the largest sieve");
  }
  gr.renormalise = t.boolean_or("renormalise", true);
  gr.within = t.string_or("within", "uniform", {"uniform", "normal"}) == "normal" ? GenerationSpec::Within::normal : GenerationSpec::Within::uniform;
  gr.deviation = t.number_or("deviation", 0.25, 0.0, 10.0, "-", true);
  t.finish();
  return gr;
}

PlacementSpec parse_placement(Node& pl) {
  PlacementSpec P;
  P.initial_scale = pl.number_or("initial_scale", P.initial_scale, 0.05, 1.0, "-");
  P.increments = static_cast<int>(pl.integer_or("increments", P.increments, 1, 1000));
  P.cycles = pl.integer_or("cycles", P.cycles, 1, 100000000);
  P.overlap = pl.number_or("overlap", P.overlap, 0.0, 1.0, "-", true);
  P.local_damping = pl.number_or("local_damping", P.local_damping, 0.0, 0.99, "-");
  P.max_cycles = pl.integer_or("max_cycles", P.max_cycles, 0, 2000000000LL);
  pl.finish();
  return P;
}

}  // namespace rd::scene_detail
