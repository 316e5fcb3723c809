"""The onboard code (gyroblock.onboard): the CasADi step equals the Python estimator, the generated C
compiles warnings-free, runs on the reference run and equals the Python estimator to 1e-12 rad/s on
every sample, for every estimator family; the files are deterministic and dependency-free.

The reference runs are short (0.05 s at 2 kHz: 101 samples) so that the file runs in a few seconds.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.block import UnsupportedBlockError
from gyroblock.cli import main
from gyroblock.errors import InvalidParameterError
from gyroblock.estimation import ESTIMATORS, Compensated, Estimator, Kalman, Onboard, make_estimator
from gyroblock.onboard import (
    COMPILE_FLAGS,
    MATCH_TOLERANCE_RAD_S,
    OUTPUT_FILES,
    OnboardMismatchError,
    OnboardOptions,
    ReferenceRun,
    csv_columns,
    onboard_code,
    onboard_estimator,
    onboard_step,
    require_match,
    write_onboard_code,
)
from gyroblock.onboard.reference import START
from gyroblock.robustness import recommend
from gyroblock.robustness.trials import STEADY_FRACTION

CC = shutil.which("cc")
needs_cc = pytest.mark.skipif(CC is None, reason="no system C compiler (cc) on this machine: the C is not compiled")
T_END = 0.05
OPTIONS = OnboardOptions(t_end=T_END)
FAMILIES = list(ESTIMATORS)
#: what the object code may call: <math.h> (sincos is GCC's fusion of sin and cos, in libm) and the
#: memory functions GCC emits for plain loops even in freestanding code
LIBM = {"sin", "cos", "sincos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "log",
        "log10", "pow", "sqrt", "fabs", "floor", "ceil", "fmod", "fmin", "fmax", "hypot", "expm1", "log1p", "erf",
        "copysign"}
COMPILER_MEMORY = {"memcpy", "memset", "memmove"}


@pytest.fixture(scope="module")
def block() -> gb.Block:
    return gb.design(40.0).block


@pytest.fixture(scope="module")
def codes(block):
    """Each family's onboard code (default tuning) on the J-optimal block at 40 deg, built once."""
    return {name: onboard_code(block, name, options=OPTIONS) for name in FAMILIES}


@pytest.fixture(scope="module")
def c_runs(codes, tmp_path_factory):
    """Each family's C compiled with the documented flags and run on its reference run: omega (n, 3)."""
    if CC is None:
        pytest.skip("no system C compiler (cc) on this machine: the C is not compiled")
    out = {}
    for name, code in codes.items():
        folder = tmp_path_factory.mktemp(re.sub(r"\W", "_", name))
        for fname, text in code.files.items():
            (folder / fname).write_text(text)
        _compile(folder, ["-c", "gyroblock_onboard.c"], folder / "gyroblock_onboard.o", [])  # once: scanned below
        _compile(folder, ["example.c", "gyroblock_onboard.o"], folder / "example", ["-lm"])
        r = subprocess.run([str(folder / "example"), str(folder / "reference_run.csv")], check=False, capture_output=True,
                           text=True, timeout=60)
        rows = np.loadtxt(r.stdout.splitlines()[1:], delimiter=",", ndmin=2)
        out[name] = {"folder": folder, "returncode": r.returncode, "t": rows[:, 0], "omega": rows[:, 1:4]}
    return out


def _compile(folder: Path, sources: list[str], target: Path, extra: list[str]) -> None:
    # the documented flags, and -pedantic: strict ISO C99
    r = subprocess.run([CC, *COMPILE_FLAGS, "-pedantic", "-o", str(target), *sources, *extra], cwd=folder, check=False,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and not r.stderr.strip(), f"cc failed or warned:\n{r.stderr}"


def _read_csv(text: str) -> tuple[list[str], np.ndarray]:
    lines = text.splitlines()
    return lines[0].split(","), np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])


# --- the CasADi step against the Python estimator -------------------------------------------------


@pytest.mark.parametrize("name", FAMILIES)
def test_the_casadi_step_equals_the_python_estimator_on_every_sample(codes, name):
    ref = codes[name].reference
    assert ref.t.size == round(T_END * 2000) + 1
    assert np.all(np.isfinite(ref.omega))
    assert np.max(np.abs(ref.omega_step - ref.omega)) <= MATCH_TOLERANCE_RAD_S
    assert codes[name].verdict.startswith("ok")


def test_a_tuned_and_another_scheme_step_equal_their_estimators(block):
    for e in (make_estimator("compensated+filter", 200.0, order=3), make_estimator("compensated", method="trapezoidal"),
              Kalman(q=1e-4), make_estimator("kalman-regulated", 1e-8, static="least-squares")):
        ref = onboard_code(block, e, options=OPTIONS).reference
        assert ref.step_deviation_rad_s <= MATCH_TOLERANCE_RAD_S, e.label
    code = onboard_code(block, "compensated+filter", options=OnboardOptions(rate_hz=1000.0, t_end=T_END))
    assert code.reference.step_deviation_rad_s <= MATCH_TOLERANCE_RAD_S
    assert code.reference.t.size == 51 and "#define GYROBLOCK_ONBOARD_PERIOD_S 0.001\n" in code.files["gyroblock_onboard.h"]


def test_the_reference_run_is_the_comparison_run(codes, block):
    """The CSV holds run 0 of compare_estimators' experiment (same draws): its p95 is the reported one."""
    name = "compensated+filter"
    ref = codes[name].reference
    df = gb.compare_estimators(block, budget=gb.ErrorBudget.reference(), estimators=[make_estimator(name)], runs=1,
                               seed=0, t_end=T_END, start=START)
    assert float(df["total_error_p95_pct"].iloc[0]) == pytest.approx(_p95(ref.t, ref.omega, ref.omega_true), rel=1e-12)


# --- the generated C -------------------------------------------------------------------------------


def _p95(t: np.ndarray, x: np.ndarray, w: np.ndarray) -> float:
    steady = t >= (1.0 - STEADY_FRACTION) * t[-1]
    rel = np.max(np.abs(x[steady] - w[steady]) / np.abs(w[-1]) * 100.0, axis=1)
    return float(np.percentile(rel, 95))


@needs_cc
@pytest.mark.parametrize("name", FAMILIES)
def test_the_c_equals_the_python_estimator_to_1e_12_on_every_sample(codes, c_runs, name):
    ref, run = codes[name].reference, c_runs[name]
    cols, data = _read_csv(codes[name].files["reference_run.csv"])
    assert cols == csv_columns(3)
    np.testing.assert_array_equal(run["t"], ref.t)
    np.testing.assert_array_equal(data[:, 7:10], ref.omega)  # the CSV's omega is the Python estimator's, exactly
    assert np.max(np.abs(run["omega"] - ref.omega)) <= MATCH_TOLERANCE_RAD_S
    assert run["returncode"] == 0  # the example's own check agrees


@needs_cc
@pytest.mark.parametrize("name", FAMILIES)
def test_after_settling_the_c_is_within_the_reported_p95_error(codes, c_runs, block, name):
    """compare_estimators' total_error_p95_pct of this very run bounds 95 % of the C's steady errors."""
    ref, omega_c = codes[name].reference, c_runs[name]["omega"]
    df = gb.compare_estimators(block, budget=gb.ErrorBudget.reference(), estimators=[make_estimator(name)], runs=1,
                               seed=0, t_end=T_END, start=START)
    p95 = float(df["total_error_p95_pct"].iloc[0])
    steady = ref.t >= (1.0 - STEADY_FRACTION) * ref.t[-1]
    rel = np.max(np.abs(omega_c[steady] - ref.omega_true[steady]) / np.abs(ref.omega_true[-1]) * 100.0, axis=1)
    tol = 100.0 * MATCH_TOLERANCE_RAD_S / np.min(np.abs(ref.omega_true[-1]))  # the C's 1e-12, in %
    # numpy's p95 interpolates between order statistics k = floor(0.95 (n - 1)) and k + 1 (0-based):
    # at least k + 1 of the n steady samples are within it
    assert np.sum(rel <= p95 + tol) >= math.floor(0.95 * (rel.size - 1)) + 1
    assert np.percentile(rel, 95) == pytest.approx(p95, abs=tol)


@needs_cc
def test_the_state_is_the_memory_stated(codes, c_runs):
    """sizeof(gyroblock_onboard_state), printed by the compiled example, is OnboardCode.state_bytes."""
    for name, code in codes.items():
        folder = c_runs[name]["folder"]
        r = subprocess.run([str(folder / "example"), str(folder / "reference_run.csv"), "--bench", "1"],
                           check=False, capture_output=True, text=True, timeout=60)
        m = re.search(r"state (\d+) bytes", r.stdout)
        assert r.returncode == 0 and m and int(m.group(1)) == code.state_bytes == 8 * code.step.state_size


@needs_cc
@pytest.mark.skipif(shutil.which("make") is None, reason="no make on this machine")
def test_the_makefile_builds_and_runs_the_example(codes, tmp_path):
    """The Makefile (one text for every family) builds and runs the example: on the classic reading's code,
    the cheapest to compile."""
    assert len({c.files["Makefile"] for c in codes.values()}) == 1
    for fname, text in codes["classic"].files.items():
        (tmp_path / fname).write_text(text)
    r = subprocess.run(["make", "-C", str(tmp_path), "run"], check=False, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "example_output.csv").read_text().count("\n") == codes["classic"].reference.t.size + 1


# --- what the generated code may use ---------------------------------------------------------------


def _object_symbols(obj: Path) -> tuple[set[str], set[str]]:
    """(written data symbols, undefined symbols) of the object file ``obj``."""
    nm = subprocess.run(["nm", str(obj)], capture_output=True, text=True, check=True).stdout
    written, undefined = set(), set()
    for line in nm.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0] == "U":
            undefined.add(parts[1])
        elif len(parts) == 3 and parts[1] in "DdBbCGgSsVv":
            written.add(parts[2])
    return written, undefined


def _source_violations(text: str) -> list[str]:
    bad = [f"#include {m}" for m in re.findall(r"#\s*include\s*(\S+)", text) if m not in ("<math.h>", '"gyroblock_onboard.h"')]
    bad += [f"calls {m}" for m in re.findall(r"\b(malloc|calloc|realloc|free|alloca)\s*\(", text)]
    return bad


@needs_cc
@pytest.mark.skipif(shutil.which("nm") is None, reason="no nm (binutils) on this machine")
@pytest.mark.parametrize("name", FAMILIES)
def test_the_code_has_no_heap_no_written_global_and_only_math_h(codes, c_runs, name):
    files = codes[name].files
    for fname in ("gyroblock_onboard.h", "gyroblock_onboard.c"):
        assert _source_violations(files[fname]) == [], fname
    written, undefined = _object_symbols(c_runs[name]["folder"] / "gyroblock_onboard.o")
    assert written == set()
    assert undefined <= LIBM | COMPILER_MEMORY, undefined - LIBM - COMPILER_MEMORY


@needs_cc
@pytest.mark.skipif(shutil.which("nm") is None, reason="no nm (binutils) on this machine")
def test_the_scans_can_fail(tmp_path):
    src = '#include <stdlib.h>\nstatic double counter;\ndouble bump(void) { counter += 1.0; return counter; }\n' \
          'void *grab(void) { return malloc(8); }\n'
    (tmp_path / "bad.c").write_text(src)
    _compile(tmp_path, ["-c", "bad.c"], tmp_path / "bad.o", [])
    written, undefined = _object_symbols(tmp_path / "bad.o")
    assert written == {"counter"} and "malloc" in undefined
    assert _source_violations(src) == ["#include <stdlib.h>", "calls malloc"]


def test_the_header_declares_the_interface(codes):
    for code in codes.values():
        h = code.files["gyroblock_onboard.h"]
        assert "#define GYROBLOCK_ONBOARD_N 3\n" in h
        assert f"#define GYROBLOCK_ONBOARD_STATE_SIZE {code.step.state_size}\n" in h
        assert "} gyroblock_onboard_state;" in h
        assert "void gyroblock_onboard_init(gyroblock_onboard_state *s);" in h
        assert re.search(r"void gyroblock_onboard_step\(gyroblock_onboard_state \*s, const double "
                         r"beta\[GYROBLOCK_ONBOARD_N\],\s+const double Q\[GYROBLOCK_ONBOARD_N\], double omega\[3\]\);", h)
        assert float(re.search(r"GYROBLOCK_ONBOARD_PERIOD_S (\S+)", h).group(1)) == 1.0 / 2000.0


def test_the_state_layout_covers_the_state(codes):
    for code in codes.values():
        s = code.step
        assert sum(p.size for p in s.parts) == s.state_size == s.initial.size and s.parts[0].name == "started"
        assert s.initial[0] == 0.0


def test_the_files_are_deterministic(block, codes):
    for name in ("compensated+filter", "kalman"):
        again = onboard_code(block, name, options=OPTIONS)
        assert list(again.files) == list(OUTPUT_FILES)
        for fname in OUTPUT_FILES:
            assert again.files[fname].encode() == codes[name].files[fname].encode(), fname


def test_another_process_writes_the_same_bytes(codes, tmp_path):
    """Nothing depends on the process (caches, the order functions were built in): the command in a fresh
    interpreter writes the files of this process's onboard_code byte for byte."""
    r = subprocess.run([sys.executable, "-m", "gyroblock", "onboard-c", "40", "--estimator", "kalman", "--t-end",
                        str(T_END), "--out", str(tmp_path)], check=False, capture_output=True, text=True, timeout=300,
                       env={**os.environ, "PYTHONPATH": str(Path(gb.__file__).parent.parent)})
    assert r.returncode == 0, r.stderr
    for fname in OUTPUT_FILES:
        assert (tmp_path / fname).read_bytes() == codes["kalman"].files[fname].encode(), fname


def test_the_csv_reads_back_bit_for_bit(codes):
    ref = codes["classic-static"].reference
    _, data = _read_csv(codes["classic-static"].files["reference_run.csv"])
    np.testing.assert_array_equal(data[:, 1:4], ref.beta)
    np.testing.assert_array_equal(data[:, 4:7], ref.Q)
    np.testing.assert_array_equal(data[:, 10:13], ref.omega_true)


def test_write_onboard_code_writes_every_file(block, tmp_path):
    code = write_onboard_code(block, tmp_path / "out", "classic", options=OPTIONS)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(OUTPUT_FILES)
    assert (tmp_path / "out" / "gyroblock_onboard.c").read_text() == code.files["gyroblock_onboard.c"]


# --- inputs ------------------------------------------------------------------------------------------


def test_a_design_result_a_block_and_theta21_give_the_same_code(block):
    d = gb.design(40.0)
    a = onboard_code(d, "classic", options=OPTIONS)
    b = onboard_code(40.0, "classic", options=OPTIONS)
    c = onboard_code(block, "classic", options=OPTIONS)
    assert a.files == b.files == c.files


def test_a_recommendation_gives_its_estimator(block):
    rec = {"estimator": "kalman", "tuning": 1e-8, "label": "kalman q=1e-08"}
    assert onboard_estimator(rec, None, block, OPTIONS) == Kalman(q=1e-8)
    assert onboard_estimator({"estimator": "classic", "tuning": math.nan}, None, block, OPTIONS) == make_estimator("classic")


def test_recommended_is_the_comparison_s_choice(block):
    """"recommended" exports the row recommend() picks from compare_estimators of the block under the budget."""
    opts = OnboardOptions(t_end=T_END, recommend_runs=1)
    r = recommend(gb.compare_estimators(block, budget=opts.resolved_budget, runs=1, seed=0))
    e = onboard_estimator("recommended", None, block, opts)
    assert e.label == r["label"] and e.name in ESTIMATORS


@pytest.mark.parametrize("bad", [math.nan, math.inf, -2000.0, 0.0, "fast"])
def test_a_bad_rate_is_refused_by_name(bad):
    with pytest.raises(InvalidParameterError, match="rate_hz"):
        OnboardOptions(rate_hz=bad)


def test_bad_input_is_refused_by_name(block):
    with pytest.raises(InvalidParameterError, match="estimator"):
        onboard_code(block, "kalmann", options=OPTIONS)
    with pytest.raises(InvalidParameterError, match="no tuning"):
        onboard_code(block, "classic", 5.0, options=OPTIONS)
    with pytest.raises(UnsupportedBlockError, match="needs every angle of the block given"):
        onboard_code(gb.Block.free(4), "classic", options=OPTIONS)
    with pytest.raises(InvalidParameterError, match="block must be"):
        onboard_code("forty", "classic", options=OPTIONS)
    with pytest.raises(InvalidParameterError, match="OnboardOptions"):
        onboard_code(block, "classic", options={"rate_hz": 2000.0})
    with pytest.raises(InvalidParameterError, match="no tuning"):
        onboard_estimator("recommended", 5.0, block, OPTIONS)
    with pytest.raises(InvalidParameterError, match=r"t_end \* rate_hz"):
        OnboardOptions(t_end=1e300)
    with pytest.raises(InvalidParameterError, match="q=1e.300"):
        onboard_code(block, Kalman(q=1e300), options=OPTIONS)


def test_a_family_without_a_step_is_refused_by_name(block):
    class Unknown(Estimator):
        name = "unknown"

    b = gb.ErrorBudget.reference()
    with pytest.raises(InvalidParameterError, match="no onboard step"):
        onboard_step(Unknown(), Onboard(block.orientation, block.params, b.rate_hz, b.noise))


def test_a_subclass_of_a_family_needs_its_own_entry(block):
    """A subclass may estimate otherwise than its parent: its parent's step is not given for it."""
    class Shifted(Compensated):
        def estimate(self, data, onboard):
            return super().estimate(data, onboard) + 1e-9

    b = gb.ErrorBudget.reference()
    with pytest.raises(InvalidParameterError, match="Shifted"):
        onboard_step(Shifted(), Onboard(block.orientation, block.params, b.rate_hz, b.noise))


def test_a_step_that_differs_from_its_estimator_is_refused(codes):
    code = codes["compensated"]
    r = code.reference
    require_match(code.step, r)  # the real one passes
    off = r.omega_step.copy()
    off[40, 1] += 10 * MATCH_TOLERANCE_RAD_S
    with pytest.raises(OnboardMismatchError, match=r"t = 0\.02 s"):
        require_match(code.step, ReferenceRun(r.t, r.beta, r.Q, r.omega, r.omega_true, off))
    nan = r.omega_step.copy()
    nan[3, 0] = math.nan
    with pytest.raises(OnboardMismatchError, match="no code written"):
        require_match(code.step, ReferenceRun(r.t, r.beta, r.Q, r.omega, r.omega_true, nan))


def test_the_continuous_computer_is_refused_by_name(block):
    with pytest.raises(InvalidParameterError, match="rate_hz"):
        onboard_step(make_estimator("classic"), Onboard(block.orientation, block.params, None))


# --- the command ------------------------------------------------------------------------------------


def test_the_command_writes_the_files(tmp_path, capsys):
    out = tmp_path / "c"
    status = main(["onboard-c", "40", "--estimator", "compensated+filter", "--tuning", "100", "--rate-hz", "2000",
                   "--t-end", str(T_END), "--out", str(out)])
    text = capsys.readouterr().out
    assert status == 0 and "ok: the step equals the Python estimator" in text
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUT_FILES)
    assert "compensated+filter 100 Hz" in (out / "gyroblock_onboard.h").read_text()


def test_the_command_refuses_bad_input(tmp_path, capsys):
    assert main(["onboard-c", "40", "--estimator", "nope", "--out", str(tmp_path / "x")]) == 2
    assert main(["onboard-c", "40", "--rate-hz", "nan", "--out", str(tmp_path / "y")]) == 1
    assert main(["onboard-c", "40", "--out", "/dev/null/x"]) == 1
    err = capsys.readouterr().err
    assert "invalid choice" in err and "rate_hz" in err and "--out" in err
    assert not (tmp_path / "y").exists() or not any((tmp_path / "y").iterdir())


def test_a_recommendation_gives_its_block_and_its_estimator():
    rec = gb.recommend(40.0, runs=1)
    code = onboard_code(rec, options=OPTIONS)
    assert code.step.estimator == rec.estimator  # the recommended family and tuning, exported as is
    np.testing.assert_allclose(code.block.euler_deg.ravel(), rec.angles_deg, rtol=0, atol=1e-12)
    with pytest.raises(InvalidParameterError, match="carries its estimator"):
        onboard_code(rec, "classic", options=OPTIONS)


# --- a block of four gyros (issue 20: n gyros) ----------------------------------------------------------

#: a four-gyro block of the floor design (gb.design(gb.Block.free(4), criterion="floor"), angles rounded)
B4 = gb.Block.from_euler([[0, 0, 0], [90.874, 10.361, 10.520], [157.962, 207.354, 69.115], [-73.978, -131.205, 144.741]])
#: the estimators of a block of n gyros (gyroblock.redundancy.onboard_n), the regulated filter as n gyros need it
FAMILIES_N = [make_estimator("classic"), make_estimator("compensated"), make_estimator("compensated+filter", 50.0),
              make_estimator("kalman-regulated", 1e-8, gain="steady", static="least-squares")]


@pytest.mark.parametrize("e", FAMILIES_N, ids=lambda e: e.label)
def test_the_four_gyro_step_equals_the_python_estimator(e):
    """The CasADi step of each n-gyro estimator on four gyros equals its Python estimate on every sample of
    the reference run (1e-12 rad/s), with N = 4 in the header and 4 betas and Qs in the CSV."""
    code = onboard_code(B4, e, options=OPTIONS)
    assert code.reference.step_deviation_rad_s <= MATCH_TOLERANCE_RAD_S and code.verdict.startswith("ok")
    assert "#define GYROBLOCK_ONBOARD_N 4\n" in code.files["gyroblock_onboard.h"]
    assert _read_csv(code.files["reference_run.csv"])[0] == csv_columns(4)
    assert code.step.n_gyros == 4 and code.reference.beta.shape == (code.reference.t.size, 4)


@needs_cc
def test_the_four_gyro_c_equals_the_python_estimator_to_1e_12(tmp_path):
    """The least-squares regulated filter of four gyros as C (the documented flags, -pedantic: warnings-free)
    equals the Python estimator on every sample of its reference run, and settles within its p95 error."""
    e = FAMILIES_N[-1]
    code = onboard_code(B4, e, options=OPTIONS)
    for fname, text in code.files.items():
        (tmp_path / fname).write_text(text)
    _compile(tmp_path, ["example.c", "gyroblock_onboard.c"], tmp_path / "example", ["-lm"])
    r = subprocess.run([str(tmp_path / "example"), str(tmp_path / "reference_run.csv")], check=False,
                       capture_output=True, text=True, timeout=60)
    omega = np.loadtxt(r.stdout.splitlines()[1:], delimiter=",", ndmin=2)[:, 1:4]
    ref = code.reference
    assert r.returncode == 0 and np.max(np.abs(omega - ref.omega)) <= MATCH_TOLERANCE_RAD_S
    steady = ref.t >= (1.0 - STEADY_FRACTION) * ref.t[-1]
    err = np.max(np.abs(omega[steady] - ref.omega_true[steady]) / np.abs(ref.omega_true[-1]) * 100.0, axis=1)
    assert np.median(err) < 0.2  # the filter reaches the block's floor (0.12 % p95) within the window


def test_a_family_without_an_n_gyro_step_is_refused_by_name():
    for name in ("kalman", "classic-static"):
        with pytest.raises(gb.UnsupportedBlockError, match="has no onboard step on a block of 4 gyros"):
            onboard_code(B4, name, options=OPTIONS)


def test_the_command_writes_the_code_of_a_block_of_four(tmp_path, capsys):
    """``onboard-c --block FILE`` of a four-gyro block: its angles in the message and the header, N = 4."""
    (tmp_path / "b4.json").write_text(B4.to_json())
    status = main(["onboard-c", "--block", str(tmp_path / "b4.json"), "--estimator", "classic", "--t-end", str(T_END),
                   "--out", str(tmp_path / "c")])
    text = capsys.readouterr().out
    assert status == 0 and "ok: the step equals the Python estimator" in text and "(-73.978, -131.205, 144.741)" in text
    header = (tmp_path / "c" / "gyroblock_onboard.h").read_text()
    assert "#define GYROBLOCK_ONBOARD_N 4\n" in header and " *   gyro 4: Euler angles (-73.978, -131.205, 144.741)" in header
