"""Geometries of n input axes: the classical references, gyro frames about given axes, invariants.

* :func:`cone_axes` — n axes equally spaced on a cone; at the half-angle ``arccos(1/sqrt(3))``
  = 54.7356 deg ``sum_i h_i h_i^T = (n/3) I`` for every n >= 3 (per axis the cone gives
  ``(n/2) sin^2 a`` across and ``n cos^2 a`` along its axis: equal iff ``tan^2 a = 2``).
  Four such axes are the cube's diagonals (|cos| = 1/3 between any two).
* :func:`dodecahedron_axes` — the six normals of the dodecahedron's faces, (0, +-1, phi)
  and its cyclic permutations normalized: |cos| = 1/sqrt(5) between any two, ``H^T H = 2 I``.
* :func:`gyro_frames` — proper rotations N^i whose input axis (row 2) is a given h_i, turned by a
  roll psi_i about it: rows ``(cos psi e1 + sin psi e3, h, -sin psi e1 + cos psi e3)`` with
  ``e3 = e1 x h`` (so row 3 = row 1 x row 2). The input axes fix the static floor and noise;
  the rolls (the output axes) are what is left to the inverse problem's dynamics.
* :func:`geometry_invariants`, :func:`same_geometry` — what does not change when the block is
  rotated, its gyros relabelled or an input axis reversed: the spectrum of the Gram matrix
  ``H^T H`` (which sets the isotropic floor) and the sorted |cosines| between the input axes.
  Equivalent optima of a design are recognized as one by them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..block import Block
from ..errors import InvalidParameterError
from ..validation import finite_array, integer

__all__ = [
    "MAGIC_ANGLE_DEG",
    "base_frames",
    "block_from_axes",
    "cone_axes",
    "dodecahedron_axes",
    "geometry_invariants",
    "gyro_frames",
    "same_geometry",
    "unit_axes",
]

#: arccos(1/sqrt(3)): the cone half-angle of the noise-optimal cones, degrees
MAGIC_ANGLE_DEG = math.degrees(math.acos(1.0 / math.sqrt(3.0)))


def unit_axes(H: Any, name: str = "H") -> np.ndarray:
    """``H`` (n, 3), n >= 3, each row a unit vector (checked to 1e-9)."""
    arr = finite_array(H, name)
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 3:
        raise InvalidParameterError(f"{name} must be an (n, 3) array of n >= 3 unit axes, got shape {arr.shape}")
    if np.max(np.abs(np.linalg.norm(arr, axis=1) - 1.0)) > 1e-9:
        raise InvalidParameterError(f"{name}: every row must be a unit vector (to 1e-9)")
    return arr


def cone_axes(n: int, half_angle_deg: float = MAGIC_ANGLE_DEG, first_azimuth_deg: float = 0.0) -> np.ndarray:
    """n unit axes equally spaced in azimuth on a cone about U3 of half-angle ``half_angle_deg``, (n, 3)."""
    k = integer(n, "n", minimum=3)
    a = math.radians(float(half_angle_deg))
    phi = np.radians(first_azimuth_deg) + 2.0 * np.pi * np.arange(k) / k
    return np.column_stack([math.sin(a) * np.cos(phi), math.sin(a) * np.sin(phi), np.full(k, math.cos(a))])


def dodecahedron_axes() -> np.ndarray:
    """The six face normals of the regular dodecahedron (one of each antipodal pair), (6, 3)."""
    phi = (1.0 + math.sqrt(5.0)) / 2.0
    rows = []
    for s in (1.0, -1.0):
        v = np.array([0.0, s, phi])
        rows += [np.roll(v, k) for k in range(3)]
    H = np.array(rows)
    return H / np.linalg.norm(H, axis=1, keepdims=True)


def base_frames(H: Any) -> tuple[np.ndarray, np.ndarray]:
    """(E1, E3), each (n, 3): for each unit axis h a unit e1 orthogonal to it and ``e3 = e1 x h``.

    e1 is h x U_k normalized, U_k the body axis least aligned with h (U1 for h = U2, so that the
    frame of h = U2 at roll 0 is the identity: N^1 = I).
    """
    Hn = unit_axes(H)
    E1, E3 = [], []
    for h in Hn:
        if abs(h[0]) < 1e-12 and abs(h[2]) < 1e-12:
            e1 = np.array([1.0, 0.0, 0.0]) * np.sign(h[1])
        else:
            k = int(np.argmin(np.abs(h)))
            u = np.eye(3)[k]
            e1 = np.cross(h, u)
            e1 = e1 / np.linalg.norm(e1)
        E1.append(e1)
        E3.append(np.cross(e1, h))
    return np.array(E1), np.array(E3)


def gyro_frames(H: Any, rolls_rad: Any = None) -> np.ndarray:
    """(n, 3, 3) proper rotations with row 2 the axes of ``H`` and rolls ``rolls_rad`` (n,) about them."""
    Hn = unit_axes(H)
    psi = np.zeros(len(Hn)) if rolls_rad is None else finite_array(rolls_rad, "rolls_rad", shape=(len(Hn),))
    E1, E3 = base_frames(Hn)
    c, s = np.cos(psi)[:, None], np.sin(psi)[:, None]
    return np.stack([c * E1 + s * E3, Hn, -s * E1 + c * E3], axis=1)


def block_from_axes(H: Any, rolls_rad: Any = None, *, params: Any = None) -> Block:
    """The :class:`Block` of :func:`gyro_frames` (its Euler angles by (12))."""
    return Block.from_dcm(gyro_frames(H, rolls_rad), params=params)


def geometry_invariants(H: Any) -> dict[str, np.ndarray]:
    """Invariants of n input axes under rotation, relabelling and reversal of axes.

    Returns
    -------
    dict
        ``gram_eigenvalues`` (3,) ascending, of ``H^T H``; ``abs_cosines`` (n (n - 1) / 2,)
        ascending, ``|h_i . h_j|`` for i < j.
    """
    Hn = unit_axes(H)
    G = Hn @ Hn.T
    iu = np.triu_indices(len(Hn), 1)
    return {"gram_eigenvalues": np.linalg.eigvalsh(Hn.T @ Hn), "abs_cosines": np.sort(np.abs(G[iu]))}


def same_geometry(H1: Any, H2: Any, tol: float = 1e-6, strict: bool = True) -> bool:
    """True when two sets of input axes agree in :func:`geometry_invariants` within ``tol``.

    ``strict`` False compares only the Gram spectrum (what the isotropic floor and noise see);
    True also the sorted |cosines| (equal for a rotated, relabelled or axis-reversed copy).
    """
    a, b = geometry_invariants(H1), geometry_invariants(H2)
    if a["abs_cosines"].shape != b["abs_cosines"].shape:
        return False
    keys = ("gram_eigenvalues", "abs_cosines") if strict else ("gram_eigenvalues",)
    return all(float(np.max(np.abs(a[k] - b[k]))) <= tol for k in keys)
