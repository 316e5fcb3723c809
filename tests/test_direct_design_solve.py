"""Tests of direct_design.solve and .nlp: solvers, independent verification, equal-J orientations."""

import casadi as ca
import numpy as np
import pytest

import gyroblock as gb
from gyroblock import direct_design as dm
from gyroblock.direct_design import nlp, solve
from gyroblock.direct_design.starts import grid_starts


def _prob(t21, weights=(1.0, 1.0, 1.0), W=None):
    return dm.DesignProblem(np.zeros(3), np.array([t21, 0.0, 90.0]), "theta3", weights,
                            np.eye(3) if W is None else W)


def test_frame_is_the_dcm(rng):
    for th in rng.uniform(-400, 400, (50, 3)):
        np.testing.assert_allclose(solve.frame(th), gb.dcm(th), atol=1e-15)


def test_cost_P_is_the_cost_matrix(rng):
    d = gb.design(40.0)
    for w in [(1.0, 1.0, 1.0), (0.0, 2.0, 0.5)]:
        np.testing.assert_allclose(solve.cost_P(d.F, np.array(w)), gb.cost_matrix(d.F, w), rtol=1e-12)


def test_verify_checks_independently():
    p = _prob(40.0)
    d = gb.design(40.0)
    x = np.concatenate([np.zeros(3), [40.0, 0.0, 90.0], d.theta3_deg])
    ok, why, info = solve.verify(p, x)
    assert ok and why == "" and info["J"] == pytest.approx(np.trace(gb.cost_matrix(d.F)), rel=1e-12)
    unstable = x.copy()
    unstable[6:] = [0.0, 30.0, 0.0]
    ok, why, info = solve.verify(p, unstable)
    assert not ok and "unstable" in why and np.max(np.linalg.eigvals(info["F"]).real) >= 0
    singular = x.copy()
    singular[6:] = [10.0, 0.0, 20.0]  # n13 = 0: the output axis in the plane of gyros 1 and 2
    assert solve.verify(p, singular)[1] == "singular output-axis matrix"
    bound = dm.DesignProblem(np.zeros(3), np.array([40.0, 0.0, 90.0]), "theta3", (1.0, 1.0, 1.0), np.eye(3), 0.5, 0.0)
    assert "conditioning bound violated" in solve.verify(bound, x)[1]


@pytest.mark.parametrize("t21", [41.0, 95.0, 120.0])
def test_warm_sqpmethod_and_ipopt_reach_the_same_optimum(t21):
    p = _prob(t21)
    d = gb.design(t21 - 1.0)  # the neighbour's optimum as the warm start
    x0 = np.concatenate([np.zeros(3), [t21, 0.0, 90.0], d.theta3_deg])
    a, status_a, _ = solve.solve_warm(p, x0)
    b, status_b, _ = solve.solve_ipopt(p, x0)
    assert a.origin == "sqpmethod" and b.origin == "ipopt"
    assert a.status == status_a and b.status == status_b  # each result says how it converged
    # both converge to the local minimum: J agrees to far below the 1e-10 of the sweep comparison
    assert a.J == pytest.approx(b.J, rel=1e-11)
    assert a.same_orientation(b)


def test_a_failed_warm_solve_falls_back_to_ipopt(monkeypatch):
    parts = nlp.nlp_parts("theta3", False)
    broken = ca.nlpsol("broken_sqp", "sqpmethod", {"x": parts["x"], "p": parts["p"], "f": parts["f"]},
                       dict(nlp.SQP_OPTIONS, max_iter=0))
    monkeypatch.setattr(solve, "sqp_solver", lambda free: broken)
    p = _prob(41.0)
    d = gb.design(40.0)
    x0 = np.concatenate([np.zeros(3), [41.0, 0.0, 90.0], d.theta3_deg + [3.0, 2.0, -3.0]])
    r, status, _ = solve.solve_warm(p, x0)
    assert r is not None and r.origin == "ipopt" and r.status == status
    assert solve.solve_warm(p, x0, fallback=False)[0] is None


def test_compiled_solver_gives_the_symbolic_solvers_result():
    parts = nlp.nlp_parts("theta3", False)
    S = ca.nlpsol("gyroblock_design_theta3_symbolic", "ipopt", {"x": parts["x"], "p": parts["p"], "f": parts["f"]},
                  dict(nlp.IPOPT_OPTIONS))
    C = nlp.solver("theta3", False)
    prob = _prob(40.0)
    x0 = grid_starts(prob, 1, 15.0)[0][0]  # a stable start
    a = S(x0=np.radians(x0[6:]), p=prob.nlp_parameters(x0))
    b = C(x0=np.radians(x0[6:]), p=prob.nlp_parameters(x0))
    # same IPOPT iterations on the same functions (compiled or not): equal to rounding
    np.testing.assert_allclose(b["x"].full(), a["x"].full(), rtol=0, atol=1e-10)
    assert S.stats()["success"] and C.stats()["success"]
    assert S.stats()["return_status"] == C.stats()["return_status"]


@pytest.mark.parametrize("t21", [40.0, 90.0, 170.0])
def test_equal_optima_have_the_optimums_J(t21):
    p = _prob(t21)
    d = gb.design(t21)
    x = np.concatenate([np.zeros(3), [t21, 0.0, 90.0], d.theta3_deg])
    opt = solve.verify(p, x)[2]
    cand = solve.Candidate(angles=x, J=opt["J"], P=opt["P"], F=opt["F"], eigenvalues=opt["eigenvalues"],
                           sigma_min_output=opt["sigma_min_output"], sigma_min_input=opt["sigma_min_input"],
                           status="x", origin="ipopt", family=0)
    eq = solve.equal_optima(p, cand, solve.swap_for(p))
    assert len(eq) == d.n_equal_optima - 1 >= 1
    for e in eq:
        # verified orientations of the same J (1e-9 relative: J of the near-singular ones is known to ~1e-10)
        assert e.J == pytest.approx(cand.J, rel=1e-9) and e.family == 0
        assert not e.same_orientation(cand) and e.angles[7] > 0
        F = gb.linearized_F(t21, e.angles[6:])
        assert np.max(np.linalg.eigvals(F).real) < 0


def test_without_the_swap_only_realizations_of_F_are_equal():
    p = _prob(90.0, weights=(1.0, 2.0, 1.0))
    assert solve.swap_for(p) is None  # a != (1, 1, 1): the swap changes J
    d = gb.design(90.0, weights=(1.0, 2.0, 1.0))
    for e in solve.equal_optima(p, solve.Candidate(
            angles=np.concatenate([np.zeros(3), [90.0, 0.0, 90.0], d.theta3_deg]), J=d.J, P=d.P, F=d.F,
            eigenvalues=d.eigenvalues, sigma_min_output=d.sigma_min_output, sigma_min_input=d.sigma_min_input,
            status="x", origin="ipopt"), None):
        assert e.origin == "realization"
        np.testing.assert_allclose(gb.linearized_F(90.0, e.angles[6:]), d.F, atol=1e-8)
