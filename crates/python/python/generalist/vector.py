"""Many bodies at once: a Gymnasium vector env stepped in native threads."""
from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence, Union

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _checks, _draws, _native
from ._options import Options, is_gymnasium, to_json
from .envs import Body, _default_steps, _gym_spaces, task_info
from .errors import ArgumentError, ClosedError


class GeneralistVectorEnv(VectorEnv):
    """One env per body of ``bodies``, all of ``task``, stepped together by native threads with
    the GIL released: observations, actions and rewards are numpy arrays of all envs, and no
    Python object is made per env per step.

    Sub-env ``i`` is seeded with ``seed + i`` as Gymnasium's vector envs do, and resets itself
    the step after its episode ends (``AutoresetMode.NEXT_STEP``: that step returns its first
    observation, reward 0, and neither flag). Arguments as :class:`generalist.envs.GeneralistEnv`;
    ``threads`` native threads step the envs (None: one per core, 1: none).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        task: str,
        bodies: Sequence[Body],
        *,
        space: str = "paper",
        options: Options = "gymnasium",
        reset: str = "gymnasium",
        max_episode_steps: Optional[int] = None,
        threads: Optional[int] = None,
    ):
        info = task_info(task)
        if reset not in ("gymnasium", "reference"):
            raise ArgumentError(f"reset is {reset!r}: give gymnasium or reference")
        _checks.count("max_episode_steps", max_episode_steps, least=1)
        _checks.count("threads", threads, least=1)
        self.max_episode_steps = (
            max_episode_steps if max_episode_steps is not None else _default_steps(info["name"], options)
        )
        self._native = _native.VecEnv(
            task,
            _checks.bodies(info, space, bodies),
            space,
            to_json(options),
            threads,
            self.max_episode_steps,
            reset,
        )
        self.task = info["name"]
        self.num_envs = self._native.num_envs
        self.single_observation_space, self.single_action_space, self._discrete = _gym_spaces(
            self._native.spaces()
        )
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._obs_dtype = self.single_observation_space.dtype
        self._draws = _draws.groups(self._native.start_draws())
        self._seed([None] * self.num_envs)
        self.gymnasium_variant = is_gymnasium(options)

    @property
    def bodies(self) -> List[List[float]]:
        """The body of each env."""
        return self._native.bodies

    def _seed(self, seeds: Sequence[Optional[int]]) -> None:
        # Each env's np_random, made as Gymnasium makes it; where the native module can draw
        # the task's starts, it takes the generators' states and the Python ones are dropped.
        rngs = [seeding.np_random(s)[0] for s in seeds]
        states = [_draws.bit_state(r) for r in rngs]
        self._native.seed(states)
        self._rngs = [r if g is None else None for r, g in zip(rngs, self._native.generators())]

    def _python_draws(self, envs) -> List:
        """Numpy's start draws for the envs the native module cannot draw for (never under the
        reference start, whose envs all hold their generators natively)."""
        return [(int(i), _draws.draw(self._rngs[i], self._draws)) for i in envs]

    def reset(self, *, seed: Union[int, Sequence[Optional[int]], None] = None, options: Optional[dict] = None):
        """Reset every env; an int ``seed`` seeds env ``i`` with ``seed + i``."""
        self._check_open()
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed)
            if len(seeds) != self.num_envs:
                raise ArgumentError(f"{len(seeds)} seeds for {self.num_envs} envs")
            self._seed(seeds)
        missing = [i for i, r in enumerate(self._rngs) if r is not None]
        obs = self._native.reset_all(self._python_draws(missing) or None)
        return obs.astype(self._obs_dtype, copy=False), {}

    def _native_actions(self, actions) -> np.ndarray:
        a = _checks.actions(self.single_action_space, self.num_envs, actions)
        if self._discrete is not None:
            return np.ascontiguousarray(self._discrete[a].reshape(self.num_envs, 1))
        return a

    def _check_open(self) -> None:
        if self.closed:
            raise ClosedError(f"this vector env of {self.num_envs} {self.task} envs is closed: make a new one")

    def step(self, actions):
        """Step every env: ``(obs, rewards, terminations, truncations, infos)``. An env whose
        episode ended in the last step starts a new one instead, in the native threads beside
        the others' steps (its start drawn there too, where the task allows). ``actions`` has
        exactly the shape of ``action_space`` (``(num_envs,)`` integers for CartPole)."""
        self._check_open()
        native = self._native_actions(actions)
        pending = self._native.pending()
        draws = self._python_draws(pending) if pending else None
        obs, rewards, terminated, truncated, unstable = self._native.step(native, draws)
        infos: Dict[str, Any] = {}
        if unstable.any():
            infos["unstable"] = unstable
            infos["_unstable"] = unstable
        return obs.astype(self._obs_dtype, copy=False), rewards, terminated, truncated, infos

    def output_to_action(self, outputs: np.ndarray) -> np.ndarray:
        """Env actions for a batch of controller outputs (discrete tasks: by sign)."""
        if self._discrete is None:
            return np.asarray(outputs, dtype=np.float64)
        return (np.asarray(outputs).reshape(self.num_envs, -1)[:, 0] > 0).astype(np.int64)


def make_vec(
    task: str,
    bodies: Sequence[Body],
    **kwargs: Any,
) -> GeneralistVectorEnv:
    """A :class:`GeneralistVectorEnv` of ``task`` over ``bodies`` (one env each)."""
    return GeneralistVectorEnv(task, bodies, **kwargs)


__all__ = ["GeneralistVectorEnv", "make_vec"]
