"""Tests of gyroblock.design (direct_design.designer and .result): the NLP against the LQR bound,
the paper route and the symmetries; failed results; input validation."""

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import gyroblock as gb
from gyroblock import paper_data
from gyroblock import direct_design as dm
from gyroblock import paper_method as pr
from gyroblock.direct_design import nlp, search, solve
from gyroblock.direct_design.starts import canonical_start_grid, grid_candidates


@pytest.mark.parametrize("t21", [10.0, 40.0, 320.0])
def test_nlp_reaches_the_lqr_bound_where_the_closed_form_exists(t21):
    d = gb.design(t21)
    r = pr.paper_route(t21, "physical")
    assert d.success and r.realizable
    assert d.J / d.J_lqr - 1 < 1e-8
    assert d.J_lqr == pytest.approx(r.J_lqr, rel=1e-12)
    # the NLP orientation is one of the closed-form branches: same closed loop F
    np.testing.assert_allclose(d.F, r.F_lqr, atol=1e-5)
    assert any(np.abs(gb.linearized_F(t21, b.theta3_deg) - d.F).max() < 1e-5 for b in r.admissible_branches)


def test_result_fields():
    d = gb.design(40.0)
    assert d.theta3_deg.shape == (3,) and d.P.shape == (3, 3) and d.F.shape == (3, 3)
    assert d.eigenvalues.shape == (3,) and np.all(d.eigenvalues.real < 0)
    assert d.success and d.search.found_by == ("start grid",) and d.theta21_deg == 40.0
    np.testing.assert_allclose(d.F, gb.linearized_F(40.0, d.theta3_deg), atol=1e-12)
    np.testing.assert_allclose(d.P, gb.cost_matrix(d.F), rtol=1e-10)
    assert d.J == pytest.approx(np.trace(d.P), rel=1e-12)
    assert d.theta3_deg[1] > 0  # canonical member of the pair (n1, n2) -> (-n1, -n2)
    assert np.isnan(d.noise_rms_rad_s)  # filled only by noise-aware designs


def test_design_and_closed_form_report_the_same_orientation():
    # at 40 deg two orientations (each with its spin-turned twin) realize the LQR loop: the rule
    # takes the larger sigma_min(M) (0.2929 against 0.0709) and both routes report it canonically
    d = gb.design(40.0)
    r = pr.paper_route(40.0)
    c = pr.closed_form_design(40.0)
    assert d.n_equal_optima == 2 == sum(b.canonical for b in r.admissible_branches)
    np.testing.assert_allclose(c.theta3_deg, d.theta3_deg, atol=1e-6)
    assert d.sigma_min_output == pytest.approx(max(b.sigma_min_output for b in r.admissible_branches), rel=1e-9)
    np.testing.assert_allclose(d.theta3_deg, (283.512476, 23.905056, 190.126613), atol=1e-5)


# stable orientations for the property below: the canonical start grid screened at a few theta21
# (every example reaches its assertion)
_T21 = (10.0, 47.0, 90.0, 120.0, 250.0, 300.0)


def _stable_rows():
    out = {}
    for t in _T21:
        prob = dm.DesignProblem(np.zeros(3), np.array([t, 0.0, 90.0]), "theta3", (1.0, 1.0, 1.0), np.eye(3))
        ang, J = grid_candidates(prob, canonical_start_grid(15.0))
        out[t] = (ang[np.isfinite(J)][:, 6:], pr.paper_route(t).J_lqr)
        assert len(out[t][0]) > 10, t  # the property below needs stable orientations here
    return out


_STABLE = _stable_rows()


@given(st.sampled_from(_T21), st.integers(0, 10**6))
def test_any_stable_orientation_costs_at_least_the_lqr_bound(t21, k):
    rows, J_lqr = _STABLE[t21]
    th3 = rows[k % len(rows)]
    F = gb.linearized_F(t21, th3)
    assert np.max(np.linalg.eigvals(F).real) < 0  # the screening's Routh-Hurwitz test agrees
    J = np.trace(gb.cost_matrix(F))
    # the third row of (7) is some linear feedback: J >= trace(A_lqr) (1e-9: rounding of the ARE)
    assert J >= J_lqr * (1 - 1e-9)


def test_joint_optimum_is_at_least_as_good_as_every_sweep_point(full_sweep, joint_design):
    d = joint_design
    assert d.success and d.free == "theta21+theta3"
    assert d.J <= full_sweep.J.min() + 1e-9
    assert d.J >= d.J_lqr * (1 - 1e-9)
    np.testing.assert_allclose(gb.linearized_F(d.theta21_deg, d.theta3_deg), d.F, atol=1e-10)
    # reported on (0, 180): the mirror 360 - theta21 has the same J (gyroblock.symmetry)
    assert 0 < d.theta21_deg < 180
    assert gb.design(360.0 - d.theta21_deg).J <= d.J * (1 + 1e-8)


@pytest.fixture(scope="module")
def free6():
    return gb.design(free="gyro2+gyro3", min_singular_value=0.3), gb.design(free="gyro2+gyro3", min_singular_value=0.05)


def test_free_six_angle_design_respects_its_conditioning_bound(free6):
    d, loose = free6
    assert d.success and d.theta2_deg.shape == (3,)
    # IPOPT meets inequality constraints to its tolerance (measured 1e-8 below the bound)
    assert d.sigma_min_output >= 0.3 - 1e-6 and d.sigma_min_input >= 0.3 - 1e-6
    assert d.min_singular_value == 0.3
    s = np.linalg.svd(d.orientation.input_axes, compute_uv=False)[-1]
    assert s == pytest.approx(d.sigma_min_input, abs=1e-12)
    # a looser bound buys lower J with a worse-conditioned block
    assert loose.J < d.J and min(loose.sigma_min_input, loose.sigma_min_output) < 0.3


def test_paper_printed_convention_as_placement_reproduces_printed_J():
    d = gb.design(gb.Block.paper(140.0, convention="paper-printed"), weights=(0.0, 1.0, 1.0))
    assert d.success
    # printed A to 4 decimals, three diagonal entries: trace within 3 * 5e-4
    assert d.J == pytest.approx(np.trace(paper_data.EXAMPLE_A), abs=1.5e-3)
    assert d.J_lqr == pytest.approx(d.J, rel=1e-8)


def test_objective_variants_are_bounded_by_the_lqr_matrix():
    r = pr.paper_route(40.0)
    y0 = np.array([1.0, 0.0, 0.0])
    d = gb.design(40.0, objective=y0)
    assert d.success and d.J == pytest.approx(y0 @ d.P @ y0, rel=1e-12)
    assert d.J >= y0 @ r.A @ y0 * (1 - 1e-9)
    W = np.diag([1.0, 2.0, 3.0])
    d2 = gb.design(40.0, objective=W)
    assert d2.J == pytest.approx(np.trace(W @ d2.P), rel=1e-12)
    assert d2.J >= np.trace(W @ r.A) * (1 - 1e-9)


def test_near_singular_designs_are_found_by_default_and_say_how():
    # at 170 deg no point of the start grid is stable; the design is continued from the nearest
    # theta21 towards 90 deg where it is, and lies on the near-singular branch (J ~ 1.4e5)
    d = gb.design(170.0)
    assert d.success and np.all(d.eigenvalues.real < 0)
    assert d.J > 1e5 and d.J >= d.J_lqr
    assert min(d.sigma_min_output, d.sigma_min_input) < dm.ILL_CONDITIONED_SIGMA
    assert "continued from theta21" in d.status and "no stable point on the start grid" in d.status
    assert d.n_equal_optima == 2  # the output/input swap's twin: sigma_min(M) and sigma_min(N_in) exchanged
    assert d.sigma_min_output > d.sigma_min_input  # the rule took the better-conditioned M


def test_where_nothing_is_found_the_record_says_what_was_searched(monkeypatch, fresh_search):
    # every source of starts fails: the start grid has no stable point, phase 1 reaches none
    monkeypatch.setattr(search, "grid_starts", lambda *a, **k: ([], "start grid (15 deg, 4608 orientations): "
                                                                     "no stable point"))
    monkeypatch.setattr(search, "phase1_starts", lambda *a, **k: ([], "phase 1 (...): min max Re(lambda) = 0.1"))
    d = gb.design(170.5)
    assert not d.success and np.isnan(d.J) and np.all(np.isnan(d.theta3_deg))
    rec = d.search
    assert [a.strategy for a in rec.attempts] == ["start grid", "continuation", "phase 1"]
    assert all(a.found == 0 for a in rec.attempts) and rec.found_by == ()
    cont = rec.attempt("continuation")
    assert cont.source_deg == 170.0  # the lattice point on the side of 90 deg, not a neighbour of a sweep
    # the design at 170 deg (its own chain down to 90 deg, all without stable starts) had nothing to give
    assert "no design at theta21 = 170 deg" in cont.outcome
    for words in ("no stable orientation found", "start grid (15 deg", "continuation", "phase 1"):
        assert words in d.status, (words, d.status)


def test_a_failed_result_answers_nan_or_a_clear_error(monkeypatch):
    d = gb.design(free="gyro2+gyro3", min_singular_value=0.99)  # no block has sigma_min = 0.99 in both
    assert not d.success
    assert np.all(np.isnan(d.N3)) and np.all(np.isnan(d.theta3_deg)) and np.isnan(d.J)
    assert np.isnan(d.closed_form_gap) and np.isnan(d.sigma_min_output)
    with pytest.raises(dm.NoDesignError, match="no design: ") as exc:
        _ = d.orientation
    assert isinstance(exc.value, gb.GyroblockError)
    # the CLI's --json record of a failed result is valid JSON with success false
    from gyroblock.cli import design_record

    rec = json.loads(json.dumps(design_record(d)))
    assert rec["success"] is False and rec["status"] == d.status
    assert "no design" in repr(d) and "no design" in d._repr_html_()


def test_solver_failure_from_stable_starts_is_reported(monkeypatch, fresh_search):
    from gyroblock.direct_design import continuation

    monkeypatch.setattr(continuation, "solve_warm", lambda *a, **k: (None, "no convergence (test)", 7))
    d = gb.design(100.0)  # outside the realizable band: no closed form to fall back on
    assert not d.success and np.isnan(d.J)
    grid = d.search.attempt("start grid")
    assert grid.stable_starts == 4 and grid.solves == 4 and grid.found == 0
    # the failure is the solver's, not the starts': no other strategy is tried
    assert [a.strategy for a in d.search.attempts] == ["start grid"]
    assert d.status == "no verified optimum from 4 stable starts: no convergence (test)"
    assert d.iterations == 28
    # in the band the closed-form realization of the LQR gain is the design (the global optimum)
    b = gb.design(40.0)
    assert b.success and b.search.found_by == ("LQR realization",)
    assert b.J == pytest.approx(b.J_lqr, rel=1e-12) and np.all(b.eigenvalues.real < 0)


@pytest.mark.parametrize("weights", [(1e8, 1.0, 1.0), (1.0, 1.0, 1e8), (1e-12, 1e-12, 1e-12)])
def test_extreme_weights_in_range_find_the_paper_routes_optimum(weights):
    r = pr.paper_route(40.0, weights=weights)
    assert r.admissible_branches  # the paper's route has a stable realizing orientation here
    d = gb.design(40.0, weights=weights)
    # J of these badly scaled problems is computed to ~1e-8 (measured: 2e-8 at a_3 = 1e8)
    assert d.success and d.J == pytest.approx(r.J_lqr, rel=1e-7) and np.all(d.eigenvalues.real < 0)


@pytest.mark.parametrize("weights", [(1e300, 1.0, 1.0), (1.0, 1.0, 1e-300), (1.0, 1.0, 0.0), (1e8 * 1.01, 1.0, 1.0)])
def test_weights_out_of_range_are_refused_by_name(weights):
    for call in (lambda: gb.design(40.0, weights=weights), lambda: gb.sweep([40.0], weights=weights),
                 lambda: pr.paper_route(40.0, weights=weights)):
        with pytest.raises(gb.InvalidParameterError, match=r"weights must be a_1, a_2 in \[0, 1e\+08\]"):
            call()


def test_result_prints_a_summary():
    d = gb.design(40.0)
    text = repr(d)
    assert "theta3: (283.5125, 23.9051, 190.1266) deg" in text and "J: 12.3522" in text and "[[" not in text
    assert "<table>" in d._repr_html_() and "sigma_min(M)" in d._repr_html_()


@pytest.mark.parametrize(
    "kwargs, exc, words",
    [
        (dict(free="theta2"), gb.InvalidParameterError, "free"),
        (dict(block=0.0), gb.UncontrollableError, "rank W"),
        (dict(block=180.0), gb.UncontrollableError, "theta21_deg"),
        (dict(block=1e300), gb.InvalidParameterError, "theta21_deg"),
        (dict(min_singular_value=1.0), gb.InvalidParameterError, "min_singular_value"),
        (dict(min_singular_value=-0.2), gb.InvalidParameterError, "min_singular_value"),
        (dict(min_singular_value=(0.2, 0.3, 0.4)), gb.InvalidParameterError, "min_singular_value"),
        (dict(free="gyro2+gyro3", min_singular_value=1.5), gb.InvalidParameterError, r"\[0, 1\)"),
        (dict(x0_deg=(np.nan, 0.0, 0.0)), gb.InvalidParameterError, "x0_deg"),
        (dict(block=np.nan), gb.InvalidParameterError, "theta21_deg"),
        (dict(options=dict(n_starts=2)), gb.InvalidParameterError, "options must be a gb.DesignOptions"),
        (dict(progress="bar"), gb.InvalidParameterError, "progress"),
        (dict(objective=(0.0, 0.0, 0.0)), gb.InvalidParameterError, "y0 must be non-zero"),
        (dict(objective=-np.eye(3)), gb.InvalidParameterError, "positive semidefinite"),
        (dict(objective=np.eye(2)), gb.InvalidParameterError, r"shape \(2, 2\)"),
    ],
)
def test_bad_input(kwargs, exc, words):
    with pytest.raises(exc, match=words):
        gb.design(**kwargs)


def test_conditioning_tradeoff_is_monotone():
    t = dm.conditioning_tradeoff(bounds=(0.4, 0.2), include_unconstrained=False)
    assert list(t.min_singular_value) == [0.4, 0.2] and t.success.all()
    # a looser bound can only lower the optimum (nested feasible sets)
    assert t.J.is_monotonic_decreasing
    assert (t[["sigma_min_output", "sigma_min_input"]].min(axis=1) >= t.min_singular_value - 1e-6).all()


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(n_starts=0), "n_starts"), (dict(n_starts=2.5), "n_starts"), (dict(n_starts=True), "n_starts"),
        (dict(grid_step_deg=0), "grid_step_deg"), (dict(grid_step_deg=-5), "grid_step_deg"),
        (dict(grid_step_deg=np.nan), "grid_step_deg"), (dict(grid_step_deg=120), "grid_step_deg"),
        (dict(exhaustive="yes"), "exhaustive"),
    ],
)
def test_bad_design_options(kwargs, words):
    with pytest.raises(gb.InvalidParameterError, match=words):
        gb.DesignOptions(**kwargs)


def test_a_zero_bound_drops_the_conditioning_constraint():
    free6 = gb.design(free="gyro2+gyro3", progress=False)  # the default bound 0.3
    loose = gb.design(free="gyro2+gyro3", min_singular_value=0.0, progress=False)
    assert min(free6.sigma_min_output, free6.sigma_min_input) >= 0.3 - 1e-6 and free6.min_singular_value == 0.3
    assert loose.min_singular_value == 0.0 and (not loose.success or loose.J <= free6.J * (1 + 1e-9))
    pair = gb.design(free="gyro2+gyro3", min_singular_value=(0.1, 0.3), progress=False)
    assert pair.success and pair.sigma_min_output >= 0.1 - 1e-6 and pair.sigma_min_input >= 0.3 - 1e-6
    assert pair.J <= free6.J * (1 + 1e-9)  # a looser bound on M: no worse


def test_six_angle_design_reports_progress_only_when_asked(capsys):
    gb.design(free="gyro2+gyro3", progress=None)  # default: a bar on a terminal only
    assert capsys.readouterr().err == ""
    gb.design(free="gyro2+gyro3", progress=True)  # not a terminal here: lines, not a bar
    err = capsys.readouterr().err
    assert "six-angle design: 8/8" in err and "\r" not in err


def test_the_summary_counts_orientations_of_equal_j_only_where_they_were_counted():
    d = gb.design(40.0)
    assert d.n_equal_optima >= 1  # the reported orientation is one of them
    assert f"orientations of equal J: {d.n_equal_optima} (the reported one included)" in repr(d)
    # 0: not counted (e.g. a design for the noise criterion), so not printed as "0"
    assert "orientations of equal J" not in repr(d.replace(n_equal_optima=0))
