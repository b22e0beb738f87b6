"""Ctrl-C during a long native call: a real SIGINT to a process in the middle of an
`Evaluator` call, a `rollout`, an `evaluate_run` or a `study.run` raises `KeyboardInterrupt` there within a
fraction of a second, not when the call would have returned, and leaves nothing half-written."""
import os
import signal
import subprocess
import sys
import time

import pytest

import generalist

#: A child that sets up a call (``SETUP``), says so, and makes it (``CALL``): each takes far
#: longer than the test waits. ``sys.argv[1]`` is a run directory for ``evaluate_run``.
CHILD = """
import os, signal, sys, time
# Python raises KeyboardInterrupt only where SIGINT was not ignored when it started; a suite
# run in the background of a shell without job control starts with it ignored.
signal.signal(signal.SIGINT, signal.default_int_handler)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np
import generalist
{setup}
print("calling", flush=True)
t0 = time.monotonic()
try:
    {call}
except KeyboardInterrupt:
    print(f"interrupted {{time.monotonic():.6f}}", flush=True)
    sys.exit(3)
print(f"returned after {{time.monotonic() - t0:.1f}} s", flush=True)
"""

CALLS = {
    # Thousands of 1000-step Walker2d episodes on 16 bodies.
    "Evaluator": (
        """
bodies = [(0.2 + 0.05 * (k % 4), 0.2 + 0.05 * (k // 4)) for k in range(16)]
ev = generalist.Evaluator("walker2d", bodies, threads=2, max_steps=1000)
params = np.random.default_rng(0).normal(0, 0.01, (400, ev.n_params))
""",
        "ev(params)",
    ),
    # One Ant episode of 200,000 steps (a still Ant stays healthy): about two minutes.
    "rollout": (
        """
c = generalist.Controller.from_params("ant", np.zeros(generalist.Evaluator("ant", [(0.2, 0.4)]).n_params))
""",
        "generalist.rollout(c, (0.2, 0.4), max_steps=200_000)",
    ),
    # A one-generation Walker2d run's controller on 2,000 bodies in one thread (some 8 s).
    "evaluate_run": (
        """
bodies = [(0.2 + 0.5 * i / 49, 0.2 + 0.5 * j / 39) for i in range(50) for j in range(40)]
""",
        "generalist.evaluate_run(sys.argv[1], bodies=bodies, name='many', threads=1)",
    ),
    # A study's one long Walker2d run (5000 generations, no stagnation stop before 4000).
    "study run": (
        """
study = sys.argv[1] + "-study"
generalist.study.plan("walker2d", out=study, runs=1, generations=5000, sizes=[1],
                      extra={"popsize": 8, "patience": 4000})
""",
        "generalist.study.run(study, threads=1, checkpoint_secs=0.1)",
    ),
    # Vector steps are short: Python checks for signals between them.
    "vector steps": (
        """
bodies = [(0.2 + 0.05 * (k % 4), 0.2 + 0.05 * (k // 4)) for k in range(16)]
env = generalist.make_vec("walker2d", bodies, threads=2)
env.reset(seed=0)
zeros = np.zeros((16, 6))
""",
        "while True: env.step(zeros)",
    ),
}


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process is POSIX")
@pytest.mark.parametrize("call", list(CALLS))
def test_sigint_interrupts_a_long_native_call_within_a_fraction_of_a_second(call, tmp_path):
    run = tmp_path / "run"
    generalist.evolve(
        "walker2d", out=run, set_size=1, seed=1, generations=1, popsize=4, progress=False, threads=1
    )
    before = sorted(p.relative_to(run) for p in run.rglob("*"))
    setup, line = CALLS[call]
    code = CHILD.format(setup=setup, call=line)
    child = subprocess.Popen(
        [sys.executable, "-c", code, str(run)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert child.stdout.readline().strip() == "calling", child.stderr.read()
        time.sleep(1.2)  # inside the call, its episodes under way
        assert child.poll() is None, "the call ended before the signal: make it longer"
        sent = time.monotonic()
        os.kill(child.pid, signal.SIGINT)
        out, err = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 3, f"no KeyboardInterrupt from the call: {out!r} {err!r}"
    caught = float(out.split()[1])  # time.monotonic is system-wide on Linux
    delay = caught - sent
    print(f"{call}: SIGINT to KeyboardInterrupt: {delay * 1000:.0f} ms")
    # The poll is every 20 ms; the rest is the episodes under way (one per worker thread),
    # 10–90 ms on a quiet machine. The bound leaves room for a loaded one (513 ms seen with a
    # study and two builds on the 2 cores): a call that ignored the signal would take seconds.
    assert delay < 1.0, f"KeyboardInterrupt came {delay:.2f} s after SIGINT"
    # Nothing half-written: the interrupted body set left no file in the run.
    assert sorted(p.relative_to(run) for p in run.rglob("*")) == before
    if call == "study run":
        # The study's run was checkpointed: the study says so, and goes on from there.
        state = generalist.study.status(tmp_path / "run-study")["runs"][0]
        assert state["state"] == "interrupted" and state["generation"] >= 1, state
