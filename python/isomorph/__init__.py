"""isomorph: smooth particles (SPAM) and molecular dynamics (MD) on one shared core.

The Rust engines of the ``isomorph`` command line, from Python: scenes, simulations stepped
on demand with their state as NumPy arrays, and the commands as functions returning what
``--json`` prints.

>>> import isomorph
>>> report = isomorph.compare("lucy", set={"n": 400, "steps": 200})
>>> report["identical_steps"]
200
>>> sim = isomorph.Simulation("lucy", engine="spam", set={"n": 400})
>>> sim.step(100)["total"]  # doctest: +SKIP
>>> sim.positions.shape  # the triangular lattice nearest 400 particles
(396, 2)

Scenes (:class:`Scene`) are immutable and validated like scene files; ``Scene.set`` and
``Scene.with_overrides`` follow the rules of ``--set KEY=VALUE``. A :class:`Simulation` is
built through the model registry and stepped by the same run loop as ``isomorph run``, so the
same scene gives the same bits. Errors are :mod:`isomorph.errors` exceptions carrying the
command line's messages.
"""

from __future__ import annotations

from . import errors
from ._isomorph import (
    Scene,
    Simulation,
    __version__,
    builtin_scenes,
    compare,
    export_lammps,
    fields,
    lucy_kernel,
    lyapunov,
    read_extxyz,
    run,
    set_threads,
    study,
    threads,
    validate,
    validation_problems,
)
from .errors import (
    CapacityError,
    FileError,
    InternalError,
    InvalidInputError,
    IsomorphError,
    ParseError,
    UnstableError,
)

__all__ = [
    "Scene",
    "Simulation",
    "__version__",
    "builtin_scenes",
    "compare",
    "export_lammps",
    "fields",
    "lucy_kernel",
    "lyapunov",
    "read_extxyz",
    "run",
    "set_threads",
    "study",
    "threads",
    "validate",
    "validation_problems",
    "errors",
    "IsomorphError",
    "InvalidInputError",
    "ParseError",
    "FileError",
    "UnstableError",
    "CapacityError",
    "InternalError",
]
