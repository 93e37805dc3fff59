#!/usr/bin/env python3
"""LAMMPS reference benchmark for the isomorph SPAM/MD engines (2D Lucy fluid).

Builds a 2D triangular lattice at number density 1 (m = 1 by default) in numpy, writes a LAMMPS
data file plus the potential file, runs LAMMPS through its Python module and prints ONE JSON
object on stdout with the throughput in atom-steps per second, taken from LAMMPS's own
"Loop time" (setup and neighbor-list construction before the loop excluded).

Styles (the physics is in THEORY.md, sections 1-6):
  table  MD Lucy fluid: pair potential phi(r) = m^2 w(r), w = (5/(pi h^2))(1+3x)(1-x)^3, x = r/h,
         via `pair_style table linear N` from an RSQ table this script writes.
  eam    Embedded-atom fluid, SPAM isomorph of P = rho^3 - rho0 rho^2: `pair_style eam/alloy` with a
         one-element setfl file: F(rho_bar) = (m/2)(rho_bar + m w(0) - rho0)^2, density function
         f(r) = m w(r), pair term r*phi = 0.
  sph    LAMMPS SPH package (`sph/rhosum` + `sph/taitwater`, 2D Lucy kernel, `fix sph`): not the
         isomorphic EOS (Tait, gamma 7), only a timing number for a real SPH code on the same cost
         (density pass + force pass over the same neighbours).

Run it with the venv python from setup.sh, e.g.
  PY=$(bash validation/setup.sh | tail -1)
  $PY validation/lammps_bench.py --style table --n 20000 --steps 200
  $PY validation/lammps_bench.py --style eam --n 80000 --threads 2
  $PY validation/lammps_bench.py --style table --n 80000 --steps 750 --mpi 2   (--mpi needs --steps)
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
import tempfile
import time

import numpy as np

A_TRI = math.sqrt(2.0 / math.sqrt(3.0))  # triangular-lattice spacing at number density 1


# ----------------------------------------------------------------------------------------------
# Lucy kernel (2D)
# ----------------------------------------------------------------------------------------------
DIMENSION = 2  # set from --dimension in main()


def lucy_norm(h: float, dim: int | None = None) -> float:
    """C_D of w = C_D (1+3x)(1-x)^3: 5/(pi h^2) in 2D, 105/(16 pi h^3) in 3D."""
    dim = DIMENSION if dim is None else dim
    return 5.0 / (math.pi * h * h) if dim == 2 else 105.0 / (16.0 * math.pi * h ** 3)


def lucy_w(r: np.ndarray, h: float) -> np.ndarray:
    """w(r) = C_D (1+3x)(1-x)^3 for x = r/h < 1, else 0."""
    x = np.asarray(r, dtype=float) / h
    w = lucy_norm(h) * (1.0 + 3.0 * x) * (1.0 - x) ** 3
    return np.where(x < 1.0, w, 0.0)


def lucy_dw(r: np.ndarray, h: float) -> np.ndarray:
    """w'(r) = -(12 C_D/h) x (1-x)^2 for x < 1, else 0."""
    x = np.asarray(r, dtype=float) / h
    dw = -(12.0 * lucy_norm(h) / h) * x * (1.0 - x) ** 2
    return np.where(x < 1.0, dw, 0.0)


# ----------------------------------------------------------------------------------------------
# Configuration
# ----------------------------------------------------------------------------------------------
def lattice_shape(n_target: int) -> tuple[int, int]:
    """nx columns, ny (even) rows with nx*ny close to n_target and a near-square box."""
    best = None
    nx0 = math.sqrt(n_target * math.sqrt(3.0) / 2.0)  # Lx = Ly  <=>  ny = 2 nx / sqrt(3)
    for nx in range(max(1, int(nx0) - 3), int(nx0) + 5):
        for ny in (2 * math.floor(n_target / nx / 2), 2 * math.ceil(n_target / nx / 2)):
            if ny < 2:
                continue
            aspect = abs(math.log(nx / (ny * math.sqrt(3.0) / 2.0)))
            key = (abs(nx * ny - n_target), aspect)
            if best is None or key < best[0]:
                best = (key, nx, ny)
    return best[1], best[2]


def triangular_lattice(nx: int, ny: int) -> tuple[np.ndarray, float, float]:
    """Positions (N,2) of a periodic triangular lattice at number density 1, and box Lx, Ly."""
    a = A_TRI
    dy = a * math.sqrt(3.0) / 2.0
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    x = (i + 0.5 * (j % 2) + 0.25) * a  # +0.25 a, +0.5 dy: keep atoms off the box faces
    y = (j + 0.5) * dy
    return np.column_stack([x.ravel(), y.ravel()]), nx * a, ny * dy


def cubic_lattice(n_target: int) -> tuple[np.ndarray, float, float, float, int]:
    """Positions (N,3) of a periodic simple cubic lattice at number density 1 (as isomorph's 3D
    `square` lattice), side k = round(N^(1/3)), and the box L, L, L."""
    k = max(1, round(n_target ** (1.0 / 3.0)))
    i, j, l = np.meshgrid(np.arange(k), np.arange(k), np.arange(k), indexing="ij")
    pos = np.column_stack([i.ravel(), j.ravel(), l.ravel()]).astype(float) + 0.5
    return pos, float(k), float(k), float(k), k


def thermal_velocities(n: int, temp: float, mass: float, seed: int, dim: int = 2) -> np.ndarray:
    """Seeded Gaussian velocities, zero total momentum, rescaled to exactly kT = temp."""
    if temp <= 0.0:
        return np.zeros((n, dim))
    v = np.random.default_rng(seed).normal(0.0, math.sqrt(temp / mass), size=(n, dim))
    v -= v.mean(axis=0)
    t_now = mass * (v ** 2).sum() / (dim * (n - 1))  # D N - D dof (LAMMPS "temp" convention)
    return v * math.sqrt(temp / t_now)


def lattice_density_sum(pos: np.ndarray, lengths, h: float, mass: float) -> float:
    """rho of atom 0 = sum_j m w(r_0j), self term included, minimum image (box > 2h assumed)."""
    d = pos - pos[0]
    for a, length in enumerate(lengths):
        d[:, a] -= length * np.round(d[:, a] / length)
    return float(mass * lucy_w(np.sqrt((d ** 2).sum(axis=1)), h).sum())


def write_data(path: str, pos: np.ndarray, vel: np.ndarray, lx: float, ly: float,
               mass: float, sph: bool, lz: float | None = None) -> None:
    """2D (z = 0 in a slab -0.5..0.5) or, with `lz`, 3D positions and velocities."""
    n = len(pos)
    ids = np.arange(1, n + 1)
    if pos.shape[1] == 2:
        pos = np.column_stack([pos, np.zeros(n)])
        vel = np.column_stack([vel, np.zeros(n)])
    with open(path, "w") as f:
        f.write("isomorph lammps_bench: lattice at number density 1\n\n")
        f.write(f"{n} atoms\n1 atom types\n\n")
        zlo, zhi = (-0.5, 0.5) if lz is None else (0.0, lz)
        f.write(f"0.0 {lx:.17g} xlo xhi\n0.0 {ly:.17g} ylo yhi\n{zlo:.17g} {zhi:.17g} zlo zhi\n\n")
        f.write(f"Masses\n\n1 {mass:.17g}\n\n")
        if sph:  # atom_style sph: id type rho esph cv x y z
            f.write("Atoms # sph\n\n")
            cols = np.column_stack([ids, np.ones(n), np.ones(n), np.zeros(n), np.ones(n), pos])
            np.savetxt(f, cols, fmt=["%d", "%d", "%.17g", "%.17g", "%.17g", "%.17g", "%.17g", "%.17g"])
        else:    # atom_style atomic: id type x y z
            f.write("Atoms # atomic\n\n")
            cols = np.column_stack([ids, np.ones(n), pos])
            np.savetxt(f, cols, fmt=["%d", "%d", "%.17g", "%.17g", "%.17g"])
        f.write("\nVelocities\n\n")
        np.savetxt(f, np.column_stack([ids, vel]), fmt=["%d", "%.17g", "%.17g", "%.17g"])


# ----------------------------------------------------------------------------------------------
# Potential files
# ----------------------------------------------------------------------------------------------
def write_pair_table(path: str, h: float, mass: float, ntab: int, rlo: float) -> None:
    """LAMMPS pair_style table file, keyword LUCY, RSQ spacing from rlo to h.

    LAMMPS always interpolates internally on an rsq grid. With "RSQ rlo h" in the file and the
    same N in `pair_style table linear N`, the file points ARE the internal grid (no preliminary
    spline), so the energies/forces used are the exact analytic values below, linearly
    interpolated in rsq. The r column must equal sqrt(rlo^2 + k (h^2 - rlo^2)/(N-1)) to round-off
    or LAMMPS warns that it reassigns values to different distances.

    Why N = 20000 by default: linear interpolation in s = r^2 has error ~ ds^2/8 |d2E/ds2|, with
    ds = h^2/(N-1) = 4.5e-4 at h = 3; around the nearest-neighbour distance (r ~ 1.07) that is a
    relative error of ~1e-8 in the energy and ~1e-7 in the force (checked by table_interp_error()
    and reported in the JSON). N = 2000 would be ~1e-5 / 1e-5, visible in energy drift
    comparisons. Much larger N (>1e6) only costs cache misses. rlo = 1e-6 is far below any
    distance that occurs (LAMMPS aborts on r < rlo: "Pair distance < table inner cutoff").
    """
    s = np.linspace(rlo * rlo, h * h, ntab)
    r = np.sqrt(s)
    r[-1] = h
    e = mass * mass * lucy_w(r, h)
    fr = -mass * mass * lucy_dw(r, h)  # force column = -dE/dr (not divided by r)
    with open(path, "w") as f:
        f.write(f"# Lucy pair potential phi(r) = m^2 w(r), {DIMENSION}D, h = {h:g}, m = {mass:g}\n")
        f.write("# written by isomorph validation/lammps_bench.py; columns: index r energy force\n\n")
        f.write(f"LUCY\nN {ntab} RSQ {rlo:.17g} {h:.17g}\n\n")
        np.savetxt(f, np.column_stack([np.arange(1, ntab + 1), r, e, fr]),
                   fmt=["%d", "%.17g", "%.17g", "%.17g"])


def table_interp_error(h: float, ntab: int, rlo: float, rmin: float = 0.8) -> dict:
    """Max relative error of the LAMMPS linear-in-rsq lookup (e and f/r) for r in [rmin, 0.95h]."""
    s_grid = np.linspace(rlo * rlo, h * h, ntab)
    r_grid = np.sqrt(s_grid)
    r = np.linspace(rmin, 0.95 * h, 20001)
    s = r * r
    e_err = np.abs(np.interp(s, s_grid, lucy_w(r_grid, h)) / lucy_w(r, h) - 1.0).max()
    fr_grid = -lucy_dw(r_grid, h) / np.maximum(r_grid, 1e-300)
    fr = -lucy_dw(r, h) / r
    f_err = np.abs(np.interp(s, s_grid, fr_grid) / fr - 1.0).max()
    return {"r_range": [rmin, 0.95 * h], "max_rel_err_energy": float(e_err),
            "max_rel_err_force": float(f_err)}


def write_setfl(path: str, h: float, mass: float, rho0: float,
                nrho: int, rhomax: float, nr: int) -> None:
    """One-element eam/alloy setfl file for the embedded-atom Lucy fluid.

    setfl layout: 3 comment lines; "1 Lu"; "Nrho drho Nr dr cutoff"; element line
    "Z mass a0 lattice"; Nrho values F(k drho), k = 0..Nrho-1; Nr values f(k dr), k = 0..Nr-1;
    then for the (1,1) pair Nr values of r*phi(r) (zero here). Both grids start AT ZERO.
    No "UNITS:" tag on line 1, as `units lj` has no conversion. The element mass (1.0 ->
    `mass`) is set by pair_coeff and overrides the data file.
    dr = h/(Nr-1), so the last r point is exactly the cutoff h where f = 0.
    """
    drho = rhomax / (nrho - 1)
    dr = h / (nr - 1)
    w0 = lucy_norm(h)
    rho_bar = np.arange(nrho) * drho
    emb = 0.5 * mass * (rho_bar + mass * w0 - rho0) ** 2
    dens = mass * lucy_w(np.arange(nr) * dr, h)
    dens[-1] = 0.0
    with open(path, "w") as f:
        f.write(f"embedded-atom Lucy fluid: F(rb) = (m/2)(rb + m w(0) - rho0)^2, f(r) = m w(r), "
                f"phi = 0\n")
        f.write(f"{DIMENSION}D Lucy w, h = {h:.17g}, m = {mass:.17g}, rho0 = {rho0:.17g}, w(0) = {w0:.17g}\n")
        f.write("written by isomorph validation/lammps_bench.py\n")
        f.write("1 Lu\n")
        f.write(f"{nrho} {drho:.17g} {nr} {dr:.17g} {h:.17g}\n")
        f.write(f"1 {mass:.17g} 1.0 fcc\n")
        for arr in (emb, dens, np.zeros(nr)):
            np.savetxt(f, arr.reshape(-1, 1), fmt="%.17g")


# ----------------------------------------------------------------------------------------------
# LAMMPS input
# ----------------------------------------------------------------------------------------------
def input_script(args, steps: int | None) -> str:
    sph = args.style == "sph"
    lines = [
        "# isomorph lammps_bench.py input (runs as-is with: lmp -in in.bench)",
        "units lj",
        f"dimension {args.dimension}",
        "boundary p p p",
        f"atom_style {'sph' if sph else 'atomic'}",
        "atom_modify sort 0 0.0",
        "read_data data.lmp",
    ]
    if args.style == "table":
        lines += [f"pair_style table linear {args.table_n}",
                  "pair_coeff 1 1 lucy.table LUCY"]
    elif args.style == "eam":
        lines += ["pair_style eam/alloy",
                  "pair_coeff * * lucy.eam.alloy Lu"]
    else:
        # sph/taitwater coeffs: rho0 c0 alpha(artificial viscosity) h; rhosum recomputes rho
        # (with self term, 2D Lucy kernel) every step.
        lines += ["pair_style hybrid/overlay sph/rhosum 1 sph/taitwater",
                  f"pair_coeff * * sph/rhosum {args.h:.17g}",
                  f"pair_coeff * * sph/taitwater {args.rho0:.17g} 1.0 0.0 {args.h:.17g}"]
    lines += [
        f"neighbor {args.skin:g} bin",
        "neigh_modify every 1 delay 0 check yes",
        f"timestep {args.dt:g}",
        "fix integrate all sph" if sph else "fix integrate all nve",
    ]
    if args.dimension == 2:
        lines += ["fix twod all enforce2d"]
    lines += [
        "thermo_style custom step temp pe ke etotal press cpu",
        "thermo_modify norm yes",
    ]
    if steps is not None:  # standalone version for the lmp executable
        lines += ["run 0", f"run {steps}"]
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------------------------
# Log parsing
# ----------------------------------------------------------------------------------------------
LOOP_RE = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
OMP_RE = re.compile(r"(\d+(?:\.\d+)?)% CPU use with (\d+) MPI tasks x (\d+) OpenMP threads")


def parse_runs(log_text: str) -> list[dict]:
    """One dict per `run` in a LAMMPS log, in order (see parse_run_block)."""
    starts = [m.start() for m in re.finditer("Loop time of", log_text)]
    if not starts:
        raise RuntimeError("no 'Loop time' line in LAMMPS log")
    ends = starts[1:] + [len(log_text)]
    return [parse_run_block(log_text[a:b]) for a, b in zip(starts, ends)]


def parse_run_block(block: str) -> dict:
    """Loop time, procs, ranks x threads, timing breakdown and neighbor builds of one run."""
    m = LOOP_RE.search(block)
    out = {"loop_time_s": float(m.group(1)), "procs": int(m.group(2)),
           "steps": int(m.group(3)), "natoms": int(m.group(4))}
    m = OMP_RE.search(block)
    if m:  # "on P procs" above counts MPI tasks x OpenMP threads; this line splits them
        out["cpu_use_percent"] = float(m.group(1))
        out["mpi_ranks"] = int(m.group(2))
        out["omp_threads"] = int(m.group(3))
    breakdown = {}
    for sec in ("Pair", "Neigh", "Comm", "Output", "Modify", "Other"):
        m = re.search(rf"^{sec}\s*\|(.*)$", block, re.M)
        if m:
            cells = [c.strip() for c in m.group(1).split("|")]
            # min | avg | max | %varavg | %total   (serial: avg | | | | %total)
            nums = [float(c) for c in cells if re.fullmatch(r"[0-9.eE+-]+", c)]
            if nums:
                breakdown[sec] = {"avg_s": nums[1] if len(nums) >= 5 else nums[0],
                                  "percent": nums[-1]}
    out["breakdown"] = breakdown
    m = re.search(r"Neighbor list builds = (\d+)", block)
    if m:
        out["neighbor_list_builds"] = int(m.group(1))
    m = re.search(r"Dangerous builds = (\d+)", block)
    if m:
        out["dangerous_builds"] = int(m.group(1))
    return out


# ----------------------------------------------------------------------------------------------
# Running LAMMPS
# ----------------------------------------------------------------------------------------------
def preload_libmpi() -> None:
    """liblammps.so from the PyPI wheel needs libmpi.so.12 from the mpich wheel, which lives in
    <venv>/lib and is not on the loader path. Load it globally first (no LD_LIBRARY_PATH needed)."""
    cands = glob.glob(os.path.join(sys.prefix, "lib", "libmpi.so.12"))
    try:
        from importlib import metadata
        cands += [str(p.locate()) for p in (metadata.files("mpich") or [])
                  if p.name == "libmpi.so.12"]
    except Exception:
        pass
    for c in cands:
        try:
            ctypes.CDLL(c, mode=ctypes.RTLD_GLOBAL)
            return
        except OSError:
            continue


def suffix_args(args) -> list[str]:
    suffix = args.suffix
    if suffix == "auto":
        suffix = "omp" if args.threads > 1 else "none"
    if suffix == "omp":
        return ["-sf", "omp", "-pk", "omp", str(args.threads)]
    if suffix == "opt":
        return ["-sf", "opt"]
    return []


def run_lammps(args, workdir: str) -> dict | None:
    """Run in this process (one MPI rank of possibly many). Returns the result dict on rank 0."""
    preload_libmpi()
    import lammps  # noqa: E402  (after the preload)

    os.chdir(workdir)
    if args.threads == 1:
        os.environ.setdefault("OMP_NUM_THREADS", "1")
    cmd = ["-nocite", "-screen", "none", "-log", "log.lammps"] + suffix_args(args)
    lmp = lammps.lammps(cmdargs=cmd)
    rank = lmp.extract_setting("world_rank")
    pk = lmp.installed_packages
    if args.style == "sph" and "SPH" not in pk:
        lmp.close()
        return {"skipped": True, "reason": "SPH package not in this LAMMPS build"} if rank == 0 else None
    if args.threads > 1 and "OPENMP" not in pk:
        raise SystemExit("OPENMP package absent: cannot use --threads > 1 (use --mpi instead)")

    lmp.commands_string(input_script(args, None))
    lmp.command("run 0")
    pe0 = lmp.get_thermo("pe")
    press0 = lmp.get_thermo("press")
    etot0 = lmp.get_thermo("etotal")

    steps = args.steps
    calib_steps = None
    if steps is None:  # serial only (run_under_mpirun insists on --steps)
        lmp.command(f"run {args.calib_steps}")  # doubles as the warm-up
        t_step = max(lmp.last_thermo()["CPU"] / args.calib_steps, 1e-9)  # CPU = run's wall time
        steps = max(args.calib_steps, int(round(args.target_seconds / t_step)))
        calib_steps = args.calib_steps
    elif args.warmup > 0:
        lmp.command(f"run {args.warmup}")

    for _ in range(args.repeat):
        lmp.command(f"run {steps}")
    etot1 = lmp.get_thermo("etotal")
    version = lmp.version()
    lmp.close()
    if rank != 0:
        return None
    with open("log.lammps") as f:
        log = f.read()
    runs = parse_runs(log)[-args.repeat:]
    # LAMMPS's own count of what it allocated (atoms, neighbour lists, communication
    # buffers), printed at each run's setup; the largest over the runs, per rank.
    memory = [float(x) for x in re.findall(
        r"Per MPI rank memory allocation \(min/avg/max\) = [0-9.eE+-]+ \| ([0-9.eE+-]+) \|", log)]
    best = min(runs, key=lambda r: r["loop_time_s"])
    m = re.search(r"LAMMPS \((.*?)\)", log)
    return {
        "best": best,
        "runs": runs,
        "lammps_version": m.group(1) if m else str(version),
        "lammps_version_id": version,
        "pe_per_atom_initial": pe0,
        "press_initial": press0,
        "etotal_per_atom_initial": etot0,
        "etotal_per_atom_final": etot1,
        "calibration_steps": calib_steps,
        "suffix_args": suffix_args(args),
        "memory_mbytes_per_rank": max(memory) if memory else None,
    }


def _proc_stat_busy() -> float:
    """CPU-seconds spent busy by the whole machine since boot (all cores, /proc/stat)."""
    with open("/proc/stat") as f:
        v = [float(x) for x in f.readline().split()[1:8]]
    return (sum(v) - v[3] - v[4]) / os.sysconf("SC_CLK_TCK")  # minus idle and iowait


def busy_cores(sample_s: float = 1.0) -> float | None:
    """Cores' worth of CPU busy (all processes) over a short /proc/stat sample."""
    try:
        b0, t0 = _proc_stat_busy(), time.monotonic()
        time.sleep(sample_s)
        return round((_proc_stat_busy() - b0) / (time.monotonic() - t0), 3)
    except OSError:
        return None


class OtherLoad:
    """Cores' worth of CPU used by OTHER processes while the block runs (machine busy time from
    /proc/stat minus this process's and its waited-for children's CPU time, over wall time)."""

    def __enter__(self):
        self.t0, self.c0 = time.monotonic(), os.times()
        try:
            self.b0 = _proc_stat_busy()
        except OSError:
            self.b0 = None
        self.value = None
        return self

    def __exit__(self, *exc):
        if self.b0 is None:
            return False
        c1 = os.times()
        own = sum(c1[:4]) - sum(self.c0[:4])
        wall = max(time.monotonic() - self.t0, 1e-9)
        self.value = round(max(0.0, (_proc_stat_busy() - self.b0 - own) / wall), 3)
        return False


def wait_for_idle(max_wait: float, threshold: float = 0.1) -> float | None:
    """Wait (up to max_wait s) until the machine is idle; return the last busy-cores sample."""
    busy = busy_cores(0.5)
    deadline = time.monotonic() + max_wait
    while busy is not None and busy > threshold and time.monotonic() < deadline:
        time.sleep(2.0)
        busy = busy_cores(1.0)
    return busy


# ----------------------------------------------------------------------------------------------
def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0] + " Prints one JSON object on stdout.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__.split("\n\n", 1)[1])
    p.add_argument("--style", choices=["table", "eam", "sph"], default="table",
                   help="table: Lucy pair potential (pair_style table); eam: embedded-atom fluid "
                        "(eam/alloy setfl); sph: LAMMPS SPH package (timing only). Default table")
    p.add_argument("--dimension", type=int, choices=[2, 3], default=2,
                   help="2: triangular lattice in a z slab with fix enforce2d; 3: simple cubic "
                        "lattice (isomorph's 3D square lattice), both at number density 1 (default 2)")
    p.add_argument("--n", type=int, default=20000,
                   help="requested atom count; the lattice uses the nearest nx*ny, ny even "
                        "(default 20000)")
    p.add_argument("--steps", type=int, default=None,
                   help="timed steps; default: calibrate with --calib-steps and aim at "
                        "--target-seconds")
    p.add_argument("--target-seconds", type=float, default=10.0,
                   help="wanted loop time when --steps is not given (default 10)")
    p.add_argument("--calib-steps", type=int, default=20,
                   help="calibration/warm-up run length when --steps is not given (default 20)")
    p.add_argument("--warmup", type=int, default=10,
                   help="untimed warm-up steps before the timed run when --steps is given "
                        "(default 10)")
    p.add_argument("--repeat", type=int, default=3,
                   help="timed runs of --steps each, back to back; the JSON reports the best "
                        "(other load only slows a run) and all of them (default 3)")
    p.add_argument("--wait-idle", type=float, default=0.0, metavar="SECONDS",
                   help="before timing, wait up to SECONDS for the rest of the machine to use "
                        "< 0.1 core (sampled from /proc/stat); 0 = don't wait (default)")
    p.add_argument("--threads", type=int, default=1,
                   help="OpenMP threads per rank; >1 uses '-sf omp -pk omp K' (OPENMP package; "
                        "styles without an /omp version, e.g. sph/*, stay serial). Default 1")
    p.add_argument("--suffix", choices=["auto", "none", "omp", "opt"], default="auto",
                   help="accelerator suffix: auto = omp if --threads > 1 else none (default auto)")
    p.add_argument("--mpi", type=int, default=1,
                   help="MPI ranks; >1 relaunches this script under the venv's mpirun (MPICH). "
                        "Default 1")
    p.add_argument("--temp", type=float, default=0.01,
                   help="initial kT of seeded Gaussian velocities (0 = lattice at rest, which "
                        "never rebuilds the neighbor list). Default 0.01")
    p.add_argument("--seed", type=int, default=12345, help="velocity RNG seed (default 12345)")
    p.add_argument("--dt", type=float, default=0.01, help="timestep, LJ time units (default 0.01)")
    p.add_argument("--h", type=float, default=3.0, help="Lucy smoothing length h (default 3)")
    p.add_argument("--mass", type=float, default=1.0, help="particle mass m (default 1)")
    p.add_argument("--rho0", type=float, default=1.0,
                   help="reference density rho0 of the eam/sph EOS (default 1)")
    p.add_argument("--skin", type=float, default=0.3, help="neighbor skin (default 0.3)")
    p.add_argument("--table-n", type=int, default=20000,
                   help="points in the RSQ table file and in 'pair_style table linear N' "
                        "(kept equal; default 20000)")
    p.add_argument("--table-rlo", type=float, default=1e-6,
                   help="inner table distance; must be below any pair distance (default 1e-6)")
    p.add_argument("--eam-nrho", type=int, default=10001, help="setfl Nrho (default 10001)")
    p.add_argument("--eam-rhomax", type=float, default=5.0,
                   help="setfl largest rho_bar, drho = rhomax/(Nrho-1) (default 5)")
    p.add_argument("--eam-nr", type=int, default=6001,
                   help="setfl Nr, dr = h/(Nr-1) (default 6001)")
    p.add_argument("--workdir", default=None,
                   help="keep the generated files (data.lmp, potential, in.bench, log.lammps) "
                        "here; default: a temporary directory that is removed")
    p.add_argument("--run-prepared", default=None, help=argparse.SUPPRESS)  # internal (MPI child)
    args = p.parse_args(argv)

    if args.run_prepared:  # child under mpirun: files already written by the parent
        res = run_lammps(args, args.run_prepared)
        if res is not None:
            with open(os.path.join(args.run_prepared, "result.json"), "w") as f:
                json.dump(res, f)
        return 0

    t_prep = time.perf_counter()
    global DIMENSION
    DIMENSION = args.dimension
    lz = None
    if args.dimension == 2:
        nx, ny = lattice_shape(args.n)
        pos, lx, ly = triangular_lattice(nx, ny)
        lengths = [lx, ly]
    else:
        pos, lx, ly, lz, nx = cubic_lattice(args.n)
        ny = nx
        lengths = [lx, ly, lz]
    n = len(pos)
    if min(lengths) <= 2.0 * (args.h + args.skin):
        raise SystemExit(f"box {lengths} too small for h + skin; raise --n")
    vel = thermal_velocities(n, args.temp, args.mass, args.seed, args.dimension)
    rho_lat = lattice_density_sum(pos, lengths, args.h, args.mass)
    w0 = args.mass * lucy_norm(args.h)

    own_tmp = args.workdir is None
    workdir = tempfile.mkdtemp(prefix="lmpbench-") if own_tmp else os.path.abspath(args.workdir)
    os.makedirs(workdir, exist_ok=True)
    write_data(os.path.join(workdir, "data.lmp"), pos, vel, lx, ly, args.mass, args.style == "sph", lz)
    expected = None
    extra = {}
    if args.style == "table":
        write_pair_table(os.path.join(workdir, "lucy.table"), args.h, args.mass,
                         args.table_n, args.table_rlo)
        expected = args.mass * (rho_lat - w0) / 2.0  # sum_{j != i} m^2 w / 2, per atom
        extra["table_interpolation"] = table_interp_error(args.h, args.table_n, args.table_rlo)
    elif args.style == "eam":
        write_setfl(os.path.join(workdir, "lucy.eam.alloy"), args.h, args.mass, args.rho0,
                    args.eam_nrho, args.eam_rhomax, args.eam_nr)
        expected = 0.5 * args.mass * (rho_lat - args.rho0) ** 2
    with open(os.path.join(workdir, "in.bench"), "w") as f:
        f.write(input_script(args, args.steps if args.steps is not None else 1000))
    t_prep = time.perf_counter() - t_prep

    busy_before = wait_for_idle(args.wait_idle)
    try:
        with OtherLoad() as other:
            if args.mpi > 1:
                res = run_under_mpirun(args, workdir)
            else:
                res = run_lammps(args, workdir)
    finally:
        if own_tmp:
            os.chdir("/")
            shutil.rmtree(workdir, ignore_errors=True)

    if res.get("skipped"):
        print(json.dumps({"style": args.style, **res}))
        return 0
    best = res["best"]
    rates = [n * r["steps"] / r["loop_time_s"] for r in res["runs"]]
    out = {
        "style": args.style,
        "n": n, "n_requested": args.n, "nx": nx, "ny": ny, "box": lengths, "dimension": args.dimension,
        "memory_mbytes_per_rank": res.get("memory_mbytes_per_rank"),
        "steps": best["steps"],
        "atom_steps_per_s": max(rates),  # best of --repeat: other load only ever slows a run
        "atom_steps_per_s_all": rates,
        "loop_time_s": best["loop_time_s"],
        "cpu_use_percent_all": [r.get("cpu_use_percent") for r in res["runs"]],
        "mpi_ranks": best.get("mpi_ranks", best["procs"]),
        "omp_threads": best.get("omp_threads", 1),
        "lammps_version": res["lammps_version"],
        "params": {"h": args.h, "mass": args.mass, "rho0": args.rho0, "dt": args.dt,
                   "temp": args.temp, "seed": args.seed, "skin": args.skin},
        "lattice_rho_with_self": rho_lat,
        "pe_per_atom_initial": res["pe_per_atom_initial"],
        "pe_per_atom_expected": expected,
        "etotal_per_atom": [res["etotal_per_atom_initial"], res["etotal_per_atom_final"]],
        "neighbor_list_builds": best.get("neighbor_list_builds"),
        "dangerous_builds": best.get("dangerous_builds"),
        "breakdown": best["breakdown"],
        "suffix_args": res["suffix_args"],
        "calibration_steps": res["calibration_steps"],
        "host_busy_cores_before": busy_before,
        "other_load_cores_during": other.value,  # > ~0.1: numbers disturbed by other jobs
        "prep_time_s": t_prep,
        **extra,
    }
    print(json.dumps(out, indent=1))
    return 0


def run_under_mpirun(args, workdir: str) -> dict:
    mpirun = os.path.join(os.path.dirname(sys.executable), "mpirun")
    if not os.path.exists(mpirun):
        mpirun = shutil.which("mpirun") or shutil.which("mpiexec")
    if not mpirun:
        raise SystemExit("no mpirun found (install lammps[mpi] / mpich in the venv)")
    if args.steps is None:
        raise SystemExit("--mpi > 1 needs an explicit --steps (calibration is serial-only)")
    child = [mpirun, "-np", str(args.mpi), sys.executable, os.path.abspath(__file__),
             "--run-prepared", workdir]
    for k in ("style", "steps", "warmup", "repeat", "threads", "suffix", "h", "rho0", "skin", "dt",
              "table_n", "dimension"):
        child += [f"--{k.replace('_', '-')}", str(getattr(args, k))]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    subprocess.run(child, check=True, env=env)
    with open(os.path.join(workdir, "result.json")) as f:
        return json.load(f)


if __name__ == "__main__":
    sys.exit(main())
