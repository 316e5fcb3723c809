"""Memory of the Monte Carlo calls: estimates within a factor 2 of the measured peak, refusals
before any work, allocation failures as a named error (gyroblock.robustness.memory).

The measurements run in fresh subprocesses, side by side: after a small warm-up call (compiled
code loaded) and ``malloc_trim`` (the warm-up's freed heap, which a run would reuse unseen, given
back), the rise of the peak resident set size (``VmHWM``, reset through ``/proc/self/clear_refs``;
for a pool worker ``ru_maxrss`` of the children) during the call, against the estimate of the
same call. The ratio is asserted, never an absolute size.
"""

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import gyroblock as gb
from gyroblock import execution
from gyroblock import validation as v
from gyroblock.robustness import estimator_comparison as ec
from gyroblock.robustness import trials
from gyroblock.robustness.memory import monte_carlo_bytes

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="ru_maxrss and RLIMIT_AS as on Linux")

TH3_40 = (283.5124756509727, 23.905055982026134, 190.12661292138444)  # the J-optimal gyro 3 at 40 deg


class Subprocesses:
    """Fresh Python processes started together (each measurement needs its own process; they run
    side by side on the machine's cores), each printing its result on its last line."""

    def __init__(self, codes):
        env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
        env.pop(v.MEMORY_ENV, None)
        self.procs = {name: subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)], stdout=subprocess.PIPE,
                                             stderr=subprocess.PIPE, text=True, env=env)
                      for name, code in codes.items()}
        self.done = {}

    def result(self, name, timeout=600.0):
        if name not in self.done:
            out, err = self.procs[name].communicate(timeout=timeout)
            assert self.procs[name].returncode == 0, err[-3000:]
            self.done[name] = out.strip().splitlines()[-1]
        return self.done[name]

    def close(self):
        for p in self.procs.values():
            if p.poll() is None:
                p.kill()
                p.communicate()


_MEASURE = """
import ctypes, gc, json, resource, sys
import gyroblock as gb
from gyroblock.estimation.estimators import as_estimators
from gyroblock.robustness.memory import comparison_bytes, monte_carlo_bytes
TH3 = {th3!r}


def status(key):
    with open("/proc/self/status") as f:
        return int(dict(line.split(":", 1) for line in f)[key].split()[0]) * 1024


def trimmed():
    gc.collect()
    ctypes.CDLL("libc.so.6").malloc_trim(0)  # the freed heap back to the system: not reused unseen


def peak_here(run, rate):
    run(2000.0)  # warm-up: compiled code loaded, the small structures built
    trimmed()
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")  # resets VmHWM, the peak resident set size, to the current one
    before = status("VmRSS")
    run(rate)
    return status("VmHWM") - before


def peak_of_a_worker(run, rate):
    trimmed()
    run(2000.0)  # a pool of its own: the largest worker's peak (ru_maxrss of the children)
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
    run(rate)
    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024 - before


def samples(rate):
    return round(0.1 * rate) + 1


out = {{}}
noise = dict(beta_rad=1e-6, Q=1e-6)
mc = lambda r, **kw: gb.monte_carlo(40.0, TH3, gb.ErrorBudget(misalignment_arcmin=1.0, noise=noise, rate_hz=r), runs=1, **kw)
# 3e4 samples (about 90 MB): the worker of a pool first (forked from this process while it is
# small), then this process; compare_estimators at another size (the simulation's functions of
# 3e4 points are cached by now)
out["pool"] = (monte_carlo_bytes(1, samples(3e5), 1, True)[1],
               peak_of_a_worker(lambda r: mc(r, options=gb.RunOptions(executor="process", n_workers=1)), 3e5))
out["serial"] = (monte_carlo_bytes(1, samples(3e5))[0], peak_here(mc, 3e5))
ests, tunings = ["classic", "compensated", "compensated+filter"], {{"compensated+filter": [20.0, 100.0]}}
e = as_estimators(ests, tunings, True)
ce = lambda r: gb.compare_estimators(40.0, TH3, budget=gb.ErrorBudget.reference().replace(rate_hz=r), estimators=ests,
                                     tunings=tunings, runs=1)
out["comparison"] = (comparison_bytes(1, samples(3.5e5), {{type(x) for x in e}}, len(e), 0.25)[0], peak_here(ce, 3.5e5))
print(json.dumps(out))
"""

_ADDRESS_SPACE = """
import json, resource, sys
import gyroblock as gb
from gyroblock.robustness import engine
TH3 = {th3!r}
gb.monte_carlo(40.0, TH3, gb.ErrorBudget(rate_hz=2000.0), runs=1)  # warm-up: compiled code loaded
with open("/proc/self/statm") as f:
    vm = int(f.read().split()[0]) * resource.getpagesize()
resource.setrlimit(resource.RLIMIT_AS, (vm + 250 * 2**20, resource.RLIM_INFINITY))  # 250 MiB more, ulimit -v


def outcome():
    try:
        gb.monte_carlo(40.0, TH3, gb.ErrorBudget(rate_hz=2e6), runs=1)  # 200001 samples: about 620 MB
        return "no error"
    except MemoryError as e:
        return " | ".join([type(e).__name__, str(isinstance(e, gb.GyroblockError)), type(e.__cause__).__name__, str(e)])


limit = outcome()
engine.memory_budget = lambda *a, **k: None  # the estimates out of the way: the allocation itself must fail
from gyroblock.simulation import arguments as simulator  # where simulate's memory check is
simulator.memory_budget = lambda *a, **k: None
print(json.dumps({{"limit": limit, "backstop": outcome()}}))
"""


@pytest.fixture(scope="module")
def processes():
    p = Subprocesses({"measure": _MEASURE.format(th3=TH3_40), "address_space": _ADDRESS_SPACE.format(th3=TH3_40)})
    yield p
    p.close()


@pytest.mark.parametrize("case", ["serial", "pool", "comparison"])
def test_estimate_is_within_a_factor_two_of_the_measured_peak(processes, case):
    # serial: the process's peak; pool: the peak of a worker (each holds one run at a time);
    # comparison: compare_estimators with the classic reading, the discrete algorithm and filters.
    # Measured 3.0-3.2 kB a sample for 3e4 to 1e6 samples (13 kB before the chains ran in chunks)
    estimate, measured = json.loads(processes.result("measure"))[case]
    assert 0.5 <= estimate / measured <= 2.0, (estimate, measured)


def test_an_address_space_limit_is_refused_up_front(processes):
    # the issue: under ulimit -v the run ended in CasADi's std::bad_alloc, with a traceback
    out = json.loads(processes.result("address_space"))["limit"]
    name, is_ours, _cause, msg = out.split(" | ")
    assert (name, is_ours) == ("ResourceLimitError", "True"), out
    assert "RLIMIT_AS" in msg and "lower rate_hz" in msg


def test_a_failed_allocation_is_a_named_error(processes):
    # the backstop: CasADi's bad_alloc (a RuntimeError) or numpy's MemoryError in a run
    out = json.loads(processes.result("address_space"))["backstop"]
    name, is_ours, cause, msg = out.split(" | ")
    assert (name, is_ours) == ("OutOfMemoryError", "True"), out
    assert cause in ("RuntimeError", "MemoryError") and "monte_carlo run 0" in msg and "Lower rate_hz" in msg


def test_a_request_too_large_is_refused_by_name_before_any_work(monkeypatch):
    monkeypatch.setenv(v.MEMORY_ENV, "1G")

    def no_work(*args, **kwargs):
        raise AssertionError("the work started")

    monkeypatch.setattr(execution, "run_chunks", no_work)
    # 400001 samples a run need about 1.2 GiB (the old estimate said 0.4 GiB and went on)
    with pytest.raises(gb.ResourceLimitError, match=r"monte_carlo\(runs=1, rate_hz=4000000.0.*400001 samples a run"
                       r".*lower rate_hz or t_end") as info:
        gb.monte_carlo(40.0, TH3_40, gb.ErrorBudget(rate_hz=4e6), runs=1)
    assert isinstance(info.value, MemoryError) and isinstance(info.value, gb.GyroblockError)
    with pytest.raises(gb.ResourceLimitError, match=r"compare_estimators\(runs=1, 9 estimators, rate_hz=4000000.0"):
        gb.compare_estimators(40.0, TH3_40, budget=gb.ErrorBudget.reference().replace(rate_hz=4e6), runs=1,
                              estimators=["classic", "compensated", "kalman"])
    # two workers of a process pool hold a run each
    monkeypatch.setenv(v.MEMORY_ENV, "1.2G")
    v.memory_budget(monte_carlo_bytes(2, 200001, 1)[0], "one worker")  # fits serially
    with pytest.raises(gb.ResourceLimitError, match="2 workers"):
        gb.monte_carlo(40.0, TH3_40, gb.ErrorBudget(rate_hz=2e6), runs=2,
                       options=gb.RunOptions(executor="process", n_workers=2))


def test_numpy_and_casadi_allocation_failures_in_a_run_are_translated(monkeypatch):
    def numpy_fails(*args, **kwargs):
        raise MemoryError("Unable to allocate 7.45 GiB for an array")

    monkeypatch.setattr(trials, "sampled_metrics", numpy_fails)
    with pytest.raises(gb.OutOfMemoryError, match=r"monte_carlo run 0 \(2001 samples a run.*numpy") as info:
        gb.monte_carlo(40.0, TH3_40, gb.ErrorBudget(rate_hz=2e4), runs=1)
    assert isinstance(info.value.__cause__, MemoryError)

    def casadi_fails(spec, i):
        raise RuntimeError(".../function_internal.cpp:156: Error calling Map::init for 'map':\nstd::bad_alloc")

    monkeypatch.setattr(ec, "run_measurements", casadi_fails)
    with pytest.raises(gb.OutOfMemoryError, match=r"compare_estimators run 0 .*std::bad_alloc"):
        gb.compare_estimators(40.0, TH3_40, runs=1, estimators=["classic"])


def test_chunked_chains_bound_what_the_estimators_cache(monkeypatch):
    # a chain of n steps costs 10 kB a step and was cached by n: 10 GB kept after 1e6 samples;
    # now only chains of at most CHUNK_STEPS steps are built, whatever the samples
    from gyroblock.casadi_io import CHUNK_STEPS
    from gyroblock.estimation import discrete

    built = []
    real = discrete.discrete_integrator

    def recording(method, n_steps):
        built.append(n_steps)
        return real(method, n_steps)

    monkeypatch.setattr(discrete, "discrete_integrator", recording)
    o = gb.BlockOrientation.paper(40.0, TH3_40)
    for n in (3001, 5003):
        z = np.zeros((n, 3))
        x, _ = discrete.sampled_onboard(o, None, 2e4, z, z, method="trapezoidal")
        assert x.shape == (n, 3)
    assert built and max(built) <= CHUNK_STEPS
