"""Evolve one controller for a task on a list of bodies from Python, with
``generalist.Evaluator`` as the fitness.

    python crates/python/examples/evolve_es.py [--task cartpole] [--generations 200] [--seed 1]
                                               [--bodies 16] [--es auto|evotorch|numpy]
                                               [--threshold X] [--out controller.npy]

The fitness of a parameter vector is its mean episode return over the training bodies (a
``k × k`` grid over the paper's range of variation of the task's two body parameters), every
episode run natively by one ``Evaluator`` (the bodies are compiled once; a generation is one
call, with no Python per episode or per step). Evolution stops after ``--generations`` or once
a generation's best reaches ``--threshold`` (default: the task's threshold).

The optimiser is EvoTorch's XNES through an EvoTorch ``Problem`` when ``evotorch`` is
importable, else the exponential natural evolution strategy (xNES) written out below in numpy,
with the defaults ``generalist evolve`` uses: λ = 4 + ⌊3 ln d⌋, NES utilities,
η_A = 0.6 (3 + ln d) / d^1.5 and the task's initial standard deviation.

At the end the best controller is saved as a params ``.npy``, loaded back with
``generalist.Controller.from_params`` and run through a Gymnasium env on a body it was not
trained on, beside the Evaluator's return for that body. On CartPole the defaults finish in
seconds on two cores (EvoTorch's own start-up, a few seconds, included).
"""
# EvoTorch is optional (and untyped): its part is checked as far as it can be without it.
# mypy: disallow-subclassing-any=False
# pyright: reportMissingImports=false, reportUntypedBaseClass=false
from __future__ import annotations

import argparse
import importlib
import logging
import math
import os
import time
from typing import Any, Callable, List, Optional, Sequence, Tuple

# One BLAS thread: numpy's (and torch's) BLAS worker threads spin after each matrix product
# and take the cores from the Evaluator's native threads — on two cores this made every
# generation about 9× slower. The matrices here are small; one thread is all they need.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import generalist  # noqa: E402


#: ``generalist evolve``'s initial standard deviation of the search, by task (the registry's
#: ``stdev_init``).
STDEV_INIT = {name: t["stdev_init"] for name, t in generalist.TASKS.items()}


def training_bodies(task: str, per_axis: int) -> List[List[float]]:
    """A ``per_axis × per_axis`` grid over the paper's range of variation (``span``) of the
    task's paper-space parameters."""
    a, b = generalist.spaces(task)["paper"]
    return [
        [float(x), float(y)]
        for x in np.linspace(a["span"][0], a["span"][1], per_axis)
        for y in np.linspace(b["span"][0], b["span"][1], per_axis)
    ]


def unseen_body(task: str, bodies: Sequence[Sequence[float]], seed: int) -> List[float]:
    """A body drawn uniformly from the paper's range, away from every training body."""
    rng = np.random.default_rng(seed + 1000)
    params = generalist.spaces(task)["paper"]
    lo = np.array([p["span"][0] for p in params])
    hi = np.array([p["span"][1] for p in params])
    train = (np.asarray(bodies) - lo) / (hi - lo)
    while True:
        u = rng.uniform(size=len(params))
        if np.min(np.linalg.norm(train - u, axis=1)) > 0.5 / math.sqrt(len(bodies)):
            return [float(v) for v in lo + u * (hi - lo)]


def generalist_fitness(rewards: np.ndarray) -> np.ndarray:
    """Mean return over the bodies; an episode that went unstable (−inf) counts as a very bad
    one, so rankings stay defined."""
    mean: np.ndarray = np.nan_to_num(rewards, neginf=-1e9).mean(axis=1)
    return mean


# ---------------------------------------------------------------------------------------
# The optimisers


def xnes_numpy(
    fitness: Callable[[np.ndarray], np.ndarray],
    dim: int,
    generations: int,
    seed: int,
    stdev_init: float,
    report: Callable[[int, np.ndarray], bool],
) -> Tuple[np.ndarray, float]:
    """xNES maximising ``fitness`` (a ``(λ, dim)`` population → ``λ`` values) from the origin:
    λ = 4 + ⌊3 ln d⌋, η_μ = 1, η_A = 0.6 (3 + ln d) / d^1.5, NES utilities, and the search
    distribution ``N(μ, A Aᵀ)`` with ``A ← A · expm(½ η_A G_M)`` (G_M is symmetric, so the
    matrix exponential is taken through its eigendecomposition)."""
    rng = np.random.default_rng(seed)
    lam = 4 + int(3 * math.log(dim))
    eta_mu, eta_a = 1.0, 0.6 * (3 + math.log(dim)) / dim**1.5
    ranks = np.arange(1, lam + 1)
    u = np.maximum(0.0, math.log(lam / 2 + 1) - np.log(ranks))
    u = u / u.sum() - 1.0 / lam
    mu = np.zeros(dim)
    a = stdev_init * np.eye(dim)
    best_x, best_f = mu.copy(), -math.inf
    for g in range(generations):
        s = rng.standard_normal((lam, dim))
        x = mu + s @ a.T
        f = fitness(x)
        order = np.argsort(-f)
        if f[order[0]] > best_f:
            best_f, best_x = float(f[order[0]]), x[order[0]].copy()
        if report(g, f):
            break
        s = s[order]
        g_delta = u @ s
        g_m = (s.T * u) @ s - u.sum() * np.eye(dim)
        mu = mu + eta_mu * a @ g_delta
        w, v = np.linalg.eigh(0.5 * eta_a * g_m)
        a = a @ (v * np.exp(w)) @ v.T
    return best_x, best_f


def xnes_evotorch(
    fitness: Callable[[np.ndarray], np.ndarray],
    dim: int,
    generations: int,
    seed: int,
    stdev_init: float,
    report: Callable[[int, np.ndarray], bool],
) -> Tuple[np.ndarray, float]:
    """EvoTorch's XNES on an EvoTorch ``Problem`` whose batch evaluation is one Evaluator
    call."""
    import torch
    from evotorch import Problem
    from evotorch.algorithms import XNES

    torch.manual_seed(seed)
    torch.set_num_threads(1)

    class GeneralistProblem(Problem):
        def __init__(self) -> None:
            super().__init__(
                "max", solution_length=dim, initial_bounds=(-1e-9, 1e-9), dtype=torch.float64, seed=seed
            )
            self.generation = 0
            self.done = False

        def _evaluate_batch(self, solutions: Any) -> None:  # an evotorch.SolutionBatch
            x = solutions.values.detach().cpu().numpy()
            f = fitness(np.ascontiguousarray(x, dtype=np.float64))
            self.done = report(self.generation, f)
            self.generation += 1
            solutions.set_evals(torch.from_numpy(f))

    logging.getLogger("evotorch").setLevel(logging.WARNING)
    t0 = time.perf_counter()
    problem = GeneralistProblem()
    searcher = XNES(problem, stdev_init=stdev_init)
    print(f"(EvoTorch's XNES set up in {time.perf_counter() - t0:.1f} s; the first generation includes its warm-up)")
    for _ in range(generations):
        searcher.step()
        if problem.done:
            break
    best = searcher.status["best"]
    return best.values.detach().cpu().numpy().astype(np.float64), float(best.evals[0])


# ---------------------------------------------------------------------------------------


def episode(controller: generalist.Controller, task: str, body: Sequence[float]) -> Tuple[float, int]:
    """One episode of ``controller`` on ``body`` through a Gymnasium env, with the options,
    episode start and length the Evaluator uses (the authors')."""
    env = generalist.make(task, body=body, options="paper", reset="reference")
    obs, _ = env.reset(seed=0)
    total, steps, done = 0.0, 0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(controller.act(obs))
        total += float(reward)
        steps += 1
        done = terminated or truncated
    env.close()
    return total, steps


def main(argv: Optional[Sequence[str]] = None) -> None:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--task", default="cartpole", help=", ".join(generalist.tasks()))
    p.add_argument("--generations", type=int, default=200, help="at most this many (default 200)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--bodies", type=int, default=16, help="training bodies: a k × k grid, k = ⌈√N⌉ (default 16)")
    p.add_argument("--es", choices=["auto", "evotorch", "numpy"], default="auto", help="auto: EvoTorch if installed")
    p.add_argument(
        "--threshold", type=float, default=None, help="stop once a generation's best reaches it (default: the task's)"
    )
    p.add_argument(
        "--stdev", type=float, default=None, help="initial standard deviation (default: the task's, as generalist evolve)"
    )
    p.add_argument("--threads", type=int, default=None, help="native threads (default: one per core)")
    p.add_argument("--out", default="controller.npy", help="where the best controller's params go")
    a = p.parse_args(argv)

    task = generalist.envs.task_info(a.task)["name"]
    bodies = training_bodies(task, math.ceil(math.sqrt(a.bodies)))
    evaluator = generalist.Evaluator(task, bodies, threads=a.threads)
    es = a.es
    if es == "auto":
        try:
            importlib.import_module("evotorch")

            es = "evotorch"
        except ImportError:
            es = "numpy"
    print(
        f"{task}: {evaluator.n_params} parameters, {len(bodies)} training bodies "
        f"({', '.join('(' + ', '.join(f'{v:g}' for v in b) + ')' for b in bodies)}), "
        f"xNES from {'EvoTorch' if es == 'evotorch' else 'numpy'}, seed {a.seed}"
    )
    print(f"{'gen':>4} {'best':>10} {'mean':>10} {'env steps':>11} {'s':>6}")
    t0 = time.perf_counter()

    def fitness(x: np.ndarray) -> np.ndarray:
        return generalist_fitness(evaluator(x))

    threshold = a.threshold if a.threshold is not None else generalist.TASKS[task]["threshold"]

    def report(g: int, f: np.ndarray) -> bool:
        print(
            f"{g:>4} {np.max(f):>10.2f} {np.mean(f):>10.2f} {evaluator.env_steps:>11,} {time.perf_counter() - t0:>6.1f}",
            flush=True,
        )
        return bool(np.max(f) >= threshold)

    stdev = a.stdev if a.stdev is not None else STDEV_INIT.get(task, 0.1)
    run = xnes_evotorch if es == "evotorch" else xnes_numpy
    best_x, best_f = run(fitness, evaluator.n_params, a.generations, a.seed, stdev, report)
    wall = time.perf_counter() - t0
    print(
        f"best mean return over the training bodies {best_f:.2f} "
        f"(threshold {threshold:g}); "
        f"{evaluator.env_steps:,} env steps in {wall:.1f} s"
    )

    np.save(a.out, best_x)
    controller = generalist.Controller.from_params(task, np.load(a.out))
    body = unseen_body(task, bodies, a.seed)
    ret, steps = episode(controller, task, body)
    native = float(generalist.Evaluator(task, [body])(controller.params)[0])
    print(f"saved {a.out}; {controller!r}")
    print(
        f"on the unseen body ({', '.join(f'{v:.3g}' for v in body)}): return {ret:.2f} in {steps} steps "
        f"through generalist.make + Controller.act (the Evaluator: {native:.2f})"
    )


if __name__ == "__main__":
    main()
