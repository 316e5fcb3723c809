"""The n-gyro comparison table (gyroblock.redundancy.comparison)."""

import math

import numpy as np
import pytest

from gyroblock.redundancy import comparison as cp
from gyroblock.redundancy.design import RedundantDesignOptions


@pytest.fixture(scope="module")
def table():
    return cp.floor_comparison((3, 4), J_cap=100.0, options=RedundantDesignOptions(n_starts=2))


def test_columns_and_rows(table):
    assert tuple(table.columns) == cp.COMPARISON_COLUMNS
    assert list(table["design"][table["n"] == 4]) == ["static optimum (tight frame)", "floor", "transient", "one-failure"]


def test_the_static_optima_follow_the_sqrt_3_over_n_law(table):
    """Tight frames: floor factor 9/n, noise variance 3/n of one gyro's; the p95 floor ratio is
    sqrt(3/4) up to the rate direction's effect on D (a few %)."""
    st = table[table["design"].str.startswith("static")]
    np.testing.assert_allclose(st["floor_factor"], 9.0 / st["n"], rtol=1e-8)
    noise = st["noise_rms_rad_s"].to_numpy()
    assert noise[1] / noise[0] == pytest.approx(math.sqrt(3 / 4), rel=1e-8)
    ratio = float(st["floor_pct"].iloc[1] / st["floor_pct"].iloc[0])
    assert ratio == pytest.approx(math.sqrt(3 / 4), rel=0.05)


def test_capped_floors_sit_between_the_static_optimum_and_the_transient_design(table):
    for n in (3, 4):
        rows = table[table["n"] == n].set_index("design")
        assert rows.loc["static optimum (tight frame)", "floor_factor"] <= rows.loc["floor", "floor_factor"] \
            <= rows.loc["transient", "floor_factor"]
        assert rows.loc["floor", "J"] <= 100.0 * (1 + 1e-5)
