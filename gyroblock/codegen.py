"""The compile cache: CasADi-generated C code compiled once per machine and loaded by every process.

CasADi generates C for a Function or for the functions of an NLP; the code is compiled with the
machine's C compiler into a cache folder (``GYROBLOCK_CACHE``, default ``~/.cache/gyroblock``),
keyed by a hash of the code and the CasADi version, written atomically (``os.replace``) so that
concurrent processes never see half a library, and loaded by every later process. Nothing is
hand-written: the code is CasADi's own rendering of the symbolic model.

``GYROBLOCK_COMPILE=0`` turns this off; without a compiler, or on any failure, the callers keep
the symbolic (virtual-machine) Functions, which compute the same numbers more slowly.
"""

from __future__ import annotations

import hashlib
import itertools
import os
import shutil
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path

import casadi as ca

__all__ = ["cache_dir", "compiled_library", "compile_function", "compile_nlp"]

_COUNTER = itertools.count()
_FLAGS = ("-O2", "-shared", "-fPIC")


def cache_dir() -> Path:
    """The folder of compiled libraries."""
    root = os.environ.get("GYROBLOCK_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "gyroblock")
    return Path(root)


def compiled_library(generate: Callable[[str], object], name: str) -> Path | None:
    """Path of the compiled library of the code ``generate(filename)`` writes, or None.

    CasADi writes generated code into the working folder under the file name given, which it
    also uses as the symbol prefix: the code is generated under a unique name, read, removed, and
    given the canonical prefix ``name`` back, so that it (and its hash) is the same everywhere.
    """
    if os.environ.get("GYROBLOCK_COMPILE", "1") == "0":
        return None
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        return None
    try:
        folder = cache_dir()
        folder.mkdir(parents=True, exist_ok=True)
        tmp_name = f"gbtmp_{os.getpid()}_{next(_COUNTER)}"
        try:
            generate(f"{tmp_name}.c")
            code = Path(f"{tmp_name}.c").read_text().replace(tmp_name, name)
        finally:
            Path(f"{tmp_name}.c").unlink(missing_ok=True)
        key = hashlib.sha256((code + ca.__version__ + " ".join(_FLAGS)).encode()).hexdigest()[:16]
        lib = folder / f"{name}_{key}.so"
        if not lib.exists():
            with tempfile.TemporaryDirectory(dir=folder) as tmp:
                src = Path(tmp) / f"{name}.c"
                src.write_text(code)
                out = Path(tmp) / lib.name
                subprocess.run([cc, *_FLAGS, str(src), "-o", str(out)], check=True, capture_output=True, timeout=300)
                os.replace(out, lib)
        return lib
    except (OSError, subprocess.SubprocessError, RuntimeError):
        return None


def compile_nlp(solver: ca.Function, name: str, opts: dict) -> ca.Function | None:
    """The IPOPT solver ``solver`` with its NLP functions compiled, or None."""
    lib = compiled_library(lambda fn: solver.generate_dependencies(fn, {"with_header": False}), name)
    if lib is None:
        return None
    try:
        return ca.nlpsol(name, "ipopt", str(lib), dict(opts))
    except RuntimeError:
        return None


def compile_function(f: ca.Function) -> ca.Function | None:
    """``f`` compiled (evaluation only: no derivatives of it are taken), or None."""
    name = f.name()
    lib = compiled_library(lambda fn: f.generate(fn, {"with_header": False}), name)
    if lib is None:
        return None
    try:
        return ca.external(name, str(lib))
    except RuntimeError:
        return None
