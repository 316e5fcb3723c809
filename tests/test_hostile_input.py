"""Property-based tests: the public API (``gyroblock.__all__``) and the CLI under hostile input.

Every call with one argument replaced by a hostile value (NaN, inf, huge, subnormal and negative
zero floats, huge and negative integers, bools, None, strings, bytes, arrays and lists of the
wrong shape, dicts, arbitrary objects) either returns a result or raises a
:class:`gyroblock.GyroblockError`, never a raw numpy/CasADi/Python exception, a crash or a hang
(each test is bounded by pytest-timeout). The other arguments are valid and chosen cheap, so that
the valid examples (a hostile strategy also draws valid values) run the real computation fast.
"""

from __future__ import annotations

import io
import math
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gyroblock as gb
from gyroblock.redundancy import FDIOptions
from gyroblock.redundancy.geometry import block_from_axes, cone_axes
from gyroblock.cli import main

TH3_40 = (283.5124756509727, 23.905055982026134, 190.12661292138444)  # the J-optimal gyro 3 at 40 deg
O40 = gb.BlockOrientation.paper(40.0, TH3_40)
CONE4 = block_from_axes(cone_axes(4))  # the four-gyro cone at 54.7356 deg
F40 = gb.linearized_F(40.0, TH3_40)


class Weird:
    """An object of no expected type, whose conversions all fail."""

    def __repr__(self) -> str:
        return "Weird()"

    def __float__(self) -> float:
        raise TypeError("no float")

    def __len__(self) -> int:
        raise TypeError("no len")


SPECIAL = [
    0.0, -0.0, 5e-324, 2.2e-308, 1e-300, 1e300, -1e300, 1.7976931348623157e308, math.nan, math.inf, -math.inf,
    -1.0, 1.0, 0.5, 47.0, 180.0, 360.0, 720.0, 1e6 + 0.5, 1e7,
    0, 1, -1, 2, 3, 2**31, 2**63, -(2**63), 10**30,
    True, False, None, "", "47", "abc", "nan", b"1", "theta3",
    [], [1.0], [1.0, 2.0], [1.0, 2.0, 3.0], [1.0, 2.0, 3.0, 4.0], [[1.0, 2.0, 3.0]], [math.nan] * 3, [1e300] * 3,
    [True, False, True], ["a", "b", "c"], [None, 1.0, 2.0], (1, 2, 3), np.zeros(0), np.zeros((2, 2)), np.eye(3),
    np.full(3, np.inf), np.zeros((3, 3, 3)), np.array(["x", "y", "z"]), np.array([1 + 1j, 2, 3]),
    {}, {"a": 1}, {"beta_rad": -1.0}, Weird(), complex(1, 1), np.float32(1.5), np.int64(-5), np.bool_(True),
    "process", "serial", 1j,
]

HOSTILE = st.one_of(
    st.sampled_from(SPECIAL),
    st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.text(max_size=4),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4),
)

#: values that are no count (or an absurd one): for arguments whose large valid values are costly
COUNT_JUNK = st.sampled_from([None, True, False, -1, 0, -(2**63), 2**63, 10**20, 2.5, math.nan, math.inf, "3", "",
                              [], [3], (1,), np.int64(-5), np.float64(3.0), {}, Weird(), 1j, np.array([2])])
#: values that are no flag (True/False are the valid ones, and True can be the costly one)
FLAG_JUNK = st.sampled_from([None, 0, 1, 0.0, 5e-324, "yes", "", [], np.array([]), np.array([True, False]), Weird(),
                             1j, math.nan, {}])
#: no valid float, or one too small or too large to be cheap: steps, rates, spans, amplitudes
SIZE_JUNK = st.one_of(
    st.sampled_from([0.0, -0.0, -5.0, 5e-324, 1e-300, math.nan, math.inf, -math.inf, 1e300, None, True, "1", "",
                     [-1.0], np.zeros(2), Weird(), 1j, {}]),
    st.floats(max_value=0.0),
)
#: no executor (the valid names start process pools: costly, and tested in test_execution)
EXECUTOR_JUNK = st.sampled_from(["threads", "", "Process", 2, True, [], Weird(), np.array(["process"]), {}])


def H(kind="any"):
    return {"any": HOSTILE, "count": COUNT_JUNK, "flag": FLAG_JUNK, "size": SIZE_JUNK,
            "executor": EXECUTOR_JUNK}[kind]


#: public callable -> (cheap valid keyword arguments, {argument: strategy of its hostile values})
CALLS = {
    "Block": (dict(angles_deg=[(0.0, 0.0, 0.0), (40.0, 0.0, 90.0), TH3_40]),
              dict(angles_deg=st.one_of(H(), st.lists(st.lists(HOSTILE, min_size=3, max_size=3), min_size=3,
                                                       max_size=4)),
                   params=H(), convention=H())),
    "BlockOrientation": (dict(theta1_deg=(0.0, 0.0, 0.0), theta2_deg=(40.0, 0.0, 90.0), theta3_deg=TH3_40),
                         dict(theta1_deg=H(), theta2_deg=H(), theta3_deg=H())),
    "GyroParams": (dict(), dict(H=H(), A=H(), B=H(), c=H(), kappa=H(), reg_den=H(), reg_num=H())),
    "Weights": (dict(a=(1.0, 1.0, 1.0)), dict(a=H())),
    "SensorNoise": (dict(), dict(beta_rad=H(), Q=H(), beta_quant_rad=H(), Q_quant=H())),
    "ErrorBudget": (dict(), dict(misalignment_arcmin=H(), param_spread=H(), noise=H(), rate_hz=H())),
    "dcm": (dict(theta_deg=(10.0, 20.0, 30.0)), dict(theta_deg=H())),
    "euler_from_dcm": (dict(N=np.eye(3)), dict(N=H(), tol=H(), gimbal_lock_tol=H())),
    "gimbal_matrix": (dict(beta=0.3), dict(beta=H())),
    "is_orthonormal": (dict(N=np.eye(3)), dict(N=H(), tol=H())),
    "is_proper_rotation": (dict(N=np.eye(3)), dict(N=H(), tol=H())),
    "cost_matrix": (dict(F=F40), dict(F=H(), weights=H())),
    "criterion_matrix": (dict(F=F40), dict(F=H(), weights=H())),
    "linearized_F": (dict(theta21_deg=40.0, theta3_deg=TH3_40), dict(theta21_deg=H(), theta3_deg=H(),
                                                                      orientation=H())),
    "linearized_F_t": (dict(orientation=O40), dict(orientation=H(), params=H())),
    "reduced_system": (dict(orientation=O40), dict(orientation=H(), weights=H())),
    "paper_route": (dict(theta21_deg=40.0), dict(theta21_deg=H(), convention=H(), weights=H(), integrate=H("flag"))),
    "evaluate_orientation": (dict(theta21_deg=40.0, theta3_deg=TH3_40),
                             dict(theta21_deg=H(), theta3_deg=H(), N3=H(), convention=H(), weights=H())),
    "design": (dict(block=40.0, options=gb.DesignOptions(n_starts=1)),
               dict(block=H(), free=H(), weights=H(), x0_deg=H(), min_singular_value=H(), objective=H(),
                    options=H(), progress=H("flag"))),
    "DesignOptions": (dict(), dict(n_starts=H("count"), grid_step_deg=H("size"), exhaustive=H("flag"))),
    "sweep": (dict(theta21_deg=[40.0], options=gb.DesignOptions(n_starts=1), progress=False),
              dict(theta21_deg=st.one_of(st.lists(HOSTILE, min_size=1, max_size=2), H("size")), free=H(),
                   weights=H(), options=H(),
                   min_singular_value=H(), executor=H("executor"), progress=H("flag"))),
    "simulate": (dict(orientation=O40, n_points=101, rtol=1e-8, atol=1e-10),
                 dict(orientation=H(), params=H(), omega=H("size"), t_end=H("size"), dt=H("size"),
                      n_points=H("count"), x0=H(), rtol=H(), atol=H(), onboard_orientation=H(),
                      max_num_steps=H("count"))),
    "simulate_step": (dict(theta21_deg=40.0, theta3_deg=TH3_40, n_points=101, rtol=1e-8, atol=1e-10),
                      dict(theta21_deg=H(), theta3_deg=H(), amplitude=H("size"), params=H(), gyro1_deg=H(),
                           t_end=H("size"), design=H())),
    "overshoot_sweep": (dict(theta21_deg=[40.0], n_points=101, t_end=0.05),
                        dict(theta21_deg=st.lists(HOSTILE, min_size=1, max_size=2), amplitude=H("size"),
                             t_end=H("size"), n_points=H("count"), rtol=H(), atol=H(), progress=H("flag"))),
    "mounting_margin": (dict(orientation=O40, samples=8),
                        dict(orientation=H(), tolerance_deg=H("size"), samples=H("count"), seed=H("count"))),
    "mounting_margins": (dict(orientations=[O40], samples=8),
                         dict(orientations=st.one_of(st.lists(HOSTILE, min_size=1, max_size=2), H()),
                              tolerance_deg=H("size"), samples=H("count"), seed=H("count"))),
    "monte_carlo": (dict(theta21_deg=40.0, theta3_deg=TH3_40, runs=1, rtol=1e-8, atol=1e-10),
                    dict(theta21_deg=H(), theta3_deg=H(), budget=H(), runs=H("count"), seed=H("count"),
                         executor=H("executor"), options=H(), amplitude=H("size"), t_end=H("size"), method=H(),
                         start=H(), misalignment_arcmin=H(), n_workers=H("count"))),
    "noise_amplification": (dict(orientation=O40, n_samples=200),
                            dict(orientation=H(), rate_hz=H("size"), noise=H(), amplitude=H("size"), method=H(),
                                 n_samples=H("count"), seed=H("count"))),
    "candidates": (dict(theta21_deg=40.0, include_joint=False), dict(theta21_deg=H(), include_joint=H("flag"))),
    "compare_estimators": (dict(theta21_deg=40.0, theta3_deg=TH3_40, runs=1, rtol=1e-8, atol=1e-10),
                           dict(theta21_deg=H(), theta3_deg=H(), budget=H(), estimators=H(), tunings=H(),
                                runs=H("count"), seed=H("count"), executor=H("executor"), options=H(),
                                t_end=H("size"))),
    "RunOptions": (dict(executor=None, seed=0),
                   dict(executor=H("executor"), n_workers=H("count"), chunk_size=H("count"), progress=H("flag"),
                        seed=H("count"))),
    "robust_design": (dict(theta21_deg=40.0, n_scenarios=1, n_test=1),
                      dict(theta21_deg=H(), misalignment_arcmin=H("size"), n_scenarios=H("count"), penalty=H("size"),
                           free=H(), seed=H("count"), n_test=H("count"))),
    "estimator_frontier": (dict(block=gb.Block.paper(40.0, TH3_40), runs=1, families=["classic"]),
                           dict(block=H(), budget=H(), runs=H("count"), seed=H("count"), families=H(), t_end=H("size"))),
    "recommend": (dict(block_or_theta21=gb.Block.paper(40.0, TH3_40), runs=1),
                  dict(block_or_theta21=H(), budget=H(), settling_s=H("size"), runs=H("count"), seed=H("count"))),
    "pareto_front": (dict(min_singular_values=(0.3,)),
                     dict(min_singular_values=H(), penalties=H(), rate_hz=H("size"), executor=H("executor"))),
    "RedundantDesignOptions": (dict(), dict(n_starts=H("count"), seed=H("count"), min_singular_value=H(), weights=H(),
                                            J_cap_factor=H("size"), J_cap=H("size"), min_axis_angle_deg=H("size"))),
    "design_redundant": (dict(block=gb.Block.free(4), criterion="floor", options=gb.RedundantDesignOptions(n_starts=1)),
                         dict(block=H(), criterion=H(), options=H())),
    "fdi": (dict(block=CONE4, runs=1, options=FDIOptions(sizes=(10.0,), faults=("q-bias",), fa_seconds=0.01)),
            dict(block=H(), budget=H(), runs=H("count"), seed=H("count"), options=H())),
}

#: the calls whose valid examples take more than a few milliseconds (fewer examples)
EXPENSIVE = {"design", "sweep", "simulate", "simulate_step", "overshoot_sweep", "monte_carlo", "noise_amplification",
             "candidates", "compare_estimators", "robust_design", "pareto_front", "design_redundant", "fdi",
             "estimator_frontier", "recommend"}


def test_every_public_callable_is_covered():
    public = [n for n in gb.__all__ if callable(getattr(gb, n))
              and not (isinstance(getattr(gb, n), type) and issubclass(getattr(gb, n), BaseException))]
    # result classes are made by the package, not by users' arguments
    made_by_the_package = {"DesignResult", "Simulation", "MountingMargin", "RedundantDesign", "EstimatorFrontier",
                           "Recommendation"}
    assert sorted(set(public) - made_by_the_package - set(CALLS)) == []
    assert sorted(set(CALLS) - set(public)) == []


def _call(name, kwargs):
    """The call, its outcome reduced to "ok" or a GyroblockError; anything else fails the test."""
    f = getattr(gb, name)
    try:
        with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
            f(**kwargs)
    except gb.GyroblockError:
        return "error"
    except Exception as exc:  # noqa: BLE001 - the property under test
        raise AssertionError(f"{name}(**{kwargs!r}) raised {type(exc).__name__}: {exc}") from exc
    return "ok"


@pytest.mark.parametrize("name", sorted(CALLS))
def test_the_cheap_valid_call_works(name):
    base, _ = CALLS[name]
    assert _call(name, base) == "ok"


@pytest.mark.timeout(60)
@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_cheap_calls_with_one_hostile_argument(data):
    name = data.draw(st.sampled_from(sorted(set(CALLS) - EXPENSIVE)), label="function")
    base, hostile = CALLS[name]
    arg = data.draw(st.sampled_from(sorted(hostile)), label="argument")
    value = data.draw(hostile[arg], label="value")
    _call(name, {**base, arg: value})


@pytest.mark.timeout(120)
@settings(max_examples=30, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_expensive_calls_with_one_hostile_argument(data):
    name = data.draw(st.sampled_from(sorted(EXPENSIVE)), label="function")
    base, hostile = CALLS[name]
    arg = data.draw(st.sampled_from(sorted(hostile)), label="argument")
    value = data.draw(hostile[arg], label="value")
    _call(name, {**base, arg: value})


# --------------------------------------------------------------------------------------------
# the CLI: any argument list ends with exit 0 or one "gyroblock: error:" line, never a traceback

TOKENS = ["nan", "inf", "-inf", "1e300", "-1e300", "5e-324", "0", "-0", "-1", "0.5", "47", "180", "1e6", "abc", "",
          "--json", "--weights", "--free", "theta3", "gyro2+gyro3", "--min-singular-value", "--n-starts",
          "--convention", "physical", "paper-printed", "--theta3", "--t-end", "auto", "--n-points", "--rtol",
          "--atol", "--step", "--integrate", "--help", "--formats", "csv", "xls", "--designs", "printed_N3_140",
          "--out", "/dev/null/x", "--bogus", "-", "--", "\x00", "é", "1,5"]
#: commands and what follows the hostile tokens (argparse keeps the last value of an option: the
#: suffix bounds the work, so that the fuzz tests validation, not long computations)
COMMANDS = {
    "paper-route": [],
    "design": ["--n-starts", "1"],
    "simulate": ["--theta3", *map(str, TH3_40), "--n-points", "101", "--t-end", "0.05", "--rtol", "1e-8",
                 "--atol", "1e-10"],
    "sweep": ["--start", "40", "--stop", "41", "--step", "1", "--n-starts", "1", "--no-progress"],
    "tables": ["--step", "180", "--only", "orientation", "--no-simulation", "--formats", "csv", "--no-progress"],
}


@pytest.mark.timeout(120)
@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(command=st.sampled_from(sorted(COMMANDS)), tokens=st.lists(st.sampled_from(TOKENS), max_size=4))
def test_cli_with_hostile_tokens(tmp_path_factory, command, tokens):
    suffix = COMMANDS[command]
    if command == "tables":
        suffix = [*suffix, "--out", str(tmp_path_factory.mktemp("tables"))]
    out, err = io.StringIO(), io.StringIO()
    try:
        with redirect_stdout(out), redirect_stderr(err):
            rc = main([command, *tokens, *suffix])
    except Exception as exc:  # noqa: BLE001 - the property under test
        raise AssertionError(f"gyroblock {command} {tokens}: {type(exc).__name__}: {exc}") from exc
    assert isinstance(rc, int)
    lines = err.getvalue().splitlines()
    if rc == 0:
        assert not any(line.startswith("gyroblock: error") for line in lines), err.getvalue()
    else:
        assert rc in (1, 2), (rc, err.getvalue())
        errors = [line for line in lines if line.startswith("gyroblock: error: ")]
        assert len(errors) == 1, (tokens, err.getvalue())
        assert "Traceback" not in err.getvalue()
