"""The Python module (docs/python.md): scenes from dicts, stepping, views, controls, callbacks, sweeps.

Run by ctest (tests/CMakeLists.txt) with PYTHONPATH on build/python and one OpenMP thread.
"""
import copy
import os
import pathlib
import re
import subprocess
import sys
import textwrap
import threading
import tomllib

import numpy as np
import pytest

import rollerdem

SOURCE = pathlib.Path(os.environ.get("ROLLERDEM_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
SCENE = SOURCE / "tests" / "scenes" / "restart.toml"  # 250 discs, a vibrating drum, every measurement


def scene_dict():
    with open(SCENE, "rb") as f:
        return tomllib.load(f)


@pytest.fixture(scope="module")
def reference():
    """The scene run whole from its TOML file, in this process."""
    sim = rollerdem.Simulation(SCENE, write_output=False)
    sim.run()
    return sim.finish()


def test_a_scene_from_a_dict_runs_bitwise_like_its_toml(reference):
    sim = rollerdem.Simulation(rollerdem.Scene.from_dict(scene_dict()), write_output=False)
    sim.run()
    assert sim.finish()["state_hash"] == reference["state_hash"]
    assert reference["passes"] == 2 and reference["complete"]
    # a vibrating drum's readings per pass (core/readings.hpp), as /series/readings rows
    assert len(reference["readings"]) == 2 and all(r["cycles"] >= 4 and r["cmv"] >= 0 for r in reference["readings"])


def test_a_run_in_steps_with_callbacks_ends_where_the_whole_run_does(reference):
    sim = rollerdem.Simulation(scene_dict(), write_output=False)
    seen = []
    sim.add_callback(lambda s: seen.append(s.steps), every_steps=97)
    sim.start()
    first = sim.steps
    total = 0
    for n in (1, 10, 333, 1000):
        sim.step(n)
        total += n
    assert sim.steps == first + total
    sim.run()  # the rest, to the scene's end
    summary = sim.finish()
    assert summary["state_hash"] == reference["state_hash"]
    assert seen == [k for k in range(first + 1, summary["steps"] + 1) if k % 97 == 0]


def test_every_time_callbacks_and_a_callback_error_stops_the_run():
    sim = rollerdem.Simulation(scene_dict(), write_output=False)
    times = []
    sim.add_callback(lambda s: times.append(s.time), every_time=0.01)
    sim.start()
    t0 = sim.time
    sim.run(0.05)
    assert abs(sim.time - t0 - 0.05) < sim.dt
    assert len(times) in (4, 5, 6)
    assert np.allclose(np.diff(times), round(0.01 / sim.dt) * sim.dt)

    def fail(s):
        raise ValueError("stop here")

    sim.add_callback(fail, every_steps=3)
    steps = sim.steps
    with pytest.raises(ValueError, match="stop here"):
        sim.step(10)
    assert sim.steps - steps <= 3
    with pytest.raises(RuntimeError, match="cannot advance"):
        sim2 = rollerdem.Simulation(scene_dict(), write_output=False)
        sim2.add_callback(lambda s: s.step(1), every_steps=1)
        sim2.step(1)


def test_bad_input_raises_the_scene_checkers_message(tmp_path):
    bad = scene_dict()
    bad["roller"]["frequency"] = -5.0
    with pytest.raises(rollerdem.SceneError) as from_dict:
        rollerdem.Scene.from_dict(bad, path="mine.toml")
    text = SCENE.read_text().replace("frequency = 15.0", "frequency = -5.0")
    (tmp_path / "mine.toml").write_text(text)
    with pytest.raises(rollerdem.SceneError) as from_file:
        rollerdem.Scene.load(str(tmp_path / "mine.toml"))
    msg = str(from_dict.value)
    assert "roller.frequency" in msg and "-5" in msg
    # the same checker's message: the file's, with the dict's name for the file's and no line number (a dict has
    # no lines)
    file_msg = re.sub(r"^(.*?mine\.toml):\d+:", r"\1:", str(from_file.value)).replace(str(tmp_path / "mine.toml"), "mine.toml")
    assert msg == file_msg
    with pytest.raises(rollerdem.SceneError, match="not a TOML value"):
        rollerdem.Scene.from_dict({"scene": {"name": None}})
    with pytest.raises(rollerdem.SceneError, match="unknown"):
        rollerdem.Scene.from_dict({**scene_dict(), "rollr": {"mass": 1.0}})
    # with_key: as a sweep axis sets it, through the same checker
    assert "frequency = 20" in rollerdem.Scene.load(str(SCENE)).with_key("roller.frequency", 20.0).text
    with pytest.raises(rollerdem.SceneError):
        rollerdem.Scene.load(str(SCENE)).with_key("roller.frequency", -1.0)


def test_views_share_the_engines_memory_and_copies_come_in_id_order():
    sim = rollerdem.Simulation(scene_dict(), write_output=False)
    sim.start()
    x, ids = sim.view("x"), sim.view("id")
    assert x.shape == (sim.num_particles, 2) and not x.flags.writeable
    with pytest.raises(ValueError):
        x[0, 0] = 1.0
    assert x.__array_interface__["data"][0] == sim.view("x").__array_interface__["data"][0]  # no copy
    copies = sim.particles()
    assert np.array_equal(copies["id"], np.arange(sim.num_particles))
    assert np.array_equal(copies["x"][ids], x)  # row k of the view is particle ids[k]
    assert np.array_equal(copies["radius"][ids], sim.view("radius"))
    before = x.copy()
    sim.step(5)
    moved = sim.view("x")
    assert not np.array_equal(moved, before)
    with pytest.raises(RuntimeError, match="no per-particle array"):
        sim.view("nonsense")


def test_velocities_and_flags_set_between_steps():
    sim = rollerdem.Simulation(scene_dict(), write_output=False)
    sim.start()
    p = sim.particles()
    top = int(np.argmax(p["x"][:, 1]))  # the highest particle: free of contacts above it
    low = int(np.argmin(p["x"][:, 1]))
    sim.set_flags([low], [3])  # fixed and rotation locked
    sim.set_velocities([low], [[0.0, 0.0]])
    sim.set_angular_velocities([low], [0.0])
    sim.set_velocities([top], [[0.5, 2.0]])
    sim.step(1)
    q = sim.particles()
    assert sim.view("flags")[list(sim.view("id")).index(low)] == 3  # (flags: the engine's array, rows by id)
    assert np.array_equal(q["w"][low], 0.0)
    assert abs(q["v"][top, 0] - 0.5) < 0.05 and abs(q["v"][top, 1] - 2.0) < 0.05
    sim.step(200)
    r = sim.particles()
    assert np.array_equal(r["x"][low], q["x"][low])  # fixed with zero velocity: not moved, bit for bit
    assert r["w"][low] == 0.0
    with pytest.raises(RuntimeError, match="particle id 100000"):
        sim.set_velocities([100000], [[0.0, 0.0]])
    with pytest.raises(RuntimeError, match="allowed 0 to 3"):
        sim.set_flags([0], [4])
    with pytest.raises(RuntimeError, match="expected 2"):
        sim.set_velocities([0], [1.0])


def test_contacts_machine_measurements_and_series():
    sim = rollerdem.Simulation(scene_dict(), write_output=False)
    sim.run(0.1)
    c = sim.contacts()
    assert len(c["id_i"]) > 100
    assert np.allclose(np.linalg.norm(c["normal"], axis=1), 1.0)
    assert np.all(c["id_i"] != c["id_j"])
    assert np.all(c["normal_force"] > 0)  # (cohesionless: in force means compressed)
    # the normal force is the force's component along the normal
    assert np.allclose(np.einsum("ij,ij->i", c["force"], c["normal"]), c["normal_force"], rtol=1e-9, atol=1e-9)
    m = sim.machine()
    assert m is not None and 0.25 <= m["x"] <= 0.55
    e = sim.energy()
    assert e["time"] == pytest.approx(sim.time)
    meas = sim.measurements()
    assert set(meas) == {"regions", "layers", "walls"}
    assert set(sim.series_names) >= {"energy", "machine", "layers", "regions", "walls", "settlement"}
    assert np.max(np.diff(sim.series("machine")["time"])) <= 1 / (20 * 15.0) + 1e-12  # 20 rows per period
    energy = sim.series("energy")
    assert len(energy["time"]) >= 2 and np.all(np.diff(energy["time"]) > 0)
    assert sim.series_units("energy")["time"] == "s"
    machine = sim.series("machine")
    assert m["time"] == pytest.approx(sim.time) and 0 <= sim.time - machine["time"][-1] <= 0.002 + 1e-9  # a row every 2 ms
    assert abs(machine["x"][-1] - m["x"]) <= 1.0 * 0.002 + 1e-9  # the drum at 1 m/s
    with pytest.raises(KeyError):
        sim.series("nonsense")


def test_the_gil_is_free_while_the_engine_runs():
    sim = rollerdem.Simulation(scene_dict(), write_output=False)
    sim.start()
    ticks = []
    running = threading.Event()
    done = threading.Event()

    def count():
        running.set()
        while not done.is_set():
            ticks.append(1)

    t = threading.Thread(target=count)
    t.start()
    running.wait()
    n0 = len(ticks)
    sim.step(3000)
    n1 = len(ticks)
    done.set()
    t.join()
    # while the step loop ran in C++ the other thread kept going
    assert n1 - n0 > 1000


def test_one_kokkos_per_process_and_its_thread_count():
    assert rollerdem.threads() == 1  # OMP_NUM_THREADS=1 (tests/CMakeLists.txt) at the first use
    rollerdem.initialize(threads=1)  # the same count: fine
    with pytest.raises(RuntimeError, match="already initialised in this process with 1 threads"):
        rollerdem.initialize(threads=2)


def test_interpreter_exit_finalises_kokkos_with_views_alive(tmp_path):
    script = textwrap.dedent(f"""
        import rollerdem
        sim = rollerdem.Simulation({str(SCENE)!r}, out_dir={str(tmp_path)!r})
        sim.step(10)
        x = sim.view("x")
        other = rollerdem.Simulation({str(SCENE)!r}, write_output=False)
        print("ok", x.shape)
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=os.environ)
    assert done.returncode == 0, done.stderr
    assert "ok (250, 2)" in done.stdout
    assert "Kokkos" not in done.stderr and "error" not in done.stderr.lower(), done.stderr
    # the run's file was left readable: rollerdem recover says what it holds
    h5 = tmp_path / "restart.h5"
    assert h5.exists()
    check = subprocess.run([rollerdem.executable, "recover", str(h5)], capture_output=True, text=True)
    assert check.returncode == 0, check.stdout + check.stderr


def test_a_sweep_from_python(tmp_path, reference):
    table = rollerdem.sweep(SCENE, axes={"roller.frequency": [15.0, 20.0]}, out=tmp_path / "sw", jobs=2, case_threads=1)
    assert table["case"] == [0.0, 1.0]
    assert table["status"] == ["complete", "complete"]
    # the command line's case at the scene's own frequency ends where this process's run of it did
    assert int(table["state_hash"][0], 16) == reference["state_hash"]
    assert table["state_hash"][1] != table["state_hash"][0]
    assert table["cmv"][0] == pytest.approx(reference["readings"][-1]["cmv"], rel=1e-9)  # the readings in the summary
    again = rollerdem.sweep(SCENE, axes={"roller.frequency": [15.0, 20.0]}, out=tmp_path / "sw", jobs=2, case_threads=1)
    assert again["state_hash"] == table["state_hash"]
