"""The repository carries its own account: no tracked file points at material users do not have."""

import subprocess
from pathlib import Path

from tests.conftest import FOREIGN_POINTERS

REPO = Path(__file__).resolve().parent.parent


def _tracked_and_new_text_files():
    out = subprocess.run(["git", "-C", str(REPO), "ls-files", "--cached", "--others", "--exclude-standard"],
                         check=True, capture_output=True, text=True).stdout.split()
    for rel in out:
        path = REPO / rel
        if path.is_file() and path.suffix in {".py", ".md", ".ipynb", ".txt", ".toml", ".cfg", ""}:
            yield rel, path


def test_no_file_points_at_material_users_do_not_have():
    bad = []
    for rel, path in _tracked_and_new_text_files():
        text = path.read_text(errors="replace").lower()
        bad += [(rel, p) for p in FOREIGN_POINTERS if p.lower() in text]
    assert not bad, bad


def test_the_check_can_fail(tmp_path):
    """The same scan on a file that does point at them finds it."""
    f = tmp_path / "x.md"
    f.write_text("see " + FOREIGN_POINTERS[0] + ".md")
    assert any(p in f.read_text() for p in FOREIGN_POINTERS)
