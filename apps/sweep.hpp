// `rollerdem sweep`: every combination of the axes' values of a base scene, each case a child process of this
// program. Cases with the same specimen (every key but the machine's, the measurements', the output's and
// run.time: see specimen_text) start from one prepared state, saved once; a case already complete (same case
// hash: its full scene text and this build) is skipped on a rerun; a failed case is reported and the others go on.
// Under mpirun (apps/mpi_world.hpp) the ranks share the work: the k-th specimen to prepare and the k-th case to run
// go to rank k mod N, the ranks exchange their statuses, and rank 0 writes the summary; a case dies with its rank.
//
// Layout of the output folder:
//   specimens/<specimen hash>.state      prepared beds (rd::io::write_state_file)
//   specimens/<specimen hash>/           the preparation's own output and log
//   cases/<case hash>/scene.toml         the case's scene; its run writes <output.file>, log.txt, summary.csv
//   summary.csv, summary.h5              one row per case: status, axis values, results (see write_summary)
//   sweep.png                            final porosity per layer vs the first axis (scripts/plot.py)
#pragma once
#include <string>
#include <vector>

#include "core/simulation.hpp"

namespace rd::app {

struct SweepAxis {
  std::string key;                  // scene key path, e.g. roller.frequency or contact[0].mu
  std::vector<std::string> values;  // TOML values
  // zipped axes (--zip) advance together, as one axis of tuples crossed with the others: the k-th case of the
  // group takes every zipped axis's k-th value (a mixture's fraction with its counts, a mass with its force)
  bool zipped = false;
};

// A sweep the papers ran, by name (`rollerdem sweep --preset NAME`): its base scene and axes; empty if unknown.
struct SweepPreset {
  std::string scene, about;
  std::vector<SweepAxis> axes;
};
SweepPreset sweep_preset(const std::string& name, const std::string& scenes_dir);
std::vector<std::string> sweep_preset_names();

struct SweepOptions {
  std::string base_scene, out_dir = "out/sweep";
  std::vector<SweepAxis> axes;
  int jobs = 1;     // cases at once
  int threads = 0;  // OpenMP threads per case (0: cores / jobs)
  bool plot = true;
  std::string program;  // the rollerdem that runs the cases (empty: this one), e.g. a float-pair build's
  // long cases: each stops its run phase after max_hours of wall time (0: no limit), and with checkpoint_minutes > 0
  // writes a checkpoint every that many minutes (and at the stop); a rerun of the sweep resumes every case that
  // did not complete from its newest checkpoint, ending bitwise as an uninterrupted run would
  double max_hours = 0.0, checkpoint_minutes = 0.0;
};

// Parses "key=v1,v2,v3" or "key=lo:hi:n" (n values evenly spaced, both ends included). Throws SceneError.
SweepAxis parse_axis(const std::string& spec, bool zipped = false);
// The cases of the axes: each a value index per axis, the last crossed axis fastest; the zipped axes (equal
// lengths, else SceneError naming them) as one axis at the place of the first of them.
std::vector<std::vector<std::size_t>> sweep_cases(const std::vector<SweepAxis>& axes);
// Returns 0 when every case completed, 1 when some failed, 4 when none failed but some stopped at max_hours; throws SceneError for bad input before any case runs.
int run_sweep(const SweepOptions& opt);

// One row of results of a run: header and values in the same order (the case summary file of a sweep).
std::vector<std::pair<std::string, std::string>> summary_row(const RunSummary& s);
void write_summary_file(const std::string& path, const RunSummary& s);

// The whole file as text; SceneError naming it when it cannot be read.
std::string read_text_file(const std::string& path);

// The cells of one line of a summary CSV (its cells hold no commas: csv_cell replaces them).
std::vector<std::string> split_csv_line(const std::string& line);

// The Python that has Debian's h5py and matplotlib: /usr/bin/python3 when present (a python3 earlier on PATH,
// e.g. pyenv's, may lack them), else python3.
std::string python();

// A word for /bin/sh: single-quoted, a quote inside as '\''.
std::string shell_quote(const std::string& word);

}  // namespace rd::app
