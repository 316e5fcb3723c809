"""Tests of gyroblock.sweep (direct_design.sweeps): one canonical optimum per row, continuous
branches, the near-singular rows flagged, the mirror, executor invariance (that every row is the
design at its point: tests/test_direct_design_search.py)."""

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from tests.conftest import assert_figure_file
import gyroblock as gb
from gyroblock import direct_design as dm
from gyroblock.direct_design.continuation import LINK_TOL_PER_DEG
from gyroblock.direct_design.starts import batch_cost, stable_start_grid
from gyroblock.reports import figures as plots


def test_sweep_columns_and_bounds(full_sweep):
    tab = full_sweep
    assert len(tab) == 360 and list(tab.columns) == dm.SWEEP_COLUMNS
    ok = tab[tab.success]
    # J_NLP >= J_LQR - 1e-9 at every point (measured min of J - J_lqr: -3e-11, rounding of the ARE)
    assert (ok.J - ok.J_lqr).min() >= -1e-9
    band = ok[ok.realizable]
    assert len(band) == tab.realizable.sum() > 80  # the NLP succeeds everywhere in the band
    assert band.closed_form_gap.abs().max() < 1e-8
    assert np.all(ok.max_real_eig < 0)
    # failures are marked, never numbers: rank W < 3 at 0 and 180 deg, and only near 180 deg
    # (where the stable orientations have sigma_min(N_in) < 1e-5) a row without design that says
    # what was searched
    bad = tab[~tab.success]
    assert {0.0, 180.0} <= set(bad.theta21_deg)
    assert bad.J.isna().all() and bad.theta3_1_deg.isna().all() and (bad.branch == -1).all()
    for t, s in zip(bad.theta21_deg, bad.status):
        assert "rank W" in s if t in (0.0, 180.0) else (170.0 < t < 190.0 and "no stable orientation found" in s), t
    assert (ok.theta3_2_deg > 0).all()  # canonical form everywhere


def test_near_180_deg_only_ill_conditioned_designs_are_stable_and_flagged(full_sweep):
    tab = full_sweep.set_index("theta21_deg")
    near = tab.loc[[float(t) for t in range(152, 209) if t != 180]]
    near = near[near.success]
    assert len(near) > 30  # found by continuation where the start grid has no stable point
    assert near.ill_conditioned.all()
    assert (near[["sigma_min_output", "sigma_min_input"]].min(axis=1) < dm.ILL_CONDITIONED_SIGMA).all()
    # J rises towards 180 deg on each side (the designs degenerate)
    for side in (near[near.index < 180], near[near.index > 180]):
        J = side.J.to_numpy() if side.index[0] < 180 else side.J.to_numpy()[::-1]
        assert np.all(np.diff(J) > 0)
    # the flag is the documented threshold, nothing else
    ok = full_sweep[full_sweep.success]
    np.testing.assert_array_equal(ok.ill_conditioned,
                                  ok[["sigma_min_output", "sigma_min_input"]].min(axis=1) < dm.ILL_CONDITIONED_SIGMA)
    assert not ok.set_index("theta21_deg").ill_conditioned[40.0]


def test_mirror_rows_equal_their_sources(full_sweep):
    tab = full_sweep.set_index("theta21_deg")
    for t in (1.0, 40.0, 90.0, 123.0, 170.0, 175.0):
        a, b = tab.loc[t], tab.loc[360.0 - t]
        assert a.success and b.success
        assert b.J == pytest.approx(a.J, rel=1e-9)  # J of the near-singular rows is known to ~1e-9
        np.testing.assert_allclose(sorted(np.real(b.eigenvalues)), sorted(np.real(a.eigenvalues)), rtol=1e-7)
        assert b.sigma_min_output == pytest.approx(a.sigma_min_output, rel=1e-9)
        assert b.n_equal_optima == a.n_equal_optima and b.realizable == a.realizable
        assert f"mirror image of theta21 = {t:g} deg" in b.status
        # the mirror image is verified at its own angle: F of the reported angles
        F = gb.linearized_F(360.0 - t, [b.theta3_1_deg, b.theta3_2_deg, b.theta3_3_deg])
        assert np.max(np.linalg.eigvals(F).real) < 0


def test_a_row_at_360_minus_t_is_the_mirror_image_of_the_row_at_t():
    both = gb.sweep([159.0, 201.0], progress=False)  # 201 is the mirror image of 159
    alone = gb.sweep([201.0], progress=False)
    assert "mirror image of theta21 = 159 deg" in both.status[1] and alone.status[0] == both.status[1]
    cols = ["success", "J", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "sigma_min_output"]
    assert alone[cols].iloc[0].tolist() == both[cols].iloc[1].tolist()


def _N3(row):
    return gb.dcm([row.theta3_1_deg, row.theta3_2_deg, row.theta3_3_deg])


def test_along_a_branch_the_direction_cosines_change_smoothly(full_sweep):
    tab = full_sweep
    rows = list(tab.itertuples())
    steps = []
    for a, b in zip(rows, rows[1:]):
        if a.success and b.success and a.branch == b.branch:
            steps.append(float(np.abs(_N3(b) - _N3(a)).max()))
    # measured: at most 0.08 per degree (at the band edge, 47 deg), distinct orientations of equal
    # J differ by 0.3 and more; the continuation links branches below LINK_TOL_PER_DEG = 0.1
    assert len(steps) > 300 and max(steps) < LINK_TOL_PER_DEG
    # the branch id changes only where the reported optimum leaves its branch
    ids = tab.branch[tab.success]
    assert (np.diff(ids.to_numpy()) != 0).sum() <= 3  # the two half-circles, cut by rank W < 3 at 0 and 180


def test_the_rule_picks_the_best_conditioned_of_equal_J(full_sweep):
    tab = full_sweep.set_index("theta21_deg")
    # 90 deg: two optima of equal J (the output/input swap): sigma_min(M) 0.120 against 0.062
    assert tab.n_equal_optima[90.0] == 2 and tab.n_equal_optima[91.0] == 2
    assert tab.sigma_min_output[90.0] == pytest.approx(0.120136, abs=1e-5)
    assert tab.sigma_min_input[90.0] == pytest.approx(0.062176, abs=1e-5)
    # in the band: the two realizations of the LQR loop
    assert (tab.n_equal_optima[tab.realizable] == 2).all()


def test_sweep_is_at_least_as_good_as_a_dense_grid(full_sweep):
    tab = full_sweep.set_index("theta21_deg")
    g = stable_start_grid(12.0) + 6.0  # offset from the design's own start grid
    for t in np.arange(5.0, 360.0, 40.0):
        base = np.array([0, 0, 0, t, 0, 90.0])
        J, _ = batch_cost(np.hstack([np.broadcast_to(base, (g.shape[0], 6)), g]), max_real=False)
        if np.isfinite(J).any():
            assert tab.J[t] <= J.min() * (1 + 1e-12), t


def test_executor_gives_identical_rows():
    t = np.arange(40.0, 110.0, 1.0)  # two chunks of the work (SWEEP_CHUNK = 60)
    assert t.size > dm.sweeps.SWEEP_CHUNK
    serial = dm.sweep(t, progress=False)
    with ProcessPoolExecutor(2) as ex:
        par = dm.sweep(t, progress=False, executor=ex)
    cols = ["theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "J", "J_lqr", "branch", "n_equal_optima"]
    np.testing.assert_array_equal(serial[cols].to_numpy(), par[cols].to_numpy())
    assert list(serial.status) == list(par.status)


def test_sweep_bad_input():
    with pytest.raises(gb.InvalidParameterError, match="free"):
        gb.sweep([40.0], free="gyro2+gyro3")
    with pytest.raises(gb.InvalidParameterError, match="theta21_deg"):
        gb.sweep([40.0, np.nan])
    with pytest.raises(gb.InvalidParameterError, match="options must be a gb.DesignOptions"):
        gb.sweep([40.0], options=15.0)
    with pytest.raises(gb.InvalidParameterError, match="executor"):
        gb.sweep([40.0], executor="threads")


def test_design_plots(tmp_path, full_sweep):
    import matplotlib

    matplotlib.use("Agg")
    tab = full_sweep[(full_sweep.theta21_deg >= 20) & (full_sweep.theta21_deg < 80)].reset_index(drop=True)
    fig = plots.plot_J_landscape(tab, gb.design(40.0))
    paths = plots.save_figure(fig, tmp_path / "land")
    for p in paths:
        if p.suffix == ".png":
            assert_figure_file(p)
        else:
            assert p.read_bytes().startswith(b"%PDF")
    assert fig.axes[0].get_yscale() == "log"
    plots.plot_design_angles(tab)
    with pytest.raises(gb.InvalidParameterError, match="sweep"):
        plots.plot_J_landscape(tab.drop(columns=["J_lqr"]))
