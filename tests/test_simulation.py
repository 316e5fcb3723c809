"""Tests of gyroblock.simulate: the gyros (1) with the onboard algorithm (2), metrics, sweep, errors.

The reference solutions here are written from the paper's equations with numpy and scipy, without
using gyroblock.model, so that they check the CasADi model and not only its plumbing.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import gyroblock as gb
from gyroblock import paper_data
from gyroblock import simulation as sim
from gyroblock.paper_method import closed_form_design
from gyroblock.reports.audit import claims_table

T21 = 40.0
#: an admissible closed-form branch at theta21 = 40 deg, physical convention (the J optimum there)
TH3 = (35.928, -5.747, 37.541)
W0 = paper_data.STEP_RAD_S


@pytest.fixture(scope="module")
def orient():
    # the exact branch (not the rounded angles above) so that F is the LQR closed loop
    return gb.BlockOrientation.paper(T21, closed_form_design(T21, branch=2).theta3_deg)


@pytest.fixture(scope="module")
def step(orient):
    return sim.simulate(orient, None, W0, 0.1, rtol=1e-11, atol=1e-13)


# --------------------------------------------------------------------------------------------
# an independent numpy model of (1) with Q = kappa beta and of (2)


def _N(t1, t2, t3):
    c1, s1, c2, s2, c3, s3 = np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2), np.cos(t3), np.sin(t3)
    return np.array(
        [
            [c2 * c3, c2 * s3, -s2],
            [s1 * s2 * c3 - c1 * s3, s1 * s2 * s3 + c1 * c3, s1 * c2],
            [c1 * s2 * c3 + s1 * s3, c1 * s2 * s3 - s1 * c3, c1 * c2],
        ]
    )


def _K(b):
    return np.array([[1, 0, 0], [0, np.cos(b), np.sin(b)], [0, -np.sin(b), np.cos(b)]])


class NumpyBlock:
    """(1) for three identical gyros, Q = kappa beta, and (2), in plain numpy (paper, Sec. 1)."""

    def __init__(self, o, H=1.0, A=1e-3, B=1e-3, c=0.144, kappa=10.0):
        self.N = [_N(*np.radians(a)) for a in o.angles_deg]
        self.H, self.A, self.B, self.c, self.kappa = H, A, B, c, kappa

    def rhs(self, t, s, w, dw):
        beta, dbeta, x = s[0:3], s[3:6], s[6:9]
        dd = np.empty(3)
        rows, rhs = [], []
        for i in range(3):
            D = _K(beta[i]) @ self.N[i]
            Q = self.kappa * beta[i]
            w2, w3 = D[1] @ w, D[2] @ w
            dd[i] = (-self.H * w2 - self.B * w2 * w3 - self.c * dbeta[i] - Q) / self.A - D[0] @ dw
            x2, x3 = D[1] @ x, D[2] @ x
            rows.append(self.A * D[0])
            rhs.append(-self.A * dd[i] - self.c * dbeta[i] - Q - self.H * x2 - self.B * x2 * x3)
        dx = np.linalg.solve(np.array(rows), np.array(rhs))
        return np.concatenate([dbeta, dd, dx])


def scipy_step(o, w, t_eval, eps=1e-10):
    """Step response without the jump formula: w rises linearly over [0, eps] from rest.

    Over [0, eps] only the gyros move (the onboard algorithm starts at 0+ with x = 0, it is not
    fed the impulse); from eps on the full system. The time shift eps costs O(eps * 1000/s).
    """
    blk = NumpyBlock(o)
    w = np.asarray(w, float)

    def f_ramp(t, s):
        r = blk.rhs(t, np.concatenate([s, np.zeros(3)]), w * t / eps, w / eps)
        return r[:6]

    r0 = solve_ivp(f_ramp, (0.0, eps), np.zeros(6), method="DOP853", rtol=1e-13, atol=1e-16)
    s0 = np.concatenate([r0.y[:, -1], np.zeros(3)])
    r = solve_ivp(lambda t, s: blk.rhs(t, s, w, np.zeros(3)), (eps, t_eval[-1]), s0, method="DOP853",
                  rtol=1e-12, atol=1e-15, dense_output=True)
    assert r.success
    te = np.clip(t_eval, eps, None)
    return r.sol(te).T, s0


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
    # x converges to w: static error limited by the tolerances (rtol 1e-11)
    assert step.status == "ok" and not step.diverged
    assert np.all(np.abs(step.static_error_pct) < 1e-6)
    # classic reading: off by of order a percent (beta-rotated input axis); not < 0.1 %, not > 10 %
    assert np.all(np.abs(step.classic_error_pct) > 0.1) and np.all(np.abs(step.classic_error_pct) < 10.0)
    # the classic reading at t_end from the independent solution (Q = kappa beta, H = 1)
    sol, _ = scipy_step(orient, np.full(3, W0), step.t[-1:])
    xc = -10.0 * sol[-1, 0:3] / 1.0
    np.testing.assert_allclose(step.x_classic[-1], xc, rtol=1e-6)
    # and it is within the gyros' remaining transient (exp(-72/s * 0.1 s) < 1e-3 of w) of the steady state
    # that defines the classic static error
    ref = orient.input_axes @ np.full(3, W0)
    np.testing.assert_allclose(step.x_classic_steady, ref * (1 + step.classic_error_pct / 100), rtol=1e-12)
    assert np.max(np.abs(xc - step.x_classic_steady)) < 2e-3 * W0


def test_classic_error_of_gyro1_equals_its_steady_state():
    """Gyro 1 (N^1 = I) at steady state: kappa b = -H d2.w - B (d2.w)(d3.w), solved as a scalar root."""
    s = sim.simulate_step(T21, TH3, t_end=0.05)
    H, B, kappa, w = 1.0, 1e-3, 10.0, np.full(3, W0)

    def g(b):
        d2 = np.array([0, np.cos(b), np.sin(b)])
        d3 = np.array([0, -np.sin(b), np.cos(b)])
        return kappa * b + H * (d2 @ w) + B * (d2 @ w) * (d3 @ w)

    b = brentq(g, -0.5, 0.5, xtol=1e-16)
    err = (-kappa * b / H - w[1]) / w[1] * 100
    # the static error is the steady state's (Newton on (1)), so independent of t_end (gyro far from
    # settled at 0.05 s); both roots are converged to ~1e-15
    np.testing.assert_allclose(s.x_classic_steady[0], -kappa * b / H, rtol=1e-10)
    np.testing.assert_allclose(s.classic_error_pct[0], err, rtol=1e-8)
    assert -1.5 < err < -0.5  # about H |w| / kappa = 1 %: the input axis tilts by beta ~ 0.6 deg


# --------------------------------------------------------------------------------------------
# the transient obeys the linearized model


def test_decay_rate_matches_slowest_eigenvalue_of_F(orient, step):
    F = gb.linearized_F(orientation=orient)
    h = 1.0 / 1e-3  # H / A of the paper's gyro
    lam, V = np.linalg.eig(F)
    k = int(np.argmax(lam.real))
    rate = -lam[k].real * h
    L = np.linalg.inv(V)  # rows: left eigenvectors; the modal coordinate of the slow mode
    z = np.abs((step.x - step.omega) @ L[k])
    y = np.max(np.abs(step.x - step.omega), axis=1) / W0
    # end of the transient: the error between 1e-3 and 1e-7 of w (far above the 1e-11 tolerances)
    sel = (y < 1e-3) & (y > 1e-7)
    assert sel.sum() > 100
    slope = np.polyfit(step.t[sel], np.log(z[sel]), 1)[0]
    # 5 %: F is the linearization at beta = 0, x0 = 0; at the end of the transient beta ~ 0.01 rad
    # rotates the input axes (~1 %) and B x0 / H ~ 1e-4 perturbs it, and beta still moves slowly
    assert abs(-slope - rate) <= 0.05 * rate
    assert abs(step.eigenvalues[np.argmax(step.eigenvalues.real)].real + rate) <= 1e-9 * rate


# --------------------------------------------------------------------------------------------
# metrics on their documented definitions


def test_overshoot_and_settling_follow_their_definitions(step):
    w = step.omega[-1]
    sigma = (step.x.max(axis=0) - w) / w * 100
    np.testing.assert_allclose(step.overshoot_pct, sigma, rtol=1e-14)
    assert step.overshoot_mean_pct == pytest.approx(sigma.mean(), rel=1e-14)
    for band, ts in ((0.05, step.settling_time_s), (0.02, step.settling_time_2pct_s)):
        for j in range(3):
            out = np.abs(step.x[:, j] - w[j]) > band * w[j]
            k = np.nonzero(out)[0][-1]
            # the crossing lies in the last interval that starts outside the band
            assert step.t[k] <= ts[j] <= step.t[k + 1]
            assert not out[k + 1:].any()
    gmax = np.nanmax(step.gyro_settling_time_s)
    assert step.settling_ratio == pytest.approx(gmax / step.settling_time_s.max(), rel=1e-14)
    # the gyros' own transient is several times longer than that of x (paper: about 4 times)
    assert step.settling_ratio > 2.0


def test_last_exit_time_on_a_known_signal():
    t = np.linspace(0, 1, 20001)
    e = np.abs(np.exp(-5 * t) * np.cos(20 * t))
    band = 0.05
    ts = sim.last_exit_time(t, e, band)
    # the last root of e(t) = band before which e was outside, found on the exact function
    exact = brentq(lambda s: np.exp(-5 * s) * abs(np.cos(20 * s)) - band, ts - 1e-3, ts + 1e-3)
    # linear interpolation on a grid of 5e-5: error <= (dt^2/8) |e''| / |e'| ~ 1e-7
    assert ts == pytest.approx(exact, abs=1e-6)
    assert np.isnan(sim.last_exit_time(t, np.ones_like(t), band))  # outside at the end
    assert sim.last_exit_time(t, np.zeros_like(t), band) == 0.0


def test_step_down_mirrors_step_up(orient):
    up = sim.simulate(orient, None, W0, 0.1)
    down = sim.simulate(orient, None, -W0, 0.1)
    # sigma is defined relative to the direction of the step, so it is positive both ways; the model is
    # odd up to the beta rotation (beta ~ 0.01 rad) and the B term (B |w| / H ~ 1e-4): within 2 %
    assert np.all(down.overshoot_pct > 0)
    np.testing.assert_allclose(down.overshoot_pct, up.overshoot_pct, rtol=2e-2)
    np.testing.assert_allclose(down.settling_time_s, up.settling_time_s, rtol=2e-2)


# --------------------------------------------------------------------------------------------
# profiles


def test_sampled_constant_profile_reproduces_the_step(orient):
    t_end = 0.05
    ts = np.linspace(0.0, t_end, 11)
    s1 = sim.simulate(orient, None, W0, t_end, rtol=1e-11, atol=1e-13)
    s2 = sim.simulate(orient, None, (ts, np.full((11, 3), W0)), t_end, rtol=1e-11, atol=1e-13)
    assert not s2.profile.is_step and np.all(np.isnan(s2.overshoot_pct))
    # the same ODE (w' = 0 on every segment); only the integrators' step sequences differ
    np.testing.assert_allclose(s2.x, s1.x, atol=1e-9 * W0)
    np.testing.assert_allclose(s2.Q, s1.Q, atol=1e-9 * np.abs(s1.Q).max())


def test_ramp_and_sine_are_tracked_exactly(orient):
    for prof in (sim.ramp_profile(1.0), sim.sine_profile(0.1, 20.0, 0.3),
                 sim.step_profile(0.05) + sim.ramp_profile([0.5, 0, -0.5]) + sim.sine_profile([0.05, 0, 0.02], 50.0)):
        s = sim.simulate(orient, None, prof, 0.1, rtol=1e-11, atol=1e-13)
        assert s.status.startswith("ok"), s.status
        w_num, dw_num = prof.evaluate(s.t)
        np.testing.assert_allclose(s.omega, w_num, atol=1e-14)
        np.testing.assert_allclose(s.domega, dw_num, atol=1e-12)
        # x tracks w exactly once the transient from the jump has decayed (exact signals); the
        # classic reading lags (its error is not small); 1e-6 % is far above rtol 1e-11
        assert np.all(np.abs(s.static_error_pct) < 1e-6)
        assert np.max(np.abs(s.classic_error_pct)) > 1.0


def test_sine_matches_numpy_reference(orient):
    prof = sim.sine_profile([0.1, -0.05, 0.08], 30.0, [0.0, 1.0, -0.5])
    s = sim.simulate(orient, None, prof, 0.05, rtol=1e-11, atol=1e-13)
    blk = NumpyBlock(orient)
    s0 = np.concatenate([np.zeros(3), -orient.output_axes @ prof.jump, np.zeros(3)])
    r = solve_ivp(lambda t, y: blk.rhs(t, y, *(v[0] for v in prof.evaluate(t))), (0, 0.05), s0,
                  method="DOP853", rtol=1e-12, atol=1e-15, t_eval=s.t)
    # both at ~1e-11 relative tolerance: 1e-7 of the size of x
    assert np.max(np.abs(s.x - r.y[6:9].T)) < 1e-7 * np.abs(r.y[6:9]).max()


def test_profile_algebra_and_validation():
    p = sim.step_profile(1.0) + sim.ramp_profile(2.0) + sim.sine_profile(1.0, 1.0, np.pi / 2)
    np.testing.assert_allclose(p.jump, [2.0, 2.0, 2.0], atol=1e-15)
    w, dw = p.evaluate([0.25])
    np.testing.assert_allclose(w[0], 1 + 0.5 + np.sin(np.pi / 2 + np.pi / 2), atol=1e-15)
    np.testing.assert_allclose(dw[0], 2 + 2 * np.pi * np.cos(np.pi), atol=1e-14)
    assert not p.is_step and sim.step_profile().is_step
    with pytest.raises(gb.InvalidParameterError, match="amplitude"):
        sim.step_profile(np.nan)
    with pytest.raises(gb.InvalidParameterError, match="frequency_hz"):
        sim.sine_profile(1.0, 0.0)
    with pytest.raises(gb.InvalidParameterError, match="strictly increasing"):
        sim.sampled_profile([0.0, 0.2, 0.1], np.zeros((3, 3)))
    with pytest.raises(gb.InvalidParameterError, match="start at 0"):
        sim.sampled_profile([0.1, 0.2], np.zeros((2, 3)))
    with pytest.raises(gb.ShapeError, match=r"\(2, 3\)"):
        sim.sampled_profile([0.0, 0.2], np.zeros((2, 2)))
    with pytest.raises(gb.InvalidParameterError, match="finite"):
        sim.sampled_profile([0.0, 0.2], [[0, 0, 0], [0, np.inf, 0]])


# --------------------------------------------------------------------------------------------
# onboard model separate from the true gyros


def test_onboard_parameter_mismatch_biases_x(orient):
    # the onboard computer believes H = 1.001: at steady state H' d2.x = H d2.w, so x = w H / H'
    wrong = gb.GyroParams(H=1.001)
    s = sim.simulate(orient, None, W0, 0.1, onboard_params=wrong)
    pred = (1.0 / 1.001 - 1.0) * 100
    # B' (d2.x)(d3.x) vs B (d2.w)(d3.w): a relative 1e-4 * 1e-3 correction, well below 1e-3 of pred
    np.testing.assert_allclose(s.static_error_pct, pred, rtol=1e-3)
    # the classic reading uses the onboard scale factor
    np.testing.assert_allclose(s.x_classic, -s.Q / 1.001, rtol=1e-15)


def test_onboard_orientation_and_x0(orient):
    # a mounting the computer does not know: gyro 3 off by 0.1 deg about its first angle
    th3 = np.array(orient.theta3_deg) + [0.1, 0, 0]
    ob = orient.with_gyro3(th3)
    s = sim.simulate(orient, None, W0, 0.1, onboard_orientation=ob, x0=[0.05, 0.0, -0.05])
    assert s.onboard_orientation == ob and s.orientation == orient
    np.testing.assert_allclose(s.x[0], [0.05, 0.0, -0.05])
    # a misalignment of 0.1 deg = 1.7e-3 rad gives a static error of that order, not 1e-10
    assert 1e-3 < np.max(np.abs(s.static_error_pct)) < 1.0


# --------------------------------------------------------------------------------------------
# bad input


def test_unstable_orientation_is_simulated_and_flagged():
    # the paper's printed N^3 at 140 deg taken literally is unstable (notes item 4)
    o = gb.BlockOrientation.paper(140.0, paper_data.EXAMPLE_THETA3_DEG)
    assert np.max(np.linalg.eigvals(gb.linearized_F(orientation=o)).real) > 0
    s = sim.simulate(o, None, W0, 0.05)
    assert s.diverged and not s.stable and s.status.startswith("diverged")
    for v in (s.overshoot_pct, s.settling_time_s, s.settling_time_2pct_s, s.static_error_pct):
        assert np.all(np.isnan(v))
    assert np.isnan(s.overshoot_mean_pct) and np.isnan(s.settling_ratio)
    # the trajectory is kept up to where it was integrated and it does grow
    k = np.isfinite(s.x[:, 0])
    assert k[:10].all() and np.nanmax(np.abs(s.x)) > 100 * W0
    # the gyros do not depend on the onboard algorithm: their metrics stay real numbers
    assert np.all(np.isfinite(s.classic_error_pct))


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


def test_result_is_frozen(step):
    with pytest.raises(AttributeError):
        step.x = None  # type: ignore[misc]
    with pytest.raises(ValueError):
        step.x[0, 0] = 1.0


# --------------------------------------------------------------------------------------------
# simulate_step and the sweep of Fig. 2


def test_simulate_step_uses_the_design_when_theta3_is_not_given():
    d = closed_form_design(T21)
    s1 = sim.simulate_step(T21, design=closed_form_design)
    s2 = sim.simulate_step(theta21_deg=T21, theta3_deg=d.theta3_deg)
    np.testing.assert_array_equal(s1.x, s2.x)
    np.testing.assert_allclose(s1.omega[-1], W0)
    with pytest.raises(gb.InvalidParameterError, match="no design"):
        sim.simulate_step(120.0, design=closed_form_design)


def test_all_closed_form_branches_share_F_and_nearly_the_overshoot():
    # the branches realize the same closed loop F, so x's transients differ only by the
    # nonlinear terms (beta rotation, B term): overshoots within 1 % relative
    r = gb.paper_route(T21, "physical")
    sig = [sim.simulate_step(T21, b.theta3_deg).overshoot_pct for b in r.admissible_branches]
    assert len(sig) == 4
    for s in sig[1:]:
        np.testing.assert_allclose(s, sig[0], rtol=1e-2)


def test_overshoot_sweep_with_given_design():
    df = sim.overshoot_sweep([0.0, 20.0, 40.0, 120.0], design=closed_form_design)
    assert list(df["success"]) == [False, True, True, False]
    assert df.loc[[0, 3], "sigma_mean_pct"].isna().all()
    row = df.iloc[2]
    s = sim.simulate_step(40.0, design=closed_form_design, rtol=1e-8, atol=1e-11)
    for j in range(3):
        assert row[f"sigma_{j + 1}_pct"] == pytest.approx(s.overshoot_pct[j], rel=1e-12)
        assert row[f"theta3_{j + 1}_deg"] == pytest.approx(closed_form_design(40.0).theta3_deg[j], rel=1e-12)
    assert row["J"] == pytest.approx(gb.paper_route(40.0).J_lqr, rel=1e-12)
    # overshoot falls as theta21 moves away from the uncontrollable 0 deg (slow eigenvalue -> 0)
    assert df.loc[1, "sigma_mean_pct"] > df.loc[2, "sigma_mean_pct"]
    assert df.attrs["wall_time_s"] > 0


def test_overshoot_sweep_accepts_any_design_callable():
    class D:
        def __init__(self, t):
            self.theta3_deg = np.array(TH3)
            self.success = t > 30

    calls = []

    def design(theta21_deg):
        calls.append(theta21_deg)
        return D(theta21_deg)

    df = sim.overshoot_sweep([10.0, 40.0], design=design, t_end=0.05)
    assert calls == [10.0, 40.0]
    assert list(df["success"]) == [False, True]
    assert np.isfinite(df.loc[1, "sigma_1_pct"]) and df.loc[1, "t_end_s"] == 0.05


def test_auto_t_end_covers_the_slow_designs():
    o = gb.BlockOrientation.paper(3.0, closed_form_design(3.0).theta3_deg)
    rate = -np.max(np.linalg.eigvals(gb.linearized_F_t(o)).real)
    assert sim.auto_t_end(o) == pytest.approx(12.0 / rate)
    s = sim.simulate(o, None, W0, sim.auto_t_end(o), rtol=1e-8, atol=1e-11)
    assert np.all(np.isfinite(s.settling_time_2pct_s))


def test_claims_table(step):
    tab = claims_table(step)
    assert list(tab.columns) == ["claim", "paper", "project", "reason"]
    assert len(tab) == 4
    assert "3.3" in tab.loc[3, "paper"] and f"{step.classic_error_pct[0]:.3g}" in tab.loc[3, "project"]
