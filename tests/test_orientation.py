"""Tests of gyroblock.orientation: the DCM N, K(beta), the inverse (12), BlockOrientation."""

import casadi as ca
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import gyroblock as gb
from gyroblock import paper_data
from gyroblock.orientation import dcm_rad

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
    # reproduction-notes item 4: the printed N3 is orthonormal and matches its printed angles.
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
    ],
)
def test_bad_input(call, exc, words):
    with pytest.raises(exc, match=words):
        call()
