"""The rest of `gymnasium.vector.VectorEnv` on `generalist.make_vec`: every AutoresetMode and
`reset_mask` (with Gymnasium's SyncVectorEnv over the single envs as the oracle, same seeds),
`render`, `call`/`get_attr`/`set_attr`, `gymnasium.make_vec` through each id's
`vector_entry_point`."""
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import generalist

TASKS = generalist.tasks()
MODES = list(AutoresetMode)
STEPS = 12  # the step limit: every env's episode is truncated within a run


def four_bodies(task):
    """4 bodies of `task` in the first tenth of its paper space's span."""
    p1, p2 = (p["span"] for p in generalist.spaces(task)["paper"])
    at = lambda span, k: span[0] + (span[1] - span[0]) * 0.03 * k
    return [(at(p1, k), at(p2, 3 - k)) for k in range(4)]


def sync(task, bodies, mode, **kw):
    return SyncVectorEnv(
        [lambda b=b: generalist.make(task, b, max_episode_steps=STEPS, **kw) for b in bodies],
        autoreset_mode=mode,
    )


def actions_of(env, rng, steps):
    n = env.num_envs
    if isinstance(env.single_action_space, gymnasium.spaces.Discrete):
        return rng.integers(0, 2, (steps, n))
    return rng.uniform(-1, 1, (steps, n) + env.single_action_space.shape)


def same(x, y):
    """Equal arrays of the same dtype, NaN equal to NaN (an unstable env's reward)."""
    x, y = np.asarray(x), np.asarray(y)
    return x.dtype == y.dtype and np.array_equal(x, y, equal_nan=x.dtype.kind == "f")


def same_infos(a, b, where=""):
    """Infos equal as SyncVectorEnv builds them: the same keys, masks and arrays (object
    arrays of final observations compared row by row)."""
    assert a.keys() == b.keys(), f"{where}: info keys {sorted(a)} != {sorted(b)}"
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, dict):
            same_infos(x, y, f"{where}.{k}")
        elif isinstance(x, np.ndarray) and x.dtype == object:
            assert len(x) == len(y)
            for u, v in zip(x, y):
                assert (u is None and v is None) or same(u, v), f"{where}.{k}"
        else:
            assert same(x, y), f"{where}.{k}"


def run_both(native, oracle, actions, seed, reset_every=None):
    """Step both envs alike; with autoreset disabled, reset the ended envs by their mask (and
    also, every `reset_every` steps, a mask of two envs with new seeds). Returns the number
    of episodes that ended."""
    o1, i1 = native.reset(seed=seed)
    o2, i2 = oracle.reset(seed=seed)
    assert same(o1, o2)
    same_infos(i1, i2, "reset")
    ended = 0
    last = None
    for t, a in enumerate(actions):
        mask = None
        if native.metadata["autoreset_mode"] == AutoresetMode.DISABLED and last is not None and last.any():
            mask = last
        if reset_every and t % reset_every == reset_every - 1:
            extra = np.zeros(native.num_envs, dtype=bool)
            extra[[1, 2]] = True
            mask = extra if mask is None else mask | extra
        if mask is not None:
            seeds = [seed + 100 + t + i if i in (1, 2) else None for i in range(native.num_envs)]
            o1, i1 = native.reset(seed=seeds, options={"reset_mask": mask.copy()})
            o2, i2 = oracle.reset(seed=seeds, options={"reset_mask": mask.copy()})
            assert same(o1, o2), f"step {t}: observations after reset_mask {mask}"
            same_infos(i1, i2, f"step {t} reset")
        got, want = native.step(a), oracle.step(a)
        for g, w, what in zip(got[:4], want[:4], ["observations", "rewards", "terminations", "truncations"]):
            assert same(g, w), f"step {t}: {what} differ from SyncVectorEnv's"
        same_infos(got[4], want[4], f"step {t}")
        last = got[2] | got[3]
        ended += int(last.sum())
    return ended


@pytest.mark.parametrize("mode", MODES, ids=[m.value for m in MODES])
@pytest.mark.parametrize("task", TASKS)
def test_every_autoreset_mode_steps_as_sync_vector_env(task, mode):
    bodies = four_bodies(task)
    native = generalist.make_vec(task, bodies, max_episode_steps=STEPS, autoreset_mode=mode, threads=2)
    oracle = sync(task, bodies, mode)
    assert native.metadata == oracle.metadata
    assert native.metadata["autoreset_mode"] is mode
    rng = np.random.default_rng(7)
    actions = actions_of(native, rng, 40)
    if task == "walker2d":
        actions[5, 1, 0] = np.nan  # env 1 goes unstable: its infos (final_info under SAME_STEP)
    ended = run_both(native, oracle, actions, seed=11)
    assert ended >= 4, "too few episodes ended: autoreset untested"


@pytest.mark.parametrize("mode", MODES, ids=[m.value for m in MODES])
@pytest.mark.parametrize("task", ["cartpole", "biped", "ant"])
def test_reset_mask_resets_exactly_the_masked_envs_as_sync_vector_env(task, mode):
    """Two envs reset by mask with new seeds every 5 steps, the others going on: Ant's starts
    are drawn by numpy in Python, CartPole's and the Biped's natively."""
    bodies = four_bodies(task)
    native = generalist.make_vec(task, bodies, max_episode_steps=STEPS, autoreset_mode=mode)
    oracle = sync(task, bodies, mode)
    actions = actions_of(native, np.random.default_rng(3), 30)
    run_both(native, oracle, actions, seed=5, reset_every=5)


def test_a_reset_mask_is_checked_as_sync_vector_env_checks_it():
    env = generalist.make_vec("cartpole", four_bodies("cartpole"))
    env.reset(seed=0)
    bad = [
        ([True, False, True, False], TypeError, "numpy array"),
        (np.ones(3, dtype=bool), ValueError, r"shape \(3,\)"),
        (np.ones((4, 1), dtype=bool), ValueError, "shape"),
        (np.ones(4, dtype=int), TypeError, "dtype"),
        (np.zeros(4, dtype=bool), ValueError, "no True"),
    ]
    for mask, cls, says in bad:
        with pytest.raises(cls, match=says) as e:
            env.reset(options={"reset_mask": mask})
        assert isinstance(e.value, generalist.Error)
    with pytest.raises(generalist.ArgumentError, match="unknown reset options"):
        env.reset(options={"reset_mask": np.ones(4, dtype=bool), "low": -0.1})
    with pytest.raises(generalist.ArgumentError, match="unknown reset options"):
        env.reset(options={"low": -0.1})
    with pytest.raises(generalist.ArgumentTypeError):
        env.reset(options=[("reset_mask", np.ones(4, dtype=bool))])
    options = {"reset_mask": np.array([True, False, False, False])}
    env.reset(options=options)
    assert "reset_mask" in options, "the caller's options are left as they were"


def test_an_env_that_must_be_reset_refuses_to_step():
    """Never reset, or with autoreset disabled an episode that ended: ResetNeededError (a
    RuntimeError), until a reset (by mask) starts it."""
    env = generalist.make_vec("cartpole", four_bodies("cartpole"), autoreset_mode="Disabled", max_episode_steps=3)
    with pytest.raises(generalist.ResetNeededError, match="reset"):
        env.step(np.zeros(4, dtype=int))
    env.reset(seed=0)
    for _ in range(3):
        _, _, term, trunc, _ = env.step(np.zeros(4, dtype=int))
    assert trunc.all()
    with pytest.raises(RuntimeError, match=r"envs \[0, 1, 2, 3\]"):
        env.step(np.zeros(4, dtype=int))
    env.reset(options={"reset_mask": np.array([True, True, False, True])})
    with pytest.raises(generalist.ResetNeededError, match=r"envs \[2\]"):
        env.step(np.zeros(4, dtype=int))
    env.reset(options={"reset_mask": np.array([False, False, True, False])})
    env.step(np.zeros(4, dtype=int))
    with pytest.raises(generalist.ArgumentError, match="autoreset_mode"):
        generalist.make_vec("cartpole", four_bodies("cartpole"), autoreset_mode="next")


@pytest.mark.parametrize("task", ["cartpole", "biped", "hopper"])
def test_render_gives_every_envs_frame_as_sync_vector_env(task):
    bodies = four_bodies(task)[:3]
    native = generalist.make_vec(task, bodies, render_mode="rgb_array", render_size=(64, 48), max_episode_steps=STEPS)
    oracle = sync(task, bodies, AutoresetMode.NEXT_STEP, render_mode="rgb_array", render_size=(64, 48))
    assert native.render_mode == oracle.render_mode == "rgb_array"
    native.reset(seed=2)
    oracle.reset(seed=2)
    for a in actions_of(native, np.random.default_rng(0), 6):
        native.step(a)
        oracle.step(a)
    got, want = native.render(), oracle.render()
    assert isinstance(got, tuple) and len(got) == 3
    for g, w in zip(got, want):
        assert g.shape == (48, 64, 3) and g.dtype == np.uint8
        assert np.array_equal(g, w), "a frame differs from the single env's"
    assert not np.array_equal(got[0], got[2]), "the envs' bodies differ, and so should their pictures"
    assert native.call("render")[1].shape == (48, 64, 3)


def test_render_without_a_render_mode_warns_and_gives_none_per_env():
    env = generalist.make_vec("cartpole", four_bodies("cartpole"))
    env.reset(seed=0)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert env.render() == (None,) * 4
    assert any("render_mode" in str(x.message) for x in w)


def test_get_attr_and_call_reach_each_env_as_sync_vector_env():
    bodies = four_bodies("walker2d")
    native = generalist.make_vec("walker2d", bodies)
    oracle = sync("walker2d", bodies, AutoresetMode.NEXT_STEP)
    native.reset(seed=4)
    oracle.reset(seed=4)
    a = actions_of(native, np.random.default_rng(1), 1)[0]
    native.step(a)
    oracle.step(a)
    for name in ["task", "body", "space", "dt", "render_mode", "metadata", "observation_space", "action_space"]:
        assert native.get_attr(name) == oracle.get_attr(name), name
    assert native.get_attr("body") == tuple(tuple(b) for b in bodies)
    assert native.call("pose") == oracle.call("pose")
    assert set(generalist.vector.ENV_ATTRIBUTES) >= {"task", "body", "pose", "render"}
    with pytest.raises(generalist.EnvAttributeError, match="no attribute 'nope'") as e:
        native.get_attr("nope")
    assert isinstance(e.value, AttributeError)
    with pytest.raises(AttributeError):
        native.call("nope", 1)


def test_set_attr_gives_new_bodies_as_sync_vector_env():
    """One body per env (a list) or one for all (an array); the changed envs must be reset,
    then step as SyncVectorEnv's single envs given the same bodies."""
    task = "hopper"
    bodies = four_bodies(task)
    native = generalist.make_vec(task, bodies, max_episode_steps=STEPS)
    oracle = sync(task, bodies, AutoresetMode.NEXT_STEP)
    native.reset(seed=1)
    oracle.reset(seed=1)
    new = list(reversed(bodies))
    native.set_attr("body", new)
    oracle.set_attr("body", new)
    assert native.get_attr("body") == oracle.get_attr("body") == tuple(tuple(b) for b in new)
    assert native.bodies == [list(b) for b in new]
    a = actions_of(native, np.random.default_rng(2), 30)
    with pytest.raises(generalist.ResetNeededError):
        native.step(a[0])
    with pytest.raises(generalist.ResetNeededError):
        oracle.step(a[0])
    run_both(native, oracle, a, seed=8)
    one = np.array(bodies[1])
    native.set_attr("body", one)
    assert native.get_attr("body") == (tuple(one),) * 4


def test_set_attr_refuses_what_cannot_be_set_and_changes_nothing():
    bodies = four_bodies("walker2d")
    env = generalist.make_vec("walker2d", bodies)
    env.reset(seed=0)
    for name in ["task", "dt", "bodies", "nope"]:
        with pytest.raises(generalist.EnvAttributeError, match="set_attr sets only body"):
            env.set_attr(name, 1)
    with pytest.raises(generalist.ArgumentError, match="3 values for 4 envs"):
        env.set_attr("body", [(0.3, 0.3)] * 3)
    with pytest.raises(generalist.BodyError, match="env 2"):
        env.set_attr("body", [(0.3, 0.3), (0.3, 0.3), (-5.0, 0.3), (0.3, 0.3)])
    with pytest.raises(generalist.BodyError):
        env.set_attr("body", (0.3, 0.3, 0.3, 0.3))  # a tuple is one value per env, as Gymnasium takes it
    assert env.bodies == [list(b) for b in bodies], "a refused set_attr changed a body"
    env.step(np.zeros((4, 6)))  # and no env needs a reset


def test_a_single_envs_body_can_be_set_and_then_needs_a_reset():
    env = generalist.make("walker2d", (0.3, 0.3))
    env.reset(seed=0)
    env.unwrapped.body = (0.35, 0.25)
    assert env.unwrapped.body == (0.35, 0.25)
    with pytest.raises(generalist.ResetNeededError):
        env.step(np.zeros(6))
    got = env.reset(seed=3)[0]
    want = generalist.make("walker2d", (0.35, 0.25)).reset(seed=3)[0]
    assert np.array_equal(got, want)
    with pytest.raises(generalist.BodyError):
        env.unwrapped.body = (0.35,)
    assert env.unwrapped.body == (0.35, 0.25)


@pytest.mark.parametrize("env_id", list(generalist.ENV_IDS.values()))
def test_gymnasium_make_vec_gives_the_native_vector_env_for_every_id(env_id):
    env = gymnasium.make_vec(env_id, 3)
    assert isinstance(env, generalist.GeneralistVectorEnv) and env.num_envs == 3
    assert env.spec.id == env_id and env.spec.kwargs["vectorization_mode"] == "vector_entry_point"
    task = env.task
    assert env.max_episode_steps == generalist.TASKS[task]["max_episode_steps"]
    assert env.bodies == [generalist.TASKS[task]["default_body"]] * 3
    sync_env = gymnasium.make_vec(env_id, 3, vectorization_mode="sync")
    assert isinstance(sync_env, SyncVectorEnv)
    actions = actions_of(env, np.random.default_rng(0), 8)
    o1, _ = env.reset(seed=1)
    o2, _ = sync_env.reset(seed=1)
    assert np.array_equal(o1, o2)
    for a in actions:
        for g, w in zip(env.step(a)[:4], sync_env.step(a)[:4]):
            assert np.array_equal(g, w)


def test_gymnasium_make_vec_passes_bodies_and_options_to_the_native_env():
    bodies = four_bodies("ant")
    env = gymnasium.make_vec("generalist/Ant-v0", 4, bodies=bodies, autoreset_mode=AutoresetMode.SAME_STEP)
    assert env.bodies == [list(b) for b in bodies]
    assert env.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    one = gymnasium.make_vec("generalist/Hopper-v0", 2, body=(0.3, 0.4), max_episode_steps=7, threads=1)
    assert one.bodies == [[0.3, 0.4]] * 2 and one.max_episode_steps == 7
    with pytest.raises(generalist.ArgumentError, match="2 bodies for num_envs=3"):
        gymnasium.make_vec("generalist/Hopper-v0", 3, bodies=bodies[:2])
    with pytest.raises(generalist.ArgumentError, match="not both"):
        gymnasium.make_vec("generalist/Hopper-v0", 2, body=(0.3, 0.4), bodies=bodies[:2])
    with pytest.raises(TypeError):
        gymnasium.make_vec("generalist/Hopper-v0", 2, thread=2)  # a misspelt argument is refused
    s = gymnasium.make_vec("generalist/Hopper-v0", 2, vectorization_mode="sync", body=(0.3, 0.4))
    assert s.get_attr("body") == ((0.3, 0.4),) * 2


def test_gymnasium_make_vec_async_runs_the_single_envs_in_processes():
    env = gymnasium.make_vec("generalist/CartPole-v0", 2, vectorization_mode="async", body=(0.2, 0.7))
    try:
        assert isinstance(env, gymnasium.vector.AsyncVectorEnv)
        native = generalist.make_vec("cartpole", [(0.2, 0.7)] * 2, max_episode_steps=500)
        o1, _ = env.reset(seed=9)
        o2, _ = native.reset(seed=9)
        assert np.array_equal(o1, o2)
        for _ in range(5):
            a = np.array([1, 0])
            assert np.array_equal(env.step(a)[0], native.step(a)[0])
    finally:
        env.close()


@pytest.mark.parametrize("task", ["ant", "hopper"])
def test_an_int_seed_with_a_reset_mask_seeds_the_masked_envs_as_sync_vector_env(task):
    """`seed=s` with a mask: env i (masked) is seeded s + i, the others keep their generators
    and their episodes."""
    bodies = four_bodies(task)
    native = generalist.make_vec(task, bodies, max_episode_steps=STEPS)
    oracle = sync(task, bodies, AutoresetMode.NEXT_STEP)
    native.reset(seed=0)
    oracle.reset(seed=0)
    acts = actions_of(native, np.random.default_rng(6), 20)
    for t, a in enumerate(acts):
        if t in (4, 11):
            mask = np.array([t == 4, True, False, t == 11])
            o1, _ = native.reset(seed=40 + t, options={"reset_mask": mask})
            o2, _ = oracle.reset(seed=40 + t, options={"reset_mask": mask.copy()})
            assert same(o1, o2)
        for g, w in zip(native.step(a)[:4], oracle.step(a)[:4]):
            assert same(g, w), f"step {t}"
