"""Tests of gyroblock.orientation: the DCM N, K(beta), the inverse (12), BlockOrientation."""

import warnings

import casadi as ca
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import gyroblock as gb
from gyroblock import paper_data
from gyroblock.orientation import GIMBAL_LOCK_TOL, dcm_rad
from gyroblock.validation import ANGLE_LIMIT_DEG

angle = st.floats(-720.0, 720.0, allow_nan=False)
# away from gimbal lock: |theta_2| <= 89 deg keeps |n13| <= sin 89 deg
angle2 = st.floats(-89.0, 89.0, allow_nan=False)


@given(angle, angle, angle)
def test_dcm_is_proper_rotation(t1, t2, t3):
    N = gb.dcm([t1, t2, t3])
    # orthonormality (6) holds to rounding: entries are products of 3 sines/cosines
    np.testing.assert_allclose(N @ N.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(N) == pytest.approx(1.0, abs=1e-14)


def test_dcm_is_R1_R2_R3():
    t = np.radians([20.0, -35.0, 110.0])

    def R(axis, a):
        c, s = np.cos(a), np.sin(a)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        m = np.eye(3)
        m[i, i] = m[j, j] = c
        m[i, j], m[j, i] = s, -s
        return m

    np.testing.assert_allclose(gb.dcm(np.degrees(t)), R(0, t[0]) @ R(1, t[1]) @ R(2, t[2]), atol=1e-15)


@given(st.floats(0.0, 359.0), angle2, st.floats(0.0, 359.0))
def test_euler_inverts_dcm(t1, t2, t3):
    th = gb.euler_from_dcm(gb.dcm([t1, t2, t3]))
    # the round trip loses at most a few ulps of the cosines, amplified by 1/cos(theta_2) <= 57.3
    np.testing.assert_allclose(gb.dcm(th), gb.dcm([t1, t2, t3]), atol=1e-12)
    d = (th - np.array([t1, t2, t3]) + 180.0) % 360.0 - 180.0
    np.testing.assert_allclose(d, 0.0, atol=1e-7)


def test_euler_ranges_and_paper_quadrants():
    th = gb.euler_from_dcm(gb.dcm(paper_data.EXAMPLE_THETA3_DEG))
    np.testing.assert_allclose(th, paper_data.EXAMPLE_THETA3_DEG, atol=1e-9)  # 230.125 stays in [0, 360)


def test_printed_N3_matches_its_printed_angles():
    # the paper's printed N3 (Sec. 3) is orthonormal and matches its printed angles.
    # Measured: the printed angles differ from (12) of the printed N3 by up to 0.019 deg
    # (3.3e-4 rad) in theta_2, so entries agree to 6e-4, not to the 4 printed digits.
    np.testing.assert_allclose(gb.dcm(paper_data.EXAMPLE_THETA3_DEG), paper_data.EXAMPLE_N3, atol=6e-4)
    np.testing.assert_allclose(gb.euler_from_dcm(paper_data.EXAMPLE_N3, tol=5e-4), paper_data.EXAMPLE_THETA3_DEG, atol=0.05)
    assert gb.is_proper_rotation(paper_data.EXAMPLE_N3, tol=5e-4)


@pytest.mark.parametrize("t2", [90.0, -90.0])
def test_gimbal_lock_convention(t2):
    N = gb.dcm([30.0, t2, 75.0])
    th = gb.euler_from_dcm(N)
    assert th[0] == 0.0 and th[1] == pytest.approx(t2)
    np.testing.assert_allclose(gb.dcm(th), N, atol=1e-12)


def test_symbolic_and_numeric_share_one_definition():
    t = ca.SX.sym("t", 3)
    f = ca.Function("N", [t], [dcm_rad(t[0], t[1], t[2])])
    x = np.radians([12.0, 34.0, 56.0])
    np.testing.assert_allclose(f(x).full(), dcm_rad(*x), atol=1e-15)


def test_batch_dcm():
    th = np.array([[0.0, 0.0, 0.0], [10.0, 20.0, 30.0]])
    N = gb.dcm(th)
    assert N.shape == (2, 3, 3)
    np.testing.assert_allclose(N[1], gb.dcm(th[1]))


def test_gimbal_matrix():
    K = gb.gimbal_matrix(0.3)
    np.testing.assert_allclose(K @ K.T, np.eye(3), atol=1e-15)
    assert K[1, 2] == pytest.approx(np.sin(0.3)) and K[0, 0] == 1.0


def test_block_orientation_defaults_are_the_papers_placement():
    o = gb.BlockOrientation.paper(140.0, (1.0, 2.0, 3.0))
    np.testing.assert_allclose(o.dcms[0], np.eye(3))
    # gyro 2: output axis U2, input axis (-cos t, 0, sin t)
    t = np.radians(140.0)
    np.testing.assert_allclose(o.output_axes[1], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(o.input_axes[1], [-np.cos(t), 0, np.sin(t)], atol=1e-15)


@pytest.mark.parametrize(
    "call, exc, words",
    [
        (lambda: gb.dcm([np.nan, 0, 0]), gb.InvalidParameterError, "theta_deg"),
        (lambda: gb.dcm([0, np.inf, 0]), gb.InvalidParameterError, "finite"),
        (lambda: gb.dcm([0, 0]), gb.ShapeError, "theta_deg"),
        (lambda: gb.euler_from_dcm(np.ones((3, 3))), gb.InvalidParameterError, "proper rotation"),
        (lambda: gb.euler_from_dcm(np.eye(2)), gb.ShapeError, "N"),
        (lambda: gb.euler_from_dcm(np.diag([1.0, 1.0, -1.0])), gb.InvalidParameterError, "det"),
        (lambda: gb.BlockOrientation(theta3_deg=(0.0, 1.0)), gb.ShapeError, "theta3_deg"),
        (lambda: gb.BlockOrientation(theta2_deg=(0.0, np.nan, 1.0)), gb.InvalidParameterError, "theta2_deg"),
        (lambda: gb.BlockOrientation(theta3_deg=("a", 1.0, 2.0)), gb.InvalidParameterError, "theta3_deg"),
        (lambda: gb.BlockOrientation(theta3_deg=(True, 1.0, 2.0)), gb.InvalidParameterError, "theta3_deg"),
        (lambda: gb.BlockOrientation.paper(None, (0.0, 1.0, 2.0)), gb.InvalidParameterError, "theta21_deg"),
        (lambda: gb.dcm("30"), gb.InvalidParameterError, "theta_deg"),
        (lambda: gb.euler_from_dcm(np.eye(3), gimbal_lock_tol=-1.0), gb.InvalidParameterError, "gimbal_lock_tol"),
        (lambda: gb.euler_from_dcm(np.stack([np.eye(3), 2 * np.eye(3)])), gb.InvalidParameterError, "proper"),
    ],
)
def test_bad_input(call, exc, words):
    with pytest.raises(exc, match=words):
        call()


# --------------------------------------------------------------------------------------------
# the inverse (12) against scipy, and near the gimbal lock


def _passive(angles_rad):
    """N = R1(t1) R2(t2) R3(t3) (passive) from scipy: N^T = Rz(t3) Ry(t2) Rx(t1), scipy's 'ZYX'."""
    a = np.atleast_2d(angles_rad)
    return np.swapaxes(Rotation.from_euler("ZYX", a[:, ::-1]).as_matrix(), -1, -2)


def test_dcm_is_scipys_zyx_transposed():
    rng = np.random.default_rng(11)
    t = rng.uniform(-np.pi, np.pi, size=(1000, 3))
    # two computations of the same products of sines and cosines: a few ulps
    np.testing.assert_allclose(gb.dcm(np.degrees(t)), _passive(t), rtol=0, atol=1e-15)


def test_euler_round_trip_on_1e5_random_rotations_matches_scipy():
    R = Rotation.random(100_000, random_state=7)
    N = np.swapaxes(R.as_matrix(), -1, -2)  # passive
    th = gb.euler_from_dcm(N)  # batched: (1e5, 3)
    assert th.shape == (100_000, 3)
    c2 = np.hypot(N[:, 0, 0], N[:, 0, 1])
    # rebuilt: the entries carry rounding ~1e-16, divided by cos(theta_2) in theta_1 and theta_3
    err = np.abs(gb.dcm(th) - N).max(axis=(-2, -1))
    assert err.max() <= 3e-15  # rounding of two products of rotations (theta_1 -/+ theta_3 exact)
    # the same angles as scipy (theta_1, theta_3 modulo 360 deg): the entries' rounding divided by
    # cos(theta_2) (measured max of |d| cos(theta_2): 2e-15 rad), plus the rounding of the
    # reduction to [0, 360) (ulp(360) = 5.7e-14 deg)
    ref = np.degrees(R.as_euler("ZYX")[:, ::-1])
    d = (th - ref + 180.0) % 360.0 - 180.0
    assert np.all(np.abs(d) <= 2e-13 + np.degrees(4e-15 / c2)[:, None])
    assert th[:, [0, 2]].min() >= 0.0 and th[:, [0, 2]].max() < 360.0 and np.abs(th[:, 1]).max() <= 90.0


@pytest.mark.parametrize("delta", [0.0, 1e-15, 1e-12, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-3])
@pytest.mark.parametrize("side", [1.0, -1.0])
def test_euler_near_the_gimbal_lock(delta, side):
    # matrices as a product would give them (rounding ~1e-16 in every entry), theta_2 = +-(90 deg -
    # delta). The old inverse switched to theta_1 = 0 where |n13| was within 1e-10 of 1 (delta up
    # to 1.4e-5 rad) and rebuilt the matrix off by up to 2 delta = 2.8e-5.
    rng = np.random.default_rng(int(delta * 1e15) + 3)
    t = np.column_stack([rng.uniform(-np.pi, np.pi, 200), np.full(200, side * (np.pi / 2 - delta)),
                         rng.uniform(-np.pi, np.pi, 200)])
    S = Rotation.random(200, random_state=5).as_matrix()
    N = np.einsum("kij,kjl,kml->kim", _passive(t), S, S)  # N S S^T: N with rounding noise
    th = gb.euler_from_dcm(N)
    err = np.abs(gb.dcm(th) - N).max(axis=(-2, -1))
    # theta_1 -/+ theta_3 from entries of size 2, theta_1 entering only with factor cos theta_2:
    # rounding of a product of three 3x3 rotations and of the rebuilt one, a few 1e-16
    assert err.max() <= 3e-15
    # scipy's own round trip (which switches to its lock formula near 1e-7 rad) is no better
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # scipy: "Gimbal lock detected"
        a = Rotation.from_matrix(np.swapaxes(N, -1, -2)).as_euler("ZYX")
    err_scipy = np.abs(_passive(a[:, ::-1]) - N).max(axis=(-2, -1))
    assert err.max() <= max(err_scipy.max(), 1e-15) * 3.0
    if 1e-9 <= delta <= 1e-7:
        assert err_scipy.max() > 1e-10 > err.max()  # where scipy's round trip loses digits
    # theta_2 to the rounding of its sine near 1, in degrees
    np.testing.assert_allclose(np.abs(th[:, 1]), 90.0 - np.degrees(delta), rtol=0, atol=1e-6 if delta < 1e-7 else 1e-9)
    if delta == 0.0:
        assert np.all(th[:, 0] == 0.0) or GIMBAL_LOCK_TOL < 1e-15  # the lock convention where cos theta_2 ~ 0


def test_gimbal_lock_tolerance_is_rounding_level():
    assert GIMBAL_LOCK_TOL == 2.0**-50
    N = gb.dcm([30.0, 90.0, 75.0])  # cos(pi/2) = 6e-17 in floating point
    th = gb.euler_from_dcm(N)
    assert th[0] == 0.0 and th[2] == pytest.approx((75.0 - 30.0) % 360.0, abs=1e-12)


# --------------------------------------------------------------------------------------------
# angles reduced exactly to one turn before they reach the model


@pytest.mark.parametrize("turns", [1, -1, 7, 1000, -2777])
def test_angles_beyond_one_turn_give_the_same_rotation_exactly(turns):
    # x + 360 k is exact in binary for these quarter-degree angles, and fmod returns the angle of
    # the same sign within one turn exactly: the same double reaches the model
    t = np.array([12.5, 33.25, 271.0]) * np.sign(turns)
    np.testing.assert_array_equal(gb.dcm(t + 360.0 * turns), gb.dcm(t))
    o = gb.BlockOrientation.paper(np.sign(turns) * 40.0 + 360.0 * turns, t + 360.0 * turns)
    assert o.theta2_deg[0] == np.sign(turns) * 40.0 and o.theta3_deg == tuple(t)
    np.testing.assert_array_equal(o.dcms, gb.BlockOrientation.paper(np.sign(turns) * 40.0, t).dcms)


def test_angles_within_one_turn_are_untouched():
    t = (-359.5, -47.0, 359.999)
    assert gb.BlockOrientation(theta3_deg=t).theta3_deg == t


@pytest.mark.parametrize("big", [1e300, -1e300, 2 * ANGLE_LIMIT_DEG, np.finfo(float).max])
def test_huge_angles_are_refused(big):
    with pytest.raises(gb.InvalidParameterError, match="theta_deg must be an angle within"):
        gb.dcm([big, 0.0, 0.0])
    with pytest.raises(gb.InvalidParameterError, match="theta21_deg must be an angle within"):
        gb.BlockOrientation.paper(big, (0.0, 45.0, 0.0))
    with pytest.raises(gb.InvalidParameterError, match="theta3_deg"):
        gb.BlockOrientation(theta3_deg=(0.0, big, 0.0))
    with pytest.raises(gb.InvalidParameterError, match="beta"):
        gb.gimbal_matrix(big)
