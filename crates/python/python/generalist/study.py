"""Studies from Python: :func:`plan`, :func:`run`, :func:`status` and :func:`report` do what
``generalist study plan``, ``study run``, ``study status`` and ``generalist report`` do, through
the same library calls (a plan made here is the plan the command line makes), and
:func:`generalist.read_study` reads the result as DataFrames.

A minimal study of two learning sets::

    import generalist
    plan = generalist.study.plan(
        "cartpole", out="results/cp-sets", runs=2, generations=10,
        learn={"one": "lattice:0.1:0:1,0.5:0:1", "four": "lattice:0.1:0.1:2,0.5:0.2:2"},
        eval_bodies={"far@cart-mass": "sample:8:3"},
    )
    generalist.study.run("results/cp-sets")
    print(generalist.study.status("results/cp-sets")["text"])
    generalist.study.report("results/cp-sets")
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

from . import _checks, _native
from .errors import ArgumentError, ArgumentTypeError

PathLike = Union[str, "os.PathLike[str]"]

#: A body set: a CSV file, ``"lattice:AXES"``, ``"sample:SPEC"``, or a list of bodies.
Bodies = Union[str, "os.PathLike[str]", Sequence[Sequence[float]]]


def _sets(name: str, sets: Optional[Mapping[str, Bodies]]) -> Optional[Dict[str, Any]]:
    if sets is None:
        return None
    if not isinstance(sets, Mapping):  # pyright: ignore[reportUnnecessaryIsInstance]
        raise ArgumentTypeError(
            f"{name} takes a dict of set names (NAME or NAME@SPACE) to bodies, not "
            f"{type(sets).__name__}"
        )
    out: Dict[str, Any] = {}
    for k, v in sets.items():
        if isinstance(v, os.PathLike):
            out[k] = os.fspath(v)
        elif isinstance(v, str):
            out[k] = v
        else:
            out[k] = _checks.rows(v)
    return out


def plan(
    task: str,
    *,
    out: PathLike,
    budget: str = "small",
    runs: Optional[int] = None,
    generations: Optional[int] = None,
    sizes: Optional[Sequence[int]] = None,
    algo: Optional[str] = None,
    schedule: Optional[str] = None,
    only: Optional[Sequence[str]] = None,
    evaluate: Optional[Sequence[str]] = None,
    learn: Optional[Mapping[str, Bodies]] = None,
    eval_bodies: Optional[Mapping[str, Bodies]] = None,
    bodies: Optional[Bodies] = None,
    lattice: Optional[str] = None,
    sample: Optional[str] = None,
    space: str = "paper",
    variant: Optional[str] = None,
    flat: bool = False,
    compare_evaluations: Optional[int] = None,
    schedule_generations: Optional[int] = None,
    schedule_fixed_budget: bool = False,
    compare_threshold_stop: bool = False,
    config: Optional[PathLike] = None,
    seed: Optional[int] = None,
    extra: Optional[Mapping[str, Any]] = None,
    dry_run: bool = False,
) -> Dict[str, Any]:
    """Plan a study into ``out/study.json``, as ``generalist study plan TASK`` does with the
    same flags (``_`` for ``-``): ``learn`` and ``eval_bodies`` are dicts of set names (``NAME``
    or ``NAME@SPACE``) to bodies, as ``--learn NAME=…`` and ``--eval-bodies NAME=…`` take them;
    ``bodies``/``lattice``/``sample`` a learning body set for every group; ``seed`` the first
    run's seed; ``extra`` evolve options for every run (``generalist.evolve``'s keywords, what
    the CLI takes after ``--``). Planning the same study again is a no-op; another plan in
    ``out`` is refused. ``dry_run`` writes nothing. Returns ``out``, ``task``, ``budget``,
    ``runs`` (their number), ``groups`` (a line each) and ``warnings``."""
    _checks.text("task", task)
    _checks.text("space", space)
    opts: Dict[str, Any] = dict(extra or {})
    for key, val in (("bodies", bodies), ("lattice", lattice), ("sample", sample), ("seed", seed)):
        if val is None:
            continue
        if key in opts:
            raise ArgumentError(f"{key} is given both as an argument and in extra: give one")
        opts[key] = val
    if isinstance(opts.get("bodies"), os.PathLike):
        opts["bodies"] = os.fspath(opts["bodies"])
    if any(k in opts for k in ("bodies", "lattice", "sample")):
        opts["space"] = space
    spec: Dict[str, Any] = {
        "budget": budget,
        "runs": runs,
        "generations": generations,
        "sizes": list(sizes) if sizes is not None else None,
        "algo": algo,
        "schedule": schedule,
        "only": list(only) if only is not None else None,
        "evaluate": list(evaluate) if evaluate is not None else None,
        "learn": _sets("learn", learn),
        "eval_bodies": _sets("eval_bodies", eval_bodies),
        "space": space,
        "variant": variant,
        "flat": flat,
        "compare_evaluations": compare_evaluations,
        "schedule_generations": schedule_generations,
        "schedule_fixed_budget": schedule_fixed_budget,
        "compare_threshold_stop": compare_threshold_stop,
        "config": os.fspath(config) if config is not None else None,
    }
    return _native.study_plan(os.fspath(out), task, spec, opts, dry_run)


def run(
    study: PathLike,
    *,
    index: Optional[int] = None,
    shard: Optional[str] = None,
    parallel: Optional[int] = None,
    threads: Optional[int] = None,
    checkpoint_secs: float = 30.0,
) -> List[Dict[str, Any]]:
    """Run the study in ``study`` as ``generalist study run`` does: run ``index``, the runs of
    ``shard`` (``"I/N"``, counted from 1), or (neither given) every run, ``parallel`` at once on
    ``threads`` workers; each evolved, resumed or scored as it needs, finished runs skipped.
    Ctrl-C checkpoints the runs under way and raises ``KeyboardInterrupt`` (run again to
    continue). Returns one dict per run: ``index``, ``result`` (``skipped``, ``completed``,
    ``interrupted``, ``busy``, ``failed``) and ``message``."""
    index = _checks.count("index", index, least=0)
    parallel = _checks.count("parallel", parallel, least=1)
    threads = _checks.count("threads", threads, least=1)
    if shard is not None:
        _checks.text("shard", shard)
    return _native.study_run(os.fspath(study), index, shard, parallel, threads, checkpoint_secs)


def status(study: PathLike, *, parallel: int = 1) -> Dict[str, Any]:
    """The state of the study in ``study``, from its run directories alone, as ``generalist
    study status`` reads it: ``task``, the counts ``done``, ``running``, ``pending``,
    ``failed``, ``runs`` (a dict per run: ``index``, ``group``, ``state`` — ``pending``,
    ``running``, ``interrupted``, ``evolved``, ``done``, ``failed`` or ``not_planned`` — with
    ``generation``, ``wall_s`` or ``message`` where they apply) and ``text`` (the status as the
    command prints it, its time left for ``parallel`` runs at once)."""
    checked = _checks.count("parallel", parallel, least=1, optional=False)
    return _native.study_status(os.fspath(study), checked)


def report(study: PathLike, *, out: Optional[PathLike] = None) -> Path:
    """The report of the runs under ``study`` (a study directory or any tree of runs) into
    ``out`` (default ``study/report``), as ``generalist report STUDY --no-gallery`` writes it:
    ``report.md``, the tidy tables and every figure. Returns the path of ``report.md``."""
    return Path(_native.study_report(os.fspath(study), os.fspath(out) if out is not None else None))
