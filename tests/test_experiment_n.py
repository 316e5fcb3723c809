"""The step experiment on a drawn block of n gyros, and compare_estimators and monte_carlo of it
(gyroblock.robustness.experiment_n)."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.estimation import Classic, Compensated, CompensatedFilter, Kalman, RegulatedKalman
from gyroblock.robustness.engine import step_experiment
from gyroblock.robustness.estimator_comparison import COLUMNS, ComparisonTrial, _experiment, comparison_run
from gyroblock.robustness.experiment_n import DrawnBlockN, StepExperimentN, draws_n, gyro_groups, true_block
from gyroblock.robustness.perturbations import ARCMIN, draws, misalign, perturb_params
from gyroblock.robustness.trials import MonteCarloTrial, metric_keys, run_one

BUDGET = gb.ErrorBudget.reference()
#: the J-optimal block at 40 deg (README: theta^3 = (283.51, 23.91, 190.13) deg)
J40 = gb.Block.paper(40.0, (283.51, 23.91, 190.13))
B4 = gb.Block.from_euler([[0, 0, 0], [90.874, 10.361, 10.520], [157.962, 207.354, 69.115], [-73.978, -131.205, 144.741]])
ESTS = [Classic(), Compensated(), CompensatedFilter(100.0), RegulatedKalman(1.75e-8, gain="steady")]


def test_three_gyros_draw_the_three_gyro_runs():
    """n = 3: run i's draws and true block are those of gyroblock.robustness.perturbations (exactly; angles 1e-12)."""
    d = J40
    for i in (0, 7):
        ref = draws(0, i, ARCMIN, 3e-4, 50)
        got = draws_n(0, i, 3, ARCMIN, 3e-4, 50)
        for a, r in zip(got, ref):
            np.testing.assert_array_equal(a, r)
        tb = true_block(d, got[0], got[1])
        np.testing.assert_allclose(tb.euler_deg, misalign(d.orientation, ref[0]).angles_deg, rtol=0, atol=1e-12)
        assert tb.params == perturb_params(d.params, ref[1])


def test_three_gyros_through_the_n_gyro_experiment_give_today_s_runs():
    """The n-gyro experiment on a three-gyro block: run 0 of compare_estimators is the three-gyro run (1e-10)."""
    d = J40
    t3 = _experiment(d, None, BUDGET, ESTS, None, 0)
    tn = ComparisonTrial(StepExperimentN(d, BUDGET, t3.experiment.amplitude, t3.experiment.t_end), t3.estimators)
    r3, rn = comparison_run(t3, 0), comparison_run(tn, 0)
    assert rn["gyro_settling_time_s"] == pytest.approx(r3["gyro_settling_time_s"], rel=1e-10)
    for a, b in zip(rn["per"], r3["per"]):
        np.testing.assert_allclose(a["rel"], b["rel"], rtol=1e-10, atol=1e-10)
        for k in ("bias", "ss", "settling"):
            assert a[k] == pytest.approx(b[k], rel=1e-10), k


def test_each_gyro_s_signals_do_not_depend_on_the_gyros_it_is_simulated_with():
    """(1) couples a gyro to the others only through w: gyro 0 of B4 simulated with gyros 1, 2 and with gyro 3
    gives the same samples (CVODES at rtol 1e-10: 1e-8 of the signal)."""
    assert gyro_groups(4) == [(0, 1, 2), (3, 0, 1)] and gyro_groups(6) == [(0, 1, 2), (3, 4, 5)]
    exp = StepExperimentN(B4, BUDGET)
    drawn = exp.draw(2)
    r = exp.simulate(drawn)
    other = StepExperimentN(gb.Block((drawn.block.angles_deg[0],) + drawn.block.angles_deg[2:], (drawn.block.params[0],)
                                     + drawn.block.params[2:]), BUDGET)
    alone = other.simulate(DrawnBlockN(np.zeros((3, 3)), np.ones((3, 5)), None, None, other.block))
    np.testing.assert_allclose(alone.beta[:, 0], r.beta[:, 0], rtol=0, atol=1e-8 * np.max(np.abs(r.beta[:, 0])))
    np.testing.assert_allclose(alone.beta[:, 2], r.beta[:, 3], rtol=0, atol=1e-8 * np.max(np.abs(r.beta[:, 3])))


@pytest.fixture(scope="module")
def table4():
    return gb.compare_estimators(B4, budget=BUDGET, estimators=ESTS, runs=3, seed=1)


def test_compare_estimators_takes_a_block_of_four(table4):
    """Every estimator of four gyros settles and the redundant filter beats the classic reading by the
    estimator's own factor (the regulated filter's error below a fifth of the classic reading's: 0.23 vs 1.2 %
    on the three-gyro block), with the table's columns and the block's angles."""
    assert list(table4.columns) == list(COLUMNS) and list(table4["status"]) == ["ok"] * len(ESTS)
    cl = table4.loc[table4["estimator"] == Classic.name, "total_error_p95_pct"].item()
    kr = table4.loc[table4["estimator"] == RegulatedKalman.name, "total_error_p95_pct"].item()
    assert kr < cl / 5
    np.testing.assert_array_equal(np.array(table4.attrs["angles_deg"]), B4.euler_deg)
    assert np.all(table4["settling_time_s"] < table4["gyro_settling_time_s"] * 1.5)


def test_the_n_gyro_table_does_not_depend_on_the_executor(table4):
    """Seeded per run: the same table with two threads and one run a chunk."""
    with ThreadPoolExecutor(2) as ex:
        t = gb.compare_estimators(B4, budget=BUDGET, estimators=ESTS, runs=3,
                                  options=gb.RunOptions(executor=ex, chunk_size=1, seed=1))
    cols = [c for c in COLUMNS if table4[c].dtype.kind == "f"]
    np.testing.assert_array_equal(t[cols].to_numpy(), table4[cols].to_numpy())


def test_the_default_estimators_of_n_gyros_are_those_its_computer_runs():
    """estimators=None on four gyros: the families of FAMILIES_N with their default tunings, the regulated
    filter least-squares."""
    ests = _experiment(B4, None, BUDGET, None, None, 0).estimators
    assert {type(e) for e in ests} == {Classic, Compensated, CompensatedFilter, RegulatedKalman}
    reg = [e for e in ests if isinstance(e, RegulatedKalman)]
    assert [e.q for e in reg] == list(RegulatedKalman.default_tunings) and all(e.least_squares for e in reg)


def test_a_block_of_n_gyros_is_refused_where_its_computer_cannot_run():
    with pytest.raises(gb.UnsupportedBlockError, match="does not run on a block of 4 gyros"):
        gb.compare_estimators(B4, budget=BUDGET, estimators=[Kalman()], runs=1)
    with pytest.raises(gb.InvalidParameterError, match="rate_hz"):
        gb.compare_estimators(B4, budget=gb.ErrorBudget(misalignment_arcmin=1.0), estimators=[Classic()], runs=1)
    with pytest.raises(gb.InvalidParameterError, match="carries its own angles"):
        gb.compare_estimators(B4, (1.0, 2.0, 3.0), budget=BUDGET, estimators=[Classic()], runs=1)
    with pytest.raises(gb.UnsupportedBlockError, match="free"):
        gb.compare_estimators(gb.Block.free(4), budget=BUDGET, estimators=[Classic()], runs=1)
    with pytest.raises(gb.SingularOrientationError, match="input axes"):
        gb.compare_estimators(gb.Block.from_euler(np.zeros((4, 3))), budget=BUDGET, estimators=[Classic()], runs=1)


def test_three_gyros_through_the_n_gyro_experiment_give_today_s_monte_carlo_rows():
    """A Monte Carlo run of the n-gyro experiment on a three-gyro block is the three-gyro run (1e-10)."""
    e3 = step_experiment(J40, None, BUDGET, seed=0)
    a = run_one(MonteCarloTrial(e3), 1)
    b = run_one(MonteCarloTrial(StepExperimentN(J40, BUDGET, e3.amplitude, e3.t_end)), 1)
    assert set(a) == set(b)
    for k, v in a.items():
        if k != "wall_time_s" and isinstance(v, float):
            assert b[k] == pytest.approx(v, rel=1e-10, abs=1e-12, nan_ok=True), k
        elif k != "wall_time_s":
            assert b[k] == v, k


def test_monte_carlo_takes_a_block_of_four():
    """gb.monte_carlo of four gyros: the gyros' columns for each gyro, F of the combined (2) ((H/A) times
    linearized_F_n's, tau units), the errors drawn per gyro, and the discrete (2)'s Newton residual."""
    mc = gb.monte_carlo(B4, budget=BUDGET, runs=2, seed=0)
    assert {"gyro_settling_time_s_4", "classic_error_pct_4", "mis_4_spin_arcmin", "dkappa_4"} <= set(mc.columns)
    assert set(metric_keys(4)) <= set(mc.columns) and "gyro_settling_time_s_5" not in mc.columns
    g = B4.params[0]
    rate = -g.H / g.A * np.max(np.linalg.eigvals(gb.redundancy.linearized_F_n(B4)).real)
    np.testing.assert_allclose(mc["slowest_decay_rate_1_s"], rate, rtol=1e-10)
    assert mc["stable"].all() and (mc["max_newton_residual"] < 1e-12).all()
    assert np.all(mc["gyro_settling_time_s_4"] > 0.03) and np.array(mc.attrs["angles_deg"]).shape == (4, 3)
