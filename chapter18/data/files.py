"""Demonstrations on disk: ``.npz`` (numpy, no pickle) and ``.csv`` with named columns.

``save_demonstrations("drive.csv", D)`` writes D; ``load_demonstrations("drive.csv")`` reads it
back after checking all a hand-made or foreign file can get wrong, naming the file, the line (CSV,
from 1 as an editor counts) or row (npz, from 0 as numpy does) and the column. CSV::

    # chapter18 demonstrations: n_actions=3
    x,v,action,episode
    -0.5,0.0,1,0
    -0.50023,-0.00023,0,0

``#`` lines are comments; ``n_actions=K`` in one records the number of actions (otherwise pass
``n_actions=`` when loading). The header names the state columns, ``action`` (indices
0..n_actions - 1) and optionally ``episode`` (integers >= 0; without it the file is one
trajectory), in any order. State names default to ``x, v`` for 2-d states, ``s1, s2, ...``
otherwise (``state_names`` chooses them). Floats are written with ``repr``: round trips are exact.

NPZ: arrays ``states`` (n, state_dim), ``actions`` (n,), ``episode`` (n,) (optional),
``n_actions`` (a scalar) and ``state_names`` (state_dim,) strings, read with
``allow_pickle=False`` (numbers and strings only, never Python objects).
"""

from __future__ import annotations

import csv
import math
import os
import re
import zipfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from chapter18._validation import check_positive_int
from chapter18.data.demonstrations import Demonstrations, as_demonstrations

__all__ = ["default_state_names", "load_demonstrations", "save_demonstrations"]

FORMATS = (".npz", ".csv")
ACTION_COLUMN = "action"
EPISODE_COLUMN = "episode"
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]*$")
_N_ACTIONS = re.compile(r"n_actions\s*=\s*(\S*)")


def default_state_names(state_dim: int) -> tuple[str, ...]:
    """Column names for states: ``("x", "v")`` for 2-d states (the mountain car), else s1, s2, ...
    Book: not in the book (file format of this project)."""
    state_dim = check_positive_int("state_dim", state_dim)
    return ("x", "v") if state_dim == 2 else tuple(f"s{i + 1}" for i in range(state_dim))


def _check_path(path, for_reading: bool) -> Path:
    if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
        raise TypeError("path must be a file path (str or os.PathLike), got "
                        f"{type(path).__name__}")
    p = Path(path)
    if p.suffix.lower() not in FORMATS:
        raise ValueError(f"path must end in .npz or .csv, got {p.name!r}")
    if for_reading and not p.is_file():
        raise FileNotFoundError(f"path: no such file {str(p)!r}")
    return p


def _check_names(state_names, state_dim: int, argument: str = "state_names") -> tuple[str, ...]:
    if isinstance(state_names, str) or not isinstance(state_names, Sequence | np.ndarray):
        raise TypeError(f"{argument} must be a sequence of column names, got "
                        f"{type(state_names).__name__}")
    names = tuple(state_names)
    if len(names) != state_dim:
        raise ValueError(f"{argument} must hold {state_dim} names (one per state component), "
                         f"got {len(names)}")
    for i, name in enumerate(names):
        if not isinstance(name, str) or not _NAME.match(name):
            raise ValueError(f"{argument} must be simple names (letters, digits, _ . -; starting "
                             f"with a letter or _), got {name!r}")
        if name in (ACTION_COLUMN, EPISODE_COLUMN):
            raise ValueError(f"{argument} must not use {name!r} (the {name} column's name)")
        if name in names[:i]:
            raise ValueError(f"{argument} must be distinct, {name!r} appears twice")
    return names


def save_demonstrations(path, D, state_names: Sequence[str] | None = None,
                        n_actions: int | None = None) -> Path:
    """Write the data set D to ``path`` (``.npz`` or ``.csv``, by its suffix); return the path.
    ``D``: ``Demonstrations`` (episodes kept) or a (states, actions) pair (``n_actions`` actions,
    3 by default as the mountain car); an empty D is refused. ``state_names``: the state columns.
    Book: not in the book (the data set D of Algorithms 18.1 to 18.3, saved to a file)."""
    p = _check_path(path, for_reading=False)
    n_actions = None if n_actions is None else check_positive_int("n_actions", n_actions)
    D = as_demonstrations(D, n_actions, "D")
    names = (default_state_names(D.state_dim) if state_names is None
             else _check_names(state_names, D.state_dim))
    if p.suffix.lower() == ".npz":
        with open(p, "wb") as fh:
            np.savez(fh, states=D.states.astype(np.float64), actions=D.actions.astype(np.int64),
                     episode=D.episode.astype(np.int64), n_actions=np.int64(D.n_actions),
                     state_names=np.array(names, dtype=str))
        return p
    with open(p, "w", newline="") as fh:
        fh.write(f"# chapter18 demonstrations: n_actions={D.n_actions}\n")
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow([*names, ACTION_COLUMN, EPISODE_COLUMN])
        rows = zip(D.states.tolist(), D.actions.tolist(), D.episode.tolist(), strict=True)
        for state, action, ep in rows:
            writer.writerow([*(repr(float(v)) for v in state), str(action), str(ep)])
    return p


def load_demonstrations(path, n_actions: int | None = None, state_dim: int | None = None,
                        state_names: Sequence[str] | None = None) -> Demonstrations:
    """Read demonstrations written by ``save_demonstrations`` (or by hand) and check them.
    ``n_actions``: default what the file records (a file recording none needs it).
    ``state_dim`` and ``state_names``, when given, must match the file; the states come back in
    the order of ``state_names``. Checked: the layout, that every state is a finite number, every
    action an integer in {0, ..., n_actions - 1} and every episode an integer >= 0; a problem
    raises ValueError naming the file and the place.
    Book: not in the book (the data set D of Algorithms 18.1 to 18.3, read from a file)."""
    p = _check_path(path, for_reading=True)
    n_actions = None if n_actions is None else check_positive_int("n_actions", n_actions)
    state_dim = None if state_dim is None else check_positive_int("state_dim", state_dim)
    if state_names is not None:
        n = len(state_names) if state_dim is None else state_dim
        state_names = _check_names(state_names, n)
        state_dim = len(state_names)
    load = _load_npz if p.suffix.lower() == ".npz" else _load_csv
    return load(p, n_actions, state_dim, state_names)


def _resolve_n_actions(file: str, recorded, asked) -> int:
    if recorded is not None and asked is not None and recorded != asked:
        raise ValueError(f"{file}: the file records n_actions = {recorded} but n_actions = "
                         f"{asked} was asked for")
    if asked is None and recorded is None:
        raise ValueError(f"n_actions: {file} does not record the number of actions; "
                         "pass n_actions (3 for the mountain car, 2 for CartPole)")
    return asked if asked is not None else recorded


def _check_dims(file: str, names: tuple[str, ...], state_dim, state_names) -> list[int]:
    """Indices of the file's state columns in the order asked for."""
    quoted = lambda ns: ", ".join(repr(n) for n in ns)  # noqa: E731
    if state_names is not None:
        missing = [n for n in state_names if n not in names]
        extra = [n for n in names if n not in state_names]
        if missing or extra:
            parts = (([f"missing {quoted(missing)}"] if missing else [])
                     + ([f"unexpected {quoted(extra)}"] if extra else []))
            raise ValueError(f"{file}: the state columns {quoted(names)} do not match "
                             f"state_names {quoted(state_names)} ({'; '.join(parts)})")
        return [names.index(n) for n in state_names]
    if state_dim is not None and len(names) != state_dim:
        raise ValueError(f"{file}: {len(names)} state columns ({quoted(names)}), expected "
                         f"state_dim = {state_dim}")
    return list(range(len(names)))


def _action_range(n_actions: int) -> str:
    return f"{{0, ..., {n_actions - 1}}} (n_actions = {n_actions})"


def _load_csv(p: Path, n_actions, state_dim, state_names) -> Demonstrations:
    file = p.name
    try:
        text = p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{file}: not a text file in UTF-8 ({exc.reason} at byte "
                         f"{exc.start})") from None
    recorded, header, header_line, rows = None, None, 0, []
    reader = csv.reader(text.splitlines())
    for fields in reader:
        line_no = reader.line_num  # as an editor counts lines
        if fields and fields[0].lstrip().startswith("#"):
            m = _N_ACTIONS.search(",".join(fields)) if header is None else None
            if m:
                if not re.fullmatch(r"[0-9]+", m.group(1)) or int(m.group(1)) < 1:
                    raise ValueError(f"{file}: line {line_no}: n_actions must be a positive "
                                     f"integer, got {m.group(1)!r}")
                recorded = int(m.group(1))
        elif any(f.strip() for f in fields):  # blank lines are skipped
            if header is None:
                header, header_line = [f.strip() for f in fields], line_no
            else:
                rows.append((line_no, fields))
    if header is None:
        raise ValueError(f"{file}: the file is empty (expected a header line such as "
                         "'x,v,action')")
    where = f"{file}: line {header_line}"
    for i, name in enumerate(header):
        if not name:
            raise ValueError(f"{where}: column {i + 1} of the header has no name")
        if header.index(name) != i:
            raise ValueError(f"{where}: column {name!r} appears twice in the header")
    if ACTION_COLUMN not in header:
        raise ValueError(f"{where}: no {ACTION_COLUMN!r} column in the header (found "
                         f"{', '.join(map(repr, header))})")
    a_col = header.index(ACTION_COLUMN)
    e_col = header.index(EPISODE_COLUMN) if EPISODE_COLUMN in header else None
    s_cols = [i for i in range(len(header)) if i not in (a_col, e_col)]
    names = tuple(header[i] for i in s_cols)
    if not names:
        raise ValueError(f"{where}: no state columns (the header has only {ACTION_COLUMN!r})")
    order = _check_dims(file, names, state_dim, state_names)
    n_act = _resolve_n_actions(file, recorded, n_actions)
    if not rows:
        raise ValueError(f"{file}: no state-action pairs after the header (line {header_line})")
    states = np.empty((len(rows), len(names)))
    actions, episode = np.zeros((2, len(rows)), dtype=np.int64)
    for r, (line_no, fields) in enumerate(rows):
        if len(fields) != len(header):
            raise ValueError(f"{file}: line {line_no} has {len(fields)} fields, the header has "
                             f"{len(header)} columns")
        for j, c in enumerate(s_cols):
            states[r, j] = _state_value(f"{file}: line {line_no}, column {header[c]!r}", fields[c])
        actions[r] = _index_value(file, line_no, ACTION_COLUMN, fields[a_col], n_act)
        if e_col is not None:
            episode[r] = _index_value(file, line_no, EPISODE_COLUMN, fields[e_col], None)
    return Demonstrations(states[:, order], actions, n_act, episode)


def _state_value(where: str, field: str) -> float:
    if not (raw := field.strip()):
        raise ValueError(f"{where} is empty (expected a number)")
    try:
        value = float(raw)
    except ValueError:
        raise ValueError(f"{where}: {raw!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"{where} is {raw!r} (states must be finite numbers)")
    return value


def _index_value(file: str, line_no: int, column: str, field: str, n_actions: int | None) -> int:
    """An action index (n_actions given) or an episode number (n_actions None) from a field."""
    raw, where = field.strip(), f"{file}: line {line_no}, column {column!r}"
    what = "action index" if n_actions is not None else "episode number"
    if not raw:
        raise ValueError(f"{where} is empty (expected an {what})")
    try:
        number = int(raw) if re.fullmatch(r"[+-]?[0-9]+", raw) else float(raw)
    except ValueError:
        number = math.nan
    if not (math.isfinite(number) and number == int(number)):
        raise ValueError(f"{where}: {raw!r} is not an integer {what}")
    value = int(number)
    if n_actions is None and value < 0:
        raise ValueError(f"{where}: {value} is not an episode number (integers >= 0)")
    if n_actions is not None and not 0 <= value < n_actions:
        raise ValueError(f"{where}: {value} is not an action index in {_action_range(n_actions)}")
    return value


def _real(v: np.ndarray) -> bool:
    return v.dtype.kind in "iuf"


def _whole(file: str, key: str, v: np.ndarray, what: str, low: int | None = None) -> np.ndarray:
    """v as int64 after checking its entries are whole numbers (and >= low): else name the row."""
    bad = (~np.isfinite(v) | (v != np.round(v))) if v.dtype.kind == "f" else np.zeros(v.shape, bool)
    if low is not None:
        bad |= v < low
    if bad.any():
        r = np.flatnonzero(bad)[0]
        raise ValueError(f"{file}: {key!r} row {r} is {v[r]}, not {what}")
    return v.astype(np.int64)


def _load_npz(p: Path, n_actions, state_dim, state_names) -> Demonstrations:
    file = p.name
    try:
        archive = np.load(p, allow_pickle=False)
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
        raise ValueError(f"{file}: not a .npz file numpy can read ({exc})") from None
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise ValueError(f"{file}: holds a single array, not a .npz archive of named arrays")
    with archive:
        found, arrays = list(archive.files), {}
        keys = ("states", "actions", "episode", "n_actions", "state_names")
        for key in [k for k in keys if k in found]:
            try:
                arrays[key] = archive[key]
            except ValueError as exc:
                if "pickle" in str(exc):
                    msg = "only arrays of numbers and strings are read"
                    raise ValueError(f"{file}: array {key!r} holds Python objects (it needs "
                                     f"pickle); {msg}") from None
                raise ValueError(f"{file}: array {key!r} cannot be read ({exc})") from None
    for key in ("states", "actions"):
        if key not in arrays:
            listed = ", ".join(map(repr, found)) or "no arrays"
            raise ValueError(f"{file}: no array {key!r} (found {listed})")
    S, A, E = arrays["states"], arrays["actions"], arrays.get("episode")
    for key, v, ndim, shape, what in (("states", S, 2, "(n, state_dim)", "real numbers"),
                                      ("actions", A, 1, "(n,)", "integer action indices")):
        if v.ndim != ndim:
            raise ValueError(f"{file}: {key!r} must have shape {shape}, got {v.shape}")
        if not _real(v):
            raise ValueError(f"{file}: {key!r} must hold {what}, got dtype {v.dtype}")
    if A.shape[0] != S.shape[0]:
        raise ValueError(f"{file}: 'actions' has {A.shape[0]} entries but 'states' has "
                         f"{S.shape[0]} rows")
    if S.shape[0] == 0:
        raise ValueError(f"{file}: no state-action pairs (the arrays are empty)")
    recorded = None
    if "n_actions" in arrays:
        v = arrays["n_actions"]
        if v.shape != () or v.dtype.kind not in "iu" or int(v) < 1:
            raise ValueError(f"{file}: 'n_actions' must be a single positive integer, got {v!r}")
        recorded = int(v)
    names = default_state_names(S.shape[1])
    if "state_names" in arrays:
        v = arrays["state_names"]
        if v.ndim != 1 or v.dtype.kind != "U" or v.shape[0] != S.shape[1]:
            raise ValueError(f"{file}: 'state_names' must hold {S.shape[1]} strings (one per state "
                             f"column), got {v.dtype} of shape {v.shape}")
        try:
            names = _check_names([str(n) for n in v], S.shape[1], "'state_names'")
        except ValueError as exc:
            raise ValueError(f"{file}: {exc}") from None
    order = _check_dims(file, names, state_dim, state_names)
    n_act = _resolve_n_actions(file, recorded, n_actions)
    S = S.astype(np.float64)
    bad = np.argwhere(~np.isfinite(S))
    if bad.size:
        r, c = bad[0]
        raise ValueError(f"{file}: 'states' row {r}, column {names[c]!r} is {S[r, c]} (states "
                         "must be finite numbers)")
    A = _whole(file, "actions", A, "an integer action index")
    out = np.flatnonzero((A < 0) | (A >= n_act))
    if out.size:
        raise ValueError(f"{file}: 'actions' row {out[0]} is {A[out[0]]}, not an action index "
                         f"in {_action_range(n_act)}")
    if E is not None:
        if E.shape != A.shape or not _real(E):
            raise ValueError(f"{file}: 'episode' must hold {A.shape[0]} integers (one per pair), "
                             f"got {E.dtype} of shape {E.shape}")
        E = _whole(file, "episode", E, "an episode number (integers >= 0)", low=0)
    return Demonstrations(S[:, order], A, n_act, E)
