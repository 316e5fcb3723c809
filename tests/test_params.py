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


def test_weights():
    assert gb.Weights().a == (1.0, 1.0, 1.0)
    with pytest.raises(gb.InvalidParameterError, match="weights"):
        gb.Weights((1.0, -1.0, 1.0))
    with pytest.raises(gb.ShapeError, match="weights"):
        gb.Weights((1.0, 1.0))


def test_trailing_zero_coefficients_do_not_raise_the_order():
    g = gb.GyroParams(reg_den=(1.0, 0.0), reg_num=(1.0, 0.0))
    assert g.reg_den == (1.0,) and g.regulator_order == 0
