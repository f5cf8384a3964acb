"""rollerdem from Python: scenes, runs in steps, particle arrays as NumPy, callbacks, sweeps.

The manual is docs/python.md. Everything here drives the same engine, scene checker and output as the
``rollerdem`` command line; ``_rollerdem`` is its compiled part (apps/python/module.cpp).
"""
import csv
import os
import subprocess

from ._rollerdem import (Scene, SceneError, Simulation, SimulationError, __version__, git_revision,
                         initialize, threads)
from ._paths import EXECUTABLE as executable

__all__ = ["Scene", "SceneError", "Simulation", "SimulationError", "initialize", "threads", "sweep",
           "executable", "__version__", "git_revision"]


def _toml_value(v):
    """A sweep axis value as the command line takes it (TOML text)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(v)


def sweep(scene, axes=None, out="sweep", jobs=None, case_threads=None, preset=None, mpi_ranks=None,
          mpirun=("mpirun",), extra=(), check=True):
    """Run ``rollerdem sweep`` (each case in its own process) and return its summary.csv as a dict of lists.

    scene: the base scene file; axes: {key: [values]} (the product is swept; a str value is passed as the
    command line's own ``lo:hi:n`` or ``v1,v2`` text); preset: one of the command line's presets instead;
    mpi_ranks: run it as ``mpirun -np N`` (docs/python.md). A rerun skips complete cases, as on the command line.
    """
    cmd = [executable, "sweep"]
    if scene is not None:
        cmd.append(os.fspath(scene))
    if preset:
        cmd += ["--preset", preset]
    for key, values in (axes or {}).items():
        text = values if isinstance(values, str) else ",".join(_toml_value(v) for v in values)
        cmd += ["--axis", f"{key}={text}"]
    cmd += ["--out", os.fspath(out), "--no-plot"]
    if jobs:
        cmd += ["--jobs", str(jobs)]
    if case_threads:
        cmd += ["--case-threads", str(case_threads)]
    cmd += list(extra)
    if mpi_ranks:
        cmd = list(mpirun) + ["-np", str(mpi_ranks)] + cmd
    done = subprocess.run(cmd, capture_output=True, text=True)
    if check and done.returncode != 0:
        raise SimulationError(f"rollerdem sweep exited with {done.returncode}:\n{done.stdout[-4000:]}{done.stderr[-4000:]}")
    table = {}
    path = os.path.join(os.fspath(out), "summary.csv")
    if os.path.exists(path):
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                for k, v in row.items():
                    if k not in ("status", "result", "state_hash", "hash"):
                        try:
                            v = float(v)
                        except (TypeError, ValueError):
                            pass
                    table.setdefault(k, []).append(v)
    return table
