"""Envs pickle and deep-copy: the copy has the same task, body, options and generators and
stands where the original stands — mid-episode too, its episode replayed natively — so the
next reset/step sequence of each is the same; a replay that does not come back raises."""
import copy
import pickle

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import generalist

TASKS = generalist.tasks()
COPIES = {"pickle": lambda e: pickle.loads(pickle.dumps(e)), "deepcopy": copy.deepcopy}


def actions(space, rng, steps):
    return [space.sample() if isinstance(space, gymnasium.spaces.Discrete) else rng.uniform(-1, 1, space.shape)
            for _ in range(steps)]


def same(x, y):
    x, y = np.asarray(x), np.asarray(y)
    return x.dtype == y.dtype and np.array_equal(x, y, equal_nan=x.dtype.kind == "f")


def same_steps(a, b):
    for x, y in zip(a, b):
        if isinstance(x, dict):
            assert x.keys() == y.keys() and all(same(x[k], y[k]) for k in x if not isinstance(x[k], (dict, np.ndarray)) or getattr(x[k], "dtype", None) != object)
        else:
            assert same(x, y)


def play(env, acts, reset_after):
    """Step `acts`, resetting (without a seed: from the env's generator) where an episode ends
    and after step `reset_after`: what the env gives."""
    out = []
    for t, a in enumerate(acts):
        o, r, term, trunc, info = env.step(a)
        out.append((o, r, term, trunc))
        if term or trunc or t == reset_after:
            out.append(env.reset())
    return out


@pytest.mark.parametrize("how", list(COPIES))
@pytest.mark.parametrize("task", TASKS)
def test_a_single_env_copied_mid_episode_goes_on_as_the_original(task, how):
    body = tuple(p["default"] * 1.1 for p in generalist.spaces(task)["paper"])
    env = generalist.make(task, body, max_episode_steps=40)
    env.action_space.seed(0)
    rng = np.random.default_rng(1)
    env.reset(seed=6)
    for a in actions(env.action_space, rng, 7):
        env.step(a)
    twin = COPIES[how](env)
    assert twin.unwrapped.body == env.unwrapped.body and twin.unwrapped.task == task
    assert twin.unwrapped._args == env.unwrapped._args
    assert twin.unwrapped.np_random.bit_generator.state == env.unwrapped.np_random.bit_generator.state
    assert twin.unwrapped._native is not env.unwrapped._native
    acts = actions(env.action_space, rng, 60)
    a, b = play(env, acts, 20), play(twin, acts, 20)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        for u, v in zip(x, y):
            assert same(u, v) if not isinstance(u, dict) else u == v


def test_a_biped_is_copied_in_its_first_episode_only():
    """Its Box2D world lives on from episode to episode, as Gymnasium's does: a copy after the
    second reset is refused rather than made different."""
    env = generalist.make("biped").unwrapped
    env.reset(seed=0)
    env.step(np.zeros(4))
    assert same(copy.deepcopy(env).step(np.ones(4))[0], env.step(np.ones(4))[0])
    env.reset()
    with pytest.raises(generalist.SimulationError, match="2 episodes"):
        pickle.dumps(env)


def test_a_copy_before_any_reset_and_a_copy_that_needs_a_reset_are_that_too():
    env = generalist.make("hopper", (0.3, 0.4)).unwrapped
    fresh = copy.deepcopy(env)
    assert same(fresh.reset(seed=2)[0], env.reset(seed=2)[0])
    env.body = (0.35, 0.4)
    held = pickle.loads(pickle.dumps(env))
    assert held.body == (0.35, 0.4)
    with pytest.raises(generalist.ResetNeededError):
        held.step(np.zeros(3))


def test_a_copy_keeps_the_options_of_a_run_without_its_directory(tmp_path, cartpole_run):
    env = generalist.make("cartpole", (0.5, 1.0), options=cartpole_run).unwrapped
    env.reset(seed=0)
    env.step(1)
    twin = pickle.loads(pickle.dumps(env))
    assert twin._args["options"] == env._args["options"] and not twin.gymnasium_variant
    assert same(twin.step(0)[0], env.step(0)[0])


def vector(task, mode, **kw):
    p1, p2 = (p["span"] for p in generalist.spaces(task)["paper"])
    bodies = [(p1[0] + (p1[1] - p1[0]) * 0.04 * k, p2[0] + (p2[1] - p2[0]) * 0.02 * k) for k in range(4)]
    return generalist.make_vec(task, bodies, max_episode_steps=9, autoreset_mode=mode, **kw)


def vector_play(env, acts, reset_at=None):
    """Step `acts` (with autoreset disabled, resetting the ended envs by mask first), and
    reset envs 1 and 3 by mask after step `reset_at`: the steps."""
    out = []
    for t, a in enumerate(acts):
        if env.autoreset_mode == AutoresetMode.DISABLED and out and (out[-1][2] | out[-1][3]).any():
            env.reset(options={"reset_mask": out[-1][2] | out[-1][3]})
        out.append(env.step(a))
        if t == reset_at:
            env.reset(options={"reset_mask": np.array([False, True, False, True])})
    return out


def twin_of(env, how):
    twin = COPIES[how](env)
    assert twin.bodies == env.bodies and twin._args == env._args and twin.metadata == env.metadata
    assert twin._native.generators() == env._native.generators()
    assert twin._native is not env._native
    return twin


@pytest.mark.parametrize("how", list(COPIES))
@pytest.mark.parametrize("mode", list(AutoresetMode), ids=[m.value for m in AutoresetMode])
@pytest.mark.parametrize("task", TASKS)
def test_a_vector_env_copied_mid_run_goes_on_as_the_original(task, mode, how):
    """Copied after 5 steps (episodes under way) and again once episodes ended in some envs
    (under NEXT_STEP their restart owed), each copy steps as the original, reset for reset.
    The Biped's second copy is refused: its envs have started a second episode, and their
    Box2D worlds carry state of the first that no replay of the second makes again."""
    env = vector(task, mode, threads=2)
    env.reset(seed=3)
    env.action_space.seed(5)
    acts = [env.action_space.sample() for _ in range(60)]
    if task == "walker2d":
        acts[2][1, 0] = np.nan  # an unstable episode, ended and owed its restart
    vector_play(env, acts[:5])
    first = twin_of(env, how)
    steps = vector_play(env, acts[5:20])
    assert any((s[2] | s[3]).any() for s in steps)
    if task == "biped":
        with pytest.raises(generalist.SimulationError, match=r"env \d: .*Box2D world"):
            COPIES[how](env)
        second = None
    else:
        second = twin_of(env, how)
    ours = vector_play(env, acts[20:], reset_at=13)
    if second is not None:
        for x, y in zip(ours, vector_play(second, acts[20:], reset_at=13)):
            same_steps(x, y)
    for x, y in zip(vector_play(first, acts[5:20]), steps):
        same_steps(x, y)
    for x, y in zip(vector_play(first, acts[20:], reset_at=13), ours):
        same_steps(x, y)
    assert same(env.reset(seed=1)[0], first.reset(seed=1)[0])


def test_a_vector_copy_carries_new_bodies_and_their_owed_reset():
    env = vector("hopper", AutoresetMode.NEXT_STEP)
    env.reset(seed=0)
    env.step(np.zeros((4, 3)))
    env.set_attr("body", [(0.3, 0.4)] * 4)
    twin = copy.deepcopy(env)
    assert twin.bodies == [[0.3, 0.4]] * 4
    with pytest.raises(generalist.ResetNeededError):
        twin.step(np.zeros((4, 3)))
    assert same(twin.reset(seed=2)[0], env.reset(seed=2)[0])


def test_gymnasium_make_vec_envs_pickle_with_their_spec():
    env = gymnasium.make_vec("generalist/Ant-v0", 2)
    env.reset(seed=0)
    env.step(np.zeros((2, 8)))
    twin = pickle.loads(pickle.dumps(env))
    assert twin.spec == env.spec
    assert same(twin.step(np.ones((2, 8)) * 0.1)[0], env.step(np.ones((2, 8)) * 0.1)[0])


def test_a_replay_that_does_not_come_back_raises_rather_than_giving_another_env():
    env = generalist.make("walker2d", (0.3, 0.3)).unwrapped
    env.reset(seed=0)
    env.step(np.full(6, 0.5))
    state = env.__getstate__()
    start, draws, acts, obs = state["_snapshot"]
    state["_snapshot"] = (start, draws, [a * 0.5 for a in acts], obs)  # not the steps taken
    twin = generalist.GeneralistEnv.__new__(generalist.GeneralistEnv)
    with pytest.raises(generalist.SimulationError, match="another state"):
        twin.__setstate__(state)
    vec = vector("walker2d", AutoresetMode.NEXT_STEP)
    vec.reset(seed=0)
    vec.step(np.full((4, 6), 0.5))
    state = vec.__getstate__()
    started, needs, draws, acts, rng, obs = state["_snapshot"][2]
    state["_snapshot"][2] = (started, needs, draws, [0.0] * len(acts), rng, obs)
    twin = generalist.GeneralistVectorEnv.__new__(generalist.GeneralistVectorEnv)
    with pytest.raises(generalist.SimulationError, match="env 2"):
        twin.__setstate__(state)
