"""The notebooks run: every notebooks/*.ipynb executes without a cell error.

- Each notebook runs top to bottom in a fresh ``python3`` kernel (this interpreter's ipykernel), with
  the repository root as working directory and ``MPLBACKEND=Agg``; the notebooks' own ``assert``
  cells check the claims they make, so a library regression fails here.
- Every cell that draws a figure shows it: its executed outputs contain a PNG image (the notebooks select
  ``%matplotlib inline``, and a figure built without pyplot is the cell's value), even under ``MPLBACKEND=Agg``.
- Notebooks are stored without outputs (keeps the repository small and diffs readable).

Needs the ``test`` extras (nbformat, nbclient, ipykernel).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import nbclient
import nbformat
import pytest

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
KERNEL = "python3"
CELL_TIMEOUT = 300  # [s] per cell
#: A code cell that draws a figure: a pyplot figure, or a synth picture returned as the cell's value.
FIGURE_CELL = re.compile(r"plt\.(subplots|figure)\(|^plot_\w+\(", re.M)

# Harmless deprecation warnings that jupyter's own packages may emit while starting a kernel.
JUPYTER_WARNINGS = [
    "ignore:Jupyter is migrating its paths:DeprecationWarning",
    "ignore::DeprecationWarning:jupyter_client.*",
    "ignore::DeprecationWarning:jupyter_core.*",
    "ignore::DeprecationWarning:nbclient.*",
    "ignore::DeprecationWarning:zmq.*",
    "ignore::DeprecationWarning:traitlets.*",
    "ignore::DeprecationWarning:tornado.*",
    "ignore:There is no current event loop:DeprecationWarning",
]
pytestmark = [pytest.mark.filterwarnings(f) for f in JUPYTER_WARNINGS]


@pytest.fixture
def kernel_env(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> str:
    """Environment for the kernel; makes sure a ``python3`` kernelspec for this interpreter exists."""
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("JUPYTER_PLATFORM_DIRS", "1")
    monkeypatch.setenv("PYDEVD_DISABLE_FILE_VALIDATION", "1")
    from jupyter_client.kernelspec import KernelSpecManager

    if KERNEL not in KernelSpecManager().find_kernel_specs():
        # A fresh venv normally has ipykernel's own spec (share/jupyter/kernels/python3); if not,
        # install one for this interpreter into a private prefix and point Jupyter at it.
        prefix = tmp_path / "jupyter"
        subprocess.run([sys.executable, "-m", "ipykernel", "install", "--prefix", str(prefix), "--name", KERNEL],
                       check=True, capture_output=True)
        monkeypatch.setenv("JUPYTER_PATH", str(prefix / "share" / "jupyter") + os.pathsep
                           + os.environ.get("JUPYTER_PATH", ""))
        assert KERNEL in KernelSpecManager().find_kernel_specs()
    return KERNEL


def test_there_are_notebooks() -> None:
    assert NOTEBOOKS, "no notebooks/*.ipynb found"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_stored_without_outputs(path: Path) -> None:
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    dirty = [i for i, c in enumerate(nb.cells)
             if c.cell_type == "code" and (c.get("outputs") or c.get("execution_count") is not None)]
    assert not dirty, f"{path.name}: cells {dirty} have stored outputs; clear them before committing"


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_executes_and_displays_its_figures(path: Path, kernel_env: str) -> None:
    """The notebook runs without a cell error and every cell that draws a figure has it among its outputs."""
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name=kernel_env, allow_errors=False,
                                     resources={"metadata": {"path": str(ROOT)}})
    start = time.perf_counter()
    client.execute()  # raises CellExecutionError (with the cell and traceback) on the first failing cell
    print(f"{path.name}: {time.perf_counter() - start:.1f} s")
    drawing = [i for i, c in enumerate(nb.cells) if c.cell_type == "code" and FIGURE_CELL.search(c.source)]
    assert drawing, f"{path.name}: no cell draws a figure"
    blind = [i for i in drawing
             if not any("image/png" in o.get("data", {}) for o in nb.cells[i].outputs)]
    assert not blind, f"{path.name}: cells {blind} draw a figure that is not displayed (no image/png output)"
