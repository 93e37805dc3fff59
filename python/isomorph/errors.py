"""The exceptions isomorph raises.

Every error of the engines arrives as an :class:`IsomorphError` whose message is the text the
command line prints after ``error:`` for the same input (a bad field names the field and what
was expected; a bad file names the file and the line). The subclasses also derive from the
built-in exception a Python caller would expect, so ``except ValueError`` catches bad input
and ``except OSError`` a missing file.
"""

from __future__ import annotations

__all__ = [
    "IsomorphError",
    "InvalidInputError",
    "ParseError",
    "FileError",
    "UnstableError",
    "CapacityError",
    "InternalError",
]


class IsomorphError(Exception):
    """Base class of every isomorph error."""


class InvalidInputError(IsomorphError, ValueError):
    """A field or argument outside its domain: ``field`` names it, ``expected`` says what
    would have been accepted and what was found."""

    field: str
    expected: str


class ParseError(IsomorphError, ValueError):
    """A file (or JSON text) that could not be parsed: ``path`` and, where known, ``line``
    (1-based)."""

    path: str
    line: int | None


class FileError(IsomorphError, OSError):
    """A file that could not be read or written: ``path``."""

    path: str


class UnstableError(IsomorphError, RuntimeError):
    """A run that became unstable (energy drift over the limit, numbers no longer finite):
    ``step`` and ``time`` say where; the message suggests what to change."""

    step: int
    time: float


class CapacityError(IsomorphError, RuntimeError):
    """A neighbour list over the capacity the scene gave it."""


class InternalError(IsomorphError, RuntimeError):
    """A bug inside isomorph (a Rust panic, caught before it reached Python). A simulation it
    happened in refuses further use."""
