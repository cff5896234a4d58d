"""The hex world (appendix F.1): layout, dynamics, rewards, hand-checked values, the map plots."""

from __future__ import annotations

import numpy as np
import pytest

from chapter18 import HexWorld
from chapter18.problems.hex_world import STANDARD_HEXES

# fmt: off
FACTS_ORDER = [(0, 0), (1, 0), (2, 0), (3, 0), (0, 1), (1, 1), (2, 1), (-1, 2), (0, 2), (1, 2),
               (2, 2), (3, 2), (4, 2), (5, 2), (6, 2), (7, 2), (8, 2), (4, 1), (5, 0), (6, 0),
               (7, 0), (7, 1), (8, 1), (9, 0)]
# fmt: on


@pytest.fixture(scope="module")
def world():
    return HexWorld()


def test_layout_and_shapes(world):
    assert list(world.hexes) == FACTS_ORDER == list(STANDARD_HEXES)
    assert world.T.shape == (25, 6, 25) and world.R.shape == (25, 6) and world.gamma == 0.9
    assert world.terminal == 24 and world.n_tiles == 24
    np.testing.assert_allclose(world.T.sum(axis=2), 1.0)
    np.testing.assert_allclose(world.b[:24], 1 / 24)
    assert world.b[24] == 0.0
    assert world.special == {(0, 1): 5.0, (2, 0): -10.0, (9, 0): 10.0}


def test_interior_tile_moves_and_veers(world):
    s = world.state_index((1, 1))  # all six neighbours are on the map
    east, ne, se = (world.state_index(h) for h in ((2, 1), (1, 2), (2, 0)))
    assert world.T[s, 0, east] == pytest.approx(0.7)
    assert world.T[s, 0, ne] == pytest.approx(0.15)  # counter-clockwise veer
    assert world.T[s, 0, se] == pytest.approx(0.15)  # clockwise veer
    np.testing.assert_array_equal(world.R[s], 0.0)


def test_bumping_into_the_edge(world):
    s = world.state_index((0, 0))
    # west (index 3): (-1, 0) is off the map (0.7), north-west (-1, 1) off (0.15),
    # south-west (0, -1) off (0.15)
    assert world.T[s, 3, s] == pytest.approx(1.0)
    assert world.R[s, 3] == pytest.approx(-1.0)
    # east: (1, 0) on the map 0.7; veers to NE (0, 1) on the map, SE (1, -1) off the map
    assert world.T[s, 0, world.state_index((1, 0))] == pytest.approx(0.7)
    assert world.T[s, 0, world.state_index((0, 1))] == pytest.approx(0.15)
    assert world.T[s, 0, s] == pytest.approx(0.15)
    assert world.R[s, 0] == pytest.approx(-0.15)


def test_special_tiles_and_terminal(world):
    for hex_, r in world.special.items():
        k = world.state_index(hex_)
        np.testing.assert_array_equal(world.T[k, :, 24], 1.0)
        np.testing.assert_array_equal(world.R[k], r)
    np.testing.assert_array_equal(world.T[24, :, 24], 1.0)
    np.testing.assert_array_equal(world.R[24], 0.0)


def test_straight_line():
    line = HexWorld.straight_line()
    assert line.hexes == tuple((i, 0) for i in range(7))
    assert line.T.shape == (8, 6, 8) and line.special == {(6, 0): 10.0}


def test_value_iteration_hand_checked():
    line = HexWorld.straight_line()
    V, _ = line.value_iteration()
    # From (5, 0) going east: 0.7 to the +10 tile, 0.3 bumps (both veers leave the one-row map)
    # and stays: V = -0.3 + 0.9 (0.7 * 10 + 0.3 V)  =>  V = 6 / 0.73.
    assert V[5] == pytest.approx(6 / 0.73, abs=1e-9)
    assert V[6] == pytest.approx(10.0) and V[7] == 0.0
    # One tile further west: V(4, 0) = -0.3 + 0.9 (0.7 V(5, 0) + 0.3 V(4, 0)).
    assert V[4] == pytest.approx((-0.3 + 0.63 * 6 / 0.73) / 0.73, abs=1e-9)
    world = HexWorld()
    Vw, _ = world.value_iteration()
    assert Vw[world.state_index((9, 0))] == pytest.approx(10.0)
    assert Vw[world.state_index((2, 0))] == pytest.approx(-10.0)
    assert Vw[world.state_index((0, 1))] == pytest.approx(5.0)
    np.testing.assert_allclose(Vw, (world.R + 0.9 * world.T @ Vw).max(axis=1), atol=1e-9)


def test_bad_construction():
    with pytest.raises(ValueError, match="special"):
        HexWorld(special={(50, 50): 1.0})
    with pytest.raises(ValueError, match="p_intended"):
        HexWorld(p_intended=1.5)
    with pytest.raises(ValueError, match="gamma"):
        HexWorld(gamma=1.2)
    with pytest.raises(ValueError, match="hex_"):
        HexWorld().state_index((42, 0))


def test_tile_features(world):
    F = world.tile_features()
    assert F.shape == (25, 24)
    np.testing.assert_array_equal(F[:24], np.eye(24))
    np.testing.assert_array_equal(F[24], 0.0)


def test_hex_plots_draw_every_tile(world):
    from chapter18.plotting.car import new_figure
    from chapter18.plotting.hex import (
        draw_hex_policy,
        draw_hex_rewards,
        draw_hex_values,
        draw_hex_visitation,
        hex_vertices,
    )

    _fig, axes = new_figure(8, 6, 2, 2)
    V, _ = world.value_iteration()
    coll = draw_hex_values(axes[0, 0], world, V)
    assert len(coll.get_paths()) == 24
    draw_hex_rewards(axes[0, 1], world)
    x = world.discounted_visitation(world.optimal_policy())
    c = draw_hex_visitation(axes[1, 0], world, x)
    np.testing.assert_allclose(np.asarray(c.get_array()).sum(), 1.0)
    arrows = draw_hex_policy(axes[1, 1], world, world.optimal_policy())
    assert len(arrows) == 24 - 3  # one per non-special tile
    v = hex_vertices(world.centers()[:2])
    # neighbouring tiles (0,0) and (1,0) are sqrt(3) apart, each hexagon of radius 1
    assert np.linalg.norm(world.centers()[1] - world.centers()[0]) == pytest.approx(np.sqrt(3))
    assert np.allclose(np.linalg.norm(v[0] - world.centers()[0], axis=1), 1.0)
    with pytest.raises(ValueError, match="values"):
        draw_hex_values(axes[0, 0], world, np.zeros(5))
    with pytest.raises(ValueError, match="pi"):
        draw_hex_policy(axes[0, 0], world, np.zeros((3, 6)))
    for draw in (draw_hex_rewards, draw_hex_values, draw_hex_visitation, draw_hex_policy):
        with pytest.raises(TypeError, match="world"):
            draw(axes[0, 0], "hex world", np.zeros(24))
