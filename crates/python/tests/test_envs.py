"""`generalist.make`: real Gymnasium envs for any body, equal to Gymnasium's own envs for the
default body and to `generalist rollout` for any body."""
import csv
import subprocess

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import generalist

#: Every task of the package with the Gymnasium env it stands for (the registry's).
GYM = {name: t["gym_id"] for name, t in generalist.TASKS.items()}
#: Largest deviation from Gymnasium allowed, as in the Rust tests: CartPole and the Biped (on
#: pybox2d's Box2D 2.3, the same code as the box2d wheel) are bit for bit; MuJoCo 2.2.2 against
#: the wheel's 2.3.3 differs at 1e-16..1e-13 and is held to 1e-9.
TOL = {name: 1e-9 if t["simulator"] == "MuJoCo" else 0.0 for name, t in generalist.TASKS.items()}


@pytest.mark.parametrize("task", list(GYM))
def test_every_task_is_a_gymnasium_env_that_passes_check_env(task):
    env = generalist.make(task)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.spec.max_episode_steps == gymnasium.spec(GYM[task]).max_episode_steps
    theirs = gymnasium.make(GYM[task])
    assert env.observation_space == theirs.observation_space
    assert env.action_space == theirs.action_space


def test_an_ant_with_other_legs_through_gymnasium_make():
    env = gymnasium.make("generalist/Ant-v0", body=(0.3, 0.6))
    check_env(env.unwrapped, skip_render_check=True)
    assert env.unwrapped.body == (0.3, 0.6)
    default = generalist.make("ant")
    obs, _ = env.reset(seed=0)
    start, _ = default.reset(seed=0)
    # The same start state (gym's torso height, joints at 0): the bodies differ once they move.
    assert np.array_equal(obs, start)
    for _ in range(20):
        obs, *_ = env.step(np.zeros(8))
        start, *_ = default.step(np.zeros(8))
    assert obs.shape == start.shape == (27,)
    assert not np.array_equal(obs, start), "longer legs stand the torso elsewhere"


def episode(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs.astype(np.float64)]
    rewards, flags = [], []
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        out.append(obs.astype(np.float64))
        rewards.append(r)
        flags.append((term, trunc))
        if term or trunc:
            break
    return np.array(out), np.array(rewards), flags


@pytest.mark.parametrize("task", list(GYM))
def test_the_default_body_walks_gymnasiums_own_episodes(task):
    ours = generalist.make(task)
    theirs = gymnasium.make(GYM[task])
    rng = np.random.default_rng(7)
    steps = ours.spec.max_episode_steps
    for seed in (0, 1, 2):
        if task == "cartpole":
            actions = rng.integers(0, 2, steps)
        else:
            # float64 actions: Gymnasium's reward then has no float32 terms (its control cost
            # of a float32 action is summed in float32 under numpy's promotion rules).
            actions = rng.uniform(-1, 1, (steps, ours.action_space.shape[0]))
        o1, r1, f1 = episode(ours, seed, actions)
        o2, r2, f2 = episode(theirs, seed, actions)
        assert f1 == f2, f"{task} seed {seed}: episodes end differently"
        assert len(f1) > 5
        assert np.max(np.abs(o1 - o2)) <= TOL[task], f"{task} seed {seed}: observations differ"
        assert np.max(np.abs(r1 - r2)) <= max(TOL[task], 0.0), f"{task} seed {seed}: rewards differ"


@pytest.mark.parametrize("task", list(GYM))
def test_numpys_seed_0_draws_are_the_authors_reference_start(task):
    """The reference code starts every episode at gym's reset(seed=0) (constants recorded in
    the Rust crate); drawing seed 0 with numpy here gives the same state, bit for bit."""
    drawn, _ = generalist.make(task, options="paper").reset(seed=0)
    reference, _ = generalist.make(task, options="paper", reset="reference").reset(seed=123)
    assert np.array_equal(drawn, reference)
    other, _ = generalist.make(task, options="paper").reset(seed=1)
    assert not np.array_equal(drawn, other)


def rust_rollout(bin, task, body, space, controller, trace):
    subprocess.run(
        [str(bin), "rollout", "--task", task, "--morph", ",".join(repr(v) for v in body), "--space", space,
         "--controller", str(controller), "--trace", str(trace)],
        check=True, capture_output=True, text=True,
    )
    with open(trace, newline="") as f:
        return np.array([float(r["reward"]) for r in csv.DictReader(f)])


@pytest.mark.parametrize(
    "task,body,space",
    [
        ("cartpole", (0.3, 0.9), "paper"),
        ("cartpole", (0.1, 0.5, 2.5), "cart-mass"),
        ("ant", (0.2, 0.4, 0.2, 0.4, 0.2, 0.4, 0.1, 0.4), "per-leg"),
        ("walker2d", (0.3, 0.4), "paper"),
        ("biped", (10.0, 30.0), "paper"),
    ],
)
def test_any_body_equals_generalist_rollout(task, body, space, tmp_path, generalist_bin):
    """A controller acting in the Python env on a body (the authors' options and start) earns
    per step exactly what `generalist rollout` and the library's rollout record."""
    info = generalist.envs.task_info(task)
    layout = info["network"]
    n_params = (layout[0] + 1) * layout[1] + (layout[1] + 1) * layout[2]
    params = np.random.default_rng(11).uniform(-0.5, 0.5, n_params)
    controller = generalist.Controller.from_params(task, params)
    path = tmp_path / "c.json"
    controller.save(path)
    env = generalist.make(task, body, space=space, options="paper", reset="reference")
    obs, _ = env.reset()
    rewards = []
    while True:
        obs, r, term, trunc, _ = env.step(controller.act(obs))
        rewards.append(r)
        if term or trunc:
            break
    lib = generalist.rollout(controller, body, space=space)
    assert lib["steps"] == len(rewards)
    assert lib["reward"] == sum(rewards)
    cli = rust_rollout(generalist_bin, info["name"], body, space, path, tmp_path / "trace.csv")
    assert np.array_equal(cli, np.array(rewards)), "per-step rewards differ from generalist rollout"
    assert np.array_equal(lib["trace"]["reward"].to_numpy(), cli)


@pytest.mark.parametrize("task", list(GYM))
def test_render_draws_the_body_through_the_projects_renderer(task):
    env = generalist.make(task, render_mode="rgb_array", render_size=(64, 48))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8
    assert frame.std() > 0, "a blank picture"
    check_env(env.unwrapped)
