"""The exceptions the package raises: every one is a :class:`generalist.Error`, and each is also
the built-in exception a Gymnasium user would catch for it (``ValueError`` for what was given
wrong, ``TypeError`` for a value of the wrong kind, ``FileNotFoundError`` / ``OSError`` for
files, ``RuntimeError`` for a run that cannot go on). The native module raises these classes
too (``crates/python/src/errors.rs``)."""
from __future__ import annotations


class Error(Exception):
    """Any error of the generalist package."""


class ArgumentError(Error, ValueError):
    """A value given is not one the call accepts (a task, space, option, number or array shape)."""


class ArgumentTypeError(Error, TypeError):
    """A value given is of a kind the call does not take (a string for a number, a complex
    number, a 3-D array for a 2-D one)."""


class BodyError(ArgumentError):
    """A body that its task's body space does not hold: the wrong number of values, a value
    outside its range or not finite, a dict with keys that are not the space's columns."""


class ActionError(ArgumentError):
    """An action that is not in the env's action space (its shape, type or value)."""


class FileFormatError(Error, ValueError):
    """A file that is there but cannot be read as what it should be (malformed, another format
    version, inconsistent contents)."""


class MissingFileError(Error, FileNotFoundError):
    """A file or directory that does not exist."""


class FileAccessError(Error, OSError):
    """A file that could not be read or written (permissions, a full disk, …)."""


class RunDirError(Error, ValueError):
    """A run directory that cannot take what was asked: finished or holding another run, not
    empty, nothing in it to resume."""


class RunLockedError(Error, RuntimeError):
    """Another process holds the run directory (an evolve or resume of it is running)."""


class SimulationError(Error, RuntimeError):
    """Episodes whose simulation could not run (the simulator failed); an unstable episode is
    not one of these: it ends, scored −inf."""


class ClosedError(Error, RuntimeError):
    """An env used after ``close()``."""


class ResetNeededError(Error, RuntimeError):
    """An env stepped when it must be reset first: a vector env never reset, an env given a
    new body, or (autoreset disabled) a vector env's episode that ended (Gymnasium's
    ``ResetNeeded``)."""


class EnvAttributeError(Error, AttributeError):
    """An attribute a vector env's envs do not have (``get_attr``, ``call``), or one that
    cannot be set (``set_attr``)."""


__all__ = [
    "ActionError",
    "ArgumentError",
    "ArgumentTypeError",
    "BodyError",
    "ClosedError",
    "EnvAttributeError",
    "Error",
    "FileAccessError",
    "FileFormatError",
    "MissingFileError",
    "ResetNeededError",
    "RunDirError",
    "RunLockedError",
    "SimulationError",
]
