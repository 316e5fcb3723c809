"""The compile cache: CasADi-generated C code compiled once per machine and loaded by every process.

CasADi generates C for a Function or for the functions of an NLP; the code is compiled with the
machine's C compiler into a cache folder (``GYROBLOCK_CACHE``, default ``~/.cache/gyroblock``),
keyed by a hash of the code, the CasADi version and the compiler flags, and loaded by every later
process. Nothing is hand-written: the code is CasADi's own rendering of the symbolic model.

Integrity. Loading a damaged shared library can kill the process (a truncated one raises SIGBUS
inside the dynamic loader, before Python can catch anything), so a library is never loaded
unverified: each ``<name>_<key>.so`` has a manifest ``<name>_<key>.json`` with its size and
SHA-256, written when it was built. Before loading, the file is checked against it; a library
that does not match is rebuilt (and the rebuild reported once on stderr). Builds run under an
exclusive lock of ``<name>_<key>.lock`` and replace the library and then its manifest
atomically (``os.replace``), so concurrent processes never see half a library and a reader that
meets a pair being replaced re-checks it under the lock instead of rebuilding; the compile itself
is reproducible (same source file name, same flags), so two builders write the same bytes.

Fallback. ``GYROBLOCK_COMPILE=0`` turns compiling off (silently: it was asked for). Otherwise,
when no C compiler is found, the cache folder cannot be created or written (``GYROBLOCK_CACHE``
is a file, or read-only with the library missing), the compiler fails or the library does not
load, the callers keep the symbolic (virtual-machine) Functions, which compute the same numbers
more slowly, and the reason is printed once per process on stderr
(``gyroblock: warning: compile cache ...``).
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import casadi as ca

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: builds are not locked (os.replace keeps them atomic)
    fcntl = None

__all__ = [
    "MANIFEST_SUFFIX",
    "STALE_AFTER_S",
    "cache_dir",
    "compile_function",
    "compile_nlp",
    "compiled_library",
    "library_matches_manifest",
    "write_manifest",
]

_COUNTER = itertools.count()
_FLAGS = ("-O2", "-shared", "-fPIC")
#: the manifest of ``<name>_<key>.so`` is ``<name>_<key>.json``
MANIFEST_SUFFIX = ".json"
#: what this process has already said on stderr (each reason once)
_SAID: set[str] = set()
#: libraries verified in this process: path -> (size, mtime_ns) when verified
_VERIFIED: dict[Path, tuple[int, int]] = {}


def cache_dir() -> Path:
    """The folder of compiled libraries (``GYROBLOCK_CACHE``, else ``$XDG_CACHE_HOME/gyroblock``)."""
    root = os.environ.get("GYROBLOCK_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "gyroblock")
    return Path(root)


def _warn_once(key: str, message: str) -> None:
    if key in _SAID:
        return
    _SAID.add(key)
    try:
        print(f"gyroblock: warning: compile cache: {message}", file=sys.stderr, flush=True)
    except (OSError, ValueError):  # stderr closed: nothing more to do
        pass


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _manifest_path(lib: Path) -> Path:
    return lib.with_suffix(MANIFEST_SUFFIX)


def write_manifest(lib: Path, target: Path | None = None) -> Path:
    """Write the manifest (size, SHA-256) of the library file ``lib``, atomically.

    Parameters
    ----------
    lib : Path
        The library file to describe (possibly still at its temporary name).
    target : Path, optional
        The library's final path (default ``lib``); the manifest goes next to it.

    Returns
    -------
    Path
        The manifest.
    """
    final = lib if target is None else target
    man = _manifest_path(final)
    record = {"library": final.name, "size": lib.stat().st_size, "sha256": _sha256(lib),
              "casadi": ca.__version__, "flags": list(_FLAGS)}
    fd, tmp = tempfile.mkstemp(dir=man.parent, prefix=f".{man.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(record, f)
        os.replace(tmp, man)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return man


def library_matches_manifest(lib: Path) -> bool | None:
    """Whether ``lib`` has the size and SHA-256 its manifest records.

    Returns
    -------
    True, False or None
        None when there is no library or no (readable) manifest; False when they differ.
    """
    man = _manifest_path(lib)
    try:
        st = lib.stat()
        record = json.loads(man.read_text())
        size, digest = int(record["size"]), str(record["sha256"])
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError, TypeError):
        return False if lib.exists() else None
    if _VERIFIED.get(lib) == (st.st_size, st.st_mtime_ns):
        return True
    if st.st_size != size:
        return False
    try:
        ok = _sha256(lib) == digest
    except OSError:
        return False
    if ok:
        _VERIFIED[lib] = (st.st_size, st.st_mtime_ns)
    return ok


@contextlib.contextmanager
def _build_lock(lock: Path) -> Iterator[None]:
    """An exclusive lock of ``lock`` (POSIX flock; no lock where unavailable)."""
    if fcntl is None:  # pragma: no cover - Windows
        yield
        return
    with open(lock, "a+") as f:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)


#: serializes the working-folder change of :func:`_generated_code` between threads
_CWD_LOCK = threading.Lock()


def _generated_code(generate: Callable[[str], object], name: str) -> str:
    """The C code ``generate(filename)`` writes, with the canonical symbol prefix ``name``.

    CasADi writes the file into the working folder and refuses a path in the name (the name is
    also the C symbol prefix), so the working folder is changed, for the call only and under a
    lock, to a private temporary folder: nothing is written into the user's folder (a read-only
    one does not matter, and a process killed mid-call leaves nothing there).
    """
    tmp_name = f"gbtmp_{os.getpid()}_{next(_COUNTER)}"
    with _CWD_LOCK, tempfile.TemporaryDirectory(prefix="gyroblock_codegen_") as tmp:
        home = os.getcwd()
        os.chdir(tmp)
        try:
            generate(f"{tmp_name}.c")
        finally:
            os.chdir(home)
        return (Path(tmp) / f"{tmp_name}.c").read_text().replace(tmp_name, name)


#: build folders and manifest temporaries older than this (s) are left over from a killed build
STALE_AFTER_S = 3600.0


def _remove_stale(folder: Path) -> None:
    """Remove build folders and manifest temporaries a killed process left behind (best effort)."""
    now = time.time()
    for p in [*folder.glob(".build_*"), *folder.glob(f".*{MANIFEST_SUFFIX}.*.tmp")]:
        try:
            if now - p.stat().st_mtime > STALE_AFTER_S:
                shutil.rmtree(p) if p.is_dir() else p.unlink()
        except OSError:
            pass


def _build(cc: str, code: str, name: str, lib: Path) -> None:
    """Compile ``code`` into ``lib`` with its manifest (under the build lock)."""
    _remove_stale(lib.parent)
    with tempfile.TemporaryDirectory(dir=lib.parent, prefix=".build_") as tmp:
        src = Path(tmp) / f"{name}.c"
        src.write_text(code)
        out = Path(tmp) / lib.name
        # relative file names from inside the build folder: the same bytes from every build
        subprocess.run([cc, *_FLAGS, src.name, "-o", out.name], check=True, capture_output=True, timeout=600, cwd=tmp)
        os.replace(out, lib)
        write_manifest(lib)
        st = lib.stat()
        _VERIFIED[lib] = (st.st_size, st.st_mtime_ns)


def compiled_library(generate: Callable[[str], object], name: str) -> Path | None:
    """Path of the verified compiled library of the code ``generate(filename)`` writes, or None.

    CasADi writes generated code into the working folder under the file name given, which it
    also uses as the symbol prefix: the code is generated under a unique name, read, removed, and
    given the canonical prefix ``name`` back, so that it (and its hash) is the same everywhere.
    The library is returned only once it matches its manifest (see the module docstring); None
    means "use the symbolic Function" (the reason, if any, said once on stderr).
    """
    if os.environ.get("GYROBLOCK_COMPILE", "1") == "0":
        return None
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        _warn_once("cc", "no C compiler found (CC, gcc or cc): CasADi's virtual machine is used (slower, same "
                         "numbers); set GYROBLOCK_COMPILE=0 to silence this")
        return None
    folder = cache_dir()
    if folder.exists() and not folder.is_dir():
        _warn_once(f"notdir:{folder}", f"{folder} (GYROBLOCK_CACHE) is a file, not a folder: compiled code is off "
                                       "for this run (slower, same numbers)")
        return None
    try:
        code = _generated_code(generate, name)
    except (OSError, RuntimeError) as exc:
        _warn_once(f"generate:{name}", f"could not generate the C code of {name} ({_reason(exc)}): the symbolic "
                                       "function is used (slower, same numbers)")
        return None
    key = hashlib.sha256((code + ca.__version__ + " ".join(_FLAGS)).encode()).hexdigest()[:16]
    lib = folder / f"{name}_{key}.so"
    if library_matches_manifest(lib):
        return lib
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with _build_lock(folder / f"{name}_{key}.lock"):
            state = library_matches_manifest(lib)  # another process may just have built it
            if state:
                return lib
            if state is False:
                _warn_once(f"damaged:{lib}", f"{lib} does not match its manifest (size or SHA-256: damaged or "
                                             "truncated); rebuilding it")
            _build(cc, code, name, lib)
        return lib
    except (OSError, subprocess.SubprocessError) as exc:
        _warn_once(f"build:{folder}", f"cannot build {lib.name} in {folder} ({_reason(exc)}): the symbolic "
                                      "function is used (slower, same numbers)")
        return None


def _reason(exc: BaseException) -> str:
    if isinstance(exc, subprocess.CalledProcessError):
        err = (exc.stderr or b"").decode(errors="replace").strip().splitlines()
        return f"compiler exit status {exc.returncode}" + (f": {err[0][:160]}" if err else "")
    text = " ".join((str(exc) or type(exc).__name__).split())
    return text[:200]


def compile_nlp(solver: ca.Function, name: str, opts: dict) -> ca.Function | None:
    """The IPOPT solver ``solver`` with its NLP functions compiled, or None."""
    lib = compiled_library(lambda fn: solver.generate_dependencies(fn, {"with_header": False}), name)
    if lib is None:
        return None
    try:
        return ca.nlpsol(name, "ipopt", str(lib), dict(opts))
    except RuntimeError as exc:
        _warn_once(f"load:{lib}", f"cannot load {lib} ({_reason(exc)}): the symbolic NLP is used")
        return None


def compile_function(f: ca.Function, with_jacobian: bool = False) -> ca.Function | None:
    """``f`` compiled, or None.

    Without ``with_jacobian`` only evaluation is compiled (no derivatives of it may be taken).
    With it, ``f.jacobian()`` (named ``jac_<name>``) goes into the same library, where CasADi's
    ``external`` finds it: a solver that asks for the Jacobian of the loaded function (CVODES's
    Newton iteration) gets compiled code for it too.
    """
    name = f.name()

    def generate(fn: str) -> None:
        cg = ca.CodeGenerator(fn, {"with_header": False})
        cg.add(f)
        if with_jacobian:
            cg.add(f.jacobian())
        cg.generate()

    lib = compiled_library(generate, name)
    if lib is None:
        return None
    try:
        return ca.external(name, str(lib))
    except RuntimeError as exc:
        _warn_once(f"load:{lib}", f"cannot load {lib} ({_reason(exc)}): the symbolic function is used")
        return None
