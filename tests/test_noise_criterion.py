"""Tests of gyroblock.direct_design.noise_criterion: the transient+noise design and the Kalman design."""

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.estimation import Compensated, CompensatedFilter, Kalman, Onboard
from gyroblock.direct_design import DesignOptions
from gyroblock.direct_design.noise_criterion import (
    design_kalman,
    design_transient_noise,
    kalman_objective,
    transient_noise_objective,
)
from gyroblock.errors import InvalidParameterError
from gyroblock.robustness.noise_design import paper_problem

OPT = DesignOptions(n_starts=2)


def _noise(d, budget, estimator=Compensated()):
    """The exact noise RMS of ``estimator`` on design ``d``'s block under ``budget``."""
    return estimator.noise_rms_rad_s(Onboard.of(d.orientation, None, budget))


@pytest.fixture(scope="module")
def problem():
    return paper_problem(40.0)


@pytest.fixture(scope="module")
def noise_designs(problem, reference_budget):
    return {w: design_transient_noise(problem, OPT, w, reference_budget) for w in (0.0, 1e-3)}


def test_zero_weight_is_the_transient_optimum(noise_designs, j_optimal_40, reference_budget):
    d = noise_designs[0.0]
    assert d.success and d.J == pytest.approx(j_optimal_40.J, rel=1e-8)
    np.testing.assert_allclose(d.theta3_deg, j_optimal_40.theta3_deg, atol=1e-5)
    assert d.noise_rms_rad_s == pytest.approx(_noise(d, reference_budget), rel=1e-12)


def test_a_noise_weight_trades_J_for_noise_at_a_local_minimum(noise_designs, problem, reference_budget):
    d0, d1 = noise_designs[0.0], noise_designs[1e-3]
    n0, n1 = (_noise(d, reference_budget) for d in (d0, d1))
    assert d1.success and d1.J > d0.J * 1.1 and n1 < 0.9 * n0  # measured: J 12.35 -> 21.8, noise -26 %
    # the optimum is a local minimum of the criterion evaluated independently (numpy, scipy's Lyapunov)
    x = np.concatenate([d1.theta1_deg, d1.theta2_deg, d1.theta3_deg])
    f0 = transient_noise_objective(problem, x, 1e-3, reference_budget)["f"]
    for k in (6, 7, 8):
        for s in (-0.3, 0.3):
            y = x.copy()
            y[k] += s
            assert transient_noise_objective(problem, y, 1e-3, reference_budget)["f"] >= f0 * (1 - 1e-9)
    # the noise-only design loses the input axes' conditioning: more static error (the reason for include_static)
    assert d1.sigma_min_input < d0.sigma_min_input


def test_kalman_design_improves_on_its_start_at_a_local_minimum(problem, reference_budget):
    q = 1e-6
    k = design_kalman(problem, DesignOptions(n_starts=1), reference_budget, Kalman(q), include_static=True)
    assert k.success and k.objective_rms_rad_s <= k.start_rms_rad_s * (1 + 1e-12) and k.q == q
    r, st = kalman_objective(k.orientation, reference_budget, Kalman(q), include_static=True)
    assert np.hypot(r, st) == pytest.approx(k.objective_rms_rad_s, rel=1e-9)
    th = np.asarray(k.orientation.theta3_deg)
    for j in range(3):
        for s in (-0.5, 0.5):
            t = th.copy()
            t[j] += s
            rr, ss = kalman_objective(gb.BlockOrientation.paper(40.0, t), reference_budget, Kalman(q),
                                      include_static=True)
            assert np.hypot(rr, ss) >= k.objective_rms_rad_s * (1 - 1e-7)
    # with the static error in the objective the input axes end up orthonormal (sigma_min(N_in) -> 1)
    assert k.sigma_min_input > 0.95


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(budget=gb.ErrorBudget.exact()), "budget.rate_hz is None"),
        (dict(budget=gb.ErrorBudget(rate_hz=2000.0)), "budget.noise is zero"),
        (dict(estimator="kalman"), "estimator must be one of"),
        (dict(noise_weight=-1.0), "noise_weight must be >= 0"),
        (dict(estimator=Kalman()), "estimator must be one of"),
        (dict(estimator="compensated+filter", budget=gb.ErrorBudget(rate_hz=2000.0)), "budget.noise is zero"),
        (dict(budget="reference"), "budget must be a gyroblock.ErrorBudget"),
    ],
)
def test_bad_input_is_named(problem, kw, match):
    args = dict(noise_weight=1e-3, budget=gb.ErrorBudget.reference())
    args.update(kw)
    with pytest.raises(InvalidParameterError, match=match):
        design_transient_noise(problem, OPT, **args)


def test_gb_design_takes_the_noise_criterion(noise_designs, problem, reference_budget):
    """gb.design(criterion="transient+noise") is design_transient_noise of the same problem, and any
    design given a budget reports the exact noise of its orientation next to J."""
    d = gb.design(40.0, criterion="transient+noise", noise_weight=1e-3, budget=reference_budget,
                  options=gb.DesignOptions(n_starts=2))
    ref = noise_designs[1e-3]
    assert d.success and d.J == pytest.approx(ref.J, rel=1e-10)
    assert d.noise_rms_rad_s == pytest.approx(ref.noise_rms_rad_s, rel=1e-10)
    t = gb.design(40.0, budget=reference_budget)
    assert t.noise_rms_rad_s == pytest.approx(_noise(t, reference_budget), rel=1e-12)
    assert d.noise_rms_rad_s < t.noise_rms_rad_s and d.J > t.J  # the trade: less noise for more J
    assert np.isnan(gb.design(40.0).noise_rms_rad_s)  # no budget, no noise figure
    with pytest.raises(InvalidParameterError, match="budget"):
        gb.design(40.0, criterion="transient+noise", noise_weight=1e-3)
    with pytest.raises(InvalidParameterError, match="criterion"):
        gb.design(40.0, criterion="noise")
    with pytest.raises(InvalidParameterError, match="transient\\+noise"):
        gb.design(40.0, noise_weight=1.0)



def test_the_design_asks_the_estimator_object(problem, reference_budget):
    """A filtered estimator given as an object or by name with its cutoff is the same design; its noise
    is the filter's own (exact) at the optimum, below the unfiltered algorithm's."""
    f = CompensatedFilter(cutoff_hz=100.0)
    d = design_transient_noise(problem, DesignOptions(n_starts=1), 1e-3, reference_budget, f)
    assert d.success and d.noise_rms_rad_s == pytest.approx(_noise(d, reference_budget, f), rel=1e-12)
    assert d.noise_rms_rad_s < _noise(d, reference_budget)
    g = gb.design(40.0, criterion="transient+noise", noise_weight=1e-3, budget=reference_budget,
                  options=gb.DesignOptions(n_starts=1), estimator="compensated+filter", cutoff_hz=100.0)
    assert g.J == pytest.approx(d.J, rel=1e-10) and g.noise_rms_rad_s == pytest.approx(d.noise_rms_rad_s, rel=1e-10)
    with pytest.raises(InvalidParameterError, match="has no tuning"):
        gb.design(40.0, budget=reference_budget, cutoff_hz=100.0)  # the unfiltered algorithm has no cutoff
