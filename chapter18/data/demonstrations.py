"""The data set D of expert state-action pairs, as arrays that keep each pair's trajectory.

The book's D is a list of pairs (s, a) grown by ``push!``; here it is states (n, state_dim),
action indices (n,) and episode numbers (n,), and "appending" makes a new data set.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from chapter18._validation import check_actions, check_array, check_positive_int

__all__ = ["Demonstrations", "as_demonstrations", "demonstration_arrays"]

_ANY = np.iinfo(np.int64).max


def _check_episode(name: str, episode, n: int) -> np.ndarray:
    """Episode numbers: (n,) non-negative integers (None: all 0, one trajectory)."""
    if episode is None:
        return np.zeros(n, dtype=np.int64)
    e = np.asarray(episode)
    whole = e.dtype.kind == "f" and np.isfinite(e).all() and (e == np.round(e)).all()
    if not (e.dtype.kind in "iu" or whole):
        raise TypeError(f"{name} must hold integer episode numbers, got dtype {e.dtype}")
    if e.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), one episode number per pair, got "
                         f"{e.shape}")
    e = e.astype(np.int64)
    if n and e.min() < 0:
        raise ValueError(f"{name} must hold episode numbers >= 0, found {e.min()}")
    return e


@dataclass(frozen=True)
class Demonstrations:
    """D: ``states`` (n, state_dim), ``actions`` (n,) in range, ``episode`` (n,) the trajectory of
    each pair (None: one trajectory); copied and read-only. Book: D of Algorithms 18.1 to 18.3."""

    states: np.ndarray
    actions: np.ndarray
    n_actions: int = 3
    episode: np.ndarray | None = None

    def __post_init__(self) -> None:
        n_actions = check_positive_int("n_actions", self.n_actions)
        s = check_array("states", self.states, ndim=2)
        a = check_actions("actions", self.actions, n_actions, s.shape[0])
        e = _check_episode("episode", self.episode, s.shape[0])
        for name, value in (("states", s), ("actions", a), ("episode", e)):
            value = value.copy()
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    def __len__(self) -> int:
        return int(self.actions.shape[0])

    state_dim = property(lambda self: int(self.states.shape[1]))

    def trajectories(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The (states, actions) of each trajectory, by episode number, pairs in order.
        Book: D as trajectories tau, as Sections 18.4 to 18.6 use it."""
        order = np.argsort(self.episode, kind="stable")
        cuts = np.flatnonzero(np.diff(self.episode[order])) + 1
        return [(self.states[i], self.actions[i]) for i in np.split(order, cuts) if i.size]

    def append(self, states, actions, episode=None) -> "Demonstrations":
        """A new data set: these pairs followed by the given ones (the book's ``push!``).
        The new pairs form new trajectories, numbered after this data set's: ``episode`` (None:
        one trajectory) is shifted by 1 + the largest episode number here.
        Book: Algorithm 18.2's ``push!(D, (s, a))``, as a new data set."""
        extra = Demonstrations(states, actions, self.n_actions, episode)
        if len(extra) and extra.state_dim != self.state_dim:
            raise ValueError(f"states must have {self.state_dim} columns like the data set, got "
                             f"{extra.state_dim}")
        shift = int(self.episode.max()) + 1 if len(self) else 0
        states = np.concatenate([self.states, extra.states])
        return Demonstrations(states, np.concatenate([self.actions, extra.actions]),
                              self.n_actions, np.concatenate([self.episode, extra.episode + shift]))

    def subset(self, index) -> "Demonstrations":
        """The pairs at ``index`` (slice, mask or integer array), episodes kept. Book: part of D."""
        try:
            states, actions, episode = self.states[index], self.actions[index], self.episode[index]
        except IndexError as exc:
            raise ValueError(f"index must select pairs of this data set of {len(self)} "
                             f"({exc})") from None
        return Demonstrations(states, actions, self.n_actions, episode)


def as_demonstrations(D, n_actions: int | None = None, name: str = "D") -> Demonstrations:
    """D as ``Demonstrations`` (from itself or a (states, actions) pair); empty D refused.
    Book: the data set D of Algorithms 18.1 to 18.3."""
    if isinstance(D, Demonstrations):
        same = n_actions in (None, D.n_actions)
        out = D if same else Demonstrations(D.states, D.actions, n_actions, D.episode)
    elif isinstance(D, tuple) and len(D) == 2:
        try:
            out = Demonstrations(D[0], D[1], 3 if n_actions is None else n_actions)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"{name}: {exc}") from None
    else:
        raise TypeError(f"{name} must be Demonstrations or a (states, actions) pair of arrays")
    if len(out) == 0:
        raise ValueError(f"{name} must not be empty (no state-action pairs)")
    return out


def demonstration_arrays(D, name: str = "D") -> tuple[np.ndarray, np.ndarray]:
    """The (states, actions) of D (``Demonstrations`` or a pair): states (n, state_dim) finite,
    actions (n,) integers >= 0 (the policy checks the upper end), n >= 1.
    Book: D of Algorithm 18.1."""
    if isinstance(D, Demonstrations):
        states, actions = D.states, D.actions
    elif isinstance(D, tuple) and len(D) == 2:
        try:
            states = check_array("states", D[0], ndim=2)
            actions = check_actions("actions", D[1], _ANY, states.shape[0])
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"{name}: {exc}") from None
    else:
        raise TypeError(f"{name} must be Demonstrations or a (states, actions) pair of arrays")
    if actions.shape[0] == 0:
        raise ValueError(f"{name} must not be empty (no state-action pairs)")
    return states, actions
