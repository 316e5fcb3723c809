"""gyroblock.notebook_engine: cells in a fork of the caller, recorded as a Jupyter kernel records them."""

from __future__ import annotations

import os
import re
import signal
import threading
import warnings
from pathlib import Path

import nbformat
import pytest

from gyroblock import notebook_engine as ne
from gyroblock import notebooks as nbs

#: a notebook exercising every kind of output a kernel records; no gyroblock import, so that its
#: kernel run is cheap (the project's notebooks run on both engines in tests/test_notebooks.py)
CELLS = [
    "x = 1\nout_dir = '.'\ninteractive = False",  # parameters
    "import sys, warnings\nprint('to stdout', x)\nprint('to stderr', file=sys.stderr)\nprint('again')",
    "import pandas as pd\nfrom IPython.display import display\ndisplay(pd.DataFrame({'a': [x, 2]}))\n41 + x",
    "import matplotlib.pyplot as plt\nfig, ax = plt.subplots(figsize=(2, 1))\nax.plot([0, 1], [0, x])\n"
    "warnings.warn('a figure warning', UserWarning)",
    "import os\nprint(os.getcwd() == out_dir)\nopen('written.txt', 'w').write('here')",
]


def _write(folder: Path, name: str, cells: list[str]) -> None:
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(c) for c in cells]
    nb.cells[0].metadata["tags"] = ["parameters"]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, folder / f"{name}.ipynb")


@pytest.fixture
def registry(tmp_path, monkeypatch):
    src = tmp_path / "src"
    src.mkdir()
    monkeypatch.setattr(nbs, "notebooks_dir", lambda: src)

    def add(name, cells, **small):
        _write(src, name, cells)
        monkeypatch.setitem(nbs.NOTEBOOKS, name, nbs.NotebookSpec(file=f"{name}.ipynb", small=small))
        return name

    return add


def _shape(nb):
    """Per code cell: execution count and (type, stream name or sorted data keys, text) of each output."""
    def one(o):
        if o.output_type == "stream":  # a warning names the cell's file, which each shell names its own way
            return ("stream", o.name, re.sub(r"^\S+:(\d+): (\w+Warning)", r"<cell>:\1: \2", o.text, flags=re.M))
        if o.output_type == "error":
            return ("error", o.ename, o.evalue)
        return (o.output_type, tuple(sorted(o.data)), o.data.get("text/plain"))
    return [(c.execution_count, [one(o) for o in c.outputs]) for c in nb.cells if c.cell_type == "code"]


def test_outputs_are_recorded_as_a_kernel_records_them(registry, tmp_path):
    name = registry("00_outputs", CELLS, x=3)
    got = {}
    for engine in nbs.ENGINES:
        path = nbs.run_notebook(name, tmp_path / engine, size="small", progress=False, engine=engine)
        got[engine] = nbformat.read(path, as_version=4)
        assert (tmp_path / engine / "written.txt").read_text() == "here"  # out_dir is the working directory
    kernel, forked = _shape(got["kernel"]), _shape(got["in-process"])
    assert forked == kernel
    # what the comparison covers: streams merged per name, display_data, execute_result, a figure, a warning
    kinds = {o[0] for _count, outs in forked for o in outs}
    assert kinds == {"stream", "display_data", "execute_result"}
    cells = {c.source: (c.execution_count, c.outputs) for c in got["in-process"].cells if c.cell_type == "code"}
    assert [(o.name, o.text) for o in cells[CELLS[1]][1]] == [("stdout", "to stdout 3\nagain\n"), ("stderr", "to stderr\n")]
    assert cells[CELLS[2]][1][-1].data == {"text/plain": "44"}
    assert cells[CELLS[4]][1][0].text == "True\n"  # the working directory is out_dir
    assert cells[CELLS[2]][1][-1].execution_count == cells[CELLS[2]][0]
    assert any("image/png" in o.get("data", {}) for o in cells[CELLS[3]][1])
    assert any(o.get("name") == "stderr" and "a figure warning" in o.text for o in cells[CELLS[3]][1])


def test_a_failing_cell_is_named_and_its_notebook_kept(registry, tmp_path):
    name = registry("00_fails", ["x = 1\nout_dir = '.'", "print('before')", "1 / 0", "print('never')"])
    with pytest.raises(nbs.NotebookError) as info:
        nbs.run_notebook(name, tmp_path, size="small", progress=False, engine="in-process")
    msg = str(info.value)
    assert "failed in cell" in msg and "ZeroDivisionError" in msg and "'1 / 0'" in msg
    nb = nbformat.read(tmp_path / "notebooks" / f"{name}.ipynb", as_version=4)
    cell = {c.source: c for c in nb.cells if c.cell_type == "code"}
    assert [o.output_type for o in cell["1 / 0"].outputs] == ["error"]
    assert cell["1 / 0"].outputs[0]["ename"] == "ZeroDivisionError" and cell["1 / 0"].outputs[0]["traceback"]
    assert cell["print('before')"].outputs[0]["text"] == "before\n"
    assert cell["print('never')"].execution_count is None and not cell["print('never')"].outputs  # not run


def test_a_cell_over_the_timeout_fails_by_name(registry, tmp_path):
    # the cell waits on a pipe nobody writes: only the timeout can end it
    name = registry("00_hangs", ["out_dir = '.'", "import os\nr, w = os.pipe()\nos.read(r, 1)"])
    with pytest.raises(nbs.NotebookError, match="CellTimeoutError"):
        nbs.run_notebook(name, tmp_path, size="small", progress=False, engine="in-process", cell_timeout_s=0.2)


def test_the_child_starts_from_a_kernels_state_and_leaves_the_callers(registry, tmp_path):
    # a warning this process has already shown (and records) is shown again, on the notebook's stderr
    # (a kernel is a new interpreter); what a cell changes in a module stays in the child
    cwd = os.getcwd()
    name = registry("00_state", ["out_dir = '.'", "import tests.test_notebook_engine as m\nm.warn_from_here()\n"
                                 "m.CHANGED = True"])
    with warnings.catch_warnings(record=True) as log:
        warnings.simplefilter("default")
        warn_from_here()
        warn_from_here()
        assert len(log) == 1  # shown once per location
        path = nbs.run_notebook(name, tmp_path, size="small", progress=False, engine="in-process")
    assert len(log) == 1
    out = [o for c in nbformat.read(path, as_version=4).cells if "warn_from_here" in c.source for o in c.outputs]
    assert [o.name for o in out if "shown once per location" in o.get("text", "")] == ["stderr"]
    assert os.getcwd() == cwd and "CHANGED" not in globals()


def warn_from_here():
    warnings.warn("shown once per location", UserWarning)


def test_run_forked_returns_raises_and_reports_a_dead_child():
    assert ne.run_forked(pow, 2, 10) == 1024
    with pytest.raises(ZeroDivisionError):
        ne.run_forked(divmod, 1, 0)
    with pytest.raises(ne.ForkedRunError, match="ended without an answer"):
        ne.run_forked(os._exit, 3)


def test_an_interrupt_kills_the_child(tmp_path):
    # Ctrl-C at the main thread as soon as the child has started: run_forked holds SIGINT from before the
    # fork until it is ready to kill the child, so the interrupt is never lost nor leaves the child running
    marker = tmp_path / "child_pid"
    done = threading.Event()

    def wait_for_ever(path):
        tmp = path.with_suffix(".tmp")
        tmp.write_text(str(os.getpid()))
        os.replace(tmp, path)  # the pid complete when the file appears
        signal.pause()

    def interrupt_when_started():
        while not marker.exists():
            if done.wait(0.005):
                return
        signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)

    t = threading.Thread(target=interrupt_when_started)
    t.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            ne.run_forked(wait_for_ever, marker)
    finally:
        done.set()
        t.join()
    with pytest.raises(ProcessLookupError):  # killed and reaped
        os.kill(int(marker.read_text()), 0)


def test_engine_is_checked_by_name(registry, tmp_path):
    name = registry("00_any", ["out_dir = '.'"])
    with pytest.raises(nbs.InvalidParameterError, match="engine"):
        nbs.run_notebook(name, tmp_path, size="small", engine="thread")
