"""Tests of gyroblock.audit: every printed number, both conventions, statuses computed by the checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.reports import audit as ga
from gyroblock import paper_data as pdat

SMALL = {"band_step_deg": 10.0, "n_points": 1001}


@pytest.fixture(scope="module")
def result():
    return ga.audit(**SMALL)


def _row(table, quantity, section_part=""):
    sel = table[(table.quantity == quantity) & table.section.str.contains(section_part, regex=False)]
    assert len(sel) == 1, (quantity, section_part, len(sel))
    return sel.iloc[0]


def test_columns_and_statuses(result):
    t = result.table
    assert list(t.columns) == ga.AUDIT_COLUMNS
    assert set(t.status) == {"reproduced", "differs"}
    assert set(t.physical_status) | set(t.paper_printed_status) <= {"reproduced", "differs"}
    assert (t.reason.str.len() > 20).all() and (t.check.str.len() > 0).all()
    # the overall status is "reproduced in at least one convention"
    either = (t.physical_status == "reproduced") | (t.paper_printed_status == "reproduced")
    assert (t.status == np.where(either, "reproduced", "differs")).all()


def test_every_printed_number_is_audited(result):
    printed = result.table.printed.to_numpy()

    def present(v):
        return np.any(np.isclose(printed, v, rtol=0, atol=1e-12))

    iu = ([0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2])
    numbers = [*pdat.EXAMPLE_A[iu], *pdat.EXAMPLE_N3.ravel(), *pdat.EXAMPLE_THETA3_DEG, *pdat.BEST_THETA3_DEG,
               *pdat.PRINTED_BAND_DEG, pdat.SPEEDUP_CLAIM, pdat.SETTLED_AFTER_S, pdat.STATIC_ERROR_PCT_CLAIM,
               pdat.CLASSIC_ERROR_PCT_CLAIM, pdat.STEP_RAD_S, 1.0, 1e-3, 0.144, 10.0]
    missing = [v for v in numbers if not present(v)]
    assert not missing
    assert len(result.table) >= len(numbers)


def test_the_findings_of_the_reproduction_notes(result):
    t = result.table
    a = t[t.quantity.str.fullmatch(r"A\d\d")]
    assert len(a) == 6 and (a.paper_printed_status == "reproduced").all() and (a.physical_status == "differs").all()
    np.testing.assert_allclose(a.paper_printed, pdat.EXAMPLE_A[([0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2])], atol=2e-4)
    assert _row(t, "A11").physical == pytest.approx(gb.paper_route(140.0).A[0, 0], abs=1e-12)
    n3 = t[t.quantity.str.fullmatch(r"n3_\d\d")]
    assert len(n3) == 9 and (n3.status == "differs").all()
    assert n3.physical.isna().all()  # no admissible branch at 140 deg in the physical convention
    rel = t[t.quantity.str.startswith("distance of the relabelled")].iloc[0]
    assert rel.paper_printed < 1e-4 and rel.paper_printed_status == "reproduced" and rel.status == "reproduced"
    assert result.relabelling.perm[:2] == (1, 0) and result.relabelling.distance < 1e-4
    assert "printed row 2" in rel.reason and "printed row 1" in rel.reason
    for label in ("printed N^3", "printed theta^3"):
        row = t[t.quantity.str.startswith(f"max Re eig F of the {label}")].iloc[0]
        assert row.physical > 0 and row.paper_printed > 0 and row.status == "differs"
    th = t[t.section.str.contains("220 deg") & t.quantity.str.fullmatch(r"theta3_\d \(deg\)")]
    assert len(th) == 3 and (th.status == "differs").all()
    consist = t[t.quantity.str.contains("from the printed N")]
    assert len(consist) == 3 and (consist.status == "reproduced").all()
    lo, hi = _row(t, "lower edge (deg)"), _row(t, "upper edge (deg)")
    assert (lo.paper_printed, hi.paper_printed) == (140.0, 220.0)  # on the 10 deg grid of SMALL
    assert lo.physical_status == hi.physical_status == "differs" and lo.status == hi.status == "reproduced"
    assert result.bands["physical"] == [(320.0, 40.0)]
    assert _row(t, "rank W at theta21 = 0").status == "reproduced"
    sim_params = t[t.section.str.contains("simulation parameters")]
    assert len(sim_params) == 6 and (sim_params.status == "reproduced").all()
    assert _row(t, "static error of x (%)").status == "reproduced"
    classic = _row(t, "classic reading error of a gyro (%) (gyro 1)")
    assert classic.status == "differs" and 0.5 < classic.physical < 2.0
    s = result.simulations["physical"]
    assert classic.physical == pytest.approx(abs(s.classic_error_pct[0]), rel=1e-12)
    assert _row(t, "x settles ~4 times faster than the gyros (ratio)").physical == pytest.approx(s.settling_ratio)


def test_statuses_are_computed_not_typed(monkeypatch):
    """Changing a printed number changes the status of its row (and only the check decides)."""
    A = pdat.EXAMPLE_A.copy()
    A[0, 0] += 0.01
    monkeypatch.setattr(pdat, "EXAMPLE_A", A)
    monkeypatch.setattr(pdat, "CLASSIC_ERROR_PCT_CLAIM", 1.0)
    t = ga.audit(**SMALL).table
    assert _row(t, "A11").status == "differs" and _row(t, "A22").status == "reproduced"
    assert _row(t, "classic reading error of a gyro (%) (gyro 1)").status == "reproduced"


def test_check():
    assert ga.Check("abs", 0.1).passes(1.0, 1.05) and not ga.Check("abs", 0.1).passes(1.0, 1.2)
    assert ga.Check("rel", 0.25).passes(4.0, 4.9) and not ga.Check("rel", 0.25).passes(4.0, 5.1)
    assert ga.Check("angle", 0.05).passes(359.99, 0.01) and not ga.Check("angle", 0.05).passes(10.0, 10.1)
    assert ga.Check("le_factor", 10).passes(1e-7, 1e-14) and not ga.Check("le_factor", 10).passes(1e-7, 2e-6)
    assert ga.Check("lt").passes(0.0, -1.0) and not ga.Check("lt").passes(0.0, 0.5)
    for c in (ga.Check("abs", 1.0), ga.Check("lt")):
        assert not c.passes(0.0, math.nan) and not c.passes(math.nan, 0.0)
    assert "0.1" in ga.Check("abs", 0.1).describe()
    with pytest.raises(gb.InvalidParameterError, match="kind"):
        ga.Check("approx")


def test_best_relabelling_finds_an_exact_branch():
    r = gb.paper_route(140.0, "paper-printed")
    b = r.admissible_branches[0]
    scrambled = np.diag([1, -1, 1]) @ b.N3[[1, 0, 2]]
    best = ga.best_relabelling(scrambled, 140.0, "paper-printed")
    assert best.distance < 1e-12
    assert min(np.max(np.abs(best.N3 - c.N3)) for c in r.admissible_branches) < 1e-12
    none = ga.best_relabelling(pdat.EXAMPLE_N3, 140.0, "physical")
    assert math.isinf(none.distance)


def test_summary(result):
    s = result.summary()
    assert sum(s["counts"].values()) == len(result.table)
    assert s["counts"] == ga.status_counts(result.table)
