"""Demonstrations on disk: exact round trips, and every kind of broken file with its message."""

from __future__ import annotations

import re
import zipfile

import numpy as np
import pytest

from chapter18 import Demonstrations, load_demonstrations, save_demonstrations
from chapter18.data.files import default_state_names


def exactly(message: str) -> str:
    return "^" + re.escape(message) + "$"


def write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text)
    return path


def npz(tmp_path, name: str = "d.npz", **arrays):
    path = tmp_path / name
    np.savez(path, **arrays)
    return path


@pytest.fixture
def D(rng):
    return Demonstrations(rng.normal(size=(40, 2)) * [0.5, 0.03], rng.integers(0, 3, 40), 3)


# ----------------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("suffix", [".csv", ".npz", ".CSV"])
def test_round_trip_is_exact(tmp_path, D, suffix):
    path = save_demonstrations(tmp_path / f"drive{suffix}", D)
    E = load_demonstrations(path)
    np.testing.assert_array_equal(E.states, D.states)  # repr keeps every bit
    np.testing.assert_array_equal(E.actions, D.actions)
    assert E.n_actions == 3 and E.states.dtype == np.float64 and E.actions.dtype == np.int64


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_round_trip_with_other_problems(tmp_path, rng, suffix):
    names = ("cart_position", "cart_velocity", "pole_angle", "pole_angular_velocity")
    D = Demonstrations(rng.normal(size=(10, 4)), rng.integers(0, 2, 10), 2)
    path = save_demonstrations(tmp_path / f"cart{suffix}", D, state_names=names)
    E = load_demonstrations(path, n_actions=2, state_dim=4, state_names=names)
    np.testing.assert_array_equal(E.states, D.states)
    np.testing.assert_array_equal(E.actions, D.actions)
    # asking for the columns in another order returns them in that order
    E = load_demonstrations(path, state_names=names[::-1])
    np.testing.assert_array_equal(E.states, D.states[:, ::-1])


def test_csv_layout(tmp_path):
    D = Demonstrations([[-0.5, 0.0], [-0.499, 0.001]], [1, 2], 3)
    path = save_demonstrations(tmp_path / "d.csv", D)
    assert path.read_text() == (
        "# chapter18 demonstrations: n_actions=3\nx,v,action,episode\n"
        "-0.5,0.0,1,0\n-0.499,0.001,2,0\n"
    )
    assert default_state_names(4) == ("s1", "s2", "s3", "s4")


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_episodes_round_trip_exactly(tmp_path, rng, suffix):
    D = Demonstrations(
        rng.normal(size=(9, 2)), rng.integers(0, 3, 9), 3, [2, 2, 0, 0, 0, 7, 7, 7, 7]
    )
    E = load_demonstrations(save_demonstrations(tmp_path / f"t{suffix}", D))
    np.testing.assert_array_equal(E.episode, D.episode)
    assert E.episode.dtype == np.int64
    got, want = E.trajectories(), D.trajectories()
    assert [len(a) for _, a in got] == [3, 2, 4]  # by episode number: 0, 2, 7
    for (s1, a1), (s2, a2) in zip(got, want, strict=False):
        np.testing.assert_array_equal(s1, s2)
        np.testing.assert_array_equal(a1, a2)


def test_files_without_episodes_hold_one_trajectory(tmp_path):
    D = load_demonstrations(write(tmp_path, "old.csv", "x,v,action\n0,0,1\n1,1,2\n"), n_actions=3)
    np.testing.assert_array_equal(D.episode, [0, 0])
    D = load_demonstrations(
        npz(tmp_path, states=np.zeros((2, 2)), actions=np.array([0, 1])), n_actions=3
    )
    np.testing.assert_array_equal(D.episode, [0, 0])
    assert len(D.trajectories()) == 1
    # the episode column may come anywhere, as the others
    D = load_demonstrations(
        write(tmp_path, "o.csv", "episode,action,x,v\n4,1,0,0\n3,2,1,1\n"), n_actions=3
    )
    np.testing.assert_array_equal(D.episode, [4, 3])
    np.testing.assert_array_equal(D.states, [[0, 0], [1, 1]])


def test_hand_written_csv_without_metadata(tmp_path):
    path = write(tmp_path, "mine.csv", "action, v , x\n2, 0.01, -0.4\n\n0,-0.02,-0.3\n")
    D = load_demonstrations(path, n_actions=3)
    np.testing.assert_array_equal(D.states, [[0.01, -0.4], [-0.02, -0.3]])  # file order: v, x
    D = load_demonstrations(path, n_actions=3, state_names=["x", "v"])
    np.testing.assert_array_equal(D.states, [[-0.4, 0.01], [-0.3, -0.02]])
    np.testing.assert_array_equal(D.actions, [2, 0])


def test_csv_with_byte_order_mark_and_float_actions(tmp_path):
    path = tmp_path / "excel.csv"
    path.write_bytes("\ufeffx,v,action\n0.1,0.2,1.0\n".encode("utf-8"))
    D = load_demonstrations(path, n_actions=3)
    np.testing.assert_array_equal(D.actions, [1])


def test_npz_with_integer_states_and_float_actions(tmp_path):
    path = npz(
        tmp_path,
        states=np.array([[1, 2], [3, 4]]),
        actions=np.array([0.0, 2.0]),
        n_actions=np.int64(3),
    )
    D = load_demonstrations(path)
    np.testing.assert_array_equal(D.states, [[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_array_equal(D.actions, [0, 2])


def test_saving_does_not_change_D_and_refuses_bad_arguments(tmp_path, D):
    states = D.states.copy()
    save_demonstrations(tmp_path / "d.npz", D)
    np.testing.assert_array_equal(D.states, states)
    with pytest.raises(ValueError, match=exactly("path must end in .npz or .csv, got 'd.txt'")):
        save_demonstrations(tmp_path / "d.txt", D)
    with pytest.raises(
        TypeError, match=exactly("path must be a file path (str or os.PathLike), got int")
    ):
        save_demonstrations(3, D)
    with pytest.raises(ValueError, match=exactly("D must not be empty (no state-action pairs)")):
        save_demonstrations(tmp_path / "e.csv", Demonstrations(np.zeros((0, 2)), np.zeros(0, int)))
    with pytest.raises(TypeError, match="D must be Demonstrations"):
        save_demonstrations(tmp_path / "e.csv", [1, 2])
    with pytest.raises(ValueError, match="^D: actions must hold action indices"):
        save_demonstrations(tmp_path / "e.csv", (np.zeros((2, 2)), [0, 3]))
    with pytest.raises(
        ValueError, match=exactly("state_names must hold 2 names (one per state component), got 3")
    ):
        save_demonstrations(tmp_path / "e.csv", D, state_names=("a", "b", "c"))
    with pytest.raises(
        ValueError, match=exactly("state_names must be distinct, 'a' appears twice")
    ):
        save_demonstrations(tmp_path / "e.csv", D, state_names=("a", "a"))
    with pytest.raises(
        ValueError, match=exactly("state_names must not use 'action' (the action column's name)")
    ):
        save_demonstrations(tmp_path / "e.csv", D, state_names=("x", "action"))
    with pytest.raises(
        ValueError, match=exactly("state_names must not use 'episode' (the episode column's name)")
    ):
        save_demonstrations(tmp_path / "e.csv", D, state_names=("episode", "v"))
    with pytest.raises(ValueError, match="state_names must be simple names"):
        save_demonstrations(tmp_path / "e.csv", D, state_names=("x", "my speed"))
    with pytest.raises(TypeError, match="state_names must be a sequence"):
        save_demonstrations(tmp_path / "e.csv", D, state_names="xv")
    with pytest.raises(ValueError, match="n_actions"):
        save_demonstrations(tmp_path / "e.csv", D, n_actions=0)


# ------------------------------------------------------------------------------ broken CSV files

CSV_CASES = [
    ("", None, "b.csv: the file is empty (expected a header line such as 'x,v,action')"),
    (
        "# only a comment\n\n",
        3,
        "b.csv: the file is empty (expected a header line such as 'x,v,action')",
    ),
    ("x,v\n0,0\n", 3, "b.csv: line 1: no 'action' column in the header (found 'x', 'v')"),
    ("x,x,action\n0,0,0\n", 3, "b.csv: line 1: column 'x' appears twice in the header"),
    ("x,,action\n0,0,0\n", 3, "b.csv: line 1: column 2 of the header has no name"),
    ("action\n0\n", 3, "b.csv: line 1: no state columns (the header has only 'action')"),
    ("x,v,action\n", 3, "b.csv: no state-action pairs after the header (line 1)"),
    ("x,v,action\n0,0,1\n0,0\n", 3, "b.csv: line 3 has 2 fields, the header has 3 columns"),
    ("x,v,action\n0,0,1\n0,0,1,5\n", 3, "b.csv: line 3 has 4 fields, the header has 3 columns"),
    ("# c\nx,v,action\n0,abc,1\n", 3, "b.csv: line 3, column 'v': 'abc' is not a number"),
    ("x,v,action\n0,,1\n", 3, "b.csv: line 2, column 'v' is empty (expected a number)"),
    (
        "x,v,action\n0,0,1\nnan,0,1\n",
        3,
        "b.csv: line 3, column 'x' is 'nan' (states must be finite numbers)",
    ),
    (
        "x,v,action\n0,-inf,1\n",
        3,
        "b.csv: line 2, column 'v' is '-inf' (states must be finite numbers)",
    ),
    (
        "x,v,action\n0,0,1.5\n",
        3,
        "b.csv: line 2, column 'action': '1.5' is not an integer action index",
    ),
    (
        "x,v,action\n0,0,left\n",
        3,
        "b.csv: line 2, column 'action': 'left' is not an integer action index",
    ),
    ("x,v,action\n0,0,\n", 3, "b.csv: line 2, column 'action' is empty (expected an action index)"),
    (
        "x,v,action\n0,0,1\n0,0,3\n",
        3,
        "b.csv: line 3, column 'action': 3 is not an action index in {0, ..., 2} (n_actions = 3)",
    ),
    (
        "x,v,action\n0,0,-1\n",
        3,
        "b.csv: line 2, column 'action': -1 is not an action index in {0, ..., 2} (n_actions = 3)",
    ),
    (
        "# n_actions=2\nx,v,action\n0,0,2\n",
        None,
        "b.csv: line 3, column 'action': 2 is not an action index in {0, ..., 1} (n_actions = 2)",
    ),
    (
        "x,v,action,episode\n0,0,1,0\n0,0,1,1.5\n",
        3,
        "b.csv: line 3, column 'episode': '1.5' is not an integer episode number",
    ),
    (
        "x,v,action,episode\n0,0,1,first\n",
        3,
        "b.csv: line 2, column 'episode': 'first' is not an integer episode number",
    ),
    (
        "x,v,action,episode\n0,0,1,\n",
        3,
        "b.csv: line 2, column 'episode' is empty (expected an episode number)",
    ),
    (
        "x,v,action,episode\n0,0,1,-1\n",
        3,
        "b.csv: line 2, column 'episode': -1 is not an episode number (integers >= 0)",
    ),
    (
        "x,v,action,episode\n0,0,1,2.0\n0,0,1\n",
        3,
        "b.csv: line 3 has 3 fields, the header has 4 columns",
    ),
    (
        "# n_actions=two\nx,v,action\n0,0,1\n",
        None,
        "b.csv: line 1: n_actions must be a positive integer, got 'two'",
    ),
    (
        "# n_actions=0\nx,v,action\n0,0,1\n",
        None,
        "b.csv: line 1: n_actions must be a positive integer, got '0'",
    ),
    (
        "# n_actions=3\nx,v,action\n0,0,1\n",
        2,
        "b.csv: the file records n_actions = 3 but n_actions = 2 was asked for",
    ),
    (
        "x,v,action\n0,0,1\n",
        None,
        "n_actions: b.csv does not record the number of actions; "
        "pass n_actions (3 for the mountain car, 2 for CartPole)",
    ),
]


@pytest.mark.parametrize("text, n_actions, message", CSV_CASES)
def test_broken_csv_files(tmp_path, text, n_actions, message):
    path = write(tmp_path, "b.csv", text)
    with pytest.raises(ValueError, match=exactly(message)):
        load_demonstrations(path, n_actions=n_actions)


def test_csv_that_does_not_match_the_problem(tmp_path):
    path = write(tmp_path, "b.csv", "x,speed,action\n0,0,1\n")
    with pytest.raises(
        ValueError, match=exactly("b.csv: 2 state columns ('x', 'speed'), expected state_dim = 4")
    ):
        load_demonstrations(path, n_actions=3, state_dim=4)
    with pytest.raises(
        ValueError,
        match=exactly(
            "b.csv: the state columns 'x', 'speed' do not match state_names 'x', 'v' "
            "(missing 'v'; unexpected 'speed')"
        ),
    ):
        load_demonstrations(path, n_actions=3, state_names=("x", "v"))


def test_csv_that_is_not_text(tmp_path):
    path = tmp_path / "b.csv"
    path.write_bytes(b"x,v,action\n\xff\xfe,0,1\n")
    with pytest.raises(
        ValueError, match=r"^b\.csv: not a text file in UTF-8 \(invalid start byte at byte 11\)$"
    ):
        load_demonstrations(path, n_actions=3)


# ------------------------------------------------------------------------------ broken npz files

GOOD_S = np.zeros((3, 2))
GOOD_A = np.array([0, 1, 2])

NPZ_CASES = [
    (dict(states=GOOD_S), None, "b.npz: no array 'actions' (found 'states')"),
    (
        dict(action=GOOD_A, states=GOOD_S),
        None,
        "b.npz: no array 'actions' (found 'action', 'states')",
    ),
    (
        dict(states=np.zeros(3), actions=GOOD_A),
        3,
        "b.npz: 'states' must have shape (n, state_dim), got (3,)",
    ),
    (
        dict(states=np.array([["a", "b"]] * 3), actions=GOOD_A),
        3,
        "b.npz: 'states' must hold real numbers, got dtype <U1",
    ),
    (
        dict(states=np.ones((3, 2), dtype=bool), actions=GOOD_A),
        3,
        "b.npz: 'states' must hold real numbers, got dtype bool",
    ),
    (
        dict(states=np.zeros((3, 2), dtype=complex), actions=GOOD_A),
        3,
        "b.npz: 'states' must hold real numbers, got dtype complex128",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A[:, None]),
        3,
        "b.npz: 'actions' must have shape (n,), got (3, 1)",
    ),
    (
        dict(states=GOOD_S, actions=np.array(["0", "1", "2"])),
        3,
        "b.npz: 'actions' must hold integer action indices, got dtype <U1",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A[:2]),
        3,
        "b.npz: 'actions' has 2 entries but 'states' has 3 rows",
    ),
    (
        dict(states=np.zeros((0, 2)), actions=np.zeros(0, int)),
        3,
        "b.npz: no state-action pairs (the arrays are empty)",
    ),
    (
        dict(states=np.array([[0.0, 0.0], [0.0, np.nan], [0, 0]]), actions=GOOD_A),
        3,
        "b.npz: 'states' row 1, column 'v' is nan (states must be finite numbers)",
    ),
    (
        dict(
            states=np.array([[0.0, 0.0], [0.0, 0.0], [np.inf, 0]]),
            actions=GOOD_A,
            state_names=np.array(["pos", "vel"]),
        ),
        3,
        "b.npz: 'states' row 2, column 'pos' is inf (states must be finite numbers)",
    ),
    (
        dict(states=GOOD_S, actions=np.array([0.0, 1.5, 2.0])),
        3,
        "b.npz: 'actions' row 1 is 1.5, not an integer action index",
    ),
    (
        dict(states=GOOD_S, actions=np.array([0.0, 1.0, np.nan])),
        3,
        "b.npz: 'actions' row 2 is nan, not an integer action index",
    ),
    (
        dict(states=GOOD_S, actions=np.array([0, 3, 1])),
        3,
        "b.npz: 'actions' row 1 is 3, not an action index in {0, ..., 2} (n_actions = 3)",
    ),
    (
        dict(states=GOOD_S, actions=np.array([0, -2, 1])),
        3,
        "b.npz: 'actions' row 1 is -2, not an action index in {0, ..., 2} (n_actions = 3)",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A, n_actions=np.array([3, 3])),
        None,
        "b.npz: 'n_actions' must be a single positive integer, got array([3, 3])",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A, n_actions=np.float64(3.0)),
        None,
        "b.npz: 'n_actions' must be a single positive integer, got array(3.)",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A, n_actions=np.int64(2)),
        None,
        "b.npz: 'actions' row 2 is 2, not an action index in {0, ..., 1} (n_actions = 2)",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A, n_actions=np.int64(3)),
        4,
        "b.npz: the file records n_actions = 3 but n_actions = 4 was asked for",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A),
        None,
        "n_actions: b.npz does not record the number of actions; "
        "pass n_actions (3 for the mountain car, 2 for CartPole)",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A, episode=np.array([0, 0.5, 1])),
        3,
        "b.npz: 'episode' row 1 is 0.5, not an episode number (integers >= 0)",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A, episode=np.array([0, 0, -3])),
        3,
        "b.npz: 'episode' row 2 is -3, not an episode number (integers >= 0)",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A, episode=np.array([0, 1])),
        3,
        "b.npz: 'episode' must hold 3 integers (one per pair), got int64 of shape (2,)",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A, episode=np.array(["a", "b", "c"])),
        3,
        "b.npz: 'episode' must hold 3 integers (one per pair), got <U1 of shape (3,)",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A, state_names=np.array(["x"])),
        3,
        "b.npz: 'state_names' must hold 2 strings (one per state column), got <U1 of shape (1,)",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A, state_names=np.array([1, 2])),
        3,
        "b.npz: 'state_names' must hold 2 strings (one per state column), got int64 of shape (2,)",
    ),
    (
        dict(states=GOOD_S, actions=GOOD_A, state_names=np.array(["x", "x"])),
        3,
        "b.npz: 'state_names' must be distinct, 'x' appears twice",
    ),
]


@pytest.mark.parametrize("arrays, n_actions, message", NPZ_CASES)
def test_broken_npz_files(tmp_path, arrays, n_actions, message):
    path = npz(tmp_path, "b.npz", **arrays)
    with pytest.raises(ValueError, match=exactly(message)):
        load_demonstrations(path, n_actions=n_actions)


def test_npz_with_pickled_objects_is_refused(tmp_path):
    path = tmp_path / "b.npz"
    np.savez(path, states=np.array([[0.0, 1.0]], dtype=object), actions=np.array([0]))
    with pytest.raises(
        ValueError,
        match=exactly(
            "b.npz: array 'states' holds Python objects (it needs pickle); "
            "only arrays of numbers and strings are read"
        ),
    ):
        load_demonstrations(path, n_actions=3)


def test_files_that_are_not_npz(tmp_path):
    path = write(tmp_path, "b.npz", "x,v,action\n")
    with pytest.raises(ValueError, match=r"^b\.npz: not a \.npz file numpy can read \("):
        load_demonstrations(path)
    path = tmp_path / "one.npz"
    with open(path, "wb") as fh:
        np.save(fh, np.zeros(3))
    with pytest.raises(
        ValueError,
        match=exactly("one.npz: holds a single array, not a .npz archive of named arrays"),
    ):
        load_demonstrations(path)
    path = tmp_path / "cut.npz"
    np.savez(path, states=GOOD_S, actions=GOOD_A)
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(ValueError, match=r"^cut\.npz: not a \.npz file numpy can read \("):
        load_demonstrations(path)
    assert not zipfile.is_zipfile(path)


def test_npz_that_does_not_match_the_problem(tmp_path):
    path = npz(tmp_path, "b.npz", states=GOOD_S, actions=GOOD_A, n_actions=np.int64(3))
    with pytest.raises(
        ValueError, match=exactly("b.npz: 2 state columns ('x', 'v'), expected state_dim = 3")
    ):
        load_demonstrations(path, state_dim=3)
    with pytest.raises(
        ValueError,
        match=exactly(
            "b.npz: the state columns 'x', 'v' do not match state_names 'a', 'v' "
            "(missing 'a'; unexpected 'x')"
        ),
    ):
        load_demonstrations(path, state_names=["a", "v"])


def test_bad_load_arguments(tmp_path):
    with pytest.raises(FileNotFoundError, match="^path: no such file"):
        load_demonstrations(tmp_path / "missing.csv")
    with pytest.raises(ValueError, match=exactly("path must end in .npz or .csv, got 'd.json'")):
        load_demonstrations(tmp_path / "d.json")
    with pytest.raises(TypeError, match="path must be a file path"):
        load_demonstrations(None)
    path = write(tmp_path, "d.csv", "x,v,action\n0,0,1\n")
    with pytest.raises(ValueError, match="n_actions must be a positive integer"):
        load_demonstrations(path, n_actions=0)
    with pytest.raises(TypeError, match="state_dim must be a positive integer"):
        load_demonstrations(path, n_actions=3, state_dim=2.0)
    with pytest.raises(
        ValueError, match=exactly("state_names must hold 3 names (one per state component), got 2")
    ):
        load_demonstrations(path, n_actions=3, state_dim=3, state_names=["x", "v"])
