"""Tests of gyroblock.symmetry: the orientations that give the same F, and the symmetries of J."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import gyroblock as gb
from gyroblock import symmetry as sy
from gyroblock.model import cost_matrix, linearized_F

angles = st.tuples(st.floats(0, 360), st.floats(-89, 89), st.floats(0, 360))
theta21 = st.floats(1.0, 179.0) | st.floats(181.0, 359.0)


def _F(t21, th3):
    return linearized_F(t21, th3)


def _smin(t21, th3):
    o = gb.BlockOrientation.paper(t21, th3)
    return (np.linalg.svd(o.output_axes, compute_uv=False)[-1], np.linalg.svd(o.input_axes, compute_uv=False)[-1])


@given(angles)
def test_spin_turn_angles_are_the_spin_turned_frame(th):
    # (t1, t2, t3) -> (-t1, -t2, t3 + 180) is diag(-1, -1, 1) N exactly (to rounding of sin, cos)
    np.testing.assert_allclose(gb.dcm(sy.spin_turn_angles(th)), sy.spin_turn(gb.dcm(th)), atol=1e-13)


@given(theta21, angles)
def test_the_spin_turn_leaves_F_unchanged(t21, th):
    assume(abs(np.sin(np.radians(th[1]))) > 1e-3)  # M is singular at n13 = 0 for the paper's placement
    F = _F(t21, th)
    np.testing.assert_allclose(_F(t21, sy.spin_turn_angles(th)), F, atol=1e-9 * max(1, np.abs(F).max()))


@given(angles)
def test_canonical_form_is_one_of_the_pair_with_theta2_positive(th):
    c = sy.canonical_gyro(th)
    N, Nc = gb.dcm(th), gb.dcm(c)
    # the same frame or its spin turn, and the same canonical form from either member
    assert min(np.abs(Nc - N).max(), np.abs(Nc - sy.spin_turn(N)).max()) < 1e-12
    np.testing.assert_allclose(gb.dcm(sy.canonical_gyro(sy.spin_turn_angles(th))), Nc, atol=1e-12)
    if abs(np.sin(np.radians(th[1]))) > 1e-9:
        assert c[1] > 0 and sy.is_canonical(c)


def test_canonical_form_of_the_paper_gyros_is_themselves():
    for th in [(0.0, 0.0, 0.0), (40.0, 0.0, 90.0), (180.0, 0.0, 0.0)]:
        np.testing.assert_allclose(gb.dcm(sy.canonical_gyro(th)), gb.dcm(th), atol=1e-15)
    assert np.all(np.isnan(sy.canonical_gyro([np.nan, 0.0, 0.0])))


@given(angles)
def test_mirror_maps_the_frame_as_stated(th):
    T = R = sy.MIRROR
    np.testing.assert_allclose(T @ gb.dcm(th) @ R, gb.dcm([-th[0], -th[1], th[2]]), atol=1e-15)


@given(theta21, angles)
def test_mirror_image_has_the_same_J_eigenvalues_and_conditioning(t21, th):
    assume(abs(np.sin(np.radians(th[1]))) > 1e-3)
    F = _F(t21, th)
    Fm = _F(360.0 - t21, sy.mirror_gyro3(th))
    # F -> R F R exactly: the mirror is a similarity
    np.testing.assert_allclose(Fm, sy.MIRROR @ F @ sy.MIRROR, atol=1e-9 * max(1.0, np.abs(F).max()))
    np.testing.assert_allclose(_smin(360.0 - t21, sy.mirror_gyro3(th)), _smin(t21, th), atol=1e-12)
    if np.max(np.linalg.eigvals(F).real) < -1e-6:
        for w in [(1.0, 1.0, 1.0), (0.0, 2.0, 0.5)]:  # any weights: R commutes with diag(a)
            J, Jm = np.trace(cost_matrix(F, w)), np.trace(cost_matrix(Fm, w))
            assert Jm == pytest.approx(J, rel=1e-8)


def test_mirror_applies_only_where_gyro_1_and_W_are_kept():
    assert sy.mirror_applies((0.0, 0.0, 0.0), np.eye(3))
    assert sy.mirror_applies((180.0, 0.0, 0.0))
    assert sy.mirror_applies((0.0, 0.0, 0.0), np.diag([1.0, 2.0, 3.0]))
    W = np.ones((3, 3))  # couples the third axis: R W R != W
    assert not sy.mirror_applies((0.0, 0.0, 0.0), W)
    assert not sy.mirror_applies((10.0, 20.0, 0.0))


def _swap(t21):
    N1, N2 = gb.dcm([0.0, 0.0, 0.0]), gb.dcm([t21, 0.0, 90.0])
    return sy.swap_matrix(N1, N2)


@given(theta21, angles)
def test_swap_twin_has_the_inverse_F_and_exchanges_the_conditioning(t21, th):
    S = _swap(t21)
    assert S is not None and np.abs(S @ S.T - np.eye(3)).max() < 1e-14
    s_out, s_in = _smin(t21, th)
    assume(min(s_out, s_in) > 1e-3)  # well away from a singular M or N_in
    F = _F(t21, th)
    tw = gb.euler_from_dcm(sy.swap_twin(gb.dcm(th), S))
    Ft = _F(t21, tw)
    np.testing.assert_allclose(Ft, S @ np.linalg.inv(F) @ S.T, atol=1e-8 * max(1.0, np.abs(Ft).max()))
    np.testing.assert_allclose(_smin(t21, tw), (s_in, s_out), atol=1e-12)


def test_swap_maps_the_realizations_of_the_lqr_loop_onto_themselves():
    # in the band the optimum is the LQR loop: the swap's twin realizes it too (here itself)
    r = gb.paper_route(20.0)
    S = _swap(20.0)
    for b in r.admissible_branches:
        tw = gb.euler_from_dcm(sy.swap_twin(b.N3, S))
        np.testing.assert_allclose(_F(20.0, tw), r.F_lqr, atol=1e-9)


@pytest.mark.parametrize("t21", [81.0, 140.0])
def test_swap_keeps_J_only_for_equal_unit_weights(t21):
    d = gb.design(t21)
    S = _swap(t21)
    tw = gb.euler_from_dcm(sy.swap_twin(d.N3, S))
    Ft = _F(t21, tw)
    assert np.abs(Ft - d.F).max() > 1e-2  # a different closed loop
    # P(F^-1) = P(F) for a = (1, 1, 1): the identity of the module docstring
    assert np.trace(cost_matrix(Ft)) == pytest.approx(d.J, rel=1e-10)
    assert sy.swap_applies((1.0, 1.0, 1.0), np.eye(3), S)
    w = (1.0, 2.0, 1.0)
    assert abs(np.trace(cost_matrix(Ft, w)) / np.trace(cost_matrix(d.F, w)) - 1) > 1e-3
    assert not sy.swap_applies(w, np.eye(3), S)
    assert not sy.swap_applies((1.0, 1.0, 1.0), np.eye(3), None)


def test_swap_needs_equal_angles_between_output_and_input_axes():
    # gyro 2 tilted so that n1.n2 (outputs) != m1.m2 (inputs): no orthogonal S exists
    assert sy.swap_matrix(gb.dcm([0.0, 0.0, 0.0]), gb.dcm([40.0, 20.0, 70.0])) is None


@pytest.mark.parametrize("t21", [10.0, 40.0, 90.0, 150.0])
def test_every_realization_gives_F_and_gyros_1_and_2_are_among_them(t21):
    F = gb.design(t21).F
    frames = sy.realizations(F)
    M12 = np.vstack([gb.dcm([0, 0, 0])[0], gb.dcm([t21, 0, 90])[0]])
    found_gyros = 0
    for N in frames:
        assert np.abs(N[0] @ F + N[1]).max() < 1e-9 * max(1, np.abs(F).max())  # row 3 of M F = -N_in
        assert np.abs(N @ N.T - np.eye(3)).max() < 1e-10 and np.linalg.det(N) > 0
        assert sy.is_canonical(gb.euler_from_dcm(N))
        found_gyros += bool(np.abs(np.abs(M12 @ N[0]) - 1).min() < 1e-9)
    assert found_gyros == 2  # gyros 1 and 2 satisfy their own rows


def test_unit_conic_intersections_solve_the_three_equations(rng):
    for _ in range(20):
        F = rng.normal(size=(3, 3))
        S, G = 0.5 * (F + F.T), F @ F.T
        for x in sy.unit_conic_intersections(S, G):
            assert abs(x @ x - 1) < 1e-12 and abs(x @ S @ x) < 1e-11 and abs(x @ G @ x - 1) < 1e-11
