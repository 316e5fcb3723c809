"""Orientation of the gyros in the block: direction-cosine matrices N^i, K(beta_i), inverse (12).

Conventions (paper, Sec. 1)
---------------------------
* ``N^i`` maps body axes to case axes: ``(Z'_i1, Z'_i2, Z'_i3)^T = N^i (U1, U2, U3)^T``, so the rows
  of ``N^i`` are the case axes written in the body frame U: row 1 the output (gimbal) axis,
  row 2 the input axis, row 3 the spin axis (angular momentum).
* ``N(t1, t2, t3) = R1(t1) R2(t2) R3(t3)`` (intrinsic 3-2-1, t3 applied first; stated in full, with a
  worked example, in :func:`dcm`), ``R_k`` the passive elementary
  rotation about axis k.
* Angles in the public API are in degrees; CasADi expressions work in radians.

One definition serves floats, numpy arrays (any leading batch shape) and CasADi SX/MX symbols.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .validation import ANGLE_LIMIT_DEG, angle_array_deg, angle_deg, finite_array, finite_scalar, positive_scalar
from .errors import InvalidParameterError, ShapeError

__all__ = [
    "as_orientation",
    "dcm",
    "dcm_rad",
    "gimbal_matrix",
    "euler_from_dcm",
    "is_orthonormal",
    "is_proper_rotation",
    "BlockOrientation",
    "GIMBAL_LOCK_TOL",
    "PAPER_GYRO1_DEG",
    "PAPER_PRINTED_GYRO1_DEG",
]

#: Gyro 1 of the paper's placement (Fig. 1): N^1 = I.
PAPER_GYRO1_DEG = (0.0, 0.0, 0.0)
#: Gyro 1 turned 180 deg about its output axis, N^1 = diag(1, -1, -1): the placement that
#: realizes the paper-printed convention y1' = +y2 (:mod:`gyroblock.conventions`).
PAPER_PRINTED_GYRO1_DEG = (180.0, 0.0, 0.0)

#: cos(theta_2) = hypot(n11, n12) at or below which :func:`euler_from_dcm` takes the gimbal-lock
#: convention theta_1 = 0: 2^-50 = 8.9e-16, i.e. cos(theta_2) zero to rounding (setting theta_1 = 0
#: moves the rebuilt matrix by up to 2 cos(theta_2), so the convention is only applied where that
#: is a rounding error).
GIMBAL_LOCK_TOL = 2.0**-50


def _is_symbolic(*xs: Any) -> bool:
    return any(isinstance(x, (ca.SX, ca.MX, ca.DM)) for x in xs)


def dcm_rad(t1: Any, t2: Any, t3: Any) -> Any:
    """Direction-cosine matrix N(t1, t2, t3) = R1(t1) R2(t2) R3(t3), angles in radians.

    Implements the matrix N^i of Sec. 1 of the paper. With CasADi arguments the result is a
    3x3 CasADi matrix of the same type; with numpy arguments of a common shape ``S`` the result
    has shape ``S + (3, 3)``.
    """
    if _is_symbolic(t1, t2, t3):
        c1, s1, c2, s2, c3, s3 = ca.cos(t1), ca.sin(t1), ca.cos(t2), ca.sin(t2), ca.cos(t3), ca.sin(t3)
        return ca.vertcat(
            ca.horzcat(c2 * c3, c2 * s3, -s2),
            ca.horzcat(s1 * s2 * c3 - c1 * s3, s1 * s2 * s3 + c1 * c3, s1 * c2),
            ca.horzcat(c1 * s2 * c3 + s1 * s3, c1 * s2 * s3 - s1 * c3, c1 * c2),
        )
    t1, t2, t3 = np.broadcast_arrays(*(np.asarray(t, dtype=float) for t in (t1, t2, t3)))
    c1, s1, c2, s2, c3, s3 = np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2), np.cos(t3), np.sin(t3)
    rows = [
        [c2 * c3, c2 * s3, -s2],
        [s1 * s2 * c3 - c1 * s3, s1 * s2 * s3 + c1 * c3, s1 * c2],
        [c1 * s2 * c3 + s1 * s3, c1 * s2 * s3 - s1 * c3, c1 * c2],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def dcm(theta_deg: Any) -> np.ndarray:
    """N for the angles ``theta_deg = (theta_1, theta_2, theta_3)`` in degrees: ``N = R1(theta_1) R2(theta_2) R3(theta_3)``.

    The convention, stated once (the README's "Frames and orientation" says the same):

    * **What N is.** A *passive* matrix (a change of coordinates, not a motion): the rows of N
      are the gyro case's axes written in the body frame U — row 1 the output axis n_1, row 2
      the input (sensitive) axis n_2, row 3 the spin axis n_3 — so that a vector's components
      in the case frame are ``N @ v_U`` and in the body frame ``N.T @ v_case``.
    * **The elementary matrices** are passive too: ``R3(t) = [[c, s, 0], [-s, c, 0], [0, 0, 1]]``
      (and likewise R1 about axis 1, R2 about axis 2, ``R2(t) = [[c, 0, -s], [0, 1, 0], [s, 0, c]]``),
      each the coordinates of a frame turned by +t (right hand) about that axis.
    * **The sequence.** N is reached from U by *intrinsic* rotations 3-2-1: first theta_3 about
      U's axis 3, then theta_2 about the new axis 2, then theta_1 about the newest axis 1 (the
      output axis): the "3-2-1 sequence" of aerospace (yaw, pitch, roll = theta_3, theta_2,
      theta_1). The same as *extrinsic* rotations about U's fixed axes 1, 2, 3 in that order
      (theta_1 first); the active rotation that carries U's axes onto the case's is ``N.T``.
    * **For the engineer who bolts the gyro on**: start with the case's axes along U's (output
      along U1, input along U2, spin along U3); turn the case by theta_3 about its spin axis,
      then by theta_2 about its input axis (where the first turn left it), last by theta_1
      about its output axis (all right-handed, positive angles counter-clockwise seen from the
      axis' tip). The rows of N are where its three axes then point, in U.

    Parameters
    ----------
    theta_deg : array_like, shape (3,) or (..., 3)
        Euler angles (theta_1, theta_2, theta_3) in degrees, in that order (applied theta_3 first).

    Returns
    -------
    N : ndarray, shape (3, 3) or (..., 3, 3)
        Rows: output, input and spin axes of the gyro case in the body frame U.

    Raises
    ------
    InvalidParameterError
        Non-finite angles, or larger than :data:`gyroblock.validation.ANGLE_LIMIT_DEG` (the angles
        are reduced exactly to one turn first, :func:`gyroblock.validation.angle_array_deg`).
    ShapeError
        Last axis not of length 3.

    Examples
    --------
    A gyro turned 90 deg about U3 (theta_3 = 90): its output axis lies along U2, its input axis
    along -U1, its spin axis stays along U3.

    >>> import numpy as np
    >>> np.round(dcm([0.0, 0.0, 90.0]), 12) + 0.0
    array([[ 0.,  1.,  0.],
           [-1.,  0.,  0.],
           [ 0.,  0.,  1.]])

    Gyro 2 of the paper's placement, theta^2 = (theta^2_1, 0, 90) deg with theta^2_1 = 40 deg:
    first 90 deg about U3 (as above), then 40 deg about the output axis, now along U2. The output
    axis stays along U2; the input axis turns from -U1 towards +U3: (-cos 40, 0, sin 40).

    >>> N2 = dcm([40.0, 0.0, 90.0])
    >>> np.round(N2, 4) + 0.0
    array([[ 0.    ,  1.    ,  0.    ],
           [-0.766 ,  0.    ,  0.6428],
           [ 0.6428,  0.    ,  0.766 ]])
    >>> bool(np.allclose(N2[1], [-np.cos(np.radians(40)), 0, np.sin(np.radians(40))]))
    True

    The extrinsic reading gives the same matrix: the active rotations about U's fixed axes
    1, 2, 3 (theta_1 first), applied to U's axes, give the case's axes as the columns of N.T.

    >>> def active(axis, t):
    ...     c, s = np.cos(np.radians(t)), np.sin(np.radians(t))
    ...     i, j = (axis + 1) % 3, (axis + 2) % 3
    ...     r = np.eye(3); r[i, i] = r[j, j] = c; r[j, i], r[i, j] = s, -s
    ...     return r
    >>> th = (10.0, 20.0, 30.0)
    >>> bool(np.allclose(dcm(th).T, active(2, th[2]) @ active(1, th[1]) @ active(0, th[0])))
    True
    """
    th = angle_array_deg(theta_deg, "theta_deg")
    if th.ndim == 0 or th.shape[-1] != 3:
        raise ShapeError(f"theta_deg must have shape (3,) or (..., 3), got shape {th.shape}")
    r = np.radians(th)
    return dcm_rad(r[..., 0], r[..., 1], r[..., 2])


def gimbal_matrix(beta: Any) -> Any:
    """K(beta): rotation of the gimbal frame Z^i relative to the case frame Z'^i about Z'_i1.

    Paper, Sec. 1: ``(Z_i1, Z_i2, Z_i3)^T = K^i (Z'_i1, Z'_i2, Z'_i3)^T``; beta in radians, within
    +-:data:`~gyroblock.validation.ANGLE_LIMIT_DEG` deg (InvalidParameterError beyond).
    """
    if _is_symbolic(beta):
        cb, sb = ca.cos(beta), ca.sin(beta)
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, cb, sb), ca.horzcat(0, -sb, cb))
    b = finite_scalar(beta, "beta")
    if abs(b) > np.radians(ANGLE_LIMIT_DEG):
        raise InvalidParameterError(f"beta must be within +-{np.radians(ANGLE_LIMIT_DEG):.6g} rad, got {b!r}")
    cb, sb = np.cos(b), np.sin(b)
    return np.array([[1.0, 0.0, 0.0], [0.0, cb, sb], [0.0, -sb, cb]])


def _check_matrix(N: Any, name: str = "N") -> np.ndarray:
    arr = finite_array(N, name)
    if arr.shape != (3, 3):
        raise ShapeError(f"{name} must have shape (3, 3), got shape {arr.shape}")
    return arr


def is_orthonormal(N: Any, tol: float = 1e-9) -> bool:
    """True when ``N N^T = I`` within ``tol`` (max abs entry, >= 0), i.e. conditions (6) hold."""
    arr = _check_matrix(N)
    t = positive_scalar(tol, "tol", allow_zero=True)
    return bool(np.max(np.abs(arr @ arr.T - np.eye(3))) <= t)


def is_proper_rotation(N: Any, tol: float = 1e-9) -> bool:
    """True when ``N`` is orthonormal and right-handed (det N = +1), within ``tol`` (>= 0)."""
    arr = _check_matrix(N)
    t = positive_scalar(tol, "tol", allow_zero=True)
    return is_orthonormal(arr, t) and abs(np.linalg.det(arr) - 1.0) <= t


def euler_from_dcm(N: Any, tol: float = 1e-9, gimbal_lock_tol: float = GIMBAL_LOCK_TOL) -> np.ndarray:
    """Euler angles (12) of a proper rotation N (or of a stack of them), in degrees.

    ``theta_2 = atan2(-n13, hypot(n11, n12))`` (not ``-arcsin(n13)``, which loses half the digits
    near |n13| = 1), ``theta_1 = atan2(n23, n33)``, and theta_3 from the combination of rows 2 and
    3 that stays well determined at the gimbal lock:

    * ``theta_1 - theta_3 = atan2(n21 - n32, n22 + n31)`` (both = (1 + sin theta_2) times the sine
      and cosine of theta_1 - theta_3), used when sin theta_2 >= 0 (n13 <= 0);
    * ``theta_1 + theta_3 = atan2(-(n21 + n32), n22 - n31)`` (factor 1 - sin theta_2) otherwise.

    Near the lock theta_1 alone is ill-determined (its error is the entries' rounding divided by
    cos theta_2), but the matrix depends on it only through terms of size cos theta_2, and
    theta_1 -/+ theta_3 is exact to rounding: ``dcm(euler_from_dcm(N))`` equals N to about 1e-15
    at every distance from the lock (tested against :class:`scipy.spatial.transform.Rotation`,
    whose round trip is off by up to 2e-7 within 1e-7 rad of the lock). theta_1 and theta_3 are
    returned in [0, 360) deg, theta_2 in [-90, 90] deg (as the paper prints them).

    Gimbal lock (``hypot(n11, n12) = |cos theta_2| <= gimbal_lock_tol``): only theta_1 -/+ theta_3
    is determined; the convention is theta_1 = 0.

    Parameters
    ----------
    N : (3, 3) or (..., 3, 3) array_like
    tol : float
        Tolerance of the proper-rotation check (max |N N^T - I| and |det N - 1|).
    gimbal_lock_tol : float
        See above (>= 0).

    Returns
    -------
    (3,) or (..., 3) ndarray
        (theta_1, theta_2, theta_3), degrees.

    Raises
    ------
    InvalidParameterError
        If N (any of them) is not a proper rotation within ``tol``.
    ShapeError
        If the last two axes are not (3, 3).
    """
    arr = finite_array(N, "N")
    if arr.ndim < 2 or arr.shape[-2:] != (3, 3):
        raise ShapeError(f"N must have shape (3, 3) or (..., 3, 3), got shape {arr.shape}")
    tol = positive_scalar(tol, "tol", allow_zero=True)
    lock_tol = positive_scalar(gimbal_lock_tol, "gimbal_lock_tol", allow_zero=True)
    orth = np.abs(arr @ np.swapaxes(arr, -1, -2) - np.eye(3)).max(axis=(-2, -1))
    det = np.linalg.det(arr)
    bad = ~((orth <= tol) & (np.abs(det - 1.0) <= tol))
    if np.any(bad):
        k = np.flatnonzero(bad)[0]
        raise InvalidParameterError(
            f"N must be a proper rotation (N N^T = I, det N = +1 within {tol}), got det={np.ravel(det)[k]:.6g}, "
            f"max |N N^T - I| = {np.ravel(orth)[k]:.3g}"
        )
    n11, n12, n13 = arr[..., 0, 0], arr[..., 0, 1], arr[..., 0, 2]
    n21, n22, n23 = arr[..., 1, 0], arr[..., 1, 1], arr[..., 1, 2]
    n31, n32, n33 = arr[..., 2, 0], arr[..., 2, 1], arr[..., 2, 2]
    c2 = np.hypot(n11, n12)
    t2 = np.arctan2(-n13, c2)
    t1 = np.where(c2 <= lock_tol, 0.0, np.arctan2(n23, n33))
    t3 = np.where(n13 <= 0.0, t1 - np.arctan2(n21 - n32, n22 + n31), np.arctan2(-(n21 + n32), n22 - n31) - t1)
    deg = np.degrees(np.stack([t1, t2, t3], axis=-1))
    for k in (0, 2):
        v = deg[..., k] % 360.0
        deg[..., k] = np.where(np.isclose(v, 360.0, rtol=0.0, atol=1e-12), 0.0, v)
    return deg


def _angles3(value: Any, name: str) -> tuple[float, float, float]:
    arr = angle_array_deg(value, name, shape=(3,))
    return (float(arr[0]), float(arr[1]), float(arr[2]))


@dataclass(frozen=True)
class BlockOrientation:
    """Euler angles (degrees) of the three gyros of a block.

    The default is the paper's placement (Fig. 1): gyro 1 with N^1 = I, gyro 2 at
    (theta^2_1, 0, 90 deg), gyro 3 given by the design. Any placement is allowed.

    Attributes
    ----------
    theta1_deg, theta2_deg, theta3_deg : tuple of 3 floats
        (theta^i_1, theta^i_2, theta^i_3) of gyros 1, 2, 3, degrees, reduced exactly to one turn
        (``math.fmod(angle, 360)``: the identity within (-360, 360); magnitudes above
        :data:`gyroblock.validation.ANGLE_LIMIT_DEG` are refused).
    """

    theta1_deg: tuple[float, float, float] = PAPER_GYRO1_DEG
    theta2_deg: tuple[float, float, float] = (140.0, 0.0, 90.0)
    theta3_deg: tuple[float, float, float] = (0.0, 45.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("theta1_deg", "theta2_deg", "theta3_deg"):
            object.__setattr__(self, name, _angles3(getattr(self, name), name))

    @classmethod
    def paper(cls, theta21_deg: float, theta3_deg: Any, gyro1_deg: Any = PAPER_GYRO1_DEG) -> BlockOrientation:
        """The paper's placement: gyro 2 at (theta21_deg, 0, 90), gyro 3 at ``theta3_deg``."""
        t21 = angle_deg(theta21_deg, "theta21_deg")
        return cls(_angles3(gyro1_deg, "gyro1_deg"), (t21, 0.0, 90.0), _angles3(theta3_deg, "theta3_deg"))

    @property
    def angles_deg(self) -> np.ndarray:
        """(3, 3) array, row i = angles of gyro i+1, degrees."""
        return np.array([self.theta1_deg, self.theta2_deg, self.theta3_deg])

    @property
    def dcms(self) -> np.ndarray:
        """(3, 3, 3) array: ``dcms[i]`` is N^{i+1}."""
        return dcm(self.angles_deg)

    @property
    def output_axes(self) -> np.ndarray:
        """(3, 3) matrix M whose rows are the gyros' output axes n^i_1 in U."""
        return self.dcms[:, 0, :]

    @property
    def input_axes(self) -> np.ndarray:
        """(3, 3) matrix N_in whose rows are the gyros' input axes n^i_2 in U."""
        return self.dcms[:, 1, :]

    @property
    def spin_axes(self) -> np.ndarray:
        """(3, 3) matrix whose rows are the gyros' spin axes n^i_3 in U."""
        return self.dcms[:, 2, :]

    def with_gyro3(self, theta3_deg: Any) -> BlockOrientation:
        """The same placement of gyros 1 and 2 with gyro 3 at ``theta3_deg`` (degrees)."""
        return BlockOrientation(self.theta1_deg, self.theta2_deg, _angles3(theta3_deg, "theta3_deg"))


def as_orientation(value: Any, name: str = "orientation") -> BlockOrientation:
    """``value``, checked to be a :class:`BlockOrientation`.

    Raises
    ------
    InvalidParameterError
        Anything else (a tuple of angles is not taken for an orientation: which gyro would it be?).
    """
    if not isinstance(value, BlockOrientation):
        raise InvalidParameterError(
            f"{name} must be a BlockOrientation (e.g. BlockOrientation.paper(theta21_deg, theta3_deg)), "
            f"got {type(value).__name__}"
        )
    return value
