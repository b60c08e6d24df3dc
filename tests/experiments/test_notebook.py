"""notebooks/analysis.ipynb runs headless on the report of a tiny sweep."""

from __future__ import annotations

import os
from pathlib import Path

import nbformat
from nbclient import NotebookClient

from tests.experiments.test_sweeps import tiny_sweep

NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "analysis.ipynb"


def test_notebook_executes_on_a_sweep_report(tmp_path_factory, monkeypatch):
    sweep = tiny_sweep(tmp_path_factory.getbasetemp())
    nb = nbformat.read(NOTEBOOK, as_version=4)
    assert "parameters" in nb.cells[1].metadata.get("tags", [])
    monkeypatch.setenv("LABYRINTH_RESULTS", str(sweep / "results.csv"))
    NotebookClient(nb, timeout=120, kernel_name="python3",
                   resources={"metadata": {"path": str(NOTEBOOK.parent)}}).execute()
    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "\n".join(str(o.get("text", "")) + str(o.get("data", {}).get("text/plain", ""))
                     for o in outputs)
    assert f"{sweep / 'results.csv'}: 4 runs (2 finished)" in text
    assert "/nonexistent.txt" in text  # the failed runs are shown
    assert "convex" in text and "astar" in text
    pictures = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(pictures) >= 3
    assert os.environ["LABYRINTH_RESULTS"].endswith("results.csv")
