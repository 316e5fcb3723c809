"""Tests of gyroblock.simulation.simulator: the gyros (1) with the onboard algorithm (2), outcomes, errors.

The reference solutions are the independent numpy model of tests/simulation_reference.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import gyroblock as gb
from gyroblock import paper_data
from gyroblock import simulation as sim
from gyroblock.paper_method import closed_form_design
from tests.simulation_reference import NumpyBlock, scipy_step

T21 = 40.0
W0 = paper_data.STEP_RAD_S

#: J-optimal gyro 3 at 201 deg of an earlier 1 deg sweep (an input): F is stable, x goes elsewhere
OTHER_EQ = (201.0, (194.92035311, 3.03201839, 44.95832138))


@pytest.fixture(scope="module")
def orient():
    # the exact closed-form branch so that F is the LQR closed loop
    return gb.BlockOrientation.paper(T21, closed_form_design(T21, branch=2).theta3_deg)


@pytest.fixture(scope="module")
def step(orient):
    return sim.simulate(orient, None, W0, 0.1, rtol=1e-11, atol=1e-13)


# --------------------------------------------------------------------------------------------
# exact signals: x -> w, the classic reading off by about a percent, against scipy


def test_step_jump_is_exact_and_matches_smoothed_step(orient, step):
    sol, s0 = scipy_step(orient, np.full(3, W0), step.t)
    # beta'(0+) = -n^i_1 . delta_w, here reached by integrating the eps-ramp (independent of the formula);
    # eps = 1e-10 s moves beta'(eps) by O(eps * |beta'''|) ~ 1e-10 * 1e3 relative
    np.testing.assert_allclose(step.dbeta[0], s0[3:6], rtol=1e-6)
    np.testing.assert_allclose(step.dbeta[0], -orient.output_axes @ np.full(3, W0), rtol=1e-14)
    assert np.all(step.beta[0] == 0) and np.all(step.x[0] == 0)
    # trajectories over the whole span: 1e-6 of their size (both solvers at ~1e-11 relative; the eps
    # time shift contributes ~eps * 1000/s = 1e-7)
    for name, k in (("beta", slice(0, 3)), ("dbeta", slice(3, 6)), ("x", slice(6, 9))):
        a = getattr(step, name)[1:]
        b = sol[1:, k]
        assert np.max(np.abs(a - b)) <= 1e-6 * np.max(np.abs(b)), name


def test_static_error_below_1e_6_pct_and_classic_error_about_a_percent(orient, step):
    assert step.status == "ok" and step.outcome == "converged" and not step.diverged
    assert np.all(np.abs(step.static_error_pct) < 1e-6)  # limited by the tolerances (rtol 1e-11)
    # classic reading: off by of order a percent (beta-rotated input axis); not < 0.1 %, not > 10 %
    assert np.all(np.abs(step.classic_error_pct) > 0.1) and np.all(np.abs(step.classic_error_pct) < 10.0)
    sol, _ = scipy_step(orient, np.full(3, W0), step.t[-1:])
    xc = -10.0 * sol[-1, 0:3] / 1.0
    np.testing.assert_allclose(step.x_classic[-1], xc, rtol=1e-6)
    ref = orient.input_axes @ np.full(3, W0)
    np.testing.assert_allclose(step.x_classic_steady, ref * (1 + step.classic_error_pct / 100), rtol=1e-12)
    # within the gyros' remaining transient (exp(-72/s * 0.1 s) < 1e-3 of w) of the steady state
    assert np.max(np.abs(xc - step.x_classic_steady)) < 2e-3 * W0
    # the equilibrium x approaches is w itself (exact onboard model)
    np.testing.assert_allclose(step.equilibrium, W0, rtol=1e-9)


def test_classic_error_of_gyro1_equals_its_steady_state():
    """Gyro 1 (N^1 = I) at steady state: kappa b = -H d2.w - B (d2.w)(d3.w), solved as a scalar root."""
    s = gb.simulate_step(T21, closed_form_design(T21).theta3_deg, t_end=0.05, n_points=501)
    H, B, kappa, w = 1.0, 1e-3, 10.0, np.full(3, W0)

    def g(b):
        d2 = np.array([0, np.cos(b), np.sin(b)])
        d3 = np.array([0, -np.sin(b), np.cos(b)])
        return kappa * b + H * (d2 @ w) + B * (d2 @ w) * (d3 @ w)

    b = brentq(g, -0.5, 0.5, xtol=1e-16)
    err = (-kappa * b / H - w[1]) / w[1] * 100
    # Newton on (1) and brentq, both converged to ~1e-15: independent of t_end
    np.testing.assert_allclose(s.x_classic_steady[0], -kappa * b / H, rtol=1e-10)
    np.testing.assert_allclose(s.classic_error_pct[0], err, rtol=1e-8)
    assert -1.5 < err < -0.5  # about H |w| / kappa = 1 %: the input axis tilts by beta ~ 0.6 deg


def test_decay_rate_matches_slowest_eigenvalue_of_F(orient, step):
    F = gb.linearized_F(orientation=orient)
    h = 1.0 / 1e-3  # H / A of the paper's gyro
    lam, V = np.linalg.eig(F)
    k = int(np.argmax(lam.real))
    rate = -lam[k].real * h
    L = np.linalg.inv(V)
    z = np.abs((step.x - step.omega) @ L[k])
    y = np.max(np.abs(step.x - step.omega), axis=1) / W0
    sel = (y < 1e-3) & (y > 1e-7)
    assert sel.sum() > 100
    slope = np.polyfit(step.t[sel], np.log(z[sel]), 1)[0]
    # 5 %: F is the linearization at beta = 0, x0 = 0; at the end beta ~ 0.01 rad rotates the input axes
    assert abs(-slope - rate) <= 0.05 * rate
    assert abs(step.eigenvalues[np.argmax(step.eigenvalues.real)].real + rate) <= 1e-9 * rate


def test_modes_are_the_linearization_at_the_steady_state(step, orient):
    """The block's modes (used for the metrics grid and the stability of x = w) against finite differences."""
    blk = NumpyBlock(orient)
    beta = np.array([sim.simulate(orient, None, W0, 0.1).beta[-1]])[0]  # close to beta_ss (gyros settled to 1e-3)
    # the exact steady state: Newton on the numpy model's gyro part from there
    s = np.concatenate([beta, np.zeros(3), np.full(3, W0)])
    for _ in range(20):
        r = blk.rhs(0, s, np.full(3, W0), np.zeros(3))[3:6]
        J = blk.jacobian(s, np.full(3, W0))[3:6, 0:3]
        s[0:3] -= np.linalg.solve(J, r)
    ev = np.linalg.eigvals(blk.jacobian(s, np.full(3, W0)))
    # central differences with eps 1e-7 on a system with |lambda| ~ 1e3/s: ~1e-6 relative
    def order(v):  # by real part (to 1e-3: the gyros' triple -72 1/s), then imaginary part
        return v[np.lexsort((v.imag, np.round(v.real, 3)))]

    np.testing.assert_allclose(order(step.modes), order(ev), rtol=1e-5)


def test_step_down_mirrors_step_up(orient):
    up = sim.simulate(orient, None, W0, 0.1, n_points=1001)
    down = sim.simulate(orient, None, -W0, 0.1, n_points=1001)
    # relative to the direction of the step, so positive both ways; odd up to the beta rotation
    # (beta ~ 0.01 rad) and the B term (B |w| / H ~ 1e-4): within 2 %
    assert np.all(down.overshoot_pct > 0)
    np.testing.assert_allclose(down.overshoot_pct, up.overshoot_pct, rtol=2e-2)
    np.testing.assert_allclose(down.settling_time_s, up.settling_time_s, rtol=2e-2)


# --------------------------------------------------------------------------------------------
# onboard model separate from the true gyros


def test_onboard_parameter_mismatch_biases_x(orient):
    # the onboard computer believes H = 1.001: at steady state H' d2.x = H d2.w, so x = w H / H'
    wrong = gb.GyroParams(H=1.001)
    s = sim.simulate(orient, None, W0, 0.1, onboard_params=wrong, n_points=1001)
    pred = (1.0 / 1.001 - 1.0) * 100
    # B' (d2.x)(d3.x) vs B (d2.w)(d3.w): a relative 1e-4 * 1e-3 correction, well below 1e-3 of pred
    np.testing.assert_allclose(s.static_error_pct, pred, rtol=1e-3)
    np.testing.assert_allclose(s.x_classic, -s.Q / 1.001, rtol=1e-15)
    # the biased equilibrium is the intended one, not "another equilibrium"
    assert s.outcome == "converged"
    np.testing.assert_allclose(s.equilibrium, W0 / 1.001, rtol=1e-3)


def test_onboard_orientation_and_x0(orient):
    th3 = np.array(orient.theta3_deg) + [0.1, 0, 0]
    ob = orient.with_gyro3(th3)
    s = sim.simulate(orient, None, W0, 0.1, onboard_orientation=ob, x0=[0.05, 0.0, -0.05], n_points=1001)
    assert s.onboard_orientation == ob and s.orientation == orient
    np.testing.assert_allclose(s.x[0], [0.05, 0.0, -0.05])
    # a misalignment of 0.1 deg = 1.7e-3 rad gives a static error of that order, not 1e-10
    assert 1e-3 < np.max(np.abs(s.static_error_pct)) < 1.0


# --------------------------------------------------------------------------------------------
# outcomes


def test_unstable_orientation_is_simulated_and_flagged():
    # the paper's printed orientation at 140 deg taken literally is unstable
    o = gb.BlockOrientation.paper(140.0, paper_data.EXAMPLE_THETA3_DEG)
    assert np.max(np.linalg.eigvals(gb.linearized_F(orientation=o)).real) > 0
    s = sim.simulate(o, None, W0, 0.01, n_points=301)  # long enough to grow 1000-fold, short of the blow-up
    assert s.diverged and not s.stable and s.outcome == "diverged" and s.status.startswith("diverged")
    for v in (s.overshoot_pct, s.settling_time_s, s.settling_time_2pct_s, s.static_error_pct):
        assert np.all(np.isnan(v))
    assert np.isnan(s.overshoot_mean_pct) and np.isnan(s.settling_ratio)
    k = np.isfinite(s.x[:, 0])
    assert k[:10].all() and np.nanmax(np.abs(s.x)) > 100 * W0
    # the gyros do not depend on the onboard algorithm: their metrics stay real numbers
    assert np.all(np.isfinite(s.classic_error_pct))
    # longer, the integration of (2) fails (few steps allowed: it fails fast); the trajectory is kept up
    # to the failure, NaN after it, and the gyros' signals over the whole span
    f = sim.simulate(o, None, W0, 0.03, n_points=301, max_num_steps=500)
    assert f.outcome == "diverged" and f.status.startswith("diverged: integration failed at t = ")
    t_fail = float(f.status.split("t = ")[1].split(" s")[0])
    k = np.isfinite(f.x[:, 0])
    assert 0 < t_fail < 0.03 and np.all(f.t[k] <= t_fail + 1e-12) and not k[-1]
    assert np.all(np.isfinite(f.Q)) and np.all(np.isfinite(f.classic_error_pct))


def test_too_short_a_span_is_its_own_outcome(orient):
    s = sim.simulate(orient, None, W0, 1e-9, n_points=11)
    assert s.outcome == "too_short" and not s.diverged and s.status.startswith("too short")
    rate = -np.max(s.eigenvalues.real)
    assert f"{sim.metrics.JUDGE_TIME_CONSTANTS / rate:.3g} s" in s.status
    assert np.all(np.isnan(s.overshoot_pct)) and np.all(np.isnan(s.static_error_pct))


def test_another_equilibrium_of_the_quadratic_is_named():
    """F stable, yet x goes to another solution of (2) at steady state: status with that equilibrium."""
    t21, th = OTHER_EQ
    o = gb.BlockOrientation.paper(t21, th)
    assert np.max(np.linalg.eigvals(gb.linearized_F(orientation=o)).real) < 0  # the design's F is stable
    s = sim.simulate(o, None, W0, sim.auto_t_end(o), rtol=1e-8, atol=1e-11)
    assert s.outcome == "other_equilibrium" and not s.diverged and s.status.startswith("other equilibrium")
    xe = s.equilibrium
    assert np.max(np.abs(xe - W0)) > 100 * W0  # far from w (|x| of order H/B)
    assert f"{xe[0]:.6g}" in s.status
    # independent: xe solves (2) at the gyros' steady state of the numpy model, to Newton's accuracy
    blk = NumpyBlock(o)
    beta = s.beta[-1]
    res = blk.equilibrium_residual(beta, xe, np.full(3, W0))
    # relative to the terms of (2) (H |x| ~ 1e3): the gyros at t_end are settled to ~1e-12
    assert np.max(np.abs(res)) < 1e-6 * np.max(np.abs(xe))
    np.testing.assert_allclose(s.x[-1], xe, rtol=1e-6)
    # and x = w is unstable at the steady state: a positive mode, as finite differences of the numpy model say
    ev = np.linalg.eigvals(blk.jacobian(np.concatenate([beta, np.zeros(3), np.full(3, W0)]), np.full(3, W0)))
    assert np.max(ev.real) > 0 and np.max(s.modes.real) == pytest.approx(np.max(ev.real), rel=1e-3)
    assert "unstable" in s.status
    assert np.all(np.isnan(s.overshoot_pct))


def test_bad_arguments(orient):
    with pytest.raises(gb.InvalidParameterError, match="t_end"):
        sim.simulate(orient, t_end=0.0)
    with pytest.raises(gb.InvalidParameterError, match="t_end"):
        sim.simulate(orient, t_end=-1.0)
    with pytest.raises(gb.InvalidParameterError, match="omega"):
        sim.simulate(orient, omega=[W0, np.nan, W0])
    with pytest.raises(gb.InvalidParameterError, match="rtol"):
        sim.simulate(orient, rtol=0.5)
    with pytest.raises(gb.InvalidParameterError, match="rtol"):
        sim.simulate(orient, rtol=1e-20)
    with pytest.raises(gb.InvalidParameterError, match="atol"):
        sim.simulate(orient, atol=0.0)
    with pytest.raises(gb.InvalidParameterError, match="atol"):
        sim.simulate(orient, atol=np.inf)
    with pytest.raises(gb.InvalidParameterError, match="strictly increasing"):
        sim.simulate(orient, omega=(np.array([0.0, 0.1, 0.05, 0.2]), np.zeros((4, 3))), t_end=0.1)
    with pytest.raises(gb.InvalidParameterError, match="cover"):
        sim.simulate(orient, omega=(np.array([0.0, 0.05]), np.zeros((2, 3))), t_end=0.1)
    with pytest.raises(gb.ShapeError, match="omega"):
        sim.simulate(orient, omega=np.zeros(4))
    with pytest.raises(gb.InvalidParameterError, match="orientation"):
        sim.simulate("not an orientation")
    with pytest.raises(gb.InvalidParameterError, match="dt"):
        sim.simulate(orient, t_end=0.1, dt=1.0)
    with pytest.raises(gb.InvalidParameterError, match="n_points"):
        sim.simulate(orient, n_points=2.5)
    with pytest.raises(gb.ShapeError, match="x0"):
        sim.simulate(orient, x0=[0, 0])
    # (2) cannot be solved for x' when the output axes are coplanar (n^3_13 = 0 here)
    with pytest.raises(gb.SingularOrientationError):
        sim.simulate(gb.BlockOrientation.paper(40.0, (0.0, 0.0, 0.0)))


def test_result_is_frozen_and_prints_a_summary(step, orient):
    with pytest.raises(AttributeError):
        step.x = None  # type: ignore[misc]
    with pytest.raises(ValueError):
        step.x[0, 0] = 1.0
    text = repr(step)
    # a short summary, not arrays: the block, the outcome and the metrics, a few lines
    assert len(text.splitlines()) <= 8 and "array" not in text and len(text) < 1200
    assert sim.describe_orientation(orient) in text and "converged" in text
    assert f"{step.overshoot_mean_pct:.3g}" in text
    html = step._repr_html_()
    assert html.startswith("<div>") and "<li>" in html and "array" not in html
    assert sim.describe_orientation(gb.BlockOrientation.paper(220.0, (1, 2, 3), (180, 0, 0))).endswith(
        "paper-printed convention")


# --------------------------------------------------------------------------------------------
# the gyros alone


def test_the_gyros_alone_are_the_gyros_of_the_full_simulation(orient, step):
    """(1) does not depend on (2): simulate_gyros gives simulate's gyro signals and classic metrics."""
    g = sim.simulate_gyros(orient, None, W0, 0.1, rtol=1e-11, atol=1e-13)
    # the same equations, other CVODES steps (x no longer in its error test): integration error only,
    # measured 4e-10 relative at rtol 1e-10; bound 1e-7
    for name in ("beta", "dbeta", "Q", "x_classic", "omega_input"):
        a, b = getattr(step, name), getattr(g, name)
        assert np.max(np.abs(a - b)) <= 1e-7 * np.max(np.abs(a)), name
    np.testing.assert_array_equal(g.t, step.t)
    np.testing.assert_allclose(g.x_classic_steady, step.x_classic_steady, rtol=1e-12)  # the same Newton solve
    np.testing.assert_allclose(g.classic_error_pct, step.classic_error_pct, rtol=1e-9)
    np.testing.assert_allclose(g.gyro_settling_time_s, step.gyro_settling_time_s, rtol=1e-7)
    np.testing.assert_allclose(g.gyro_settling_time_2pct_s, step.gyro_settling_time_2pct_s, rtol=1e-7)
    # its modes are the gyros' part of the full model's (block triangular linearization)
    full = np.sort_complex(step.modes)
    assert all(np.min(np.abs(full - m)) <= 1e-8 * np.max(np.abs(full)) for m in g.modes)
    assert g.modes.size == full.size - 3 and g.status == "ok"
    # the metrics do not depend on the output grid: 201 points give the same settling times
    c = sim.simulate_gyros(orient, None, W0, 0.1, n_points=201, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(c.gyro_settling_time_s, g.gyro_settling_time_s, rtol=1e-7)
    with pytest.raises(ValueError):
        g.beta[0, 0] = 1.0


def test_the_gyros_alone_of_a_block_whose_algorithm_diverges():
    # the paper's printed orientation at 140 deg taken literally: F unstable, the gyros are fine
    o = gb.BlockOrientation.paper(140.0, paper_data.EXAMPLE_THETA3_DEG)
    g = sim.simulate_gyros(o, None, W0, 0.03, n_points=301)
    s = sim.simulate(o, None, W0, 0.03, n_points=301, max_num_steps=500)
    assert s.outcome == "diverged" and g.status == "ok"
    assert np.max(np.abs(g.Q - s.Q)) <= 1e-7 * np.max(np.abs(s.Q))
    np.testing.assert_allclose(g.classic_error_pct, s.classic_error_pct, rtol=1e-9)


def test_a_failed_integration_of_the_gyros_is_a_status_not_an_exception(orient):
    g = sim.simulate_gyros(orient, n_points=201, max_num_steps=10)  # CVODES runs out of steps
    assert g.status == ("the gyros' integration failed: CVODES returned CV_TOO_MUCH_WORK "
                        "(max_num_steps=10 per output interval)")
    assert np.all(np.isnan(g.beta)) and np.all(np.isnan(g.Q)) and np.all(np.isnan(g.gyro_settling_time_s))
    assert np.all(np.isnan(g.classic_error_pct)) and g.modes.size == 0


def test_simulate_gyros_checks_its_arguments(orient):
    with pytest.raises(gb.InvalidParameterError, match="t_end"):
        sim.simulate_gyros(orient, t_end=0.0)
    with pytest.raises(gb.InvalidParameterError, match="rtol"):
        sim.simulate_gyros(orient, rtol=0.5)
    with pytest.raises(gb.InvalidParameterError, match="orientation"):
        sim.simulate_gyros("not an orientation")
    with pytest.raises(gb.InvalidParameterError, match="cover"):
        sim.simulate_gyros(orient, omega=(np.array([0.0, 0.05]), np.zeros((2, 3))), t_end=0.1)


def test_metric_keys_are_the_metrics_of_a_simulation(step):
    assert tuple(step.metrics()) == sim.METRIC_KEYS


# --------------------------------------------------------------------------------------------
# small signals: the metrics of the linear regime do not depend on the amplitude
#
# For a step of amplitude a the states are a times those of the linearized block plus the
# nonlinear terms: the gimbal angles in K(beta) (beta_ss ~ (H/kappa) a) and the B terms (relative
# size B a / H). Both are first order in a relative to the linear terms, so a metric m of the
# step response (overshoot, settling times, and the classic reading's error per unit amplitude,
# itself first order in beta) is m(a) = m_0 + m_1 a + O(a^2). Measured at the paper's amplitude
# W0, |m_1| <= |m(W0) - m(a_ref)| / (W0 - a_ref) (1 + O(W0)): so for a, a_ref <= 1e-3 (a / W0 <= 1 %,
# where the O(a^2) rest is below 1 % of the first-order part) two amplitudes differ by at most
#     2 (a + a_ref) / W0 |m(W0) - m(a_ref)|  (factor 2: the O(a^2) rest and the O(W0) in m_1)
# plus the integration's own error, 1e-8 relative (rtol 1e-10: measured 1e-9), and, for the classic
# error, its rounding: (x*_ss - n2.w) / n2.w carries a few ulps of x*_ss and n2.w, 16 eps in
# all, i.e. 100 * 16 eps % absolute, 1600 eps / a per unit amplitude (0.36 at a = 1e-12, where the
# error itself is 1e-11 %). Before the tolerances scaled with the signal (abstol 1e-12 rad/s for
# a step of 1e-12 rad/s) the overshoot came out 57 % instead of 36 %.

SMALL_AMPLITUDES = (1e-12, 1e-9, 1e-3)
A_REF = 1e-6
EPS = np.finfo(float).eps


def _agree(name, values, amplitude, ref, at_paper, floor=0.0):
    tol = 2 * (amplitude + A_REF) / W0 * np.abs(at_paper - ref) + 1e-8 * np.abs(ref) + floor
    assert np.all(np.abs(values - ref) <= tol), (name, amplitude, values, ref, tol)


def test_step_metrics_do_not_depend_on_the_amplitude(orient):
    runs = {a: sim.simulate(orient, None, a, 0.1) for a in (*SMALL_AMPLITUDES, A_REF, W0)}
    for a, s in runs.items():
        assert s.outcome == "converged" and s.status == "ok", (a, s.status)
        assert np.all(np.abs(s.static_error_pct) < 1e-6), (a, s.static_error_pct)  # was 1e-4 % at a = 1e-6
    ref, paper = runs[A_REF], runs[W0]
    for a in SMALL_AMPLITUDES:
        s = runs[a]
        for name in ("overshoot_pct", "settling_time_s", "settling_time_2pct_s", "gyro_settling_time_s"):
            _agree(name, getattr(s, name), a, getattr(ref, name), getattr(paper, name))
        _agree("classic_error_pct / a", s.classic_error_pct / a, a, ref.classic_error_pct / A_REF,
               paper.classic_error_pct / W0, floor=1600 * EPS / a + 1600 * EPS / A_REF)
    # at the paper's amplitude the overshoot differs from the linear limit by less than the relative
    # size of the nonlinear terms, max |beta_ss| + B |w| / H (1.8 %: the first-order term, no more)
    nonlinear = np.max(np.abs(paper.beta[-1])) + 1e-3 * np.max(np.abs(paper.omega[-1])) / 1.0
    assert np.all(np.abs(paper.overshoot_pct - ref.overshoot_pct) <= nonlinear * np.abs(ref.overshoot_pct))


def test_gyro_metrics_do_not_depend_on_the_amplitude(orient):
    runs = {a: sim.simulate_gyros(orient, None, a, 0.1) for a in (*SMALL_AMPLITUDES, A_REF, W0)}
    assert all(g.status == "ok" for g in runs.values())
    ref, paper = runs[A_REF], runs[W0]
    for a in SMALL_AMPLITUDES:
        g = runs[a]
        for name in ("gyro_settling_time_s", "gyro_settling_time_2pct_s"):  # 74 ms instead of 29 ms at 1e-12
            _agree(name, getattr(g, name), a, getattr(ref, name), getattr(paper, name))
        _agree("classic_error_pct / a", g.classic_error_pct / a, a, ref.classic_error_pct / A_REF,
               paper.classic_error_pct / W0, floor=1600 * EPS / a + 1600 * EPS / A_REF)
        # the response is a times the reference's (the same grid): 1e-3 relative covers a = 1e-3's B terms
        np.testing.assert_allclose(g.Q / a, ref.Q / A_REF, rtol=0, atol=2e-3 * np.max(np.abs(ref.Q / A_REF)))


def test_the_state_scale_is_the_size_of_the_signal():
    from gyroblock.simulation.integrators import state_scale

    assert sim.step_profile([1e-12, -3e-12, 0.0]).rate_bound(0.1) == 3e-12
    assert sim.ramp_profile([0.0, -2.0, 1.0]).rate_bound(0.5) == 1.0
    # a sinusoid whose every output point is a zero crossing still has its amplitude
    assert sim.sine_profile(0.2, frequency_hz=1000.0).rate_bound(0.1) == 0.2
    samples = sim.sampled_profile([0.0, 0.05, 0.1], [[0, 0, 0], [0, 4e-9, 0], [0, 0, -1e-9]])
    assert samples.rate_bound(0.1) == 4e-9
    # to a power of two (exact scaling), 1 when nothing moves, x0 counts
    assert state_scale(sim.step_profile(W0), 0.1) == 0.125
    assert state_scale(sim.step_profile(0.0), 0.1) == 1.0
    assert state_scale(sim.step_profile(0.0), 0.1, np.array([0.0, 2.0**-40, 0.0])) == 2.0**-40


def test_tolerances_are_named_with_their_range(orient):
    for name in ("rtol", "atol"):
        for bad in ("x", None, [1e-8, 1e-9], np.nan):
            with pytest.raises(gb.InvalidParameterError, match=rf"{name} must be a real number in \[1e-1[46], 0.01\]"):
                sim.simulate(orient, **{name: bad})
        with pytest.raises(gb.InvalidParameterError, match=rf"{name} must be a real number in"):
            sim.simulate_gyros(orient, **{name: "x"})


def test_a_failed_metrics_grid_is_a_status_with_metrics_on_the_output_grid(orient, monkeypatch):
    real = sim.measurement.trajectory  # the metrics grid's integration (the output grid's is sim.run's)
    n = 101  # 1 ms between output points: too coarse for the modes, so the metrics grid is integrated

    def failing_on_the_metrics_grid(orders, structure, n_points, *args, **kwargs):
        if n_points != n:
            raise RuntimeError('CVode returned "CV_TOO_MUCH_WORK"')
        return real(orders, structure, n_points, *args, **kwargs)

    monkeypatch.setattr(sim.measurement, "trajectory", failing_on_the_metrics_grid)
    s = sim.simulate(orient, n_points=n)  # raised the RuntimeError
    assert s.outcome == "converged" and "the metrics grid could not be integrated" in s.status
    assert s.metric_points == n and np.all(np.isfinite(s.overshoot_pct))
    monkeypatch.undo()
    exact = sim.simulate(orient, n_points=n)
    np.testing.assert_allclose(s.overshoot_pct, exact.overshoot_pct, rtol=1e-2)  # the output grid's Hermite peaks


# --------------------------------------------------------------------------------------------
# memory: a grid too large for the machine is a named error, before the work or as a backstop

BIG = 2_000_001  # the largest grid accepted: about 6 GiB of trajectories, signals and copies


def test_a_grid_that_cannot_fit_is_refused_before_any_work(orient, monkeypatch):
    from gyroblock import validation

    est = sim.integrators.simulation_memory_bytes(BIG)
    assert est == (BIG + sim.metrics.MAX_METRIC_POINTS) * sim.integrators.BYTES_PER_OUTPUT_POINT  # 6.5e9 bytes
    monkeypatch.setenv(validation.MEMORY_ENV, "1G")

    def no_work(*args, **kwargs):
        raise AssertionError("the integration started")

    monkeypatch.setattr(sim.run, "trajectory", no_work)  # the block's integration
    monkeypatch.setattr(sim.gyros, "trajectory", no_work)  # the gyros' alone
    for f in (sim.simulate, sim.simulate_gyros):
        with pytest.raises(gb.errors.ResourceLimitError,
                           match=rf"{f.__name__} over n_points=2000001 output points .* needs about 6.06 GiB .* "
                                 r"limit of 1 GiB .* lower n_points \(or raise dt\)") as info:
            f(orient, n_points=BIG)
        assert isinstance(info.value, MemoryError)
    with pytest.raises(gb.errors.ResourceLimitError, match="n_points=2000001"):
        sim.simulate(orient, dt=0.1 / (BIG - 1))  # dt gives the same grid


def test_casadi_bad_alloc_is_a_named_memory_error_not_a_failed_integration(orient, monkeypatch):
    """CasADi's std::bad_alloc is a RuntimeError, which simulate takes for a failed CVODES run
    (and retries chunk by chunk, or reports as a status): it is translated where it is raised."""
    def bad_alloc(*args, **kwargs):
        raise RuntimeError("Error calling Map::init for 'map2000001_gyroblock_signals': std::bad_alloc")

    monkeypatch.setattr(sim.integrators, "evaluate", bad_alloc)
    for f in (sim.simulate, sim.simulate_gyros):
        with pytest.raises(gb.errors.OutOfMemoryError,
                           match=rf"{f.__name__} ran out of memory \(std::bad_alloc\) over n_points=101 output points: "
                                 r".* need about 100 MiB \(estimate.* lower n_points") as info:
            f(orient, n_points=101)
        assert isinstance(info.value, MemoryError) and "bad_alloc" in str(info.value.__cause__)


_UNDER_A_LIMIT = """
import os, resource, sys
import gyroblock as gb
from gyroblock import simulation as sim
o = gb.BlockOrientation.paper(40.0, (283.5124756509727, 23.905055982026134, 190.12661292138444))
sim.simulate(o, n_points=101)  # compiled and cached before the limit
mapped = int(open("/proc/self/statm").read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
hard = resource.getrlimit(resource.RLIMIT_AS)[1]
limit = mapped + 200 * 2**20  # 200 MiB more: a 2e6-point grid needs 6 GiB
resource.setrlimit(resource.RLIMIT_AS, (limit if hard == resource.RLIM_INFINITY else min(limit, hard), hard))
for override in (None, "1T"):  # the estimate first; then, with the limit overridden, the backstop
    if override:
        os.environ["GYROBLOCK_MAX_MEMORY"] = override
    try:
        sim.simulate(o, n_points=int(sys.argv[1]))
    except gb.GyroblockError as exc:
        print(type(exc).__name__, isinstance(exc, MemoryError), exc, "| cause:", repr(exc.__cause__)[:200])
    else:
        print("no error")
"""


@pytest.mark.skipif(not __import__("pathlib").Path("/proc/self/statm").exists(), reason="needs /proc (Linux)")
def test_out_of_memory_under_an_address_space_limit_is_named(tmp_path):
    import os
    import subprocess
    import sys

    resource = pytest.importorskip("resource")  # no setrlimit (Windows): skip
    if not hasattr(resource, "RLIMIT_AS"):
        pytest.skip("no RLIMIT_AS")
    env = {k: v for k, v in os.environ.items() if k != "GYROBLOCK_MAX_MEMORY"} | {"OPENBLAS_NUM_THREADS": "1"}
    run = subprocess.run([sys.executable, "-c", _UNDER_A_LIMIT, str(BIG)], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=300, check=False)
    assert run.returncode == 0, run.stderr[-2000:]
    estimate, backstop = run.stdout.splitlines()
    # the estimate refuses at once: the memory limit counts what ulimit -v leaves the process
    assert estimate.startswith("ResourceLimitError True simulate over n_points=2000001 output points"), estimate
    assert "ulimit -v" in estimate and "lower n_points" in estimate
    # with the limit overridden (GYROBLOCK_MAX_MEMORY), the allocation fails in CasADi or numpy during
    # the run: the same error class, the estimate and the argument to lower, not a raw bad_alloc
    message, _cause = backstop.split(" | cause: ")
    assert message.startswith("OutOfMemoryError True simulate ran out of memory"), backstop
    assert "n_points=2000001" in message and "need about 6.06 GiB" in message and "lower n_points" in message
    assert "bad_alloc" in message or "MemoryError" in message, backstop
