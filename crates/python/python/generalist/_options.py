"""Task options as the native module takes them: a dict of task entries, read and checked by
the Rust rule a configuration's ``options`` is read by (``TaskOptions::from_json``)."""
from __future__ import annotations

import os
from typing import Any, Dict, Mapping, Union

from . import _native
from .errors import ArgumentTypeError, Error, MissingFileError

#: What ``options=`` accepts: ``"gymnasium"`` (Gymnasium's own envs), ``"paper"`` (the
#: authors' variant, what evolution runs by default), a run directory or controller file (the
#: options that run was evolved under), or a mapping of task options laid over the authors'
#: defaults (``{"ant": {"healthy_reward": 1.0}}``; the names of a run's ``manifest.json``
#: ``config.options``).
Options = Union[str, "os.PathLike[str]", Mapping[str, Mapping[str, Any]]]

#: The presets ``options=`` takes by name.
PRESETS = ("gymnasium", "paper", "reference")


def resolve(options: Options) -> Dict[str, Any]:
    """The dict of task options that ``options`` names: a preset's, a run's, or the mapping
    itself (checked natively when the env is made: :func:`task_options` checks it now)."""
    if isinstance(options, Mapping):
        return _plain(options)
    if isinstance(options, str) and options in PRESETS:
        return _native.task_options(options)
    # An untyped caller may give anything: checked, not trusted.
    if isinstance(options, (str, os.PathLike)):  # pyright: ignore[reportUnnecessaryIsInstance]
        try:
            return _native.run_options(os.fspath(options))
        except FileNotFoundError as e:
            if isinstance(e, Error):
                raise
            raise MissingFileError(str(e)) from None
    raise ArgumentTypeError(
        f"options is {type(options).__name__}: give 'gymnasium', 'paper', a run directory or a dict"
    )


def _plain(m: Mapping[Any, Any]) -> Dict[Any, Any]:
    """``m`` with every mapping in it a dict (the native module reads dicts)."""
    return {k: _plain(v) if isinstance(v, Mapping) else v for k, v in m.items()}


def task_options(options: Options = "paper") -> Dict[str, Dict[str, Any]]:
    """Every task's options that ``options`` gives (a preset, a run directory or controller
    file, or a dict laid over the authors' defaults), as a dict of dicts keyed by task: what
    ``make``, ``make_vec``, ``Evaluator`` and ``rollout`` build the task with. A dict is
    checked as ``generalist evolve --config`` checks a configuration's ``options`` (an
    unknown task or option, a value of the wrong kind or out of range raises
    ``generalist.ArgumentError`` naming it, e.g. ``options.ant.healthy_z_range``)."""
    return _native.check_options(resolve(options))


def is_gymnasium(options: Options) -> bool:
    """Whether ``options`` is the Gymnasium preset."""
    return isinstance(options, str) and options == "gymnasium"
