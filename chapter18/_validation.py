"""Input checks shared by every public function.

Each check raises ``ValueError`` (bad value) or ``TypeError`` (bad type) with a message that
names the argument and says what was expected, so a student sees "alpha must be a positive
finite number, got nan" rather than a broadcasting error from deep inside numpy.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable
from typing import Any

import numpy as np

from chapter18.sampling import as_rng

__all__ = ["check_actions", "check_array", "check_callable", "check_distribution",
           "check_finite_float", "check_indices", "check_in_open_interval",
           "check_nonnegative_float", "check_nonnegative_int", "check_positive_float",
           "check_positive_int", "check_probability", "check_rng", "check_states"]


def _is_bool(value: Any) -> bool:
    return isinstance(value, (bool, np.bool_))


def check_positive_int(name: str, value: Any) -> int:
    """Return ``value`` as an int if it is an integer >= 1 (bools refused)."""
    if _is_bool(value) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be a positive integer, got {value!r}")
    if value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def check_nonnegative_int(name: str, value: Any) -> int:
    """Return ``value`` as an int if it is an integer >= 0 (bools refused)."""
    if _is_bool(value) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be a non-negative integer, got {value!r}")
    if value < 0:
        raise ValueError(f"{name} must be a non-negative integer, got {value!r}")
    return int(value)


def check_finite_float(name: str, value: Any) -> float:
    """Return ``value`` as a float if it is a finite real number."""
    if _is_bool(value) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


def check_positive_float(name: str, value: Any) -> float:
    """Return ``value`` as a float if it is finite and > 0."""
    if _is_bool(value) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a positive finite number, got {value!r}")
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return value


def check_nonnegative_float(name: str, value: Any) -> float:
    """Return ``value`` as a float if it is finite and >= 0."""
    if _is_bool(value) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a non-negative finite number, got {value!r}")
    value = float(value)
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be a non-negative finite number, got {value!r}")
    return value


def check_probability(name: str, value: Any) -> float:
    """Return ``value`` as a float if it lies in the closed interval [0, 1]."""
    value = check_finite_float(name, value)
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{name} must be a probability in [0, 1], got {value!r}")
    return value


def check_in_open_interval(name: str, value: Any, low: float = 0.0, high: float = 1.0) -> float:
    """Return ``value`` as a float if ``low < value < high``."""
    value = check_finite_float(name, value)
    if not low < value < high:
        raise ValueError(f"{name} must lie in the open interval ({low:g}, {high:g}), got {value!r}")
    return value


def check_callable(name: str, value: Any) -> Callable:
    """Return ``value`` if it is callable."""
    if not callable(value):
        raise TypeError(f"{name} must be callable, got {type(value).__name__}")
    return value


def check_rng(name: str, value: Any) -> np.random.Generator:
    """``value`` as a Generator: an int seed or a ``numpy.random.Generator`` (see ``as_rng``).
    Call it once at the entry point and pass the Generator down (an int seed turned into a
    Generator again further down would restart the stream)."""
    return as_rng(value, name)


def check_array(name: str, value: Any, *, ndim: int | None = None,
                shape: tuple[int | None, ...] | None = None, finite: bool = True,
                nonempty: bool = False, dtype: type = float) -> np.ndarray:
    """Return ``value`` as a float (or given dtype) array after checking shape and finiteness.
    ``shape`` may hold ``None`` for a free axis. The input is never modified (copied to convert)."""
    if isinstance(value, (str, bytes)) or value is None:
        raise TypeError(f"{name} must be an array of numbers, got {type(value).__name__}")
    if type(value) is np.ndarray and value.dtype == dtype:
        arr = value  # the common case inside the package's loops: nothing to convert
    else:
        try:
            arr = np.asarray(value, dtype=dtype)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"{name} must be an array of numbers ({exc})") from None
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s), got shape {arr.shape}")
    if shape is not None:
        if arr.ndim != len(shape) or any(want is not None and got != want
                                         for got, want in zip(arr.shape, shape, strict=True)):
            want_txt = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
            raise ValueError(f"{name} must have shape {want_txt}, got {arr.shape}")
    if nonempty and arr.size == 0:
        raise ValueError(f"{name} must not be empty")
    if finite and arr.dtype.kind in "fc" and not np.isfinite(arr).all():
        raise ValueError(f"{name} must contain only finite numbers (found NaN or inf)")
    return arr


def check_states(name: str, value: Any, state_dim: int, *, nonempty: bool = False) -> np.ndarray:
    """Return a float array of shape (n, state_dim); a single state (state_dim,) is refused."""
    arr = check_array(name, value, nonempty=nonempty)
    if arr.ndim != 2 or arr.shape[1] != state_dim:
        raise ValueError(f"{name} must be an array of states with shape (n, {state_dim}), got "
                         f"shape {arr.shape}")
    return arr


def check_indices(name: str, value: Any, n_items: int, n: int | None = None,
                  what: str = "action") -> np.ndarray:
    """Return integer indices of shape (n,), each in {0, ..., n_items - 1} (actions or states)."""
    if isinstance(value, (str, bytes)) or value is None:
        raise TypeError(f"{name} must be an array of integer {what} indices")
    arr = np.asarray(value)
    kind = arr.dtype.kind  # 'i'/'u' integers, 'f' floats, 'b' bools (refused)
    if not (kind in "iu"
            or (kind == "f" and np.isfinite(arr).all() and (arr == np.round(arr)).all())):
        raise TypeError(f"{name} must hold integer {what} indices in {{0, ..., {n_items - 1}}}, "
                        f"got dtype {arr.dtype}")
    if arr.ndim != 1:
        raise ValueError(f"{name} must have shape (n,), got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise ValueError(f"{name} must have length {n} (one {what} per state), got {arr.shape[0]}")
    arr = arr.astype(np.int64, copy=False)
    if arr.size and (arr.min() < 0 or arr.max() >= n_items):  # one pass each, no temporaries
        bad = arr[(arr < 0) | (arr >= n_items)][0]
        raise ValueError(f"{name} must hold {what} indices in {{0, ..., {n_items - 1}}}, "
                         f"found {bad}")
    return arr


def check_actions(name: str, value: Any, n_actions: int, n: int | None = None) -> np.ndarray:
    """Integer action indices of shape (n,), each in {0, ..., n_actions - 1}."""
    return check_indices(name, value, n_actions, n)


def check_distribution(name: str, value: Any, size: int | None = None,
                       atol: float = 1e-8) -> np.ndarray:
    """Return a probability vector: non-negative entries summing to 1 (within ``atol``)."""
    arr = check_array(name, value, ndim=1, nonempty=True)
    if size is not None and arr.shape[0] != size:
        raise ValueError(f"{name} must have length {size}, got {arr.shape[0]}")
    if np.any(arr < -atol) or abs(arr.sum() - 1.0) > atol * max(1, arr.size):
        raise ValueError(f"{name} must be a probability distribution (non-negative, summing to 1)")
    return arr
