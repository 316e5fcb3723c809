"""Tests of gyroblock.model: the symbolic models (1)-(4), (7), their identities and errors."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import gyroblock as gb
from gyroblock import model


def reduced_7(theta21_deg, N3):
    """The paper's printed first approximation (7), theta = theta^2_1 (known result, not derived)."""
    t = np.radians(theta21_deg)
    n = N3
    return np.array(
        [
            [0.0, -1.0, 0.0],
            [np.cos(t), 0.0, -np.sin(t)],
            [
                -(n[1, 0] + n[0, 1] * np.cos(t)) / n[0, 2],
                (n[0, 0] - n[1, 1]) / n[0, 2],
                (n[0, 1] * np.sin(t) - n[1, 2]) / n[0, 2],
            ],
        ]
    )


ang = st.floats(0.0, 360.0)


@given(st.floats(1.0, 359.0), ang, st.floats(-85.0, 85.0), ang)
def test_full_model_F_equals_reduced_7(t21, a, b, c):
    assume(abs(b) > 1.0)  # n13 = -sin(theta_2) away from 0 (singular M)
    o = gb.BlockOrientation.paper(t21, (a, b, c))
    F = gb.linearized_F(orientation=o)
    F7 = reduced_7(t21, o.dcms[2])
    # both are ratios of cosines divided by n13 (|n13| >= sin 1 deg = 0.017): rounding <= 1e-12
    np.testing.assert_allclose(F, F7, atol=1e-11 * max(1.0, np.abs(F7).max()))


@given(st.floats(1.0, 359.0), ang, st.floats(-85.0, 85.0), ang)
def test_reduced_system_decomposes_F(t21, a, b, c):
    assume(abs(b) > 1.0)
    o = gb.BlockOrientation.paper(t21, (a, b, c))
    F = gb.linearized_F(orientation=o)
    rs = gb.reduced_system(o)
    np.testing.assert_allclose(rs.b, [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(rs.C + np.outer(rs.b, rs.gain(F)), F, atol=1e-12 * max(1, abs(F).max()))


def test_reduced_system_of_paper_placement_is_7():
    t = np.radians(140.0)
    rs = gb.reduced_system(gb.BlockOrientation.paper(140.0, (0, 45, 0)), weights=(1, 1, 1))
    np.testing.assert_allclose(rs.C, [[0, -1, 0], [np.cos(t), 0, -np.sin(t)], [0, 0, 0]], atol=1e-15)
    c = np.array([np.cos(t), 0, -np.sin(t)])
    np.testing.assert_allclose(rs.Q, np.eye(3) + np.outer([0, 1, 0], [0, 1, 0]) + np.outer(c, c), atol=1e-15)
    np.testing.assert_allclose(rs.N, 0.0, atol=1e-15)
    assert rs.R == 1.0


@pytest.mark.parametrize("t21, rank", [(140.0, 3), (40.0, 3), (90.0, 3), (0.0, 1), (180.0, 1), (360.0, 1)])
def test_controllability_rank(t21, rank):
    rs = gb.reduced_system(gb.BlockOrientation.paper(t21, (0, 45, 0)))
    assert model.controllability_rank(rs) == rank


def test_nonlinear_proper_motion_jacobian_is_F_times_h(rng):
    params = gb.GyroParams()
    for _ in range(5):
        o = gb.BlockOrientation.paper(rng.uniform(0, 360), rng.uniform([0, 10, 0], [360, 80, 360]))
        Ft = gb.linearized_F_t(o, params)
        np.testing.assert_allclose(Ft, params.h * gb.linearized_F(orientation=o), rtol=1e-12, atol=1e-9)


def test_non_identical_gyros_general_form(rng):
    gyros = [gb.GyroParams(H=1.0 + 0.1 * i, A=1e-3 * (1 + 0.2 * i)) for i in range(3)]
    o = gb.BlockOrientation.paper(40.0, (30.0, 40.0, 50.0))
    Ft = gb.linearized_F_t(o, gyros)
    A = np.diag([g.A for g in gyros])
    H = np.diag([g.H for g in gyros])
    np.testing.assert_allclose(Ft, -np.linalg.solve(A @ o.output_axes, H @ o.input_axes), rtol=1e-12)


@pytest.mark.parametrize("scale", [1e-140, 1e-110, 1e110, 1e200])
def test_F_t_is_finite_at_every_scale_of_the_parameters(scale):
    """(2) is solved with M, not with rows A_i n^i_1: F_t = (H/A) F whatever the unit of H and A.

    Scaling H, A, B, c, kappa by one factor leaves (1) and (2) unchanged; the 3x3 solve with rows
    A_i n^i_1 formed products of three A's and gave NaN below A = 1e-103 (the LinAlgError of
    GyroParams(A=1e-320) once the bound on A was met) and above A = 1e102.
    """
    o = gb.BlockOrientation.paper(40.0, (30.0, 40.0, 50.0))
    g = gb.GyroParams(H=scale, A=1e-3 * scale, B=1e-3 * scale, c=0.144 * scale, kappa=10.0 * scale)
    np.testing.assert_allclose(gb.linearized_F_t(o, g), 1e3 * gb.linearized_F(orientation=o), rtol=1e-12)


def test_inverse_problem_is_satisfied_by_the_true_rate(rng):
    """Identity: with exact signals from (1), x = w solves (2), i.e. dx = w'."""
    for orders, params in [((0, 0, 0), gb.GyroParams()), ((2, 2, 2), gb.GyroParams(reg_den=(1.0, 0.02, 1e-4), reg_num=(1.0, 0.01)))]:
        p, o_ = model.param_vector(params)
        assert o_ == orders
        dyn = model.gyro_dynamics_function(orders)
        inv = model.inverse_problem_function(orders)
        o = gb.BlockOrientation.paper(40.0, (35.9, -5.7, 37.5))
        theta = model.theta_rad(o)
        for _ in range(5):
            z = rng.normal(scale=0.05, size=dyn.size1_in("z"))
            w, dw = rng.normal(scale=0.2, size=3), rng.normal(scale=2.0, size=3)
            dz, Q, ddb = (v.full().ravel() for v in dyn(theta, p, z, w, dw))
            idx = np.cumsum([0] + [2 + l for l in orders])[:3]
            beta, dbeta = z[idx], z[idx + 1]
            dx = inv(theta, p, w, beta, dbeta, ddb, Q).full().ravel()
            # (2) recovers w' from terms of size |beta''| that cancel, and solves with M:
            # rounding error ~ 1e-15 * max|beta''| * ||M^-1||
            scale = np.abs(ddb).max() / np.linalg.svd(o.output_axes, compute_uv=False)[-1]
            np.testing.assert_allclose(dx, dw, rtol=0, atol=1e-13 * scale)


def test_regulator_realization_transfer_function():
    g = gb.GyroParams(kappa=7.0, reg_den=(2.0, 0.3, 0.01), reg_num=(1.0, 0.2, 0.003, 1e-5))
    q0, q1, d, r = model.regulator_realization(g)
    ell = len(d)
    Ac = np.zeros((ell, ell))
    Ac[:-1, 1:] = np.eye(ell - 1)
    Ac[-1] = -d
    e = np.zeros(ell)
    e[-1] = 1.0
    for s in [0.0, 1.0 + 2.0j, -3.0 + 0.5j, 40.0j]:
        G = q0 + q1 * s + r @ np.linalg.solve(s * np.eye(ell) - Ac, e)
        expect = np.polyval(g.reg_num[::-1], s) / np.polyval(g.reg_den[::-1], s)
        assert G == pytest.approx(expect, rel=1e-12)


def test_perturbed_motion_linearization_at_rest_is_F():
    f = model.perturbed_motion_function()
    o = gb.BlockOrientation.paper(40.0, (35.9, -5.7, 37.5))
    p = np.concatenate([[1.0, 1e-3, 1e-3, 0.144, 10.0, 0.0, 0.0]] * 3)
    dy, J = f(model.theta_rad(o), p, np.zeros(3), np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(dy.full(), 0.0, atol=0)
    np.testing.assert_allclose(J.full(), 1000.0 * gb.linearized_F(orientation=o), rtol=1e-12)
    # about a moving x0 the B terms enter: B [(d2.y)(d3.x0) + (d2.x0)(d3.y)]
    x0 = np.array([0.1, -0.2, 0.3])
    _, J0 = f(model.theta_rad(o), p, x0, np.zeros(3), np.zeros(3))
    M, Nin, Ns3 = o.output_axes, o.input_axes, o.spin_axes
    Bterm = np.array([(Ns3[i] @ x0) * Nin[i] + (Nin[i] @ x0) * Ns3[i] for i in range(3)])
    expect = -np.linalg.solve(1e-3 * M, Nin + 1e-3 * Bterm)
    np.testing.assert_allclose(J0.full(), expect, rtol=1e-12)


def test_cost_matrix_solves_lyapunov():
    F = gb.linearized_F(40.0, (35.928, -5.747, 37.541))
    P = gb.cost_matrix(F, (1, 2, 3))
    Q = np.eye(3) + F.T @ np.diag([1, 2, 3]) @ F
    np.testing.assert_allclose(F.T @ P + P @ F + Q, 0.0, atol=1e-10 * np.abs(Q).max())


def test_singular_output_axes_raise():
    # theta^3 = 0: gyro 3's output axis is U1, gyro 1's too
    with pytest.raises(gb.SingularOrientationError, match="output-axis matrix"):
        gb.linearized_F(140.0, (0.0, 0.0, 0.0))


@pytest.mark.parametrize(
    "kwargs, exc, words",
    [
        (dict(theta21_deg=np.nan, theta3_deg=(1, 2, 3)), gb.InvalidParameterError, "theta21_deg"),
        (dict(theta21_deg=40.0, theta3_deg=(1, 2)), gb.ShapeError, "theta3_deg"),
        (dict(theta21_deg=40.0), gb.InvalidParameterError, "theta3_deg"),
        (dict(theta21_deg=40.0, theta3_deg=(1, 2, 3), orientation=gb.BlockOrientation()), gb.InvalidParameterError, "either"),
    ],
)
def test_linearized_F_bad_input(kwargs, exc, words):
    with pytest.raises(exc, match=words):
        gb.linearized_F(**kwargs)


def test_param_vector_rejects_wrong_count():
    with pytest.raises(gb.ShapeError, match="params"):
        model.param_vector([gb.GyroParams()] * 2)


def test_cross3_is_the_cross_product(rng):
    from gyroblock.model import cross3

    for a, b in rng.normal(size=(20, 2, 3)):
        np.testing.assert_allclose(cross3(a, b), np.cross(a, b), rtol=0, atol=1e-15)


def test_a_design_evaluated_on_another_block_is_evaluated_with_a_warning():
    """Issue: a 47 deg gyro 3 on a 40 deg block is a valid, different block (J 12.676 instead of
    12.352): evaluated as given, with a DesignAngleWarning; on its own block, silently."""
    import warnings

    from gyroblock.errors import DesignAngleWarning

    d47 = gb.design(47.0)
    with pytest.warns(DesignAngleWarning, match="designed at theta21 = 47"):
        th = model.gyro3_angles(d47, 40.0)
    np.testing.assert_array_equal(th, d47.theta3_deg)
    with pytest.warns(DesignAngleWarning):
        o = model.resolve_orientation(40.0, d47, None)
    J40 = np.trace(gb.cost_matrix(gb.linearized_F(orientation=o)))
    assert J40 > gb.design(40.0).J + 0.1  # not the optimum there
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model.gyro3_angles(d47, 47.0 + 360.0)  # the same angle, another turn: no warning
        model.gyro3_angles(d47.theta3_deg, 40.0)  # plain angles carry no design angle
