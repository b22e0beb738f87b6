"""Inputs are checked as Gymnasium checks them, with Gymnasium's own envs as the oracle: the
actions each accepts and refuses, CartPole after termination, and bodies in any of their
forms."""
import warnings

import gymnasium
import numpy as np
import pytest

import generalist

#: Candidate CartPole actions: Python and numpy integers, 0-d and 1-d arrays, floats, strings,
#: bools, out of range.
DISCRETE = [
    0,
    1,
    2,
    -1,
    True,
    False,
    np.int64(1),
    np.uint8(0),
    np.int32(2),
    np.array(1),
    np.array(1, dtype=np.int8),
    np.array([1]),
    np.array(1.0),
    np.bool_(True),
    0.7,
    1.5,
    0.9,
    np.float64(1.0),
    "1",
    None,
    [1],
]


def accepts(env, action):
    try:
        env.step(action)
    except (AssertionError, ValueError, TypeError):
        return False
    return True


@pytest.mark.parametrize("action", DISCRETE, ids=repr)
def test_cartpole_accepts_exactly_the_actions_gymnasiums_cartpole_accepts(action):
    ours = generalist.make("cartpole").unwrapped
    theirs = gymnasium.make("CartPole-v1").unwrapped
    ours.reset(seed=0)
    theirs.reset(seed=0)
    want = accepts(theirs, action)
    if want:
        assert accepts(ours, action)
    else:
        with pytest.raises(generalist.ActionError):
            ours.step(action)


def test_the_vector_cartpole_takes_one_integer_action_per_env():
    env = generalist.make_vec("cartpole", [(0.1, 0.5)] * 4)
    env.reset(seed=0)
    env.step(np.array([0, 1, 1, 0]))
    env.step([0, 1, 1, 0])
    for bad in (
        np.array([0.7, 1.0, 0.0, 1.0]),  # floats, as the single env refuses them
        [True, False, True, False],  # numpy bools: CartPole-v1 refuses np.bool_
        np.array([0, 1, 2, 0]),  # out of range
        np.array([[0, 1], [1, 0]]),  # the right count, the wrong shape
        np.array([0, 1, 1, 0, 1, 0, 0, 1]),  # the wrong count
        np.array(1),
    ):
        with pytest.raises(generalist.ActionError):
            env.step(bad)


def test_a_continuous_action_has_exactly_the_action_spaces_shape():
    ours = generalist.make("ant").unwrapped
    theirs = gymnasium.make("Ant-v4").unwrapped
    ours.reset(seed=0)
    theirs.reset(seed=0)
    for shape, ok in (((8,), True), ((2, 4), False), ((8, 1), False), ((1, 8), False), ((7,), False), ((), False)):
        a = np.zeros(shape)
        assert accepts(theirs, a) == ok, f"Gymnasium's Ant-v4 with shape {shape}"
        if ok:
            ours.step(a)
        else:
            with pytest.raises(generalist.ActionError, match=r"shape"):
                ours.step(a)
    with pytest.raises(generalist.ActionError):
        ours.step(np.zeros(8, dtype=complex))
    with pytest.raises(generalist.ActionError):
        ours.step(["0"] * 8)


def test_a_vector_action_has_shape_num_envs_by_the_action_shape():
    bodies = [(0.2 + 0.01 * k, 0.4) for k in range(16)]
    env = generalist.make_vec("ant", bodies, max_episode_steps=5)
    env.reset(seed=0)
    assert env.action_space.shape == (16, 8)
    env.step(np.zeros((16, 8)))
    for shape in ((8, 16), (128,), (16, 8, 1), (16, 4), (1, 8), (8,)):
        with pytest.raises(generalist.ActionError, match=r"give \(16, 8\)"):
            env.step(np.zeros(shape))


def test_cartpole_after_termination_warns_and_earns_nothing_as_gymnasiums_does():
    """Keep pushing right past the end of the episode: rewards, flags and the warning are
    CartPole-v1's, step by step (no TimeLimit in the way: unwrapped envs)."""
    ours = generalist.make("cartpole").unwrapped
    theirs = gymnasium.make("CartPole-v1").unwrapped
    ours.reset(seed=4)
    theirs.reset(seed=4)
    got, want = [], []
    for env, out in ((ours, got), (theirs, want)):
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            for _ in range(40):
                _, r, t, _, _ = env.step(1)
                out.append((r, t))
        out.append([str(x.message) for x in w])
    assert got == want
    assert [r for r, t in want[:-1]].count(1.0) < 40, "the episode never ended: longer"
    assert len(want[-1]) == 1 and "already returned terminated = True" in want[-1][0]
    # A reset starts the count again: the next episode's end warns again.
    ours.reset(seed=4)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        rewards = [ours.step(1)[1] for _ in range(40)]
    assert rewards == [r for r, _ in want[:-1]] and len(w) == 1


@pytest.mark.parametrize(
    "body",
    [
        (0.3, 0.6),
        [0.3, 0.6],
        np.array([0.3, 0.6]),
        {"upper_leg_m": 0.3, "lower_leg_m": 0.6},
        {"lower_leg_m": 0.6, "upper_leg_m": 0.3},
    ],
    ids=["tuple", "list", "array", "dict", "dict-reordered"],
)
def test_a_body_is_a_tuple_an_array_or_a_dict_of_the_registrys_columns(body):
    assert generalist.make("ant", body).unwrapped.body == (0.3, 0.6)
    env = generalist.make_vec("ant", [body, body])
    assert env.bodies == [[0.3, 0.6], [0.3, 0.6]]
    ev = generalist.Evaluator("ant", [body], max_steps=2)
    assert ev.n_bodies == 1


def test_bad_bodies_are_body_errors_that_say_what_is_accepted():
    with pytest.raises(generalist.BodyError, match="upper_leg_m, lower_leg_m") as e:
        generalist.make("ant", {"upper_leg": 0.3, "lower_leg_m": 0.6})
    assert "upper_leg" in str(e.value) and isinstance(e.value, ValueError)
    with pytest.raises(generalist.BodyError, match=r"no value for \['lower_leg_m'\]"):
        generalist.make("ant", {"upper_leg_m": 0.3})
    with pytest.raises(generalist.BodyError, match="complex values: give real numbers"):
        generalist.make("ant", (0.3 + 1j, 0.6))
    with pytest.raises(generalist.BodyError, match="not finite"):
        generalist.make("ant", (float("nan"), 0.6))
    with pytest.raises(generalist.BodyError, match="not finite"):
        generalist.make_vec("ant", [(0.3, 0.6), (0.3, float("inf"))])
    with pytest.raises(generalist.BodyError, match="string"):
        generalist.make("ant", "0.3,0.6")
    with pytest.raises(generalist.BodyError, match=r"body 1"):
        generalist.Evaluator("ant", [(0.3, 0.6), {"thigh": 1.0}])
    with pytest.raises(generalist.BodyError, match="shape"):
        generalist.make("ant", [[0.3, 0.6]])
    with pytest.raises(generalist.BodyError, match="upper leg = 50"):
        generalist.make("ant", (50.0, 0.4))


def test_the_run_drivers_check_their_bodies_too(cartpole_run, tmp_path):
    with pytest.raises(generalist.BodyError, match="complex values"):
        generalist.evolve("cartpole", out=tmp_path / "r", bodies=[(0.1 + 1j, 0.5)], progress=False)
    with pytest.raises(generalist.BodyError, match="pole_mass_kg, pole_half_length_m"):
        generalist.evolve("cartpole", out=tmp_path / "r", bodies=[{"mass": 0.1}], progress=False)
    assert not (tmp_path / "r").exists()
    with pytest.raises(generalist.BodyError, match="body 1 has a value that is not finite"):
        generalist.evaluate_run(cartpole_run, bodies=[(0.1, 0.5), (float("nan"), 0.5)])
    with pytest.raises(generalist.BodyError, match="body 0 has complex values"):
        generalist.evaluate_run(cartpole_run, bodies=[(0.1j, 0.5)])
