"""Tests of direct_design.starts: the screened start grid."""

import numpy as np
import pytest

import gyroblock as gb
from gyroblock import direct_design as dm
from gyroblock.direct_design import starts
from gyroblock.symmetry import canonical_gyro, is_canonical


def test_batch_cost_matches_pointwise_cost_and_eigenvalues():
    g = dm.stable_start_grid(30.0)
    base = np.array([0, 0, 0, 40.0, 0, 90.0])
    ang = np.hstack([np.broadcast_to(base, (g.shape[0], 6)), g])
    J, mr = dm.batch_cost(ang, (1.0, 2.0, 0.5))
    assert np.isfinite(J).sum() > 10
    # Routh-Hurwitz agrees with the eigenvalues away from the boundary (|max Re| > 1e-6)
    clear = np.isfinite(mr) & (np.abs(mr) > 1e-6)
    np.testing.assert_array_equal(np.isfinite(J[clear]), mr[clear] < 0)
    for k in np.flatnonzero(np.isfinite(J))[:20]:
        F = gb.linearized_F(40.0, ang[k, 6:])
        assert J[k] == pytest.approx(np.trace(gb.cost_matrix(F, (1.0, 2.0, 0.5))), rel=1e-9)


def test_canonical_grid_holds_each_orientation_of_the_grid_once():
    g = dm.stable_start_grid(30.0)
    c = starts.canonical_start_grid(30.0)
    assert len(c) == len(g) // 2  # no theta_2 = 0 on the grid: every point has its twin there
    assert all(is_canonical(row) for row in c[::7])
    key = {tuple(np.round(gb.dcm(row).ravel(), 9)) for row in c}
    assert len(key) == len(c)
    for row in g[::13]:  # every grid point is represented by its canonical form
        assert tuple(np.round(gb.dcm(canonical_gyro(row)).ravel(), 9)) in key


def test_grid_starts_say_what_they_searched():
    p = dm.DesignProblem(np.zeros(3), np.array([170.0, 0.0, 90.0]), "theta3", (1.0, 1.0, 1.0), np.eye(3))
    found, note = starts.grid_starts(p, 4, 15.0, phase1=False)
    assert found == [] and note == "start grid (15 deg, 4608 orientations): no stable point"
    p40 = p.at_theta21(40.0)
    found, note = starts.grid_starts(p40, 4, 15.0)
    assert len(found) == 4 and note == ""
    Js = [np.trace(gb.cost_matrix(gb.linearized_F(40.0, s[6:]))) for s in found]
    assert Js == sorted(Js) and min(np.diff(Js)) > 1e-6 * Js[0]  # best first, equal-J duplicates removed
