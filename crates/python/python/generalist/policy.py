"""Controllers and whole-episode evaluation for evolution strategies."""
from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

from . import _checks, _native
from .errors import ArgumentError
from ._options import Options, resolve
from .envs import Body, task_info


class Controller:
    """A controller network with its weights, as the Rust code runs it.

    ``Controller.load("RUN/controllers/cluster-0.json")`` reads a saved one;
    ``Controller.from_params(task, params)`` makes one from a parameter vector.
    """

    def __init__(self, native: "_native.Controller") -> None:
        self._native = native

    @classmethod
    def load(cls, path: Union[str, "os.PathLike[str]"]) -> "Controller":
        """The controller saved in ``path`` (``generalist.FileFormatError``, a ``ValueError``,
        for a malformed file; ``MissingFileError``, a ``FileNotFoundError``, for none)."""
        return cls(_native.Controller.load(os.fspath(path)))

    @classmethod
    def from_params(
        cls, task: str, params: Union[Sequence[float], npt.NDArray[Any]], network: str = "reference"
    ) -> "Controller":
        """A controller of ``task``'s network (``reference`` or ``paper`` variant) with
        weights ``params``."""
        p = _checks.params(params)
        if p.ndim != 1:
            raise ArgumentError(f"params have shape {p.shape}: give one parameter vector (1-D)")
        return cls(_native.Controller.from_params(task, p, _checks.text("network", network)))

    def save(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Write it as a controller file that ``generalist rollout --controller`` and
        ``generalist render`` read."""
        self._native.save(os.fspath(path))

    @property
    def task(self) -> str:
        """The task it controls."""
        return self._native.task

    @property
    def cluster(self) -> Optional[int]:
        """The cluster it was saved for (None when made from parameters)."""
        return self._native.cluster

    @property
    def params(self) -> npt.NDArray[np.float64]:
        """The weights (a copy)."""
        return self._native.params

    @property
    def network(self) -> Dict[str, Any]:
        """``layout`` ``[inputs, hidden, outputs]``, ``variant``, ``n_params`` and the
        activation of each layer."""
        return self._native.network

    def forward(self, obs: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The network's outputs for one observation (1-D) or a batch (2-D), float64."""
        x = _checks.array("obs", obs)
        if x.ndim not in (1, 2):
            raise ArgumentError(f"obs has shape {x.shape}: give one observation (1-D) or a batch (2-D)")
        single = x.ndim == 1
        out = self._native.act(np.ascontiguousarray(x.reshape(1, -1) if single else x))
        return out[0] if single else out

    def act(self, obs: npt.ArrayLike) -> Union[int, npt.NDArray[Any]]:
        """The env action for ``obs`` (one, or a batch): the network's outputs, or for a
        discrete task (CartPole) the action whose force has the output's sign."""
        out = self.forward(obs)
        if task_info(self.task)["discrete"]:
            return (out[..., 0] > 0).astype(np.int64) if out.ndim > 1 else int(out[0] > 0)
        return out

    def __repr__(self) -> str:
        n = self.network
        return f"Controller(task={self.task!r}, layout={n['layout']}, variant={n['variant']!r})"


class Evaluator:
    """Whole episodes of many controllers on a fixed list of bodies, compiled once and run in
    native threads without the GIL — what an EvoTorch ``Problem`` needs. Calling it with a
    ``(popsize, n_params)`` array returns ``(popsize, n_bodies)`` rewards (−inf for an episode
    whose simulation went unstable); the numbers do not depend on ``threads``.

    ``options`` defaults to ``"paper"``: the authors' variant that ``generalist evolve`` runs.
    """

    def __init__(
        self,
        task: str,
        bodies: Sequence[Body],
        *,
        network: str = "reference",
        space: str = "paper",
        reset: str = "reference",
        seed: int = 0,
        max_steps: Optional[int] = None,
        options: Options = "paper",
        threads: Optional[int] = None,
    ) -> None:
        info = task_info(task)
        self.task = info["name"]
        self._native = _native.Evaluator(
            task,
            _checks.bodies(info, space, bodies),
            space,
            _checks.text("network", network),
            _checks.text("reset", reset),
            _checks.count("seed", seed, optional=False),
            _checks.count("max_steps", max_steps, least=1),
            resolve(options),
            _checks.count("threads", threads, least=1),
        )

    @property
    def n_params(self) -> int:
        """Parameters of one controller."""
        return self._native.n_params

    @property
    def n_bodies(self) -> int:
        """How many bodies."""
        return self._native.n_bodies

    @property
    def env_steps(self) -> int:
        """Environment steps run so far."""
        return self._native.env_steps

    @property
    def unstable_episodes(self) -> int:
        """Episodes cut short by an unstable simulation so far (each scored −inf)."""
        return self._native.unstable_episodes

    def __call__(self, params: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The rewards of ``params`` (one vector: ``(n_bodies,)``; ``(popsize, n_params)``:
        ``(popsize, n_bodies)``). Ctrl-C stops it within a few hundredths of a second after
        the episodes under way (``KeyboardInterrupt``; no score is returned)."""
        p = _checks.params(params)
        single = p.ndim == 1
        out = self._native(p.reshape(1, -1) if single else p)
        return out[0] if single else out

    def time_episodes(self, params: npt.ArrayLike, repeats: int = 1) -> List[float]:
        """Run the episodes that ``self(params)`` runs, ``repeats`` times, and return the
        seconds each run took inside the native code alone (what a call costs beyond the
        simulation: ``benches/bench_python.py`` measures it)."""
        p = _checks.params(params)
        n = _checks.count("repeats", repeats, least=1, optional=False)
        return self._native.time_episodes(p.reshape(1, -1) if p.ndim == 1 else p, n)


def evaluate(
    params: npt.ArrayLike,
    task: str,
    bodies: Sequence[Body],
    *,
    network: str = "reference",
    space: str = "paper",
    reset: str = "reference",
    seed: int = 0,
    max_steps: Optional[int] = None,
    options: Options = "paper",
    threads: Optional[int] = None,
) -> npt.NDArray[np.float64]:
    """Rewards of every row of ``params`` on every body: ``(popsize, n_bodies)``. Keyword
    arguments as :class:`Evaluator` (make one Evaluator and call it repeatedly in a loop, so
    the bodies are compiled once)."""
    evaluator = Evaluator(
        task,
        bodies,
        network=network,
        space=space,
        reset=reset,
        seed=seed,
        max_steps=max_steps,
        options=options,
        threads=threads,
    )
    return evaluator(params)
