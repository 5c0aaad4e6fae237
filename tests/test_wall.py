"""Rough wall (fam.wall): lattice geometry, coverage of the footprint, placement, data file."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from fam.aggregate.datafile_build import aggregate_datafile
from fam.aggregate.tunable import tunable_aggregate
from fam.datafile import WALL_MOL, WALL_TYPE, read_data, write_data
from fam.rotation import random_rotation, rotate_about_center
from fam.wall import lattice_points, place_above_wall, wall_for_aggregate, with_wall

D_P = 20.0


@pytest.fixture(scope="module")
def rotated():
    x = tunable_aggregate(40, D_P, 1.8, 1.3, seed=3).x
    return rotate_about_center(x, random_rotation(9), center=np.zeros(3))


@pytest.mark.parametrize("lattice, coord", [("hex", 6), ("square", 4)])
def test_lattice_touching_neighbours(lattice, coord):
    d_s = D_P / 4
    pts = lattice_points(-50, 50, -50, 50, d_s, lattice)
    tree = cKDTree(pts)
    dist, _ = tree.query(pts, k=2)
    assert np.allclose(dist[:, 1], d_s, rtol=1e-12)  # nearest neighbour touches, no overlap
    inner = np.all(np.abs(pts) < 40, axis=1)
    n_touch = np.array([len(tree.query_ball_point(p, d_s * (1 + 1e-9))) - 1 for p in pts[inner]])
    assert np.all(n_touch == coord)


def test_hex_density():
    d_s = 5.0
    pts = lattice_points(0, 200, 0, 200, d_s, "hex")
    inside = np.sum(np.all((pts > 20) & (pts < 180), axis=1))
    assert inside == pytest.approx(160 * 160 / (np.sqrt(3) / 2 * d_s ** 2), rel=0.03)


def test_wall_covers_footprint_plus_margin(rotated):
    margin = 30.0
    wall = wall_for_aggregate(rotated, D_P, margin=margin)
    assert wall.d_s == pytest.approx(D_P / 4)
    assert np.all(wall.x[:, 2] == 0.0) and wall.top == pytest.approx(D_P / 8)
    a = D_P / 2
    lo = rotated[:, :2].min(axis=0) - a - margin
    hi = rotated[:, :2].max(axis=0) + a + margin
    assert np.all(wall.x[:, :2].min(axis=0) <= lo) and np.all(wall.x[:, :2].max(axis=0) >= hi)
    # no holes: every point of the footprint rectangle is within one lattice spacing of a sphere
    g = np.random.default_rng(0).uniform(lo, hi, size=(2000, 2))
    d, _ = cKDTree(wall.x[:, :2]).query(g)
    assert d.max() <= wall.d_s / np.sqrt(3) + 1e-9


def test_footprint_depends_on_orientation():
    x = tunable_aggregate(40, D_P, 1.34, 1.3, seed=1).x
    sizes = {len(wall_for_aggregate(rotate_about_center(x, random_rotation(s)), D_P).x)
             for s in range(4)}
    assert len(sizes) > 1


def test_place_above_wall_gap(rotated):
    wall = wall_for_aggregate(rotated, D_P)
    y = place_above_wall(rotated, D_P, wall.top)
    assert (y[:, 2].min() - D_P / 2) - wall.top == pytest.approx(D_P / 2, abs=1e-12)
    assert np.allclose(y[:, :2], rotated[:, :2])
    # no aggregate sphere within reach of a wall sphere
    d, _ = cKDTree(wall.x).query(y)
    assert d.min() > 0.625 * D_P


def test_with_wall_data_file_roundtrip(tmp_path, rotated):
    wall = wall_for_aggregate(rotated, D_P, lattice="square")
    y = place_above_wall(rotated, D_P, wall.top)
    agg = aggregate_datafile(y, D_P, {"method": "tunable"})
    agg.x = y  # keep the placed coordinates
    both = with_wall(agg, wall)
    write_data(tmp_path / "sys.data", both)
    back = read_data(tmp_path / "sys.data")
    assert back.n == 40 + len(wall.x)
    assert np.all(back.types[40:] == WALL_TYPE) and np.all(back.mol[40:] == WALL_MOL)
    assert back.masses[WALL_TYPE] == pytest.approx(2600 * np.pi * (5e-9) ** 3 / 6 * 1e21,
                                                   rel=1e-9)
    assert len(back.bonds()) == 39
    lo, hi = back.box[:, 0], back.box[:, 1]
    assert np.all(back.x >= lo) and np.all(back.x <= hi)


def test_unknown_lattice_is_an_error(rotated):
    with pytest.raises(ValueError, match="lattice"):
        wall_for_aggregate(rotated, D_P, lattice="fcc")
