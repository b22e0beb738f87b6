"""Every bad input is a Python exception with the Rust error's message, never a panic."""
import json

import numpy as np
import pytest

import generalist


def test_bad_bodies_tasks_and_spaces_are_value_errors():
    with pytest.raises(ValueError, match=r"upper leg = 50 \(must be a finite number in \[0.01, 10\] m\)"):
        generalist.make("ant", (50.0, 0.4))
    with pytest.raises(ValueError, match="2"):
        generalist.make("ant", (0.2,))
    with pytest.raises(ValueError, match="non-finite|finite"):
        generalist.make("walker2d", (float("nan"), 0.4))
    with pytest.raises(ValueError, match="unknown task"):
        generalist.make("octopus")
    with pytest.raises(ValueError, match="space"):
        generalist.make("ant", (0.2, 0.4), space="tentacles")
    with pytest.raises(ValueError, match="reset"):
        generalist.make("ant", reset="sometimes")
    with pytest.raises(ValueError, match="options.ant.healthy_rewards.*unknown field"):
        generalist.make("ant", options={"ant": {"healthy_rewards": 1.0}})


def test_bad_controller_files(tmp_path):
    with pytest.raises(FileNotFoundError):
        generalist.Controller.load(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="bad.json"):
        generalist.Controller.load(bad)
    c = generalist.Controller.from_params("cartpole", np.zeros(121))
    c.save(tmp_path / "c.json")
    doc = json.loads((tmp_path / "c.json").read_text())
    doc["params"] = doc["params"][:-1]
    (tmp_path / "short.json").write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="short.json"):
        generalist.Controller.load(tmp_path / "short.json")
    with pytest.raises(ValueError, match="parameters"):
        generalist.Controller.from_params("ant", np.zeros(121))
    with pytest.raises(ValueError, match="finite"):
        generalist.Controller.from_params("cartpole", np.full(121, np.inf))


def test_a_controller_of_another_task():
    c = generalist.Controller.from_params("cartpole", np.zeros(121))
    env = generalist.make("ant")
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="27 values; the cartpole network reads 4"):
        c.act(obs)


def test_bad_run_options(tmp_path):
    with pytest.raises(ValueError, match="unknown option `sched`"):
        generalist.evolve("cartpole", out=tmp_path / "r", sched="random", progress=False)
    # The library's own message for a name it does not know, as the command line's.
    with pytest.raises(ValueError, match="option `schedule`: unknown schedule `sideways`: expected incremental"):
        generalist.evolve("cartpole", out=tmp_path / "r", schedule="sideways", progress=False)
    with pytest.raises(ValueError, match="generations"):
        generalist.evolve("cartpole", out=tmp_path / "r", generations=0, progress=False)
    # The flag rules are the configuration's own, the same as the command line's.
    with pytest.raises(ValueError, match="both say what the learning set is"):
        generalist.evolve(
            "cartpole", out=tmp_path / "r", set_size=4, sample="3:1", progress=False
        )
    with pytest.raises(ValueError, match="a ant run has no Box2D"):
        generalist.evolve("ant", out=tmp_path / "r", box2d="debian", progress=False)
    # One body set at a time: neither source silently replaces the other.
    with pytest.raises(ValueError, match="each name the body set: give one of them"):
        generalist.evolve(
            "cartpole", out=tmp_path / "r", bodies=[(0.1, 0.5)], sample="3:1", progress=False
        )
    assert not (tmp_path / "r").exists()
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="not a directory"):
        generalist.evolve("cartpole", out=tmp_path / "file", generations=2, progress=False)
    with pytest.raises(ValueError, match="nothing to resume"):
        generalist.evolve("cartpole", out=tmp_path / "none", resume=True, progress=False)
    with pytest.raises(FileNotFoundError):
        generalist.read_run(tmp_path)
    with pytest.raises(FileNotFoundError):
        generalist.read_study(tmp_path)
    with pytest.raises(FileNotFoundError):
        generalist.make("cartpole", options=tmp_path / "nowhere")


def test_bad_draws_reach_python_as_value_errors():
    env = generalist.make("biped").unwrapped
    with pytest.raises(ValueError, match="hull push"):
        env._native.reset_from(np.array([0.0, 0.0, 99.0]))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env._native.step(np.zeros(3))


def test_every_exception_class_is_a_generalist_error_and_the_builtin_users_catch():
    builtins = {
        "ArgumentError": ValueError,
        "ArgumentTypeError": TypeError,
        "BodyError": ValueError,
        "ActionError": ValueError,
        "FileFormatError": ValueError,
        "MissingFileError": FileNotFoundError,
        "FileAccessError": OSError,
        "RunDirError": ValueError,
        "RunLockedError": RuntimeError,
        "SimulationError": RuntimeError,
        "ClosedError": RuntimeError,
        "ResetNeededError": RuntimeError,
        "EnvAttributeError": AttributeError,
    }
    for name, builtin in builtins.items():
        cls = getattr(generalist, name)
        assert issubclass(cls, generalist.Error) and issubclass(cls, builtin), name
    assert sorted(generalist.errors.__all__) == sorted(list(builtins) + ["Error"])


@pytest.mark.parametrize("arg", ["threads", "seed", "max_steps"])
def test_evaluator_numbers_are_checked_in_pythons_words(arg):
    with pytest.raises(generalist.ArgumentError, match=f"^{arg} is -1: give an integer ≥ "):
        generalist.Evaluator("cartpole", [(0.1, 0.5)], **{arg: -1})
    with pytest.raises(generalist.ArgumentTypeError, match=f"^{arg} is 2.5"):
        generalist.Evaluator("cartpole", [(0.1, 0.5)], **{arg: 2.5})
    with pytest.raises(generalist.ArgumentTypeError, match=f"^{arg} is True"):
        generalist.Evaluator("cartpole", [(0.1, 0.5)], **{arg: True})
    # Past a 64-bit count: the package's error, not pyo3's OverflowError.
    with pytest.raises(generalist.ArgumentError, match=f"^{arg} is {2**64}: give at most"):
        generalist.Evaluator("cartpole", [(0.1, 0.5)], **{arg: 2**64})


def test_evaluator_parameters_are_checked():
    ev = generalist.Evaluator("cartpole", [(0.1, 0.5)], max_steps=5)
    with pytest.raises(generalist.ArgumentError, match=r"shape \(2, 3, 121\)"):
        ev(np.zeros((2, 3, 121)))
    for bad in (np.nan, np.inf, -np.inf):
        p = np.zeros((2, 121))
        p[1, 7] = bad
        with pytest.raises(generalist.ArgumentError, match="not finite"):
            ev(p)
    with pytest.raises(generalist.ArgumentError, match="complex values: give real numbers"):
        ev(np.zeros(121, dtype=complex))
    with pytest.raises(generalist.ArgumentError, match="121 columns|parameters"):
        ev(np.zeros((2, 120)))


def test_messages_name_the_python_arguments_not_the_command_lines_flags(tmp_path):
    # The library's --threads message, as threads.
    with pytest.raises(generalist.ArgumentError, match=r"^threads is 100000: give 1 to") as e:
        generalist.Evaluator("cartpole", [(0.1, 0.5)], threads=100000)
    assert "--" not in str(e.value)
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("x")
    with pytest.raises(generalist.RunDirError, match="choose a new out directory") as e:
        generalist.evolve("cartpole", out=tmp_path / "full", generations=2, progress=False)
    assert "--" not in str(e.value) and isinstance(e.value, ValueError)
    with pytest.raises(generalist.RunDirError, match="nothing to resume"):
        generalist.evolve("cartpole", out=tmp_path / "none", resume=True, progress=False)


def test_file_errors_are_the_packages(tmp_path):
    with pytest.raises(generalist.MissingFileError):
        generalist.Controller.load(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(generalist.FileFormatError, match="bad.json"):
        generalist.Controller.load(tmp_path / "bad.json")
    with pytest.raises(generalist.MissingFileError):
        generalist.make("cartpole", options=tmp_path / "nowhere")
    with pytest.raises(generalist.ArgumentTypeError):
        generalist.make("cartpole", options=3)


def test_closed_envs_refuse_to_step():
    env = generalist.make("cartpole")
    env.reset(seed=0)
    env.close()
    with pytest.raises(generalist.ClosedError):
        env.step(0)
    with pytest.raises(generalist.ClosedError):
        env.reset()
    venv = generalist.make_vec("cartpole", [(0.1, 0.5)] * 2)
    venv.reset(seed=0)
    venv.close()
    with pytest.raises(generalist.ClosedError):
        venv.step(np.array([0, 1]))


@pytest.mark.parametrize("steps", [-1, 0])
def test_the_step_limit_is_positive(steps):
    with pytest.raises(generalist.ArgumentError, match="max_episode_steps"):
        generalist.make("cartpole", max_episode_steps=steps)
    with pytest.raises(generalist.ArgumentError, match="max_episode_steps"):
        generalist.make_vec("cartpole", [(0.1, 0.5)], max_episode_steps=steps)


def test_arguments_of_the_wrong_kind_are_the_packages_type_errors():
    c = generalist.Controller.from_params("cartpole", np.zeros(121))
    calls = [
        lambda: generalist.make(3),
        lambda: generalist.make("ant", (0.2, 0.4), space=3),
        lambda: generalist.make_vec("ant", [(0.2, 0.4)], space=None),
        lambda: generalist.Evaluator("cartpole", [(0.1, 0.5)], network=1),
        lambda: generalist.Evaluator("cartpole", [(0.1, 0.5)], reset=None),
        lambda: generalist.Evaluator("cartpole", [(0.1, 0.5)], seed="0"),
        lambda: generalist.Controller.from_params("cartpole", np.zeros(121), network=2),
        lambda: generalist.rollout(c, (0.1, 0.5), reset=0),
        lambda: generalist.rollout(c, (0.1, 0.5), max_steps=1.5),
        lambda: generalist.evolve(3, out="never", progress=False),
        lambda: generalist.evolve("cartpole", out="never", bodies=[(0.1, 0.5)], space=1, progress=False),
    ]
    for k, call in enumerate(calls):
        with pytest.raises(generalist.ArgumentTypeError):
            call()
    with pytest.raises(generalist.ArgumentError, match=r"obs has shape \(1, 1, 4\)"):
        c.act(np.zeros((1, 1, 4)))
