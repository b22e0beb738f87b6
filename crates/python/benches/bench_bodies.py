"""A task's learning-set bodies against its default body: env steps per second of
``generalist.make_vec`` over the 16 bodies of the 4×4 learning set and over 16 copies of the
default body, the same random actions (uniform over the action space, drawn in advance), one
thread, the two alternated three times.

    python crates/python/benches/bench_bodies.py GENERALIST_BIN TASK [--steps N]

(GENERALIST_BIN lists the sets: ``generalist grid --task TASK --set learning --set-size 16``;
any venv with this package installed runs it, e.g. ``target/python-venv`` after ``cargo
xtask test``.) Prints a line a repeat: both rates and default ÷ learning set.
"""
from __future__ import annotations

import argparse
import csv
import io
import subprocess
import time
from typing import List

import numpy as np

import generalist


def bodies(binary: str, task: str, which: str, size: int) -> List[List[float]]:
    """The bodies of set ``which`` as ``generalist grid`` lists them (its index columns off)."""
    cmd = [binary, "grid", "--task", task, "--set", which]
    if which == "learning":
        cmd += ["--set-size", str(size)]
    rows = list(csv.DictReader(io.StringIO(subprocess.check_output(cmd, text=True))))
    return [[float(v) for k, v in r.items() if k not in ("i", "j")] for r in rows]


def rate(task: str, bs: List[List[float]], steps: int, seed: int) -> float:
    """Env steps per second of a one-thread vector env over ``bs``."""
    env = generalist.make_vec(task, bs, threads=1)
    env.reset(seed=0)
    space = env.action_space
    rng = np.random.default_rng(seed)
    acts = rng.uniform(space.low, space.high, size=(steps,) + space.shape).astype(space.dtype)
    start = time.perf_counter()
    for k in range(steps):
        env.step(acts[k])
    elapsed = time.perf_counter() - start
    env.close()
    return steps * len(bs) / elapsed


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("binary")
    p.add_argument("task")
    p.add_argument("--steps", type=int, default=400)
    a = p.parse_args()
    learn = bodies(a.binary, a.task, "learning", 16)
    default = bodies(a.binary, a.task, "default", 1) * len(learn)
    for rep in range(3):
        d = rate(a.task, default, a.steps, rep)
        m = rate(a.task, learn, a.steps, rep)
        print(
            f"{a.task} repeat {rep}: default body {d:.0f} steps/s, learning set {m:.0f} steps/s,"
            f" default / learning set {d / m:.3f}"
        )


if __name__ == "__main__":
    main()
