// rollerdem command-line program.
//   rollerdem run SCENE [--out DIR] [--threads N] [--kernel NAME] [--space NAME] [--no-output] [--quiet]
//   rollerdem check SCENE      validate a scene and print its time step estimates
//   rollerdem info             kernel menu and execution spaces of this build
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdlib>

#include "core/runtime.hpp"
#include "core/scene.hpp"
#include "core/simulation.hpp"
#include "rollerdem_version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"rollerdem " ROLLERDEM_VERSION ": discrete element simulation of granular layers compacted by rollers"};
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("--threads", threads, "OpenMP threads (default: OMP_NUM_THREADS or all cores)");

  auto* run = app.add_subcommand("run", "run a scene and write its HDF5 + XDMF output");
  std::string scene_path;
  rd::RunOptions opt;
  bool no_output = false, print_hash = false;
  run->add_option("scene", scene_path, "scene file (TOML)")->required()->check(CLI::ExistingFile);
  run->add_option("--out", opt.out_dir, "output folder (created)");
  run->add_option("--kernel", opt.kernel, "kernel menu entry (default: chosen from the scene)");
  run->add_option("--space", opt.space, "execution space: default, openmp, serial, cuda, hip");
  run->add_option("--rebuild-every", opt.force_rebuild_every, "tests: extra neighbour rebuild with re-sort every N steps");
  run->add_flag("--no-output", no_output, "write no files");
  run->add_flag("--quiet", opt.quiet, "no progress lines");
  run->add_flag("--print-hash", print_hash, "print a hash of the final state (determinism checks)");
  run->add_option("--threads", threads, "OpenMP threads");

  auto* check = app.add_subcommand("check", "validate a scene and print its time step estimates");
  check->add_option("scene", scene_path, "scene file (TOML)")->required()->check(CLI::ExistingFile);
  auto* info = app.add_subcommand("info", "kernel menu and execution spaces of this build");

  CLI11_PARSE(app, argc, argv);
  opt.write_output = !no_output;
  rd::KokkosSession kokkos(threads);
  try {
    if (info->parsed()) {
      fmt::print("rollerdem {} ({})\nkernels:", ROLLERDEM_VERSION, ROLLERDEM_GIT_REVISION);
      for (const auto& k : rd::kernel_menu()) fmt::print(" {}", k);
      fmt::print("\nexecution spaces:");
      for (const auto& s : rd::available_spaces()) fmt::print(" {}", s);
      fmt::print("\n");
      return 0;
    }
    rd::Scene scene = rd::load_scene(scene_path);
    if (check->parsed()) {
      opt.quiet = false;
      rd::Simulation sim(scene, opt);
      fmt::print("{}: valid; kernel {}, {} particles to generate\n", scene_path, sim.engine().kernel_name(), [&] {
        long long n = 0;
        for (const auto& b : scene.engine.blocks) n += b.count;
        return n;
      }());
      return 0;
    }
    rd::Simulation sim(scene, opt);
    if (!opt.quiet)
      fmt::print("scene {}: {}D, kernel {}, space {}, dt {:.4g} s\n", scene.name, scene.engine.dim, sim.engine().kernel_name(),
                 sim.engine().space_name(), sim.dt());
    const rd::RunSummary s = sim.run();
    if (!opt.quiet) {
      fmt::print("done: {} particles, {} steps, t = {:.4f} s in {:.1f} s wall ({:.3g} particle-steps/s), {} contacts at the end\n", s.particles,
                 s.steps, s.sim_time, s.wall_seconds, s.steps * double(s.particles) / std::max(s.wall_seconds, 1e-9), s.contacts);
      if (!s.h5_path.empty()) fmt::print("output: {} and {} (open the .xdmf in ParaView)\n", s.h5_path, s.xdmf_path);
    }
    if (print_hash) fmt::print("state hash: {:016x}\n", s.state_hash);
    return 0;
  } catch (const rd::SceneError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  } catch (const rd::SimulationError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
}
