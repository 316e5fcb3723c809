"""Benchmark: the cost of one sample of the onboard code, C against the same step in Python.

For every estimator family (default tuning) on the J-optimal block at 40 deg under the reference
budget (2 kHz): the generated C (:func:`gyroblock.onboard.onboard_code`) is compiled with
``cc -std=c99 -Wall -Wextra -Werror -O2`` and its example run with ``--bench``: the reference
run's 201 samples, :data:`REPEAT` times (CPU time, C ``clock()``). Baselines measured in the same
run: the same CasADi step Function called once per sample from Python (CasADi's virtual machine),
and the Python estimator's ``estimate`` over the whole run, per sample (vectorized; chained
compiled code where the package compiles it). Each family's lines::

    onboard step: N ns (ESTIMATOR, 3 gyros)
    python step: N ns (ESTIMATOR, 3 gyros) ...

then the goals of a 2 kHz cycle (500 us): <= 500 ns for the classic readings, the compensated
algorithm and its filter, <= 5 us for the extended Kalman filter (the family that solves a
Riccati update each sample: :class:`gyroblock.estimation.Kalman`).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from ..direct_design import design
from ..estimation import ESTIMATORS, Kalman, Measurements, make_estimator
from ..onboard import COMPILE_FLAGS, OnboardOptions, onboard_code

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
    e.estimate(data, code.step.onboard)  # build and load its functions
    tic = time.perf_counter()
    for _ in range(PY_REPEAT):
        e.estimate(data, code.step.onboard)
    return 1e9 * (time.perf_counter() - tic) / (PY_REPEAT * ref.t.size)


def main() -> dict:
    cc = shutil.which("cc")
    if cc is None:
        print("onboard: no C compiler (cc): nothing to measure")
        return {}
    block = design(40.0).block
    results = {}
    with tempfile.TemporaryDirectory(prefix="gyroblock_bench_onboard_") as tmp:
        for name in ESTIMATORS:
            code = onboard_code(block, make_estimator(name), options=OnboardOptions())
            folder = Path(tmp) / re.sub(r"\W", "_", name)
            folder.mkdir()
            c_ns, py_ns, est_ns = _c_ns(code, folder, cc), _python_step_ns(code), _estimate_ns(code)
            e = code.step.estimator
            goal = GOAL_KALMAN_NS if isinstance(e, Kalman) else GOAL_NS
            print(f"onboard step: {c_ns:.0f} ns ({e.label}, {code.step.n_gyros} gyros)")
            print(f"python step: {py_ns:.0f} ns ({e.label}, {code.step.n_gyros} gyros): the same CasADi Function "
                  f"per call from Python, {py_ns / c_ns:.0f}x the C; estimate() {est_ns:.0f} ns a sample over the run "
                  f"({est_ns / c_ns:.1f}x)")
            print(f"  state {code.state_bytes} bytes; goal <= {goal:g} ns: {'met' if c_ns <= goal else 'NOT met'}")
            results[name] = {"c_ns": c_ns, "python_step_ns": py_ns, "estimate_ns": est_ns,
                             "state_bytes": code.state_bytes, "goal_ns": goal}
    worst = max(results.values(), key=lambda r: r["c_ns"] / r["goal_ns"])
    print(f"onboard: every goal {'met' if all(r['c_ns'] <= r['goal_ns'] for r in results.values()) else 'NOT met'} "
          f"(worst {worst['c_ns']:.0f} ns of {worst['goal_ns']:g})")
    return results


if __name__ == "__main__":
    main()
