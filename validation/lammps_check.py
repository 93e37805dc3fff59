#!/usr/bin/env python3
"""LAMMPS as the outside check of isomorph.

For a scene, this exports the MD side with `isomorph export-lammps`, runs the deck with LAMMPS
(its Python module, or `mpirun -np K lmp` with --mpi K), runs `isomorph run` on the same scene,
and compares:

  1. forces at t = 0, particle by particle (|F_lammps - F_isomorph| of each particle relative to
     the largest force), against the interpolation error of the exported table or setfl file;
  2. positions over the first 100 steps (before the Lyapunov horizon), minimum image;
  3. after equilibration, statistics: total energy, temperature, pressure and g(r), each with an
     error bar from block averages, and whether they agree within the error bars;
  4. the same deck under `mpirun -np 2` against the 1-rank run (statistics).

Scenes:
  lucy       built-in Lucy fluid (pair_style table), lattice jitter 0.05 so forces at t = 0 are
             not zero by symmetry
  eam        built-in embedded-atom fluid, P = rho^3 - rho0 rho^2 (pair_style eam/alloy)
  spam-eam   the SPAM scene of that fluid (engine spam, model barotropic) against LAMMPS running
             its exported MD twin: the isomorphism across two independent codes
  FILE.json  any scene file

Writes into --out: report.json, separation.png, g_r.png, thermo.png and the runs' folders.
Exit status 0 if every check passed, 1 if one failed, 2 if the scene could not be exported.

Run with the validation venv:
  PY=$(bash validation/setup.sh | tail -1)
  $PY validation/lammps_check.py lucy --n 2000
  $PY validation/lammps_check.py spam-eam --n 1000 --steps 3000 --json
"""

from __future__ import annotations

import argparse
import ctypes
import glob
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

BUILTIN = {
    "lucy": ("lucy", ["lattice.jitter=0.05"]),
    "eam": ("eam", []),
    "spam-eam": ("eam", ["engine=spam",
                         'model={"kind":"barotropic","h":3.0,"eos":{"kind":"cubic","rho0":1.0}}',
                         "name=spam-eam"]),
}

POSITION_TOLERANCE = 1e-6   # absolute, over the first 100 steps (the acceptance)
FORCE_LIMIT = 1e-6          # the interpolation error may be at most this (relative)
ROUNDOFF = 1e-11            # allowed beyond the interpolation error: different summation orders


class ExportRefused(Exception):
    """isomorph export-lammps refused the scene (its message says why)."""


def log(msg: str, quiet: bool) -> None:
    if not quiet:
        print(f"[lammps_check] {msg}", file=sys.stderr, flush=True)


# ------------------------------------------------------------------------------------------------
# The isomorph binary
# ------------------------------------------------------------------------------------------------
def find_binary(quiet: bool) -> Path:
    """ISOMORPH_BIN if set; otherwise `cargo build --release` (a no-op when up to date, so a stale
    binary is never used) and target/release/isomorph; without cargo, an existing binary."""
    env = os.environ.get("ISOMORPH_BIN")
    if env:
        p = Path(env)
        if not p.exists():
            raise SystemExit(f"ISOMORPH_BIN={env} does not exist")
        return p
    binary = ROOT / "target" / "release" / "isomorph"
    cargo = shutil.which("cargo")
    if cargo:
        log("cargo build --release (no-op when up to date)", quiet)
        subprocess.run([cargo, "build", "--release", "--quiet", "--bin", "isomorph"], cwd=ROOT, check=True)
    if not binary.exists():
        raise SystemExit(f"no isomorph binary: set ISOMORPH_BIN or build {binary} with `cargo build --release`")
    return binary


def isomorph(binary: Path, args: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run([str(binary), *args], capture_output=True, text=True)


def set_args(overrides: list[str]) -> list[str]:
    out = []
    for o in overrides:
        out += ["--set", o]
    return out


def export(binary: Path, scene: str, out: Path, overrides: list[str]) -> dict:
    if out.exists():
        shutil.rmtree(out)
    r = isomorph(binary, ["export-lammps", scene, "--out", str(out), "--json", *set_args(overrides)])
    if r.returncode != 0:
        raise ExportRefused(r.stderr.strip() or r.stdout.strip())
    return json.loads(r.stdout)


def run_isomorph(binary: Path, scene: str, out: Path, overrides: list[str]) -> dict:
    if out.exists():
        shutil.rmtree(out)
    r = isomorph(binary, ["run", scene, "--out", str(out), "--json", *set_args(overrides)])
    if r.returncode != 0:
        raise SystemExit(f"isomorph run failed:\n{r.stderr}")
    return json.loads(r.stdout)


# ------------------------------------------------------------------------------------------------
# LAMMPS
# ------------------------------------------------------------------------------------------------
def venv_tool(name: str) -> str:
    p = os.path.join(os.path.dirname(sys.executable), name)
    if os.path.exists(p):
        return p
    found = shutil.which(name)
    if not found:
        raise SystemExit(f"no `{name}` next to {sys.executable} or on PATH (run validation/setup.sh)")
    return found


def preload_libmpi() -> None:
    """liblammps.so from the PyPI wheel needs libmpi.so.12 from the mpich wheel, in <venv>/lib and
    not on the loader path: load it globally first (as lammps_bench.py does)."""
    cands = glob.glob(os.path.join(sys.prefix, "lib", "libmpi.so.12"))
    try:
        from importlib import metadata
        cands += [str(p.locate()) for p in (metadata.files("mpich") or []) if p.name == "libmpi.so.12"]
    except Exception:
        pass
    for c in cands:
        try:
            ctypes.CDLL(c, mode=ctypes.RTLD_GLOBAL)
            return
        except OSError:
            continue


def run_lammps(deck: Path, ranks: int) -> float:
    """Runs deck/in.isomorph unchanged in deck/; returns wall seconds. ranks == 1: the Python
    module in this process; ranks > 1: `mpirun -np ranks lmp -in in.isomorph`."""
    t0 = time.time()
    env_threads = {"OMP_NUM_THREADS": "1"}
    if ranks <= 1:
        preload_libmpi()
        os.environ.update(env_threads)
        import lammps  # noqa: E402  (after the preload)
        cwd = os.getcwd()
        os.chdir(deck)
        try:
            lmp = lammps.lammps(cmdargs=["-nocite", "-screen", "none", "-log", "log.lammps"])
            lmp.file("in.isomorph")
            lmp.close()
        finally:
            os.chdir(cwd)
    else:
        cmd = [venv_tool("mpirun"), "-np", str(ranks), venv_tool("lmp"), "-in", "in.isomorph",
               "-nocite", "-screen", "none", "-log", "log.lammps"]
        env = dict(os.environ, **env_threads)
        r = subprocess.run(cmd, cwd=deck, env=env, capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)} failed in {deck}:\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}")
    return time.time() - t0


# ------------------------------------------------------------------------------------------------
# Full-precision readers
# ------------------------------------------------------------------------------------------------
_KV = re.compile(r'(\w+)=("([^"]*)"|\S+)')


def read_extxyz(path: Path) -> list[dict]:
    """Frames of an extended-XYZ file: step, time, lattice (3x3), pbc, and every numeric
    property (pos, vel, forces, masses, ...) as float64 arrays, parsed from the text (no float32)."""
    frames = []
    with open(path) as fh:
        lines = fh.read().splitlines()
    k = 0
    while k < len(lines):
        if not lines[k].strip():
            k += 1
            continue
        n = int(lines[k])
        header = {m.group(1): (m.group(3) if m.group(3) is not None else m.group(2))
                  for m in _KV.finditer(lines[k + 1])}
        props = header["Properties"].split(":")
        cols, start = {}, 0
        for name, kind, count in zip(props[0::3], props[1::3], props[2::3]):
            cols[name] = (kind, start, int(count))
            start += int(count)
        table = np.array([ln.split() for ln in lines[k + 2:k + 2 + n]])
        frame = {
            "step": int(header.get("Step", len(frames))),
            "time": float(header.get("Time", 0.0)),
            "lattice": np.array([float(x) for x in header["Lattice"].split()]).reshape(3, 3),
            "pbc": [t == "T" for t in header.get("pbc", "T T T").split()],
        }
        for c, (kind, s, cnt) in cols.items():
            if kind in ("R", "I"):
                # numpy parses each decimal string with correct rounding: the file's doubles exactly.
                frame[c] = table[:, s:s + cnt].astype(np.float64)
        if "velo" in frame:  # files since the OVITO names: velo (Velocity); before: vel
            frame.setdefault("vel", frame["velo"])
        frames.append(frame)
        k += 2 + n
    return frames


def read_lammps_dump(path: Path) -> list[dict]:
    """Frames of a LAMMPS text dump (custom, %20.15g): step, box bounds, periodic flags and each
    column as float64, rows sorted by id."""
    frames = []
    with open(path) as fh:
        lines = fh.read().splitlines()
    k = 0
    while k < len(lines):
        if not lines[k].startswith("ITEM: TIMESTEP"):
            k += 1
            continue
        step = int(lines[k + 1])
        n = int(lines[k + 3])
        flags = lines[k + 4].split()[3:]
        bounds = np.array([[float(x) for x in lines[k + 5 + a].split()[:2]] for a in range(3)])
        names = lines[k + 8].split()[2:]
        data = np.array([[float(x) for x in ln.split()] for ln in lines[k + 9:k + 9 + n]])
        order = np.argsort(data[:, names.index("id")], kind="stable")
        data = data[order]
        frame = {"step": step, "bounds": bounds, "periodic": [f == "pp" for f in flags]}
        for j, name in enumerate(names):
            frame[name] = data[:, j]
        frames.append(frame)
        k += 9 + n
    return frames


def read_lammps_log(path: Path) -> dict[str, np.ndarray]:
    """The thermo table of a LAMMPS log (thermo_modify format float %20.15g)."""
    cols, rows = None, []
    with open(path) as fh:
        for line in fh:
            words = line.split()
            if words[:1] == ["Step"]:
                cols, rows = words, []
                continue
            if cols is None:
                continue
            if line.startswith("Loop time"):
                break
            try:
                vals = [float(w) for w in words]
            except ValueError:
                continue
            if len(vals) == len(cols):
                rows.append(vals)
    if cols is None:
        raise SystemExit(f"no thermo table in {path}")
    arr = np.array(rows)
    return {c: arr[:, j] for j, c in enumerate(cols)}


# ------------------------------------------------------------------------------------------------
# Comparisons
# ------------------------------------------------------------------------------------------------
def min_image(d: np.ndarray, lengths: np.ndarray, periodic: list[bool]) -> np.ndarray:
    d = d.copy()
    for a, p in enumerate(periodic):
        if p:
            d[:, a] -= lengths[a] * np.round(d[:, a] / lengths[a])
    return d


def lammps_xyz(frame: dict, dim: int, prefix: str = "") -> np.ndarray:
    return np.stack([frame[f"{prefix}{c}"] for c in "xyz"[:dim]], axis=1)


def block_stats(values: np.ndarray, blocks: int) -> tuple[float, float]:
    """Mean and its standard error from `blocks` contiguous block means."""
    values = np.asarray(values, dtype=float)
    size = len(values) // blocks
    if size < 1:
        raise SystemExit(f"{len(values)} samples cannot make {blocks} blocks: run longer or use --blocks")
    v = values[len(values) - size * blocks:].reshape(blocks, size).mean(axis=1)
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(blocks))


def t_quantile(p: float, dof: int) -> float:
    from scipy.stats import t  # scipy comes with MDAnalysis
    return float(t.ppf(p, dof))


def agree_scalar(a: tuple[float, float], b: tuple[float, float], k: float) -> dict:
    bar = math.sqrt(a[1] ** 2 + b[1] ** 2)
    diff = a[0] - b[0]
    floor = 1e-12 * max(abs(a[0]), abs(b[0]), 1e-300)
    return {"isomorph": a[0], "lammps": b[0], "isomorph_error": a[1], "lammps_error": b[1],
            "error_bar": bar, "difference": diff, "sigmas": abs(diff) / (bar + floor),
            "agree": bool(abs(diff) <= k * bar + floor)}


def radial_distribution(frames: list[np.ndarray], lengths: np.ndarray, periodic: list[bool],
                        r_max: float, bins: int) -> np.ndarray:
    """g(r) of each frame in D dimensions (D = number of columns): ordered pair counts in shells
    from scipy's periodic k-d tree, normalised by N (N - 1)/V V_D(shell) with the D-dimensional
    shell volume (pi (r2^2 - r1^2) in 2D), as MDAnalysis normalises in 3D. Library g(r)s
    (MDAnalysis InterRDF, ASE get_rdf) use 3D shells, which is wrong for 2D. Non-periodic axes
    get a box large enough never to wrap."""
    from scipy.spatial import cKDTree
    dim = frames[0].shape[1]
    edges = np.linspace(0.0, r_max, bins + 1)
    volume = float(np.prod(lengths[:dim]))
    if dim == 2:
        shells = math.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    else:
        shells = 4.0 / 3.0 * math.pi * (edges[1:] ** 3 - edges[:-1] ** 3)
    out = []
    for x in frames:
        x = np.array(x, dtype=float)
        box = np.empty(dim)
        for a in range(dim):
            if periodic[a]:
                box[a] = lengths[a]
                x[:, a] = np.mod(x[:, a], lengths[a])
                x[x[:, a] >= lengths[a], a] = 0.0
            else:
                lo = x[:, a].min()
                x[:, a] -= lo
                box[a] = 2.0 * (x[:, a].max() + r_max) + 1.0
        tree = cKDTree(x, boxsize=box)
        cumulative = tree.count_neighbors(tree, edges).astype(float)
        counts = np.diff(cumulative)  # ordered pairs i != j (self pairs sit at r = 0)
        n = len(x)
        # each particle sees the n - 1 others spread over the volume: g -> 1 for an ideal gas
        out.append(counts / (n * ((n - 1) / volume) * shells))
    return np.array(out)


def g_r_stats(g_frames: np.ndarray, blocks: int) -> tuple[np.ndarray, np.ndarray]:
    size = len(g_frames) // blocks
    if size < 1:
        raise SystemExit(f"{len(g_frames)} frames cannot make {blocks} blocks: use more frames (--frames)")
    b = g_frames[len(g_frames) - size * blocks:].reshape(blocks, size, -1).mean(axis=1)
    return b.mean(axis=0), b.std(axis=0, ddof=1) / math.sqrt(blocks)


def compare_g(r, ga, ea, gb, eb, blocks) -> dict:
    bar = np.sqrt(ea ** 2 + eb ** 2)
    use = bar > 0
    z = np.zeros_like(bar)
    z[use] = (ga[use] - gb[use]) / bar[use]
    nu = int(use.sum())
    chi2 = float((z[use] ** 2).sum() / max(nu, 1))
    # E[(d/s)^2] = (B-1)/(B-3) when s^2 is estimated from B blocks; 3 sigma of chi^2/nu.
    threshold = (blocks - 1) / (blocks - 3) * (1.0 + 3.0 * math.sqrt(2.0 / max(nu, 1)))
    return {"r": r.tolist(), "isomorph": ga.tolist(), "lammps": gb.tolist(),
            "isomorph_error": ea.tolist(), "lammps_error": eb.tolist(), "error_bar": bar.tolist(),
            "bins_compared": nu, "chi2_per_bin": chi2, "threshold": threshold,
            "max_abs_sigmas": float(np.abs(z).max()) if nu else 0.0,
            "max_abs_difference": float(np.abs(ga - gb).max()),
            "agree": bool(chi2 <= threshold)}


def statistics(iso: dict, lmp: dict, blocks: int, k: float) -> dict:
    out = {}
    for key in ("energy", "temperature", "pressure"):
        out[key] = agree_scalar(block_stats(iso[key], blocks), block_stats(lmp[key], blocks), k)
    return out


def thermo_isomorph(summary: dict, start: int, steps: set[int], offset: float) -> dict:
    """isomorph's thermo at `steps` from `start` on; `offset` (the export's energy_offset, e.g.
    sum m^2 w(0)/2 for a SPAM Lucy scene) is taken off the energy to compare with LAMMPS's."""
    rows = [t for t in summary["thermo"] if t["step"] >= start and t["step"] in steps]
    return {"step": np.array([t["step"] for t in rows]),
            "energy": np.array([t["total"] - offset for t in rows]),
            "temperature": np.array([t["temperature"] for t in rows]),
            "pressure": np.array([t["pressure"] for t in rows])}


def thermo_lammps(table: dict, start: int, n: int, dim: int, volume: float) -> dict:
    keep = table["Step"] >= start
    ke = table["KinEng"][keep]
    # isomorph's temperature: 2 KE/(D N) (LAMMPS's temp divides by D N - D). Pressure is
    # (2 KE + virial)/(D V) in both, KE with the centre-of-mass part, but V is LAMMPS's box
    # (shrink-wrapped along open axes) against the scene's box: rescaled to the scene's V.
    press = table["Press"][keep]
    if "Volume" in table:
        press = press * table["Volume"][keep] / volume
    return {"step": table["Step"][keep].astype(int), "energy": table["TotEng"][keep],
            "temperature": 2.0 * ke / (dim * n), "pressure": press,
            "lammps_temp": table["Temp"][keep]}


# ------------------------------------------------------------------------------------------------
# Plots
# ------------------------------------------------------------------------------------------------
def plots(out: Path, name: str, early: dict, long_sep: dict, gr: dict, thermo: dict, mpi: dict | None) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    files = []

    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.semilogy(early["time"], np.maximum(early["max"], 1e-17), ".-", ms=3, label="max |dx|, every step")
    if len(long_sep["time"]):
        ax.semilogy(long_sep["time"], np.maximum(long_sep["rms"], 1e-17), "o-", ms=3, label="rms |dx|, frames")
        ax.semilogy(long_sep["time"], np.maximum(long_sep["max"], 1e-17), "s-", ms=3, alpha=0.6, label="max |dx|, frames")
    ax.axhline(POSITION_TOLERANCE, color="k", ls="--", lw=0.8, label="1e-6 (first 100 steps)")
    ax.axvline(early["time"][-1] if len(early["time"]) else 0, color="grey", ls=":", lw=0.8)
    ax.set_xlabel("time")
    ax.set_ylabel("separation LAMMPS - isomorph")
    ax.set_title(f"{name}: trajectory separation (minimum image)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = out / "separation.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    files.append(str(p))

    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    r = np.array(gr["r"])
    for key, style in (("isomorph", "-"), ("lammps", "--")):
        g, e = np.array(gr[key]), np.array(gr[f"{key}_error"])
        ax.plot(r, g, style, label=key)
        ax.fill_between(r, g - e, g + e, alpha=0.3)
    if mpi and "g_r" in mpi:
        ax.plot(r, mpi["g_r"]["mpi"], ":", label=f"lammps, {mpi['ranks']} ranks")
    ax.set_ylabel("g(r)")
    ax.set_title(f"{name}: radial distribution (block-average error bands)")
    ax.legend(fontsize=8)
    d = np.array(gr["isomorph"]) - np.array(gr["lammps"])
    ax2.errorbar(r, d, yerr=np.array(gr["error_bar"]), fmt=".", ms=3)
    ax2.axhline(0, color="k", lw=0.6)
    ax2.set_xlabel("r")
    ax2.set_ylabel("difference")
    fig.tight_layout()
    p = out / "g_r.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    files.append(str(p))

    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for ax, key in zip(axes, ("energy", "temperature", "pressure")):
        for code, style in (("isomorph", "-"), ("lammps", "--"), ("mpi", ":")):
            if code in thermo:
                ax.plot(thermo[code]["step"], thermo[code][key], style, lw=0.8, label=code)
        ax.set_ylabel(key)
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"{name}: thermodynamics (statistics window)")
    axes[-1].set_xlabel("step")
    fig.tight_layout()
    p = out / "thermo.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    files.append(str(p))
    return files


# ------------------------------------------------------------------------------------------------
# The check
# ------------------------------------------------------------------------------------------------
def check(args) -> dict:
    t_start = time.time()
    quiet = args.json or args.quiet
    binary = find_binary(quiet)
    out = Path(args.out or (ROOT / "target" / "lammps-check" / Path(args.scene).stem)).resolve()
    out.mkdir(parents=True, exist_ok=True)

    if args.scene in BUILTIN:
        base, extra = BUILTIN[args.scene]
        r = isomorph(binary, ["scene", base])
        if r.returncode != 0:
            raise SystemExit(r.stderr)
        scene_file = out / "scene.json"
        scene_file.write_text(r.stdout)
        name = args.scene
    else:
        scene_file = Path(args.scene).resolve()
        if not scene_file.exists():
            raise SystemExit(f"no scene file {scene_file} (built-in checks: {', '.join(BUILTIN)})")
        extra = []
        name = scene_file.stem
    common = list(extra)
    if args.n:
        common.append(f"n={args.n}")
    if args.steps is not None:
        common.append(f"steps={args.steps}")
    common += args.set
    scene = str(scene_file)

    # The long run's settings first: they fix steps, equilibration and frames.
    export(binary, scene, out / "lammps-long", common)  # refuses early, before any run
    steps = int(re.search(r"^run (\d+)", (out / "lammps-long" / "in.isomorph").read_text(), re.M).group(1))
    early_steps = min(args.early_steps, steps)
    equilibrate = args.equilibrate if args.equilibrate is not None else max(early_steps, steps // 5)
    if equilibrate >= steps:
        raise SystemExit(f"--equilibrate {equilibrate} leaves no steps for statistics (steps = {steps})")
    window = steps - equilibrate
    frame_every = max(1, window // args.frames)
    thermo_every = max(1, min(args.thermo_every, window // (4 * args.blocks)))
    fmt = 'output.formats=["extxyz"]'
    early_set = common + [f"steps={early_steps}", "output.every=1", "output.thermo_every=1", fmt]
    long_set = common + [f"output.every={frame_every}", f"output.thermo_every={thermo_every}", fmt]

    seconds = {}
    log(f"{name}: export + LAMMPS, first {early_steps} steps (every step dumped)", quiet)
    exp_early = export(binary, scene, out / "lammps-early", early_set)
    seconds["lammps_early"] = run_lammps(out / "lammps-early", args.mpi)
    t0 = time.time()
    log(f"{name}: isomorph run, first {early_steps} steps", quiet)
    sum_early = run_isomorph(binary, scene, out / "isomorph-early", early_set)
    seconds["isomorph_early"] = time.time() - t0

    log(f"{name}: export + LAMMPS, {steps} steps", quiet)
    exp_long = export(binary, scene, out / "lammps-long", long_set)
    seconds["lammps_long"] = run_lammps(out / "lammps-long", args.mpi)
    t0 = time.time()
    log(f"{name}: isomorph run, {steps} steps", quiet)
    sum_long = run_isomorph(binary, scene, out / "isomorph-long", long_set)
    seconds["isomorph_long"] = time.time() - t0

    mpi_dir = None
    if args.ranks_check and args.ranks_check != args.mpi:
        mpi_dir = out / f"lammps-long-np{args.ranks_check}"
        if mpi_dir.exists():
            shutil.rmtree(mpi_dir)
        shutil.copytree(out / "lammps-long", mpi_dir,
                        ignore=shutil.ignore_patterns("dump.lammpstrj", "log.lammps"))
        log(f"{name}: the same deck under mpirun -np {args.ranks_check}", quiet)
        seconds[f"lammps_np{args.ranks_check}"] = run_lammps(mpi_dir, args.ranks_check)

    # --- forces at t = 0 and the first steps -------------------------------------------------
    n = sum_early["n_particles"]
    dim = sum_early["dimension"]
    ours = read_extxyz(out / "isomorph-early" / "trajectory.xyz")
    theirs = read_lammps_dump(out / "lammps-early" / "dump.lammpstrj")
    lengths = np.diag(ours[0]["lattice"])[:dim]
    periodic = ours[0]["pbc"][:dim]
    f_ours = ours[0]["forces"][:, :dim]
    f_lmp = lammps_xyz(theirs[0], dim, "f")
    diff = np.linalg.norm(f_lmp - f_ours, axis=1)
    mag = np.linalg.norm(f_ours, axis=1)
    force_rel = float(diff.max() / mag.max())
    per_particle = diff / np.where(mag > 0, mag, np.inf)
    bound = float(exp_early["interpolation_error_bound"])
    force_tolerance = bound + ROUNDOFF

    by_step = {f["step"]: f for f in theirs}
    early = {"step": [], "time": [], "max": [], "vmax": []}
    for f in ours:
        g = by_step.get(f["step"])
        if g is None:
            continue
        dx = min_image(lammps_xyz(g, dim) - f["pos"][:, :dim], lengths, periodic)
        dv = lammps_xyz(g, dim, "v") - f["vel"][:, :dim]
        early["step"].append(f["step"])
        early["time"].append(f["time"])
        early["max"].append(float(np.linalg.norm(dx, axis=1).max()))
        early["vmax"].append(float(np.linalg.norm(dv, axis=1).max()))
    upto = [k for k, s in enumerate(early["step"]) if s <= 100]
    pos_max = max(early["max"][k] for k in upto)
    vel_max = max(early["vmax"][k] for k in upto)
    th0 = read_lammps_log(out / "lammps-early" / "log.lammps")
    pe0_ours = sum_early["thermo"][0]["potential"] - float(exp_early.get("energy_offset", 0.0))
    pe0_lmp = float(th0["PotEng"][0])
    # LAMMPS's own temp at step 0 against isomorph's, converted (D N - D dof).
    t_conv = float(th0["Temp"][0]) * (dim * n - dim) / (dim * n)

    # --- the long run: separation, statistics, g(r) --------------------------------------------
    ours_long = read_extxyz(out / "isomorph-long" / "trajectory.xyz")
    theirs_long = read_lammps_dump(out / "lammps-long" / "dump.lammpstrj")
    by_step = {f["step"]: f for f in theirs_long}
    long_sep = {"time": [], "max": [], "rms": []}
    for f in ours_long:
        g = by_step.get(f["step"])
        if g is None:
            continue
        d = np.linalg.norm(min_image(lammps_xyz(g, dim) - f["pos"][:, :dim], lengths, periodic), axis=1)
        long_sep["time"].append(f["time"])
        long_sep["max"].append(float(d.max()))
        long_sep["rms"].append(float(np.sqrt((d ** 2).mean())))

    # The horizon: where the rms separation first exceeds a tenth of the mean spacing.
    spacing = float(np.prod(lengths) / n) ** (1.0 / dim)
    horizon = {"threshold": 0.1 * spacing, "step": None, "time": None}
    for f, rms in zip([f for f in ours_long if f["step"] in by_step], long_sep["rms"]):
        if rms > 0.1 * spacing:
            horizon.update(step=f["step"], time=f["time"])
            break

    k = t_quantile(1.0 - 0.0027 / 2.0, args.blocks - 1)
    lmp_table = read_lammps_log(out / "lammps-long" / "log.lammps")
    # isomorph also samples at frame steps: compare the steps both codes sampled.
    offset = float(exp_long.get("energy_offset", 0.0))
    iso_th = thermo_isomorph(sum_long, equilibrate, set(int(x) for x in lmp_table["Step"]), offset)
    volume = float(np.prod(lengths))
    lmp_th = thermo_lammps(lmp_table, equilibrate, n, dim, volume)
    stats = statistics(iso_th, lmp_th, args.blocks, k)
    r_max = args.r_max or min(5.0, 0.49 * float(min(lengths[a] for a in range(dim) if periodic[a])) if any(periodic) else 5.0)
    edges = np.linspace(0.0, r_max, args.bins + 1)
    r_mid = 0.5 * (edges[1:] + edges[:-1])
    win_ours = [f["pos"][:, :dim] for f in ours_long if f["step"] >= equilibrate]
    win_lmp = [lammps_xyz(f, dim) for f in theirs_long if f["step"] >= equilibrate]
    g_iso = g_r_stats(radial_distribution(win_ours, lengths, periodic, r_max, args.bins), args.blocks)
    g_lmp = g_r_stats(radial_distribution(win_lmp, lengths, periodic, r_max, args.bins), args.blocks)
    stats["g_r"] = compare_g(r_mid, g_iso[0], g_iso[1], g_lmp[0], g_lmp[1], args.blocks)
    stats["g_r"]["method"] = (f"numpy/scipy, {dim}D shell normalisation, {len(win_ours)} frames, "
                              f"{args.bins} bins to r = {r_max:.3g}")
    stats["window"] = [equilibrate, steps]
    stats["blocks"] = args.blocks
    stats["k"] = k
    stats["criterion"] = (f"|a - b| <= k sqrt(ea^2 + eb^2), k = {k:.3f} (the 99.73% two-sided t quantile, "
                          f"{args.blocks - 1} dof: 3 sigma corrected for {args.blocks} blocks); g(r): chi^2 per bin "
                          "<= its 3-sigma bound")

    thermo_plot = {"isomorph": iso_th, "lammps": lmp_th}
    mpi = None
    if mpi_dir is not None:
        mpi_th = thermo_lammps(read_lammps_log(mpi_dir / "log.lammps"), equilibrate, n, dim, volume)
        mpi_stats = statistics(mpi_th, lmp_th, args.blocks, k)
        for v in mpi_stats.values():  # relabel: "isomorph" is the K-rank run here
            v[f"lammps_np{args.ranks_check}"] = v.pop("isomorph")
            v[f"lammps_np{args.ranks_check}_error"] = v.pop("isomorph_error")
        mpi_frames = [lammps_xyz(f, dim) for f in read_lammps_dump(mpi_dir / "dump.lammpstrj")
                      if f["step"] >= equilibrate]
        g_mpi = g_r_stats(radial_distribution(mpi_frames, lengths, periodic, r_max, args.bins), args.blocks)
        mg = compare_g(r_mid, g_mpi[0], g_mpi[1], g_lmp[0], g_lmp[1], args.blocks)
        mpi_stats["g_r"] = {key: mg[key] for key in ("chi2_per_bin", "threshold", "max_abs_sigmas",
                                                      "max_abs_difference", "bins_compared", "agree")}
        first = read_lammps_dump(mpi_dir / "dump.lammpstrj")[0]
        mpi = {"ranks": args.ranks_check, "against": f"{args.mpi} rank(s)", "statistics": mpi_stats,
               "g_r": {"mpi": g_mpi[0].tolist()},
               "force_t0_max_relative_difference":
                   float(np.linalg.norm(lammps_xyz(first, dim, "f") - lammps_xyz(theirs_long[0], dim, "f"), axis=1).max()
                         / np.linalg.norm(lammps_xyz(theirs_long[0], dim, "f"), axis=1).max()),
               "agree": all(v["agree"] for v in mpi_stats.values())}
        thermo_plot["mpi"] = mpi_th

    checks = {
        "forces": bool(force_rel <= force_tolerance and bound <= FORCE_LIMIT),
        "positions": bool(pos_max <= POSITION_TOLERANCE),
        "energy": stats["energy"]["agree"],
        "temperature": stats["temperature"]["agree"],
        "pressure": stats["pressure"]["agree"],
        "g_r": stats["g_r"]["agree"],
    }
    if mpi is not None:
        checks["mpi"] = mpi["agree"]
    files = plots(out, name, early, long_sep, stats["g_r"], thermo_plot, mpi)
    report = {
        "scene": name,
        "scene_file": scene,
        "overrides": common,
        "engine": sum_long["engine"],
        "n_particles": n,
        "dimension": dim,
        "steps": steps,
        "dt": sum_long["dt"],
        "lammps_ranks": args.mpi,
        "pair_style": exp_long["pair_style"],
        "interpolation_error_bound": bound,
        "interpolation_errors": exp_early["interpolation_errors"],
        "interpolation_range": exp_early["interpolation_range"],
        "close_approach": exp_early.get("close_approach"),
        "force_max_relative_difference": force_rel,
        "force_tolerance": force_tolerance,
        "force_per_particle_relative_difference": {
            "max": float(per_particle.max()), "median": float(np.median(per_particle)),
            "p99": float(np.quantile(per_particle, 0.99))},
        "largest_force": float(mag.max()),
        "energy_offset": float(exp_long.get("energy_offset", 0.0)),
        "potential_energy_t0": {"isomorph": pe0_ours, "lammps": pe0_lmp,
                                "relative_difference": abs(pe0_lmp - pe0_ours) / max(abs(pe0_ours), 1e-300)},
        "temperature_t0": {"isomorph": sum_early["thermo"][0]["temperature"], "lammps_temp": float(th0["Temp"][0]),
                           "lammps_converted": t_conv,
                           "note": "LAMMPS temp has D N - D degrees of freedom, isomorph D N"},
        "early_steps": early_steps,
        "position_max_difference_100_steps": pos_max,
        "velocity_max_difference_100_steps": vel_max,
        "position_tolerance": POSITION_TOLERANCE,
        "separation_early": early,
        "separation_long": long_sep,
        "lyapunov_horizon": horizon,
        "statistics_after_horizon": horizon["step"] is not None and horizon["step"] <= equilibrate,
        "statistics": stats,
        "mpi": mpi,
        "checks": checks,
        "passed": all(checks.values()),
        "notes": exp_long.get("notes", []),
        "seconds": {**{k2: round(v, 3) for k2, v in seconds.items()}, "total": round(time.time() - t_start, 3)},
        "out": str(out),
        "files": files + [str(out / "report.json")],
    }
    (out / "report.json").write_text(json.dumps(report, indent=1))
    return report


def text_report(r: dict) -> str:
    s = r["statistics"]
    lines = [
        f"lammps_check {r['scene']}: {r['n_particles']} particles, {r['dimension']}D, {r['steps']} steps, "
        f"{r['pair_style']} against {r['engine']}",
        f"  forces t=0: max |dF|/max|F| = {r['force_max_relative_difference']:.3e} "
        f"(interpolation error bound {r['interpolation_error_bound']:.3e}) "
        f"{'ok' if r['checks']['forces'] else 'FAIL'}",
        f"  positions, first {min(r['early_steps'], 100)} steps: max |dx| = {r['position_max_difference_100_steps']:.3e} "
        f"(tolerance {r['position_tolerance']:g}) {'ok' if r['checks']['positions'] else 'FAIL'}",
        f"  statistics over steps {s['window'][0]}..{s['window'][1]}, {s['blocks']} blocks, k = {s['k']:.2f}"
        f" (trajectories {'decorrelated' if r['statistics_after_horizon'] else 'still correlated'} at its start; "
        f"horizon step {r['lyapunov_horizon']['step']}):",
    ]
    for key in ("energy", "temperature", "pressure"):
        v = s[key]
        lines.append(f"    {key:12s} isomorph {v['isomorph']:.10g} +- {v['isomorph_error']:.2g}, "
                     f"lammps {v['lammps']:.10g} +- {v['lammps_error']:.2g}: {v['sigmas']:.2f} sigma "
                     f"{'ok' if v['agree'] else 'FAIL'}")
    g = s["g_r"]
    lines.append(f"    g(r)         chi2/bin {g['chi2_per_bin']:.2f} (bound {g['threshold']:.2f}), "
                 f"max |dg| {g['max_abs_difference']:.3g}: {'ok' if g['agree'] else 'FAIL'}")
    if r["mpi"]:
        m = r["mpi"]
        parts = ", ".join(f"{k} {v.get('sigmas', v.get('chi2_per_bin', 0)):.2f}" for k, v in m["statistics"].items())
        lines.append(f"  mpirun -np {m['ranks']} vs {m['against']}: {parts} -> {'ok' if m['agree'] else 'FAIL'}")
    lines.append(f"  {'PASSED' if r['passed'] else 'FAILED'} in {r['seconds']['total']:.1f} s; report and plots in {r['out']}")
    return "\n".join(lines)


def parse_args(argv=None):
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene", help="lucy, eam, spam-eam, or a scene file (JSON)")
    p.add_argument("--n", type=int, help="about this many particles (--set n=N); default: the scene's")
    p.add_argument("--steps", type=int, help="steps of the long run (default: the scene's)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="further scene overrides, as for `isomorph run --set` (repeatable)")
    p.add_argument("--out", help="output folder (default target/lammps-check/<scene>)")
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.add_argument("--mpi", type=int, default=1, metavar="K",
                   help="run LAMMPS with `mpirun -np K lmp` (default 1: the Python module in-process)")
    p.add_argument("--ranks-check", type=int, default=2, metavar="R",
                   help="also run the long deck with mpirun -np R and compare its statistics with the main "
                        "LAMMPS run (default 2; 0 skips)")
    p.add_argument("--early-steps", type=int, default=100,
                   help="steps compared particle by particle (default 100)")
    p.add_argument("--equilibrate", type=int,
                   help="steps left out of the statistics (default: max(early steps, steps/5))")
    p.add_argument("--blocks", type=int, default=10, help="blocks for the error bars (default 10)")
    p.add_argument("--frames", type=int, default=50, help="trajectory frames in the statistics window (default 50)")
    p.add_argument("--thermo-every", type=int, default=10, help="steps between thermo samples (default 10)")
    p.add_argument("--bins", type=int, default=100, help="g(r) bins (default 100)")
    p.add_argument("--r-max", type=float, help="g(r) range (default min(5, 0.49 of the smallest periodic box length))")
    args = p.parse_args(argv)
    if args.blocks < 4:
        p.error("--blocks must be at least 4")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        report = check(args)
    except ExportRefused as e:
        msg = str(e)
        if args.json:
            print(json.dumps({"scene": args.scene, "passed": False, "refused": msg}))
        else:
            print(f"lammps_check: isomorph export-lammps refused the scene:\n  {msg}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(report))
    else:
        print(text_report(report))
    return 0 if report["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
