"""What every public call checks before the native module sees it, in one place: counts
(``threads``, ``seed``, ``max_steps``, …), bodies (tuples, arrays, or dicts keyed by the
registry's column names), parameter arrays, and actions — exactly as Gymnasium checks them:
a continuous action of exactly ``action_space.shape`` (never reshaped), a discrete one that
``action_space.contains`` (CartPole-v1's own check)."""
from __future__ import annotations

import numbers
from typing import Any, List, Literal, Mapping, Optional, Type, overload

import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from .errors import ActionError, ArgumentError, ArgumentTypeError, BodyError


#: A float64 array.
Floats = npt.NDArray[np.float64]

#: The largest count the native module takes (a 64-bit unsigned integer).
MOST = 2**64 - 1


@overload
def count(name: str, value: Any, *, least: int = 0, most: int = MOST, optional: Literal[False]) -> int: ...
@overload
def count(name: str, value: Any, *, least: int = 0, most: int = MOST, optional: bool = True) -> Optional[int]: ...
def count(name: str, value: Any, *, least: int = 0, most: int = MOST, optional: bool = True) -> Optional[int]:
    """``value`` as an int in ``[least, most]`` (None passes when ``optional``): a bool, a
    float or a string is refused as what it is, a number out of range as such (never
    pyo3's ``OverflowError``)."""
    if value is None and optional:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        kind = "None or an integer" if optional else "an integer"
        raise ArgumentTypeError(f"{name} is {value!r} ({type(value).__name__}): give {kind}")
    v = int(value)
    if v < least:
        raise ArgumentError(f"{name} is {v}: give an integer ≥ {least}" + (" or None" if optional else ""))
    if v > most:
        raise ArgumentError(f"{name} is {v}: give at most {most}")
    return v


def text(name: str, value: Any) -> str:
    """``value``, a name (``space``, ``network``, ``reset``), refused as what it is otherwise."""
    if not isinstance(value, str):
        raise ArgumentTypeError(f"{name} is {value!r} ({type(value).__name__}): give a name (a string)")
    return value


def _real(what: str, x: Any, error: Type[Exception]) -> Floats:
    """``x`` as a float64 array, refusing what is not real numbers (strings, complex numbers,
    objects) rather than casting it."""
    if isinstance(x, (str, bytes)):
        raise error(f"{what} is the string {x!r}: give numbers")
    try:
        a = np.asarray(x)
    except (ValueError, TypeError) as e:  # ragged nesting
        raise error(f"{what} is not an array of numbers: {e}") from None
    if a.dtype.kind == "c":
        raise error(f"{what} has complex values: give real numbers")
    if a.dtype.kind not in "iuf":
        raise error(f"{what} has values of type {a.dtype} ({a.ravel()[:1].tolist()}…): give numbers")
    return a.astype(np.float64, copy=False)


def body(info: Mapping[str, Any], space: str, b: Any, what: str = "the body") -> List[float]:
    """The values of body ``b`` of ``info``'s task in ``space``, in the space's order: a
    sequence or 1-D array of numbers, or a dict keyed by the space's column names (all of
    them, no other). Lengths and ranges are the native module's to check."""
    text("space", space)
    params = next((s["params"] for s in info["spaces"] if s["name"] == space), None)
    if isinstance(b, Mapping):
        if params is None:
            raise ArgumentError(f"{info['name']} has no body space {space!r}")
        columns: List[str] = [p["column"] for p in params]
        keys: List[Any] = list(b)
        wrong = [k for k in keys if k not in columns]
        missing = [c for c in columns if c not in b]
        if wrong or missing:
            says = f"unknown keys {wrong}" if wrong else f"no value for {missing}"
            raise BodyError(
                f"{what} as a dict has {says}: the {space} space of {info['name']} has the keys "
                f"{', '.join(columns)}"
            )
        b = [b[c] for c in columns]
    a = _real(what, b, BodyError)
    if a.ndim != 1:
        raise BodyError(f"{what} has shape {a.shape}: give one value per parameter (a 1-D sequence)")
    if not np.isfinite(a).all():
        raise BodyError(f"{what} has a value that is not finite ({a.tolist()}): give finite numbers")
    return [float(v) for v in a]


def rows(bs: Any) -> List[List[float]]:
    """Bodies for a call whose task is not known here (a run's): each a sequence or 1-D array
    of finite real numbers (the native module checks them against the task)."""
    _sequence_of_bodies(bs)
    out: List[List[float]] = []
    for k, b in enumerate(bs):
        if isinstance(b, Mapping):
            raise BodyError(f"body {k} is a dict: give its values in the space's order here")
        a = _real(f"body {k}", b, BodyError)
        if a.ndim != 1:
            raise BodyError(f"body {k} has shape {a.shape}: give one value per parameter (a 1-D sequence)")
        if not np.isfinite(a).all():
            raise BodyError(f"body {k} has a value that is not finite ({a.tolist()}): give finite numbers")
        out.append([float(v) for v in a])
    return out


def bodies(info: Mapping[str, Any], space: str, bs: Any) -> List[List[float]]:
    """Every body of ``bs`` (a sequence of bodies, or a 2-D array), checked as :func:`body`
    and named by position."""
    text("space", space)
    _sequence_of_bodies(bs)
    return [body(info, space, b, f"body {k}") for k, b in enumerate(bs)]


def _sequence_of_bodies(bs: Any) -> None:
    """Refuse what cannot be a sequence of bodies: text, a dict, or nothing to iterate."""
    if isinstance(bs, (str, bytes, Mapping)):
        raise BodyError(f"bodies is {type(bs).__name__}: give a sequence of bodies")
    try:
        iter(bs)
    except TypeError:
        raise ArgumentTypeError(
            f"bodies is {type(bs).__name__}: give a sequence of bodies or a CSV file"
        ) from None


def array(name: str, x: Any) -> Floats:
    """``x`` as a float64 array of real numbers (``ArgumentError`` for strings, complex numbers,
    objects)."""
    return _real(name, x, ArgumentError)


def params(x: Any) -> Floats:
    """Controller parameters for ``Evaluator``: a 1-D vector or a 2-D ``(popsize, n_params)``
    array of finite real numbers, as a contiguous float64 array."""
    a = _real("params", x, ArgumentError)
    if a.ndim not in (1, 2):
        raise ArgumentError(
            f"params have shape {a.shape}: give one parameter vector (1-D) or a (popsize, n_params) array"
        )
    if not np.isfinite(a).all():
        raise ArgumentError("params have values that are not finite (NaN or ±inf): give finite weights")
    return np.ascontiguousarray(a)


def action(space: spaces.Space[Any], a: Any) -> Any:
    """The action ``a`` of one env, checked against ``space``: for ``Discrete``, the int of an
    action the space contains (Gymnasium's own ``contains``: a Python int, numpy integer or 0-d
    integer array in range; 0.7, "1", numpy bools refused); for ``Box``, a float64 array of
    exactly ``space.shape``."""
    if isinstance(space, spaces.Discrete):
        # A plain int in range is what contains accepts without its numpy work (a step's
        # cost on CartPole is some 4 µs; contains alone is 2.7).
        if type(a) is int and space.start <= a < space.start + space.n:
            return a - int(space.start)
        if not space.contains(a):
            raise ActionError(f"{a!r} ({type(a).__name__}) is not an action of {space}: give an int in [0, {space.n})")
        return int(a) - int(space.start)
    if type(a) is np.ndarray and a.dtype == np.float64 and a.shape == space.shape:
        return np.ascontiguousarray(a)
    x = _real("the action", a, ActionError)
    if x.shape != space.shape:
        raise ActionError(f"the action has shape {x.shape}: {space} takes shape {space.shape}")
    return np.ascontiguousarray(x)


def actions(single: spaces.Space[Any], n: int, a: Any) -> npt.NDArray[Any]:
    """The actions of ``n`` envs of ``single``'s space, checked as :func:`action` checks one:
    shape exactly ``(n, *single.shape)`` (``(n,)`` for ``Discrete``, integers in range)."""
    if isinstance(single, spaces.Discrete):
        x = np.asarray(a)
        if x.shape != (n,) or x.dtype.kind not in "iu":
            raise ActionError(
                f"the actions have shape {x.shape} and type {x.dtype}: give ({n},) integers, one per env"
            )
        if x.size and (x.min() < 0 or x.max() >= single.n):
            raise ActionError(f"the actions {x.tolist()} are not all in {single}")
        return x.astype(np.int64, copy=False)
    x = _real("the actions", a, ActionError)
    want = (n,) + tuple(single.shape or ())
    if x.shape != want:
        raise ActionError(f"the actions have shape {x.shape}: give {want}, one row per env")
    return np.ascontiguousarray(x)


def reset_mask(options: Any, n: int) -> Optional[npt.NDArray[np.bool_]]:
    """The ``reset_mask`` of a vector env's ``reset(options=...)`` (None: reset every env), as
    Gymnasium's ``SyncVectorEnv`` checks it: a numpy bool array of shape ``(n,)`` with at least
    one True (``ArgumentTypeError`` for another type or dtype, ``ArgumentError`` for another
    shape or no True). Any other option is refused: these envs take none."""
    if options is None:
        return None
    if not isinstance(options, Mapping):
        raise ArgumentTypeError(f"options is {type(options).__name__}: give None or a dict")
    given: Mapping[Any, Any] = options
    unknown = [k for k in given if k != "reset_mask"]
    if unknown:
        raise ArgumentError(f"unknown reset options {unknown}: a vector env's reset takes only reset_mask")
    if "reset_mask" not in given:
        return None
    m: Any = given["reset_mask"]
    if not isinstance(m, np.ndarray):
        raise ArgumentTypeError(f"reset_mask is {type(m).__name__}: give a numpy array of {n} bools")
    if m.shape != (n,):
        raise ArgumentError(f"reset_mask has shape {m.shape}: give shape ({n},), one bool per env")
    if m.dtype != np.bool_:
        raise ArgumentTypeError(f"reset_mask has dtype {m.dtype}: give dtype=np.bool_")
    if not m.any():
        raise ArgumentError("reset_mask has no True value: mark at least one env to reset")
    return m


__all__ = ["action", "actions", "bodies", "body", "array", "count", "params", "reset_mask", "rows", "text"]
