"""Runs and studies from Python: evolve, score, and read their tables as DataFrames."""
from __future__ import annotations

import importlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

from . import _checks, _native
from .envs import task_info

if TYPE_CHECKING:
    from typing_extensions import TypedDict, Unpack
else:
    from typing import TypedDict

PathLike = Union[str, "os.PathLike[str]"]

#: What ``evolve`` calls after every generation: a dict of ``total``, ``done``, ``unit``,
#: ``cluster``, ``best``.
Progress = Callable[[Dict[str, Any]], None]


class EvolveFlags(TypedDict, total=False):
    """The configuration flags ``evolve`` takes by keyword: ``generalist evolve --help``'s,
    with ``_`` for ``-`` and the same values (names as strings, numbers as numbers). Each is
    read and checked by the Rust configuration, as the command line's flags are."""

    schedule: str
    algo: str
    generations: int
    max_evaluations: int
    grid: str
    network: str
    reset: str
    threshold: float
    no_threshold_stop: bool
    stop_at_threshold: bool
    patience: int
    single_stagnation: str
    split: str
    refresh_after_split: bool
    replace: str
    branch_gate: str
    popsize: int
    stdev_init: float
    incremental_order: str
    walk_neighbourhood: str
    graph_neighbours: int
    nearest: str
    box2d: str
    lattice: str
    lattice_order: str
    sample: str


def _progress_bar(progress: Union[bool, Progress, None]) -> Tuple[Optional[Progress], Callable[[], None]]:
    """The callback for ``progress``: a tqdm bar (when tqdm is installed and ``progress`` is
    True), the caller's own callable, or nothing. Returns ``(callback, close)``."""
    if callable(progress):
        return progress, lambda: None
    if not progress:
        return None, lambda: None
    try:
        tqdm: Any = importlib.import_module("tqdm.auto").tqdm
    except ImportError:
        return None, lambda: None
    bar: Any = None

    def update(d: Dict[str, Any]) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=d["total"], unit=d["unit"], initial=0)
        bar.n = d["done"]
        bar.set_postfix(cluster=d["cluster"], best=f"{d['best']:.1f}", refresh=False)
        bar.refresh()

    def close() -> None:
        if bar is not None:
            bar.close()

    return update, close


def evolve(
    task: Optional[str] = None,
    *,
    out: PathLike,
    set_size: Optional[int] = None,
    seed: Optional[int] = None,
    resume: bool = False,
    bodies: Union[PathLike, Sequence[Sequence[float]], None] = None,
    space: str = "paper",
    progress: Union[bool, Progress] = True,
    threads: Optional[int] = None,
    stop_after: Optional[int] = None,
    checkpoint_secs: float = 30.0,
    **flags: Unpack[EvolveFlags],
) -> Dict[str, Any]:
    """Evolve a run into ``out`` with the Rust driver, as ``generalist evolve`` does.

    ``flags`` are the flags of ``generalist evolve --help`` with ``_`` for ``-``
    (:class:`EvolveFlags`: ``schedule="random"``, ``generations=200``, ``algo="baseline"``,
    ``lattice="…"``, …).
    ``bodies`` is a CSV file of bodies of ``space`` or a list of bodies: the learning set.
    ``resume=True`` continues the interrupted run in ``out``. Progress goes to a tqdm bar when
    tqdm is installed (or to ``progress(dict)`` if a callable). Ctrl-C writes a checkpoint and
    raises ``KeyboardInterrupt``; run again with ``resume=True`` to continue. Returns the run's
    summary (``status``, ``clusters``, ``generations``, ``evaluations``, …).
    """
    opts: Dict[str, Any] = dict(flags)
    if task is not None:
        opts["task"] = _checks.text("task", task)
    _checks.text("space", space)
    if set_size is not None:
        opts["set_size"] = set_size
    if seed is not None:
        opts["seed"] = seed
    if bodies is not None:
        opts["space"] = space
        if isinstance(bodies, (str, os.PathLike)):
            opts["bodies"] = os.fspath(bodies)
        else:
            opts["bodies"] = (
                _checks.bodies(task_info(task), space, bodies) if task is not None else _checks.rows(bodies)
            )
    elif space != "paper":
        opts["space"] = space
    callback, close = _progress_bar(progress)
    stop_after = _checks.count("stop_after", stop_after, least=1)
    threads = _checks.count("threads", threads, least=1)
    try:
        return _native.evolve(
            os.fspath(out), opts, resume, callback, checkpoint_secs, stop_after, threads
        )
    finally:
        close()


def evaluate_run(
    run: PathLike,
    sets: Sequence[str] = ("default", "local", "global"),
    *,
    bodies: Union[PathLike, Sequence[Sequence[float]], None] = None,
    space: Optional[str] = None,
    name: Optional[str] = None,
    threads: Optional[int] = None,
    force: bool = False,
) -> List[Dict[str, Any]]:
    """Score the run's saved controllers as ``generalist evaluate`` does: on the named
    ``sets`` (writes ``RUN/eval/SET.csv`` and ``SET-scores.csv``), or on ``bodies`` (a CSV
    file or a list of bodies of ``space``; into ``RUN/eval/bodies-NAME*.csv``). ``space``
    defaults as ``--space`` does: the file's columns' space, else the run's learning space,
    else ``paper``; without ``bodies`` it is refused. Returns one
    dict per set scored (``set``, ``morphologies``, ``nearest_mean``, ``unstable``,
    ``provisional``); ``read_run`` reads the scores. A ``name`` that holds another body set
    (scored before, the run's own ``learning`` or ``default`` set, a study's planned set) is
    refused unless ``force``; the run's lock is held while it is scored."""
    if bodies is not None and not isinstance(bodies, (str, os.PathLike)):
        bodies = _checks.rows(bodies)
    elif bodies is not None:
        bodies = os.fspath(bodies)
    threads = _checks.count("threads", threads, least=1)
    return _native.evaluate_run(os.fspath(run), list(sets), bodies, space, name, threads, bool(force))


def _pandas() -> Any:
    """pandas, untyped here: it is optional (``generalist[tables]``), and its tables are
    ``Any`` in these signatures."""
    try:
        return importlib.import_module("pandas")
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("read_run and read_study return pandas DataFrames: pip install pandas") from e


@dataclass
class Run:
    """One run directory's tables: ``runs`` (one row), ``generations`` (one row per
    generation) and ``scores`` (one row per set × body), with the registry's column names and
    units; ``manifest`` is its ``manifest.json``."""

    path: Path
    manifest: Dict[str, Any]
    runs: Any
    generations: Any
    scores: Any
    config: Dict[str, Any] = field(default_factory=dict)


def _run_row(path: Path, m: Dict[str, Any]) -> Dict[str, Any]:
    s = m.get("summary") or {}
    stop = s.get("stop") or {}
    return {
        "run": path.name,
        "task": m.get("task"),
        "status": m.get("status"),
        "algo": m.get("algo"),
        "schedule": m.get("schedule"),
        "set_size": m.get("set_size"),
        "seed": m.get("seed"),
        "generations_budget": m.get("generations"),
        "threshold": m.get("threshold"),
        "clusters": s.get("clusters"),
        "generations": s.get("generations"),
        "evaluations": s.get("evaluations"),
        "generalist_mean": s.get("generalist_mean"),
        "unstable_episodes": s.get("unstable_episodes"),
        "env_steps": s.get("env_steps"),
        "wall_s": s.get("wall_s"),
        "stop_reason": stop.get("reason"),
    }


def read_run(run: PathLike) -> Run:
    """The tables of the run in ``run`` as pandas DataFrames. The run is first read as
    ``generalist report`` reads it, and refused as the report would leave it out: a manifest
    edited (its hash, or a configuration out of bounds), a symbolic link in the run
    directory, a ``clusters.json`` cell outside the learning set, a junk row (``ValueError``
    naming the file, line and column)."""
    pd = _pandas()
    path = Path(run)
    manifest_path = path / "manifest.json"
    if not manifest_path.is_file():
        raise FileNotFoundError(f"{path} is not a run directory (no manifest.json)")
    _native.check_run(os.fspath(path))
    try:
        manifest = json.loads(manifest_path.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{manifest_path} is not valid JSON: {e}") from e
    gens_path = path / "generations.csv"
    generations = pd.read_csv(gens_path) if gens_path.is_file() else pd.DataFrame()
    frames: List[Any] = []
    eval_dir = path / "eval"
    if eval_dir.is_dir():
        for f in sorted(eval_dir.glob("*-scores.csv")):
            frame = pd.read_csv(f)
            if "set" not in frame.columns:
                # A body set's scores: the set is the file's name (bodies-NAME).
                frame.insert(0, "set", f.name[: -len("-scores.csv")])
            frames.append(frame)
    scores = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    runs = pd.DataFrame([_run_row(path, manifest)])
    return Run(path, manifest, runs, generations, scores, manifest.get("config") or {})


@dataclass
class Study:
    """A study's tables over all its runs that exist, each row with its ``run`` and
    ``group``; ``plan`` is its ``study.json``, ``missing`` the planned runs not started."""

    path: Path
    plan: Dict[str, Any]
    runs: Any
    generations: Any
    scores: Any
    missing: List[str]


def read_study(study: PathLike) -> Study:
    """The tables of the study in ``study`` (a ``generalist study plan`` directory)."""
    pd = _pandas()
    path = Path(study)
    plan_path = path / "study.json"
    if not plan_path.is_file():
        raise FileNotFoundError(f"{path} is not a study directory (no study.json)")
    plan = json.loads(plan_path.read_text())
    runs: List[Any] = []
    gens: List[Any] = []
    scores: List[Any] = []
    missing: List[str] = []
    for r in plan.get("runs", []):
        d = path / r["dir"]
        if not (d / "manifest.json").is_file():
            missing.append(r["dir"])
            continue
        one = read_run(d)
        for frame, out in ((one.runs, runs), (one.generations, gens), (one.scores, scores)):
            if len(frame):
                frame = frame.copy()
                frame["run"] = r["dir"]
                frame.insert(0, "group", r["group"])
                out.append(frame)

    def cat(frames: List[Any]) -> Any:
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()

    return Study(path, plan, cat(runs), cat(gens), cat(scores), missing)
