"""Our trajectories in OVITO (the `ovito` Python module, PyPI `ovito` 3.17.2) and in ASE.

A two-species run with a wall (periodic in x, reflecting in y) writes trajectory.xyz; OVITO must
see Position, Velocity, Mass and Force as its standard properties with the file's exact doubles,
particle types A (the lighter) and B, the cell and its periodicity, and Time/Step per frame;
ASE must still read cell, pbc, masses, momenta and forces from the same file (bit for bit: its
reader rounds correctly; OVITO's comes within 1 ulp).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import lammps_check  # noqa: E402

import ase.io  # noqa: E402
import ovito.io as ovito_io  # noqa: E402

MASSES = (1.3, 0.7)
ULPS = 2.0**-51  # two units in the last place, relative
STEPS, EVERY = 20, 10


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    binary = lammps_check.find_binary(quiet=True)
    out = tmp_path_factory.mktemp("ovito")
    scene = out / "lucy.json"
    scene.write_text(subprocess.run([str(binary), "scene", "lucy"], capture_output=True, text=True, check=True).stdout)
    args = [str(binary), "run", str(scene), "--out", str(out / "run"), "--set", "n=100", "--set", f"steps={STEPS}",
            "--set", f"output.every={EVERY}", "--set", f"species_masses={json.dumps(list(MASSES))}",
            "--set", 'boundaries=["periodic","reflecting"]']
    r = subprocess.run(args, capture_output=True, text=True, env=dict(os.environ, ISOMORPH_BIN=str(binary)))
    assert r.returncode == 0, r.stderr
    return out / "run"


def test_ovito_sees_standard_properties_types_and_cell(run):
    ours = lammps_check.read_extxyz(run / "trajectory.xyz")
    pipeline = ovito_io.import_file(str(run / "trajectory.xyz"))
    assert pipeline.source.num_frames == len(ours) == STEPS // EVERY + 1
    for k, frame in enumerate(ours):
        data = pipeline.compute(k)
        p = data.particles
        for name in ("Position", "Velocity", "Mass", "Force", "Particle Type"):
            assert name in p, f"{name} missing from {list(p.keys())}"
        # OVITO's number parser is not correctly rounded: values come within 1 ulp, not bit for bit.
        for name, column in (("Position", "pos"), ("Velocity", "velo"), ("Force", "forces")):
            np.testing.assert_allclose(np.asarray(p[name]), frame[column], rtol=ULPS, atol=0, err_msg=name)
        assert np.array_equal(np.asarray(p["Mass"]), frame["masses"][:, 0])
        names = {t.id: t.name for t in p.particle_types.types}
        assert sorted(names.values()) == ["A", "B"]
        labels = np.array([names[t] for t in np.asarray(p["Particle Type"])])
        assert set(frame["masses"][labels == "A", 0]) == {min(MASSES)}
        assert set(frame["masses"][labels == "B", 0]) == {max(MASSES)}
        cell = np.asarray(data.cell[...])
        assert np.array_equal(np.diag(cell[:, :3])[:2], np.diag(frame["lattice"])[:2])
        assert tuple(data.cell.pbc) == (True, False, False)
        assert data.attributes["Step"] == frame["step"]
        assert data.attributes["Time"] == frame["time"]
        assert data.attributes["boundaries"] == "periodic reflecting"


def test_ase_still_reads_cell_pbc_masses_momenta_and_forces(run):
    ours = lammps_check.read_extxyz(run / "trajectory.xyz")
    frames = ase.io.read(run / "trajectory.xyz", index=":")
    assert len(frames) == len(ours)
    for a, f in zip(frames, ours):
        assert np.array_equal(a.get_positions(), f["pos"])
        assert np.array_equal(a.get_masses(), f["masses"][:, 0])
        assert np.array_equal(a.get_momenta(), f["momenta"])
        assert np.array_equal(a.get_forces(), f["forces"])
        assert np.array_equal(a.cell.lengths()[:2], np.diag(f["lattice"])[:2])
        assert list(a.pbc) == [True, False, False]
        assert a.info["boundaries"] == "periodic reflecting"


def test_final_state_opens_in_ovito_without_forces(run):
    data = ovito_io.import_file(str(run / "final.xyz")).compute()
    assert {"Position", "Velocity", "Mass"} <= set(data.particles.keys())
    assert "Force" not in data.particles
