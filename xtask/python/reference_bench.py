"""Per-step cost of the Python reference stack, for `cargo xtask bench --python`.

Times the loop the authors' code runs for every evaluation: the numpy controller of their
nn.py (linear hidden layer, hidden bias input tanh(1), tanh output) computing an action from
the observation, then one step of the Gymnasium environment, resetting on termination. Needs
`pip install gymnasium mujoco box2d`; a task whose package is missing is skipped.

Prints one JSON object: task -> microseconds per step (the minimum over repeats).
"""
import json
import sys
import time

import numpy as np

LAYOUTS = {"cartpole": (4, 20, 1), "biped": (24, 20, 4), "ant": (27, 20, 8), "walker2d": (17, 10, 6)}
IDS = {"cartpole": "CartPole-v1", "biped": "BipedalWalker-v3", "ant": "Ant-v4", "walker2d": "Walker2d-v4"}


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


def make(task):
    import gymnasium as gym

    kwargs = {"healthy_reward": 0.0} if task in ("ant", "walker2d") else {}
    return gym.make(IDS[task], **kwargs).unwrapped


def time_task(task, steps, repeats):
    env = make(task)
    act = controller(LAYOUTS[task], np.random.default_rng(1))
    best = float("inf")
    for _ in range(repeats):
        obs, _ = env.reset(seed=0)
        t0 = time.perf_counter()
        for _ in range(steps):
            a = act(obs)
            if task == "cartpole":
                a = 1 if a[0] > 0 else 0
            obs, _, terminated, _, _ = env.step(a)
            if terminated:
                obs, _ = env.reset(seed=0)
        best = min(best, (time.perf_counter() - t0) / steps * 1e6)
    return best


def main():
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 20000
    out = {}
    for task in LAYOUTS:
        try:
            out[task] = time_task(task, steps, 3)
        except Exception as e:  # a missing optional package
            print(f"skipping {task}: {e}", file=sys.stderr)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
