"""Uniform random rotations (fam.rotation): orthonormality, seeding, Haar statistics."""

import numpy as np
import pytest
from scipy import stats

from fam.rotation import (quaternion_to_matrix, random_quaternion, random_rotation,
                          rotate_about_center)

M = 20000


def test_matrices_are_proper_rotations():
    r = random_rotation(1, size=500)
    eye = np.einsum("kij,kil->kjl", r, r)
    assert np.allclose(eye, np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(r), 1.0, atol=1e-12)


def test_same_seed_same_rotation():
    assert np.array_equal(random_rotation(7), random_rotation(7))
    assert not np.array_equal(random_rotation(7), random_rotation(8))
    g = np.random.default_rng(3)
    a = random_quaternion(g)
    assert not np.array_equal(a, random_quaternion(g))  # the Generator advances


def test_quaternion_convention():
    # 90 degrees about z: (cos 45, 0, 0, sin 45) maps x -> y
    q = np.array([np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])
    assert np.allclose(quaternion_to_matrix(q) @ [1, 0, 0], [0, 1, 0], atol=1e-15)


def _ks_rotated_axes(rots):
    """p-values: z-components of rotated axes uniform on [-1, 1], azimuths uniform."""
    ps = []
    for axis in range(3):
        v = rots[:, :, axis]  # image of the unit axis
        ps.append(stats.kstest(v[:, 2], stats.uniform(loc=-1, scale=2).cdf).pvalue)
        phi = np.arctan2(v[:, 1], v[:, 0])
        ps.append(stats.kstest(phi, stats.uniform(loc=-np.pi, scale=2 * np.pi).cdf).pvalue)
    return ps


def test_rotated_axes_are_uniform_on_the_sphere():
    ps = _ks_rotated_axes(random_rotation(2024, size=M))
    assert min(ps) > 1e-3, ps


def test_rotation_angle_follows_haar_measure():
    r = random_rotation(11, size=M)
    omega = np.arccos(np.clip((np.trace(r, axis1=1, axis2=2) - 1) / 2, -1, 1))
    haar_cdf = lambda w: (w - np.sin(w)) / np.pi  # noqa: E731
    assert stats.kstest(omega, haar_cdf).pvalue > 1e-3


def test_the_axis_test_detects_a_non_uniform_sampler():
    # naive uniform Euler angles are not uniform over SO(3): the test must reject them
    rng = np.random.default_rng(5)
    a, b, c = rng.uniform(0, 2 * np.pi, (3, M))
    rz = lambda t: np.array([[np.cos(t), -np.sin(t), 0 * t], [np.sin(t), np.cos(t), 0 * t],  # noqa
                             [0 * t, 0 * t, 0 * t + 1]]).transpose(2, 0, 1)
    rx = lambda t: np.array([[0 * t + 1, 0 * t, 0 * t], [0 * t, np.cos(t), -np.sin(t)],  # noqa
                             [0 * t, np.sin(t), np.cos(t)]]).transpose(2, 0, 1)
    naive = rz(a) @ rx(b) @ rz(c)
    assert min(_ks_rotated_axes(naive)) < 1e-6


def test_rotate_about_center_keeps_distances_and_centre():
    x = np.random.default_rng(0).normal(size=(30, 3))
    y = rotate_about_center(x, random_rotation(4))
    assert np.allclose(y.mean(axis=0), x.mean(axis=0))
    dx = np.linalg.norm(x[:, None] - x[None], axis=2)
    dy = np.linalg.norm(y[:, None] - y[None], axis=2)
    assert np.allclose(dx, dy, atol=1e-12)


@pytest.mark.parametrize("bad", [None])
def test_default_seed_none_gives_a_rotation(bad):
    assert random_rotation(bad).shape == (3, 3)
