"""Type stubs of the native module (use the ``generalist`` package, not this module)."""
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "__version__",
    "Env",
    "VecEnv",
    "Evaluator",
    "Controller",
    "tasks",
    "allocations",
    "task_options",
    "check_options",
    "evolve",
    "evaluate_run",
    "check_run",
    "rollout",
    "run_options",
    "study_plan",
    "study_run",
    "study_status",
    "study_report",
]

__version__: str

#: A numpy PCG64 state: (state, inc, has_uint32, uinteger).
_BitState = Tuple[int, int, bool, int]

def tasks() -> List[Dict[str, Any]]: ...
def allocations() -> int: ...
#: Every task's options, keyed by task (``{"ant": {"healthy_reward": 1.0, ...}, ...}``).
_TaskOptions = Dict[str, Dict[str, Any]]

def task_options(preset: str) -> _TaskOptions: ...
def check_options(options: Dict[str, Any]) -> _TaskOptions: ...
def run_options(path: str) -> _TaskOptions: ...
def check_run(run: str) -> None: ...
def study_plan(
    out: str, task: str, plan: Dict[str, Any], extra: Dict[str, Any], dry_run: bool = False
) -> Dict[str, Any]: ...
def study_run(
    dir: str,
    index: Optional[int] = None,
    shard: Optional[str] = None,
    parallel: Optional[int] = None,
    threads: Optional[int] = None,
    checkpoint_secs: float = 30.0,
) -> List[Dict[str, Any]]: ...
def study_status(dir: str, parallel: int = 1) -> Dict[str, Any]: ...
def study_report(dir: str, out: Optional[str] = None) -> str: ...
def evolve(
    out: str,
    options: Dict[str, Any],
    resume: bool = False,
    progress: Optional[Callable[[Dict[str, Any]], None]] = None,
    checkpoint_secs: float = 30.0,
    stop_after: Optional[int] = None,
    threads: Optional[int] = None,
) -> Dict[str, Any]: ...
def evaluate_run(
    run: str,
    sets: List[str],
    bodies: Any = None,
    space: Optional[str] = None,
    name: Optional[str] = None,
    threads: Optional[int] = None,
    force: bool = False,
) -> List[Dict[str, Any]]: ...
def rollout(
    task: str,
    body: Sequence[float],
    params: Sequence[float],
    space: str = "paper",
    network: str = "reference",
    options: Optional[Dict[str, Any]] = None,
    reset: str = "reference",
    max_steps: Optional[int] = None,
) -> Tuple[float, int, bool, bool, str]: ...

@final
class Env:
    task: str
    body: List[float]
    space: str
    obs_dim: int
    act_dim: int
    dt: float
    pose_columns: List[str]
    def __new__(
        cls,
        task: str,
        body: Sequence[float],
        space: str = "paper",
        options: Optional[Dict[str, Any]] = None,
        render_size: Optional[Tuple[int, int]] = None,
    ) -> "Env": ...
    def spaces(self) -> Dict[str, Any]: ...
    def start_draws(self) -> str: ...
    native_draws: bool
    def reset_from(self, draws: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def reset_drawn(self, generator: _BitState) -> Tuple[npt.NDArray[np.float64], _BitState]: ...
    def reset(self, mode: str) -> npt.NDArray[np.float64]: ...
    def step(self, action: npt.NDArray[np.float64]) -> Tuple[npt.NDArray[np.float64], float, bool, bool]: ...
    def pose(self) -> List[float]: ...
    def render(self) -> npt.NDArray[np.uint8]: ...
    def snapshot(self) -> Tuple[Optional[str], List[float], List[float], List[float]]: ...
    def restore(
        self, start: Optional[str], draws: Sequence[float], actions: Sequence[float], obs: Sequence[float]
    ) -> None: ...

#: One env of a VecEnv's snapshot: (started, needs_reset, draws, actions, generator, obs).
_SlotState = Tuple[bool, bool, List[float], List[float], Optional[_BitState], List[float]]

@final
class VecEnv:
    num_envs: int
    obs_dim: int
    act_dim: int
    bodies: List[List[float]]
    native_draws: bool
    def __new__(
        cls,
        task: str,
        bodies: Sequence[Sequence[float]],
        space: str = "paper",
        options: Optional[Dict[str, Any]] = None,
        threads: Optional[int] = None,
        max_episode_steps: int = 1000,
        reset: str = "gymnasium",
        autoreset: str = "NextStep",
        render_size: Optional[Tuple[int, int]] = None,
    ) -> "VecEnv": ...
    dt: float
    pose_columns: List[str]
    def set_bodies(self, which: Sequence[int], rows: Sequence[Sequence[float]]) -> None: ...
    def spaces(self) -> Dict[str, Any]: ...
    def start_draws(self) -> str: ...
    def seed(self, generators: Sequence[Optional[_BitState]]) -> None: ...
    def generators(self) -> List[Optional[_BitState]]: ...
    def pending(self) -> List[int]: ...
    def reset(
        self,
        draws: Optional[Sequence[Tuple[int, npt.NDArray[np.float64]]]] = None,
        mask: Optional[Sequence[bool]] = None,
    ) -> npt.NDArray[np.float64]: ...
    def start_pending(self, draws: Sequence[Tuple[int, npt.NDArray[np.float64]]]) -> npt.NDArray[np.float64]: ...
    def final_observations(self) -> npt.NDArray[np.float64]: ...
    def step(
        self,
        actions: npt.NDArray[np.float64],
        draws: Optional[Sequence[Tuple[int, npt.NDArray[np.float64]]]] = None,
    ) -> Tuple[
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
    ]: ...
    def render(self, i: int) -> npt.NDArray[np.uint8]: ...
    def pose(self, i: int) -> List[float]: ...
    def snapshot(self) -> List[_SlotState]: ...
    def restore(self, states: Sequence[_SlotState]) -> None: ...

@final
class Evaluator:
    n_params: int
    n_bodies: int
    env_steps: int
    unstable_episodes: int
    def __new__(
        cls,
        task: str,
        bodies: Sequence[Sequence[float]],
        space: str = "paper",
        network: str = "reference",
        reset: str = "reference",
        seed: int = 0,
        max_steps: Optional[int] = None,
        options: Optional[Dict[str, Any]] = None,
        threads: Optional[int] = None,
    ) -> "Evaluator": ...
    def __call__(self, params: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def time_episodes(self, params: npt.NDArray[np.float64], repeats: int = 1) -> List[float]: ...

@final
class Controller:
    task: str
    cluster: Optional[int]
    params: npt.NDArray[np.float64]
    network: Dict[str, Any]
    @staticmethod
    def load(path: str) -> "Controller": ...
    @staticmethod
    def from_params(task: str, params: npt.NDArray[np.float64], network: str = "reference") -> "Controller": ...
    def act(self, obs: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def save(self, path: str) -> None: ...
