"""The package's layout rules, enforced by walking its modules and their syntax trees.

* ``import gyroblock.X`` gives the module X for every module, at every package level: no public
  function or object shadows a module of the same name.
* No private name (``_x``) of one module is used by another: what another module needs is
  public there.
* Imports inside functions only where they keep an optional or heavy dependency lazy, marked
  with a comment containing "lazy"; never of a gyroblock module (layers are ordered, so no
  import needs to be deferred to dodge a cycle).
* No module imports a layer above its own (the data flow of the README's Architecture section), and
  the design and the simulation, siblings in one layer, do not import each other.
* No module over 600 lines, no function over 100 (docstring included), but those listed as
  still to be split (:data:`OVERSIZED_MODULES`, :data:`OVERSIZED_FUNCTIONS`).
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
from pathlib import Path

import pytest

import gyroblock

ROOT = Path(gyroblock.__file__).parent


def _modules() -> list[str]:
    names = ["gyroblock"]
    for info in pkgutil.walk_packages([str(ROOT)], prefix="gyroblock."):
        names.append(info.name)
    return sorted(names)


MODULES = _modules()


def _path(name: str) -> Path:
    rel = Path(*name.split(".")[1:])
    pkg = ROOT / rel / "__init__.py"
    return pkg if pkg.is_file() else (ROOT / rel).with_suffix(".py")


def _resolve(module: str, level: int, target: str | None) -> str:
    """Absolute name of ``from <level dots><target> import ...`` inside ``module``."""
    if level == 0:
        return target or ""
    is_pkg = _path(module).name == "__init__.py"
    parts = module.split(".")
    base = parts if is_pkg else parts[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([target] if target else []))


def _every(check, names):
    """``check(name)`` for every module name: one test per rule, failing with every module that breaks it
    (one test a module made 1100 tests, whose collection and reporting cost more than the checks)."""
    bad = []
    for name in names:
        try:
            check(name)
        except AssertionError as exc:
            bad.append(f"{name}: {exc}")
    assert not bad, "\n".join(bad)


def test_the_walk_sees_the_whole_package():
    assert len(MODULES) > 30 and "gyroblock.direct_design.designer" in MODULES


def test_import_gives_the_module():
    _every(_import_gives_the_module, MODULES)


def _import_gives_the_module(name):
    mod = importlib.import_module(name)
    assert mod.__name__ == name
    parent, _, child = name.rpartition(".")
    if parent:
        assert getattr(importlib.import_module(parent), child) is mod, f"{parent}.{child} is shadowed"


def _gyroblock_module_aliases(tree: ast.Module, module: str) -> dict[str, str]:
    """Names bound to gyroblock modules at module level: alias -> module name."""
    out = {}
    for node in tree.body:
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("gyroblock"):
                    out[a.asname or a.name.split(".")[0]] = a.name
        elif isinstance(node, ast.ImportFrom):
            src = _resolve(module, node.level, node.module)
            if src.startswith("gyroblock"):
                for a in node.names:
                    full = f"{src}.{a.name}"
                    if full in MODULES:
                        out[a.asname or a.name] = full
    return out


def test_no_private_name_crosses_a_module_boundary():
    _every(_no_private_name_crosses_a_module_boundary, MODULES)


def _no_private_name_crosses_a_module_boundary(name):
    tree = ast.parse(_path(name).read_text())
    aliases = _gyroblock_module_aliases(tree, name)
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            src = _resolve(name, node.level, node.module)
            if src.startswith("gyroblock") and src != name:
                bad += [f"from {src} import {a.name}" for a in node.names
                        if a.name.startswith("_") and a.name != "__version__"]
            if src.startswith("gyroblock") and any(p.startswith("_") and not p.startswith("__")
                                                    for p in src.split(".")):
                bad.append(f"from {src} import ...")
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases:
            if node.attr.startswith("_") and not node.attr.startswith("__"):
                bad.append(f"{aliases[node.value.id]}.{node.attr}")
    assert not bad, f"{name} uses private names of other modules: {bad}"


def test_function_level_imports_are_lazy_and_say_so():
    _every(_function_level_imports_are_lazy_and_say_so, MODULES)


def _function_level_imports_are_lazy_and_say_so(name):
    source = _path(name).read_text()
    lines = source.splitlines()
    tree = ast.parse(source)
    bad = []
    for fn in ast.walk(tree):
        if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for node in ast.walk(fn):
            if not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            targets = ([a.name for a in node.names] if isinstance(node, ast.Import)
                       else [_resolve(name, node.level, node.module)])
            if any(t.startswith("gyroblock") for t in targets):
                bad.append(f"line {node.lineno}: function-level import of {targets} (a gyroblock module)")
            elif "lazy" not in lines[node.lineno - 1]:
                bad.append(f"line {node.lineno}: function-level import of {targets} without a 'lazy' comment")
    assert not bad, f"{name}: {bad}"


#: the layers of the data flow, lowest first; a module may import only from its own layer or below
LAYERS = [
    {"errors", "validation", "version", "interrupts", "solver_options", "casadi_io", "codegen", "execution", "layout",
     "paper_data"},
    {"orientation", "params", "block", "matrix_equations", "error_budget"},
    {"model", "conventions", "step_response", "symmetry", "mounting"},
    {"estimation"},
    {"redundancy"},
    {"paper_method", "direct_design", "simulation"},
    {"experiments"},
    {"robustness"},
    {"reports"},
    {"onboard"},
    {"notebooks", "notebook_engine", "cli", "bench", "__main__"},
]


def _layer(module: str) -> int:
    top = module.split(".")[1] if "." in module else ""
    for k, layer in enumerate(LAYERS):
        if top in layer:
            return k
    raise AssertionError(f"{module} is in no layer: add it to LAYERS (and to the README's Architecture)")


def test_no_module_imports_a_layer_above_its_own():
    _every(_no_module_imports_a_layer_above_its_own, [m for m in MODULES if m != "gyroblock"])


def _no_module_imports_a_layer_above_its_own(name):
    tree = ast.parse(_path(name).read_text())
    mine = _layer(name)
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            src = _resolve(name, node.level, node.module)
            if src.startswith("gyroblock.") and _layer(src) > mine:
                bad.append(src)
        elif isinstance(node, ast.Import):
            bad += [a.name for a in node.names if a.name.startswith("gyroblock.") and _layer(a.name) > mine]
    assert not bad, f"{name} (layer {mine}) imports from higher layers: {bad}"


#: Siblings in one layer that must not import each other: the design and the simulation (what needs
#: both, e.g. a step on a designed block, is in ``experiments``, above them)
SIBLINGS = [({"paper_method", "direct_design"}, {"simulation"})]


def _imported_gyroblock_modules(name: str) -> set[str]:
    tree = ast.parse(_path(name).read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            out.add(_resolve(name, node.level, node.module))
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {m for m in out if m.startswith("gyroblock.")}


def test_siblings_do_not_import_each_other():
    _every(_siblings_do_not_import_each_other, [m for m in MODULES if m != "gyroblock"])


def _siblings_do_not_import_each_other(name):
    top = name.split(".")[1]
    bad = []
    for a, b in SIBLINGS:
        for mine, theirs in ((a, b), (b, a)):
            if top in mine:
                bad += [m for m in _imported_gyroblock_modules(name) if m.split(".")[1] in theirs]
    assert not bad, f"{name} imports its siblings {bad}"


def test_a_private_reach_in_is_detected(tmp_path, monkeypatch):
    """The checks above can fail: a module reaching into another's private name is caught."""
    src = "from .model import _secret\nimport gyroblock.model as m\nx = m._other\n"
    tree = ast.parse(src)
    found = [a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names if a.name.startswith("_")]
    aliases = _gyroblock_module_aliases(tree, "gyroblock.simulation.simulator")
    attrs = [n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
             and n.value.id in aliases and n.attr.startswith("_")]
    assert found == ["_secret"] and attrs == ["_other"]


#: the most lines of a module and of a function (its docstring included)
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 100

#: modules and functions over the limits that are still to be split (owned by other work in
#: progress); nothing may join these lists, and an entry goes once its module or function is split
OVERSIZED_MODULES: set[str] = set()
OVERSIZED_FUNCTIONS: set[str] = set()


def _long_functions(tree: ast.Module, limit: int) -> list[tuple[str, int]]:
    """(name, lines) of every function, nested ones included, longer than ``limit`` lines."""
    return [(fn.name, fn.end_lineno - fn.lineno + 1) for fn in ast.walk(tree)
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)) and fn.end_lineno - fn.lineno + 1 > limit]


def test_no_module_is_over_the_line_limit():
    _every(_no_module_is_over_the_line_limit, MODULES)


def _no_module_is_over_the_line_limit(name):
    if name in OVERSIZED_MODULES:
        pytest.skip("still to be split")
    n = len(_path(name).read_text().splitlines())
    assert n <= MAX_MODULE_LINES, f"{name} has {n} lines; split it along its concepts (at most {MAX_MODULE_LINES})"


def test_no_function_is_over_the_line_limit():
    _every(_no_function_is_over_the_line_limit, MODULES)


def _no_function_is_over_the_line_limit(name):
    long = [(f, n) for f, n in _long_functions(ast.parse(_path(name).read_text()), MAX_FUNCTION_LINES)
            if f"{name}.{f}" not in OVERSIZED_FUNCTIONS]
    assert not long, f"{name}: functions over {MAX_FUNCTION_LINES} lines (docstring included): {long}"


def test_the_size_checks_can_fail():
    """A function of 101 lines is caught, one of 100 is not."""
    def source(n_lines: int) -> str:
        return "def f():\n" + '    """doc"""\n' + "    x = 1\n" * (n_lines - 2)

    assert _long_functions(ast.parse(source(101)), MAX_FUNCTION_LINES) == [("f", 101)]
    assert _long_functions(ast.parse(source(100)), MAX_FUNCTION_LINES) == []


#: the one module that spells the estimators' names (the registry); everything else reads it
REGISTRY_MODULE = "gyroblock.estimation.estimators"
#: string constants that equal an estimator's name but mean something else, with the reason
NOT_AN_ESTIMATOR = {
    (m, "classic"): "the key of the gyros' classic-reading error metrics"
    for m in ("gyroblock.simulation.simulator", "gyroblock.simulation.gyros", "gyroblock.simulation.measurement")
}


def _docstring_nodes(tree: ast.AST) -> set[int]:
    out = set()
    for n in ast.walk(tree):
        if isinstance(n, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and n.body:
            first = n.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
                out.add(id(first.value))
    return out


def test_no_module_but_the_registry_spells_an_estimator_name():
    _every(_no_module_but_the_registry_spells_an_estimator_name, [m for m in MODULES if m != REGISTRY_MODULE])


def _no_module_but_the_registry_spells_an_estimator_name(name):
    """An estimator is chosen by its class or by the registry's name of it, never by a string spelled
    again elsewhere (CLI choices, tables and notebooks read ``gyroblock.estimation.ESTIMATORS``)."""
    from gyroblock.estimation import ESTIMATOR_NAMES

    tree = ast.parse(_path(name).read_text())
    docs = _docstring_nodes(tree)
    bad = sorted({n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
                  and n.value in ESTIMATOR_NAMES and id(n) not in docs and (name, n.value) not in NOT_AN_ESTIMATOR})
    assert not bad, f"{name} spells estimator names {bad}: use the classes of {REGISTRY_MODULE} or its ESTIMATORS"


def test_the_name_check_can_fail():
    tree = ast.parse('"""kalman in a docstring is prose"""\nx = {"kalman": 1}\n')
    docs = _docstring_nodes(tree)
    assert [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
            and id(n) not in docs] == ["kalman"]


#: the parts of the package held to the size rules (the others join as they are split)
SIZED = ("gyroblock.estimation", "gyroblock.robustness", "gyroblock.execution", "gyroblock.error_budget",
         "gyroblock.direct_design.noise_criterion", "gyroblock.reports.estimation_figures")
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 100


def test_modules_and_functions_are_short():
    _every(_modules_and_functions_are_short, [m for m in MODULES if m.startswith(SIZED)])


def _modules_and_functions_are_short(name):
    """No module over 600 lines, no function over 100 (its docstring included)."""
    source = _path(name).read_text()
    assert len(source.splitlines()) <= MAX_MODULE_LINES, f"{name}: {len(source.splitlines())} lines"
    long = [(f.name, f.end_lineno - f.lineno + 1) for f in ast.walk(ast.parse(source))
            if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef)) and f.end_lineno - f.lineno + 1 > MAX_FUNCTION_LINES]
    assert not long, f"{name}: functions over {MAX_FUNCTION_LINES} lines: {long}"


#: modules `import gyroblock` must not load: each costs 0.2-0.7 s in every process that imports the
#: package (the notebook kernels, pool workers and CLI runs), and only some functions need them
HEAVY_AT_IMPORT = ("scipy.stats", "scipy.optimize", "scipy.integrate", "matplotlib", "papermill", "nbformat",
                   "ipywidgets", "dask")


def test_importing_the_package_leaves_the_heavy_modules_unloaded():
    # before: scipy.stats, imported at the top of redundancy/parity.py for one chi-square quantile,
    # made `import gyroblock` 1.4 s instead of 0.6 s
    import subprocess
    import sys

    code = "import sys, gyroblock; print(' '.join(m for m in sys.argv[1:] if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code, *HEAVY_AT_IMPORT], capture_output=True, text=True, check=True)
    assert out.stdout.split() == [], out.stdout
