"""The start draws the native module makes from an env's numpy generator are numpy's own: the
same numbers Gymnasium's `reset` draws, and the generator left where numpy would leave it."""
import gymnasium
import numpy as np
import pytest

import generalist
from generalist import _draws

#: The tasks whose draws the native module makes (not those with normal noise, e.g. Ant's:
#: numpy's), with their Gymnasium envs and tolerances (as `test_envs.py`'s).
NATIVE = [name for name in generalist.tasks() if generalist.make(name).unwrapped._native_draws]
GYM = {name: generalist.TASKS[name]["gym_id"] for name in NATIVE}
TOL = {name: 1e-9 if generalist.TASKS[name]["simulator"] == "MuJoCo" else 0.0 for name in NATIVE}


def starts(env, seed, n):
    """The first observation of `n` episodes after seeding with `seed`, and the generator's
    state after them."""
    out = [env.reset(seed=seed)[0]]
    out += [env.reset()[0] for _ in range(n - 1)]
    return np.array(out, dtype=np.float64), env.unwrapped.np_random.bit_generator.state


@pytest.mark.parametrize("task", NATIVE)
def test_native_draws_equal_numpys_over_many_seeds_and_resets(task):
    native = generalist.make(task)
    assert native.unwrapped._native_draws
    python = generalist.make(task)
    python.unwrapped._native_draws = False  # numpy's own draws, the oracle
    for seed in range(25):
        a, sa = starts(native, seed, 4)
        b, sb = starts(python, seed, 4)
        assert np.array_equal(a, b), f"{task} seed {seed}: the starts differ"
        assert sa == sb, f"{task} seed {seed}: the generator ends elsewhere"


@pytest.mark.parametrize("task", NATIVE)
def test_consecutive_resets_equal_gymnasiums_own(task):
    ours, theirs = generalist.make(task), gymnasium.make(GYM[task])
    for seed in (0, 11, 12345):
        a, sa = starts(ours, seed, 5)
        b, sb = starts(theirs, seed, 5)
        assert np.max(np.abs(a - b)) <= TOL[task], f"{task} seed {seed}"
        assert sa == sb


def test_the_biped_terrains_buffered_32_bit_draws_carry_over():
    """The Biped's grass counters are 32-bit draws: numpy keeps the unused half of a 64-bit
    output for the next one, across resets. Where a seed's first reset leaves a half buffered,
    the next reset starts from it, as numpy's own draws do."""
    native = generalist.make("biped")
    python = generalist.make("biped")
    python.unwrapped._native_draws = False
    buffered = 0
    for seed in range(40):
        native.reset(seed=seed)
        python.reset(seed=seed)
        if not native.unwrapped.np_random.bit_generator.state["has_uint32"]:
            continue
        buffered += 1
        assert np.array_equal(native.reset()[0], python.reset()[0]), f"seed {seed}"
        assert native.unwrapped.np_random.bit_generator.state == python.unwrapped.np_random.bit_generator.state
    assert 0 < buffered < 40, "no seed (or every seed) left a half buffered: the case is untested"


def test_another_bit_generator_is_drawn_by_numpy():
    env = generalist.make("walker2d").unwrapped
    oracle = generalist.make("walker2d").unwrapped
    oracle._native_draws = False
    for e in (env, oracle):
        e.reset(seed=0)
        e.np_random = np.random.Generator(np.random.MT19937(3))
    assert _draws.bit_state(env.np_random) is None
    assert np.array_equal(env.reset()[0], oracle.reset()[0])


def test_ant_draws_its_normal_noise_with_numpy():
    env = generalist.make("ant").unwrapped
    assert not env._native_draws
    with pytest.raises(ValueError, match="normal"):
        env._native.reset_drawn(_draws.bit_state(np.random.default_rng(0)))
