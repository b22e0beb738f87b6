"""Shared fixtures: a small CartPole run evolved once per session, the repository root, and
the `generalist` binary (GENERALIST_BIN, set by `cargo xtask test`; the tests that need it
skip, saying so, where there is none)."""
import os
import shutil
import warnings
from pathlib import Path

import pytest

import generalist

# Gymnasium warns that Ant-v4 and Walker2d-v4 have v5 successors: the oracles are the v4 envs.
warnings.filterwarnings("ignore", message=".*is out of date.*")

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cartpole_run(tmp_path_factory) -> Path:
    """A finished 4-body CartPole run of 12 generations with two clusters' worth of budget."""
    out = tmp_path_factory.mktemp("runs") / "cartpole"
    summary = generalist.evolve(
        "cartpole", out=out, set_size=4, seed=3, generations=12, patience=3, progress=False
    )
    assert summary["status"] == "done"
    generalist.evaluate_run(out, ["default", "local"])
    return out


@pytest.fixture(scope="session")
def generalist_bin() -> Path:
    """The `generalist` command: GENERALIST_BIN, else the workspace's debug build."""
    env = os.environ.get("GENERALIST_BIN")
    if env:
        return Path(env)
    for p in (ROOT / "target" / "debug" / "generalist", shutil.which("generalist")):
        if p and Path(p).is_file():
            return Path(p)
    pytest.skip(
        "no generalist binary (the command-line oracle of this test): set GENERALIST_BIN to one, "
        "or build it with `cargo build -p generalist-cli` (target/debug/generalist); "
        "`cargo xtask test` and `cargo xtask wheel --check` set it"
    )
