"""Ctrl-C during a long native call: a real SIGINT to a process in the middle of an
`Evaluator` call raises `KeyboardInterrupt` there within a fraction of a second, not when the
call would have returned."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

#: A child that makes an Evaluator of 16 Walker2d bodies, says so, and calls it on a population
#: whose episodes take far longer than the test waits (thousands of 1000-step episodes).
CHILD = textwrap.dedent(
    """
    import os, sys, time
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    import numpy as np
    import generalist

    bodies = [(0.2 + 0.05 * (k % 4), 0.2 + 0.05 * (k // 4)) for k in range(16)]
    ev = generalist.Evaluator("walker2d", bodies, threads=2, max_steps=1000)
    params = np.random.default_rng(0).normal(0, 0.01, (400, ev.n_params))
    print("calling", flush=True)
    t0 = time.monotonic()
    try:
        ev(params)
    except KeyboardInterrupt:
        print(f"interrupted {time.monotonic():.6f}", flush=True)
        sys.exit(3)
    print(f"returned after {time.monotonic() - t0:.1f} s", flush=True)
    """
)


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process is POSIX")
def test_sigint_interrupts_a_long_evaluator_call_within_a_fraction_of_a_second():
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert child.stdout.readline().strip() == "calling", child.stderr.read()
        time.sleep(1.5)  # well inside the call: its episodes are under way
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
    print(f"SIGINT to KeyboardInterrupt: {delay * 1000:.0f} ms")
    # The poll is every 20 ms; the rest is the episodes under way (one per worker thread).
    assert delay < 0.5, f"KeyboardInterrupt came {delay:.2f} s after SIGINT"
