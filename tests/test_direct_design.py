"""Tests of gyroblock.design: the direct NLP against the LQR bound and the paper route."""

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import gyroblock as gb
from gyroblock import paper_data
from gyroblock import direct_design as dm
from gyroblock import paper_method as pr
from gyroblock.direct_design import nlp, solve, starts
from gyroblock.reports import figures as plots


@pytest.fixture(scope="module")
def full_sweep():
    return dm.sweep(np.arange(0.0, 360.0, 1.0), progress=False)


@pytest.mark.parametrize("t21", [10.0, 40.0, 320.0])
def test_nlp_reaches_the_lqr_bound_where_the_closed_form_exists(t21):
    d = gb.design(theta21_deg=t21)
    r = pr.paper_route(t21, "physical")
    assert d.success and r.realizable
    assert d.J / d.J_lqr - 1 < 1e-8
    assert d.J_lqr == pytest.approx(r.J_lqr, rel=1e-12)
    # the NLP orientation is one of the closed-form branches: same closed loop F
    np.testing.assert_allclose(d.F, r.F_lqr, atol=1e-5)
    assert any(np.abs(gb.linearized_F(t21, b.theta3_deg) - d.F).max() < 1e-5 for b in r.admissible_branches)


def test_result_fields():
    d = gb.design(theta21_deg=40.0)
    assert d.theta3_deg.shape == (3,) and d.P.shape == (3, 3) and d.F.shape == (3, 3)
    assert d.eigenvalues.shape == (3,) and np.all(d.eigenvalues.real < 0)
    assert d.status == "Solve_Succeeded" and d.theta21_deg == 40.0
    np.testing.assert_allclose(d.F, gb.linearized_F(40.0, d.theta3_deg), atol=1e-12)
    np.testing.assert_allclose(d.P, gb.cost_matrix(d.F), rtol=1e-10)
    assert d.J == pytest.approx(np.trace(d.P), rel=1e-12)
    assert d.theta3_deg[1] >= 0  # canonical member of the pair (n1, n2) -> (-n1, -n2)


def test_gyro_turned_about_its_spin_axis_gives_the_same_F():
    d = gb.design(theta21_deg=40.0)
    N = d.N3
    twin = gb.euler_from_dcm(np.vstack([-N[0], -N[1], N[2]]))
    np.testing.assert_allclose(gb.linearized_F(40.0, twin), d.F, atol=1e-10)


@given(st.floats(5.0, 355.0), st.floats(0, 360), st.floats(-89, 89), st.floats(0, 360))
def test_any_stable_orientation_costs_at_least_the_lqr_bound(t21, a, b, c):
    if abs(np.sin(np.radians(t21))) < 0.02 or abs(np.sin(np.radians(b))) < 1e-3:
        return
    F = gb.linearized_F(t21, (a, b, c))
    if np.max(np.linalg.eigvals(F).real) >= -1e-6:
        return  # unstable: P is meaningless (reproduction-notes item 7a)
    J = np.trace(gb.cost_matrix(F))
    J_lqr = pr.paper_route(t21).J_lqr
    assert J >= J_lqr * (1 - 1e-9)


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
    # failures are marked, never numbers
    bad = tab[~tab.success]
    assert bad.J.isna().all() and bad.theta3_1_deg.isna().all()
    assert set(bad.theta21_deg) >= {0.0, 180.0}
    assert all("rank W" in s for s in tab.set_index("theta21_deg").loc[[0.0, 180.0], "status"])
    assert all(isinstance(s, str) and s for s in bad.status)


def _grid_has_stable_point(t21, step):
    g = dm.stable_start_grid(step) + step / 2  # offset from the design's own start grid
    base = np.array([0, 0, 0, t21, 0, 90.0])
    J, _ = dm.batch_cost(np.hstack([np.broadcast_to(base, (g.shape[0], 6)), g]))
    return bool(np.isfinite(J).any())


@pytest.mark.slow
def test_sweep_succeeds_wherever_a_dense_grid_finds_a_stable_orientation(full_sweep):
    tab = full_sweep.set_index("theta21_deg")
    for t in np.arange(5.0, 360.0, 10.0):
        if _grid_has_stable_point(t, 10.0):
            assert tab.loc[t, "success"], (t, tab.loc[t, "status"])


def test_executor_gives_identical_rows():
    t = np.arange(30.0, 80.0, 1.0)
    serial = dm.sweep(t, progress=False)
    with ProcessPoolExecutor(2) as ex:
        par = dm.sweep(t, progress=False, executor=ex)
    cols = ["theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "J", "J_lqr"]
    np.testing.assert_array_equal(serial[cols].to_numpy(), par[cols].to_numpy())
    assert list(serial.status) == list(par.status)


def test_joint_optimum_is_at_least_as_good_as_every_sweep_point(full_sweep):
    d = gb.design(free="theta21+theta3")
    assert d.success and d.free == "theta21+theta3"
    assert d.J <= full_sweep.J.min() + 1e-9
    assert d.J >= d.J_lqr * (1 - 1e-9)
    np.testing.assert_allclose(gb.linearized_F(d.theta21_deg, d.theta3_deg), d.F, atol=1e-10)


def test_free_six_angle_design_respects_its_conditioning_bound():
    d = gb.design(free="gyro2+gyro3", min_singular_value=0.3)
    assert d.success and d.theta2_deg.shape == (3,)
    # IPOPT meets inequality constraints to its tolerance (measured 1e-8 below the bound)
    assert d.sigma_min_output >= 0.3 - 1e-6 and d.sigma_min_input >= 0.3 - 1e-6
    assert d.min_singular_value == 0.3
    s = np.linalg.svd(d.orientation.input_axes, compute_uv=False)[-1]
    assert s == pytest.approx(d.sigma_min_input, abs=1e-12)
    loose = gb.design(free="gyro2+gyro3", min_singular_value=0.05)
    # reproduction-notes item 7c: a looser bound buys lower J with a worse-conditioned block
    assert loose.J < d.J and min(loose.sigma_min_input, loose.sigma_min_output) < 0.3


def test_paper_printed_convention_as_placement_reproduces_printed_J():
    d = gb.design(140.0, weights=(0.0, 1.0, 1.0), gyro1_deg=(180.0, 0.0, 0.0))
    assert d.success
    # printed A to 4 decimals, three diagonal entries: trace within 3 * 5e-4
    assert d.J == pytest.approx(np.trace(paper_data.EXAMPLE_A), abs=1.5e-3)
    assert d.J_lqr == pytest.approx(d.J, rel=1e-8)


def test_objective_variants_are_bounded_by_the_lqr_matrix():
    r = pr.paper_route(40.0)
    y0 = np.array([1.0, 0.0, 0.0])
    d = gb.design(40.0, y0=y0)
    assert d.success and d.J == pytest.approx(y0 @ d.P @ y0, rel=1e-12)
    assert d.J >= y0 @ r.A @ y0 * (1 - 1e-9)
    W = np.diag([1.0, 2.0, 3.0])
    d2 = gb.design(40.0, objective_matrix=W)
    assert d2.J == pytest.approx(np.trace(W @ d2.P), rel=1e-12)
    assert d2.J >= np.trace(W @ r.A) * (1 - 1e-9)


def test_no_stable_orientation_is_a_failed_result_not_numbers():
    d = gb.design(170.0)
    assert not d.success and np.isnan(d.J) and np.all(np.isnan(d.theta3_deg))
    assert "no stable orientation" in d.status


def test_ipopt_failure_is_reported(monkeypatch):
    import casadi as ca

    parts = nlp.nlp_parts("theta3", False)
    quick = ca.nlpsol("quick", "ipopt", {"x": parts["x"], "p": parts["p"], "f": parts["f"], "g": parts["g"]},
                      {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 1,
                       "error_on_fail": False, "show_eval_warnings": False})
    monkeypatch.setattr(solve, "solver", lambda free, conditioning: quick)
    d = gb.design(40.0)
    assert not d.success and d.status == "Maximum_Iterations_Exceeded" and np.isnan(d.J)


@pytest.mark.parametrize(
    "kwargs, exc, words",
    [
        (dict(free="theta2"), gb.InvalidParameterError, "free"),
        (dict(theta21_deg=0.0), gb.UncontrollableError, "rank W"),
        (dict(theta21_deg=180.0), gb.UncontrollableError, "theta21_deg"),
        (dict(min_singular_value=0.0), gb.InvalidParameterError, "min_singular_value"),
        (dict(min_singular_value=-0.2), gb.InvalidParameterError, "min_singular_value"),
        (dict(free="gyro2+gyro3", min_singular_value=1.5), gb.InvalidParameterError, r"\(0, 1\)"),
        (dict(x0_deg=(np.nan, 0.0, 0.0)), gb.InvalidParameterError, "x0_deg"),
        (dict(theta21_deg=np.nan), gb.InvalidParameterError, "theta21_deg"),
        (dict(n_starts=0), gb.InvalidParameterError, "n_starts"),
        (dict(y0=(0.0, 0.0, 0.0)), gb.InvalidParameterError, "y0"),
        (dict(objective_matrix=-np.eye(3)), gb.InvalidParameterError, "objective_matrix"),
    ],
)
def test_bad_input(kwargs, exc, words):
    with pytest.raises(exc, match=words):
        gb.design(**kwargs)


def test_sweep_bad_input():
    with pytest.raises(gb.InvalidParameterError, match="free"):
        gb.sweep([40.0], free="gyro2+gyro3")
    with pytest.raises(gb.InvalidParameterError, match="theta21_deg"):
        gb.sweep([40.0, np.nan])


def test_conditioning_tradeoff_is_monotone():
    t = dm.conditioning_tradeoff(bounds=(0.4, 0.3, 0.2), include_unconstrained=False)
    assert list(t.min_singular_value) == [0.4, 0.3, 0.2] and t.success.all()
    # a looser bound can only lower the optimum (nested feasible sets); 1e-9 for solver rounding
    assert t.J.is_monotonic_decreasing
    assert (t[["sigma_min_output", "sigma_min_input"]].min(axis=1) >= t.min_singular_value - 1e-6).all()


def test_conditioning_false_rejects_bounds():
    with pytest.raises(gb.InvalidParameterError, match="conditioning=False"):
        gb.design(free="gyro2+gyro3", conditioning=False, min_singular_value=0.3)


def test_design_plots(tmp_path):
    import matplotlib

    matplotlib.use("Agg")

    tab = dm.sweep(np.arange(20.0, 80.0, 10.0), progress=False)
    fig = plots.plot_J_landscape(tab, gb.design(40.0))
    paths = plots.save_figure(fig, tmp_path / "land")
    assert all(p.stat().st_size > 1000 for p in paths)
    assert fig.axes[0].get_yscale() == "log"
    plots.plot_design_angles(tab)
    with pytest.raises(gb.InvalidParameterError, match="sweep"):
        plots.plot_J_landscape(tab.drop(columns=["J_lqr"]))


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


def test_compiled_solver_gives_the_symbolic_solvers_result(tmp_path, monkeypatch):
    import casadi as ca

    from gyroblock.codegen import compile_nlp

    monkeypatch.setenv("GYROBLOCK_CACHE", str(tmp_path))
    parts = nlp.nlp_parts("theta3", False)
    S = ca.nlpsol("gyroblock_design_theta3", "ipopt", {"x": parts["x"], "p": parts["p"], "f": parts["f"]},
                  dict(nlp.IPOPT_OPTIONS))
    C = compile_nlp(S, "gyroblock_design_theta3", nlp.IPOPT_OPTIONS)
    if C is None:
        pytest.skip("no C compiler")
    assert len(list(tmp_path.glob("gyroblock_design_theta3_*.so"))) == 1
    prob = dm.DesignProblem(np.zeros(3), np.array([40.0, 0.0, 90.0]), "theta3", (1.0, 1.0, 1.0), np.eye(3), 0.0, 0.0)
    x0 = starts.grid_starts(prob, 1, 15.0)[0][0]  # a stable start
    a = S(x0=np.radians(x0[6:]), p=prob.nlp_parameters(x0))
    b = C(x0=np.radians(x0[6:]), p=prob.nlp_parameters(x0))
    # same IPOPT iterations on the same functions, compiled: equal to rounding
    np.testing.assert_allclose(b["x"].full(), a["x"].full(), rtol=0, atol=1e-10)
    assert S.stats()["return_status"] == C.stats()["return_status"] == "Solve_Succeeded"
    monkeypatch.setenv("GYROBLOCK_COMPILE", "0")
    assert compile_nlp(S, "gyroblock_design_theta3", nlp.IPOPT_OPTIONS) is None


@pytest.mark.slow
@pytest.mark.parametrize("t21", [152.0, 156.0])
def test_exhaustive_mode_finds_thin_stable_slivers(t21):
    """Measured: near 150-210 deg the stable set is a sliver (J > 2e3, sigma_min(M) < 0.05) that the
    default 15 deg start grid misses; the 6 deg grid of exhaustive mode finds it."""
    assert not gb.design(t21).success
    d = gb.design(t21, exhaustive=True)
    assert d.success and np.all(d.eigenvalues.real < 0)
    assert d.J > 1e3 and d.J >= d.J_lqr and d.sigma_min_output < 0.1
