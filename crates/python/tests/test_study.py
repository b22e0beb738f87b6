"""Studies from Python: plan, run, status and report as the CLI does them, the plan the CLI's."""
import json
import os
import subprocess

import pytest

import generalist


SETS = {"one": "lattice:0.1:0:1,0.5:0:1", "four": "lattice:0.1:0.1:2,0.5:0.2:2"}


def plan_two_sets(out, **kw):
    return generalist.study.plan(
        "cartpole",
        out=out,
        runs=2,
        generations=4,
        learn=SETS,
        eval_bodies={"far@cart-mass": "sample:3:7", "mine": [[0.3, 0.7], [0.4, 0.9]]},
        **kw,
    )


def test_a_study_of_learning_sets_is_planned_run_and_reported_from_python(tmp_path):
    out = tmp_path / "study"
    p = plan_two_sets(out)
    assert p["runs"] == 4 and p["task"] == "cartpole" and p["budget"] == "custom"
    assert [g.split(" [")[0] for g in p["groups"]] == [
        "2 × one: 1 body of paper · generalist · incremental",
        "2 × four: 4 bodies of paper · generalist · incremental",
    ]
    # Planning the same again is a no-op; another plan is refused with the package's error.
    assert plan_two_sets(out)["runs"] == 4
    with pytest.raises(generalist.Error, match="already holds another study plan"):
        plan_two_sets(out, seed=9)
    before = generalist.study.status(out)
    assert (before["done"], before["pending"]) == (0, 4)
    assert {r["state"] for r in before["runs"]} == {"pending"}
    results = generalist.study.run(out, threads=1)
    assert [r["result"] for r in results] == ["completed"] * 4
    after = generalist.study.status(out)
    assert after["done"] == 4 and after["task"] == "cartpole"
    assert all(r["state"] == "done" and r["wall_s"] >= 0 for r in after["runs"])
    assert "4 done" in after["text"]
    # Again: every run skipped.
    assert {r["result"] for r in generalist.study.run(out, index=0)} == {"skipped"}
    md = generalist.study.report(out)
    assert md == out / "report" / "report.md"
    text = md.read_text()
    assert "### Learning-set series: inc-one-1bodies-g4, inc-four-4bodies-g4" in text
    assert "| more bodies → better fitness on `bodies-far` |" in text
    study = generalist.read_study(out)
    assert len(study.runs) == 4 and set(study.runs["group"]) == {
        "one: 1 body of paper · generalist · incremental",
        "four: 4 bodies of paper · generalist · incremental",
    }


def test_a_plan_from_python_is_the_plan_the_cli_writes(tmp_path, generalist_bin):
    ours = tmp_path / "py"
    plan_two_sets(ours, extra={"patience": 3}, seed=4)
    theirs = tmp_path / "cli"
    mine = tmp_path / "mine.csv"
    subprocess.run(
        [
            os.fspath(generalist_bin), "study", "plan", "cartpole", "--runs", "2", "--generations", "4",
            "--learn", "one=" + SETS["one"], "--learn", "four=" + SETS["four"],
            "--eval-bodies", "far@cart-mass=sample:3:7", "--out", os.fspath(theirs),
            "--", "--patience", "3", "--seed", "4",
        ],
        check=True,
        capture_output=True,
    )
    a = json.loads((ours / "study.json").read_text())
    b = json.loads((theirs / "study.json").read_text())
    # The same runs; the Python plan also holds its list-given set `mine`.
    assert a["runs"][0]["config"] == b["runs"][0]["config"]
    assert [r["dir"] for r in a["runs"]] == [r["dir"] for r in b["runs"]]
    assert [s["name"] for s in a["bodies"]] == ["far", "mine"]
    assert a["bodies"][0] == b["bodies"][0]
    assert not mine.exists()


def test_bad_study_inputs_raise_the_packages_errors_and_write_nothing(tmp_path):
    out = tmp_path / "s"
    with pytest.raises(generalist.ArgumentError, match="unknown option `bogus`"):
        generalist.study.plan("cartpole", out=out, extra={"bogus": 1})
    with pytest.raises(generalist.Error, match="set_size"):
        generalist.study.plan("cartpole", out=out, extra={"set_size": 4})
    with pytest.raises(generalist.Error, match="given twice|is given twice"):
        generalist.study.plan("cartpole", out=out, learn={"a": SETS["one"], "a@paper": SETS["four"]})
    with pytest.raises(generalist.ArgumentTypeError, match="dict of set names"):
        generalist.study.plan("cartpole", out=out, learn=["one"])  # type: ignore[arg-type]
    with pytest.raises(generalist.Error, match="budget"):
        generalist.study.plan("cartpole", out=out, budget="huge")
    with pytest.raises(generalist.ArgumentError, match="parallel"):
        generalist.study.run(out, parallel=0)
    assert not out.exists()
    with pytest.raises(generalist.Error):
        generalist.study.status(out)
    d = generalist.study.plan("cartpole", out=out, runs=1, generations=2, learn=SETS, dry_run=True)
    assert d["runs"] == 2 and not out.exists()
