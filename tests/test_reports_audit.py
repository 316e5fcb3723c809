"""Tests of gyroblock.reports.audit: every printed number, both conventions, statuses computed by the checks,
one definition of the Section 3 claims, and the candidate readings of the 3.3 % classic error."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pandas as pd
import pytest

import gyroblock as gb
from gyroblock import paper_data as pdat
from gyroblock.conventions import CONVENTIONS
from gyroblock.reports import audit as ga
from gyroblock.reports import table_io as tio
from tests.conftest import FOREIGN_POINTERS, compile_latex

SMALL = {"band_step_deg": 20.0, "n_points": 1001}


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
    either = (t.physical_status == "reproduced") | (t.paper_printed_status == "reproduced")
    assert (t.status == np.where(either, "reproduced", "differs")).all()
    # one status column says where: both, one convention, or neither
    for r in t.itertuples():
        ph, pp = r.physical_status == "reproduced", r.paper_printed_status == "reproduced"
        want = {(True, True): "reproduced (both)", (True, False): "reproduced (physical)",
                (False, True): "reproduced (paper-printed)", (False, False): "differs"}[(ph, pp)]
        assert r.verdict == want
    for bad in FOREIGN_POINTERS:
        assert not t.reason.str.contains(bad, regex=False).any()


def test_every_printed_number_is_audited(result):
    printed = result.table.printed.to_numpy()

    def present(v):
        return np.any(np.isclose(printed, v, rtol=0, atol=1e-12))

    iu = ([0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2])
    numbers = [*pdat.EXAMPLE_A[iu], *pdat.EXAMPLE_N3.ravel(), *pdat.EXAMPLE_THETA3_DEG, *pdat.BEST_THETA3_DEG,
               *pdat.PRINTED_BAND_DEG, pdat.SPEEDUP_CLAIM, pdat.SETTLED_AFTER_S, pdat.STATIC_ERROR_PCT_CLAIM,
               pdat.CLASSIC_ERROR_PCT_CLAIM, pdat.STEP_RAD_S, 1.0, 1e-3, 0.144, 10.0]
    assert not [v for v in numbers if not present(v)]
    assert len(result.table) >= len(numbers)


def test_the_findings(result):
    t = result.table
    a = t[t.quantity.str.fullmatch(r"A\d\d")]
    assert len(a) == 6 and (a.paper_printed_status == "reproduced").all() and (a.physical_status == "differs").all()
    assert _row(t, "A11").physical == pytest.approx(gb.paper_route(140.0).A[0, 0], abs=1e-12)
    n3 = t[t.quantity.str.fullmatch(r"n3_\d\d")]
    assert len(n3) == 9 and (n3.status == "differs").all() and n3.physical.isna().all()
    rel = t[t.quantity.str.startswith("distance of the relabelled")].iloc[0]
    assert rel.paper_printed < 1e-4 and rel.status == "reproduced" and math.isnan(rel.physical)
    assert result.relabelling.perm[:2] == (1, 0) and result.relabelling.distance < 1e-4
    for label in ("printed N^3", "printed theta^3"):
        row = t[t.quantity.str.startswith(f"max Re eig F of the {label}")].iloc[0]
        assert row.physical > 0 and row.paper_printed > 0 and row.status == "differs"
    lo, hi = _row(t, "lower edge (deg)"), _row(t, "upper edge (deg)")
    assert (lo.paper_printed, hi.paper_printed) == (140.0, 220.0)  # on the 20 deg grid of SMALL
    assert lo.physical_status == hi.physical_status == "differs" and lo.status == hi.status == "reproduced"
    sim_params = t[t.section.str.contains("simulation parameters")]
    assert len(sim_params) == 6 and (sim_params.status == "reproduced").all()
    assert _row(t, "static error of x (%)").status == "reproduced"
    classic = _row(t, "classic reading error of a gyro (%) (gyro 1)")
    s = result.simulations["physical"]
    assert classic.status == "differs" and classic.physical == pytest.approx(abs(s.classic_error_pct[0]), rel=1e-12)
    assert _row(t, "x settles ~4 times faster than the gyros (ratio)").physical == pytest.approx(s.settling_ratio)


def test_statuses_are_computed_not_typed(monkeypatch, result):
    """Changing a printed number changes the status of its row (and only the check decides)."""
    routes = {c: gb.paper_route(140.0, c) for c in CONVENTIONS}
    A = pdat.EXAMPLE_A.copy()
    A[0, 0] += 0.01
    monkeypatch.setattr(pdat, "EXAMPLE_A", A)
    rows = pd.DataFrame(ga.riccati_rows(routes))
    assert _row(rows, "A11").status == "differs" and _row(rows, "A22").status == "reproduced"
    monkeypatch.setattr(pdat, "CLASSIC_ERROR_PCT_CLAIM", 1.0)
    rows = pd.DataFrame(ga.claim_rows(result.simulations))
    assert _row(rows, "classic reading error of a gyro (%) (gyro 1)").status == "reproduced"


def test_claims_table_is_the_audit_s_section_3_claims(result):
    """One definition: the same quantities, printed values and project values as the audit's rows."""
    s = result.simulations["physical"]
    tab = ga.claims_table(s)
    assert list(tab.columns) == ["claim", "paper", "project", "reason"] and len(tab) == len(ga.CLAIMS)
    audit_rows = result.table[result.table.section == ga.SEC3]
    assert list(tab.claim) == list(audit_rows.quantity) == [c.quantity for c in ga.CLAIMS]
    for claim, r in zip(ga.CLAIMS, audit_rows.itertuples()):
        assert r.printed == claim.printed and r.physical == claim.value(s)
    assert f"{s.classic_error_pct[0]:.3g} %" in tab.loc[3, "project"] and "3.3" in tab.loc[3, "paper"]
    assert "gyro 2" in ga.claims_table(s, gyro=1).loc[3, "claim"]
    with pytest.raises(gb.InvalidParameterError, match="gyro"):
        ga.claims_table(s, gyro=3)
    with pytest.raises(gb.InvalidParameterError, match="step response"):
        ga.claims_table("not a simulation")


def test_the_candidate_readings_of_the_classic_error(result):
    c = result.classic_candidates
    assert set(c.convention) == set(CONVENTIONS)
    assert {"steady", "peak in 0-60 ms", "at 60 ms"} == set(c.reading)
    s = result.simulations["physical"]
    # the design's gyros: steady = the simulation's classic error; the peak = the max over 0..60 ms of the grid
    for i in range(3):
        mine = c[(c.convention == "physical") & (c.orientation == "design") & (c.gyro == i + 1)].set_index("reading")
        assert mine.loc["steady", "value_pct"] == pytest.approx(s.classic_error_pct[i], rel=1e-12)
        w = s.omega_input[-1, i]
        rel = (s.x_classic[s.t <= 0.06, i] - w) / w * 100
        assert mine.loc["peak in 0-60 ms", "value_pct"] == pytest.approx(np.max(rel), rel=1e-12)
        assert mine.loc["at 60 ms", "value_pct"] == pytest.approx(rel[-1], rel=1e-12)
    # matches: within half a unit of the printed last digit, and the audit row says which
    np.testing.assert_array_equal(c.matches_printed, (c.value_pct - 3.3).abs() <= ga.TOL_CLASSIC_PRINTED)
    row = _row(result.table, "classic reading error: the candidate nearest 3.3 % (%)")
    best_ph = c[c.convention == "physical"].value_pct.to_numpy()
    assert row.physical == best_ph[np.argmin(np.abs(best_ph - 3.3))]
    for r in c[c.matches_printed].itertuples():
        assert f"{r.value_pct:.3g} %" in row.reason
    # gyro 1 reads the same in every orientation of a convention: listed once per convention
    assert (c[(c.gyro == 1)].groupby("convention").size() == 3).all()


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
    assert math.isinf(ga.best_relabelling(pdat.EXAMPLE_N3, 140.0, "physical").distance)


def test_summary_and_files(result, tmp_path):
    s = result.summary()
    assert sum(s["counts"].values()) == len(result.table) and s["counts"] == ga.status_counts(result.table)
    assert len(s["classic_error_matches"]) == int(result.classic_candidates.matches_printed.sum())
    files = ga.write_audit(result, tmp_path, date="2026-01-01T00:00:00Z")
    pd.testing.assert_frame_equal(tio.read_json_table(files["json"]), result.table)
    md = files["md"].read_text()
    # one status column, each reason once as a numbered note
    assert "| status | note |" in md and "physical_status" not in md
    n_reasons = len(result.table.groupby(["section", "reason"]))
    assert md.count("\n1. ") == 1 and f"\n{n_reasons}. " in md and f"\n{n_reasons + 1}. " not in md
    if shutil.which("pdflatex"):
        status, log = compile_latex(tmp_path, "\\input{audit.tex}")
        assert status == 0 and "Overfull" not in log, log[-2000:]


def test_bad_arguments():
    with pytest.raises(gb.InvalidParameterError, match="t_end"):
        ga.audit(t_end=0.01)
    with pytest.raises(gb.InvalidParameterError, match="band_step_deg"):
        ga.audit(band_step_deg=0.0)
