"""`generalist.Controller`: a saved controller's actions are the Rust controller's."""
import numpy as np
import pytest

import generalist


def trace_columns(trace, prefix):
    cols = [c for c in trace.columns if c.startswith(prefix) and c[len(prefix):].isdigit()]
    return trace[sorted(cols, key=lambda c: int(c[len(prefix):]))].to_numpy()


def test_a_saved_controller_acts_as_the_rust_controller(cartpole_run):
    c = generalist.Controller.load(cartpole_run / "controllers" / "cluster-0.json")
    assert c.task == "cartpole" and c.cluster == 0
    assert c.network["layout"] == [4, 20, 1] and c.network["variant"] == "reference"
    assert c.params.shape == (c.network["n_params"],)
    ep = generalist.rollout(c, (0.3, 0.8))
    obs, act = trace_columns(ep["trace"], "obs"), trace_columns(ep["trace"], "act")
    assert len(obs) == ep["steps"] > 10
    assert np.array_equal(c.forward(obs), act), "batched actions differ from the Rust trace"
    assert all(np.array_equal(c.forward(o), a) for o, a in zip(obs, act)), "single actions differ"
    assert c.act(obs[0]) == int(act[0, 0] > 0)


def test_a_controller_from_parameters_of_a_multi_output_task():
    rng = np.random.default_rng(3)
    layout = generalist.envs.task_info("ant")["network"]
    n = (layout[0] + 1) * layout[1] + (layout[1] + 1) * layout[2]
    c = generalist.Controller.from_params("ant", rng.uniform(-0.3, 0.3, n), network="paper")
    assert c.network["activations"] == ["tanh", "tanh"]
    ep = generalist.rollout(c, (0.25, 0.45), max_steps=30)
    obs, act = trace_columns(ep["trace"], "obs"), trace_columns(ep["trace"], "act")
    assert act.shape[1] == 8
    assert np.array_equal(c.act(obs), act)
    assert "Controller(task='ant'" in repr(c)


def test_a_controller_round_trips_through_its_file(tmp_path):
    c = generalist.Controller.from_params("walker2d", np.linspace(-1, 1, 246))
    c.save(tmp_path / "w.json")
    back = generalist.Controller.load(tmp_path / "w.json")
    assert np.array_equal(back.params, c.params) and back.network == c.network
