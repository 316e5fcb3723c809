"""Tests of gyroblock.block: a block of n >= 3 gyros, its constructors, JSON, and refusals by name."""

import dataclasses
import math

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.block import MAX_GYROS, require_gyros
from gyroblock.params import PAPER_GYRO

# the regular tetrahedron's four input axes (the four-gyro cone at 54.7356 deg) and the six
# normals of a dodecahedron's faces: classic redundant geometries, as input axes of gyros
_PHI = (1 + 5 ** 0.5) / 2


def _frames(input_axes):
    """Proper rotations whose second row (the input axis) is each of ``input_axes``."""
    out = []
    for h in np.asarray(input_axes, float):
        h = h / np.linalg.norm(h)
        a = np.array([1.0, 0.0, 0.0]) if abs(h[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        o = np.cross(h, a)
        o /= np.linalg.norm(o)
        out.append(np.vstack([o, h, np.cross(o, h)]))
    return np.array(out)


CONE4 = [[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]
DODECA6 = [[0, 1, _PHI], [0, -1, _PHI], [1, _PHI, 0], [-1, _PHI, 0], [_PHI, 0, 1], [-_PHI, 0, 1]]


@pytest.mark.parametrize("axes", [CONE4, DODECA6], ids=["cone4", "dodecahedron6"])
def test_redundant_blocks_construct_print_and_round_trip(axes):
    N = _frames(axes)
    b = gb.Block.from_dcm(N)
    assert b.n == len(axes) and not b.is_free
    np.testing.assert_allclose(b.dcms, N, atol=1e-14)  # the Euler angles rebuild each frame
    H = b.input_axes
    # the classic optimality of these geometries: H^T H = (n/3) I
    np.testing.assert_allclose(H.T @ H, len(axes) / 3 * np.eye(3), atol=1e-12)
    text = repr(b)
    assert f"{len(axes)} gyros" in text and all(f"gyro {i + 1}:" in text for i in range(len(axes)))
    again = gb.Block.from_json(b.to_json())
    assert again == b and hash(again) == hash(b)


def test_free_blocks_round_trip_with_their_free_angles():
    b = gb.Block.free(5)
    assert b.n == 5 and b.free_mask[1:].all() and not b.free_mask[0].any()
    again = gb.Block.from_json(b.to_json())
    assert again == b and again.free_mask.tolist() == b.free_mask.tolist()
    assert "free" in repr(b)


def test_the_papers_placement():
    b = gb.Block.paper(40.0)
    assert b.is_paper_placement and b.theta21_deg == 40.0 and b.free_mask[2].all()
    d = gb.Block.paper(40.0, (283.5, 23.9, 190.1))
    assert d.orientation == gb.BlockOrientation.paper(40.0, (283.5, 23.9, 190.1))
    pp = gb.Block.paper(140.0, convention="paper-printed")
    np.testing.assert_allclose(pp.dcms[0], np.diag([1.0, -1.0, -1.0]), atol=1e-15)
    assert pp.with_angles(3, (1.0, 2.0, 3.0)).angles_deg[2] == (1.0, 2.0, 3.0)


def test_a_design_carries_its_block():
    d = gb.design(gb.Block.paper(40.0))
    ref = gb.design(40.0)
    assert d.J == ref.J and d.block.orientation == ref.orientation and not d.block.is_free
    np.testing.assert_array_equal(d.block.input_axes, ref.orientation.input_axes)


@pytest.mark.parametrize("make, words", [
    (lambda: gb.Block.from_euler(np.zeros((2, 3))), "3 to 12 gyros"),
    (lambda: gb.Block.from_euler(np.zeros((MAX_GYROS + 1, 3))), "3 to 12 gyros"),
    (lambda: gb.Block.from_euler(np.zeros((4, 2))), r"shape \(n, 3\)"),
    (lambda: gb.Block.from_euler([[0, 0, 0], [0, 0, math.inf], [0, 0, 0]]), "infinite"),
    (lambda: gb.Block.from_dcm(np.tile(2 * np.eye(3), (3, 1, 1))), "proper rotation"),
    (lambda: gb.Block.paper(40.0, (1.0, 2.0)), "three angles"),
    (lambda: gb.Block.paper(40.0, convention="sideways"), "convention"),
    (lambda: gb.Block.from_json("{}"), "schema"),
    (lambda: gb.Block.from_json("not json"), "not JSON"),
    (lambda: gb.Block.free(2), "n"),
])
def test_bad_input_is_refused_by_name(make, words):
    with pytest.raises(gb.InvalidParameterError, match=words):
        make()


def test_functions_that_need_three_gyros_refuse_others_by_name():
    b4 = gb.Block.free(4)
    with pytest.raises(gb.UnsupportedBlockError, match="gb.design of a block of 4 gyros supports criteria"):
        gb.design(b4, criterion="transient+noise")  # the three-gyro criteria; n != 3 goes to gb.design_redundant
    with pytest.raises(gb.UnsupportedBlockError, match="supports blocks of 3 gyros"):
        b4.orientation
    with pytest.raises(gb.UnsupportedBlockError, match="free angles"):
        require_gyros(gb.Block.paper(40.0), 3, "gb.simulate", allow_free=False)
    with pytest.raises(gb.UnsupportedBlockError, match="gyro 1 fixed"):  # gyro 3 half free: no such design
        gb.design(gb.Block.from_euler([[0, 0, 0], [40, 0, 90], [math.nan, 10, 20]]))
    six = gb.design(gb.Block.free(3), progress=False)  # gyros 2 and 3 free: the six-angle design
    assert six.free == "gyro2+gyro3" and six.success


def test_the_experiments_take_a_designed_block_as_its_angles():
    """simulate_step and monte_carlo of ``d.block`` are the runs of its angles: the same block, the same numbers."""
    d = gb.design(40.0)
    s_block, s_angles = gb.simulate_step(d.block, n_points=201), gb.simulate_step(40.0, d.theta3_deg, n_points=201)
    np.testing.assert_array_equal(s_block.x, s_angles.x)
    budget = gb.ErrorBudget(misalignment_arcmin=3.0, param_spread=0.02)
    m_block = gb.monte_carlo(d.block, budget=budget, runs=2, seed=5)
    m_angles = gb.monte_carlo(40.0, d.theta3_deg, budget=budget, runs=2, seed=5)
    cols = [c for c in m_angles.select_dtypes("number") if not c.startswith("wall")]
    np.testing.assert_array_equal(m_block[cols].to_numpy(), m_angles[cols].to_numpy())


@pytest.mark.parametrize("call, words", [
    (lambda b: gb.simulate_step(b), "simulation's orientation supports blocks of 3 gyros, got a block of 4"),
])
def test_the_experiments_refuse_a_block_of_four_by_name(call, words):
    with pytest.raises(gb.UnsupportedBlockError, match=words):
        call(gb.Block.from_euler(np.zeros((4, 3))))


def test_a_block_given_with_angles_of_its_own_is_refused():
    b = gb.Block.paper(40.0, (10.0, 20.0, 30.0))
    with pytest.raises(gb.InvalidParameterError, match="carries its own angles; got it with theta3_deg"):
        gb.simulate_step(b, (1.0, 2.0, 3.0))
    with pytest.raises(gb.InvalidParameterError, match="got it with gyro1_deg"):
        gb.monte_carlo(b, gyro1_deg=(180.0, 0.0, 0.0), runs=2)


def test_the_design_refuses_a_block_of_different_gyros_by_name():
    """Criterion (8) is in tau = (H/A) t of identical gyros: a block of different ones is refused, not mis-designed."""
    other = dataclasses.replace(PAPER_GYRO, H=1.1 * PAPER_GYRO.H)
    blk = gb.Block.paper(40.0, params=[PAPER_GYRO, other, PAPER_GYRO])
    for call, what in ((gb.design, "gb.design"), (gb.sweep, "gb.sweep"), (gb.paper_route, "gb.paper_route")):
        with pytest.raises(gb.UnsupportedBlockError, match=f"{what} works in tau = \\(H/A\\) t.*2 different ones"):
            call(blk) if call is not gb.sweep else call([40.0], block=gb.Block.paper(0.0, params=blk.params))
    s = gb.simulate(gb.Block.paper(40.0, (10.0, 20.0, 30.0), params=blk.params), None, 0.1, 0.05, n_points=51)
    assert s.block.params == blk.params  # the simulation takes them
