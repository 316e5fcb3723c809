"""Tests of direct_design.search: the design at a theta^2_1 is a function of the block and the
options alone, whatever asks for it (design, any sweep, an extra start, an executor, the order of
the calls), and its record says what was tried."""

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.direct_design import DesignOptions, DesignProblem, search

# points of every kind: regular (grid), on the lattice and between its points, where the start
# grid has no stable point (continuation), where no design is found, and their mirror images
POINTS = (40.0, 123.4, 157.25, 170.5, 175.3, 176.0, 179.5, 183.0, 200.7)


def _same(a, b):
    """success equal; J to 1e-9 (1e-6 for the near-singular rows, J >= 1e3, known to about that)."""
    assert a.success == b.success, (a, b)
    if a.success:
        assert b.J == pytest.approx(a.J, rel=1e-9 if a.J < 1e3 else 1e-6)


def test_design_equals_the_row_of_every_sweep_that_holds_the_point(fresh_search):
    alone = {t: gb.design(t) for t in POINTS}
    grids = {
        "reversed": np.array(sorted(POINTS))[::-1],
        "shuffled, with neighbours": np.random.default_rng(3).permutation(
            np.concatenate([np.array(POINTS), np.array(POINTS) - 0.7])),
    }
    for name, g in grids.items():
        tab = gb.sweep(g, progress=False).set_index("theta21_deg")
        for t in POINTS:
            row = tab.loc[t]
            row = row.iloc[0] if row.ndim > 1 else row
            _same(alone[t], row)
            if alone[t].success:
                assert row.status == alone[t].status, name
                np.testing.assert_array_equal(
                    [row.theta3_1_deg, row.theta3_2_deg, row.theta3_3_deg], alone[t].theta3_deg)
    # what the near-180 search finds is the same either way, and some points have no design
    assert not all(d.success for d in alone.values()) and sum(d.success for d in alone.values()) >= 6


def test_an_extra_start_adds_to_the_search_and_never_removes_a_strategy():
    for t in (40.0, 170.5, 175.3, 200.7):
        d = gb.design(t)
        assert d.success, t
        again = gb.design(t, x0_deg=d.theta3_deg)
        _same(d, again)
        assert "given start" in [a.strategy for a in again.search.attempts]
        # the strategies of the search without the start all ran again
        assert [a.strategy for a in d.search.attempts] == [a.strategy for a in again.search.attempts
                                                             if a.strategy != "given start"]


def test_the_answer_does_not_depend_on_what_was_computed_before(fresh_search):
    first = gb.design(172.5)  # from an empty memory: its chain of lattice points computed here
    for t in (172.0, 173.0, 160.5):
        gb.design(t)
    _same(first, gb.design(172.5))
    search.clear_memo()
    _same(first, gb.design(172.5))


def test_serial_and_process_sweeps_give_identical_rows_near_180_deg():
    t = np.arange(168.0, 178.0, 0.5)
    serial = gb.sweep(t, progress=False)
    with ProcessPoolExecutor(2) as ex:
        par = gb.sweep(t, progress=False, executor=ex)
    cols = ["success", "J", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "branch", "status"]
    assert serial[cols].fillna(-1).values.tolist() == par[cols].fillna(-1).values.tolist()


def test_lattice_previous_steps_towards_90_or_270_deg():
    assert search.lattice_previous(176.3) == 176.0 and search.lattice_previous(176.0) == 175.0
    assert search.lattice_previous(3.5) == 4.0 and search.lattice_previous(3.0) == 4.0
    assert search.lattice_previous(90.0) is None and search.lattice_previous(90.5) == 90.0
    assert search.lattice_previous(200.25) == 201.0 and search.lattice_previous(270.0) is None
    assert search.lattice_previous(359.999999) == 359.0


def test_the_record_says_how_each_design_was_reached():
    d = gb.design(40.0)
    assert d.search.found_by == ("start grid",) and d.search.mirrored_from is None
    c = gb.design(170.5)
    assert c.search.attempt("start grid").stable_starts == 0
    assert c.search.found_by == ("continuation",) and c.search.attempt("continuation").source_deg == 170.0
    assert "continued from theta21 = 170 deg" in c.status
    m = gb.design(360.0 - 170.5)
    assert m.search.mirrored_from == 170.5 and m.J == pytest.approx(c.J, rel=1e-9)
    assert m.status == c.status + "; mirror image of theta21 = 170.5 deg"


def test_without_the_mirror_the_upper_half_circle_is_searched_itself():
    # W with a (1, 3) entry is not kept by the mirror R = diag(1, 1, -1): 300 deg is searched at 300 deg
    W = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 0.0], [0.5, 0.0, 2.0]])
    d = gb.design(300.0, objective=W)
    assert d.success and d.search.mirrored_from is None and d.theta21_deg == 300.0
    prob = DesignProblem(np.zeros(3), np.array([300.0, 0.0, 90.0]), "theta3", (1.0, 1.0, 1.0), W)
    assert search.canonical_point(prob, 300.0) == 300.0
    p = search.search_point(prob, DesignOptions(), 300.0)
    assert p.candidates and min(c.J for c in p.candidates) == pytest.approx(d.J, rel=1e-12)
