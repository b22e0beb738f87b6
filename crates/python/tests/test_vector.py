"""`generalist.make_vec`: many bodies stepped in native threads, each env exactly the single
env it stands for, with Gymnasium's next-step autoreset."""
import gymnasium
import numpy as np
import pytest

import generalist

def lattice(task):
    """16 bodies of `task`, a 4 x 4 lattice in the first eighth of its paper space's span."""
    p1, p2 = (p["span"] for p in generalist.spaces(task)["paper"])
    at = lambda span, i: span[0] + (span[1] - span[0]) * 0.04 * i
    return [(at(p1, k % 4), at(p2, k // 4)) for k in range(16)]


#: 16 bodies of each task. Those without normal noise draw their starts in the native
#: threads; the others' (numpy's normal noise, e.g. Ant's) are drawn in Python and handed over.
BODIES = {task: lattice(task) for task in generalist.tasks()}


def single_runs(task, bodies, seed, actions, max_steps):
    """What 16 separate envs give under NEXT_STEP autoreset, stepped one by one in Python."""
    envs = [generalist.make(task, b, max_episode_steps=max_steps) for b in bodies]
    obs = [e.reset(seed=seed + i)[0] for i, e in enumerate(envs)]
    done = [False] * len(envs)
    out = [np.array(obs)]
    rewards, terms, truncs = [], [], []
    for a in actions:
        row_o, row_r, row_t, row_u = [], [], [], []
        for i, e in enumerate(envs):
            if done[i]:
                o, _ = e.reset()
                r, t, u = 0.0, False, False
            else:
                o, r, t, u, _ = e.step(a[i])
            done[i] = t or u
            row_o.append(o)
            row_r.append(r)
            row_t.append(t)
            row_u.append(u)
        out.append(np.array(row_o))
        rewards.append(row_r)
        terms.append(row_t)
        truncs.append(row_u)
    return np.array(out), np.array(rewards), np.array(terms), np.array(truncs)


def vector_runs(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out, rewards, terms, truncs = [obs], [], [], []
    for a in actions:
        o, r, t, u, _ = env.step(a)
        out.append(o)
        rewards.append(r)
        terms.append(t)
        truncs.append(u)
    return np.array(out), np.array(rewards), np.array(terms), np.array(truncs)


@pytest.mark.parametrize("task", list(BODIES))
@pytest.mark.parametrize("threads", [1, 2])
def test_sixteen_bodies_step_as_sixteen_envs_with_next_step_autoreset(task, threads):
    bodies = BODIES[task]
    max_steps = 40 if task != "ant" else 15
    env = generalist.make_vec(task, bodies, threads=threads, max_episode_steps=max_steps)
    assert isinstance(env, gymnasium.vector.VectorEnv)
    assert env.num_envs == 16
    assert env.observation_space.shape == (16,) + env.single_observation_space.shape
    assert env.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    rng = np.random.default_rng(5)
    if task == "cartpole":
        actions = rng.integers(0, 2, (120, 16))
    else:
        actions = rng.uniform(-1, 1, (120, 16, env.single_action_space.shape[0]))
    got = vector_runs(env, 100, actions)
    want = single_runs(task, bodies, 100, actions, max_steps)
    for g, w, what in zip(got, want, ["observations", "rewards", "terminations", "truncations"]):
        assert np.array_equal(g, w), f"{what} differ from 16 single envs"
    assert got[2].any() or got[3].any(), "no episode ended: autoreset untested"
    assert got[3].any(), "no episode was truncated"


def test_the_thread_count_changes_nothing():
    bodies = BODIES["walker2d"]
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, (60, 16, 6))
    a = vector_runs(generalist.make_vec("walker2d", bodies, threads=1), 3, actions)
    b = vector_runs(generalist.make_vec("walker2d", bodies, threads=2), 3, actions)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)


def test_the_vector_env_checks_what_it_is_given():
    env = generalist.make_vec("cartpole", BODIES["cartpole"])
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not all in"):
        env.step(np.full(16, 2))
    walker = generalist.make_vec("walker2d", BODIES["walker2d"][:2])
    walker.reset(seed=0)
    with pytest.raises(ValueError):
        walker.step(np.zeros((2, 5)))
    with pytest.raises(ValueError, match="body 1"):
        generalist.make_vec("walker2d", [(0.2, 0.2), (-1.0, 0.2)])
    with pytest.raises(ValueError, match="at least one body"):
        generalist.make_vec("walker2d", [])


def test_an_episode_that_ends_at_the_step_limit_is_terminated_and_truncated():
    """As Gymnasium's TimeLimit: the limit's step truncates whether or not the episode also
    terminated there."""
    bodies = BODIES["walker2d"][:4]
    rng = np.random.default_rng(2)
    actions = rng.uniform(-1, 1, (80, 4, 6))
    free = vector_runs(generalist.make_vec("walker2d", bodies, max_episode_steps=1000), 9, actions)
    first_end = int(np.flatnonzero(free[2][:, 0])[0]) + 1  # env 0's first episode's length
    capped = generalist.make_vec("walker2d", bodies, max_episode_steps=first_end)
    got = vector_runs(capped, 9, actions)
    want = single_runs("walker2d", bodies, 9, actions, first_end)
    for g, w in zip(got, want):
        assert np.array_equal(g, w)
    assert got[2][first_end - 1, 0] and got[3][first_end - 1, 0], "both flags at the limit"


def test_the_generators_move_as_the_single_envs_do():
    """After the same steps, each env's generator (held natively) is where a single env's
    numpy generator is."""
    bodies = BODIES["biped"][:3]
    rng = np.random.default_rng(4)
    actions = rng.uniform(-1, 1, (150, 3, 4))
    env = generalist.make_vec("biped", bodies, max_episode_steps=30)
    vector_runs(env, 21, actions)
    singles = [generalist.make("biped", b, max_episode_steps=30) for b in bodies]
    for i, e in enumerate(singles):
        e.reset(seed=21 + i)
    done = [False] * 3
    for a in actions:
        for i, e in enumerate(singles):
            if done[i]:
                e.reset()
                done[i] = False
            else:
                _, _, t, u, _ = e.step(a[i])
                done[i] = t or u
    for i, e in enumerate(singles):
        assert env._native.generators()[i] == generalist._draws.bit_state(e.unwrapped.np_random)


def test_an_unstable_env_ends_its_episode_and_starts_anew_alone():
    """A NaN action makes one env's simulation unstable: that step terminates it and says so in
    the infos, the next step starts it afresh (finite, reward 0), and the others step on."""
    bodies = BODIES["walker2d"][:3]
    env = generalist.make_vec("walker2d", bodies, threads=2)
    env.reset(seed=5)
    actions = np.zeros((3, 6))
    actions[1, 0] = np.nan
    _, rewards, terminated, truncated, infos = env.step(actions)
    assert terminated.tolist() == [False, True, False] and not truncated.any()
    assert infos["unstable"].tolist() == [False, True, False]
    obs, rewards, terminated, truncated, infos = env.step(np.zeros((3, 6)))
    assert np.isfinite(obs).all() and rewards[1] == 0.0
    assert not terminated.any() and "unstable" not in infos


@pytest.mark.parametrize("task", ["halfcheetah"])
def test_a_vector_step_allocates_nothing_natively_whatever_the_threads(task):
    """After warming up, the helper threads that share a vector step make no native heap
    allocation (the same count with them as without), and the whole step fewer than two a
    step (the arrays `step` returns are numpy's, not counted; what is left comes from the
    bindings' plumbing, not from stepping). HalfCheetah never terminates, and zero actions keep
    every episode going through the window: this is about steps, not starts."""
    from generalist import _native

    counts = []
    for threads in (1, 2):
        env = generalist.make_vec(task, BODIES[task], threads=threads)
        env.reset(seed=1)
        zeros = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)
        for _ in range(30):
            env.step(zeros)
        before = _native.allocations()
        for _ in range(100):
            _, _, terminated, truncated, _ = env.step(zeros)
            assert not (terminated.any() or truncated.any())
        counts.append(_native.allocations() - before)
        env.close()
    assert counts[0] == counts[1], f"threads 1 and 2: {counts} native allocations in 100 steps"
    assert counts[1] < 200, f"{counts[1]} native allocations in 100 steps"
