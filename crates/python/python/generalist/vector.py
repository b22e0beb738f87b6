"""Many bodies at once: a Gymnasium vector env stepped in native threads."""
# The attribute table below (ENV_ATTRIBUTES) reads the vector env's native half for each env,
# as the class's own methods do.
# pyright: reportPrivateUsage=false
from __future__ import annotations

from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union, cast

import gymnasium
import numpy as np
import numpy.typing as npt
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _checks, _draws, _native
from ._options import Options, is_gymnasium, resolve
from .envs import NO_RENDER_MODE, RENDER_MODES, Body, _default_steps, gym_spaces, task_info
from .errors import ArgumentError, ArgumentTypeError, ClosedError, EnvAttributeError


def _autoreset(mode: Union[AutoresetMode, str]) -> AutoresetMode:
    """``mode`` as an ``AutoresetMode`` (the enum or its value, ``"NextStep"``, …)."""
    try:
        return mode if isinstance(mode, AutoresetMode) else AutoresetMode(mode)
    except ValueError:
        raise ArgumentError(
            f"autoreset_mode is {mode!r}: give a gymnasium.vector.AutoresetMode "
            f"({', '.join(m.value for m in AutoresetMode)})"
        ) from None


class GeneralistVectorEnv(VectorEnv[npt.NDArray[Any], npt.NDArray[Any], npt.NDArray[Any]]):
    """One env per body of ``bodies``, all of ``task``, stepped together by native threads with
    the GIL released: observations, actions and rewards are numpy arrays of all envs, and no
    Python object is made per env per step.

    Sub-env ``i`` is seeded with ``seed + i`` as Gymnasium's vector envs do. ``autoreset_mode``
    is Gymnasium's (``metadata["autoreset_mode"]``): ``NEXT_STEP`` (the default: an env resets
    itself the step after its episode ends, that step returning its first observation, reward 0
    and neither flag), ``SAME_STEP`` (the step that ends an episode starts the next and returns
    its first observation, the last one in ``infos["final_obs"]``) or ``DISABLED`` (an ended
    env must be reset with ``reset(options={"reset_mask": mask})`` before it steps again).
    Each behaves step for step as Gymnasium's ``SyncVectorEnv`` over the single envs.
    Arguments as :class:`generalist.envs.GeneralistEnv`; ``threads`` native threads step the
    envs (None: one per core, 1: none).

    ``get_attr``/``call``/``set_attr`` reach each env's attributes as they would on the single
    envs (:data:`ENV_ATTRIBUTES`; only ``body`` can be set). The env pickles and deep-copies
    (see :meth:`__getstate__`).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": list(RENDER_MODES)}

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
        autoreset_mode: Union[AutoresetMode, str] = AutoresetMode.NEXT_STEP,
        render_mode: Optional[str] = None,
        render_size: Tuple[int, int] = (600, 400),
    ) -> None:
        info = task_info(task)
        if reset not in ("gymnasium", "reference"):
            raise ArgumentError(f"reset is {reset!r}: give gymnasium or reference")
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ArgumentError(f"render_mode is {render_mode!r}: give None or 'rgb_array'")
        _checks.count("max_episode_steps", max_episode_steps, least=1)
        _checks.count("threads", threads, least=1)
        steps = max_episode_steps if max_episode_steps is not None else _default_steps(info["name"], options)
        #: What makes the native env (a pickled env is made again from it).
        self._args: Dict[str, Any] = dict(
            task=info["name"],
            bodies=_checks.bodies(info, space, bodies),
            space=space,
            options=resolve(options),
            threads=threads,
            max_episode_steps=steps,
            reset=reset,
            autoreset=_autoreset(autoreset_mode).value,
            render_size=tuple(render_size) if render_mode is not None else None,
        )
        self.render_mode = render_mode
        self.gymnasium_variant = is_gymnasium(options)
        self._make()
        self._rngs: List[Optional[np.random.Generator]] = [None] * self.num_envs
        self._seed({i: None for i in range(self.num_envs)})

    def _make(self) -> None:
        """Make the native env from ``self._args``, and what follows from it."""
        a = self._args
        self._native = _native.VecEnv(
            a["task"],
            a["bodies"],
            a["space"],
            a["options"],
            a["threads"],
            a["max_episode_steps"],
            a["reset"],
            a["autoreset"],
            a["render_size"],
        )
        self.task = a["task"]
        self.max_episode_steps = a["max_episode_steps"]
        self.autoreset_mode = AutoresetMode(a["autoreset"])
        self.num_envs = self._native.num_envs
        self.single_observation_space, self.single_action_space, self._discrete = gym_spaces(
            self._native.spaces()
        )
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._obs_dtype = self.single_observation_space.dtype
        self._draws = _draws.groups(self._native.start_draws())
        # As SyncVectorEnv's: the single envs' metadata and the autoreset mode.
        self._single_metadata = {
            "render_modes": list(RENDER_MODES),
            "render_fps": int(round(1.0 / self._native.dt)),
        }
        self.metadata = dict(self._single_metadata, autoreset_mode=self.autoreset_mode)

    # -- pickling --------------------------------------------------------------------------

    def __getstate__(self) -> Dict[str, Any]:
        """What a pickle or deep copy carries: the task, bodies (as they are now), space,
        options, step limit, threads, autoreset and render modes, every env's generator, and
        every env's episode under way as its start draws and its actions since. Unpickling
        makes the native envs again and replays each episode (in the worker threads), so every
        env is where it was — its step count, observation and simulator state — and the next
        reset/step sequence gives what the original's gives; an env that does not come back to
        its saved observation raises ``generalist.SimulationError``, never a different env.
        The renderer is made anew at the next ``render()``. A BipedalWalker env is copied only
        in its first episode since it was made (``SimulationError`` after its second reset):
        its Box2D world lives on from episode to episode as Gymnasium's does, keeping state of
        the earlier episodes that no replay of the last one makes again."""
        state = {k: v for k, v in self.__dict__.items() if k != "_native"}
        state["_args"] = dict(self._args, bodies=self._native.bodies)
        state["_snapshot"] = self._native.snapshot()
        return state

    def __setstate__(self, state: Dict[str, Any]) -> None:
        snapshot = state.pop("_snapshot")
        self.__dict__.update(state)
        self._make()
        self._native.restore(snapshot)

    # -- the envs --------------------------------------------------------------------------

    @property
    def bodies(self) -> List[List[float]]:
        """The body of each env."""
        return self._native.bodies

    def _seed(self, seeds: Dict[int, Optional[int]]) -> None:
        """Give the envs ``seeds`` names a new ``np_random`` each, made as Gymnasium makes it
        (None: from fresh entropy); the others keep theirs. Where the native module can draw
        the task's starts, it takes the generators' states and the Python ones are dropped."""
        states = self._native.generators()
        for i, s in seeds.items():
            rng = seeding.np_random(s)[0]
            states[i] = _draws.bit_state(rng)
            self._rngs[i] = rng
        self._native.seed(states)
        self._rngs = [None if g is not None else r for r, g in zip(self._rngs, self._native.generators())]

    def _python_draws(self, envs: Sequence[int]) -> List[Tuple[int, np.ndarray]]:
        """Numpy's start draws for the envs the native module cannot draw for (never under the
        reference start, whose envs all hold their generators natively)."""
        out = []
        for i in envs:
            rng = self._rngs[i]
            assert rng is not None, f"env {i} has no generator"
            out.append((int(i), _draws.draw(rng, self._draws)))
        return out

    def reset(
        self,
        *,
        seed: Union[int, Sequence[Optional[int]], None] = None,
        options: Optional[Dict[str, Any]] = None,
    ) -> Tuple[np.ndarray, Dict[str, Any]]:
        """Reset every env, or those of ``options={"reset_mask": mask}`` (a ``(num_envs,)``
        numpy bool array; the others go on as they were, their observations returned as they
        last were): an int ``seed`` seeds env ``i`` with ``seed + i``, a list seeds each env
        (None: it keeps its generator). No other option is taken."""
        self._check_open()
        mask = _checks.reset_mask(options, self.num_envs)
        n = self.num_envs
        given: object = seed
        if given is None:
            seeds: List[Optional[int]] = [None] * n
        elif isinstance(given, int) and not isinstance(given, bool):
            seeds = [given + i for i in range(n)]
        elif isinstance(given, (str, bytes)) or not hasattr(given, "__len__"):
            raise ArgumentTypeError(f"seed is {seed!r}: give None, an int or one seed per env")
        else:
            seeds = list(cast("Sequence[Optional[int]]", given))
            if len(seeds) != n:
                raise ArgumentError(f"{len(seeds)} seeds for {n} envs")
        which = range(n) if mask is None else [int(i) for i in np.flatnonzero(mask)]
        self._seed({i: seeds[i] for i in which if seeds[i] is not None})
        need = [i for i in which if self._rngs[i] is not None]
        obs = self._native.reset(self._python_draws(need) or None, None if mask is None else mask.tolist())
        return obs.astype(self._obs_dtype, copy=False), {}

    def _native_actions(self, actions: Any) -> np.ndarray:
        a = _checks.actions(self.single_action_space, self.num_envs, actions)
        if self._discrete is not None:
            return np.ascontiguousarray(self._discrete[a].reshape(self.num_envs, 1))
        return a

    def _check_open(self) -> None:
        if self.closed:
            raise ClosedError(f"this vector env of {self.num_envs} {self.task} envs is closed: make a new one")

    def step(self, actions: Any) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Dict[str, Any]]:
        """Step every env: ``(obs, rewards, terminations, truncations, infos)``. An env whose
        episode ended starts a new one as ``autoreset_mode`` says, in the native threads beside
        the others' steps (its start drawn there too, where the task allows). ``actions`` has
        exactly the shape of ``action_space`` (``(num_envs,)`` integers for CartPole). An env
        that must be reset first (never reset, a new body, or an ended episode with autoreset
        disabled) raises ``generalist.ResetNeededError``."""
        self._check_open()
        native = self._native_actions(actions)
        mode = self.autoreset_mode
        pending = self._native.pending() if mode == AutoresetMode.NEXT_STEP else None
        draws = self._python_draws(pending) if pending else None
        obs, rewards, terminated, truncated, unstable = self._native.step(native, draws)
        infos: Dict[str, Any] = {}
        if mode == AutoresetMode.SAME_STEP:
            ended = terminated | truncated
            if ended.any():
                owed = self._native.pending()
                if owed:
                    obs = self._native.start_pending(self._python_draws(owed))
                finals = self._native.final_observations().astype(self._obs_dtype, copy=False)
                for i in np.flatnonzero(ended):
                    last = {"unstable": True} if unstable[i] else {}
                    infos = self._add_info(infos, {"final_obs": finals[i].copy(), "final_info": last}, int(i))
        elif unstable.any():
            infos["unstable"] = unstable
            infos["_unstable"] = unstable.copy()
        return obs.astype(self._obs_dtype, copy=False), rewards, terminated, truncated, infos

    def output_to_action(self, outputs: np.ndarray) -> np.ndarray:
        """Env actions for a batch of controller outputs (discrete tasks: by sign)."""
        if self._discrete is None:
            return np.asarray(outputs, dtype=np.float64)
        return (np.asarray(outputs).reshape(self.num_envs, -1)[:, 0] > 0).astype(np.int64)

    def render(self) -> Optional[Tuple[Any, ...]]:
        """Every env's current state as a tuple of ``(h, w, 3)`` uint8 pictures, as
        Gymnasium's ``SyncVectorEnv`` returns its envs' frames (``render_mode="rgb_array"``;
        without a render mode, a tuple of None and a warning, as the single envs give)."""
        self._check_open()
        if self.render_mode is None:
            gymnasium.logger.warn(NO_RENDER_MODE)
            return tuple(None for _ in range(self.num_envs))
        return tuple(self._native.render(i) for i in range(self.num_envs))

    # -- call, get_attr, set_attr ------------------------------------------------------------

    def _env_attr(self, i: int, name: str) -> Any:
        get = ENV_ATTRIBUTES.get(name)
        if get is None:
            raise EnvAttributeError(
                f"the envs of a {self.task} vector env have no attribute {name!r}: "
                f"get_attr and call take {', '.join(sorted(ENV_ATTRIBUTES))}"
            )
        return get(self, i)

    def call(self, name: str, *args: Any, **kwargs: Any) -> Tuple[Any, ...]:
        """Each env's ``name`` called with ``args`` and ``kwargs`` (an attribute that is no
        method: its value), as ``SyncVectorEnv.call`` gives them: a tuple, one per env.
        ``generalist.EnvAttributeError`` (an ``AttributeError``) for a name the envs do not
        have (:data:`ENV_ATTRIBUTES` lists those they have)."""
        _checks.text("name", name)
        out = []
        for i in range(self.num_envs):
            v = self._env_attr(i, name)
            out.append(v(*args, **kwargs) if callable(v) else v)
        return tuple(out)

    def get_attr(self, name: str) -> Tuple[Any, ...]:
        """Each env's attribute ``name`` (as :meth:`call` without arguments)."""
        return self.call(name)

    def set_attr(self, name: str, values: Any) -> None:
        """Set each env's ``name``: ``values`` a list or tuple of one value per env, anything
        else the value of every env (Gymnasium's rule: so a body as a tuple is taken as one
        value per env; give ``[body] * num_envs`` or an array for the same body everywhere).
        Only ``body`` can be set: every new body is checked before any env changes, and each
        changed env must then be reset before it steps (``generalist.ResetNeededError``).
        Any other name raises ``generalist.EnvAttributeError``; a wrong number of values
        ``generalist.ArgumentError``; a body its space does not hold ``generalist.BodyError``."""
        _checks.text("name", name)
        if name not in SETTABLE:
            what = "cannot be set" if name in ENV_ATTRIBUTES else "is no attribute of these envs"
            raise EnvAttributeError(f"{name!r} {what}: set_attr sets only {', '.join(SETTABLE)}")
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ArgumentError(f"{len(values)} values for {self.num_envs} envs: give one per env, or one for all")
        info = task_info(self.task)
        space = self._args["space"]
        rows = [_checks.body(info, space, v, f"the body of env {i}") for i, v in enumerate(values)]
        self._native.set_bodies(list(range(self.num_envs)), rows)


def _pose(env: GeneralistVectorEnv, i: int) -> Callable[[], Dict[str, float]]:
    return lambda: dict(zip(env._native.pose_columns, env._native.pose(i)))


def _render(env: GeneralistVectorEnv, i: int) -> Callable[[], Any]:
    def render() -> Any:
        if env.render_mode is None:
            gymnasium.logger.warn(NO_RENDER_MODE)
            return None
        return env._native.render(i)

    return render


#: What ``get_attr`` and ``call`` reach in env ``i`` of a vector env: the single env's
#: attributes (``GeneralistEnv``'s) and its methods ``pose`` and ``render``.
ENV_ATTRIBUTES: Dict[str, Callable[[GeneralistVectorEnv, int], Any]] = {
    "task": lambda e, i: e.task,
    "body": lambda e, i: tuple(e._native.bodies[i]),
    "space": lambda e, i: e._args["space"],
    "dt": lambda e, i: e._native.dt,
    "render_mode": lambda e, i: e.render_mode,
    "metadata": lambda e, i: dict(e._single_metadata),
    "observation_space": lambda e, i: e.single_observation_space,
    "action_space": lambda e, i: e.single_action_space,
    "gymnasium_variant": lambda e, i: e.gymnasium_variant,
    "pose": _pose,
    "render": _render,
}

#: What ``set_attr`` sets.
SETTABLE = ("body",)


def make_vec(
    task: str,
    bodies: Sequence[Body],
    *,
    space: str = "paper",
    options: Options = "gymnasium",
    reset: str = "gymnasium",
    max_episode_steps: Optional[int] = None,
    threads: Optional[int] = None,
    autoreset_mode: Union[AutoresetMode, str] = AutoresetMode.NEXT_STEP,
    render_mode: Optional[str] = None,
    render_size: Tuple[int, int] = (600, 400),
) -> GeneralistVectorEnv:
    """A :class:`GeneralistVectorEnv` of ``task`` over ``bodies`` (one env each)."""
    return GeneralistVectorEnv(
        task,
        bodies,
        space=space,
        options=options,
        reset=reset,
        max_episode_steps=max_episode_steps,
        threads=threads,
        autoreset_mode=autoreset_mode,
        render_mode=render_mode,
        render_size=render_size,
    )


def vector_entry_point(
    num_envs: int = 1,
    *,
    task: str,
    body: Body = None,
    bodies: Optional[Sequence[Body]] = None,
    space: str = "paper",
    options: Options = "gymnasium",
    reset: str = "gymnasium",
    max_episode_steps: Optional[int] = None,
    threads: Optional[int] = None,
    autoreset_mode: Union[AutoresetMode, str] = AutoresetMode.NEXT_STEP,
    render_mode: Optional[str] = None,
    render_size: Tuple[int, int] = (600, 400),
) -> GeneralistVectorEnv:
    """Every id's ``vector_entry_point``: what ``gymnasium.make_vec("generalist/Ant-v0", 16)``
    makes (Gymnasium's default ``vectorization_mode`` when an id has one) — ``num_envs`` envs,
    all of ``body`` (None: the task's default body), or one per body of ``bodies``."""
    n = _checks.count("num_envs", num_envs, least=1, optional=False)
    if bodies is not None:
        if body is not None:
            raise ArgumentError("give body (one for every env) or bodies (one per env), not both")
        if len(bodies) != n:
            raise ArgumentError(f"{len(bodies)} bodies for num_envs={n}: give one per env")
        chosen: Sequence[Body] = bodies
    else:
        if body is None:
            if space != "paper":
                raise ArgumentError(f"give the body of space {space!r}: the default body is the paper space's")
            body = task_info(task)["default_body"]
        chosen = [body] * n
    return GeneralistVectorEnv(
        task,
        chosen,
        space=space,
        options=options,
        reset=reset,
        max_episode_steps=max_episode_steps,
        threads=threads,
        autoreset_mode=autoreset_mode,
        render_mode=render_mode,
        render_size=render_size,
    )


__all__ = ["ENV_ATTRIBUTES", "SETTABLE", "GeneralistVectorEnv", "make_vec", "vector_entry_point"]
