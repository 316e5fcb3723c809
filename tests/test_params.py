"""Tests of gyroblock.params."""

import dataclasses

import numpy as np
import pytest

import gyroblock as gb


def test_paper_defaults():
    g = gb.GyroParams()
    assert (g.H, g.A, g.B, g.c, g.kappa) == (1.0, 1e-3, 1e-3, 0.144, 10.0)
    assert g.h == pytest.approx(1000.0)
    assert g.regulator_order == 0


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        gb.GyroParams().H = 2.0


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(H=-1.0), "H"),
        (dict(H=0.0), "H"),
        (dict(A=-1e-3), "A"),
        (dict(A=np.nan), "A"),
        (dict(B=np.inf), "B"),
        (dict(c=-0.1), "c"),
        (dict(kappa=0.0), "kappa"),
        (dict(reg_den=()), "reg_den"),
        (dict(reg_den=(0.0, 0.0)), "reg_den"),
        (dict(reg_num=(1.0, 0.0, 1.0)), "reg_num"),
        (dict(reg_num=(np.nan,)), "reg_num"),
    ],
)
def test_invalid_gyro_params_name_the_field(kwargs, field):
    with pytest.raises(gb.InvalidParameterError, match=field):
        gb.GyroParams(**kwargs)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        # subnormal: no physical value in any unit of the paper's (H = 1)
        (dict(A=1e-320), r"A must be of magnitude >= 2.22507e-308 \(a normal float\), got 1e-320"),
        (dict(H=5e-324), r"H must be of magnitude >= 2.22507e-308"),
        (dict(B=-1e-310), r"B must be 0 or of magnitude >= 2.22507e-308"),
        # a rate of (1) above 1e150 1/s: the model's products overflow (raw CVODES/LinAlg errors)
        (dict(H=1e300), (r"H=1e\+300 and A=0.001 make the rate \|H\|/A = 1e\+303 1/s .* expected A >= "
                         r"\|H\| / 1e\+150 = 1e\+150 or \|H\| <= 1e\+150 \* A = 1e\+147")),
        (dict(B=1e300), r"B=1e\+300 and A=0.001 .* \|B\| <= 1e\+150 \* A = 1e\+147"),
        (dict(B=-1e300), r"B=-1e\+300 and A=0.001"),
        (dict(c=1e300), r"c=1e\+300 and A=0.001"),
        (dict(kappa=1e300), r"kappa=1e\+300 and A=0.001"),
        (dict(A=1e-150), r"kappa=10.0 and A=1e-150 .* expected A >= \|kappa\| / 1e\+150 = 1e-149"),
    ],
)
def test_parameters_that_break_the_model_are_refused_by_name(kwargs, words):
    with pytest.raises(gb.InvalidParameterError, match=words):
        gb.GyroParams(**kwargs)


def test_the_rate_bound_is_a_bound_of_the_rates():
    from gyroblock.params import RATE_LIMIT

    assert RATE_LIMIT**2 < np.finfo(float).max / 1e8  # squares of the rates, with room for order-one factors
    g = gb.GyroParams(H=1e150, A=1.0, B=-1e150, c=1e150, kappa=1e150)  # at the limit: accepted
    assert g.h == RATE_LIMIT
    gb.GyroParams(H=1e-300, A=1e-300, B=0.0, c=0.0, kappa=1e-299)  # tiny units, ordinary rates: accepted


def test_weights():
    assert gb.Weights().a == (1.0, 1.0, 1.0)
    with pytest.raises(gb.InvalidParameterError, match="weights"):
        gb.Weights((1.0, -1.0, 1.0))
    with pytest.raises(gb.ShapeError, match="weights"):
        gb.Weights((1.0, 1.0))


def test_trailing_zero_coefficients_do_not_raise_the_order():
    g = gb.GyroParams(reg_den=(1.0, 0.0), reg_num=(1.0, 0.0))
    assert g.reg_den == (1.0,) and g.regulator_order == 0


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(H=True), "H"),  # a bool is not a number (it used to be taken as 1.0)
        (dict(kappa="10"), "kappa"),  # nor is a string (it used to be parsed)
        (dict(A=None), "A"),
        (dict(c=1 + 0j), "c"),
        (dict(reg_den=(1.0, True)), "reg_den"),
        (dict(reg_num=[[1.0], [2.0, 3.0]]), "reg_num"),
        (dict(B=[1.0, 2.0]), "B"),
    ],
)
def test_non_numbers_are_refused_by_field(kwargs, field):
    with pytest.raises(gb.InvalidParameterError, match=field):
        gb.GyroParams(**kwargs)


def test_weights_and_gyro_triples_refuse_junk():
    from gyroblock.params import as_gyro_triple, as_weights

    for bad in ((1.0, True, 1.0), "111", None, {"a": 1}):
        with pytest.raises(gb.InvalidParameterError, match="weights"):
            as_weights(bad)
    for bad in (1.0, "gyro", [gb.PAPER_GYRO] * 2, [gb.PAPER_GYRO, gb.PAPER_GYRO, 1.0]):
        with pytest.raises(gb.InvalidParameterError, match="params"):
            as_gyro_triple(bad)
    assert as_gyro_triple(None) == (gb.PAPER_GYRO,) * 3
    assert as_weights((2, 1, 0.5)).a == (2.0, 1.0, 0.5)
