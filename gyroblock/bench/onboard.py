"""Benchmark: the cost of one sample of the onboard code, C against the same step in Python.

For every estimator family (default tuning) the onboard code supports, on the J-optimal block at
40 deg and on a four-gyro block designed for the floor (J <= 100), under the reference budget (2 kHz): the generated C (:func:`gyroblock.onboard.onboard_code`) is compiled with
``cc -std=c99 -Wall -Wextra -Werror -O2`` and its example run with ``--bench``: the reference
run's 201 samples, :data:`REPEAT` times (CPU time, C ``clock()``). Baselines measured in the same
run: the same CasADi step Function called once per sample from Python (CasADi's virtual machine),
and the Python estimator's ``estimate`` over the whole run, per sample (vectorized; chained
compiled code where the package compiles it). Each family's lines::

    onboard step: N ns (ESTIMATOR, n gyros)
    python step: N ns (ESTIMATOR, n gyros) ...

then the goals of a 2 kHz cycle (500 us): <= 500 ns for the classic readings, the compensated
algorithm, its filter and the steady-gain Kalman filter, <= 5 us for the extended Kalman filters
(a Riccati update each sample: :class:`gyroblock.estimation.Kalman` and
:class:`~gyroblock.estimation.RegulatedKalman` with ``gain="extended"``, its default).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from ..block import Block
from ..direct_design import design
from ..estimation import Kalman, Measurements, RegulatedKalman, make_estimator
from ..onboard import COMPILE_FLAGS, OnboardOptions, onboard_code
from ..onboard.steps import supported_families
from ..redundancy import RedundantDesignOptions

#: passes of the reference run in the C timing
REPEAT = 2000
#: passes of the reference run in the Python timings
PY_REPEAT = 3
#: the goals, ns per step
GOAL_NS = 500.0
GOAL_KALMAN_NS = 5000.0


def _c_ns(code, folder: Path, cc: str) -> float:
    for name, text in code.files.items():
        (folder / name).write_text(text)
    subprocess.run([cc, *COMPILE_FLAGS, "-o", "example", "example.c", "gyroblock_onboard.c", "-lm"], cwd=folder,
                   check=True, capture_output=True, timeout=600)
    out = subprocess.run(["./example", "reference_run.csv", "--bench", str(REPEAT)], cwd=folder, check=True,
                         capture_output=True, text=True, timeout=600).stdout
    return float(re.match(r"([0-9.]+) ns per step", out).group(1))


def _python_step_ns(code) -> float:
    f, ref = code.step.function, code.reference
    n = ref.t.size
    f(code.step.initial, ref.beta[0], ref.Q[0])  # warm
    tic = time.perf_counter()
    for _ in range(PY_REPEAT):
        z = code.step.initial
        for k in range(n):
            z, _ = f(z, ref.beta[k], ref.Q[k])
    return 1e9 * (time.perf_counter() - tic) / (PY_REPEAT * n)


def _estimate_ns(code) -> float:
    ref, e = code.reference, code.step.estimator
    data = Measurements(ref.t, ref.beta, ref.Q)
    code.step.onboard.estimate(e, data)  # build and load its functions
    tic = time.perf_counter()
    for _ in range(PY_REPEAT):
        code.step.onboard.estimate(e, data)
    return 1e9 * (time.perf_counter() - tic) / (PY_REPEAT * ref.t.size)


def _riccati_each_sample(e) -> bool:
    """The extended Kalman filters (a Riccati update each sample: the 5 us goal); steady gains have the 500 ns one."""
    return isinstance(e, Kalman) or (isinstance(e, RegulatedKalman) and e.gain == "extended")


def _bench_block(block, tmp: Path, cc: str, results: dict) -> None:
    """The lines of every family the onboard code supports for ``block`` into ``results`` (keyed by label, n)."""
    # every family at its default (the regulated filter's default gain is the extended one), and the
    # regulated filter's steady gain (with the least-squares static combination on a redundant block)
    static = "filter" if block.n == 3 else "least-squares"
    estimators = [make_estimator(name) for name in supported_families(block.n)]
    estimators.append(RegulatedKalman(gain="steady", static=static))
    for k, estimator in enumerate(estimators):
        code = onboard_code(block, estimator, options=OnboardOptions())
        folder = tmp / f"{block.n}_{k}"
        folder.mkdir()
        c_ns, py_ns, est_ns = _c_ns(code, folder, cc), _python_step_ns(code), _estimate_ns(code)
        e = code.step.estimator
        goal = GOAL_KALMAN_NS if _riccati_each_sample(e) else GOAL_NS
        gain = f", {e.gain} gain" if isinstance(e, RegulatedKalman) else ""
        print(f"onboard step: {c_ns:.0f} ns ({e.label}{gain}, {code.step.n_gyros} gyros)")
        print(f"python step: {py_ns:.0f} ns ({e.label}, {code.step.n_gyros} gyros): the same CasADi Function "
              f"per call from Python, {py_ns / c_ns:.0f}x the C; estimate() {est_ns:.0f} ns a sample over the run "
              f"({est_ns / c_ns:.1f}x)")
        print(f"  state {code.state_bytes} bytes; goal <= {goal:g} ns: {'met' if c_ns <= goal else 'NOT met'}")
        results[(block.n, k)] = {"c_ns": c_ns, "python_step_ns": py_ns, "estimate_ns": est_ns,
                                    "state_bytes": code.state_bytes, "goal_ns": goal}


def main() -> dict:
    cc = shutil.which("cc")
    if cc is None:
        print("onboard: no C compiler (cc): nothing to measure")
        return {}
    # the paper's three gyros (J-optimal at 40 deg) and a redundant block: four gyros designed for the floor
    blocks = [design(40.0).block,
              design(Block.free(4), criterion="floor", options=RedundantDesignOptions(J_cap=100.0)).block]
    results: dict = {}
    with tempfile.TemporaryDirectory(prefix="gyroblock_bench_onboard_") as tmp:
        for block in blocks:
            _bench_block(block, Path(tmp), cc, results)
    worst = max(results.values(), key=lambda r: r["c_ns"] / r["goal_ns"])
    print(f"onboard: every goal {'met' if all(r['c_ns'] <= r['goal_ns'] for r in results.values()) else 'NOT met'} "
          f"(worst {worst['c_ns']:.0f} ns of {worst['goal_ns']:g})")
    return results


if __name__ == "__main__":
    main()
