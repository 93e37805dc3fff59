"""Tests of the Python package `isomorph` (run by tests/run-all.sh in the validation venv).

Every public function and method is exercised; errors are checked to carry the command
line's messages (the CLI is run on the same bad input and its `error: ...` line compared);
and the arrays the package gives are checked to hold the same bits as the files the CLI
writes for the same scene.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import isomorph
from isomorph import errors

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "tests" / "scenes"
SMALL = {"n": 256, "steps": 60}


def staged_scene() -> "isomorph.Scene":
    """The Lucy scene as two stages (the second with a smaller dt)."""
    d = isomorph.Scene.builtin("lucy").set("n", 100).to_dict()
    del d["steps"]
    d["stages"] = [{"name": "first", "steps": 10}, {"name": "second", "steps": 10, "dt": 0.02}]
    return isomorph.Scene.from_dict(d)


@pytest.fixture(scope="session")
def cli() -> Path:
    """The isomorph binary (ISOMORPH_BIN, else target/release/isomorph built by cargo)."""
    env = os.environ.get("ISOMORPH_BIN")
    if env:
        return Path(env)
    subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "isomorph"], cwd=ROOT, check=True)
    return ROOT / "target" / "release" / "isomorph"


def cli_error(cli: Path, *args: str) -> str:
    """The message the CLI prints for a failing command (its stderr line after `error: `)."""
    r = subprocess.run([str(cli), *args], capture_output=True, text=True)
    assert r.returncode != 0, r.stdout
    lines = [line for line in r.stderr.splitlines() if line.startswith("error: ")]
    assert lines, r.stderr
    return lines[-1][len("error: "):]


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


# --- scenes -----------------------------------------------------------------------------


def test_builtin_scenes_and_their_json() -> None:
    assert isomorph.builtin_scenes() == ["lucy", "eam"]
    lucy = isomorph.Scene.builtin("lucy")
    assert (lucy.name, lucy.dimension, lucy.engine, lucy.model_kind) == ("lucy", 2, "md", "lucy")
    assert (lucy.integrator, lucy.dt, lucy.steps, lucy.stages) == ("velocity-verlet", 0.05, 2000, 0)
    assert lucy.description and "Lucy" in lucy.description
    assert lucy["model.h"] == 3.0 and lucy.get("lattice.cells") == [40, 40]
    with pytest.raises(KeyError):
        lucy.get("model.nothing")
    again = isomorph.Scene.from_json(lucy.to_json())
    assert again == lucy and isomorph.Scene.from_dict(lucy.to_dict()) == lucy
    assert json.loads(lucy.to_json(indent=False)) == lucy.to_dict()
    assert "Scene(" in repr(lucy)


def test_scene_file_and_base_dir(tmp_path: Path) -> None:
    path = SCENES / "continuum" / "viscous_conducting.json"
    scene = isomorph.Scene.read(path)
    assert scene.model_kind == "continuum" and Path(scene.base_dir) == path.parent
    moved = isomorph.Scene.from_json(path.read_text(), name="x", base_dir=tmp_path)
    assert Path(moved.base_dir) == tmp_path
    staged = staged_scene()
    assert staged.stages == 2 and staged.steps == 20 and staged["stages.1.dt"] == 0.02


def test_set_follows_the_rules_of_the_command_line() -> None:
    lucy = isomorph.Scene.builtin("lucy")
    assert lucy.set("n", 400)["lattice.count"] == 400 and "cells" not in lucy.set("n", 400)["lattice"]
    assert lucy.set("h", 2.5)["model.h"] == 2.5
    assert lucy.set("integrator", "rk4").integrator == "rk4"
    assert lucy.set("species_masses", [0.7, 1.3])["species_masses"] == [0.7, 1.3]
    assert lucy.set("dt", "0.01").dt == 0.01  # a string is taken as --set takes it: JSON if it parses
    both = lucy.with_overrides({"n": 100, "steps": 5})
    assert both == lucy.with_overrides(["n=100", "steps=5"]) == lucy.with_overrides("n=100").set("steps", 5)
    assert lucy.steps == 2000  # scenes are immutable


def test_a_bad_field_raises_the_cli_message(cli: Path) -> None:
    lucy = isomorph.Scene.builtin("lucy")
    with pytest.raises(errors.InvalidInputError) as bad_dt:
        lucy.set("dt", -1)
    assert bad_dt.value.field == "dt" and "a finite time step > 0, got -1" in bad_dt.value.expected
    assert isinstance(bad_dt.value, ValueError) and isinstance(bad_dt.value, isomorph.IsomorphError)
    assert str(bad_dt.value) == cli_error(cli, "compare", "lucy", "--set", "dt=-1")
    with pytest.raises(errors.ParseError) as unknown:
        lucy.set("model.hh", 3)
    assert str(unknown.value) == cli_error(cli, "compare", "lucy", "--set", "model.hh=3")
    assert "unknown field `hh`" in str(unknown.value)
    with pytest.raises(errors.InvalidInputError) as index:
        staged_scene().set("stages.9.steps", 1)
    assert "an index below 2" in str(index.value)
    with pytest.raises(errors.InvalidInputError):
        lucy.with_overrides(["no-equals-sign"])
    with pytest.raises(errors.InvalidInputError):
        lucy.with_overrides(42)


def test_a_bad_file_raises_the_cli_message(cli: Path, tmp_path: Path) -> None:
    missing = tmp_path / "missing.json"
    with pytest.raises(errors.FileError) as gone:
        isomorph.Scene.read(missing)
    assert isinstance(gone.value, OSError) and gone.value.path == str(missing)
    assert str(gone.value) == cli_error(cli, "run", str(missing), "--out", str(tmp_path / "o"))
    broken = tmp_path / "broken.json"
    broken.write_text('{"dimension": 2,\n "dt": }')
    with pytest.raises(errors.ParseError) as parse:
        isomorph.Scene.read(broken)
    assert parse.value.path == str(broken) and parse.value.line == 2
    assert str(parse.value) == cli_error(cli, "run", str(broken), "--out", str(tmp_path / "o"))



@pytest.mark.parametrize("name", sorted(json.loads((SCENES / "bad" / "expected.json").read_text())))
def test_every_bad_scene_raises_what_the_cli_prints(cli: Path, tmp_path: Path, name: str) -> None:
    """tests/scenes/bad/: refused when built or when stepped, with the CLI's message."""
    bad = SCENES / "bad" / name
    expected = json.loads((SCENES / "bad" / "expected.json").read_text())[name]
    with pytest.raises(isomorph.IsomorphError) as e:
        sim = isomorph.Simulation(bad)
        sim.step(sim.scene.steps)
    assert expected in str(e.value)
    # The CLI adds where it left the last good state; a Simulation writes no files.
    cli_message = cli_error(cli, "run", str(bad), "--out", str(tmp_path / "o"))
    cli_message = re.sub(r"; the last good state \(step \d+\) is in \S*last_good\.xyz$", "", cli_message)
    assert str(e.value) == cli_message


@pytest.mark.parametrize("name", sorted(p.name for p in (SCENES / "stages").glob("bad_*.json")))
def test_bad_staged_scenes_raise_what_the_cli_prints(cli: Path, tmp_path: Path, name: str) -> None:
    bad = SCENES / "stages" / name
    with pytest.raises(isomorph.IsomorphError) as e:
        isomorph.run(bad, tmp_path / "py")
    assert str(e.value) == cli_error(cli, "run", str(bad), "--out", str(tmp_path / "cli"))


def test_bad_trajectory_file_raises_the_cli_message(cli: Path, tmp_path: Path) -> None:
    bad = tmp_path / "bad.xyz"
    bad.write_text("3\nLattice=\"1 0 0 0 1 0 0 0 1\" Properties=species:S:1:pos:R:3\nA 0 0 0\n")
    with pytest.raises(errors.ParseError) as e:
        isomorph.read_extxyz(bad)
    assert str(e.value) == cli_error(cli, "fields", str(bad), "--out", str(tmp_path / "f"))
    with pytest.raises(errors.ParseError) as f:
        isomorph.fields(bad)
    assert str(f.value) == str(e.value)


# --- simulations --------------------------------------------------------------------------


def test_simulation_state_arrays_and_metadata() -> None:
    sim = isomorph.Simulation("lucy", set=SMALL)
    n = sim.n
    assert len(sim) == n and 240 < n <= 256 and sim.dimension == 2 and sim.engine == "md"
    assert sim.integrator == "velocity-verlet" and sim.conserves_energy and sim.dt == 0.05
    assert "MD" in sim.description and "Simulation(" in repr(sim)
    assert sim.scene["lattice.count"] == 256
    for name in ("positions", "velocities"):
        a = getattr(sim, name)
        assert a.shape == (n, 2) and a.dtype == np.float64 and not a.flags.writeable
    for name in ("masses", "density", "specific_energy"):
        assert getattr(sim, name).shape == (n,)
    with pytest.raises(ValueError):
        sim.positions[0, 0] = 1.0  # a snapshot, read-only: a write that would not reach the state fails
    before = sim.positions
    t = sim.step(10)
    assert t["step"] == 10 and sim.step_count == 10 and sim.time == pytest.approx(0.5)
    assert not np.array_equal(before, sim.positions), "a snapshot does not follow the state"
    assert set(t) == {"step", "time", "kinetic", "potential", "total", "temperature", "pressure"}
    assert sim.thermo == t and sim.initial_thermo["step"] == 0
    assert sim.accelerations is not None and sim.accelerations.shape == (n, 2)
    history = sim.thermo_history()
    assert list(history["step"]) == [0.0, 10.0]
    sim.step(7)
    assert list(sim.thermo_history()["step"]) == [0.0, 10.0, 17.0]
    assert sim.max_relative_energy_drift < 1e-3 and sim.warnings == []
    assert sim.time_step_limits() == []
    assert sim.measure()["step"] == 17
    box = sim.box
    assert box["boundaries"] == ["periodic", "periodic"] and box["pbc"] == [True, True]
    wrapped = sim.wrapped_positions()
    assert np.all((wrapped >= 0) & (wrapped < np.array(box["lengths"])))


def test_assigning_state_checks_it_and_restarts_the_integrator() -> None:
    sim = isomorph.Simulation("lucy", set=SMALL)
    sim.step(20)
    v = sim.velocities
    sim.velocities = -v
    assert np.array_equal(sim.velocities, -v) and sim.accelerations is None
    sim.step(20)
    with pytest.raises(errors.InvalidInputError, match=rf"shape \({sim.n}, 2\)"):
        sim.velocities = np.zeros((3, 2))
    bad = np.array(sim.positions)
    bad[5, 0] = np.nan
    with pytest.raises(errors.InvalidInputError, match="position of particle 5"):
        sim.positions = bad
    sim.positions = sim.positions + 0.0
    sim.dt = 0.02
    assert sim.dt == 0.02
    with pytest.raises(errors.InvalidInputError):
        sim.dt = -1.0
    spam = isomorph.Simulation("lucy", engine="spam", set=SMALL)
    spam.specific_energy = np.ones(spam.n)
    with pytest.raises(errors.InvalidInputError):
        spam.specific_energy = np.ones(3)


def test_velocities_can_be_assigned_while_particles_sit_outside_the_box() -> None:
    """Between list rebuilds the engine holds positions unwrapped (up to a skin outside a
    periodic box); assigning velocities then must neither fail nor move them."""
    a = np.sqrt(2 / np.sqrt(3))  # a 20 x 20 block expanding into a box twice its size (a list, not all pairs)
    box = {"lower": [0.0, 0.0], "lengths": [40 * a, 20 * a * np.sqrt(3)]}
    sim = isomorph.Simulation("lucy", set={"lattice.cells": [20, 20], "box": box, "temperature": 0.0})
    lengths = np.array(sim.box["lengths"])
    for _ in range(200):
        sim.step(1)
        if np.any((sim.positions < 0) | (sim.positions >= lengths)):
            break
    else:
        pytest.fail("no particle was ever outside the box between list rebuilds")
    before = sim.positions
    sim.velocities = -sim.velocities
    assert np.array_equal(bits(sim.positions), bits(before))
    sim.positions = before
    assert np.all((sim.positions >= 0) & (sim.positions < lengths)), "assigned positions are wrapped"


def test_time_reversal_returns_near_the_start() -> None:
    sim = isomorph.Simulation("lucy", set=SMALL)
    start = sim.positions
    sim.step(40)
    sim.velocities = -sim.velocities
    sim.step(40)
    assert np.max(np.abs(sim.positions - start)) < 1e-9


def test_lucy_twins_are_the_same_bits_and_offset_by_the_self_term() -> None:
    md = isomorph.Simulation("lucy", engine="md", set=SMALL)
    spam = isomorph.Simulation("lucy", engine="spam", set=SMALL)
    md.step(60)
    spam.step(60)
    assert np.array_equal(bits(md.positions), bits(spam.positions))
    assert np.array_equal(bits(md.velocities), bits(spam.velocities))
    w0 = isomorph.lucy_kernel(0.0, 3.0, 2)[0]
    offset = spam.thermo["total"] - md.thermo["total"]
    assert offset == pytest.approx(md.n * float(w0) / 2, rel=1e-12)


def test_arrays_and_cli_files_hold_the_same_bits(cli: Path, tmp_path: Path) -> None:
    scene = isomorph.Scene.builtin("eam").with_overrides({"n": 300, "steps": 45, "output.every": 15})
    scene_file = tmp_path / "scene.json"
    scene_file.write_text(scene.to_json())
    out = tmp_path / "cli"
    subprocess.run([str(cli), "run", str(scene_file), "--out", str(out)], check=True, capture_output=True)
    frames = isomorph.read_extxyz(out / "trajectory.xyz")
    assert [f["step"] for f in frames] == [0, 15, 30, 45]
    sim = isomorph.Simulation(scene_file)
    for chunk, frame in zip([0, 15, 15, 15], frames):
        sim.step(chunk) if chunk else None
        assert sim.step_count == frame["step"]
        assert np.array_equal(bits(sim.wrapped_positions()), bits(frame["positions"]))
        assert np.array_equal(bits(sim.velocities), bits(frame["velocities"]))
        assert np.array_equal(bits(sim.masses), bits(frame["masses"]))
        if chunk:
            assert np.array_equal(bits(sim.density), bits(frame["density"]))
            assert np.array_equal(bits(sim.specific_energy), bits(frame["specific_energy"]))
    assert sim.extxyz() == (out / "final.xyz").read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert sim.thermo["total"] == summary["thermo"][-1]["total"]
    ours = tmp_path / "ours.xyz"
    sim.write_extxyz(ours)
    assert ours.read_text() == (out / "final.xyz").read_text()
    sim.write_extxyz(tmp_path / "traj.xyz", append=True)
    sim.step(5)
    sim.write_extxyz(tmp_path / "traj.xyz", append=True)
    assert [f["step"] for f in isomorph.read_extxyz(tmp_path / "traj.xyz")] == [45, 50]


def test_to_ase_matches_what_ase_reads_from_the_file(tmp_path: Path) -> None:
    ase_io = pytest.importorskip("ase.io")
    sim = isomorph.Simulation("lucy", set={"n": 100, "species_masses": [0.7, 1.3]})
    sim.step(30)
    atoms = sim.to_ase()
    path = tmp_path / "state.xyz"
    sim.write_extxyz(path)
    read = ase_io.read(path)
    assert np.array_equal(atoms.positions, read.positions)
    assert np.array_equal(atoms.cell[:], read.cell[:]) and list(atoms.pbc) == list(read.pbc)
    assert np.array_equal(atoms.get_masses(), read.get_masses())
    assert np.allclose(atoms.get_momenta(), read.get_momenta(), rtol=0, atol=1e-15)
    assert np.array_equal(atoms.arrays["density"], sim.density)
    assert atoms.info["step"] == 30 and atoms.info["boundaries"] == "periodic periodic"
    assert np.array_equal(atoms.get_celldisp().ravel(), np.zeros(3))


def test_a_staged_scene_is_refused_with_the_reason() -> None:
    with pytest.raises(errors.InvalidInputError, match="use `isomorph run`"):
        isomorph.Simulation(staged_scene())


def test_time_step_refusal_and_the_drift_limit(cli: Path, tmp_path: Path) -> None:
    refused = SCENES / "continuum" / "bad_dt_above_sound_limit.json"
    with pytest.raises(errors.InvalidInputError) as e:
        isomorph.Simulation(refused)
    assert e.value.field == "dt" and str(e.value) == cli_error(cli, "run", str(refused), "--out", str(tmp_path))
    sim = isomorph.Simulation("lucy", set={"n": 200, "dt": 1.2, "output.max_relative_energy_drift": 1e-3})
    with pytest.raises(errors.UnstableError) as u:
        for _ in range(200):
            sim.step(5)
    assert isinstance(u.value, RuntimeError) and u.value.step > 0 and "reduce dt" in str(u.value)
    warned = isomorph.Simulation(SCENES / "continuum" / "warn_dt_after_heating.json")
    warned.step(100)
    assert len(warned.warnings) == 1 and "sound stability limit" in warned.warnings[0]
    assert warned.time_step_limits()[0]["name"] == "sound"


def test_the_gil_is_released_while_stepping() -> None:
    """Another thread runs Python while a step is inside Rust, and sees it there: reading the
    simulation then fails with PyO3's borrow error, because the step holds it mutably. With
    the GIL held through a step, the other thread could run only between steps, when nothing
    is borrowed, and would never see the error. No timing threshold: the main thread steps
    until the other thread has seen a step from inside (at most 2000 calls)."""
    sim = isomorph.Simulation("lucy", set={"n": 400})
    seen_inside, done = threading.Event(), threading.Event()
    unexpected: list[BaseException] = []

    def probe() -> None:
        while not done.is_set():
            try:
                sim.step_count
            except RuntimeError as e:
                if "borrowed" not in str(e):
                    unexpected.append(e)
                seen_inside.set()
                return
            time.sleep(0.0002)

    t = threading.Thread(target=probe)
    t.start()
    calls = 0
    try:
        while not seen_inside.is_set() and calls < 2000:
            sim.step(20)
            calls += 1
    finally:
        done.set()
        t.join()
    assert not unexpected, unexpected
    assert seen_inside.is_set(), f"no other thread ran during {calls} calls of step(20)"
    assert sim.step_count == 20 * calls


def test_a_panic_arrives_as_internal_error() -> None:
    with pytest.raises(errors.InternalError, match="deliberate panic"):
        isomorph._isomorph._panic_for_test()
    assert issubclass(errors.InternalError, Exception), "`except Exception` catches it (PyO3's PanicException is not an Exception)"


def test_fields_of_a_state_and_of_a_file(tmp_path: Path, cli: Path) -> None:
    sim = isomorph.Simulation("lucy", set={"n": 400, "output.every": 10})
    sim.step(10)
    f = sim.fields(h=3.0)
    nx, ny = f["grid"]
    assert f["names"] == ["rho", "vx", "vy", "e"] and f["rho"].shape == (ny, nx)
    cell = np.prod(f["spacing"])
    assert f["rho"].sum() * cell == pytest.approx(sim.masses.sum(), rel=2e-3)
    assert len(f["coordinates"]) == 2 and f["coordinates"][0].shape == (nx,)
    path = tmp_path / "one.xyz"
    sim.write_extxyz(path)
    g = isomorph.fields(path, frame=-1, out=tmp_path / "maps", field="vx")
    assert (g["frame"], g["frames"]) == (0, 1)
    assert np.array_equal(bits(g["rho"]), bits(f["rho"]))
    assert any(p.endswith("fields_0_vx.png") for p in g["files"])
    csv = np.loadtxt(tmp_path / "maps" / "fields_0.csv", delimiter=",", skiprows=1)
    assert np.array_equal(bits(csv[:, 2]), bits(f["rho"].ravel()))
    with pytest.raises(errors.InvalidInputError) as e:
        isomorph.fields(path, field="pressure")
    assert str(e.value) == cli_error(cli, "fields", str(path), "--field", "pressure", "--out", str(tmp_path / "m2"))
    with pytest.raises(errors.InvalidInputError):
        isomorph.fields(path, frame=3)
    with pytest.raises(errors.InvalidInputError):
        sim.fields(h=-1.0)


# --- commands -----------------------------------------------------------------------------


def test_compare_lucy_and_eam_as_the_cli_reports_them(cli: Path) -> None:
    report = isomorph.compare("lucy", set=SMALL)
    assert report["identical_steps"] == 60 and report["first_difference_step"] is None
    assert report["force_max_relative_difference_t0"] == 0.0
    r = subprocess.run([str(cli), "compare", "lucy", "--json", "--set", "n=256", "--set", "steps=60"],
                       capture_output=True, text=True, check=True)
    theirs = json.loads(r.stdout)
    for key in ("identical_steps", "energy_md", "energy_spam", "energy_offset", "separation", "masses"):
        assert report[key] == theirs[key], key
    eam = isomorph.compare("eam", set={"n": 256, "steps": 200})
    assert eam["lyapunov_exponent"] is not None and eam["force_max_relative_difference_t0"] < 1e-14
    tait = isomorph.compare(eos="tait", set={"n": 256, "steps": 100})
    assert "embedded-atom" in tait["engines"][1] or tait["engines"][1]
    own = isomorph.compare("lucy", scene=isomorph.Scene.builtin("lucy").set("n", 100).set("steps", 10))
    assert own["n_particles"] < 256
    with pytest.raises(errors.InvalidInputError, match="lucy or eam"):
        isomorph.compare("water")
    with pytest.raises(errors.InvalidInputError):
        isomorph.compare()


def test_lyapunov_writes_what_the_cli_writes(tmp_path: Path) -> None:
    report = isomorph.lyapunov("lucy", set={"n": 256, "steps": 400}, every=20, out=tmp_path)
    assert report["lyapunov_exponent"] > 0 and report["intervals"] > 0
    assert (tmp_path / "lyapunov.png").stat().st_size > 1000
    assert json.loads((tmp_path / "lyapunov.json").read_text()) == report
    with pytest.raises(errors.InvalidInputError, match="at least 5 renormalisation intervals"):
        isomorph.lyapunov("lucy", set={"steps": 10})


def test_validate_and_its_list() -> None:
    problems = isomorph.validation_problems()
    assert {p["name"] for p in problems} >= {"sound-barotropic", "shear-wave", "couette"}
    v = isomorph.validate("sound-barotropic", resolution=32)
    assert v["passed"] and v["resolution"] == 32 and v["relative_error"] < v["tolerance"]
    with pytest.raises(errors.InvalidInputError, match="one of all"):
        isomorph.validate("nope")
    with pytest.raises(errors.InvalidInputError, match="at least 8"):
        isomorph.validate("shear-wave", resolution=4)


def test_export_lammps_and_run(tmp_path: Path) -> None:
    deck = isomorph.export_lammps("lucy", tmp_path / "deck", set={"n": 100})
    assert deck["pair_style"].startswith("table ") and (tmp_path / "deck" / "in.isomorph").exists()
    with pytest.raises(errors.InvalidInputError):
        isomorph.export_lammps(SCENES / "continuum" / "viscous_conducting.json", tmp_path / "no")
    summary = isomorph.run("lucy", tmp_path / "run", set={"n": 100, "steps": 20})
    assert summary["steps"] == 20 and (tmp_path / "run" / "final.xyz").exists()
    staged = isomorph.run(staged_scene(), tmp_path / "staged", set=None)
    assert [s["name"] for s in staged["stages"]] == ["first", "second"] and staged["steps"] == 20


def test_study_finds_what_the_cli_finds(cli: Path, tmp_path: Path) -> None:
    """A bisection sweep as a function and as `isomorph study`: the same runs, outcomes and
    stability limits (every number but the wall-clock ones is the same for any job count)."""
    args = {"scene": "lucy", "set": {"n": 100}, "vary": {"temperature": [0.03, 3.0]}, "duration": 10}
    ours = isomorph.study(**args, bisect="dt=0.05..4", jobs=1)
    assert ours["files"] == [] and not (tmp_path / "cli").exists()
    r = subprocess.run([str(cli), "study", "--scene", "lucy", "--set", "n=100", "--vary", "temperature=0.03,3.0",
                        "--duration", "10", "--bisect", "dt=0.05..4", "--jobs", "2", "--json",
                        "--out", str(tmp_path / "cli")], capture_output=True, text=True, check=True)
    theirs = json.loads(r.stdout)
    limits = [(g["values"], g["largest_stable"], g["smallest_unstable"]) for g in ours["groups"]]
    assert limits == [(g["values"], g["largest_stable"], g["smallest_unstable"]) for g in theirs["groups"]]
    assert len(limits) == 2 and limits[0][1] > limits[1][1] > 0  # the hot fluid needs the smaller dt
    assert [(x["overrides"], x["outcome"]) for x in ours["runs"]] == [(x["overrides"], x["outcome"]) for x in theirs["runs"]]
    # a Scene object and a tuple bisection give the same; `out` writes the command's files
    scene = isomorph.Scene.builtin("lucy").set("n", 100)
    again = isomorph.study(scene=scene, vary=["temperature=0.03,3.0"], duration=10, bisect=("dt", 0.05, 4),
                           out=tmp_path / "py")
    assert [(g["largest_stable"], g["smallest_unstable"]) for g in again["groups"]] == [l[1:] for l in limits]
    assert {Path(f).name for f in again["files"]} >= {"results.csv", "results.json", "groups.csv"}
    # a spec file with a Scene object: the spec's own overrides stay, then `set`'s
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"name": "hot", "scene": "lucy", "set": ["temperature=0.3"], "duration": 1,
                                "axes": [{"key": "dt", "values": [0.05]}]}))
    hot = isomorph.study(spec, scene=scene, set={"seed": 3})
    assert hot["runs"][0]["metrics"]["n_particles"] == 100
    assert hot["runs"][0]["metrics"]["initial_temperature"] == pytest.approx(0.3)
    assert hot["spec"]["set"] == ["temperature=0.3", "seed=3"]
    spec = tmp_path / "missing.json"
    with pytest.raises(errors.FileError) as e:
        isomorph.study(spec)
    assert str(e.value) == cli_error(cli, "study", str(spec))
    with pytest.raises(errors.InvalidInputError) as e:
        isomorph.study(scene="lucy", vary="temperature")
    assert str(e.value) == cli_error(cli, "study", "--scene", "lucy", "--vary", "temperature")
    with pytest.raises(errors.InvalidInputError, match="at least 1"):
        isomorph.study(scene="lucy", jobs=0)


def test_kernel_and_threads() -> None:
    r = np.linspace(0, 4, 9).reshape(3, 3)
    w, dw = isomorph.lucy_kernel(r, h=3.0, dimension=2)
    w0, dw0 = isomorph.lucy_kernel(0.0)
    assert w0.shape == () and dw0.shape == () and float(w0) == pytest.approx(5 / (np.pi * 9))
    assert w.shape == (3, 3) and w[0, 0] == pytest.approx(5 / (np.pi * 9)) and w[-1, -1] == 0.0
    x = r / 3
    expected = np.where(x < 1, 5 / (np.pi * 9) * (1 + 3 * x) * (1 - x) ** 3, 0.0)
    assert np.allclose(w, expected, rtol=1e-14, atol=0)
    assert np.all(dw <= 0)
    with pytest.raises(errors.InvalidInputError):
        isomorph.lucy_kernel(1.0, h=0.0)
    assert isomorph.threads() >= 1
    with pytest.raises(errors.InvalidInputError):
        isomorph.set_threads(0)
    with pytest.raises(isomorph.IsomorphError, match="could not start"):
        isomorph.set_threads(1)  # the pool already exists: it is built once per process
    assert isomorph.__version__
