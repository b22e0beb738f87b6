"""Task options as the native module takes them: JSON text."""
from __future__ import annotations

import json
import os
from typing import Any, Mapping, Union

from . import _native
from .errors import ArgumentTypeError, Error, MissingFileError

#: What ``options=`` accepts: ``"gymnasium"`` (Gymnasium's own envs), ``"paper"`` (the
#: authors' variant, what evolution runs by default), a run directory or controller file (the
#: options that run was evolved under), or a mapping of task options laid over the authors'
#: defaults (``{"ant": {"healthy_reward": 1.0}}``; the names of a run's ``manifest.json``).
Options = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def to_json(options: Options) -> str:
    """The JSON text of ``options``."""
    if isinstance(options, Mapping):
        return json.dumps(dict(options))
    if isinstance(options, str) and options in ("gymnasium", "paper", "reference"):
        return _native.options_json(options)
    if isinstance(options, (str, os.PathLike)):
        try:
            return _native.run_options(os.fspath(options))
        except FileNotFoundError as e:
            if isinstance(e, Error):
                raise
            raise MissingFileError(str(e)) from None
    raise ArgumentTypeError(
        f"options is {type(options).__name__}: give 'gymnasium', 'paper', a run directory or a dict"
    )


def is_gymnasium(options: Options) -> bool:
    """Whether ``options`` is the Gymnasium preset."""
    return isinstance(options, str) and options == "gymnasium"
