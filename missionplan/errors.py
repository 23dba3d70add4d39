"""Typed errors of the library; the CLI turns them into one-line messages.

Every error carries the exit status the command line uses for it:
2 for bad input (the user's scene, mission file or output path), 1 for a
valid input that cannot be planned or flown.
"""

from __future__ import annotations

import reprlib

__all__ = [
    "MissionPlanError",
    "SceneError",
    "MissionFileError",
    "ExportError",
    "UnreachableError",
    "CoverageError",
    "SafetyError",
    "LinkError",
    "MemoryLimitError",
]


def _rebuilt(cls, args: tuple, state: dict) -> Exception:
    """An error as pickled by :meth:`MissionPlanError.__reduce__`, without calling its ``__init__``."""
    error = cls.__new__(cls)
    Exception.__init__(error, *args)
    error.__dict__.update(state)
    return error


class MissionPlanError(Exception):
    """Base of every error missionplan raises on purpose.

    Errors cross process boundaries (zones planned by worker processes or a
    Dask cluster): they pickle with their message and fields, whatever their
    ``__init__`` takes. Python's default would call ``cls(message)``, which
    fails for the errors below and left a worker pool waiting for ever.
    """

    exit_code = 1

    def __reduce__(self):
        return _rebuilt, (type(self), self.args, dict(self.__dict__))


class SceneError(MissionPlanError, ValueError):
    """A scene breaks a rule of the scene format.

    Parameters
    ----------
    field
        Path of the offending field, e.g. ``obstacles[3].box.min`` or
        ``obstacles[pylon-2].box``.
    message
        What is wrong, in a few words ("must be below max on every axis").
    value
        The value the user gave, quoted in the message when given.
    """

    exit_code = 2

    def __init__(self, field: str, message: str, value: object = ...) -> None:
        self.field = field
        self.message = message
        self.value = value
        text = f"{field}: {message}"
        if value is not ...:
            text += f" (got {_short(value)})"
        super().__init__(text)


class MissionFileError(MissionPlanError, ValueError):
    """A mission file (.plan, .waypoints) cannot be read or does not fit its scene."""

    exit_code = 2


class ExportError(MissionPlanError):
    """A mission cannot be written in the asked format (no origin, bad path, ...)."""

    exit_code = 2


class UnreachableError(MissionPlanError):
    """The roadmap leaves some inspection points (or ``start``) unconnected.

    Parameters
    ----------
    points
        Names of the unreachable points.
    knob
        The scene field whose increase would most likely help.
    """

    exit_code = 1

    def __init__(self, points: list[str], knob: str, detail: str = "") -> None:
        self.points = list(points)
        self.knob = knob
        shown = ", ".join(self.points[:8]) + (" ..." if len(self.points) > 8 else "")
        text = f"unreachable: {shown}; raise {knob}"
        if detail:
            text += f" ({detail})"
        super().__init__(text)


class CoverageError(MissionPlanError):
    """A valid ``coverage`` section whose ``goal`` no choice of viewpoints reaches.

    Parameters
    ----------
    surfaces
        Names (``"<obstacle>:<side>"``) of the surfaces left short, largest first.
    """

    exit_code = 1

    def __init__(self, message: str, surfaces: list[str]) -> None:
        self.surfaces = list(surfaces)
        shown = ", ".join(self.surfaces[:8]) + (" ..." if len(self.surfaces) > 8 else "")
        super().__init__(f"{message}; short: {shown}" if shown else message)


class SafetyError(MissionPlanError):
    """A flown or planned trajectory comes too near an obstacle."""

    exit_code = 1


class LinkError(MissionPlanError):
    """A MAVLink peer does not answer, refuses, or alters a mission."""

    exit_code = 1


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 2, 4, 4, 4
_REPR.maxstring, _REPR.maxlong, _REPR.maxother = 50, 30, 50


def _short(value: object, limit: int = 60) -> str:
    """A bounded repr: never formats a whole large value (an expanded alias bomb, a 400-digit integer)."""
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class MemoryLimitError(MissionPlanError):
    """A step would need more memory than the machine has available (checked before allocating).

    Parameters
    ----------
    what
        The step, in a few words ("the global roadmap's candidate edges").
    estimate, available
        Bytes.
    knob
        The scene field to lower.
    """

    exit_code = 1

    def __init__(self, what: str, estimate: float, available: float, knob: str) -> None:
        self.what = what
        self.estimate = float(estimate)
        self.available = float(available)
        self.knob = knob
        super().__init__(f"{what} would need about {estimate / 2**30:.1f} GB, more than the "
                         f"{available / 2**30:.1f} GB available; lower {knob}")
