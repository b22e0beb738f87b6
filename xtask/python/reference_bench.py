"""Per-step cost of the Python reference stack, for `cargo xtask bench --python`.

Times the loop the authors' code runs for every evaluation: the numpy controller of their
nn.py (linear hidden layer, hidden bias input tanh(1), tanh output) computing an action from
the observation, then one step of the Gymnasium environment, resetting on termination. Needs
`pip install gymnasium mujoco box2d`; a task whose package is missing is skipped.

Prints one JSON object: task -> microseconds per step (the minimum over repeats).

    python3 xtask/python/reference_bench.py [--tasks JSON] [STEPS]

`--tasks` is what `cargo xtask bench --python` passes from the registry: an object
`name -> [[inputs, hidden, outputs], gym id, simulator]`. MuJoCo tasks run with healthy reward
0, as the authors configured Ant and Walker2d. Without it, the paper's four tasks.
"""
import json
import sys
import time

import numpy as np

# The paper's four tasks, when no --tasks is given.
TASKS = {
    "cartpole": [[4, 20, 1], "CartPole-v1", "Euler integration in Rust"],
    "biped": [[24, 20, 4], "BipedalWalker-v3", "Box2D"],
    "ant": [[27, 20, 8], "Ant-v4", "MuJoCo"],
    "walker2d": [[17, 10, 6], "Walker2d-v4", "MuJoCo"],
}


def controller(layout, rng):
    n_in, n_hid, n_out = layout
    w0 = rng.uniform(-0.5, 0.5, (n_hid, n_in + 1))
    w1 = rng.uniform(-0.5, 0.5, (n_out, n_hid + 1))

    def act(obs):
        inp = np.ones(n_in + 1)
        inp[1:] = obs
        hidden = np.tanh(np.ones(n_hid + 1))
        hidden[1:] = w0 @ inp
        return np.tanh(w1 @ hidden)

    return act


def make(spec):
    import gymnasium as gym

    _, gym_id, simulator = spec
    kwargs = {"healthy_reward": 0.0} if simulator == "MuJoCo" else {}
    return gym.make(gym_id, **kwargs).unwrapped


def time_task(task, spec, steps, repeats):
    env = make(spec)
    act = controller(spec[0], np.random.default_rng(1))
    discrete = hasattr(env.action_space, "n")
    best = float("inf")
    for _ in range(repeats):
        obs, _ = env.reset(seed=0)
        t0 = time.perf_counter()
        for _ in range(steps):
            a = act(obs)
            if discrete:  # CartPole: the authors' threshold at 0
                a = 1 if a[0] > 0 else 0
            obs, _, terminated, _, _ = env.step(a)
            if terminated:
                obs, _ = env.reset(seed=0)
        best = min(best, (time.perf_counter() - t0) / steps * 1e6)
    return best


def main():
    args = sys.argv[1:]
    tasks = TASKS
    if args[:1] == ["--tasks"]:
        tasks = json.loads(args[1])
        args = args[2:]
    steps = int(args[0]) if args else 20000
    out = {}
    for task, spec in tasks.items():
        try:
            out[task] = time_task(task, spec, steps, 3)
        except Exception as e:  # a missing optional package
            print(f"skipping {task}: {e}", file=sys.stderr)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
