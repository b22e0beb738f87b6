"""The Python package against Gymnasium's own envs, side by side in one process.

    python crates/python/benches/bench_python.py [--quick] [--tasks cartpole,biped,...]
                                                 [--json OUT.json]

(``cargo xtask bench --python-package`` builds the wheel into a venv under ``target/``, installs
the oracles there and runs this.) Every comparison is a ratio of two numbers measured in this
run, on the same bodies, with repeats interleaved so that the machine's load falls on both
sides alike; each side's number is its best (least disturbed) repeat. Four measurements:

1. **env**: steps per second of one env from Python, ``generalist.make(task)`` (Gymnasium
   options, each task's default body) against ``gymnasium.make(<gym id>)``, both through
   Gymnasium's usual wrappers, with the same random actions drawn in advance as float64,
   resetting on termination or truncation.
2. **vector**: 16 envs of the default body, ``generalist.make_vec(task, bodies, threads=1|2)``
   against ``gymnasium.vector.SyncVectorEnv`` over 16 ``gymnasium.make`` envs (both autoreset
   NEXT_STEP), the same random actions.
3. **evaluate**: whole episodes of a population on 16 default bodies,
   ``generalist.Evaluator(..., options="gymnasium", threads=1|2)`` against the same episodes
   (``reset(seed=0)``, the reference network in numpy, the same step cap) in a Python loop over
   16 gymnasium envs; the returns are compared to show it is the same work. Then the same
   Evaluator on 16 *different* bodies (a grid over the paper space), where episode lengths
   differ, threads 2 over threads 1.
4. **overhead**: the Python side of ``Evaluator.__call__`` (argument checks, conversions, the
   GIL, the result array) against the Rust evaluator alone on the same work: the same
   evaluator object runs the same episodes through ``Evaluator._native.time_episodes``, which
   times ``experiment::ParallelEvaluator::episodes`` inside Rust and never enters Python per
   episode.

Prints Markdown tables, then one JSON object (the last line) with every number.
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import platform
import sys
import time
import warnings
from typing import Any, Callable, Dict, List, Sequence, Tuple

# One BLAS thread: idle BLAS workers spin and would take the cores from the native threads
# being measured (the numpy controller's matrices are far too small to use more).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

warnings.filterwarnings("ignore")

import gymnasium  # noqa: E402

gymnasium.logger.min_level = 40  # no deprecation notes for the -v4 MuJoCo envs

import generalist  # noqa: E402

TASKS = generalist.tasks()

#: The work of each measurement, by task, sized to take a few seconds; a task without its own
#: row takes Walker2d's (a planar MuJoCo body's step cost).
#: Steps of one env per repeat (full run; --quick divides by 4).
ENV_STEPS = {"cartpole": 40_000, "biped": 4_000, "ant": 2_000, "walker2d": 4_000, "hopper": 4_000}
#: Vector steps of 16 envs per repeat.
VEC_STEPS = {"cartpole": 2_000, "biped": 200, "ant": 100, "walker2d": 250, "hopper": 250}
#: (population, step cap) of the evaluate comparison.
EVAL_WORK = {"cartpole": (32, 500), "biped": (4, 200), "ant": (2, 200), "walker2d": (4, 200), "hopper": (4, 200)}
#: (population, step cap) of the overhead measurement (paper options, 16 different bodies).
OVERHEAD_WORK = {"cartpole": (16, None), "biped": (16, 100), "ant": (8, 50), "walker2d": (16, 100), "hopper": (16, 100)}


def work(table: Dict[str, Any], task: str) -> Any:
    """`task`'s row of a work table (Walker2d's for a task without one)."""
    return table.get(task, table["walker2d"])


N_BODIES = 16


def gym_id(task: str) -> str:
    return generalist.TASKS[task]["gym_id"]


def default_bodies(task: str, n: int = N_BODIES) -> List[List[float]]:
    return [list(generalist.TASKS[task]["default_body"])] * n


def grid_bodies(task: str, n: int = N_BODIES) -> List[List[float]]:
    """``n`` different bodies: a grid over the paper's range of variation of each parameter
    of the paper space (4 × 4 for two parameters), its corners included."""
    params = generalist.spaces(task)["paper"]
    k = math.ceil(n ** (1.0 / len(params)))
    axes = [np.linspace(p["span"][0], p["span"][1], k) for p in params]
    return [[float(v) for v in point] for point in itertools.islice(itertools.product(*axes), n)]


def draw_actions(space: gymnasium.Space, n: int, rng: np.random.Generator, batch: int = 0):
    """``n`` random actions (or ``n`` batches of ``batch``), float64 for Box spaces."""
    shape = (n, batch) if batch else (n,)
    if isinstance(space, gymnasium.spaces.Discrete):
        a = rng.integers(0, int(space.n), size=shape)
        return a if batch else a.tolist()
    low = np.asarray(space.low, dtype=np.float64)
    high = np.asarray(space.high, dtype=np.float64)
    return rng.uniform(low, high, size=shape + low.shape)


def numpy_controller(layout: Sequence[int], params: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """The reference network (the authors' ``nn.py``: linear hidden layer, hidden bias input
    ``tanh(1)``, tanh output) over the package's flat parameter layout."""
    ni, nh, no = layout
    w0 = params[: (ni + 1) * nh].reshape(nh, ni + 1)
    w1 = params[(ni + 1) * nh :].reshape(no, nh + 1)
    b0, m0 = w0[:, 0].copy(), np.ascontiguousarray(w0[:, 1:])
    b1, m1 = w1[:, 0] * math.tanh(1.0), np.ascontiguousarray(w1[:, 1:])

    def act(obs: np.ndarray) -> np.ndarray:
        return np.tanh(m1 @ (m0 @ obs + b0) + b1)

    return act


def best(samples: Sequence[float]) -> float:
    return min(samples)


def now() -> Tuple[float, float]:
    """Wall time and this process's CPU time (all threads)."""
    return time.perf_counter(), time.process_time()


def since(t: Tuple[float, float]) -> Tuple[float, float]:
    w, c = now()
    return w - t[0], c - t[1]


# ---------------------------------------------------------------------------------------
# 1. One env


def run_env(env: gymnasium.Env, actions, resets: List[int] = None) -> float:
    """Seconds to step ``env`` through ``actions``, resetting when an episode ends (the step
    indices of the resets are appended to ``resets`` if given)."""
    env.reset(seed=0)
    step, reset = env.step, env.reset
    t0 = now()
    for i, a in enumerate(actions):
        _, _, terminated, truncated, _ = step(a)
        if terminated or truncated:
            reset()
            if resets is not None:
                resets.append(i)
    return since(t0)


def run_native(env: gymnasium.Env, actions, resets: List[int]) -> Tuple[float, float]:
    """The same steps through the native env alone (no Gymnasium wrapper, no Python step),
    resetting where the wrapped env did: what the Python layers of ``generalist.make`` cost
    on top of it."""
    u = env.unwrapped
    nat = u._native
    native = [u._native_action(a) for a in actions]
    at = set(resets)
    u.reset(seed=0)
    step = nat.step
    t0 = now()
    for i, a in enumerate(native):
        step(a)
        if i in at:
            u.reset()
    return since(t0)


def run_wheel(env: gymnasium.Env, actions, resets: List[int]) -> float:
    """Gymnasium's MuJoCo model stepped by the ``mujoco`` wheel directly, as its env does
    (controls, ``mj_step`` × frame skip, ``mj_rnePostConstraint``), resetting where the env
    did: the simulator's own cost under Gymnasium's Python layers."""
    import mujoco

    u = env.unwrapped
    m, d, n = u.model, u.data, u.frame_skip
    mj_step, rne = mujoco.mj_step, mujoco.mj_rnePostConstraint
    at = set(resets)
    u.reset(seed=0)
    t0 = now()
    for i, a in enumerate(actions):
        d.ctrl[:] = a
        mj_step(m, d, nstep=n)
        rne(m, d)
        if i in at:
            u.reset()
    return since(t0)


def native_mujoco() -> Any:
    """The MuJoCo library the native module is linked with (Debian's 2.2.2, or its copy
    bundled in the wheel), through ctypes; None when it is not loaded."""
    import ctypes

    with open("/proc/self/maps") as f:
        paths = sorted({line.split()[-1] for line in f if "libmujoco" in line and "/mujoco/libmujoco" not in line})
    if not paths:
        return None
    lib = ctypes.CDLL(paths[0])
    lib.mj_loadXML.restype = ctypes.c_void_p
    lib.mj_loadXML.argtypes = [ctypes.c_char_p, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int]
    lib.mj_makeData.restype = ctypes.c_void_p
    lib.mj_makeData.argtypes = [ctypes.c_void_p]
    lib.mj_step.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    lib.mj_resetData.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    lib.mj_version.restype = ctypes.c_int
    lib.path = paths[0]
    return lib


def bench_engines(env: gymnasium.Env, steps: int, repeats: int) -> Dict[str, Any]:
    """The two MuJoCo builds alone on Gymnasium's own model file: ``mj_step`` from the
    initial state with zero controls, the ``mujoco`` wheel against the library the native
    module links (through ctypes, about half a µs a call)."""
    import ctypes

    import mujoco

    lib = native_mujoco()
    if lib is None:
        return {}
    xml = env.unwrapped.fullpath
    err = ctypes.create_string_buffer(1000)
    m = lib.mj_loadXML(xml.encode(), None, err, 1000)
    if not m:
        return {}
    d = lib.mj_makeData(m)
    wm = mujoco.MjModel.from_xml_path(xml)
    wd = mujoco.MjData(wm)

    def ours() -> Tuple[float, float]:
        lib.mj_resetData(m, d)
        step = lib.mj_step
        t0 = now()
        for _ in range(steps):
            step(m, d)
        return since(t0)

    def wheel() -> Tuple[float, float]:
        mujoco.mj_resetData(wm, wd)
        step = mujoco.mj_step
        t0 = now()
        for _ in range(steps):
            step(wm, wd)
        return since(t0)

    t: Dict[str, List[Tuple[float, float]]] = {"native_lib": [], "wheel": []}
    for r in range(repeats):
        for k, f in [("native_lib", ours), ("wheel", wheel)][:: 1 if r % 2 == 0 else -1]:
            t[k].append(f())
    us = {k: best([w for w, _ in v]) / steps * 1e6 for k, v in t.items()}
    v = lib.mj_version()
    return {
        "mj_steps": steps,
        "native_lib": f"{lib.path} (MuJoCo {v // 100}.{v // 10 % 10}.{v % 10})",
        "wheel": f"mujoco {mujoco.__version__} wheel",
        "native_lib_us": us["native_lib"],
        "wheel_us": us["wheel"],
        "native_lib_over_wheel": us["native_lib"] / us["wheel"],
    }


def bench_env(task: str, steps: int, repeats: int) -> Dict[str, Any]:
    ours = generalist.make(task)
    theirs = gymnasium.make(gym_id(task))
    actions = draw_actions(theirs.action_space, steps, np.random.default_rng(1))
    mujoco_task = hasattr(theirs.unwrapped, "frame_skip")
    resets: List[int] = []
    run_env(theirs, actions, resets)  # warm up; where gymnasium's episodes end
    our_resets: List[int] = []
    run_env(ours, actions, our_resets)
    sides: Dict[str, Callable[[], Tuple[float, float]]] = {
        "gymnasium": lambda: run_env(theirs, actions),
        "generalist": lambda: run_env(ours, actions),
        "native": lambda: run_native(ours, actions, our_resets),
    }
    if mujoco_task:
        sides["wheel"] = lambda: run_wheel(theirs, actions, resets)
    times: Dict[str, List[Tuple[float, float]]] = {k: [] for k in sides}
    names = list(sides)
    for r in range(repeats):
        for k in names if r % 2 == 0 else names[::-1]:
            times[k].append(sides[k]())
    ours.close()
    theirs.close()
    us = {k: best([w for w, _ in v]) / steps * 1e6 for k, v in times.items()}
    cpu = {k: best([c for _, c in v]) / steps * 1e6 for k, v in times.items()}
    engines = bench_engines(theirs, 2 * steps, repeats) if mujoco_task else {}
    return {
        "engines": engines,
        "cpu_us": cpu,
        "speedup_cpu": cpu["gymnasium"] / cpu["generalist"],
        "steps": steps,
        "repeats": repeats,
        "generalist_us": us["generalist"],
        "gymnasium_us": us["gymnasium"],
        "native_us": us["native"],
        "wheel_us": us.get("wheel"),
        "generalist_steps_per_s": 1e6 / us["generalist"],
        "gymnasium_steps_per_s": 1e6 / us["gymnasium"],
        "speedup": us["gymnasium"] / us["generalist"],
    }


# ---------------------------------------------------------------------------------------
# 2. Vector envs


def run_vec(env, actions) -> Tuple[float, float]:
    env.reset(seed=0)
    step = env.step
    t0 = now()
    for a in actions:
        step(a)
    return since(t0)


def bench_vector(task: str, steps: int, repeats: int) -> Dict[str, Any]:
    bodies = default_bodies(task)
    n = len(bodies)
    gid = gym_id(task)
    sides: Dict[str, Any] = {
        "gymnasium_sync": gymnasium.vector.SyncVectorEnv([lambda: gymnasium.make(gid) for _ in range(n)]),
        "generalist_t1": generalist.make_vec(task, bodies, threads=1),
        "generalist_t2": generalist.make_vec(task, bodies, threads=2),
    }
    if task == "cartpole":
        # Gymnasium's own numpy-vectorised CartPole: the fastest Python peer there is.
        sides["gymnasium_numpy"] = gymnasium.make_vec(gid, num_envs=n, vectorization_mode="vector_entry_point")
    single = sides["gymnasium_sync"].single_action_space
    actions = draw_actions(single, steps, np.random.default_rng(2), batch=n)
    times: Dict[str, List[Tuple[float, float]]] = {k: [] for k in sides}
    for env in sides.values():
        run_vec(env, actions[: max(1, steps // 10)])
    names = list(sides)
    for r in range(repeats + 2):  # the two last repeats: ours only (the thread ratio)
        for k in names if r % 2 == 0 else names[::-1]:
            if r < repeats or k.startswith("generalist"):
                times[k].append(run_vec(sides[k], actions))
    for env in sides.values():
        env.close()
    env_steps = steps * n
    rate = {k: env_steps / best([w for w, _ in v]) for k, v in times.items()}
    cpu = {k: env_steps / best([c for _, c in v]) for k, v in times.items()}
    out: Dict[str, Any] = {"envs": n, "vector_steps": steps, "repeats": repeats}
    out["t1_over_gymnasium_cpu"] = cpu["generalist_t1"] / cpu["gymnasium_sync"]
    out.update({f"{k}_steps_per_s": v for k, v in rate.items()})
    out["t1_over_gymnasium"] = rate["generalist_t1"] / rate["gymnasium_sync"]
    out["t2_over_gymnasium"] = rate["generalist_t2"] / rate["gymnasium_sync"]
    out["t2_over_t1"] = rate["generalist_t2"] / rate["generalist_t1"]
    if "gymnasium_numpy" in rate:
        out["t1_over_gymnasium_numpy"] = rate["generalist_t1"] / rate["gymnasium_numpy"]
        out["t2_over_gymnasium_numpy"] = rate["generalist_t2"] / rate["gymnasium_numpy"]
    return out


# ---------------------------------------------------------------------------------------
# 3. Whole episodes of a population


def python_episodes(task: str, envs: List[gymnasium.Env], pop: np.ndarray, max_steps: int) -> Tuple[np.ndarray, int]:
    """The Evaluator's episodes done in Python: every row of ``pop`` on every env, each
    episode from ``reset(seed=0)`` for at most ``max_steps`` steps. Returns and env steps."""
    layout = generalist.TASKS[task]["network"]
    discrete = generalist.TASKS[task]["discrete"]
    out = np.zeros((len(pop), len(envs)))
    steps = 0
    for i, params in enumerate(pop):
        act = numpy_controller(layout, params)
        for j, env in enumerate(envs):
            obs, _ = env.reset(seed=0)
            total = 0.0
            for _ in range(max_steps):
                a = act(obs)
                obs, r, terminated, truncated, _ = env.step(int(a[0] > 0) if discrete else a)
                total += r
                steps += 1
                if terminated or truncated:
                    break
            out[i, j] = total
    return out, steps


def timed_evaluator(ev: generalist.Evaluator, pop: np.ndarray) -> Tuple[Tuple[float, float], int]:
    before = ev.env_steps
    t0 = now()
    ev(pop)
    return since(t0), ev.env_steps - before


def bench_evaluate(task: str, repeats: int) -> Dict[str, Any]:
    popsize, max_steps = work(EVAL_WORK, task)
    n_params = generalist.Evaluator(task, default_bodies(task, 1)).n_params
    pop = np.random.default_rng(3).uniform(-0.5, 0.5, (popsize, n_params))
    bodies = default_bodies(task)
    gid = gym_id(task)
    gym_envs = [gymnasium.make(gid, max_episode_steps=max_steps) for _ in bodies]
    evs = {
        t: generalist.Evaluator(task, bodies, options="gymnasium", max_steps=max_steps, threads=t) for t in (1, 2)
    }
    # Same work: the returns of both loops (float64 actions; the episodes agree to rounding).
    py_returns, py_steps = python_episodes(task, gym_envs, pop, max_steps)
    ours = evs[1](pop)
    agree = float(np.max(np.abs(ours - py_returns) / np.maximum(1.0, np.abs(py_returns))))
    times: Dict[str, List[Tuple[float, float]]] = {"python": [], "t1": [], "t2": []}
    steps: Dict[str, int] = {"python": py_steps}
    # The Python loop is slow: fewer repeats of it; the Evaluator's calls are cheap, and more
    # repeats of them steady the thread ratio on a shared machine.
    for r in range(repeats + 4):
        order = ["python", "t1", "t2"] if r % 2 == 0 else ["t2", "t1", "python"]
        if r >= repeats:
            order.remove("python")
        for k in order:
            if k == "python":
                t0 = now()
                python_episodes(task, gym_envs, pop, max_steps)
                times[k].append(since(t0))
            else:
                dt, s = timed_evaluator(evs[int(k[1])], pop)
                times[k].append(dt)
                steps[k] = s
    for e in gym_envs:
        e.close()
    rate = {k: steps[k] / best([w for w, _ in v]) for k, v in times.items()}
    cpu = {k: steps[k] / best([c for _, c in v]) for k, v in times.items()}
    # 16 different bodies (episode lengths differ): threads 2 over threads 1.
    grid = grid_bodies(task)
    gevs = {t: generalist.Evaluator(task, grid, options="gymnasium", max_steps=max_steps, threads=t) for t in (1, 2)}
    gtimes: Dict[int, List[Tuple[float, float]]] = {1: [], 2: []}
    gsteps = 0
    for r in range(repeats + 4):
        for t in (1, 2) if r % 2 == 0 else (2, 1):
            dt, gsteps = timed_evaluator(gevs[t], pop)
            gtimes[t].append(dt)
    grate = {t: gsteps / best([w for w, _ in v]) for t, v in gtimes.items()}
    return {
        "population": popsize,
        "bodies": len(bodies),
        "max_steps": max_steps,
        "episodes": popsize * len(bodies),
        "env_steps": py_steps,
        "evaluator_env_steps": steps["t1"],
        "max_return_difference": agree,
        "python_steps_per_s": rate["python"],
        "t1_steps_per_s": rate["t1"],
        "t2_steps_per_s": rate["t2"],
        "t1_over_python": rate["t1"] / rate["python"],
        "t1_over_python_cpu": cpu["t1"] / cpu["python"],
        "t2_over_python": rate["t2"] / rate["python"],
        "t2_over_t1": rate["t2"] / rate["t1"],
        "grid_env_steps": gsteps,
        "grid_t1_steps_per_s": grate[1],
        "grid_t2_steps_per_s": grate[2],
        "grid_t2_over_t1": grate[2] / grate[1],
    }


# ---------------------------------------------------------------------------------------
# 4. Python-side overhead of the Evaluator


def bench_overhead(task: str, repeats: int) -> Dict[str, Any]:
    popsize, max_steps = work(OVERHEAD_WORK, task)
    bodies = grid_bodies(task)
    out: Dict[str, Any] = {"population": popsize, "bodies": len(bodies), "max_steps": max_steps}
    for threads in (1, 2):
        ev = generalist.Evaluator(task, bodies, max_steps=max_steps, threads=threads)
        pop = np.random.default_rng(4).uniform(-0.5, 0.5, (popsize, ev.n_params))
        ev(pop)  # every worker's envs made once
        ev._native.time_episodes(pop, 1)
        py, native = [], []
        for r in range(repeats):
            if r % 2 == 0:
                t0 = time.perf_counter()
                ev(pop)
                py.append(time.perf_counter() - t0)
                native.append(ev._native.time_episodes(pop, 1)[0])
            else:
                native.append(ev._native.time_episodes(pop, 1)[0])
                t0 = time.perf_counter()
                ev(pop)
                py.append(time.perf_counter() - t0)
        steps_before = ev.env_steps
        ev(pop)
        out[f"t{threads}"] = {
            "python_call_s": best(py),
            "rust_episodes_s": best(native),
            "env_steps_per_call": ev.env_steps - steps_before,
            "overhead": best(py) / best(native) - 1.0,
            # The paired ratios, to show the spread of the noise.
            "overhead_median_paired": float(np.median(np.asarray(py) / np.asarray(native))) - 1.0,
        }
    return out


# ---------------------------------------------------------------------------------------
# Output


def fmt_rate(r: float) -> str:
    return f"{r:,.0f}"


def tables(res: Dict[str, Any]) -> str:
    lines: List[str] = []
    env = res.get("env", {})
    if env:
        lines += [
            "One env from Python, each task's default body (steps/s; best of "
            f"{next(iter(env.values()))['repeats']} interleaved repeats):",
            "",
            "| task | gymnasium id | `gymnasium.make` steps/s | `generalist.make` steps/s | µs/step gym → ours | ours ÷ gym | goal | ours ÷ gym, CPU time |",
            "|---|---|---:|---:|---:|---:|---:|---:|",
        ]
        goals = {"cartpole": 3.0, "biped": 2.0, "ant": 1.1, "walker2d": 1.1}
        for t, r in env.items():
            g = goals.get(t)
            mark = "" if g is None else (f"≥ {g}× ✓" if r["speedup"] >= g else f"≥ {g}× ✗")
            lines.append(
                f"| {t} | {gym_id(t)} | {fmt_rate(r['gymnasium_steps_per_s'])} | {fmt_rate(r['generalist_steps_per_s'])} "
                f"| {r['gymnasium_us']:.2f} → {r['generalist_us']:.2f} | **{r['speedup']:.2f}×** | {mark} | {r['speedup_cpu']:.2f}× |"
            )
        lines += [
            "",
            "Where a step's time goes (µs per step, same run): the simulator alone — our native env "
            "(`_native.step`, no Python layer) and, for MuJoCo, Gymnasium's model stepped by the `mujoco` "
            "wheel directly — and the Python layers each side adds on top of it:",
            "",
            "| task | ours: native step | ours: Python layers | gym: `mujoco` wheel alone | gym: Python layers "
            "| native ÷ wheel | MuJoCo builds alone, gym's model: ours ÷ wheel |",
            "|---|---:|---:|---:|---:|---:|---:|",
        ]
        for t, r in env.items():
            w = r.get("wheel_us")
            wcol = "—" if w is None else f"{w:.2f}"
            glayers = "—" if w is None else f"{r['gymnasium_us'] - w:.2f}"
            ratio = "—" if w is None else f"{r['native_us'] / w:.2f}×"
            e = r.get("engines") or {}
            eng = "—" if not e else f"{e['native_lib_us']:.1f} ÷ {e['wheel_us']:.1f} µs = {e['native_lib_over_wheel']:.2f}×"
            lines.append(
                f"| {t} | {r['native_us']:.2f} | {r['generalist_us'] - r['native_us']:.2f} | {wcol} | {glayers} "
                f"| {ratio} | {eng} |"
            )
        libs = {(r["engines"]["native_lib"], r["engines"]["wheel"]) for r in env.values() if r.get("engines")}
        for ours_lib, wheel in libs:
            lines += ["", f"(MuJoCo builds: ours is {ours_lib}; Gymnasium's is the {wheel}; one `mj_step`, zero controls.)"]
        lines.append("")
    vec = res.get("vector", {})
    if vec:
        lines += [
            "16 envs of the default body, vector steps with autoreset (env steps/s):",
            "",
            "| task | gym `SyncVectorEnv` | `make_vec` threads=1 | `make_vec` threads=2 | t1 ÷ gym | t2 ÷ gym | t2 ÷ t1 |",
            "|---|---:|---:|---:|---:|---:|---:|",
        ]
        for t, r in vec.items():
            lines.append(
                f"| {t} | {fmt_rate(r['gymnasium_sync_steps_per_s'])} | {fmt_rate(r['generalist_t1_steps_per_s'])} "
                f"| {fmt_rate(r['generalist_t2_steps_per_s'])} | {r['t1_over_gymnasium']:.2f}× "
                f"| {r['t2_over_gymnasium']:.2f}× | **{r['t2_over_t1']:.2f}×** |"
            )
        for t, r in vec.items():
            if "gymnasium_numpy_steps_per_s" in r:
                lines.append("")
                lines.append(
                    f"{t}: Gymnasium's own numpy-vectorised env (`make_vec(..., vectorization_mode="
                    f"\"vector_entry_point\")`) {fmt_rate(r['gymnasium_numpy_steps_per_s'])} env steps/s; "
                    f"`make_vec` threads=1 is {r['t1_over_gymnasium_numpy']:.2f}× that, threads=2 "
                    f"{r['t2_over_gymnasium_numpy']:.2f}×."
                )
        lines.append("")
    ev = res.get("evaluate", {})
    if ev:
        lines += [
            "Whole episodes of a population on 16 bodies (env steps/s; the Python loop: 16 gymnasium envs, "
            "`reset(seed=0)`, the reference network in numpy):",
            "",
            "| task | population × bodies, step cap | env steps | returns agree to | Python loop | `Evaluator` threads=1 "
            "| threads=2 | t1 ÷ Python | t2 ÷ Python | t2 ÷ t1 | 16 different bodies: t2 ÷ t1 |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for t, r in ev.items():
            lines.append(
                f"| {t} | {r['population']} × {r['bodies']}, {r['max_steps']} | {r['env_steps']:,} "
                f"| {r['max_return_difference']:.0e} | {fmt_rate(r['python_steps_per_s'])} "
                f"| {fmt_rate(r['t1_steps_per_s'])} | {fmt_rate(r['t2_steps_per_s'])} | {r['t1_over_python']:.1f}× "
                f"| {r['t2_over_python']:.1f}× | **{r['t2_over_t1']:.2f}×** | **{r['grid_t2_over_t1']:.2f}×** |"
            )
        lines.append("")
    oh = res.get("overhead", {})
    if oh:
        lines += [
            "Python side of `Evaluator.__call__` over the Rust evaluator alone, same evaluator, same episodes "
            "(16 different bodies, paper options):",
            "",
            "| task | population × bodies, step cap | env steps a call | threads | Rust episodes | Python call | overhead (best) | overhead (median of pairs) |",
            "|---|---|---:|---:|---:|---:|---:|---:|",
        ]
        for t, r in oh.items():
            cap = r["max_steps"] if r["max_steps"] is not None else "task's"
            for th in (1, 2):
                o = r[f"t{th}"]
                lines.append(
                    f"| {t} | {r['population']} × {r['bodies']}, {cap} | {o['env_steps_per_call']:,} | {th} "
                    f"| {o['rust_episodes_s'] * 1e3:.3f} ms | {o['python_call_s'] * 1e3:.3f} ms "
                    f"| **{o['overhead'] * 100:+.2f} %** | {o['overhead_median_paired'] * 100:+.2f} % |"
                )
        lines.append("")
    return "\n".join(lines)


def main(argv: Sequence[str] = ()) -> Dict[str, Any]:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tasks", default=",".join(TASKS), help="comma-separated tasks (default: every task)")
    p.add_argument("--only", default="env,vector,evaluate,overhead", help="which measurements (comma-separated)")
    p.add_argument("--quick", action="store_true", help="a quarter of the steps, fewer repeats")
    p.add_argument("--repeats", type=int, default=None, help="interleaved repeats (default 5; 3 with --quick)")
    p.add_argument("--json", default=None, help="also write the JSON object to this file")
    a = p.parse_args(list(argv))
    tasks = [generalist.envs.task_info(t)["name"] for t in a.tasks.split(",") if t]
    only = set(a.only.split(","))
    repeats = a.repeats or (3 if a.quick else 5)
    scale = 4 if a.quick else 1
    import mujoco

    res: Dict[str, Any] = {
        "date": time.strftime("%Y-%m-%d"),
        "machine": {"cpus": os.cpu_count(), "load_1min_at_start": os.getloadavg()[0], "python": platform.python_version()},
        "versions": {
            "generalist": generalist.__version__,
            "gymnasium": gymnasium.__version__,
            "numpy": np.__version__,
            "mujoco": mujoco.__version__,
        },
    }
    t_start = time.perf_counter()
    if "env" in only:
        res["env"] = {}
        for t in tasks:
            print(f"== env {t}", file=sys.stderr, flush=True)
            res["env"][t] = bench_env(t, work(ENV_STEPS, t) // scale, repeats)
    if "vector" in only:
        res["vector"] = {}
        for t in tasks:
            print(f"== vector {t}", file=sys.stderr, flush=True)
            res["vector"][t] = bench_vector(t, max(10, work(VEC_STEPS, t) // scale), repeats)
    if "evaluate" in only:
        res["evaluate"] = {}
        for t in tasks:
            print(f"== evaluate {t}", file=sys.stderr, flush=True)
            res["evaluate"][t] = bench_evaluate(t, max(2, repeats - 2))
    if "overhead" in only:
        res["overhead"] = {}
        for t in tasks:
            print(f"== overhead {t}", file=sys.stderr, flush=True)
            res["overhead"][t] = bench_overhead(t, 4 * repeats if t == "cartpole" else repeats)
    res["machine"]["load_1min_at_end"] = os.getloadavg()[0]
    res["wall_s"] = time.perf_counter() - t_start
    print(tables(res))
    print(
        f"(load average {res['machine']['load_1min_at_start']:.1f} at the start, "
        f"{res['machine']['load_1min_at_end']:.1f} at the end, {os.cpu_count()} cores; {res['wall_s']:.0f} s)"
    )
    print()
    line = json.dumps(res)
    if a.json:
        with open(a.json, "w") as f:
            f.write(line + "\n")
    print(line)
    return res


if __name__ == "__main__":
    main(sys.argv[1:])
