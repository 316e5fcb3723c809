"""Tests of gyroblock.simulation.steady_state: the block's modes at the steady state of a step and the span to settle."""

from __future__ import annotations

import numpy as np
import pytest

import gyroblock as gb
from gyroblock import paper_data
from gyroblock import simulation as sim
from gyroblock.paper_method import closed_form_design

W0 = paper_data.STEP_RAD_S


def test_auto_t_end_covers_the_slow_designs():
    o = gb.BlockOrientation.paper(3.0, closed_form_design(3.0).theta3_deg)
    rate_F = -np.max(np.linalg.eigvals(gb.linearized_F_t(o)).real)
    modes = sim.steady_state_modes(o)
    assert modes.size == 3  # the modes of x (the gyros' are left out: the block is triangular)
    assert sim.auto_t_end(o) == pytest.approx(12.0 / min(rate_F, -np.max(modes.real)), rel=1e-12)
    s = sim.simulate(o, None, W0, sim.auto_t_end(o), rtol=1e-8, atol=1e-11, n_points=1001)
    assert s.outcome == "converged" and np.all(np.isfinite(s.settling_time_2pct_s))
    # the steady-state modes of x are those of the simulation's full linearization (block triangular)
    full = s.modes
    for lam in modes:
        assert np.min(np.abs(full - lam)) <= 1e-6 * abs(lam)


def test_auto_t_end_follows_the_slow_mode_at_the_steady_state():
    """A block whose x = w is much slower at the steady state than F says: the span covers it."""
    o = gb.BlockOrientation.paper(225.0, (212.5343847538434, 6.113280970108017, 44.600792335837156))  # an input:
    # the J-optimal gyro 3 at 225 deg of an earlier 1 deg sweep
    rate_F = -np.max(np.linalg.eigvals(gb.linearized_F_t(o)).real)
    lam = -np.max(sim.steady_state_modes(o).real)
    if not 0 < lam < rate_F:
        pytest.fail(f"expected a slow steady-state mode here: F {rate_F:.3g} 1/s, steady {lam:.3g} 1/s")
    assert sim.auto_t_end(o) == pytest.approx(12.0 / lam, rel=1e-12)
