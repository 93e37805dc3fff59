"""Type stubs of the Rust extension ``isomorph._isomorph`` (re-exported by ``isomorph``)."""

from __future__ import annotations

import os
from typing import Any, Literal, Mapping, Sequence, TypedDict, overload

import numpy as np
import numpy.typing as npt

__version__: str

Floats = npt.NDArray[np.float64]
PathLike = str | os.PathLike[str]
#: What ``set=`` accepts: ``{"path": value}`` (non-string values written as JSON), a list of
#: ``"KEY=VALUE"`` strings, or one such string; the rules of ``--set KEY=VALUE``.
Overrides = Mapping[str, Any] | Sequence[str] | str | None
SceneArg = Scene | PathLike

class Thermo(TypedDict):
    """One thermodynamic sample."""

    step: int
    time: float
    kinetic: float
    potential: float
    total: float
    temperature: float
    pressure: float

class Box(TypedDict):
    lower: list[float]
    lengths: list[float]
    boundaries: list[str]
    pbc: list[bool]

class TimeStepLimit(TypedDict):
    name: str
    formula: str
    value: float

class Scene:
    """A scene: what to simulate, validated as a scene file is (unknown fields are errors).
    Immutable: ``set`` and ``with_overrides`` return a new scene, with the rules and error
    messages of the command line's ``--set KEY=VALUE``."""

    @staticmethod
    def builtin(name: str) -> Scene:
        """A built-in scene by name: ``lucy``, ``eam``."""
    @staticmethod
    def read(path: PathLike) -> Scene:
        """Reads a scene file (JSON); relative paths in it resolve against its folder."""
    @staticmethod
    def from_json(text: str, name: str = "<string>", base_dir: PathLike | None = None) -> Scene:
        """Parses scene JSON; ``name`` appears in error messages."""
    @staticmethod
    def from_dict(value: Mapping[str, Any], name: str = "<dict>", base_dir: PathLike | None = None) -> Scene:
        """A scene from a dict (what a scene file holds)."""
    def set(self, key: str, value: Any) -> Scene:
        """A copy with ``key`` (a dotted path or an alias: ``n``, ``h``, ``skin``, ``list``,
        ``every``) set to ``value`` (a string as ``--set`` takes it; anything else as JSON)."""
    def with_overrides(self, overrides: Overrides) -> Scene:
        """A copy with several overrides applied in order."""
    def to_json(self, indent: bool = True) -> str:
        """The scene as JSON (what ``isomorph scene NAME`` prints)."""
    def to_dict(self) -> dict[str, Any]:
        """The scene as a dict."""
    def get(self, path: str) -> Any:
        """The value at a dotted path (``model.h``, ``stages.0.steps``); ``KeyError`` if none."""
    def __getitem__(self, path: str) -> Any: ...
    @property
    def name(self) -> str | None: ...
    @property
    def description(self) -> str | None: ...
    @property
    def dimension(self) -> int: ...
    @property
    def engine(self) -> Literal["md", "spam"]: ...
    @property
    def model_kind(self) -> str:
        """``lucy``, ``barotropic``, ``eam`` or ``continuum``."""
    @property
    def integrator(self) -> str: ...
    @property
    def dt(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def stages(self) -> int:
        """Number of stages (0: the scene is one stage)."""
    @property
    def base_dir(self) -> str: ...

class Simulation:
    """One simulation of a one-stage scene with the MD or the SPAM engine, stepped on demand
    by the run loop of ``isomorph run`` (the same steps, bit for bit).

    State arrays are read-only snapshots (copies taken when read; ``numpy.array(...)`` for a
    writable copy). Assigning a whole array replaces that part of the state, checks it and
    restarts the integrator."""

    def __init__(self, scene: SceneArg, engine: Literal["md", "spam"] | None = None, *, set: Overrides = None) -> None:
        """``scene``: a ``Scene``, a scene file or a built-in scene's name; ``engine``: default
        the scene's; ``set``: overrides. A ``dt`` above a stability limit is refused here."""
    def step(self, n: int = 1) -> Thermo:
        """Takes ``n`` steps without the GIL (uninterruptible: step long runs in chunks);
        returns the last step's sample. ``UnstableError`` if the run becomes unstable."""
    def measure(self) -> Thermo:
        """A fresh evaluation of the current state (not recorded in the history)."""
    @property
    def positions(self) -> Floats:
        """``(N, D)``, as the engine holds them (unwrapped between neighbour-list rebuilds)."""
    @positions.setter
    def positions(self, value: npt.ArrayLike) -> None:
        """Replaces the positions (wrapped into the periodic box, then checked as a scene's
        initial state is); restarts the integrator."""
    def wrapped_positions(self) -> Floats:
        """``(N, D)``, wrapped into the periodic box (as the extended-XYZ frame has them)."""
    @property
    def velocities(self) -> Floats:
        """``(N, D)``."""
    @velocities.setter
    def velocities(self, value: npt.ArrayLike) -> None: ...
    @property
    def accelerations(self) -> Floats | None:
        """``(N, D)``, or ``None`` when the integrator has not evaluated them at this state."""
    @property
    def masses(self) -> Floats:
        """``(N,)``."""
    @property
    def density(self) -> Floats:
        """``(N,)``: the smooth-particle density with the self term (both engines)."""
    @property
    def specific_energy(self) -> Floats:
        """``(N,)``: SPAM's ``e``; MD's share of the potential energy per unit mass."""
    @specific_energy.setter
    def specific_energy(self, value: npt.ArrayLike) -> None: ...
    @property
    def time(self) -> float: ...
    @property
    def step_count(self) -> int:
        """Steps taken since the start."""
    @property
    def dt(self) -> float: ...
    @dt.setter
    def dt(self, value: float) -> None: ...
    @property
    def n(self) -> int:
        """Number of particles."""
    def __len__(self) -> int: ...
    @property
    def dimension(self) -> int: ...
    @property
    def engine(self) -> Literal["md", "spam"]: ...
    @property
    def description(self) -> str: ...
    @property
    def integrator(self) -> str: ...
    @property
    def conserves_energy(self) -> bool: ...
    @property
    def scene(self) -> Scene: ...
    @property
    def box(self) -> Box: ...
    @property
    def thermo(self) -> Thermo:
        """The latest sample."""
    @property
    def initial_thermo(self) -> Thermo: ...
    def thermo_history(self) -> dict[str, Floats]:
        """Every sample (every ``output.thermo_every`` steps and at the end of each ``step``
        call) as columns: ``step``, ``time``, ``kinetic``, ``potential``, ``total``,
        ``temperature``, ``pressure``."""
    @property
    def max_relative_energy_drift(self) -> float: ...
    @property
    def warnings(self) -> list[str]: ...
    def time_step_limits(self) -> list[TimeStepLimit]: ...
    def extxyz(self) -> str:
        """The state as one extended-XYZ frame (what ``isomorph run`` writes as final.xyz)."""
    def write_extxyz(self, path: PathLike, append: bool = False) -> None: ...
    def to_ase(self) -> Any:
        """An ``ase.Atoms`` with wrapped positions, cell, pbc, masses, momenta, ``celldisp``
        (the box's lower corner), ``arrays["density"]``, ``arrays["specific_energy"]`` and
        ``info`` ``time``, ``step``, ``boundaries``."""
    def fields(self, h: float = 3.0, grid: Sequence[int] | None = None) -> dict[str, Any]:
        """Smooth-particle mesh fields of the current state (see ``isomorph.fields``)."""

def builtin_scenes() -> list[str]: ...
def compare(
    twin: Literal["lucy", "eam"] | None = None,
    *,
    scene: SceneArg | None = None,
    eos: Literal["lucy", "cubic", "polytrope", "tait"] | None = None,
    set: Overrides = None,
    lyapunov: bool = False,
) -> dict[str, Any]:
    """``isomorph compare --json``: ``identical_steps``, ``first_difference_step``,
    ``force_max_relative_difference_t0``, ``energy_offset``, ``energy_offset_expected``,
    ``separation`` (``[t, max |dr|]`` pairs), ``separation_growth_rate``,
    ``lyapunov_exponent``, ..."""
def lyapunov(
    scene: SceneArg, *, every: int = 20, d0: float = 1e-8, set: Overrides = None, out: PathLike | None = None
) -> dict[str, Any]:
    """``isomorph lyapunov --json``: ``lyapunov_exponent``, ``uncertainty``,
    ``log_separation``, ...; with ``out``, also lyapunov.json and lyapunov.png there."""
def validation_problems() -> list[dict[str, Any]]: ...
@overload
def validate(name: Literal["all"] = "all", *, resolution: int | None = None, check: bool = False) -> list[dict[str, Any]]: ...
@overload
def validate(name: str, *, resolution: int | None = None, check: bool = False) -> dict[str, Any]: ...
def fields(
    trajectory: PathLike,
    *,
    frame: int = 0,
    grid: Sequence[int] | None = None,
    h: float = 3.0,
    field: str = "rho",
    dimension: int = 2,
    out: PathLike | None = None,
) -> dict[str, Any]:
    """``isomorph fields``: ``frame``, ``frames``, ``names``, ``grid``, ``lower``,
    ``spacing``, ``coordinates`` (per axis) and one array per field (``rho``, ``vx``, ``vy``,
    ``e``) indexed ``[y][x]``; with ``out``, the command's files too (``files``)."""
def export_lammps(scene: SceneArg, out: PathLike | None = None, *, set: Overrides = None) -> dict[str, Any]:
    """``isomorph export-lammps --json`` (default ``out``: ``lammps``)."""
def run(scene: SceneArg, out: PathLike | None = None, *, set: Overrides = None) -> dict[str, Any]:
    """``isomorph run --json``: runs every stage, writes into ``out`` (default ``out``)."""
def study(
    spec: PathLike | None = None,
    *,
    scene: SceneArg | None = None,
    vary: Mapping[str, Any] | Sequence[str] | str | None = None,
    set: Overrides = None,
    duration: float | None = None,
    reference: Overrides = None,
    bisect: str | tuple[str, float, float] | None = None,
    jobs: int | None = None,
    out: PathLike | None = None,
) -> dict[str, Any]:
    """``isomorph study --json``: a spec file, or a sweep of ``scene`` over ``vary``
    (``{key: [values]}`` or ``"KEY=V1,V2"`` strings), each run ``duration`` long, against a
    ``reference`` run or bisecting ``bisect`` (``"dt=0.1..8"``). With ``out``, also writes the
    command's files (listed under ``files``)."""
def read_extxyz(path: PathLike, dimension: int = 2) -> list[dict[str, Any]]:
    """Every frame: ``positions``, ``velocities``, ``masses``, ``density``,
    ``specific_energy``, ``time``, ``step``, ``box``."""
def lucy_kernel(r: npt.ArrayLike, h: float = 3.0, dimension: int = 2) -> tuple[Floats, Floats]:
    """``w(r)`` and ``dw/dr`` of Lucy's weight function, in ``r``'s shape (a scalar gives
    0-d arrays)."""
def set_threads(n: int) -> None:
    """Worker threads (``--threads``); only before the first parallel work."""
def threads() -> int: ...
def _panic_for_test() -> None: ...
