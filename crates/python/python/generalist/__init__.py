"""generalist: evolving generalist controllers that keep working when a robot's body changes
(Triebold & Yaman, GECCO '24), natively.

- :func:`make` — a Gymnasium env of a task on any body (also ``gymnasium.make("generalist/Ant-v0",
  body=(0.3, 0.6))`` once this package is imported).
- :func:`make_vec` — many bodies at once, stepped in native threads.
- :class:`Evaluator` / :func:`evaluate` — whole episodes of a population on a list of bodies.
- :class:`Controller` — a saved controller: ``act(obs)``, ``params``, ``network``.
- :func:`evolve`, :func:`evaluate_run`, :func:`read_run`, :func:`read_study` — runs and
  studies, their tables as pandas DataFrames.
- :mod:`generalist.study` — studies: ``study.plan``, ``study.run``, ``study.status``,
  ``study.report``, as ``generalist study plan|run|status`` and ``generalist report``.
- :func:`spaces` — each task's body spaces and parameters; :func:`rollout` — one episode as
  ``generalist rollout`` runs it; :func:`task_options` — the task options that an
  ``options=`` gives, as a dict, checked as a configuration's are.
- :class:`Error` — what every error of the package is (``generalist.errors`` has the classes,
  each also the built-in a Gymnasium user catches: ``ValueError``, ``TypeError``,
  ``FileNotFoundError``, ``OSError``, ``RuntimeError``).
"""
from __future__ import annotations

import importlib
import io
from typing import Any, Dict, List, Optional

from . import _checks, _native, errors, study
from ._options import Options, resolve, task_options
from .errors import (
    ActionError,
    ArgumentError,
    ArgumentTypeError,
    BodyError,
    ClosedError,
    EnvAttributeError,
    Error,
    FileAccessError,
    FileFormatError,
    MissingFileError,
    ResetNeededError,
    RunDirError,
    RunLockedError,
    SimulationError,
)
from .envs import ENV_IDS, TASKS, Body, GeneralistEnv, make, register_all, task_info
from .policy import Controller, Evaluator, evaluate
from .runs import EvolveFlags, Run, Study, evaluate_run, evolve, read_run, read_study
from .vector import GeneralistVectorEnv, make_vec

__version__: str = _native.__version__

register_all()


def tasks() -> List[str]:
    """The task names."""
    return list(TASKS)


def spaces(task: str) -> Dict[str, List[Dict[str, Any]]]:
    """The body spaces of ``task``: each space's parameters (name, CSV column with unit, unit,
    default, accepted ``range``, and ``span``: the paper's range of variation, which bodies are
    sampled from)."""
    return {s["name"]: s["params"] for s in task_info(task)["spaces"]}


def rollout(
    controller: Controller,
    body: Body,
    *,
    space: str = "paper",
    options: Options = "paper",
    reset: str = "reference",
    max_steps: Optional[int] = None,
) -> Dict[str, Any]:
    """One episode of ``controller`` on ``body`` exactly as ``generalist rollout`` runs it:
    ``reward``, ``steps``, ``terminated``, ``unstable`` and the per-step ``trace`` (a
    DataFrame when pandas is installed, else the CSV text)."""
    n = controller.network
    reward, steps, terminated, unstable, trace = _native.rollout(
        controller.task,
        _checks.body(task_info(controller.task), space, body),
        [float(v) for v in controller.params],
        space,
        n["variant"],
        resolve(options),
        _checks.text("reset", reset),
        _checks.count("max_steps", max_steps, least=1),
    )
    try:
        pandas: Any = importlib.import_module("pandas")
    except ImportError:
        table: Any = trace
    else:
        table = pandas.read_csv(io.StringIO(trace))
    return {"reward": reward, "steps": steps, "terminated": terminated, "unstable": unstable, "trace": table}


__all__ = [
    "ENV_IDS",
    "TASKS",
    "Body",
    "Controller",
    "Evaluator",
    "EvolveFlags",
    "GeneralistEnv",
    "GeneralistVectorEnv",
    "Options",
    "Run",
    "Study",
    "evaluate",
    "evaluate_run",
    "evolve",
    "make",
    "make_vec",
    "read_run",
    "read_study",
    "rollout",
    "spaces",
    "study",
    "task_info",
    "task_options",
    "tasks",
]
# The exception classes, as errors.py lists them.
__all__ += errors.__all__
