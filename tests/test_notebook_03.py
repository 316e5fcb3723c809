"""notebooks/03_simulation.ipynb is committed clean with its documented parameters.

It is executed (small parameters) and its record checked in tests/test_notebook_records.py.
"""

from __future__ import annotations

from pathlib import Path

import nbformat

from gyroblock import notebooks as nbs

NB = Path(__file__).resolve().parent.parent / "notebooks" / "03_simulation.ipynb"


def test_notebook_03_is_clean():
    nb = nbformat.read(NB, as_version=4)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    tagged = [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1
    for name in ("theta21_deg", "design_source", "theta21_step_deg", "theta21_range_deg", "profile", "t_end", "rtol",
                 "atol", "t_end_checks", "tolerance_checks", "figure_formats", "figure_dpi", "show_figures", "out_dir",
                 "interactive = False"):
        assert name in tagged[0].source
    for c in nb.cells:
        if c.cell_type == "code":
            assert c.outputs == [] and c.execution_count is None
    # the small run covers the same cells with a few points: its parameters are the notebook's
    assert set(nbs.NOTEBOOKS["03_simulation"].small) <= set(nbs.notebook_parameters("03_simulation"))
