"""The notebooks execute without error, quickly, and are stored without outputs; they use
only the public API (``mavsim`` and the names of ``mavsim.__all__``).

The notebooks run one after the other in one kernel (its start and the imports of mavsim,
pandas and matplotlib cost about 3 s each time); each starts with ``%reset -f``, which
empties the namespace, so a notebook that forgets an import or a name of its own still
fails as it would in a fresh kernel.
"""

from __future__ import annotations

import ast
import json
import shutil
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest
from conftest import REPO

import mavsim

if TYPE_CHECKING:
    from jupyter_client import AsyncKernelManager

# nbformat, nbclient and jupyter_client are imported by the tests and the fixture that use
# them: nbformat's schema grammars alone cost each xdist worker about a second at collection

NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))
KERNEL = "mavsim-test-kernel"


@pytest.fixture(scope="module")
def jupyter_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A kernelspec folder whose kernel runs this very interpreter (the venv's)."""
    root = tmp_path_factory.mktemp("jupyter")
    spec = root / "kernels" / KERNEL
    spec.mkdir(parents=True)
    argv = [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
    (spec / "kernel.json").write_text(
        json.dumps({"argv": argv, "display_name": "mavsim tests", "language": "python"})
    )
    return root


@pytest.fixture(scope="module")
def kernel(
    jupyter_path: Path, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[tuple[AsyncKernelManager, Path]]:
    """One kernel for every notebook, started in a folder outside the repository (the
    notebooks find their scenarios through the package, not through ../scenarios)."""
    from jupyter_client import AsyncKernelManager
    from nbclient.util import run_sync

    folder = tmp_path_factory.mktemp("elsewhere")
    with pytest.MonkeyPatch.context() as env:
        env.setenv("JUPYTER_PATH", str(jupyter_path))
        env.setenv("MPLBACKEND", "Agg")
        manager = AsyncKernelManager(kernel_name=KERNEL)
        run_sync(manager.start_kernel)(cwd=str(folder))
    try:
        yield manager, folder
    finally:
        run_sync(manager.shutdown_kernel)(now=True)


def test_there_are_notebooks() -> None:
    names = [p.stem for p in NOTEBOOKS]
    assert any("amplification" in n for n in names)
    assert any("energy" in n for n in names)
    assert any("radio" in n for n in names)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_outputs_are_stripped(path: Path) -> None:
    import nbformat

    book = nbformat.read(path, as_version=4)
    nbformat.validate(book)
    for cell in book.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [], f"{path.name}: a code cell has outputs"
            assert cell.execution_count is None, f"{path.name}: execution count kept"


def _mavsim_uses(source: str) -> list[str]:
    """Every mavsim name a cell's code reaches: imports and ``mavsim.X`` attributes."""
    used = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            used += [a.name for a in node.names if a.name.split(".")[0] == "mavsim"]
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "mavsim":
            used += [f"{node.module}.{a.name}" for a in node.names]
        elif (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id == "mavsim"
        ):
            used.append(f"mavsim.{node.attr}")
    return used


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_uses_only_the_public_api(path: Path) -> None:
    import nbformat

    book = nbformat.read(path, as_version=4)
    public = {"mavsim", *(f"mavsim.{name}" for name in mavsim.__all__)}
    used = [
        name
        for cell in book.cells
        if cell.cell_type == "code"
        for name in _mavsim_uses(cell.source)
    ]
    assert "mavsim.scenario_path" in used, f"{path.name}: scenarios not found through mavsim"
    internal = sorted(set(used) - public)
    assert not internal, f"{path.name} reaches past the public API: {internal}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path: Path, kernel: tuple[AsyncKernelManager, Path]) -> None:
    import nbformat
    from nbclient import NotebookClient
    from nbclient.util import run_sync

    manager, folder = kernel
    if not run_sync(manager.is_alive)():  # a notebook before this one killed it
        run_sync(manager.restart_kernel)(now=True)
    # a copy in the kernel's folder outside the repository, run from there
    copy = folder / path.name
    shutil.copy(path, copy)
    book = nbformat.read(copy, as_version=4)
    assert "../scenarios" not in "".join(c.source for c in book.cells)
    # nothing of the notebooks run before in this kernel: every name, import and module
    # alias of the user namespace goes
    book.cells.insert(0, nbformat.v4.new_code_cell("%reset -f"))
    client = NotebookClient(book, km=manager, timeout=120)
    t0 = time.perf_counter()
    client.execute()  # raises CellExecutionError on the first failing cell
    wall = time.perf_counter() - t0
    images = sum(
        1
        for cell in book.cells
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
        if "image/png" in out.get("data", {})
    )
    assert images >= 2, f"{path.name}: expected figures in the outputs"
    errors = [
        out
        for cell in book.cells
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
        if out.get("output_type") == "error"
    ]
    assert not errors
    assert wall < 60, f"{path.name} took {wall:.0f} s"


def test_make_notebooks_opens_jupyterlab_of_the_environment() -> None:
    """`make notebooks` runs the environment's own JupyterLab, which the extra installs."""
    import importlib.util
    import re
    import tomllib

    makefile = (REPO / "Makefile").read_text()
    recipe = re.search(r"^notebooks: .*\n\t(.+)$", makefile, re.M)
    assert recipe is not None, "no notebooks target"
    assert recipe.group(1).strip() == "$(BIN)/jupyter lab notebooks/"
    extra = tomllib.loads((REPO / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]["notebooks"]
    assert any(req.startswith("jupyterlab") for req in extra)
    # make install always installs the notebooks extra: a missing JupyterLab is a fault
    assert importlib.util.find_spec("jupyterlab") is not None, "make install adds jupyterlab"
    jupyter = Path(sys.executable).parent / "jupyter"
    assert jupyter.is_file()
