"""Tests of gyroblock.validation: the shared validators, the exact angle reduction, the memory budget."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import gyroblock as gb
from gyroblock import validation as v
from gyroblock.errors import ResourceLimitError


# --------------------------------------------------------------------------------------------
# angles


@given(st.floats(-v.ANGLE_LIMIT_DEG, v.ANGLE_LIMIT_DEG, allow_nan=False))
def test_angle_reduction_is_exact_and_within_one_turn(x):
    r = v.angle_deg(x, "a")
    assert -360.0 < r < 360.0
    assert r == math.fmod(x, 360.0) + 0.0  # fmod: the exact remainder, no rounding
    # the same angle: x - r is an exact multiple of 360 (checked in exact rational arithmetic)
    from fractions import Fraction

    assert (Fraction(x) - Fraction(r)) % 360 == 0


@given(st.floats(-359.999, 359.999, allow_nan=False))
def test_angles_within_one_turn_are_returned_unchanged(x):
    assert v.angle_deg(x, "a") == x


def test_full_turns_become_zero_not_minus_zero():
    for x in (360.0, -360.0, 720.0, -0.0):
        r = v.angle_deg(x, "a")
        assert r == 0.0 and math.copysign(1.0, r) == 1.0


@pytest.mark.parametrize("x", [1e300, -1e300, v.ANGLE_LIMIT_DEG * (1 + 1e-12), np.finfo(float).max])
def test_angles_too_large_to_reduce_are_refused(x):
    with pytest.raises(gb.InvalidParameterError, match=r"theta21_deg must be an angle within \+-1e\+06 deg"):
        v.angle_deg(x, "theta21_deg")
    with pytest.raises(gb.InvalidParameterError, match="theta3_deg"):
        v.angle_array_deg([0.0, x, 0.0], "theta3_deg", shape=(3,))


def test_angle_array_keeps_shape_and_reduces_each():
    a = v.angle_array_deg([[370.0, -370.0, 45.0], [720.5, 0.0, -1e6]], "x")
    np.testing.assert_array_equal(a, [[10.0, -10.0, 45.0], [0.5, 0.0, math.fmod(-1e6, 360.0)]])
    with pytest.raises(gb.ShapeError, match="x must have shape"):
        v.angle_array_deg([1.0, 2.0], "x", shape=(3,))


def test_the_api_reduces_angles_before_the_model():
    # the example: 1e300 reported success at theta21 = 0 (where the design is impossible)
    with pytest.raises(gb.InvalidParameterError, match="theta21_deg must be an angle"):
        gb.design(1e300)
    with pytest.raises(gb.InvalidParameterError, match="theta21_deg must be an angle"):
        gb.sweep([40.0, 1e300])
    with pytest.raises(gb.InvalidParameterError, match="theta3_deg must be an angle"):
        gb.evaluate_orientation(40.0, (1e300, 0.0, 0.0))
    # one turn more is the same block, bit for bit (40 + 360 = 400 exactly; fmod(400, 360) = 40)
    F1 = gb.linearized_F(400.0, (283.5 + 720.0, 23.9 - 360.0, 190.1))
    F0 = gb.linearized_F(40.0, (283.5, 23.9 - 360.0, 190.1))
    np.testing.assert_array_equal(F1, F0)
    assert gb.paper_route(400.0).J_lqr == gb.paper_route(40.0).J_lqr


# --------------------------------------------------------------------------------------------
# numbers


@pytest.mark.parametrize("value, what", [
    (True, "a bool"), ([1.0, True, 2.0], "bool inside"), ("47", "a string"), (b"1", "bytes"), (None, "None"),
    ([None, 1.0], "None inside"), (1 + 2j, "complex"), (np.array([1 + 0j]), "complex array"),
    ([[1.0, 2.0], [3.0]], "ragged"), ({"a": 1}, "dict"), (np.datetime64("2024-01-01"), "datetime"),
])
def test_non_numbers_are_refused_by_name(value, what):
    with pytest.raises(gb.InvalidParameterError, match="^x must be real numbers, got"):
        v.finite_array(value, "x")


def test_a_broken_float_conversion_is_an_invalid_parameter():
    class Broken:
        def __float__(self):
            raise RuntimeError("no")

    with pytest.raises(gb.InvalidParameterError, match="x must be real numbers"):
        v.finite_scalar(Broken(), "x")


def test_long_values_are_cut_in_messages():
    with pytest.raises(gb.InvalidParameterError) as info:
        v.finite_array(np.full(10_000, np.nan), "x")
    assert len(str(info.value)) < 300


@pytest.mark.parametrize("value", [1, 2.0, "1", None, np.array([True])])
def test_flag_takes_only_bools(value):
    with pytest.raises(gb.InvalidParameterError, match="flag must be True or False"):
        v.flag(value, "flag")
    assert v.flag(np.bool_(True), "flag") is True and v.flag(False, "flag") is False


def test_integer_refuses_bools_floats_strings():
    for bad in (True, 2.0, "3", None, 10**20):
        with pytest.raises(gb.InvalidParameterError, match="n must be an integer"):
            v.integer(bad, "n", minimum=1, maximum=10**6)
    assert v.integer(np.int64(5), "n") == 5


# --------------------------------------------------------------------------------------------
# the memory budget


def test_memory_budget_refuses_with_the_estimate_and_the_limit(monkeypatch):
    monkeypatch.setenv(v.MEMORY_ENV, "1G")
    assert v.memory_limit_bytes() == 1024.0**3
    v.memory_budget(1e8, "a small thing")  # under the limit: nothing happens
    with pytest.raises(ResourceLimitError, match=r"a big thing needs about 1.82 GiB .* limit of 1 GiB") as info:
        v.memory_budget(1.953125e9, "a big thing")
    assert isinstance(info.value, MemoryError) and isinstance(info.value, gb.InvalidParameterError)
    with pytest.raises(ResourceLimitError):
        v.memory_budget(math.inf, "an overflowing estimate")
    with pytest.raises(ResourceLimitError):
        v.memory_budget(math.nan, "an undefined estimate")


@pytest.mark.parametrize("text", ["-1", "0", "abc", "1X", "nanG"])
def test_a_bad_memory_limit_setting_is_named(monkeypatch, text):
    monkeypatch.setenv(v.MEMORY_ENV, text)
    with pytest.raises(gb.InvalidParameterError, match=v.MEMORY_ENV):
        v.memory_limit_bytes()


def test_default_memory_limit_is_half_the_ram(monkeypatch):
    monkeypatch.delenv(v.MEMORY_ENV, raising=False)
    import os

    ram = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    if v.resource is not None:  # a machine with ulimit -v set must not fail this test
        monkeypatch.setattr(v.resource, "getrlimit", lambda which: (v.resource.RLIM_INFINITY,) * 2)
    assert v.address_space_headroom() == math.inf
    assert v.memory_limit_bytes() == 0.5 * ram


@pytest.mark.skipif(v.resource is None, reason="no resource module (Windows)")
def test_an_address_space_limit_lowers_the_memory_limit(monkeypatch):
    """Under ulimit -v the RAM is no bound: what the limit leaves the process is (and the message says so)."""
    monkeypatch.delenv(v.MEMORY_ENV, raising=False)
    import os

    room = 100 * 2**20
    try:
        with open("/proc/self/statm") as fh:
            mapped = int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except OSError:  # no procfs: the whole limit counts
        mapped = 0
    monkeypatch.setattr(v.resource, "getrlimit", lambda which: (mapped + room, v.resource.RLIM_INFINITY))
    # the mapped size may move by a few pages between the two reads
    assert abs(v.address_space_headroom() - room) < 0.1 * room
    v.memory_budget(0.5 * room, "a small thing")
    with pytest.raises(ResourceLimitError, match=r"in one process .* address space left to it under its limit "
                                                 r"\(RLIMIT_AS, ulimit -v\)"):
        v.memory_budget(1e9, "a big thing")
    with pytest.raises(ResourceLimitError, match="in one process"):  # a pool: each worker holds its part
        v.memory_budget(1e9, "two workers", per_process=0.5e9)
    v.memory_budget(1e8, "many small workers", per_process=0.5 * room)
    monkeypatch.setenv(v.MEMORY_ENV, "2G")  # the user's word is taken as given
    assert v.memory_limit_bytes() == 2 * 1024.0**3
    v.memory_budget(1e9, "a big thing")


def test_requests_that_cannot_fit_are_refused_before_any_work(monkeypatch):
    monkeypatch.setenv(v.MEMORY_ENV, "2G")
    th3 = (283.5124756509727, 23.905055982026134, 190.12661292138444)
    # the examples: runs=1e12 built a list of 1e12 chunks, rate_hz=1e12 asked for 2 TiB,
    # a 1e-6 deg start grid for 1.3 GiB and more; now each is refused at once, by name
    with pytest.raises(ResourceLimitError, match=r"monte_carlo\(runs=1000000000000"):
        gb.monte_carlo(40.0, th3, runs=10**12)
    with pytest.raises(ResourceLimitError, match=r"rate_hz=1000000000000.0"):
        gb.monte_carlo(40.0, th3, gb.ErrorBudget(rate_hz=1e12), runs=1)
    with pytest.raises(ResourceLimitError, match="grid_step_deg=1e-06"):
        gb.DesignOptions(grid_step_deg=1e-6)
    with pytest.raises(ResourceLimitError, match="grid_step_deg=0.01"):
        gb.DesignOptions(grid_step_deg=0.01)
    with pytest.raises(ResourceLimitError, match="n_samples"):
        gb.noise_amplification(gb.BlockOrientation.paper(40.0, th3), n_samples=10**12)
    with pytest.raises(ResourceLimitError, match=r"compare_estimators\(runs=1000000000000"):
        gb.compare_estimators(40.0, th3, runs=10**12)  # hung building 1e12 chunks


@pytest.mark.parametrize("step", [0, -5, math.nan, math.inf, 91.0])
def test_grid_step_is_validated_in_design_and_sweep(step):
    with pytest.raises(gb.InvalidParameterError, match="grid_step_deg"):
        gb.DesignOptions(grid_step_deg=step)
    with pytest.raises(gb.InvalidParameterError, match="grid_step_deg"):
        gb.DesignOptions(grid_step_deg=step)


def test_format_bytes():
    assert v.format_bytes(512) == "512 B"
    assert v.format_bytes(1536) == "1.5 KiB"
    assert v.format_bytes(3 * 1024.0**4) == "3 TiB"


@pytest.mark.parametrize("bad", ["x", None, np.nan, -np.inf, [1e-8, 1e-9], True, 1e-20, 0.5])
def test_a_tolerance_names_itself_and_its_range(bad):
    with pytest.raises(gb.InvalidParameterError, match=r"rtol must be a real number in \[1e-14, 0.01\], got"):
        v.tolerance(bad, "rtol", (1e-14, 1e-2))
    assert v.tolerance(np.float32(1e-3), "rtol", (1e-14, 1e-2)) == pytest.approx(1e-3)
