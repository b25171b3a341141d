"""The notebooks of docs/examples, executed top to bottom (nbclient, the
python3 kernel) against the granserve of conftest.py, with their one knob
GRANSERVE_EXAMPLE_SCALE at 0.02: short runs, every cell run. The copies in
the tree keep the outputs of a full-length run (SCALE 1)."""

import os
import pathlib

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "docs" / "examples"
NOTEBOOKS = sorted(EXAMPLES.glob("*.ipynb"))


def test_there_are_the_four_examples():
    names = {p.stem for p in NOTEBOOKS}
    assert {"panels4", "residence", "frequency-sweep", "phase-diagram"} <= names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_the_notebook_runs_top_to_bottom(server, path, monkeypatch):
    monkeypatch.setenv("GRANSERVE_URL", server.url)
    monkeypatch.setenv("GRANSERVE_EXAMPLE_SCALE", "0.02")
    monkeypatch.setenv("PYDEVD_DISABLE_FILE_VALIDATION", "1")
    monkeypatch.setenv("PYTHONPATH", str(EXAMPLES.parents[1] / "python"))  # the client here
    nb = nbformat.read(path, as_version=4)
    # The copy in the tree keeps the outputs of a full run: its figure.
    assert any("image/png" in o.get("data", {}) for c in nb.cells if c.cell_type == "code"
               for o in c.outputs), f"{path.name}: run it at SCALE 1 and save it"
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(EXAMPLES)}})
    client.execute()  # a cell that raises fails the test with its traceback
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
