"""Uniformly random rotations from unit quaternions (seedable, numpy Generator).

A unit quaternion drawn uniformly on the 3-sphere (Shoemake 1992, "Uniform random rotations",
Graphics Gems III) maps to a rotation uniformly distributed over SO(3) (Haar measure): every
orientation of an aggregate is equally likely.
"""

from __future__ import annotations

import numpy as np


def as_generator(seed: int | np.random.Generator | None) -> np.random.Generator:
    """A numpy Generator from a seed (int or None) or the Generator itself."""
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


def random_quaternion(rng: np.random.Generator | int | None, size: int | None = None
                      ) -> np.ndarray:
    """Unit quaternion(s) ``(w, x, y, z)`` uniform on the 3-sphere (Shoemake's method).

    Parameters
    ----------
    rng : numpy Generator or int seed
    size : int, optional
        Number of quaternions; ``None`` returns a single ``(4,)`` array, else ``(size, 4)``.
    """
    rng = as_generator(rng)
    m = 1 if size is None else int(size)
    u1, u2, u3 = rng.random((3, m))
    s1, s2 = np.sqrt(1.0 - u1), np.sqrt(u1)
    q = np.stack([s2 * np.cos(2 * np.pi * u3), s1 * np.sin(2 * np.pi * u2),
                  s1 * np.cos(2 * np.pi * u2), s2 * np.sin(2 * np.pi * u3)], axis=1)
    return q[0] if size is None else q


def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix/matrices ``(..., 3, 3)`` of (normalised) quaternion(s) ``(w, x, y, z)``."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def random_rotation(rng: np.random.Generator | int | None, size: int | None = None
                    ) -> np.ndarray:
    """Uniformly random rotation matrix ``(3, 3)`` (or ``(size, 3, 3)``)."""
    return quaternion_to_matrix(random_quaternion(rng, size))


def rotate_about_center(x: np.ndarray, rot: np.ndarray, center: np.ndarray | None = None
                        ) -> np.ndarray:
    """Rotate points ``x`` (N, 3) by matrix ``rot`` about ``center`` (default: their mean)."""
    x = np.asarray(x, dtype=float)
    c = x.mean(axis=0) if center is None else np.asarray(center, dtype=float)
    return (x - c) @ np.asarray(rot).T + c
