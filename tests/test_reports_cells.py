"""Tests of gyroblock.reports.cells: report cells, complex lists as text and back."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

import gyroblock as gb
from gyroblock.reports import cells


@given(st.lists(st.complex_numbers(allow_nan=True, allow_infinity=True), min_size=1, max_size=4))
def test_complex_list_text_round_trip(values):
    back = cells.parse_complex_list(cells.format_complex_list(values))
    for a, b in zip(values, back):
        for x, y in ((a.real, b.real), (a.imag, b.imag)):
            assert (math.isnan(x) and math.isnan(y)) or x == y


def test_complex_list_edge_cases():
    assert cells.format_complex_list(None) == "" and cells.parse_complex_list("") is None
    assert cells.parse_complex_list(float("nan")) is None
    with pytest.raises(gb.InvalidParameterError, match="eigenvalues"):
        cells.parse_complex_list("1+2j;abc")


def test_cells_are_formatted_for_a_report():
    assert cells.format_cell("theta21_deg", 40.0, integer=True) == "40"
    assert cells.format_cell("theta21_deg", 40.25) == "40.250"
    assert cells.format_cell("n3_12", -0.61354) == "-0.6135"
    assert cells.format_cell("settling_time_s", 0.00678) == "6.78"
    assert cells.format_cell("overshoot_mean_pct", 26.5888) == "26.6"
    assert cells.format_cell("J", float("nan")) == "" and cells.format_cell("success", True) == "yes"


def test_an_estimator_tuning_cell_is_its_number_not_e_notation_of_five():
    """The tuning as the estimators' labels write it (50 Hz, q=1e-06): never 5.000000e+00."""
    f = cells.format_cell
    assert [f("tuning", v) for v in (5.0, 500.0, 0.01, 1e-4, 1e-6, 3.45e-7)] == ["5", "500", "0.01", "1e-04", "1e-06",
                                                                                 "3.45e-07"]
    assert f("noise_rms_rad_s", 0.000505) == "5.05e-04" and f("bandwidth_hz", 86.25) == "86.2"
