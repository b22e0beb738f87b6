"""Gymnasium envs of the generalist tasks for any body, stepped by the native simulators."""
from __future__ import annotations

from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union, cast

import gymnasium
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from . import _checks, _draws, _native
from ._options import Options, is_gymnasium, resolve
from .errors import ArgumentError, ArgumentTypeError, ClosedError, ResetNeededError

#: Gymnasium's CartPole-v1 warning for a step after its episode terminated, word for word.
STEP_AFTER_TERMINATED = (
    "You are calling 'step()' even though this environment has already returned terminated = True. "
    "You should always call 'reset()' once you receive 'terminated = True' -- any further steps are undefined behavior."
)

#: The facts of every task, from the registry (name, title, Gymnasium id and step limit,
#: body spaces with their parameters, network, episode length, threshold, xNES σ₀, simulator).
TASKS: Dict[str, Dict[str, Any]] = {t["name"]: t for t in _native.tasks()}

#: The Gymnasium id of each task: ``generalist/<Gymnasium's name>-v0``.
ENV_IDS: Dict[str, str] = {name: f"generalist/{t['gym_id'].split('-v')[0]}-v0" for name, t in TASKS.items()}

RESETS = ("gymnasium", "reference")

#: The render modes of the envs (single and vector).
RENDER_MODES = ("rgb_array",)

#: The warning of a ``render()`` without a render mode (the env then gives None).
NO_RENDER_MODE = "render() called without render_mode: make the env with render_mode='rgb_array'"

#: A body: its values in the space's order (a sequence or 1-D array), or a dict keyed by the
#: space's column names; None for the task's default body.
Body = Union[Sequence[float], npt.NDArray[Any], Mapping[str, float], None]

#: An observation (float64, or float32 where Gymnasium's env gives float32).
Obs = npt.NDArray[Any]


def task_info(task: str) -> Dict[str, Any]:
    """The registry's facts of ``task``, by name or alias (``generalist.ArgumentError``, a
    ``ValueError``, for an unknown one; ``ArgumentTypeError`` for a task that is no name)."""
    # An untyped caller may give anything: checked, not trusted.
    key = task.lower() if isinstance(task, str) else None  # pyright: ignore[reportUnnecessaryIsInstance]
    for name, t in TASKS.items():
        if key == name or key in t["aliases"]:
            return t
    if not isinstance(task, str):  # pyright: ignore[reportUnnecessaryIsInstance]
        raise ArgumentTypeError(f"task is {task!r}: give a task's name, one of {', '.join(TASKS)}")
    raise ArgumentError(f"unknown task {task!r}: give one of {', '.join(TASKS)}")


def gym_spaces(d: Dict[str, Any]) -> Tuple[spaces.Box, spaces.Space[Any], Optional[npt.NDArray[np.float64]]]:
    """The observation and action spaces of the native env's ``spaces()``, and the native
    action of each discrete action (None for a continuous task)."""
    dtype: Any = np.float32 if d["obs_float32"] else np.float64
    high: Any = np.asarray(d["obs_high"], dtype=np.float64).astype(dtype)
    low: Any = np.asarray(d["obs_low"], dtype=np.float64).astype(dtype)
    obs = spaces.Box(low, high, dtype=dtype)
    a = d["action"]
    if a["kind"] == "discrete":
        values = np.asarray(a["values"], dtype=np.float64)
        return obs, spaces.Discrete(len(values)), values
    low = np.asarray(a["low"], dtype=np.float32)
    hi = np.asarray(a["high"], dtype=np.float32)
    return obs, spaces.Box(low, hi, dtype=np.float32), None


class GeneralistEnv(gymnasium.Env[Obs, Any]):
    """A generalist task on one body, as a Gymnasium env.

    Args:
        task: a task's name or alias (``generalist.tasks()`` lists the names).
        body: the body's parameters in ``space`` (``generalist.spaces(task)`` lists them): a
            tuple, list or 1-D array in the space's order, or a dict keyed by the space's
            column names (``{"upper_leg_m": 0.3, "lower_leg_m": 0.6}``); ``None`` is the
            task's default body.
        space: the body space, ``paper`` (the paper's two parameters) or a per-limb space.
        options: ``"gymnasium"`` (default: Gymnasium's own env, e.g. Ant-v4 with its healthy
            reward), ``"paper"`` (the authors' variant that evolution runs), a run directory
            (that run's options), or a dict of task options.
        reset: ``"gymnasium"`` (default: each ``reset(seed=)`` draws the start from the env's
            ``np_random`` exactly as Gymnasium does, so seeds give Gymnasium's starts) or
            ``"reference"`` (every episode from the seed-0 start, as the authors evaluate).
        render_mode: ``None`` or ``"rgb_array"``.
        render_size: ``(width, height)`` of ``render()``'s pictures.

    ``body`` can be set (``env.body = (0.3, 0.6)``, or a vector env's ``set_attr("body",
    ...)``): the env is made anew for it and must be reset before it steps. The env pickles
    and deep-copies (see :meth:`__getstate__`).
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}

    def __init__(
        self,
        task: str,
        body: Body = None,
        space: str = "paper",
        options: Options = "gymnasium",
        reset: str = "gymnasium",
        render_mode: Optional[str] = None,
        render_size: Tuple[int, int] = (600, 400),
    ) -> None:
        if reset not in RESETS:
            raise ArgumentError(f"reset is {reset!r}: give one of {', '.join(RESETS)}")
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ArgumentError(f"render_mode is {render_mode!r}: give None or 'rgb_array'")
        info = task_info(task)
        if body is None:
            if space != "paper":
                raise ArgumentError(f"give the body of space {space!r}: the default body is the paper space's")
            body = info["default_body"]
        #: What makes the native env (a pickled env is made again from it, and a new body).
        self._args: Dict[str, Any] = dict(
            task=info["name"],
            space=space,
            options=resolve(options),
            render_size=tuple(render_size) if render_mode is not None else None,
        )
        self._native = self._make(_checks.body(info, space, body))
        self.task = info["name"]
        self.info = info
        self.render_mode = render_mode
        self._reset_mode = reset
        self._draws = _draws.groups(self._native.start_draws())
        self._native_draws = self._native.native_draws
        self.observation_space, self.action_space, self._discrete = gym_spaces(self._native.spaces())
        # The native action of each discrete action, made once (a step only picks one).
        d = self._discrete
        self._discrete_rows = None if d is None else [d[k : k + 1] for k in range(len(d))]
        self._obs_dtype = self.observation_space.dtype
        self.metadata = dict(self.metadata, render_fps=int(round(1.0 / self._native.dt)))
        self.gymnasium_variant = is_gymnasium(options)
        # Gymnasium's CartPole-v1 bookkeeping of steps after termination (None: not terminated).
        self._steps_beyond_terminated: Optional[int] = None
        self._closed = False
        # A new body: the env must be reset before it steps.
        self._needs_reset = False

    def _make(self, body: Sequence[float]) -> _native.Env:
        a = self._args
        return _native.Env(a["task"], body, a["space"], a["options"], a["render_size"])

    def __getstate__(self) -> Dict[str, Any]:
        """What a pickle or deep copy carries: the task, body, space, options, reset and render
        modes, ``np_random`` and the episode under way, as its start draws and its actions
        since. Unpickling makes the native env again and replays the episode, so the copy is
        where the original is — mid-episode too — and the next reset/step sequence gives what
        the original's gives; one that does not come back to the saved observation raises
        ``generalist.SimulationError``, never a different env. The renderer is made anew at
        the next ``render()``. A BipedalWalker env is copied only
        in its first episode since it was made (``SimulationError`` after its second reset):
        its Box2D world lives on from episode to episode as Gymnasium's does, keeping state of
        the earlier episodes that no replay of the last one makes again."""
        state = {k: v for k, v in self.__dict__.items() if k != "_native"}
        state["_body"] = self._native.body
        state["_snapshot"] = self._native.snapshot()
        return state

    def __setstate__(self, state: Dict[str, Any]) -> None:
        body, snapshot = state.pop("_body"), state.pop("_snapshot")
        self.__dict__.update(state)
        self._native = self._make(body)
        self._native.restore(*snapshot)

    @property
    def body(self) -> Tuple[float, ...]:
        """The body's parameters; setting it makes the env anew for the new body (checked as
        ``make`` checks one), to be reset before it steps."""
        return tuple(self._native.body)

    @body.setter
    def body(self, value: Body) -> None:
        self._check_open()
        self._native = self._make(_checks.body(self.info, self.space, value))
        self._needs_reset = True

    @property
    def space(self) -> str:
        """The body space's name."""
        return self._native.space

    @property
    def dt(self) -> float:
        """Simulated seconds per step."""
        return self._native.dt

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None) -> Tuple[Obs, Dict[str, Any]]:
        """Start an episode; ``seed`` seeds ``np_random`` as in every Gymnasium env."""
        self._check_open()
        super().reset(seed=seed)
        self._steps_beyond_terminated = None
        self._needs_reset = False
        if self._reset_mode == "reference":
            obs = self._native.reset("reference")
        else:
            state = _draws.bit_state(self.np_random) if self._native_draws else None
            if state is None:
                obs = self._native.reset_from(_draws.draw(self.np_random, self._draws))
            else:
                obs, state = self._native.reset_drawn(state)
                _draws.set_bit_state(self.np_random, state)
        return obs.astype(self._obs_dtype, copy=False), {}

    def output_to_action(self, output: npt.ArrayLike) -> Union[int, npt.NDArray[np.float64]]:
        """The env action for a controller output (a discrete task: the action whose force has
        the output's sign)."""
        if self._discrete is None:
            return np.asarray(output, dtype=np.float64)
        return int(np.asarray(output).reshape(-1)[0] > 0)

    def _native_action(self, action: Any) -> npt.NDArray[np.float64]:
        a: Any = _checks.action(self.action_space, action)
        rows = self._discrete_rows
        return cast("npt.NDArray[np.float64]", a) if rows is None else rows[a]

    def _check_open(self) -> None:
        if self._closed:
            raise ClosedError(f"this {self.task} env is closed: make a new one")

    def step(self, action: Any) -> Tuple[Obs, float, bool, bool, Dict[str, Any]]:
        """One step: ``(obs, reward, terminated, truncated, info)``; an unstable simulation
        ends the episode with ``info["unstable"] = True``. A step after the episode
        terminated warns, as Gymnasium's CartPole-v1 does (and CartPole's reward is then 0.0,
        as there)."""
        self._check_open()
        if self._needs_reset:
            raise ResetNeededError(f"this {self.task} env has a new body: reset it before it steps")
        # The native step returns a Python float and bool already.
        obs, reward, terminated, unstable = self._native.step(self._native_action(action))
        terminated = terminated or unstable
        if terminated:
            # CartPole-v1's rule: the terminating step keeps its reward; each later step that is
            # still terminated warns (the first of them) and, on CartPole, earns 0.
            if self._steps_beyond_terminated is None:
                self._steps_beyond_terminated = 0
            else:
                if self._steps_beyond_terminated == 0:
                    gymnasium.logger.warn(STEP_AFTER_TERMINATED)
                self._steps_beyond_terminated += 1
                if self.task == "cartpole":
                    reward = 0.0
        info: Dict[str, Any] = {"unstable": True} if unstable else {}
        return obs.astype(self._obs_dtype, copy=False), reward, terminated, False, info

    def close(self) -> None:
        """Close the env: any later ``step`` or ``reset`` raises ``generalist.ClosedError``."""
        self._closed = True
        super().close()

    def render(self) -> Optional[npt.NDArray[np.uint8]]:
        """The current state as an ``(h, w, 3)`` uint8 picture (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            gymnasium.logger.warn(NO_RENDER_MODE)
            return None
        return self._native.render()

    def pose(self) -> Dict[str, float]:
        """The body's absolute pose now (e.g. the torso's position)."""
        return dict(zip(self._native.pose_columns, self._native.pose()))


def _default_steps(task: str, options: Options) -> int:
    info = task_info(task)
    return int(info["max_episode_steps"] if is_gymnasium(options) else info["max_steps"])


def make(
    task: str,
    body: Body = None,
    *,
    space: str = "paper",
    options: Options = "gymnasium",
    reset: str = "gymnasium",
    render_mode: Optional[str] = None,
    render_size: Tuple[int, int] = (600, 400),
    max_episode_steps: Optional[int] = None,
) -> gymnasium.Env:
    """A Gymnasium env of ``task`` on ``body`` (see :class:`GeneralistEnv`), made through
    ``gymnasium.make`` with its usual wrappers. The step limit is Gymnasium's for the
    ``gymnasium`` options (500 for CartPole, 1600 BipedalWalker, 1000 the MuJoCo tasks) and the
    paper's episode length (``n_step + 1``) otherwise.
    """
    info = task_info(task)
    _checks.count("max_episode_steps", max_episode_steps, least=1)
    steps = max_episode_steps if max_episode_steps is not None else _default_steps(info["name"], options)
    return gymnasium.make(
        ENV_IDS[info["name"]],
        body=body,
        space=space,
        options=options,
        reset=reset,
        render_mode=render_mode,
        render_size=render_size,
        max_episode_steps=steps,
    )


def register_all() -> None:
    """Register ``generalist/<Task>-v0`` for every task (done on ``import generalist``)."""
    for name, env_id in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="generalist.envs:GeneralistEnv",
            vector_entry_point="generalist.vector:vector_entry_point",
            kwargs={"task": name},
            max_episode_steps=TASKS[name]["max_episode_steps"],
        )
