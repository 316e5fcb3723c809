"""Tests of gyroblock.paper_route: Riccati (9), ARE, Sylvester, the closed form (10)-(12)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import least_squares

import gyroblock as gb
from gyroblock import paper_data
from gyroblock import conventions
from gyroblock import paper_method as pr
from gyroblock.matrix_equations import sylvester_criterion
from gyroblock.orientation import dcm_rad

PRINTED = paper_data.EXAMPLE_A


def riccati_9_printed(A, t, a):
    """The six printed equations (9) (physical convention), as a symmetric matrix."""
    a1, a2, a3 = a
    c, s = np.cos(t), np.sin(t)
    d11 = 2 * A[0, 1] * c + 1 + a2 * c**2 - A[0, 2] ** 2 / a3
    d22 = -2 * A[0, 1] + 1 + a1 - A[1, 2] ** 2 / a3
    d33 = -2 * A[1, 2] * s + 1 + a2 * s**2 - A[2, 2] ** 2 / a3
    d12 = A[1, 1] * c - A[0, 0] - A[0, 2] * A[1, 2] / a3
    d13 = A[1, 2] * c - A[0, 1] * s - A[0, 2] * A[2, 2] / a3 - a2 * c * s
    d23 = -A[1, 1] * s - A[0, 2] - A[1, 2] * A[2, 2] / a3
    return np.array([[d11, d12, d13], [d12, d22, d23], [d13, d23, d33]])


@given(st.floats(1.0, 359.0), st.lists(st.floats(-5, 5), min_size=6, max_size=6),
       st.tuples(st.floats(0, 3), st.floats(0, 3), st.floats(0.1, 3)))
def test_matrix_riccati_is_the_printed_9(t21, v, a):
    A = np.zeros((3, 3))
    A[np.triu_indices(3)] = v
    A = A + np.triu(A, 1).T
    rs = gb.reduced_system(gb.BlockOrientation.paper(t21, (0, 45, 0)), a)
    np.testing.assert_allclose(pr.riccati_rhs(A, rs), riccati_9_printed(A, np.radians(t21), a), atol=1e-12)


def six(A):
    return A[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]]


def test_printed_A_at_140_holds_in_the_paper_printed_convention_only():
    r = pr.paper_route(140.0, convention="paper-printed", weights=(1, 1, 1))
    # printed to 4 decimals; measured agreement 1.6e-4 (A22): within the 5e-4 the issue asks
    np.testing.assert_allclose(six(r.A), six(PRINTED), atol=5e-4)
    phys = pr.paper_route(140.0, convention="physical", weights=(1, 1, 1))
    # physical convention: A11 ~ 15.18, nothing like the printed 3.2468 (the printed A is the
    # paper-printed convention's)
    assert np.max(np.abs(six(phys.A) - six(PRINTED))) > 10.0
    assert phys.A[0, 0] == pytest.approx(15.177, abs=1e-3)


def test_public_api_shape():
    r = gb.paper_route(theta21_deg=140.0, convention="paper-printed", weights=(1, 1, 1))
    assert r.A.shape == (3, 3) and isinstance(r.sylvester, bool) and isinstance(r.realizable, bool)
    for b in r.branches:
        assert b.theta3_deg.shape == (3,) and b.N3.shape == (3, 3)
        assert isinstance(b.residual, float) and isinstance(b.admissible, bool)


@pytest.mark.parametrize("convention", conventions.CONVENTIONS)
@pytest.mark.parametrize("t21", [10.0, 95.0, 140.0, 175.0, 250.0])
def test_riccati_ode_agrees_with_are(convention, t21):
    r = pr.paper_route(t21, convention, integrate=True)
    # ODE integrated until |A'| < 1e-12 max|A|^2; the gap to the steady state is then about
    # that over |Re lambda| ~ 1; near theta = 180 deg the entries reach ~1e3, hence rtol too
    np.testing.assert_allclose(r.A_ode, r.A, rtol=1e-8, atol=1e-8)
    # ARE residual: rounding of the |A|^2 terms
    assert np.max(np.abs(pr.riccati_rhs(r.A, r.system))) < 1e-12 * max(1.0, np.abs(r.A).max()) ** 2
    assert r.sylvester
    assert np.all(r.eigenvalues.real < 0)


@pytest.mark.parametrize("convention", conventions.CONVENTIONS)
@pytest.mark.parametrize("t21", [1.0, 40.0, 140.0, 179.0, 260.0])
def test_are_agrees_with_scipy(convention, t21):
    import scipy.linalg as sla

    r = pr.paper_route(t21, convention, weights=(0.5, 2.0, 1.5))
    s = r.system
    ref = sla.solve_continuous_are(s.C, s.b[:, None], s.Q, np.array([[s.R]]), s=s.N[:, None])
    # both backward stable; the ARE's condition number grows like |A| near theta = 0, 180 deg
    np.testing.assert_allclose(r.A, ref, rtol=1e-9, atol=1e-9)


def test_sylvester_criterion():
    assert sylvester_criterion(np.diag([1.0, 2.0, 3.0]))
    assert not sylvester_criterion(np.diag([1.0, -2.0, 3.0]))
    assert not sylvester_criterion(np.array([[1.0, 2.0, 0], [2.0, 1.0, 0], [0, 0, 1.0]]))  # A11 > 0, minor 2 < 0


BRANCH_CASES = [("paper-printed", t) for t in (140.0, 160.0, 200.0, 220.0)] + [("physical", t) for t in (10.0, 40.0, 320.0)]


@pytest.mark.parametrize("convention, t21", BRANCH_CASES)
def test_admissible_branches_solve_10_and_6_and_realize_the_lqr_loop(convention, t21):
    r = pr.paper_route(t21, convention)
    assert r.realizable
    for b in r.admissible_branches:
        assert b.residual < 1e-10 and b.proper
        assert gb.is_proper_rotation(b.N3, tol=1e-10)
        np.testing.assert_allclose(gb.dcm(b.theta3_deg), b.N3, atol=1e-10)
        o = conventions.base_orientation(t21, convention).with_gyro3(b.theta3_deg)
        F = gb.linearized_F(orientation=o)
        np.testing.assert_allclose(F, r.F_lqr, atol=1e-8)
        # J of the realized orientation equals the LQR bound
        _, w = conventions.convention_setup(convention, (1, 1, 1))
        assert np.trace(gb.cost_matrix(F, w)) == pytest.approx(r.J_lqr, rel=1e-8)


def _numerical_solutions(r, base, starts=80, seed=7):
    """Independent solve of (10) with N3 = dcm(theta3) (so (6) holds by construction).

    80 seeded starts: each of the (at most 8) proper roots attracts at least 7 % of random starts
    (measured over 400), so a root escapes 80 starts with probability below 0.3 %; the count is
    asserted against the closed form."""
    rng = np.random.default_rng(seed)

    def resid(th):
        N = dcm_rad(th[0], th[1], th[2])
        return N[0] @ r.F_lqr + N[1]

    found = []
    for x0 in rng.uniform([0, -np.pi / 2, 0], [2 * np.pi, np.pi / 2, 2 * np.pi], size=(starts, 3)):
        sol = least_squares(resid, x0, xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.max(np.abs(sol.fun)) < 1e-10:
            N = gb.dcm(np.degrees(sol.x))
            if not any(np.abs(N - f).max() < 1e-6 for f in found):
                found.append(N)
    return found


@pytest.mark.parametrize("convention, t21", [("paper-printed", 140.0), ("physical", 40.0), ("physical", 100.0)])
def test_branches_match_an_independent_numerical_solve(convention, t21):
    r = pr.paper_route(t21, convention)
    numeric = _numerical_solutions(r, conventions.base_orientation(t21, convention))
    proper = [b for b in r.branches if b.proper and b.residual < 1e-10]
    # every numerical root is a closed-form branch, and every proper branch is found numerically
    for N in numeric:
        assert any(np.abs(N - b.N3).max() < 1e-8 for b in proper)
    for b in proper:
        assert any(np.abs(N - b.N3).max() < 1e-8 for N in numeric)
    assert len(numeric) == len(proper)


def test_realizable_bands():
    # paper-printed: the paper's band 140..220 deg (at its 10 deg steps) is realizable, 130 and
    # 230 are not; physical: the band maps onto one around 0 deg (the two conventions differ by
    # gyro 1's placement, gyroblock.conventions)
    printed = {t: pr.paper_route(t, "paper-printed").realizable for t in (130.0, 140.0, 170.0, 190.0, 220.0, 230.0)}
    assert printed == {130.0: False, 140.0: True, 170.0: True, 190.0: True, 220.0: True, 230.0: False}
    physical = {t: pr.paper_route(t, "physical").realizable for t in (10.0, 40.0, 60.0, 140.0, 200.0, 320.0, 350.0)}
    assert physical == {10.0: True, 40.0: True, 60.0: False, 140.0: False, 200.0: False, 320.0: True, 350.0: True}


@pytest.mark.parametrize("convention", conventions.CONVENTIONS)
def test_printed_orientations_are_unstable_as_printed(convention):
    """The printed gyro-3 orientations, taken literally, are unstable in both conventions (pinned)."""
    c140 = pr.evaluate_orientation(140.0, N3=paper_data.EXAMPLE_N3, convention=convention)
    c220 = pr.evaluate_orientation(220.0, theta3_deg=paper_data.BEST_THETA3_DEG, convention=convention)
    for c in (c140, c220):
        assert not c.stable and np.max(c.eigenvalues.real) > 0.1
        assert np.isnan(c.J)
        assert c.residual_10 > 0.5  # far from realizing the LQR loop


def test_paper_route_bad_input():
    with pytest.raises(gb.UncontrollableError, match="theta21_deg"):
        pr.paper_route(0.0)
    with pytest.raises(gb.UncontrollableError, match="rank W"):
        pr.paper_route(180.0, "paper-printed")
    with pytest.raises(gb.InvalidParameterError, match="convention"):
        pr.paper_route(140.0, convention="printed")
    with pytest.raises(gb.InvalidParameterError, match="theta21_deg"):
        pr.paper_route(np.nan)
    with pytest.raises(gb.InvalidParameterError, match="a_3"):
        pr.paper_route(140.0, weights=(1, 1, 0))
    with pytest.raises(gb.ShapeError, match="weights"):
        pr.paper_route(140.0, weights=(1, 1))
    with pytest.raises(gb.InvalidParameterError, match="exactly one"):
        pr.evaluate_orientation(140.0)


def test_branches_come_canonical_first_by_conditioning_each_with_its_twin():
    r = pr.paper_route(40.0)
    adm = r.admissible_branches
    assert len(adm) == 4 and [b.canonical for b in adm] == [True, False, True, False]
    assert adm[0].sigma_min_output > adm[2].sigma_min_output  # 0.2929 against 0.0709
    for k, b in enumerate(r.branches):
        if b.twin >= 0:
            t = r.branches[b.twin]
            assert t.twin == k and t.canonical != b.canonical
            np.testing.assert_allclose(t.N3, np.diag([-1.0, -1.0, 1.0]) @ b.N3, atol=1e-15)  # the spin turn
            assert t.admissible == b.admissible
    assert all(b.theta3_deg[1] > 0 for b in adm if b.canonical)
    # closed_form_design's default branch is the one gb.design reports
    np.testing.assert_allclose(pr.closed_form_design(40.0).theta3_deg, adm[0].theta3_deg, atol=0)
    assert "canonical" in repr(adm[0]) and "[[" not in repr(adm[0])


@pytest.mark.parametrize("convention", conventions.CONVENTIONS)
def test_lqr_point_is_paper_route_without_the_branch_list(convention):
    for t in np.arange(7.0, 360.0, 25.0):
        r = pr.paper_route(float(t), convention)
        p = pr.lqr_point(float(t), convention)
        assert p.J_lqr == r.J_lqr and p.sylvester == r.sylvester
        assert p.n_admissible == len(r.admissible_branches) and p.realizable == r.realizable
        assert p.max_re_eig == float(np.max(r.eigenvalues.real))
    with pytest.raises(gb.UncontrollableError):
        pr.lqr_point(180.0, convention)


def test_paper_route_result_prints_a_summary():
    text = repr(pr.paper_route(40.0))
    assert "J_lqr" in text and "admissible" in text and "[[" not in text
    assert "<table>" in pr.paper_route(40.0)._repr_html_()
