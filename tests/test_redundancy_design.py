"""The n-gyro design NLPs (gyroblock.redundancy.design): the classical static optimum and working blocks."""

import math

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.errors import InvalidParameterError
from gyroblock.redundancy import design as ds
from gyroblock.redundancy import geometry as geo
from gyroblock.redundancy.model import linearized_F_n


@pytest.fixture(scope="module")
def statics():
    return {n: ds.static_optimum(gb.Block.free(n)) for n in (4, 5, 6)}


@pytest.fixture(scope="module")
def four():
    b = gb.Block.free(4)
    return {c: ds.design_redundant(b, c, ds.RedundantDesignOptions(n_starts=3)) for c in ("transient", "floor", "one-failure")}


@pytest.mark.parametrize("n", [4, 5, 6])
def test_the_noise_optimal_geometry_is_the_classical_tight_frame(statics, n):
    """H^T H = (n/3) I to 1e-8 and trace((H^T H)^{-1}) = 9/n, the classical optimum."""
    H, factor, _ = statics[n]
    np.testing.assert_allclose(H.T @ H, n / 3 * np.eye(3), rtol=0, atol=1e-8)
    assert factor == pytest.approx(9.0 / n, rel=1e-10)


def test_the_four_gyro_optimum_is_the_magic_cone_and_the_six_gyro_one_the_dodecahedron_s_class(statics):
    """n = 4: every start reaches one geometry, the cone at 54.7356 deg (the cube's diagonals);
    n = 6: the optimum shares the dodecahedron's Gram spectrum (tight frames of 6 form a family)."""
    H4, _, n_geo = statics[4]
    assert n_geo == 1 and geo.same_geometry(H4, geo.cone_axes(4), tol=1e-6)
    assert geo.same_geometry(statics[6][0], geo.dodecahedron_axes(), tol=1e-8, strict=False)


def test_the_one_failure_static_optimum_of_four_is_the_tetrahedron_s():
    """Losing one of the cube's diagonals leaves Gram (4/3) I - (1/3) 1 1^T: trace of its inverse 3/4 + 3/4 + 3."""
    _, factor, _ = ds.static_optimum(gb.Block.free(4), "one-failure")
    assert factor == pytest.approx(4.5, rel=1e-8)


def test_designs_are_working_blocks(four):
    """Every design's inverse problem is asymptotically stable, J finite; the floor criteria stay
    under their cap and above the static bound 9/n; each criterion is best in its own measure."""
    t, f, o = four["transient"], four["floor"], four["one-failure"]
    for d in (t, f, o):
        assert d.success and not d.block.is_free
        assert np.max(np.linalg.eigvals(linearized_F_n(d.block)).real) < 0 and math.isfinite(d.J)
    assert f.J <= 1.5 * t.J * (1 + 1e-5) and o.J <= 1.5 * t.J * (1 + 1e-5)
    assert f.floor_factor >= 9.0 / 4 - 1e-9 and f.floor_factor <= t.floor_factor
    assert o.failure_factor <= f.failure_factor * (1 + 1e-6) and o.failure_factor >= 4.5 - 1e-9
    assert t.J <= f.J
    s = 0.5 * math.sqrt(4 / 3)
    for A in (t.block.input_axes, t.block.output_axes):
        assert np.linalg.svd(A, compute_uv=False)[-1] >= s - 1e-4  # a double eigenvalue at the bound: sqrt(1e-9)


def test_an_absolute_cap_trades_floor_for_transient():
    """A looser cap on J lowers the floor towards 9/n."""
    b = gb.Block.free(4)
    lo = ds.design_redundant(b, "floor", ds.RedundantDesignOptions(J_cap=20.0, n_starts=3))
    hi = ds.design_redundant(b, "floor", ds.RedundantDesignOptions(J_cap=200.0, n_starts=3))
    assert 9.0 / 4 <= hi.floor_factor < lo.floor_factor
    assert lo.J <= 20.0 * (1 + 1e-5) and hi.J <= 200.0 * (1 + 1e-5)


def test_refusals():
    with pytest.raises(InvalidParameterError, match="criterion"):
        ds.design_redundant(gb.Block.free(4), "noise")
    with pytest.raises(InvalidParameterError, match="n >= 4"):
        ds.design_redundant(gb.Block.free(3), "one-failure")
    with pytest.raises(InvalidParameterError, match="free angles"):
        ds.design_redundant(geo.block_from_axes(geo.cone_axes(4)))
    with pytest.raises(InvalidParameterError, match="J_cap_factor"):
        ds.RedundantDesignOptions(J_cap_factor=1.0)


def test_separated_axes_keep_every_pair_apart():
    """min_axis_angle_deg: |h_i . h_j| <= cos(bound) for every pair, at a floor no better than the tight frame's."""
    d = ds.design_redundant(gb.Block.free(5), "floor", ds.RedundantDesignOptions(J_cap=100.0, n_starts=3,
                                                                                  min_axis_angle_deg=45.0))
    assert d.success
    cos = geo.geometry_invariants(d.block.input_axes)["abs_cosines"]
    assert cos.max() <= math.cos(math.radians(45.0)) + 1e-7 and d.floor_factor >= 9.0 / 5 - 1e-9
    with pytest.raises(InvalidParameterError, match="min_axis_angle_deg"):
        ds.RedundantDesignOptions(min_axis_angle_deg=90.0)


def test_gb_design_routes_other_blocks_to_the_redundant_design():
    """gb.design(block of n != 3, criterion=...) is design_redundant's; its result's block carries H."""
    opts = ds.RedundantDesignOptions(n_starts=2)
    d = gb.design(gb.Block.free(4), criterion="transient", options=opts)
    ref = ds.design_redundant(gb.Block.free(4), "transient", opts)
    assert isinstance(d, ds.RedundantDesign) and d.block == ref.block and d.J == ref.J
    assert d.block.input_axes.shape == (4, 3)
    with pytest.raises(gb.UnsupportedBlockError, match="budget"):
        gb.design(gb.Block.free(4), budget=gb.ErrorBudget.reference())
