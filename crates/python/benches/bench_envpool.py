"""``generalist.make_vec`` against EnvPool's ``envpool.make_gymnasium``, side by side in one
process: env steps per second of every task both have, at 1 and 2 threads, 16 and 64 envs.

    python crates/python/benches/bench_envpool.py [--quick] [--tasks cartpole,ant,...]
                                                  [--raw-us JSON] [--json OUT.json]

(``cargo xtask bench --envpool`` makes a venv under ``target/`` with EnvPool from PyPI,
``numpy<2``, Gymnasium and a release wheel of this package, runs the criterion bench
``mujoco_step``'s raw loops first and passes their per-step cost here as ``--raw-us``.)

Each cell: both vector envs of ``n`` envs of the task's default body (EnvPool's are its own
default), ``num_threads``/``threads`` the same, reset with seed 0, then stepped through the
same random actions — uniform over the action space, drawn once in advance and cast to each
side's dtype before the clock starts. Both reset an ended env at its next step (EnvPool's way;
``make_vec``'s default ``NEXT_STEP``). The two sides' repeats alternate (ABBA…) so that the
machine's load falls on both alike. The machine is shared: a repeat during which the rest of
the machine kept more than :data:`DISTURBED` of a core busy (``/proc/stat`` less this
process's own CPU time) is set aside and tried again, up to 4 × the repeats; each side's
number is its **minimum** time over its undisturbed repeats (over all, said in the JSON's
``undisturbed`` counts, where none was), as env steps per second.

With ``--raw-us`` (task → µs of one raw MuJoCo control step: ``ctrl`` written, ``mj_step`` ×
frame skip, timed by the criterion bench just before, in another process), each MuJoCo
task also gets our vector env's cost per env step at 1 thread ÷ that raw step, and EnvPool's
÷ the same raw step: how far each is from MuJoCo's own step cost (ours links the system's
MuJoCo 2.2.2, EnvPool bundles its own build of MuJoCo 3).

Prints a Markdown table, then one JSON object (the last line) with every number.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
import warnings
from typing import Any, Dict, List, Tuple

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

warnings.filterwarnings("ignore")

import envpool  # noqa: E402
import gymnasium  # noqa: E402

import generalist  # noqa: E402

#: Our task → EnvPool's id (Gymnasium's ids, as generalist's registry names them).
ENVPOOL_IDS = {t: generalist.TASKS[t]["gym_id"] for t in generalist.tasks()}
#: Env steps (over all envs) per repeat, by task, sized to take about half a second on the
#: slower side at 1 thread (EnvPool's CartPole, our MuJoCo tasks): many short repeats, so
#: that the minimum finds a stretch the machine's other work left alone.
ENV_STEPS = {
    "cartpole": 200_000,
    "biped": 16_000,
    "ant": 3_000,
    "walker2d": 10_000,
    "hopper": 10_000,
    "halfcheetah": 12_000,
}
SIZES = (16, 64)
THREADS = (1, 2)


def actions_for(space: gymnasium.Space, steps: int, n: int, rng: np.random.Generator) -> np.ndarray:
    """``steps`` batches of ``n`` random actions: integers for a discrete space, else float64
    uniform over the box."""
    if isinstance(space, gymnasium.spaces.Discrete):
        return rng.integers(0, int(space.n), size=(steps, n))
    low = np.asarray(space.low, dtype=np.float64)
    high = np.asarray(space.high, dtype=np.float64)
    return rng.uniform(low, high, size=(steps, n) + low.shape)


def busy_s() -> float:
    """CPU seconds the whole machine has spent busy since boot (``/proc/stat``: every state
    but idle and iowait, steal included), or NaN where there is no ``/proc/stat``."""
    try:
        with open("/proc/stat") as f:
            ticks = [int(v) for v in f.readline().split()[1:]]
    except (OSError, ValueError):
        return float("nan")
    return (sum(ticks[:8]) - ticks[3] - ticks[4]) / os.sysconf("SC_CLK_TCK")


#: A repeat during which the rest of the machine (all but this process) kept more than this
#: share of one core busy is taken as disturbed (the machine is shared: another job's build
#: on the second core halves a 2-thread cell). Its idle background is some 1–3 %.
DISTURBED = 0.10


def run(env: Any, actions: List[np.ndarray]) -> Tuple[float, float]:
    """Seconds to step ``env`` through ``actions`` (after a seeded reset, not timed), and the
    share of a core the rest of the machine used meanwhile."""
    env.reset(seed=0)
    step = env.step
    b0, c0 = busy_s(), time.process_time()
    t0 = time.perf_counter()
    for a in actions:
        step(a)
    wall = time.perf_counter() - t0
    others = (busy_s() - b0) - (time.process_time() - c0)
    return wall, max(0.0, others) / wall


def cell(task: str, n: int, threads: int, steps: int, repeats: int) -> Dict[str, Any]:
    ours = generalist.make_vec(task, [generalist.TASKS[task]["default_body"]] * n, threads=threads)
    theirs = envpool.make_gymnasium(ENVPOOL_IDS[task], num_envs=n, batch_size=n, num_threads=threads, seed=0)
    acts = actions_for(ours.single_action_space, steps, n, np.random.default_rng(7))
    # Each side's own dtype, cast before any clock starts.
    side_acts = {
        "generalist": [np.ascontiguousarray(a, dtype=ours.action_space.dtype) for a in acts],
        "envpool": [np.ascontiguousarray(a, dtype=theirs.action_space.dtype) for a in acts],
    }
    sides = {"generalist": ours, "envpool": theirs}
    for k, env in sides.items():  # warm up: first pages, thread start, caches
        run(env, side_acts[k][: max(1, steps // 10)])
    times: Dict[str, List[Tuple[float, float]]] = {k: [] for k in sides}
    order = list(sides)
    clean = lambda k: [w for w, o in times[k] if o <= DISTURBED]  # noqa: E731
    # Pairs of repeats until each side has `repeats` undisturbed ones, or 4 × as many tries.
    r = 0
    while r < 4 * repeats and min(len(clean(k)) for k in sides) < repeats:
        for k in order if r % 2 == 0 else order[::-1]:
            times[k].append(run(sides[k], side_acts[k]))
        r += 1
    ours.close()
    theirs.close()
    best = {k: min(clean(k) or [w for w, _ in times[k]]) for k in sides}
    rate = {k: steps * n / best[k] for k in sides}
    return {
        "envs": n,
        "threads": threads,
        "vector_steps": steps,
        "repeats": repeats,
        "generalist_steps_per_s": rate["generalist"],
        "envpool_steps_per_s": rate["envpool"],
        "ratio": rate["generalist"] / rate["envpool"],
        "undisturbed": {k: len(clean(k)) for k in sides},
        "tries": r,
        "generalist_s": times["generalist"],
        "envpool_s": times["envpool"],
    }


def fmt_rate(r: float) -> str:
    return f"{r / 1e6:.2f} M" if r >= 1e6 else f"{r / 1e3:.1f} k"


def table(res: Dict[str, Any]) -> str:
    lines = [
        "| task | envs | ours t=1 | EnvPool t=1 | ours ÷ EnvPool t=1 | ours t=2 | EnvPool t=2 "
        "| ours ÷ EnvPool t=2 | ours t2 ÷ t1 | EnvPool t2 ÷ t1 |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for task, by_n in res["cells"].items():
        for n, c in by_n.items():
            a, b = c["1"], c["2"]
            lines.append(
                f"| {task} | {n} | {fmt_rate(a['generalist_steps_per_s'])} | {fmt_rate(a['envpool_steps_per_s'])} "
                f"| {a['ratio']:.2f}× | {fmt_rate(b['generalist_steps_per_s'])} | {fmt_rate(b['envpool_steps_per_s'])} "
                f"| {b['ratio']:.2f}× | {c['generalist_scaling']:.2f}× | {c['envpool_scaling']:.2f}× |"
            )
    raw = res.get("raw", {})
    if raw:
        lines += [
            "",
            "Per env step at 1 thread against MuJoCo's raw control step (criterion `step/<task>/raw`: "
            "`ctrl` written, `mj_step` × frame skip, our MuJoCo 2.2.2 build):",
            "",
            "| task | raw step | ours, 16 envs | ours ÷ raw | EnvPool, 16 envs | EnvPool ÷ raw |",
            "|---|---:|---:|---:|---:|---:|",
        ]
        for task, r in raw.items():
            lines.append(
                f"| {task} | {r['raw_us']:.1f} µs | {r['generalist_us']:.1f} µs | {r['generalist_over_raw']:.2f}× "
                f"| {r['envpool_us']:.1f} µs | {r['envpool_over_raw']:.2f}× |"
            )
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="a quarter of the steps, 3 repeats")
    p.add_argument("--tasks", default=",".join(ENV_STEPS), help="comma-separated task names")
    p.add_argument("--repeats", type=int, default=None, help="repeats per side and cell (default 9, quick 3)")
    p.add_argument("--raw-us", default=None, help="JSON task -> µs of one raw MuJoCo control step")
    p.add_argument("--json", default=None, help="also write the JSON object here")
    args = p.parse_args()
    repeats = args.repeats or (3 if args.quick else 9)
    scale = 4 if args.quick else 1
    tasks = [t for t in args.tasks.split(",") if t]
    for t in tasks:
        if t not in ENV_STEPS or t not in ENVPOOL_IDS:
            sys.exit(f"task {t!r}: give some of {', '.join(ENV_STEPS)}")
    res: Dict[str, Any] = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform()},
        "versions": {"generalist": generalist.__version__, "envpool": envpool.__version__, "numpy": np.__version__},
        "timing": "minimum over the undisturbed repeats, the two sides' repeats alternating",
        "disturbed_above": DISTURBED,
        "cells": {},
    }
    for task in tasks:
        res["cells"][task] = {}
        for n in SIZES:
            steps = max(20, ENV_STEPS[task] // n // scale)
            c: Dict[str, Any] = {}
            for threads in THREADS:
                print(f"== {task} {n} envs, {threads} thread(s)", file=sys.stderr, flush=True)
                c[str(threads)] = cell(task, n, threads, steps, repeats)
            c["generalist_scaling"] = c["2"]["generalist_steps_per_s"] / c["1"]["generalist_steps_per_s"]
            c["envpool_scaling"] = c["2"]["envpool_steps_per_s"] / c["1"]["envpool_steps_per_s"]
            res["cells"][task][str(n)] = c
    raw_us = json.loads(args.raw_us) if args.raw_us else {}
    res["raw"] = {}
    for task, us in raw_us.items():
        if task in res["cells"]:
            c1 = res["cells"][task]["16"]["1"]
            ours, theirs = 1e6 / c1["generalist_steps_per_s"], 1e6 / c1["envpool_steps_per_s"]
            res["raw"][task] = {
                "raw_us": us,
                "generalist_us": ours,
                "envpool_us": theirs,
                "generalist_over_raw": ours / us,
                "envpool_over_raw": theirs / us,
            }
    print(table(res))
    line = json.dumps(res)
    if args.json:
        with open(args.json, "w") as f:
            f.write(line + "\n")
    print(line)


if __name__ == "__main__":
    main()
