"""Tests of gyroblock.simulation.profiles: w(t) as steps, ramps, sines and samples, against numpy and scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import gyroblock as gb
from gyroblock import paper_data
from gyroblock import simulation as sim
from gyroblock.paper_method import closed_form_design
from tests.simulation_reference import NumpyBlock

W0 = paper_data.STEP_RAD_S


@pytest.fixture(scope="module")
def orient():
    return gb.BlockOrientation.paper(40.0, closed_form_design(40.0, branch=2).theta3_deg)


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
    with pytest.raises(gb.InvalidParameterError, match="two sampled"):
        sim.sampled_profile([0.0, 1.0], np.zeros((2, 3))) + sim.sampled_profile([0.0, 1.0], np.zeros((2, 3)))


def test_sampled_constant_profile_reproduces_the_step(orient):
    t_end = 0.05
    ts = np.linspace(0.0, t_end, 11)
    s1 = sim.simulate(orient, None, W0, t_end, rtol=1e-11, atol=1e-13, n_points=1001)
    s2 = sim.simulate(orient, None, (ts, np.full((11, 3), W0)), t_end, rtol=1e-11, atol=1e-13, n_points=1001)
    assert not s2.profile.is_step and np.all(np.isnan(s2.overshoot_pct))
    # the same ODE (w' = 0 on every segment); only the integrators' step sequences differ
    np.testing.assert_allclose(s2.x, s1.x, atol=1e-9 * W0)
    np.testing.assert_allclose(s2.Q, s1.Q, atol=1e-9 * np.abs(s1.Q).max())


def test_ramp_and_sine_are_tracked_exactly(orient):
    for prof in (sim.ramp_profile(1.0), sim.sine_profile(0.1, 20.0, 0.3),
                 sim.step_profile(0.05) + sim.ramp_profile([0.5, 0, -0.5]) + sim.sine_profile([0.05, 0, 0.02], 50.0)):
        s = sim.simulate(orient, None, prof, 0.1, rtol=1e-11, atol=1e-13, n_points=1001)
        assert s.status.startswith("ok"), s.status
        w_num, dw_num = prof.evaluate(s.t)
        np.testing.assert_allclose(s.omega, w_num, atol=1e-14)
        np.testing.assert_allclose(s.domega, dw_num, atol=1e-12)
        # x tracks w once the transient from the jump has decayed; the classic reading lags
        assert np.all(np.abs(s.static_error_pct) < 1e-6)
        assert np.max(np.abs(s.classic_error_pct)) > 1.0


def test_sine_matches_numpy_reference(orient):
    prof = sim.sine_profile([0.1, -0.05, 0.08], 30.0, [0.0, 1.0, -0.5])
    s = sim.simulate(orient, None, prof, 0.02, rtol=1e-11, atol=1e-13, n_points=201)
    blk = NumpyBlock(orient)
    s0 = np.concatenate([np.zeros(3), -orient.output_axes @ prof.jump, np.zeros(3)])
    r = solve_ivp(lambda t, y: blk.rhs(t, y, *(v[0] for v in prof.evaluate(t))), (0, 0.02), s0,
                  method="DOP853", rtol=1e-10, atol=1e-13, t_eval=s.t)
    # scipy at rtol 1e-10 over ~20 time constants of the fastest mode: 1e-6 of the size of x
    assert np.max(np.abs(s.x - r.y[6:9].T)) < 1e-6 * np.abs(r.y[6:9]).max()
