"""Shared fixtures: expensive results are computed once per test session.

Sections: general; process trees (a run in a subprocess, and every process it starts);
notebooks (each registered notebook executed once, small parameters, in the background while
the unit tests run); design (direct_design results shared by several test files); estimation.
"""

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import uuid
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from gyroblock import notebooks as nbs

# papermill (and nbformat) without jsonschema's 2.2 s RFC 3987 parser, as `gyroblock run` does,
# before any test module imports nbformat
nbs.import_papermill()

import nbformat  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import psutil  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

from gyroblock.reports import table_io as tio  # noqa: E402

#: pointers at files users do not have (the project's private copy of the paper and its notes):
#: no tracked file may contain them (spelled apart here so that this file does not either)
FOREIGN_POINTERS = ("reproduction" + "-notes", "notes" + " item", "shared" + "/paper")

settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True)
settings.load_profile("ci")


# --------------------------------------------------------------------------------------------
# general


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


# --------------------------------------------------------------------------------------------
# process trees

#: environment variable marking every process of a :class:`ProcessTree` (inherited by all it starts)
TREE_MARKER = "GYROBLOCK_TEST_TREE"


class ProcessTree:
    """``python -c code *args`` in a subprocess, and every process it starts, found by a marker
    in their environment (kept through re-parenting to init, new sessions and exec).

    ``processes()`` lists those alive (the root included until it has been waited for);
    ``wait_until(predicate)`` polls with a generous deadline (a bound on how long the test may
    hang, never the property tested); ``close()`` kills whatever is left (a failed test).
    """

    def __init__(self, code, *args, cwd=None):
        self.marker = uuid.uuid4().hex
        env = dict(os.environ, **{TREE_MARKER: self.marker})
        self.root = subprocess.Popen([sys.executable, "-c", code, *map(str, args)], cwd=cwd, env=env,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def processes(self):
        found = []
        for p in psutil.process_iter():
            try:
                if p.pid != os.getpid() and p.environ().get(TREE_MARKER) == self.marker and p.status() != psutil.STATUS_ZOMBIE:
                    found.append(p)
            except (psutil.Error, OSError):  # gone, or another user's
                pass
        return found

    def children(self):
        return [p for p in self.processes() if p.pid != self.root.pid]

    def wait_until(self, predicate, what, deadline_s=60.0, root_alive=False):
        """Poll ``predicate`` until it holds; AssertionError after ``deadline_s`` or, with
        ``root_alive``, as soon as the root has exited without it holding."""
        t_end = time.monotonic() + deadline_s
        while not predicate():
            if root_alive and self.root.poll() is not None:
                out, err = self.root.communicate()
                raise AssertionError(f"the run ended (exit {self.root.returncode}) before {what}: {err[-3000:]}")
            if time.monotonic() > t_end:
                raise AssertionError(f"{what}: not within {deadline_s} s")
            time.sleep(0.05)

    def finish(self, timeout=60.0):
        """(exit status, stdout, stderr) of the root, once it has exited."""
        out, err = self.root.communicate(timeout=timeout)
        return self.root.returncode, out, err

    def close(self):
        for p in self.processes():
            try:
                p.kill()
            except psutil.Error:
                pass
        if self.root.poll() is None:
            self.root.kill()
        self.root.communicate()


@pytest.fixture
def process_tree():
    """Start :class:`ProcessTree` s; whatever they leave alive is killed after the test."""
    trees = []

    def start(code, *args, **kw):
        trees.append(ProcessTree(code, *args, **kw))
        return trees[-1]

    yield start
    for t in trees:
        t.close()


def write_sleeper_notebook(path):
    """A notebook that writes ``out_dir/started_<tag>`` (the kernel is executing it), then sleeps
    ``seconds`` and prints; parameters ``out_dir``, ``seconds``, ``tag``."""
    nb = nbformat.v4.new_notebook()
    params = nbformat.v4.new_code_cell("out_dir = None\nseconds = 0.0\ntag = 'a'")
    params.metadata["tags"] = ["parameters"]
    nb.cells = [params, nbformat.v4.new_code_cell(
        "import pathlib, time\npathlib.Path(out_dir, f'started_{tag}').write_text('x')\ntime.sleep(seconds)\n"
        "print('slept', seconds)")]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, path)
    return path


# --------------------------------------------------------------------------------------------
# notebooks


# Executing a notebook is mostly a separate kernel process working. Results do not depend on how
# the runs are scheduled: each run executes alone, with its parameters, into its own folder.
# - `make test` (pytest-xdist, two workers): the notebook tests come first, ordered by the run
#   they need; each run is executed once for the whole session, by the first worker that needs
#   it, into a folder the workers share (see `shared_result`); the other worker meanwhile runs
#   unit tests.
# - a single process (plain `pytest`): the runs the session needs are queued at the end of the
#   collection on one background worker process (not a thread: papermill's message loop would
#   compete with the tests for the GIL) and the notebook tests are moved to the end.
#: name -> (registered notebook, parameters or None for its small set): every run the tests use
NOTEBOOK_RUNS = {name: (name, None) for name in nbs.available_notebooks()}
NOTEBOOK_RUNS.update({
    # notebook 01 with other parameters. Its widgets (interactive=True) are not executed here:
    # @ipywidgets.interact under papermill/nbclient intermittently never returns (a known upstream
    # race, nteract/papermill#723, jupyter/nbclient#312; seen once in this suite)
    "01_custom": ("01_model_and_paper_route", {"theta21_deg": 40.0, "convention": "physical",
                                               "weights": [1.0, 2.0, 0.5], "band_step_deg": 45.0,
                                               "figure_formats": ["png"], "figure_dpi": 60, "show_figures": False}),
    # theta21 = 180 deg: the reduced system is not controllable, a cell raises
    "01_failing": ("01_model_and_paper_route", {"theta21_deg": 180.0, "band_step_deg": 90.0}),
})
#: the runs executed on a Jupyter kernel, as `gyroblock run` executes every notebook; the others run
#: in a fork of the test process (gyroblock.notebook_engine): the same cells under papermill, without
#: a kernel's start and the notebook's imports (1.6 s of CPU a run)
KERNEL_RUNS = {"01_failing"}
#: longest a notebook cell may run in the tests, s (the slowest small cell takes ~3 s)
CELL_TIMEOUT_S = 120.0
#: environment variable naming the folder that the session's processes share (set by the
#: controller, or the single process, before any worker starts; inherited by the workers)
SHARED_ENV = "GYROBLOCK_TEST_SHARED"
_QUEUE: dict = {}
_POOL: list = []
_MEMO: dict = {}


def _warm_for_forks():
    """Once per process, before its first in-process notebook run: build what the notebooks and this process's
    unit tests both use (the 40 deg design, the paper's route, a simulation, one comparison run), so that the
    forked runs inherit it instead of each building it again (measured: 0.85 s here, 5.4 s less in the forks)."""
    if _MEMO.get("warm"):
        return
    import gyroblock as gb

    d = gb.design(40.0)
    gb.paper_route(40.0, "physical", integrate=True)
    gb.simulate_step(40.0, d.theta3_deg, t_end=0.02, n_points=101)
    gb.compare_estimators(40.0, d.theta3_deg, gb.ErrorBudget.reference(), runs=1)
    _MEMO["warm"] = True


def run_notebook_job(key, out):
    """One entry of :data:`NOTEBOOK_RUNS` into ``out``: (executed path, out), or the NotebookError."""
    name, params = NOTEBOOK_RUNS[key]
    if key not in KERNEL_RUNS:
        _warm_for_forks()
    try:
        kw = {"size": "small"} if params is None else {"parameters": params}
        # a hung cell fails its test after CELL_TIMEOUT_S instead of stopping the suite
        engine = "kernel" if key in KERNEL_RUNS else "in-process"
        return nbs.run_notebook(name, out, progress=False, cell_timeout_s=CELL_TIMEOUT_S, engine=engine, **kw), out
    except nbs.NotebookError as exc:
        return exc, out


def shared_root() -> Path:
    """The folder the session's processes share (created by :func:`pytest_configure`)."""
    return Path(os.environ[SHARED_ENV])


def shared_result(key, compute):
    """``compute()`` once for the whole session, whichever process asks first: the others wait
    on a lock and read the pickled result from :func:`shared_root` (a worker that asks twice
    reads its memo)."""
    import fcntl
    import pickle

    if key in _MEMO:
        return _MEMO[key]
    root = shared_root()
    result_path = root / f"{key}.pkl"
    with open(root / f"{key}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if result_path.is_file():
            value = pickle.loads(result_path.read_bytes())
        else:
            value = compute()
            tmp = result_path.with_suffix(".tmp")
            tmp.write_bytes(pickle.dumps(value))
            os.replace(tmp, result_path)
    _MEMO[key] = value
    return value


def _start_notebook_runs():
    root = Path(tempfile.mkdtemp(prefix="gyroblock-notebooks-"))
    pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
    _POOL.extend([pool, root])
    for key in NOTEBOOK_RUNS:  # the registered runs first: most notebook tests need one of them
        _QUEUE[key] = pool.submit(run_notebook_job, key, root / key)


def _worker() -> bool:
    return bool(os.environ.get("PYTEST_XDIST_WORKER"))


def _distributed(config) -> bool:
    """The session runs under pytest-xdist (``make test``: ``-n 2``), as its controller or a worker."""
    return _worker() or bool(getattr(config.option, "numprocesses", None))


def _whole_suite(config) -> bool:
    """The session runs every test (no -k, -m, or file selection): it will need every notebook run."""
    opt = config.option
    root = Path(config.rootpath).resolve()
    whole = {root} | {(root / t).resolve() for t in config.getini("testpaths")}
    return not (opt.keyword or opt.markexpr or opt.collectonly or getattr(opt, "lf", False)) and all(
        (root / a).resolve() in whole for a in (config.args or ["."]))


def notebook_keys(item) -> list:
    """The keys of :data:`NOTEBOOK_RUNS` a notebook test needs: the ``notebook`` marker's arguments,
    or the registered notebook of a test parametrized by ``name``. A test that uses a notebook run
    without saying which, or names an unknown one, is a usage error."""
    marker = item.get_closest_marker("notebook")
    keys = [] if marker is None else list(marker.args)
    if marker is not None and not keys and hasattr(item, "callspec") and "name" in item.callspec.params:
        keys = [item.callspec.params["name"]]
    uses_run = {"executed", "notebook_run"} & set(getattr(item, "fixturenames", ()))
    if (marker is not None or uses_run) and (not keys or any(k not in NOTEBOOK_RUNS for k in keys)):
        raise pytest.UsageError(f"{item.nodeid}: mark it @pytest.mark.notebook(KEY, ...) with the runs it uses, "
                                f"each one of {sorted(NOTEBOOK_RUNS)} (got {keys})")
    return keys


def pytest_configure(config):
    # a suite started as a background job (`make test &` in a script) inherits SIGINT ignored, and
    # so would every process it starts: the interrupt tests need Ctrl-C as a terminal delivers it
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if not _worker():  # the controller or the single process: the folder its workers will share
        os.environ[SHARED_ENV] = tempfile.mkdtemp(prefix="gyroblock-tests-")
        if not _distributed(config):
            config.pluginmanager.register(_NotebookQueue(), "gyroblock-notebook-queue")


def pytest_unconfigure(config):
    if not _worker() and SHARED_ENV in os.environ:
        shutil.rmtree(os.environ.pop(SHARED_ENV), ignore_errors=True)


def pytest_sessionstart(session):
    # the whole suite in one process: start the notebooks now, so that they also run during the
    # collection (~5 s)
    if _whole_suite(session.config) and not _distributed(session.config):
        _start_notebook_runs()


def pytest_collection_modifyitems(session, config, items):
    keys = {it.nodeid: notebook_keys(it) for it in items}
    if _distributed(config):
        # the notebook tests first, those of one run together: the first worker's first batch
        # holds them, and the other worker starts on unit tests
        order = {k: i for i, k in enumerate(NOTEBOOK_RUNS)}
        nb = sorted((it for it in items if keys[it.nodeid]), key=lambda it: order[keys[it.nodeid][0]])
        items[:] = nb + [it for it in items if not keys[it.nodeid]]


class _NotebookQueue:
    """A single process: the notebook tests last, their runs queued in the background (or cancelled)."""

    @pytest.hookimpl(trylast=True)  # after -k / -m deselection: only the runs this session needs
    def pytest_collection_modifyitems(self, session, config, items):
        is_nb = [it.get_closest_marker("notebook") is not None for it in items]
        if config.option.collectonly:
            return
        if not any(is_nb):
            for fut in _QUEUE.values():
                fut.cancel()
            return
        items[:] = [it for it, nb in zip(items, is_nb) if not nb] + [it for it, nb in zip(items, is_nb) if nb]
        if not _POOL:
            _start_notebook_runs()


def pytest_sessionfinish(session, exitstatus):
    if _POOL:
        pool, root = _POOL
        pool.shutdown(wait=True, cancel_futures=True)
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture(scope="session")
def notebook_run():
    """key of :data:`NOTEBOOK_RUNS` -> (executed path or the NotebookError it raised, out_dir), each run
    once per session (queued in the background when the session is one process)."""

    def get(key):
        fut = _QUEUE.get(key)
        if fut is not None:
            return _MEMO.setdefault("notebook-" + key, fut.result())
        return shared_result("notebook-" + key, lambda: run_notebook_job(key, shared_root() / "notebooks" / key))

    return get


@pytest.fixture(scope="session")
def executed(notebook_run):
    """name -> (executed notebook path, out_dir) of a registered notebook run with its small parameters."""

    def run(name):
        path, out = notebook_run(name)
        if isinstance(path, BaseException):
            raise path
        return path, out

    return run


def assert_executed_without_errors(path):
    """The executed notebook at ``path``: every code cell ran, none raised."""
    nb = nbformat.read(path, as_version=4)
    for i, c in enumerate(c for c in nb.cells if c.cell_type == "code"):
        assert c.execution_count is not None, f"{path.name}: code cell {i} was not executed"
        errors = [o for o in c.outputs if o.output_type == "error"]
        assert not errors, f"{path.name}: code cell {i} raised {errors[0].ename}: {errors[0].evalue}"
        # every figure the run saves passes the figure check (save_figure warns with its problems)
        warned = [o.text for o in c.outputs if o.output_type == "stream" and "FigureCheckWarning" in o.text]
        assert not warned, f"{path.name}: code cell {i}: {warned[0][-600:]}"
    return nb


def compile_latex(folder, body):
    """pdflatex (non-stop, halting on the first error) on an article with the packages the
    exported tables need (``table_io.LATEX_PACKAGES``) around ``body``: (exit status, log)."""
    (folder / "doc.tex").write_text("\\documentclass{article}\n\\usepackage{" + ",".join(tio.LATEX_PACKAGES)
                                    + "}\n\\begin{document}\n" + body + "\n\\end{document}\n")
    r = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "doc.tex"], cwd=folder,
                       capture_output=True, text=True, timeout=120, check=False)
    return r.returncode, (folder / "doc.log").read_text(errors="replace")


# --------------------------------------------------------------------------------------------
# design


@pytest.fixture(scope="session")
def full_sweep():
    """gb.sweep over the 1 deg grid 0..359 deg (physical convention, default options), once per session."""
    import gyroblock as gb

    return shared_result("full_sweep", lambda: gb.sweep(np.arange(0.0, 360.0, 1.0), progress=False))


def assert_figure_file(path):
    """A saved PNG is a drawn figure: it decodes to an image of at least 200 x 200 pixels of which
    at least 1 % are not the background (a property of the file, never its size in bytes)."""
    import matplotlib.image as mpimg

    img = mpimg.imread(str(path))
    assert img.ndim == 3 and img.shape[0] >= 200 and img.shape[1] >= 200, (path, img.shape)
    rgb = img[..., :3]
    background = np.median(rgb.reshape(-1, 3), axis=0)
    drawn = np.abs(rgb - background).max(axis=-1) > 0.05
    assert drawn.mean() > 0.01, (path, drawn.mean())


def assert_table_file(path):
    """A written table file holds a table: the CSV and JSON read back with rows, the LaTeX has a
    tabular, the Markdown a header rule."""
    path = Path(path)
    if path.suffix == ".csv":
        assert len(pd.read_csv(path)) > 0, path
    elif path.suffix == ".json":
        assert len(tio.read_json_table(path)) > 0, path
    elif path.suffix == ".tex":
        assert "\\begin{tabular" in path.read_text() or "\\begin{longtable" in path.read_text(), path
    else:
        assert "| ---" in path.read_text() or "|---" in path.read_text(), path


@pytest.fixture
def fresh_search():
    """The design search's remembered lattice designs forgotten before and after the test (for tests
    that make the search's sources fail: what they compute must not be remembered for others)."""
    from gyroblock.direct_design import search

    search.clear_memo()
    yield
    search.clear_memo()


@pytest.fixture(scope="session")
def joint_design():
    """gb.design(free="theta21+theta3"): the joint optimum over theta21 and gyro 3, once."""
    import gyroblock as gb

    return gb.design(free="theta21+theta3", progress=False)


# --------------------------------------------------------------------------------------------
# estimation


@pytest.fixture(scope="session")
def j_optimal_40():
    """gb.design(40.0): the J-optimal gyro 3 at theta21 = 40 deg (the estimation tests' block)."""
    import gyroblock as gb

    return gb.design(40.0)


@pytest.fixture(scope="session")
def reference_budget():
    """gb.ErrorBudget.reference(): 1 arcmin, 3e-4, noise 1e-6 rad / 1e-6, 2 kHz."""
    import gyroblock as gb

    return gb.ErrorBudget.reference()


@pytest.fixture(scope="session")
def estimator_table(j_optimal_40, reference_budget):
    """A small compare_estimators table under the reference budget (3 runs, one tuning per family)."""
    import gyroblock as gb

    return gb.compare_estimators(40.0, j_optimal_40.theta3_deg, reference_budget,
                                 tunings={"compensated+filter": [50.0], "kalman": [1e-6], "kalman-regulated": [1e-7]},
                                 runs=3, seed=1)
