"""Runs from Python: evolve (resumable, Ctrl-C checkpoints), score, and the tables as
DataFrames."""
import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest

import generalist


def test_a_run_reads_as_tidy_tables(cartpole_run):
    run = generalist.read_run(cartpole_run)
    assert list(run.runs["status"]) == ["done"]
    assert int(run.runs["clusters"].iloc[0]) >= 1
    for col in ("generation", "cluster", "pole_mass_kg", "pole_half_length_m", "pop_best", "evaluations"):
        assert col in run.generations.columns
    assert len(run.generations) == int(run.runs["generations"].iloc[0])
    assert set(run.scores["set"]) == {"default", "local"}
    for col in ("pole_mass_kg", "pole_half_length_m", "first", "nearest", "best"):
        assert col in run.scores.columns
    assert run.manifest["task"] == "cartpole" and run.config["set_size"] == 4


def without_wall(path):
    return pd.read_csv(path).drop(columns=["wall_ms"])


def test_a_paused_run_resumes_to_the_uninterrupted_result(tmp_path):
    opts = dict(set_size=4, seed=5, generations=14, patience=4, progress=False)
    whole = generalist.evolve("cartpole", out=tmp_path / "whole", **opts)
    paused = generalist.evolve("cartpole", out=tmp_path / "part", stop_after=5, **opts)
    assert paused["status"] == "paused" and paused["generations"] == 5
    seen = []
    done = generalist.evolve(out=tmp_path / "part", resume=True, progress=seen.append)
    assert done["status"] == "done" and done["generations"] == whole["generations"]
    assert seen and seen[0]["generation"] == 6 and {"best", "cluster", "done", "total", "unit"} <= set(seen[0])
    # What was read is the whole run, on both sides: two empty tables (or parameter vectors)
    # would compare equal.
    logged = without_wall(tmp_path / "whole" / "generations.csv")
    assert list(logged["generation"]) == list(range(1, whole["generations"] + 1))
    pd.testing.assert_frame_equal(logged, without_wall(tmp_path / "part" / "generations.csv"))
    a = generalist.Controller.load(tmp_path / "whole" / "controllers" / "cluster-0.json")
    b = generalist.Controller.load(tmp_path / "part" / "controllers" / "cluster-0.json")
    assert a.params.shape == (a.network["n_params"],) and a.network["n_params"] == 121
    assert np.array_equal(a.params, b.params)


def test_a_tqdm_progress_bar_runs(tmp_path, capsys):
    # tqdm is one of the suite's requirements: no skip without it, the bar must be drawn.
    import tqdm  # noqa: F401
    s = generalist.evolve("cartpole", out=tmp_path / "r", set_size=1, generations=3, progress=True)
    assert s["status"] == "done"
    err = capsys.readouterr().err
    assert "cluster=0" in err and "best=" in err, err


CHILD = textwrap.dedent("""
    import signal, sys, generalist
    # As in test_interrupt.py: KeyboardInterrupt even where SIGINT was inherited ignored.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    def show(d):
        print("generation", d["generation"], flush=True)
    try:
        generalist.evolve("cartpole", out=sys.argv[1], set_size=4, generations=200000,
                          stop_at_threshold=False, patience=100000, checkpoint_secs=0.0,
                          progress=show)
        print("FINISHED", flush=True)
    except KeyboardInterrupt as e:
        print("INTERRUPTED", e, flush=True)
""")


def test_ctrl_c_checkpoints_and_raises_keyboard_interrupt(tmp_path):
    out = tmp_path / "run"
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(out)], stdout=subprocess.PIPE, text=True)
    for line in child.stdout:
        if line.startswith("generation") and int(line.split()[1]) >= 20:
            break
    child.send_signal(signal.SIGINT)
    rest = child.stdout.read()
    assert child.wait(timeout=60) == 0
    assert "INTERRUPTED" in rest and "resume=True" in rest, rest[-500:]
    assert (out / "checkpoint.bin").is_file()
    more = generalist.evolve(out=out, resume=True, stop_after=3, progress=False)
    assert more["status"] == "paused" and more["generations"] > 20


def test_a_learning_set_given_as_a_list_of_bodies(tmp_path):
    bodies = [(0.1, 0.5, 1.0), (0.1, 0.5, 2.0), (0.2, 0.6, 1.5)]
    s = generalist.evolve("cartpole", out=tmp_path / "r", bodies=bodies, space="cart-mass",
                          generations=6, progress=False)
    assert s["status"] == "done"
    run = generalist.read_run(tmp_path / "r")
    learned = run.config["bodies"]
    assert learned["space"] == "cart-mass" and learned["source"] == "list"
    assert learned["bodies"] == [list(b) for b in bodies]
    scored = generalist.evaluate_run(tmp_path / "r", ["learning"])
    assert [d["set"] for d in scored] == ["bodies-learning"] and scored[0]["morphologies"] == 3
    other = generalist.evaluate_run(tmp_path / "r", bodies=[(0.3, 0.7, 1.0), (0.4, 0.8, 3.0)], space="cart-mass", name="heavy")
    assert other[0]["set"] == "bodies-heavy" and other[0]["morphologies"] == 2
    # `space` defaults as `--space` does (the run's learning space) and means nothing alone.
    again = generalist.evaluate_run(tmp_path / "r", bodies=[(0.3, 0.7, 1.0)], name="one")
    assert again[0]["set"] == "bodies-one" and again[0]["morphologies"] == 1
    with pytest.raises(ValueError, match="without one it means nothing"):
        generalist.evaluate_run(tmp_path / "r", ["learning"], space="cart-mass")
    run = generalist.read_run(tmp_path / "r")
    assert {"bodies-learning", "bodies-heavy"} <= set(run.scores["set"])
    assert "cart_mass_kg" in run.scores.columns
    with pytest.raises(ValueError, match="body 1 repeats body 0"):
        generalist.evolve("cartpole", out=tmp_path / "again", bodies=[bodies[0], bodies[0]],
                          space="cart-mass", progress=False)


def test_a_study_reads_as_tables(root):
    study = generalist.read_study(root / "tests" / "fixtures" / "old-run" / "study")
    assert len(study.runs) >= 1 and "group" in study.runs.columns
    assert set(study.generations["run"]) == set(study.runs["run"])
    assert "pole_mass_kg" in study.generations.columns


def test_a_lattice_learning_set_in_a_chosen_axis_order(tmp_path):
    s = generalist.evolve("cartpole", out=tmp_path / "r", lattice="0.1:0.1:2,0.5:0.1:2", lattice_order="pole_half_length,pole_mass",
                          generations=4, progress=False)
    assert s["status"] == "done"
    config = generalist.read_run(tmp_path / "r").config
    assert config["bodies"]["source"]["lattice"]["order"] == ["pole_half_length", "pole_mass"]
    assert [b[0] for b in config["bodies"]["bodies"]] == [0.1, 0.2, 0.1, 0.2], "pole mass varies fastest"
    with pytest.raises(ValueError, match="lattice_order"):
        generalist.evolve("cartpole", out=tmp_path / "x", lattice_order="pole_mass,pole_half_length", progress=False)


def test_read_run_refuses_what_the_report_leaves_out(cartpole_run, tmp_path):
    import json
    import shutil

    def copy(name):
        d = tmp_path / name
        shutil.copytree(cartpole_run, d)
        return d

    # A budget edited without the hash, a seed that is no number.
    for name, edit in (("budget", lambda c: c["run"].update(generations=10**6)),
                       ("seed", lambda c: c["run"].update(seed="abc"))):
        d = copy(name)
        m = json.loads((d / "manifest.json").read_text())
        edit(m["config"])
        (d / "manifest.json").write_text(json.dumps(m))
        with pytest.raises(generalist.FileFormatError, match="manifest.json"):
            generalist.read_run(d)
    # Junk rows: refused naming the file and the line, not read as NaN.
    d = copy("junk")
    with open(d / "generations.csv", "a") as f:
        f.write("junk,row\n")
    with pytest.raises(generalist.FileFormatError, match=r"generations.csv.*line"):
        generalist.read_run(d)
    d = copy("junkscores")
    p = d / "eval" / "default-scores.csv"
    lines = p.read_text().splitlines()
    cells = lines[1].split(",")
    cells[1] = "abc"
    lines[1] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(generalist.FileFormatError, match=r"default-scores.csv.*line 2, column"):
        generalist.read_run(d)
    # eval/ through a symbolic link: not read.
    d = copy("link")
    shutil.rmtree(d / "eval")
    os.symlink(cartpole_run / "eval", d / "eval")
    with pytest.raises(generalist.FileFormatError, match="symbolic link"):
        generalist.read_run(d)
    # The run itself still reads.
    assert len(generalist.read_run(cartpole_run).scores) > 0


# The flags of `generalist evolve` that are the front end's own: where the run goes and how
# it shows progress (Python's `out`, `resume`, `threads`, `stop_after`, `checkpoint_secs`,
# `progress` arguments), or a configuration file (Python gives the options themselves).
FRONT_END_FLAGS = {"out", "resume", "threads", "stop_after", "checkpoint_secs", "quiet",
                   "log_every", "config", "help"}


def test_every_evolve_flag_is_a_keyword_of_evolve(generalist_bin, tmp_path):
    import re
    text = subprocess.run([str(generalist_bin), "evolve", "--help"], capture_output=True,
                          text=True, check=True).stdout
    flags = {f.replace("-", "_") for f in re.findall(r"^\s+(?:-\w, )?--([a-z0-9-]+)", text, re.M)}
    assert {"set_size", "no_threshold_stop", "generations"} <= flags, flags
    for flag in sorted(flags - FRONT_END_FLAGS - {"task"}):  # task: the first argument
        # A value of the wrong kind: the option is known (its value is refused), never
        # "unknown option".
        with pytest.raises(generalist.Error) as e:
            generalist.evolve("cartpole", out=tmp_path / flag, progress=False,
                              **{flag: object()})
        assert "unknown option" not in str(e.value), (flag, str(e.value))
    # The README's spelling works as written, and means what the flag means.
    summary = generalist.evolve("cartpole", out=tmp_path / "nostop", set_size=4, generations=3,
                                no_threshold_stop=True, progress=False)
    assert summary["status"] == "done"
    m = generalist.read_run(tmp_path / "nostop").manifest
    assert m["config"]["run"]["stop_at_threshold"] is False
    with pytest.raises(generalist.ArgumentError, match="contradict"):
        generalist.evolve("cartpole", out=tmp_path / "both", no_threshold_stop=True,
                          stop_at_threshold=True, progress=False)


def test_a_keyword_that_means_nothing_for_the_algorithm_or_schedule_is_refused(tmp_path):
    # The rule of `generalist evolve`'s flags, in the keywords' words.
    with pytest.raises(ValueError, match="with schedule walk1 it means nothing: drop it, or use schedule incremental"):
        generalist.evolve("cartpole", out=tmp_path / "order", schedule="walk1", incremental_order="param1-fastest",
                          progress=False)
    with pytest.raises(ValueError, match="patience .* with algo baseline it means nothing"):
        generalist.evolve("cartpole", out=tmp_path / "baseline", algo="baseline", patience=5, progress=False)
    assert not (tmp_path / "order").exists() and not (tmp_path / "baseline").exists()
    s = generalist.evolve("cartpole", out=tmp_path / "walk5", schedule="walk5", walk_neighbourhood="up-to",
                          generations=2, progress=False)
    assert s["status"] == "done"
