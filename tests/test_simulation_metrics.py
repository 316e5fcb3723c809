"""Tests of gyroblock.simulation.metrics: the metric definitions, their event location, and that the
metrics of a step response do not depend on the output grid nor on t_end once x has settled.

References: closed-form signals (exact peaks and band exits by brentq / calculus), and a dense
re-simulation of the same step on a grid far finer than the block's time constants.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

import gyroblock as gb
from gyroblock import paper_data
from gyroblock.experiments import simulate_step
from gyroblock.paper_method import closed_form_design
from gyroblock.simulation import metrics as m
from gyroblock.simulation import simulate
from gyroblock.step_response import PAPER_DIRECTION_INDEX, linear_overshoot_pct

W0 = paper_data.STEP_RAD_S
T21 = 40.0


@pytest.fixture(scope="module")
def th3():
    return closed_form_design(T21).theta3_deg


@pytest.fixture(scope="module")
def ref(th3):
    """The paper's step at 40 deg, default grid (4001 points over 0.1 s)."""
    return simulate_step(T21, th3, t_end=0.1)


# --------------------------------------------------------------------------------------------
# definitions on known signals


def _damped(t, a=60.0, w=300.0):
    """1 - exp(-a t) (cos w t + (a/w) sin w t): a unit step response, and its derivative."""
    e = np.exp(-a * t)
    y = 1 - e * (np.cos(w * t) + a / w * np.sin(w * t))
    dy = e * (a ** 2 / w + w) * np.sin(w * t)
    return y, dy


def test_hermite_peak_finds_the_exact_peak_on_a_coarse_grid():
    a, w = 60.0, 300.0
    t = np.linspace(0, 0.1, 61)  # 1.7e-3 s spacing: w h = 0.5 rad (the metrics grid asks for <= 1/16 rad)
    y, dy = _damped(t, a, w)
    v, tp = m.hermite_peak(t, y, dy)
    # exact: first peak at w t = pi, value 1 + exp(-a pi / w)
    assert tp == pytest.approx(np.pi / w, rel=2e-3)
    # cubic Hermite error <= h^4 max|y''''| / 384 = (w h)^4 / 384 ~ 1.6e-4 of the amplitude
    assert v == pytest.approx(1 + np.exp(-a * np.pi / w), abs=2e-4)
    # on a grid of 1/16 rad the error is (1/16)^4 / 384 = 4e-8
    t = np.linspace(0, 0.1, int(0.1 * w * 16) + 1)
    v, _ = m.hermite_peak(t, *_damped(t, a, w))
    assert v == pytest.approx(1 + np.exp(-a * np.pi / w), abs=1e-7)
    # a grid point that is the largest value wins over interior candidates
    assert m.hermite_peak(np.array([0.0, 1.0]), np.array([0.0, 2.0]), np.array([0.0, 0.0])) == (2.0, 1.0)
    assert np.isnan(m.hermite_peak(t, np.full_like(t, np.nan), np.zeros_like(t))[0])


def test_hermite_last_exit_is_the_exact_band_exit():
    a, w = 60.0, 300.0
    band = 0.05
    t = np.linspace(0, 0.2, int(0.2 * w * 16) + 1)
    y, dy = _damped(t, a, w)
    ts = m.hermite_last_exit(t, y - 1, dy, band)
    # exact: the last root of |y - 1| = band, bracketed on a dense grid and refined by brentq
    td = np.linspace(0, 0.2, 200001)
    e = np.abs(_damped(td, a, w)[0] - 1) - band
    k = np.flatnonzero(e > 0)[-1]
    exact = brentq(lambda s: abs(_damped(np.array([s]), a, w)[0][0] - 1) - band, td[k], td[k + 1], xtol=1e-15)
    # time error = value error / slope ~ 4e-8 / (a band) ~ 1e-8 s
    assert ts == pytest.approx(exact, abs=1e-8)
    # outside at the end: not settled; never outside: the first time
    assert np.isnan(m.hermite_last_exit(t, y - 1, dy, 1e-9))
    assert m.hermite_last_exit(t, 0.01 * np.ones_like(t), np.zeros_like(t), band) == t[0]
    assert np.isnan(m.hermite_last_exit(t, y - 1, dy, 0.0)) and np.isnan(m.hermite_last_exit(t, y - 1, dy, np.nan))


def test_an_excursion_between_grid_points_is_found():
    """Both ends of an interval inside the band, the interpolant outside between them: still an exit."""
    t = np.array([0.0, 1.0, 2.0])
    e = np.array([0.0, 0.0, 0.0])
    de = np.array([1.0, 0.0, 0.0])  # on [0, 1]: p(s) = s (1 - s)^2, peak 4/27 at s = 1/3; on [1, 2]: 0
    ts = m.hermite_last_exit(t, e, de, 0.1)
    # the larger root of s (1 - s)^2 = 0.1 in (1/3, 1)
    exact = brentq(lambda s: s * (1 - s) ** 2 - 0.1, 1 / 3, 1)
    assert ts == pytest.approx(exact, abs=1e-12)


def test_last_exit_time_on_a_known_signal():
    t = np.linspace(0, 1, 20001)
    e = np.abs(np.exp(-5 * t) * np.cos(20 * t))
    band = 0.05
    ts = m.last_exit_time(t, e, band)
    exact = brentq(lambda s: np.exp(-5 * s) * abs(np.cos(20 * s)) - band, ts - 1e-3, ts + 1e-3)
    # linear interpolation on a grid of 5e-5: error <= (dt^2/8) |e''| / |e'| ~ 1e-7
    assert ts == pytest.approx(exact, abs=1e-6)
    assert np.isnan(m.last_exit_time(t, np.ones_like(t), band))  # outside at the end
    assert m.last_exit_time(t, np.zeros_like(t), band) == 0.0


def test_overshoot_is_the_clipped_peak_deviation_never_negative():
    x = np.column_stack([np.linspace(0, 0.99, 5), np.linspace(0, 1.2, 5), np.full(5, 0.5)])
    w = np.array([1.0, 1.0, 0.0])
    p = m.peak_deviation_pct(x, w)
    np.testing.assert_allclose(p[:2], [-1.0, 20.0])
    assert np.isnan(p[2])
    os_ = m.overshoot_pct(x, w)
    np.testing.assert_allclose(os_[:2], [0.0, 20.0])
    assert np.isnan(os_[2])
    np.testing.assert_array_equal(m.clip_overshoot([-1e-6, 3.0, np.nan])[:2], [0.0, 3.0])


def test_metric_segments_resolve_every_living_mode():
    lam = np.array([-1000.0, -72 + 70j, -72 - 70j, -2.0])
    segs, limited = m.metric_segments(lam, 100.0)
    assert not limited
    # contiguous, from 0 to the life of the slowest mode
    assert segs[0][0] == 0.0 and segs[-1][1] == pytest.approx(m.MODE_LIFE / 2.0)
    assert all(a1 == pytest.approx(b0) for (_, b0, _), (a1, _, _) in itertools.pairwise(segs))
    for a, b, h in segs:
        alive = np.where(lam.real < 0, m.MODE_LIFE / -lam.real, np.inf) > a
        assert h == pytest.approx(np.min(1 / (m.POINTS_PER_RADIAN * np.abs(lam[alive]))))
    # a short span is cut at t_end; too many points widen every spacing by one factor
    assert m.metric_segments(lam, 1e-3)[0][-1][1] == 1e-3
    wide, lim = m.metric_segments(np.array([-1e-3 + 1e6j]), 1e6)
    assert lim and sum((b - a) / h for a, b, h in wide) == pytest.approx(m.MAX_METRIC_POINTS)
    t = np.linspace(0, 1, 101)
    assert m.resolves(t, [(0.0, 1.0, 0.01)]) and not m.resolves(t, [(0.0, 0.5, 0.005)])


# --------------------------------------------------------------------------------------------
# the simulation's metrics are events of the trajectory


def test_overshoot_and_settling_are_those_of_a_dense_trajectory(ref, th3):
    """Against the same step on a grid of 20001 points (5e-6 s), read by plain max and linear interpolation."""
    dense = simulate_step(T21, th3, t_end=0.1, n_points=20_001)
    w = ref.omega[-1]
    # a grid max misses the peak by at most x'' (h/2)^2 / 2 ~ (1000/s * 2.5e-6 s)^2 / 2 w = 3e-6 w, i.e.
    # 3e-4 percentage points of a 20-36 % overshoot: 3e-5 relative
    peak_dense = (dense.x.max(axis=0) - w) / w * 100
    np.testing.assert_allclose(ref.peak_deviation_pct, peak_dense, rtol=3e-5)
    assert np.all(ref.peak_deviation_pct >= peak_dense - 1e-9)  # the event is the true max, above any grid max
    np.testing.assert_allclose(ref.overshoot_pct, np.maximum(peak_dense, 0), rtol=3e-5)
    np.testing.assert_allclose(ref.peak_time_s, dense.t[dense.x.argmax(axis=0)], atol=5e-6)
    for band, ts in ((0.05, ref.settling_time_s), (0.02, ref.settling_time_2pct_s)):
        exact = [m.last_exit_time(dense.t, np.abs(dense.x[:, j] - w[j]), band * w[j]) for j in range(3)]
        # linear interpolation on the dense grid: (5e-6 s)^2 |e''| / (8 |e'|) ~ 3e-9 s
        np.testing.assert_allclose(ts, exact, atol=1e-8)
    assert ref.settling_ratio == pytest.approx(np.nanmax(ref.gyro_settling_time_s) / ref.settling_time_s.max(), rel=1e-14)
    # the gyros' own transient is several times longer than that of x (paper: about 4 times)
    assert ref.settling_ratio > 2.0


@pytest.mark.parametrize("t_end, n_points", [(0.1, 101), (10.0, 4001), (1e6, 4001)])
def test_metrics_do_not_depend_on_t_end_or_the_output_grid(ref, th3, t_end, n_points):
    """Once x has settled, a longer span or a coarser grid gives the same metrics (to the interpolant's 4e-8)."""
    s = simulate_step(T21, th3, t_end=t_end, n_points=n_points)
    assert s.outcome == "converged" and s.status == "ok"
    for name in ("peak_deviation_pct", "overshoot_pct", "settling_time_s", "settling_time_2pct_s",
                 "gyro_settling_time_s", "gyro_settling_time_2pct_s"):
        # 1e-6 relative: the interpolant's 4e-8 of the amplitude, plus the integrators' different step sequences
        np.testing.assert_allclose(getattr(s, name), getattr(ref, name), rtol=1e-6, err_msg=name)
    assert s.settling_ratio == pytest.approx(ref.settling_ratio, rel=1e-6)
    assert s.metric_points > 0


def test_nonlinear_overshoot_agrees_with_the_linearized_one_for_the_paper_direction(ref, th3):
    """The mean overshoot of the (1, 1, 1) step is step_response's linearized value, to first order."""
    F = gb.linearized_F(T21, th3)
    lin = linear_overshoot_pct(F)[PAPER_DIRECTION_INDEX]
    # the nonlinear terms (beta ~ 0.01 rad rotations, B |w| / H ~ 1e-4) move it by well under 1 %
    assert ref.overshoot_mean_pct == pytest.approx(lin, rel=1e-2)


#: a block whose x_j approach w_j from below (the J-optimal gyro 3 at 73 deg of an earlier sweep; an input)
MONOTONE = (73.0, (269.94373032174303, 10.125368911505781, 208.0331818264862))


def test_peak_deviation_of_a_monotone_approach_is_negative_and_overshoot_zero():
    """An axis approaching w from below has peak deviation < 0 and overshoot exactly 0 (not -1e-6 %)."""
    t21, th = MONOTONE
    s = simulate_step(t21, th, t_end=0.1, n_points=1001)
    assert s.outcome == "converged"
    assert np.all(s.peak_deviation_pct < 0) and np.all(s.overshoot_pct == 0.0) and s.overshoot_mean_pct == 0.0
    # independent: the dense trajectory never passes w (rtol 1e-10 of the integration)
    x = simulate_step(t21, th, t_end=0.1, n_points=20001).x
    assert np.max(x) <= W0 * (1 + 1e-9)


def test_dense_reference_from_a_scalar_optimizer(ref, th3):
    """The peak time of x_1 maximizes x_1(t): checked against a bounded scalar optimizer on re-simulations."""
    def neg_x1(t):
        return -simulate(ref.orientation, None, W0, t, n_points=3).x[-1, 0]

    tp = ref.peak_time_s[0]
    r = minimize_scalar(neg_x1, bounds=(0.8 * tp, 1.2 * tp), method="bounded", options={"xatol": 1e-9})
    # the optimizer's xatol; x_1(t) re-integrated from 0 at each t (rtol 1e-10)
    assert r.x == pytest.approx(tp, abs=1e-7)
    assert -r.fun == pytest.approx(W0 * (1 + ref.peak_deviation_pct[0] / 100), rel=1e-9)
