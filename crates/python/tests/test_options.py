"""Task options as dicts: given to every call that takes ``options=``, read and checked by the
Rust rule the command line reads a configuration's ``options`` by (the same messages), and
given back as dicts (``generalist.task_options``)."""
import json
import subprocess
import types

import numpy as np
import pytest

import generalist

#: Ant's healthy reward: 0 in the authors' variant, so 5.0 adds 5 to every step's reward.
RICH = {"ant": {"healthy_reward": 5.0}}


def ant_zero():
    """A controller of zeros for Ant (every action 0)."""
    n = generalist.Evaluator("ant", [(0.3, 0.6)], max_steps=1).n_params
    return generalist.Controller.from_params("ant", np.zeros(n))


def test_task_options_are_dicts_of_every_task():
    paper = generalist.task_options("paper")
    assert set(paper) == set(generalist.tasks())
    assert paper["ant"]["healthy_reward"] == 0.0
    gym = generalist.task_options("gymnasium")
    assert gym["ant"]["healthy_reward"] == 1.0 and gym["biped"]["hip_anchor"] == "gym"
    # A dict is laid over the authors' defaults: the rest is theirs.
    rich = generalist.task_options(RICH)
    assert rich["ant"]["healthy_reward"] == 5.0
    assert {k: v for k, v in rich["ant"].items() if k != "healthy_reward"} == {
        k: v for k, v in paper["ant"].items() if k != "healthy_reward"
    }
    assert {t: o for t, o in rich.items() if t != "ant"} == {t: o for t, o in paper.items() if t != "ant"}
    assert generalist.task_options({}) == paper
    # The whole dict given back is read to itself: a round trip.
    assert generalist.task_options(gym) == gym
    # Any mapping, at any depth.
    assert generalist.task_options(types.MappingProxyType({"ant": types.MappingProxyType({"healthy_reward": 5})})) == rich


def test_a_runs_options_are_its_manifests(cartpole_run):
    given = generalist.task_options(cartpole_run)
    manifest = json.loads((cartpole_run / "manifest.json").read_text())
    assert given["cartpole"] == manifest["config"]["options"]["cartpole"]
    assert generalist.task_options(cartpole_run / "controllers" / "cluster-0.json") == given


def test_a_dict_of_options_changes_the_env():
    """The dict reaches the simulator: 5 more reward per step for the same action, in the
    single env, the vector env, the Evaluator, evaluate and rollout."""
    action = np.zeros(8)
    plain = generalist.make("ant", (0.3, 0.6), options="paper", reset="reference")
    rich = generalist.make("ant", (0.3, 0.6), options=RICH, reset="reference")
    plain.reset(seed=0)
    rich.reset(seed=0)
    r0, r1 = plain.step(action)[1], rich.step(action)[1]
    assert r1 == pytest.approx(float(r0) + 5.0)

    vec = generalist.make_vec("ant", [(0.3, 0.6)] * 2, options=RICH, reset="reference")
    vec.reset(seed=0)
    assert vec.step(np.zeros((2, 8)))[1] == pytest.approx([r1, r1])

    c = ant_zero()
    kw = dict(max_steps=10, reset="reference")
    base = generalist.Evaluator("ant", [(0.3, 0.6)], **kw)(c.params)
    more = generalist.Evaluator("ant", [(0.3, 0.6)], options=RICH, **kw)(c.params)
    assert more - base == pytest.approx([50.0])
    assert generalist.evaluate(c.params, "ant", [(0.3, 0.6)], options=RICH, **kw) == pytest.approx(more)
    one = generalist.rollout(c, (0.3, 0.6), options=RICH, max_steps=10)
    assert one["reward"] == pytest.approx(float(more[0]))


#: Wrong options, what they raise and the words of the message (the path of the bad value).
BAD = [
    ({"ant": {"healthy_rewards": 1.0}}, generalist.ArgumentError, "at `options.ant.healthy_rewards`: unknown field"),
    ({"octopus": {}}, generalist.ArgumentError, "at `options.octopus`: unknown field `octopus`"),
    ({"ant": {"healthy_reward": "x"}}, generalist.ArgumentError, "at `options.ant.healthy_reward`: invalid type"),
    ({"ant": 3}, generalist.ArgumentError, "at `options.ant`: invalid type"),
    (
        {"ant": {"healthy_z_range": [1.0, 0.5]}},
        generalist.ArgumentError,
        "options.ant.healthy_z_range must be two finite numbers",
    ),
    ({"ant": {"healthy_reward": float("nan")}}, generalist.ArgumentError, "options.ant.healthy_reward is NaN"),
    ({"ant": {1: 2.0}}, generalist.ArgumentTypeError, "options.ant has the key 1"),
    ({"ant": {"healthy_reward": object()}}, generalist.ArgumentTypeError, "options.ant.healthy_reward is of type object"),
    ({"ant": {"healthy_reward": 10**30}}, generalist.ArgumentError, "too large"),
]


@pytest.mark.parametrize("options,error,words", BAD)
def test_wrong_options_are_refused_everywhere(options, error, words):
    for make in (
        lambda: generalist.task_options(options),
        lambda: generalist.make("ant", options=options),
        lambda: generalist.make_vec("ant", [(0.3, 0.6)], options=options),
        lambda: generalist.Evaluator("ant", [(0.3, 0.6)], options=options),
        lambda: generalist.rollout(ant_zero(), (0.3, 0.6), options=options, max_steps=2),
    ):
        with pytest.raises(error) as e:
            make()
        assert words in str(e.value)
        assert isinstance(e.value, generalist.Error)


def test_options_that_are_no_options():
    with pytest.raises(generalist.ArgumentTypeError, match="options is int"):
        generalist.task_options(3)
    with pytest.raises(generalist.MissingFileError, match="neither a run directory"):
        generalist.task_options("nowhere")
    # JSON text is no form of options: it is read as a path.
    with pytest.raises(generalist.MissingFileError):
        generalist.make("ant", options=json.dumps(RICH))


@pytest.mark.parametrize(
    "options,words",
    [
        ({"ant": {"healthy_rewards": 1.0}}, "at `options.ant.healthy_rewards`: unknown field `healthy_rewards`"),
        ({"ant": {"healthy_z_range": [1.0, 0.5]}}, "options.ant.healthy_z_range must be two finite numbers"),
    ],
)
def test_the_command_line_refuses_the_same_options_in_the_same_words(tmp_path, generalist_bin, options, words):
    """One rule: a configuration file with these options is refused by ``generalist evolve``
    with the message the package gives."""
    config = tmp_path / "config.json"
    config.write_text(json.dumps({"task": "ant", "options": options}))
    cli = subprocess.run(
        [str(generalist_bin), "evolve", "--config", str(config), "--out", str(tmp_path / "run")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert cli.returncode != 0 and words in cli.stderr, cli.stderr
    with pytest.raises(generalist.ArgumentError) as e:
        generalist.task_options(options)
    assert words in str(e.value)
    # Beyond the words: the CLI's line ends with the package's message.
    assert cli.stderr.strip().endswith(str(e.value)), (cli.stderr, str(e.value))


def test_an_env_pickles_with_its_options_dict():
    import pickle

    env = generalist.make("ant", (0.3, 0.6), options=RICH, reset="reference").unwrapped
    twin = pickle.loads(pickle.dumps(env))
    assert twin._args["options"] == RICH
    env.reset(seed=0)
    twin.reset(seed=0)
    assert twin.step(np.zeros(8))[1] == env.step(np.zeros(8))[1]
