"""Tests of gyroblock.interrupts: SIGINT recorded in a block, delivered at checkpoints and at its end."""

import os
import signal
import threading

import casadi as ca
import pytest

from gyroblock import solver_options as so
from gyroblock.errors import Terminated
from gyroblock.execution import run_chunks
from gyroblock.interrupts import checkpoint, deferred_interrupt, interrupt_safe, raising_signals, signals_received


def _sigint():
    os.kill(os.getpid(), signal.SIGINT)  # handled at the next bytecode boundary of the main thread


def test_deferred_interrupt_delivers_after_the_block():
    done = []
    with pytest.raises(KeyboardInterrupt):
        with deferred_interrupt() as state:
            _sigint()
            done.append("the block went on")
            assert state.pending == 1 and state.received == 1
    assert done == ["the block went on"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handler restored
    with pytest.raises(KeyboardInterrupt):  # a second one stops the block at once
        with deferred_interrupt():
            _sigint()
            _sigint()
            done.append("not reached")
    assert done == ["the block went on"]


def test_a_checkpoint_delivers_a_recorded_interrupt_and_nothing_else():
    done = []
    with deferred_interrupt() as state:
        checkpoint()  # nothing recorded: nothing happens
        done.append("before")
    with pytest.raises(KeyboardInterrupt):
        with deferred_interrupt() as state:
            _sigint()
            done.append("recorded")
            checkpoint()
            done.append("not reached")
    assert done == ["before", "recorded"] and state.pending == 0 and state.received == 1
    checkpoint()  # outside a block: nothing to deliver


def test_the_end_of_a_nested_block_is_a_checkpoint():
    done = []
    with pytest.raises(KeyboardInterrupt):
        with deferred_interrupt() as outer:
            with deferred_interrupt() as inner:
                assert inner is outer  # nested blocks are one
                _sigint()
                done.append("the plugin call completes")
            done.append("not reached: its result is never used")
    assert done == ["the plugin call completes"]


def test_deferred_interrupt_chains_an_error_of_the_block():
    with pytest.raises(KeyboardInterrupt) as info:
        with deferred_interrupt():
            _sigint()
            raise RuntimeError("Error in Function::call: KeyboardInterrupt")
    assert isinstance(info.value.__cause__, RuntimeError)


def test_deferred_interrupt_respects_an_ignored_sigint_and_other_threads():
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with deferred_interrupt() as state:
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN and signal.SIGINT not in state.previous
            _sigint()  # ignored, as the process asked
            assert state.received == 0
    finally:
        signal.signal(signal.SIGINT, old)
    old_term = signal.signal(signal.SIGTERM, signal.SIG_IGN)
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with deferred_interrupt() as state:
            assert state is None  # both ignored: the block runs unchanged
    finally:
        signal.signal(signal.SIGINT, old)
        signal.signal(signal.SIGTERM, old_term)
    out = []
    x = ca.SX.sym("x", 2)
    S = ca.nlpsol("q", "ipopt", {"x": x, "f": ca.sumsqr(x - 1)}, so.ipopt_options(tol=1e-10, max_iter=50))
    t = threading.Thread(target=lambda: out.append(so.solve(S, x0=[0.0, 0.0])[1]))
    t.start()
    t.join()
    assert so.succeeded(out[0])  # no signal handler is touched outside the main thread


def test_a_custom_previous_handler_receives_the_signal():
    got = []
    old = signal.signal(signal.SIGINT, lambda s, f: got.append(s))
    try:
        with deferred_interrupt():
            _sigint()
            assert got == []  # held back
        assert got == [signal.SIGINT]  # delivered to it once, at the end; it did not raise
    finally:
        signal.signal(signal.SIGINT, old)


def _sigterm():
    os.kill(os.getpid(), signal.SIGTERM)  # held back by the blocks below; never the default action here


def test_sigterm_is_held_back_and_delivered_as_terminated():
    done = []
    n0 = signals_received()
    with pytest.raises(Terminated) as info:
        with deferred_interrupt() as state:
            _sigterm()
            done.append("the block went on")  # as a SIGINT: recorded, not raised inside the block
            assert state.pending == 1 and state.terminate
            checkpoint()
            done.append("not reached")
    assert done == ["the block went on"] and signals_received() == n0 + 1
    assert isinstance(info.value, SystemExit) and info.value.code == 143 and not isinstance(info.value, Exception)
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # handler restored
    with pytest.raises(Terminated):  # a pending SIGTERM wins over a SIGINT
        with deferred_interrupt():
            _sigint()
            _sigterm()  # the second signal: raised at once
            done.append("not reached")
    with pytest.raises(Terminated) as info:  # an error of the block is chained to it
        with deferred_interrupt():
            _sigterm()
            raise RuntimeError("Error in Function::call: SystemExit")
    assert isinstance(info.value.__cause__, RuntimeError)
    assert done == ["the block went on"]


def test_raising_signals_raises_where_the_signal_arrives_and_restores():
    with pytest.raises(Terminated):
        with raising_signals():
            assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
            _sigterm()
            for _ in range(1000):  # handled at the next bytecode boundary
                pass
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with pytest.raises(Terminated):  # through a deferral: delivered at its end, through the handler
        with raising_signals(), deferred_interrupt():
            _sigterm()


UNCAUGHT = """
import os, signal, sys, types
# gyroblock.interrupts alone (errors, interrupts), without the package's __init__
pkg = types.ModuleType("gyroblock")
pkg.__path__ = [sys.argv[1]]
sys.modules["gyroblock"] = pkg
from gyroblock.interrupts import checkpoint, deferred_interrupt
with deferred_interrupt():
    os.kill(os.getpid(), signal.SIGTERM)
    print("held back", flush=True)
    checkpoint()
print("not reached", flush=True)
"""


def test_an_uncaught_terminated_exits_143_without_a_traceback():
    # a script: SIGTERM in a deferral ends it as the default action would (status 143), but
    # through the checkpoint, so that the run unwinds first
    import subprocess
    import sys

    import gyroblock

    pkg = os.path.dirname(gyroblock.__file__)
    p = subprocess.run([sys.executable, "-c", UNCAUGHT, pkg], capture_output=True, text=True, timeout=60)
    assert (p.returncode, p.stdout, p.stderr) == (143, "held back\n", "")


def test_interrupt_safe_forwards_the_function():
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [2 * x])
    g = interrupt_safe(f)
    assert interrupt_safe(g) is g
    assert float(g(3.0)) == 6.0 and g.name() == "f" and g.n_in() == 1
    assert "InterruptSafe" in repr(g)


def _chunk(c):
    if c == 1:
        _sigint()
    return [c]


def test_run_chunks_stops_after_the_interrupted_chunk():
    seen = []

    def chunk(c):
        seen.append(c)
        out = _chunk(c)
        seen.append(f"{c} done")
        return out

    with pytest.raises(KeyboardInterrupt):  # its own deferral (a notebook's call)
        run_chunks(chunk, [0, 1, 2, 3], progress=False)
    assert seen == [0, "0 done", 1, "1 done"]  # chunk 1 completed (its result is not used), chunk 2 never started
    seen.clear()
    with pytest.raises(KeyboardInterrupt):
        with deferred_interrupt():  # a caller's deferral (a CLI command's)
            run_chunks(chunk, [0, 1, 2, 3], progress=False)
    assert seen == [0, "0 done", 1, "1 done"]
    seen.clear()
    with pytest.raises(KeyboardInterrupt):  # not deferred: raised where it arrives, inside chunk 1
        run_chunks(chunk, [0, 1, 2, 3], progress=False, defer_interrupts=False)
    assert seen == [0, "0 done", 1]


def test_run_chunks_delivers_while_waiting_for_a_pool():
    from concurrent.futures import ThreadPoolExecutor

    release, returned = threading.Event(), []

    def slow(c):
        release.wait(10.0)
        returned.append(c)
        return [c]

    with ThreadPoolExecutor(1) as pool:
        timer = threading.Timer(0.1, _sigint)
        timer.start()
        try:
            with pytest.raises(KeyboardInterrupt):
                with deferred_interrupt():
                    run_chunks(slow, [0, 1], executor=pool, progress=False)  # waits until released
            assert returned == []  # delivered while the chunk was still running, not after it
        finally:
            release.set()
            timer.join()
