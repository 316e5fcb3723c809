"""Tests of gyroblock.compare_estimators and the reading of its table (trade-off, goals, recommendation)."""

import pickle
import threading
from concurrent.futures import Executor, Future

import numpy as np
import pandas as pd
import pytest

import gyroblock as gb
from gyroblock.errors import InvalidParameterError
from gyroblock.robustness import estimator_comparison as ec
from gyroblock.simulation.metrics import max_defined, max_or_nan

T21 = 40.0


class PicklingExecutor(Executor):
    """Runs every task in this process after a pickle round trip, the chunks in reverse order: what a
    process pool needs (picklable work) and what it may do (any order), without its start-up cost."""

    def __init__(self):
        self.tasks = []

    def submit(self, fn, *args):
        f = Future()
        self.tasks.append((f, pickle.loads(pickle.dumps((fn, args)))))
        return f

    def run_all(self):
        for f, (fn, args) in reversed(self.tasks):
            f.set_result(fn(*args))

    def shutdown(self, wait=True, **kw):
        pass


def test_columns_and_noise_of_the_reference_table(estimator_table):
    t = estimator_table
    assert list(t.columns) == list(ec.COLUMNS)
    assert list(t["label"]) == ["classic", "classic-static", "compensated", "compensated+filter 50 Hz",
                                "kalman q=1e-06", "kalman-regulated q=1e-07"]
    assert (t["status"] == "ok").all() and (t["runs"] == 3).all()
    by = t.set_index("estimator")
    # the unfiltered algorithm (2) carries the differenced beta noise; the filter and the Kalman filter do not
    assert by.loc["compensated", "noise_rms_rad_s"] > 30 * by.loc["compensated+filter", "noise_rms_rad_s"]
    assert by.loc["compensated", "total_error_p95_pct"] > by.loc["classic", "total_error_p95_pct"]
    # Monte Carlo noise against the Lyapunov prediction: 3 runs x 50 steady samples per axis, correlated:
    # a factor 1.5 either way is far outside the sample's error only if the model were wrong by that
    r = by["noise_rms_rad_s"] / by["noise_rms_lyapunov_rad_s"]
    assert ((r > 0.67) & (r < 1.5)).all(), r
    # the classic reading's error is its ~1 % steady nonlinearity; the others share the budget's static floor
    assert 0.8 < by.loc["classic", "bias_p95_pct"] < 1.6
    assert by.loc["kalman", "bias_p95_pct"] < 0.5
    # the filter that measures Q (ten times finer than beta under kappa = 10) is quieter at the slower q
    assert by.loc["kalman-regulated", "noise_rms_rad_s"] < 0.5 * by.loc["kalman", "noise_rms_rad_s"]


def test_exact_budget_gives_the_exact_simulation_numbers(j_optimal_40):
    th3 = j_optimal_40.theta3_deg
    t = gb.compare_estimators(T21, th3, gb.ErrorBudget.exact(), estimators=["classic", "compensated"], runs=2)
    sim = gb.simulate_step(T21, th3)
    w = np.asarray(sim.omega)
    steady = sim.t >= 0.75 * sim.t[-1]
    by = t.set_index("estimator")
    assert by.loc["compensated", "bias_p95_pct"] < 1e-10  # the exact x: CVODES' ~1e-13 %
    xb = np.linalg.solve(j_optimal_40.orientation.input_axes, -np.asarray(sim.Q).T).T  # classic, H = 1
    ref = np.max(np.abs(np.mean(xb[steady] - w[steady], axis=0)) / np.abs(w[-1]) * 100)
    assert by.loc["classic", "bias_p95_pct"] == pytest.approx(ref, rel=1e-9)
    # the same settling metrics as the simulation's (simulation.metrics on the same output grid; the
    # simulation may locate its band exits on the integrator's own steps: 0.1 % allowed)
    assert by.loc["compensated", "settling_time_s"] == pytest.approx(max_or_nan(sim.settling_time_s), rel=1e-3)
    assert by.loc["compensated", "gyro_settling_time_s"] == pytest.approx(max_defined(sim.gyro_settling_time_s),
                                                                          rel=1e-3)
    assert by.loc["compensated", "noise_rms_rad_s"] == 0.0


def test_seeded_and_executor_invariant(j_optimal_40, reference_budget):
    kw = dict(theta21_deg=T21, theta3_deg=j_optimal_40.theta3_deg, budget=reference_budget,
              estimators=["classic", "compensated", gb.estimation.Kalman(q=1e-4)], runs=2)
    serial = gb.compare_estimators(**kw, seed=5)
    ex = PicklingExecutor()

    def later():
        while len(ex.tasks) < 2:
            threading.Event().wait(0.01)
        ex.run_all()

    th = threading.Thread(target=later)
    th.start()
    pooled = gb.compare_estimators(**kw, options=gb.RunOptions(executor=ex, chunk_size=1, seed=5))
    th.join()
    pd.testing.assert_frame_equal(serial, pooled)
    other = gb.compare_estimators(**kw, seed=6)
    assert not np.allclose(other["bias_p95_pct"], serial["bias_p95_pct"])


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(budget="reference"), "budget must be a gyroblock.ErrorBudget"),
        (dict(budget=gb.ErrorBudget.exact(), estimators=["kalman"]), "needs budget.rate_hz"),
        (dict(estimators=["wiener"]), "estimator must be one of"),
        (dict(tunings={"kalman": []}), "at least one tuning"),
        (dict(tunings={"kalman": [-1.0]}), "q must be > 0"),
        (dict(runs=0), "runs must be an integer >= 1"),
        (dict(t_end=1e-3), "must be >= 10 samples"),
        (dict(executor="threads"), "executor must be"),
        (dict(rate_hz=2000.0), "no longer takes rate_hz"),
        (dict(chunk_size=2), "no longer takes chunk_size"),
    ],
)
def test_bad_input_is_named(j_optimal_40, kw, match):
    args = dict(theta21_deg=T21, theta3_deg=j_optimal_40.theta3_deg, runs=1, estimators=["classic"])
    args.update(kw)
    with pytest.raises(InvalidParameterError, match=match):
        gb.compare_estimators(**args)


def _table(rows):
    cols = ["estimator", "tuning", "label", "total_error_p95_pct", "settling_time_s", "gyro_settling_time_s",
            "bias_p95_pct", "noise_rms_rad_s"]
    return pd.DataFrame([dict(zip(cols, r)) for r in rows])


def test_goals_tradeoff_and_recommendation_read_the_table():
    t = _table([
        ("classic", np.nan, "classic", 1.0, 0.030, 0.035, 1.0, 0.0),
        ("kalman", 1e-8, "k slow", 0.08, 0.030, 0.035, 0.05, 1e-6),  # accurate and no slower than the gyros
        ("kalman", 1e-4, "k fast", 0.50, 0.010, 0.035, 0.05, 1e-4),  # 3.5x faster, below classic
        ("compensated", np.nan, "c", 5.00, 0.005, 0.035, 0.05, 1e-3),  # fastest but worse than classic
        ("kalman", 1e-12, "k stuck", 0.01, np.nan, 0.035, 0.01, 1e-7),  # never settles
    ])
    g = ec.goals(t)
    assert g["accurate"]["met"] and g["accurate"]["best"] == "k slow"
    assert g["fast"]["met"] and g["fast"]["best"] == "k fast"
    r = ec.recommend(t)
    assert r["label"] == "k slow" and r["error_ratio_to_classic"] == pytest.approx(0.08)
    f = ec.tradeoff(t)
    assert dict(zip(f["label"], f["frontier"])) == {"classic": False, "k slow": True, "k fast": True, "c": True,
                                                    "k stuck": False}
    # goals that are not met say so, naming the closest row
    t2 = _table([
        ("classic", np.nan, "classic", 1.0, 0.030, 0.035, 1.0, 0.0),
        ("kalman", 1e-6, "k", 0.2, 0.020, 0.035, 0.15, 1e-5),  # no slower than the gyros, but 1/5 only
        ("compensated", np.nan, "c", 5.0, 0.005, 0.035, 0.05, 1e-3),  # fast, but worse than classic
    ])
    g2 = ec.goals(t2)
    assert not g2["accurate"]["met"] and g2["accurate"]["best"] == "k"
    assert not g2["fast"]["met"] and g2["fast"]["best"] == "c"
    with pytest.raises(InvalidParameterError, match="must contain the 'classic' estimator"):
        ec.goals(t[t["estimator"] != "classic"])


def test_a_run_that_cannot_be_computed_is_counted_and_named(j_optimal_40, monkeypatch):
    kw = dict(budget=gb.ErrorBudget.reference(), estimators=["classic", "compensated"], runs=3, seed=1)
    real = ec.run_measurements

    def fails_on_run_1(spec, i):
        if i == 1:
            raise np.linalg.LinAlgError("Singular matrix")
        return real(spec, i)

    monkeypatch.setattr(ec, "run_measurements", fails_on_run_1)
    t = gb.compare_estimators(T21, j_optimal_40.theta3_deg, **kw)
    assert list(t["status"]) == [("failed in 1 of 3 runs (run 1: failed: LinAlgError: Singular matrix); the other "
                                  "runs' statistics are given")] * 2
    assert np.allclose(t["diverged_frac"], 1 / 3) and (t["runs"] == 3).all()
    assert np.isfinite(t[["bias_p95_pct", "total_error_p95_pct", "settling_time_s", "gyro_settling_time_s"]]
                       .to_numpy(float)).all()
    # an estimator failing on its own fails only its row
    monkeypatch.setattr(ec, "run_measurements", real)
    from gyroblock.estimation.estimators import Classic

    def classic_fails(self, data, onboard):
        raise FloatingPointError("overflow")

    monkeypatch.setattr(Classic, "estimate", classic_fails)
    t2 = gb.compare_estimators(T21, j_optimal_40.theta3_deg, **kw)
    assert t2.loc[0, "status"].startswith("failed in 3 of 3 runs (run 0: failed: FloatingPointError: overflow)")
    assert t2.loc[1, "status"] == "ok" and t2.loc[1, "diverged_frac"] == 0.0


def test_monte_carlo_and_compare_estimators_run_the_same_trials(j_optimal_40, reference_budget):
    """One engine behind both calls: run i is the same drawn block and the same samples, so the unfiltered
    algorithm (2) of compare_estimators, on the clean samples, settles and errs as monte_carlo's run i."""
    th3, b = j_optimal_40.theta3_deg, reference_budget.without_noise()
    for seed in (0, 3):
        mc = gb.monte_carlo(T21, th3, b, runs=1, seed=seed).iloc[0]
        ce = gb.compare_estimators(T21, th3, b, estimators=[gb.estimation.Compensated()], runs=1, seed=seed).iloc[0]
        assert ce["settling_time_s"] == max(mc[f"settling_time_s_{j}"] for j in (1, 2, 3))
        assert ce["bias_p95_pct"] == pytest.approx(max(abs(mc[f"static_error_pct_{j}"]) for j in (1, 2, 3)),
                                                   rel=1e-12)
        assert ce["gyro_settling_time_s"] == max(mc[f"gyro_settling_time_s_{j}"] for j in (1, 2, 3))


def test_keywords_and_run_options_are_one_setting(j_optimal_40, reference_budget):
    """seed= and executor= are shorthands of RunOptions: the same rows; both at once is refused."""
    kw = dict(theta21_deg=T21, theta3_deg=j_optimal_40.theta3_deg, budget=reference_budget, runs=2,
              estimators=["classic", "compensated+filter"], tunings={"compensated+filter": [100.0]})
    a = gb.compare_estimators(**kw, seed=4, executor="serial")
    b = gb.compare_estimators(**kw, options=gb.RunOptions(seed=4, chunk_size=5, progress=False))
    cols = [c for c in a.columns if c != "wall_time_s"]
    pd.testing.assert_frame_equal(a[cols], b[cols])
    with pytest.raises(InvalidParameterError, match="not both"):
        gb.compare_estimators(**kw, seed=4, options=gb.RunOptions(seed=4))


def test_one_sample_period_the_budget_rate(j_optimal_40):
    """The samples are t_k = k / rate_hz: the span is rounded to whole samples, never a second period."""
    b = gb.ErrorBudget.reference().replace(rate_hz=1500.0)
    r = ec.estimator_responses(T21, j_optimal_40.theta3_deg, b, estimators=["classic"], t_end=0.1003)
    n = round(0.1003 * 1500.0) + 1
    np.testing.assert_allclose(r["t"], np.arange(n) / 1500.0, rtol=0, atol=1e-15)


def test_the_realistic_start_reads_only_samples_from_before_the_step(j_optimal_40, reference_budget):
    """The default start: the computer has run PRE_ROLL_S on the block at rest (zero signals plus their noise),
    is given no history of the gyros, and is judged on its samples after the step."""
    from gyroblock.robustness.engine import PRE_ROLL_S

    trial = ec._experiment(T21, j_optimal_40.theta3_deg, reference_budget, ["classic"], None, 0)
    assert trial.experiment.start == "realistic"
    sim, clean, noisy, truth = ec.run_measurements(trial, 0)
    n_pre = round(PRE_ROLL_S * reference_budget.rate_hz)
    assert truth.n_pre == n_pre and clean.dbeta0 is None and noisy.dbeta0 is None
    assert not clean.beta[:n_pre].any() and not clean.Q[:n_pre].any()  # the gyros at rest
    s = reference_budget.noise.beta_rad  # before the step the computer reads the pick-off's noise alone
    assert 0.6 * s < np.std(noisy.beta[:n_pre]) < 1.5 * s
    np.testing.assert_array_equal(clean.beta[n_pre:], sim.beta)
    np.testing.assert_allclose(truth.t, np.arange(len(sim.t)) / reference_budget.rate_hz, rtol=0, atol=1e-15)
    with pytest.raises(InvalidParameterError, match="now named 'oracle'"):
        gb.compare_estimators(T21, j_optimal_40.theta3_deg, reference_budget, estimators=["classic"], runs=1,
                              start="after_step")


def test_the_oracle_start_handicaps_a_fast_filter(j_optimal_40, reference_budget):
    """Started at the step with x = 0 the Kalman filter at q = 1e-2 must first learn w; running before the
    step it follows the step at once (an independent filter: 2.9 ms against 9.4 ms)."""
    kw = dict(estimators=["kalman"], tunings={"kalman": [1e-2]}, runs=2, seed=3)
    real = gb.compare_estimators(T21, j_optimal_40.theta3_deg, reference_budget, **kw)
    orac = gb.compare_estimators(T21, j_optimal_40.theta3_deg, reference_budget, start="oracle", **kw)
    assert real.attrs["start"] == "realistic" and orac.attrs["start"] == "oracle"
    assert real["settling_time_s"].iloc[0] < 0.6 * orac["settling_time_s"].iloc[0]


def test_the_tuning_is_a_value_and_its_unit(estimator_table):
    """One unit per row's tuning, from the family's tuning_name: a filter's cutoff in Hz, a Kalman q in rad^2/s^3."""
    from gyroblock.estimation import ESTIMATORS

    t = estimator_table.set_index("estimator")
    assert t.loc["compensated+filter", "tuning_unit"] == "Hz" and t.loc["compensated+filter", "tuning"] == 50.0
    for fam in ("kalman", "kalman-regulated"):
        assert t.loc[fam, "tuning_unit"] == "rad^2/s^3"
    for fam in ("classic", "classic-static", "compensated"):
        assert t.loc[fam, "tuning_unit"] == "" and np.isnan(t.loc[fam, "tuning"])
    # every tuned family of the registry has a unit; an unknown tuning is refused by name
    assert all(ec.tuning_unit(c.tuning_name) for c in ESTIMATORS.values() if c.tuning_field)
    with pytest.raises(InvalidParameterError, match="tuning_name must be one of"):
        ec.tuning_unit("gain")
    assert ec.recommend(estimator_table)["tuning_unit"] in ("", "Hz", "rad^2/s^3")
