"""LAMMPS as the outside check, at small N (tests/run-all.sh runs this file with the venv's python).

Each scene check runs validation/lammps_check.py as a subprocess (LAMMPS in its own process, as a
user would run it) and asserts the issue's acceptance: forces at t = 0 within the stated
interpolation error (<= 1e-6 relative), positions within 1e-6 over the first 100 steps, energy,
temperature, pressure and g(r) within their error bars, and a 2-rank mpirun run of the same deck
with the same statistics as the 1-rank run. Sizes: N about 1000, 4000-7000 steps (about two
minutes in all on 2 cores).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
import lammps_check  # noqa: E402

N = int(os.environ.get("ISOMORPH_CHECK_N", "1000"))
# Long enough that the statistics window starts after the Lyapunov horizon (the rms separation
# of the two codes' trajectories passes a tenth of the spacing): about step 1400 for the Lucy
# fluid at N = 1000, step 3000 for the embedded-atom fluid, whose codes start 1e-14 apart.
RUNS = {"lucy": (4000, 1600), "eam": (7000, 3500), "spam-eam": (7000, 3500)}
OUT = ROOT / "target" / "lammps-check" / "pytest"


@pytest.fixture(scope="session")
def binary() -> Path:
    """The isomorph binary, built once (cargo build --release is a no-op when up to date)."""
    b = lammps_check.find_binary(quiet=True)
    os.environ["ISOMORPH_BIN"] = str(b)
    return b


def run_check(binary: Path, scene: str, *extra: str, out: str | None = None) -> tuple[int, dict]:
    cmd = [sys.executable, str(HERE / "lammps_check.py"), scene, "--json", "--out", str(OUT / (out or Path(scene).stem)),
           *extra]
    env = dict(os.environ, ISOMORPH_BIN=str(binary))
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    try:
        report = json.loads(r.stdout)
    except json.JSONDecodeError:
        pytest.fail(f"{' '.join(cmd)} printed no JSON (exit {r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
    return r.returncode, report


def sizes(scene: str) -> list[str]:
    steps, equilibrate = RUNS[scene]
    return ["--n", str(N), "--steps", str(steps), "--equilibrate", str(equilibrate)]


def assert_acceptance(report: dict) -> None:
    summary = {k: report[k] for k in ("force_max_relative_difference", "interpolation_error_bound",
                                       "position_max_difference_100_steps", "checks")}
    assert report["interpolation_error_bound"] <= 1e-6, summary
    assert report["force_max_relative_difference"] <= report["interpolation_error_bound"] + lammps_check.ROUNDOFF, summary
    assert report["force_max_relative_difference"] <= 1e-6, summary
    assert report["early_steps"] >= 100
    assert report["position_max_difference_100_steps"] <= 1e-6, summary
    for key in ("energy", "temperature", "pressure", "g_r"):
        stat = report["statistics"][key]
        assert stat["agree"], (key, {k: v for k, v in stat.items() if not isinstance(v, list)})
    for key in ("energy", "temperature", "pressure"):
        s = report["statistics"][key]
        assert s["error_bar"] > 0 and math.isfinite(s["isomorph"]) and math.isfinite(s["lammps"])
    mpi = report["mpi"]
    assert mpi is not None and mpi["ranks"] == 2
    assert mpi["agree"], mpi["statistics"]
    # Same deck, same interpolation: 2 ranks differ from 1 only by summation order at t = 0.
    assert mpi["force_t0_max_relative_difference"] <= 1e-12
    assert report["statistics_after_horizon"], report["lyapunov_horizon"]
    assert report["passed"], report["checks"]
    for f in report["files"]:
        assert Path(f).exists(), f


def test_help_explains_the_command():
    r = subprocess.run([sys.executable, str(HERE / "lammps_check.py"), "--help"], capture_output=True, text=True)
    assert r.returncode == 0
    for word in ("lucy", "spam-eam", "--json", "--mpi", "--out", "interpolation", "g(r)"):
        assert word in r.stdout, word


def test_lucy_against_lammps(binary):
    code, report = run_check(binary, "lucy", *sizes("lucy"))
    assert report["pair_style"].startswith("table linear")
    assert report["close_approach"]["resolved_from"] < 0.05
    assert_acceptance(report)
    assert code == 0


def test_eam_against_lammps(binary):
    code, report = run_check(binary, "eam", *sizes("eam"))
    assert report["pair_style"] == "eam/alloy"
    assert report["engine"].startswith("embedded-atom MD")
    assert_acceptance(report)
    assert code == 0


def test_spam_scene_against_lammps_eam_twin(binary):
    """The isomorphism across two codes: our SPAM engine against LAMMPS's eam/alloy."""
    code, report = run_check(binary, "spam-eam", *sizes("spam-eam"))
    assert report["engine"].startswith("SPAM"), report["engine"]
    assert report["pair_style"] == "eam/alloy"
    assert_acceptance(report)
    # SPAM and LAMMPS stay together far beyond round-off for the first 100 steps.
    assert report["position_max_difference_100_steps"] <= 1e-9
    assert code == 0


def test_any_scene_file_spam_lucy_in_3d(binary):
    """A scene file: the 3D SPAM Lucy fluid of tests/scenes, against LAMMPS's pair table of its
    MD twin; E_SPAM - E_MD = sum m^2 w(0)/2 is taken off before comparing energies."""
    _, report = run_check(binary, str(ROOT / "tests" / "scenes" / "good" / "spam_3d.json"),
                          "--steps", "600", "--set", "lattice.jitter=0.05", "--blocks", "4", "--frames", "12")
    assert report["dimension"] == 3 and report["engine"].startswith("SPAM")
    w0 = 105.0 / (16.0 * math.pi * 27.0)
    assert abs(report["energy_offset"] - 0.5 * w0 * report["n_particles"]) < 1e-9
    assert report["potential_energy_t0"]["relative_difference"] < 1e-8
    assert report["checks"]["forces"] and report["checks"]["positions"], report["checks"]
    assert report["statistics"]["energy"]["agree"], report["statistics"]["energy"]


def test_two_masses_and_core_potential(binary, tmp_path):
    """One eam/alloy element per mass (F_a = m_a e, f_a = m_a w) and the core potential in
    r*phi: forces and the first 100 steps against LAMMPS."""
    side = 24
    rng = np.random.default_rng(11)
    lines = [str(side * side),
             f'Lattice="{side}.0 0.0 0.0 0.0 {side}.0 0.0 0.0 0.0 1.0" '
             'Properties=species:S:1:pos:R:3:masses:R:1 pbc="T T F"']
    for k in range(side * side):
        x = (k % side) + 0.5 + rng.uniform(-0.1, 0.1)
        y = (k // side) + 0.5 + rng.uniform(-0.1, 0.1)
        m = 1.0 if k % 3 else 0.6
        lines.append(f"X {x!r} {y!r} 0.0 {m!r}")
    (tmp_path / "two_masses.xyz").write_text("\n".join(lines) + "\n")
    scene = {
        "name": "two-masses-core", "dimension": 2, "initial_state": "two_masses.xyz",
        "temperature": 0.05, "seed": 5, "engine": "md",
        "model": {"kind": "eam", "h": 3.0, "core": {"eps": 0.05, "sigma": 1.0},
                  "embedding": {"kind": "eos", "eos": {"kind": "cubic", "rho0": 1.0}}},
        "dt": 0.05, "steps": 400,
    }
    path = tmp_path / "two_masses.json"
    path.write_text(json.dumps(scene))
    _, report = run_check(binary, str(path), "--blocks", "4", "--frames", "12", "--ranks-check", "0",
                          out="two-masses-core")
    assert report["n_particles"] == side * side
    assert "pair_force phi'" in report["interpolation_errors"]
    assert report["interpolation_error_bound"] <= 1e-6
    assert report["checks"]["forces"], report["force_max_relative_difference"]
    assert report["checks"]["positions"], report["position_max_difference_100_steps"]
    deck = Path(report["out"]) / "lammps-long" / "in.isomorph"
    assert "pair_coeff * * isomorph.eam.alloy X1 X2" in deck.read_text()


def test_refused_scene_fails_with_reason(binary, tmp_path):
    """A SPAM scene with viscosity has no MD twin: a clear refusal, no deck. (Viscosity is a
    term of the continuum model only; on a barotropic model it is not even a scene.)"""
    scene = json.loads(subprocess.run([str(binary), "scene", "eam"], capture_output=True, text=True, check=True).stdout)
    scene["engine"] = "spam"
    scene["model"] = {"kind": "continuum", "h": 3.0,
                      "eos": {"kind": "barotropic", "eos": {"kind": "cubic", "rho0": 1.0}, "c_v": 1.0},
                      "viscosity": {"shear": 0.1}, "initial_temperature": 0.01}
    path = tmp_path / "viscous.json"
    path.write_text(json.dumps(scene))
    out = tmp_path / "deck"
    r = subprocess.run([str(binary), "export-lammps", str(path), "--out", str(out)], capture_output=True, text=True)
    assert r.returncode != 0
    assert "viscosity" in r.stderr and "no MD twin" in r.stderr, r.stderr
    assert not (out / "in.isomorph").exists()
    code, report = run_check(binary, str(path), out="refused")
    assert code == 2 and report["passed"] is False
    assert "no MD twin" in report["refused"]
    # The project's own viscous, conducting SPAM scene.
    viscous = ROOT / "tests" / "scenes" / "continuum" / "viscous_conducting.json"
    r = subprocess.run([str(binary), "export-lammps", str(viscous), "--out", str(out)], capture_output=True, text=True)
    assert r.returncode != 0 and "viscosity" in r.stderr and "no MD twin" in r.stderr, r.stderr
    assert not (out / "in.isomorph").exists()
    # The density-gradient energy has no eam/alloy form either.
    scene["model"] = {"kind": "barotropic", "h": 3.0, "eos": {"kind": "cubic", "rho0": 1.0}, "gradient": {"c": 0.5}}
    path.write_text(json.dumps(scene))
    r = subprocess.run([str(binary), "export-lammps", str(path), "--out", str(out)], capture_output=True, text=True)
    assert r.returncode != 0 and "density-gradient" in r.stderr and "eam/alloy" in r.stderr, r.stderr


def test_readers_are_full_precision(binary, tmp_path):
    """Our extxyz reader, ASE and the exported data file see the same doubles; the LAMMPS dump
    reader parses %20.15g exactly."""
    out = tmp_path / "run"
    scene = tmp_path / "lucy.json"
    scene.write_text(subprocess.run([str(binary), "scene", "lucy"], capture_output=True, text=True, check=True).stdout)
    subprocess.run([str(binary), "run", str(scene), "--out", str(out), "--set", "n=100", "--set", "steps=2",
                    "--set", "output.every=1", "--set", 'output.formats=["extxyz","lammps-dump"]'],
                   capture_output=True, check=True)
    ours = lammps_check.read_extxyz(out / "trajectory.xyz")
    assert [f["step"] for f in ours] == [0, 1, 2]
    import ase.io
    frames = ase.io.read(out / "trajectory.xyz", index=":")
    for f, a in zip(ours, frames):
        assert np.array_equal(f["pos"], a.get_positions())
        assert np.array_equal(f["masses"][:, 0], a.get_masses())
    dump = lammps_check.read_lammps_dump(out / "trajectory.lammpstrj")
    for f, d in zip(ours, dump):
        assert np.array_equal(f["pos"][:, :2], lammps_check.lammps_xyz(d, 2))
        assert np.array_equal(f["vel"][:, :2], lammps_check.lammps_xyz(d, 2, "v"))


def test_g_r_normalisation_in_2d_and_3d():
    """An ideal gas has g = 1 in 2D and 3D; in 3D our g(r) equals MDAnalysis's InterRDF."""
    rng = np.random.default_rng(3)
    for dim, n, length in ((2, 3000, 40.0), (3, 3000, 14.0)):
        frames = [rng.uniform(0, length, size=(n, dim)) for _ in range(4)]
        g = lammps_check.radial_distribution(frames, np.full(dim, length), [True] * dim, 4.0, 20).mean(axis=0)
        assert abs(g[5:].mean() - 1.0) < 0.02, (dim, g)
    import MDAnalysis as mda
    from MDAnalysis.analysis.rdf import InterRDF
    frames = np.array([rng.uniform(0, 14.0, size=(800, 3)) for _ in range(3)])
    u = mda.Universe.empty(800, trajectory=True)
    u.load_new(frames.astype(np.float32), order="fac")
    for ts in u.trajectory:
        ts.dimensions = [14.0, 14.0, 14.0, 90, 90, 90]
    rdf = InterRDF(u.atoms, u.atoms, nbins=20, range=(0.0, 4.0), exclusion_block=(1, 1)).run()
    ours = lammps_check.radial_distribution(list(frames.astype(np.float32).astype(float)), np.full(3, 14.0),
                                            [True] * 3, 4.0, 20).mean(axis=0)
    assert np.allclose(ours, rdf.results.rdf, rtol=1e-4, atol=1e-6), (ours, rdf.results.rdf)
