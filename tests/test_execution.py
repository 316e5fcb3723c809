"""Tests of gyroblock.execution: executors, chunk order, progress reports, interrupts of pools."""

import os
import subprocess
import sys
import textwrap
from concurrent.futures import ThreadPoolExecutor

import pytest

import gyroblock as gb
from gyroblock import execution as ex
from gyroblock.errors import InvalidParameterError


def square_chunk(chunk):
    return [x * x for x in chunk]


@pytest.mark.parametrize("bad", ["threads", "", 3, object(), True])
def test_unknown_executors_are_refused(bad):
    with pytest.raises(gb.InvalidParameterError, match="executor must be None"):
        ex.check_executor(bad)


@pytest.mark.parametrize("bad", [0, -1, True, 2.5, "2", 10**6])
def test_bad_worker_counts_are_refused(bad):
    with pytest.raises(gb.InvalidParameterError, match="n_workers must be an integer >= 1"):
        ex.check_executor("process", bad)


def test_results_do_not_depend_on_the_executor():
    chunks = [range(k, k + 3) for k in range(0, 12, 3)]
    serial = ex.run_chunks(square_chunk, chunks)
    assert serial == [x * x for x in range(12)]
    assert ex.run_chunks(square_chunk, chunks, executor="process", n_workers=2) == serial
    with ThreadPoolExecutor(2) as pool:
        assert ex.run_chunks(square_chunk, chunks, executor=pool) == serial
    with pytest.raises(gb.InvalidParameterError):
        ex.run_chunks(square_chunk, chunks, executor="bogus")


def test_progress_is_lines_without_carriage_returns_off_a_terminal(monkeypatch, capsys):
    # the CLI and the notebooks write to pipes and log files: a tqdm bar there is one endless line
    # of carriage returns; every bar of the package goes through progress_bar, which writes lines
    clock = iter(range(0, 100, 2))  # 2 s between updates: every update is printed
    monkeypatch.setattr(ex.time, "perf_counter", lambda: float(next(clock)))
    with ex.progress_bar(3, "work", True) as bar:
        assert bar.mode == "lines"
        for _ in range(3):
            bar.update()
    err = capsys.readouterr().err
    assert "\r" not in err and err.splitlines()[-1].startswith("work: 3/3")
    assert ex.progress_bar(3, "work", None).mode == "off"  # default: silent off a terminal
    assert ex.progress_bar(3, "work", False).mode == "off"


def test_no_tqdm_bar_outside_progress_bar():
    # every progress report of the package goes through execution.progress_bar (tqdm is imported
    # nowhere else), so that none writes a carriage-return bar to a pipe
    import ast
    from pathlib import Path

    root = Path(gb.__file__).parent
    users = []
    for path in root.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            if any(n.split(".")[0] == "tqdm" for n in names):
                users.append(str(path.relative_to(root)))
    assert sorted(set(users)) == ["execution.py"]


POOL_INTERRUPT = textwrap.dedent('''
    import os, signal, sys, threading, time, types
    # gyroblock.execution alone (errors, validation, execution), without the package's __init__
    pkg = types.ModuleType("gyroblock")
    pkg.__path__ = [sys.argv[1]]
    sys.modules["gyroblock"] = pkg
    from gyroblock.execution import run_chunks

    def slow(chunk):
        time.sleep(20)
        return list(chunk)

    threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()  # the main process only
    t0 = time.perf_counter()
    try:
        run_chunks(slow, [range(k, k + 1) for k in range(4)], executor="process", n_workers=2)
    except KeyboardInterrupt:
        print(f"interrupted after {time.perf_counter() - t0:.1f} s", flush=True)
''')


def test_an_interrupt_stops_a_process_pool_at_once(tmp_path):
    # only the main process gets SIGINT (as with kill -INT): the workers' 20 s chunks must not keep
    # the process alive (concurrent.futures would wait for them at exit); they are terminated
    pkg = os.path.dirname(gb.__file__)
    p = subprocess.run([sys.executable, "-c", POOL_INTERRUPT, pkg], capture_output=True, text=True, timeout=30)
    assert p.stdout.startswith("interrupted after"), (p.stdout, p.stderr)
    assert float(p.stdout.split()[2]) < 3.0  # the 0.5 s of the timer, not the 20 s of a chunk
    assert p.returncode == 0


# --------------------------------------------------------------------------------------------
# SIGTERM: nothing a run started outlives it

MC_IN_A_SCRIPT = textwrap.dedent('''
    import gyroblock as gb
    # far more work than the test waits for: the pool is busy when the signal comes
    gb.monte_carlo(40.0, [30.0, 60.0, 90.0], gb.ErrorBudget(misalignment_arcmin=1.0), runs=2000,
                   options=gb.RunOptions(executor="process", n_workers=2, chunk_size=1))
    print("not reached", flush=True)
''')


@pytest.mark.parametrize("sig", [
    "SIGTERM",
    pytest.param("SIGKILL", marks=pytest.mark.skipif(not sys.platform.startswith("linux"),
                                                     reason="the workers' parent-death signal is Linux's prctl")),
])
def test_a_killed_monte_carlo_leaves_no_worker(process_tree, sig):
    # a script using the library: SIGTERM stops the run and the interpreter exits with 143 and no
    # traceback, as after the default action; even SIGKILL (nothing can be cleaned up) leaves no
    # worker behind (each gets SIGTERM when its parent dies). Before: both workers stayed, for
    # ever, reparented to init and blocked on their call queue's pipe.
    import signal

    tree = process_tree(MC_IN_A_SCRIPT)
    tree.wait_until(lambda: len(tree.children()) >= 2, "the pool's two workers are started", root_alive=True)
    tree.root.send_signal(getattr(signal, sig))
    rc, out, err = tree.finish()
    assert rc == (143 if sig == "SIGTERM" else -signal.SIGKILL), err
    assert out == "" and "Traceback" not in err, err
    tree.wait_until(lambda: not tree.processes(), "every worker is gone")


# --------------------------------------------------------------------------------------------
# RunOptions: the run settings as one value


def test_run_options_cut_the_items_as_the_calls_did():
    serial = ex.RunOptions()
    assert serial.serial and serial.executor is None and serial.progress is False and serial.seed == 0
    assert [len(c) for c in serial.chunks(5)] == [1] * 5 and serial.workers(5) == 1  # one item a chunk serially
    assert ex.RunOptions(executor="serial").executor is None and ex.RunOptions(executor="serial") == serial
    pool = ex.RunOptions(executor="process", n_workers=2)
    assert pool.own_processes and not pool.serial
    assert [len(c) for c in pool.chunks(17)] == [3] * 5 + [2]  # about four chunks a worker: ceil(17 / 8)
    assert pool.workers(17) == 2 and pool.workers(1) == 1  # never more workers than chunks
    fixed = ex.RunOptions(executor="process", n_workers=4, chunk_size=5)
    assert [list(c) for c in fixed.chunks(7)] == [[0, 1, 2, 3, 4], [5, 6]] and fixed.workers(7) == 2
    assert ex.RunOptions(chunk_size=5).chunks(3) == [range(0, 1), range(1, 2), range(2, 3)]  # serially: per item
    # counted, not built: a request's workers are known before its chunks exist
    assert ex.RunOptions(executor="process", n_workers=2, chunk_size=1).workers(10**12) == 2


def test_run_options_are_one_source_of_each_setting():
    o = ex.RunOptions(seed=3, executor="process")
    assert ex.RunOptions.resolve(None, seed=3, executor="process") == o
    assert ex.RunOptions.resolve(o) is o
    assert ex.RunOptions.resolve(None, seed=None, executor=None) == ex.RunOptions()  # None: not given
    with pytest.raises(InvalidParameterError, match="not both"):
        ex.RunOptions.resolve(o, seed=3)
    with pytest.raises(InvalidParameterError, match="options must be a gyroblock.RunOptions"):
        ex.RunOptions.resolve({"seed": 3})
    for kw, match in [(dict(executor="threads"), "executor must be"), (dict(n_workers=0), "n_workers"),
                      (dict(chunk_size=0), "chunk_size"), (dict(progress="yes"), "progress"),
                      (dict(seed=-1), "seed must be an integer >= 0")]:
        with pytest.raises(InvalidParameterError, match=match):
            ex.RunOptions(**kw)
    assert gb.RunOptions is ex.RunOptions
