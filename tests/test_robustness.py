"""Tests of gyroblock.robust: reproduction of the exact simulation, first-order theory, executors."""

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd
import pytest

import gyroblock as gb
from gyroblock.errors import InvalidParameterError
from gyroblock.orientation import BlockOrientation

from gyroblock import robustness as robust
from gyroblock.estimation import SensorNoise, sampled_onboard
from gyroblock.model import param_vector, theta_rad
from gyroblock.robustness import (
    ARCMIN,
    PARAM_NAMES,
    monte_carlo,
    noise_amplification,
    pareto_front,
    robust_design,
    static_error_sensitivity,
)
from gyroblock.robustness.sensitivity import steady_gyros

T21 = 40.0


@pytest.fixture(scope="module")
def th3():
    return gb.design(T21).theta3_deg


@pytest.fixture(scope="module")
def orient(th3):
    return BlockOrientation.paper(T21, th3)


def _metric_cols():
    return ["sigma_1_pct", "sigma_2_pct", "sigma_3_pct", "settling_time_s_1", "settling_time_s_2", "settling_time_s_3"]


def test_zero_spreads_equal_simulate_step_row_for_row(th3):
    mc = monte_carlo(T21, th3, runs=2)
    ref = gb.simulate_step(T21, th3).metrics()
    assert len(mc) == 2 and list(mc["run"]) == [0, 1]
    for _, row in mc.iterrows():
        for k, v in ref.items():
            if isinstance(v, float) and np.isnan(v):
                assert np.isnan(row[k]), k
            else:
                assert row[k] == v, k  # exactly: the same simulate call
    # the drawn errors are recorded (and are zero here)
    assert np.all(mc.filter(like="mis_").to_numpy() == 0.0)
    assert np.all(mc.filter(regex=r"^d(H|A|B|c|kappa)_").to_numpy() == 0.0)


def test_high_rate_reproduces_the_exact_metrics(th3):
    # the oracle start: the continuous experiment it must reproduce starts at 0+ with the gyros' state
    # (the realistic computer, running before the step, sees the jump of beta' in its differences)
    ref = gb.simulate_step(T21, th3)
    mc = monte_carlo(T21, th3, gb.ErrorBudget(rate_hz=1e5), runs=1, method="trapezoidal", start="oracle")
    r = mc.iloc[0]
    assert r["status"] == "ok"
    # trapezoidal integration, first-order differences: measured 0.12 % relative on the overshoot
    # and 0.15 % on the settling times at 100 kHz (O(h) from the h/2 delay of the differences)
    np.testing.assert_allclose([r[f"sigma_{j}_pct"] for j in (1, 2, 3)], ref.overshoot_pct, rtol=5e-3)
    np.testing.assert_allclose([r[f"settling_time_s_{j}"] for j in (1, 2, 3)], ref.settling_time_s, rtol=5e-3)
    # static error limited by the differentiation delay on the gyros' slow tail: O(h), ~6e-5 % here
    assert np.max(np.abs([r[f"static_error_pct_{j}"] for j in (1, 2, 3)])) < 1e-3
    # a low rate does not reproduce them: the test can fail
    lo = monte_carlo(T21, th3, gb.ErrorBudget(rate_hz=1000.0), runs=1, method="trapezoidal", start="oracle").iloc[0]
    assert abs(lo["settling_time_s_1"] / ref.settling_time_s[0] - 1) > 0.2


def test_a_sampled_row_describes_the_discrete_estimate(th3):
    """Every metric of x in a sampled row is the discrete algorithm's: its peak, its settling, its outcome."""
    noise = SensorNoise(beta_rad=1e-6, Q=1e-6)
    cont = monte_carlo(T21, th3, runs=1)
    mc = monte_carlo(T21, th3, gb.ErrorBudget(misalignment_arcmin=2.0, noise=noise, rate_hz=2000.0), runs=4, seed=5)
    assert list(mc.columns) == list(cont.columns)  # one schema for both modes
    for _, r in mc.iterrows():
        peak = np.array([r[f"peak_deviation_pct_{j}"] for j in (1, 2, 3)])
        sigma = np.array([r[f"sigma_{j}_pct"] for j in (1, 2, 3)])
        np.testing.assert_array_equal(sigma, np.maximum(peak, 0.0))  # the overshoot is the clipped peak
        settled = np.all(np.isfinite([r[f"settling_time_s_{j}"] for j in (1, 2, 3)]))
        assert r["outcome"] == ("converged" if settled else "not_settled") and not r["diverged"]
        assert r["stable"] == cont["stable"].iloc[0]  # F of the nominal block, which the computer integrates
        assert r["slowest_decay_rate_1_s"] == cont["slowest_decay_rate_1_s"].iloc[0]
    # the sampled peak is not the continuous one: noise and sampling move it
    assert not np.allclose(mc["peak_deviation_pct_1"], cont["peak_deviation_pct_1"].iloc[0], rtol=1e-6)
    # a diverging discrete algorithm says so in outcome, status and metrics
    bad = monte_carlo(T21, th3, gb.ErrorBudget(rate_hz=1000.0), runs=1, method="forward_euler").iloc[0]
    assert bad["outcome"] == "diverged" and np.isnan(bad["peak_deviation_pct_1"])


def test_backward_euler_converges_at_first_order(th3):
    ref = gb.simulate_step(T21, th3).overshoot_pct
    e = []
    for rate in (1e4, 4e4):  # against the continuous experiment: its start (oracle), as above
        r = monte_carlo(T21, th3, gb.ErrorBudget(rate_hz=rate), runs=1, start="oracle").iloc[0]
        e.append(np.max(np.abs(np.array([r[f"sigma_{j}_pct"] for j in (1, 2, 3)]) - ref)))
    # error ratio ~ 4 for a first-order method when h is divided by 4 (measured 3.9)
    assert 2.5 < e[0] / e[1] < 6


def test_explicit_euler_is_unstable_at_1khz_and_stable_when_fast(th3):
    bad = monte_carlo(T21, th3, gb.ErrorBudget(rate_hz=1000.0), runs=1, method="forward_euler").iloc[0]
    assert bad["diverged"] and bad["status"].startswith("diverged")
    assert np.isnan(bad["sigma_1_pct"])
    # |1 + h lambda| < 1 for every eigenvalue of (H/A) F needs h < 2 |Re l| / |l|^2 ~ 0.94 ms for
    # the complex pair -469 +- 883j 1/s: fine at 4 kHz
    ev = gb.simulate_step(T21, th3).eigenvalues
    assert np.all(np.abs(1 + ev / 4000.0) < 1) and np.any(np.abs(1 + ev / 1000.0) > 1)
    good = monte_carlo(T21, th3, gb.ErrorBudget(rate_hz=4000.0), runs=1, method="forward_euler").iloc[0]
    assert not good["diverged"]
    be = monte_carlo(T21, th3, gb.ErrorBudget(rate_hz=1000.0), runs=1).iloc[0]  # implicit: stable at any rate
    assert not be["diverged"]


def test_static_error_follows_first_order_theory(orient, th3):
    S = static_error_sensitivity(orient)
    for arcmin in (1.0,):
        mc = monte_carlo(T21, th3, gb.ErrorBudget(misalignment_arcmin=arcmin), runs=6, seed=3)
        d = mc[[f"mis_{i}_{a}_arcmin" for i in (1, 2, 3) for a in ("out", "in", "spin")]].to_numpy() * ARCMIN
        act = mc[[f"static_error_pct_{j}" for j in (1, 2, 3)]].to_numpy()
        pred = d @ S.misalignment.T
        # second-order remainder ~ delta ~ 3e-4 rad relative: measured 2e-4 at 0.5 arcmin
        assert np.max(np.abs(act - pred)) <= 2e-3 * np.max(np.abs(act)) + 1e-12
    # common random numbers: the errors scale linearly with the spread, and so does the static error
    a = monte_carlo(T21, th3, gb.ErrorBudget(misalignment_arcmin=0.5), runs=3, seed=1)
    b = monte_carlo(T21, th3, gb.ErrorBudget(misalignment_arcmin=1.0), runs=3, seed=1)
    np.testing.assert_allclose(b.filter(like="mis_").to_numpy(), 2 * a.filter(like="mis_").to_numpy(), rtol=1e-12)
    ea = a[[f"static_error_pct_{j}" for j in (1, 2, 3)]].to_numpy()
    eb = b[[f"static_error_pct_{j}" for j in (1, 2, 3)]].to_numpy()
    np.testing.assert_allclose(eb, 2 * ea, rtol=2e-3)
    # the slope is not zero: misalignment does cost static error
    assert np.max(np.abs(ea)) > 1e-3


def test_parameter_sensitivity_H_dominates(orient, th3):
    S = static_error_sensitivity(orient)
    mc = monte_carlo(T21, th3, gb.ErrorBudget(param_spread=1e-3), runs=4, seed=2)
    d = mc[[f"d{n}_{i}" for i in (1, 2, 3) for n in PARAM_NAMES]].to_numpy()
    act = mc[[f"static_error_pct_{j}" for j in (1, 2, 3)]].to_numpy()
    # d = exp(s z) - 1 is first order in s; remainder measured 2.4e-3 relative
    assert np.max(np.abs(d @ S.params.T - act)) <= 1e-2 * np.max(np.abs(act))
    # A, c and kappa do not enter the steady state of (2) (beta' = beta'' = 0, Q measured)
    cols = np.array([[k for k in range(15) if PARAM_NAMES[k % 5] == n] for n in ("A", "c", "kappa")]).ravel()
    assert np.max(np.abs(S.params[:, cols])) < 1e-9
    assert np.max(np.abs(S.params[:, [0, 5, 10]])) > 10  # H: ~1 % static error per 1 % of H


def test_serial_and_process_pool_identical(th3):
    budget = gb.ErrorBudget(misalignment_arcmin=2.0, param_spread=0.01, noise={"beta_rad": 1e-6, "Q": 1e-6}, rate_hz=2000.0)
    serial = monte_carlo(T21, th3, budget, runs=5, seed=7)
    with ProcessPoolExecutor(2) as ex:
        pooled = monte_carlo(T21, th3, budget, runs=5, options=gb.RunOptions(executor=ex, chunk_size=2, seed=7))
    cols = [c for c in serial.columns if c != "wall_time_s"]
    pd.testing.assert_frame_equal(serial[cols], pooled[cols])
    # another seed gives other numbers
    other = monte_carlo(T21, th3, budget, runs=5, seed=8)
    assert not np.allclose(other["static_error_pct_1"], serial["static_error_pct_1"])


def test_noise_amplification_definitions(orient, th3):
    nz = SensorNoise(beta_rad=1e-6, Q=1e-6)
    na = noise_amplification(orient, 2000.0, nz, n_samples=4000)
    # classic reading: Q noise / H over sigma_in = sqrt((kappa s_b/H)^2 + (s_Q/H)^2) = 1/sqrt(101)
    assert abs(na["classic_noise_amplification"] - 1 / np.sqrt(101)) < 0.05 / np.sqrt(101)
    # x contains -M^{-1} beta' with beta' noise ~ sqrt(2) s/h: the onboard estimate is far noisier
    assert na["noise_amplification"] > 50
    hi = noise_amplification(orient, 8000.0, nz, n_samples=4000)
    assert hi["noise_amplification"] > 2 * na["noise_amplification"]  # faster sampling, more noise
    # Q noise alone is not amplified by differentiation: a gain of order 1
    q = noise_amplification(orient, 2000.0, SensorNoise(Q=1e-6), n_samples=4000)
    assert q["noise_amplification"] < 5
    # Monte Carlo rows carry the same definition (steady window of a transient run)
    mc = monte_carlo(T21, th3, gb.ErrorBudget(noise=nz, rate_hz=2000.0), runs=2)
    np.testing.assert_allclose(mc["noise_amplification"], na["noise_amplification"], rtol=0.25)
    np.testing.assert_allclose(mc["classic_noise_amplification"], 1 / np.sqrt(101), rtol=0.25)


def test_quantization_of_a_constant_is_a_bias_not_noise(orient):
    # without noise, a quantized constant is constant: no noise at all (the q^2/12 of sigma_in is
    # the white-noise model of quantization, valid only for signals that move across the steps)
    na = noise_amplification(orient, 2000.0, SensorNoise(beta_quant_rad=1e-6), n_samples=2000)
    assert na["noise_rms_rad_s"] < 1e-12 and na["sigma_in_rad_s"] > 0
    dith = noise_amplification(orient, 2000.0, SensorNoise(beta_rad=1e-6, beta_quant_rad=1e-6), n_samples=2000)
    plain = noise_amplification(orient, 2000.0, SensorNoise(beta_rad=1e-6), n_samples=2000)
    assert dith["noise_rms_rad_s"] > plain["noise_rms_rad_s"]  # quantizing a noisy signal adds noise


def test_sampled_onboard_tracks_exact_constant_signals(orient):
    s = gb.simulate_step(T21, orient.theta3_deg)
    zs = steady_gyros(theta_rad(orient), param_vector(None)[0], np.full(3, 0.10472))
    b = np.tile(zs[[0, 2, 4]], (200, 1))  # 0.1 s: the transient from x = 0 decays as exp(-469 t)
    x, res = sampled_onboard(orient, None, 2000.0, b, 10.0 * b, x0=np.zeros(3), dbeta0=np.zeros(3))
    assert res < 1e-12
    np.testing.assert_allclose(x[-1], s.omega[-1], rtol=1e-9)  # the fixed point of the scheme is w


def test_robust_design_improves_its_objective():
    r = robust_design(40.0, misalignment_arcmin=60.0, n_scenarios=8)
    assert r.success
    # in sample it can only improve (the nominal design is a feasible start); out of sample it is
    # about the same: J moves by O(delta^2) ~ 0.1 % at 1 deg
    assert r.EJ_robust_design <= r.EJ_nominal_design + 1e-9
    assert r.J_robust_design >= r.J_nominal_design - 1e-9  # nominal J-optimum is optimal nominally
    assert abs(r.EJ_test_robust / r.EJ_test_nominal - 1) < 0.01
    p = robust_design(40.0, misalignment_arcmin=60.0, n_scenarios=1, penalty=1.0)
    assert p.M_inv_fro_robust < p.M_inv_fro_nominal and p.J_robust_design > p.J_nominal_design


def test_pareto_front_trades_J_for_noise():
    pf = pareto_front((0.2, 0.4), rate_hz=2000.0)  # the penalty kind: test_robust_design_improves_its_objective
    ok = pf[pf["success"]]
    assert len(ok) >= 2 and pf["pareto"].any()
    sv = ok[ok["kind"] == "min_singular_value"].sort_values("value")
    # a tighter conditioning bound costs J and buys less noise
    assert sv["J"].is_monotonic_increasing and sv["noise_amplification"].is_monotonic_decreasing


def test_candidates_and_summary(orient):
    cs = robust.candidates(include_joint=False)
    assert [c.name for c in cs] == ["paper", "J-optimal", "free6"]
    for c in cs:
        assert np.all(np.linalg.eigvals(gb.linearized_F(orientation=c.orientation)).real < 0)
    mc = robust.compare_candidates(cs, gb.ErrorBudget(misalignment_arcmin=2.0, param_spread=0.01, noise=SensorNoise(1e-6, 1e-6),
                                                   rate_hz=2000.0), runs=2)
    s = robust.summarize(mc)
    assert list(s["candidate"]) == ["paper", "J-optimal", "free6"]
    t = robust.recommendation_table(s)
    assert list(t["rank"]) == [1, 2, 3]
    # "RECOMMENDED" only for a candidate better than the classic reading; with the unfiltered (2) under
    # this noise every candidate is worse, and the first row says so
    better = t["error_budget_p95_pct"] < t["classic_err_p95_pct"]
    assert list(t["better_than_classic"]) == list(better)
    head = t["verdict"].iloc[0]
    assert head.startswith("RECOMMENDED") == bool(better.iloc[0])
    assert not better.iloc[0] and head.startswith("BEST OF THE CANDIDATES, WORSE THAN THE CLASSIC READING")
    quiet = robust.recommendation_table(s.assign(error_budget_p95_pct=s["classic_err_p95_pct"] / 2))
    assert quiet["verdict"].iloc[0].startswith("RECOMMENDED")


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(runs=0), "runs must be an integer >= 1"),
        (dict(runs=2.5), "runs must be an integer >= 1"),
        (dict(budget={"rate_hz": 2000.0}), "budget must be a gyroblock.ErrorBudget"),
        (dict(method="rk4"), "method must be one of"),
        (dict(executor="threads"), "executor must be"),
        (dict(seed=-1), "seed must be an integer >= 0"),
        (dict(options=gb.RunOptions(), seed=3), "give seed in options=RunOptions"),
        (dict(options={"seed": 3}), "options must be a gyroblock.RunOptions"),
        (dict(budget=gb.ErrorBudget(rate_hz=10.0)), "rate_hz \\* t_end must be >= 10"),
        # the loose budget and run arguments are refused by name, saying where their meaning went
        (dict(misalignment_arcmin=1.0), "no longer takes misalignment_arcmin: the error budget is one argument"),
        (dict(rate_hz=2000.0, noise={"beta_rad": 1e-6}), "no longer takes noise, rate_hz: .*budget=gb.ErrorBudget"),
        (dict(n_workers=2), "no longer takes n_workers: the run settings are one argument: options=gb.RunOptions"),
    ],
)
def test_bad_input(th3, kw, match):
    args = dict(theta21_deg=T21, theta3_deg=th3, runs=1)
    args.update(kw)
    with pytest.raises(InvalidParameterError, match=match):
        monte_carlo(**args)


def test_bad_input_other_functions(orient):
    with pytest.raises(InvalidParameterError, match="rate_hz must be > 0"):
        noise_amplification(orient, -1.0)
    with pytest.raises(InvalidParameterError, match="misalignment_arcmin must be > 0"):
        robust_design(40.0, misalignment_arcmin=0.0)
    with pytest.raises(InvalidParameterError, match="min_singular_values must be in"):
        pareto_front((1.5,))
    with pytest.raises(InvalidParameterError, match="theta21_deg and theta3_deg are required"):
        monte_carlo(runs=1)
    with pytest.raises(TypeError, match=r"monte_carlo\(\) got an unexpected keyword argument 'bogus'"):
        monte_carlo(40.0, orient.theta3_deg, runs=1, bogus=1.0)


def test_steady_static_errors_are_the_simulated_static_errors_run_by_run():
    """The same draws as monte_carlo; the Newton steady state is where the simulated x goes.

    t_end = 1 s: with a parameter spread the block has a slow mode (at 0.1 s x is still 1e-3
    percentage points away); at 1 s the two agree to the simulation's tolerance.
    """
    from gyroblock.robustness import steady_static_errors

    o = gb.design(40.0).orientation
    st = steady_static_errors(o, 3, misalignment_arcmin=2.0, param_spread=0.01, seed=5)
    mc = monte_carlo(orientation=o, budget=gb.ErrorBudget(misalignment_arcmin=2.0, param_spread=0.01), runs=3, seed=5, t_end=1.0)
    for j in (1, 2, 3):
        np.testing.assert_allclose(st[f"static_error_pct_{j}"], mc[f"static_error_pct_{j}"], rtol=0, atol=2e-6)
    assert st.newton_residual.max() < 1e-8
    # and their spread follows the first-order theory for small errors (a 0.1 arcmin spread: the
    # quadratic terms are 1e-3 of the linear ones); 400 draws: the sample std is within 3 x 3.5 %
    small = steady_static_errors(o, 400, misalignment_arcmin=0.1, seed=1)
    std = small[[f"static_error_pct_{j}" for j in (1, 2, 3)]].std(ddof=1).to_numpy()
    np.testing.assert_allclose(std, static_error_sensitivity(o).std_pct(misalignment_arcmin=0.1), rtol=0.11)


# --------------------------------------------------------------------------------------------
# runs that cannot be computed, and blocks that cannot be estimated


def test_a_singular_input_axis_matrix_is_refused_once_by_name():
    # the issue: gyro 3's input axis parallel to gyro 1's; monte_carlo raised numpy's LinAlgError
    # and lost every run while simulate_step reports the single simulation as diverged
    assert gb.simulate_step(40.0, (0.0, 90.0, 0.0), n_points=101).outcome == "diverged"
    with pytest.raises(gb.SingularOrientationError, match="input-axis matrix N_in is singular"):
        monte_carlo(40.0, (0.0, 90.0, 0.0), runs=40)
    with pytest.raises(gb.SingularOrientationError, match="input-axis matrix N_in is singular"):
        gb.compare_estimators(40.0, (0.0, 90.0, 0.0), runs=2)


@pytest.mark.parametrize("rate_hz", [None, 4000.0])
def test_a_run_that_cannot_be_computed_is_a_row_with_a_status(th3, monkeypatch, rate_hz):
    kw = dict(budget=gb.ErrorBudget(misalignment_arcmin=1.0, rate_hz=rate_hz), runs=3, seed=3)
    good = monte_carlo(T21, th3, **kw)
    real = robust.trials.classic_body_error

    calls = []

    def fails_on_run_1(sim, o_nom):  # serially, run i makes the (i + 1)-th call
        calls.append(1)
        if len(calls) == 2:
            raise np.linalg.LinAlgError("Singular matrix")
        return real(sim, o_nom)

    monkeypatch.setattr(robust.trials, "classic_body_error", fails_on_run_1)
    mc = monte_carlo(T21, th3, **kw)
    assert list(mc["run"]) == [0, 1, 2]
    cols = [c for c in mc.columns if c != "wall_time_s"]
    pd.testing.assert_frame_equal(mc.loc[[0, 2], cols], good.loc[[0, 2], cols])  # the others unaffected
    bad = mc.loc[1]
    assert bad["outcome"] == "failed" and bad["diverged"] and bad["status"] == "failed: LinAlgError: Singular matrix"
    assert np.isnan(bad[[f"static_error_pct_{j}" for j in (1, 2, 3)]].to_numpy(float)).all()
    drawn = [c for c in mc.columns if c.startswith(("mis_", "dH_"))]
    np.testing.assert_array_equal(bad[drawn].to_numpy(float), good.loc[1, drawn].to_numpy(float))
    assert bad["mode"] == good.loc[1, "mode"] and bad["stable"] == good.loc[1, "stable"]
