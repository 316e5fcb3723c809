"""notebooks/03_simulation.ipynb is committed clean with its documented parameters.

It is executed (small parameters) and its record checked in tests/test_notebooks.py.
"""

from __future__ import annotations

from pathlib import Path

import nbformat

NB = Path(__file__).resolve().parent.parent / "notebooks" / "03_simulation.ipynb"


def test_notebook_03_is_clean():
    nb = nbformat.read(NB, as_version=4)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    tagged = [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1
    for name in ("theta21_deg", "design_source", "theta21_step_deg", "profile", "t_end", "rtol", "atol", "out_dir",
                 "interactive = False"):
        assert name in tagged[0].source
    for c in nb.cells:
        if c.cell_type == "code":
            assert c.outputs == [] and c.execution_count is None
