"""Tests of gyroblock.codegen: compiled CasADi code computes what the symbolic Function does; the
cache verifies every library against its manifest before loading it and says why it falls back."""

import json
import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from gyroblock import codegen
from gyroblock.codegen import compile_function, compiled_library, library_matches_manifest
from gyroblock.simulation import integrators, profiles

HAVE_CC = shutil.which(os.environ.get("CC", "gcc")) is not None or shutil.which("cc") is not None
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler")


def _function(name="gb_test_sq", k=2.0):
    x = ca.SX.sym("x", 3)
    return ca.Function(name, [x], [k * x**2 + ca.sin(x)])


@pytest.fixture
def fresh(monkeypatch, tmp_path):
    """A private cache folder and a process that has verified nothing and said nothing yet."""
    monkeypatch.setenv("GYROBLOCK_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("GYROBLOCK_COMPILE", raising=False)
    monkeypatch.setattr(codegen, "_SAID", set())
    monkeypatch.setattr(codegen, "_VERIFIED", {})
    return tmp_path / "cache"


@needs_cc
def test_compiled_signal_map_equals_the_symbolic_one(fresh):
    prof = profiles.as_profile(0.10472)
    f = integrators.block_dae((0, 0, 0), prof.structure)["signals"].map("signals_map50", "serial", 50, [2], [])
    c = compile_function(f)
    assert c is not None
    rng = np.random.default_rng(3)
    args = (rng.normal(scale=0.05, size=(f.size1_in(0), 50)), np.linspace(0, 1, 50)[None, :],
            rng.uniform(0.5, 1.5, size=(f.size1_in(2), 1)))
    for a, b in zip(f(*args), c(*args)):
        # the same operations in C: equal up to the compiler's reassociation (none at -O2)
        np.testing.assert_allclose(b.full(), a.full(), rtol=1e-14, atol=1e-14)
    lib = list(fresh.glob("signals_map50_*.so"))
    assert len(lib) == 1
    mtime = lib[0].stat().st_mtime_ns
    assert compile_function(f) is not None and lib[0].stat().st_mtime_ns == mtime  # cached, not rebuilt


def test_compile_can_be_turned_off(monkeypatch, capfd):
    monkeypatch.setenv("GYROBLOCK_COMPILE", "0")
    assert compile_function(_function()) is None
    assert capfd.readouterr().err == ""  # asked for: nothing to say


@needs_cc
def test_every_library_has_a_manifest_of_its_bytes(fresh):
    lib = compiled_library(lambda fn: _function().generate(fn, {"with_header": False}), "gb_test_sq")
    man = json.loads(lib.with_suffix(".json").read_text())
    assert man["size"] == lib.stat().st_size and man["library"] == lib.name
    import hashlib

    assert man["sha256"] == hashlib.sha256(lib.read_bytes()).hexdigest()
    assert library_matches_manifest(lib) is True
    # the compile is reproducible: a rebuild writes the same bytes (concurrent builders agree)
    before = lib.read_bytes()
    lib.with_suffix(".json").unlink()
    codegen._VERIFIED.clear()
    assert compiled_library(lambda fn: _function().generate(fn, {"with_header": False}), "gb_test_sq") == lib
    assert lib.read_bytes() == before


@needs_cc
@pytest.mark.parametrize("damage", ["truncate", "flip", "manifest"])
def test_a_damaged_library_is_rebuilt_and_said_once(fresh, capfd, damage):
    f = _function()
    assert compile_function(f) is not None
    lib = next(fresh.glob("gb_test_sq_*.so"))
    data = lib.read_bytes()
    if damage == "truncate":  # the reproduction: a truncated library killed the process (SIGBUS)
        tmp = lib.with_suffix(".t")
        tmp.write_bytes(data[:1000])
        tmp.replace(lib)
    elif damage == "flip":  # same size, one byte changed
        b = bytearray(data)
        b[len(b) // 2] ^= 0xFF
        tmp = lib.with_suffix(".t")
        tmp.write_bytes(bytes(b))
        tmp.replace(lib)
    else:  # a garbled manifest
        lib.with_suffix(".json").write_text("{not json")
    codegen._VERIFIED.clear()  # as a new process would
    capfd.readouterr()
    assert library_matches_manifest(lib) is False
    c = compile_function(f)
    assert c is not None and lib.read_bytes() == data  # rebuilt, the same bytes
    np.testing.assert_allclose(c(np.array([0.1, 0.2, 0.3])).full(), f(np.array([0.1, 0.2, 0.3])).full(), rtol=1e-15)
    compile_function(f)
    err = capfd.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("gyroblock: warning: compile cache:") and "rebuilding" in err[0]


@needs_cc
def test_a_process_survives_a_truncated_cached_library(fresh):
    # the reproduction in a fresh process (a failure is a SIGBUS there, not here): the
    # library is built here, truncated, then loaded by the subprocess
    x = ca.SX.sym("x", 3)
    assert compile_function(ca.Function("gb_test_cli", [x], [x**3])) is not None
    lib = next(fresh.glob("gb_test_cli_*.so"))
    lib.write_bytes(lib.read_bytes()[:1000])
    # gyroblock.codegen alone (stdlib and casadi), without the package's __init__
    code = ("import sys, types; pkg = types.ModuleType('gyroblock'); pkg.__path__ = [sys.argv[1]]; "
            "sys.modules['gyroblock'] = pkg; "
            "import casadi as ca, numpy as np; from gyroblock.codegen import compile_function; "
            "x = ca.SX.sym('x', 3); c = compile_function(ca.Function('gb_test_cli', [x], [x**3])); "
            "print(float(c(np.ones(3))[0]))")
    pkg = os.path.dirname(codegen.__file__)
    p = subprocess.run([sys.executable, "-c", code, pkg], env=dict(os.environ), capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "1.0"
    assert p.stderr.count("gyroblock: warning: compile cache:") == 1 and "does not match its manifest" in p.stderr


def test_a_cache_path_that_is_a_file_falls_back_and_says_so(monkeypatch, tmp_path, capfd):
    f = tmp_path / "a_file"
    f.write_text("x")
    monkeypatch.setenv("GYROBLOCK_CACHE", str(f))
    monkeypatch.delenv("GYROBLOCK_COMPILE", raising=False)
    monkeypatch.setattr(codegen, "_SAID", set())
    if not HAVE_CC:
        pytest.skip("no C compiler: the no-compiler message comes first")
    assert compile_function(_function()) is None
    assert compile_function(_function("gb_test_other")) is None
    err = capfd.readouterr().err.splitlines()
    assert len(err) == 1 and "is a file, not a folder" in err[0] and str(f) in err[0]
    assert f.read_text() == "x"


def _read_only_folder(tmp_path):
    """A folder this process cannot write into: a chmod 555 one, or (as root, who ignores the
    permission bits) a read-only kernel folder."""
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    for folder in (ro, Path("/sys/kernel"), Path("/proc/sys")):
        try:
            (folder / ".gb_probe").open("w").close()
        except OSError:
            return folder if folder.is_dir() else None
        else:
            (folder / ".gb_probe").unlink()
    return None


@needs_cc
def test_a_read_only_cache_falls_back_and_says_so(monkeypatch, tmp_path, capfd):
    ro = _read_only_folder(tmp_path)
    if ro is None:
        pytest.skip("no read-only folder available")
    monkeypatch.setenv("GYROBLOCK_CACHE", str(ro))
    monkeypatch.delenv("GYROBLOCK_COMPILE", raising=False)
    monkeypatch.setattr(codegen, "_SAID", set())
    assert compile_function(_function("gb_test_ro")) is None
    assert compile_function(_function("gb_test_ro2")) is None
    err = capfd.readouterr().err.splitlines()
    assert len(err) == 1 and "cannot build" in err[0] and "symbolic function is used" in err[0]


def test_no_compiler_falls_back_and_says_so(fresh, monkeypatch, capfd):
    monkeypatch.setattr(codegen.shutil, "which", lambda *_: None)
    assert compile_function(_function()) is None and compile_function(_function("b")) is None
    err = capfd.readouterr().err.splitlines()
    assert len(err) == 1 and "no C compiler" in err[0]


@needs_cc
def test_concurrent_builders_agree(fresh):
    # four threads build the same library at once (flock serializes them, per open file): one
    # library, one manifest that matches it, everyone gets it
    out = []

    def build():
        out.append(compiled_library(lambda fn: _function("gb_test_conc").generate(fn, {"with_header": False}),
                                    "gb_test_conc"))

    threads = [threading.Thread(target=build) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(set(out)) == 1 and out[0] is not None
    codegen._VERIFIED.clear()
    assert library_matches_manifest(out[0]) is True
    assert sorted(p.suffix for p in fresh.iterdir()) == [".json", ".lock", ".so"]  # no temporaries left


@needs_cc
def test_code_is_generated_outside_the_working_folder(fresh, monkeypatch, tmp_path):
    """CasADi writes generated code into the working folder: it must not be the user's folder."""
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    seen = []

    def generate(fn):
        seen.append(os.getcwd())
        return _function("gb_test_cwd").generate(fn, {"with_header": False})

    assert compiled_library(generate, "gb_test_cwd") is not None
    assert seen and Path(seen[0]) != work  # generated elsewhere ...
    assert os.getcwd() == str(work) and list(work.iterdir()) == []  # ... and the folder untouched
    assert not Path(seen[0]).exists()  # the private folder is removed
