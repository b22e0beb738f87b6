"""`generalist.Evaluator` / `evaluate`: whole episodes of a population on many bodies, equal
to the same episodes stepped through the Python env, and to what a run recorded."""
import numpy as np
import pytest

import generalist


def n_params(task):
    i, h, o = generalist.envs.task_info(task)["network"]
    return (i + 1) * h + (h + 1) * o


def episode_in_python(task, body, params):
    """One episode as the evolution runs it: the authors' options and seed-0 start, the
    paper's episode length."""
    c = generalist.Controller.from_params(task, params)
    env = generalist.make(task, body, options="paper", reset="reference")
    obs, _ = env.reset()
    total = 0.0
    while True:
        obs, r, term, trunc, _ = env.step(c.act(obs))
        total += r
        if term or trunc:
            return total


@pytest.mark.parametrize("task", ["cartpole", "walker2d"])
def test_population_times_bodies_equals_episodes_stepped_in_python(task):
    bodies = [generalist.envs.task_info(task)["default_body"], [1.2 * v for v in generalist.envs.task_info(task)["default_body"]]]
    pop = np.random.default_rng(2).uniform(-1, 1, (3, n_params(task)))
    scores = generalist.evaluate(pop, task, bodies)
    assert scores.shape == (3, 2) and scores.dtype == np.float64
    for p in range(3):
        for b in range(2):
            assert scores[p, b] == episode_in_python(task, bodies[b], pop[p])


def test_the_thread_count_changes_nothing_and_one_evaluator_is_reused():
    bodies = [(0.2 + 0.05 * k, 0.25) for k in range(8)]
    pop = np.random.default_rng(4).uniform(-1, 1, (6, n_params("walker2d")))
    one = generalist.Evaluator("walker2d", bodies, threads=1)
    two = generalist.Evaluator("walker2d", bodies, threads=2)
    a, b = one(pop), two(pop)
    assert np.array_equal(a, b)
    assert np.array_equal(one(pop), a), "a second call gives the same scores"
    assert one.env_steps > 0 and one.n_bodies == 8 and one.n_params == n_params("walker2d")
    assert np.array_equal(one(pop[0]), a[0]), "a single vector gives its row"


def test_a_runs_controller_scores_what_the_run_recorded(cartpole_run):
    run = generalist.read_run(cartpole_run)
    c = generalist.Controller.load(cartpole_run / "controllers" / "cluster-0.json")
    scores = run.scores[run.scores["set"] == "local"]
    bodies = scores[["pole_mass_kg", "pole_half_length_m"]].to_numpy()
    got = generalist.evaluate(c.params, "cartpole", bodies)
    assert np.array_equal(got, scores["first"].to_numpy())


def test_the_evaluator_refuses_what_does_not_fit():
    with pytest.raises(ValueError, match="columns"):
        generalist.evaluate(np.zeros((2, 7)), "cartpole", [(0.1, 0.5)])
    with pytest.raises(ValueError, match="unknown reset"):
        generalist.Evaluator("cartpole", [(0.1, 0.5)], reset="sometimes")
    with pytest.raises(ValueError, match="max_steps"):
        generalist.Evaluator("cartpole", [(0.1, 0.5)], max_steps=0)
    with pytest.raises(ValueError, match="threads"):
        generalist.Evaluator("cartpole", [(0.1, 0.5)], threads=0)
