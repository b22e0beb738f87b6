"""The random numbers Gymnasium's own ``reset`` draws, drawn from the env's ``np_random``.

The native env says which draws its task's ``reset`` makes (``start_draws``): groups of
``uniform``, ``normal`` (scaled standard normals), BipedalWalker's ``terrain`` generator, and
``skip`` (draws that only move the generator on, such as the Biped's clouds). Drawing them in
Gymnasium's order from the env's own generator starts every episode exactly where Gymnasium's
env would start it for the same seed.

Where the generator is numpy's ``PCG64`` (Gymnasium's) and the task draws no normals, the
native module makes the draws itself from the generator's state (``bit_state``), which it hands
back to be set into the generator (``set_bit_state``): numpy's numbers, bit for bit, without a
numpy call per draw — and in a vector env's worker threads. ``draw`` here is numpy's own way,
used for the rest (Ant's normal velocity noise) and as the tests' oracle.
"""
from __future__ import annotations

import json
from typing import Any, Dict, List, Optional, Tuple

import numpy as np


BitState = Tuple[int, int, bool, int]


def bit_state(rng: np.random.Generator) -> Optional[BitState]:
    """``rng``'s PCG64 state as the native module takes it (``(state, inc, has_uint32,
    uinteger)``), or None for another bit generator."""
    s = rng.bit_generator.state
    if s.get("bit_generator") != "PCG64":
        return None
    return (s["state"]["state"], s["state"]["inc"], bool(s["has_uint32"]), int(s["uinteger"]))


def set_bit_state(rng: np.random.Generator, state: BitState) -> None:
    """Set a state the native module handed back into ``rng`` (a PCG64 generator)."""
    rng.bit_generator.state = {
        "bit_generator": "PCG64",
        "state": {"state": state[0], "inc": state[1]},
        "has_uint32": int(state[2]),
        "uinteger": state[3],
    }


def groups(spec_json: str) -> List[Dict[str, Any]]:
    """The draw groups of a native env's ``start_draws()``."""
    out: List[Dict[str, Any]] = json.loads(spec_json)
    return out


def draw(rng: np.random.Generator, spec: List[Dict[str, Any]]) -> np.ndarray:
    """Draw one episode's start from ``rng`` as Gymnasium's ``reset`` would."""
    out: List[np.ndarray] = []
    for g in spec:
        kind = g["kind"]
        if kind == "uniform":
            out.append(np.asarray(rng.uniform(low=g["low"], high=g["high"], size=g["n"]), dtype=np.float64))
        elif kind == "normal":
            out.append(np.asarray(g["scale"] * rng.standard_normal(g["n"]), dtype=np.float64))
        elif kind == "terrain":
            out.append(_terrain(rng, g["length"], g["startpad"], g["grass"]))
        elif kind == "skip":
            rng.uniform(0.0, 1.0, size=g["n"])  # as many doubles as n single draws
        else:  # pragma: no cover - a native module newer than this file
            raise ValueError(f"unknown start draw kind {kind!r}: update the generalist package")
    if len(out) == 1:
        return out[0]
    return np.concatenate(out) if out else np.zeros(0)


def _terrain(rng: np.random.Generator, length: int, startpad: int, grass: int) -> np.ndarray:
    """The normal terrain's draws in the order made: a kick for every point after the start pad
    that is not a grass restart, and a new counter each time the counter runs out.

    Drawn a run at a time: the kicks between two counters in one ``uniform(size=k)`` call,
    which yields the same numbers as ``k`` single draws."""
    draws: List[np.ndarray] = []
    i, counter, oneshot = 0, startpad, False
    while i < length:
        # The points i .. end-1, the counter running out at end-1 (a counter that starts at 0
        # never runs out: it only goes below).
        end = length if counter <= 0 else min(i + counter, length)
        first = max(i + 1 if oneshot else i, startpad + 1)
        if end > first:
            draws.append(rng.uniform(-1, 1, size=end - first))
        if counter <= 0 or end - i < counter:  # the terrain ends first
            break
        counter = int(rng.integers(grass // 2, grass))
        draws.append(np.array([float(counter)]))
        oneshot = True
        i = end
    return np.concatenate(draws) if draws else np.zeros(0)
