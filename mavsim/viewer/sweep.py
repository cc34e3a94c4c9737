"""The viewer for a run or sweep folder (``mavsim view``): pick a cell and a replication.

The flights are replayed on the discrete-event engine (the model); a folder written by
the ``fast`` engine has the same distributions but other draws per replication, which the
page says. The page embeds the flights of the chosen replications of every cell (each rebuilt from
the folder's manifest: its scenario, the cell's values and seed, so it is the replication
the sweep ran) and the folder's summary table (:func:`mavsim.batch.summarize_folder`); a
picker switches between them without any network.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

from mavsim._atomic import atomic_path
from mavsim.errors import InputError

__all__ = ["MAX_FLIGHTS", "sweep_flights", "write_sweep_html"]

#: At most this many flights in one page (each carries its map: a few hundred kB at most).
MAX_FLIGHTS = 60


def _plain(v: Any) -> Any:
    if isinstance(v, float):
        return None if not math.isfinite(v) else v
    if hasattr(v, "item"):  # numpy scalars from pandas
        return _plain(v.item())
    return v


def sweep_flights(
    folder: str | os.PathLike[str], replications: list[int]
) -> tuple[list[dict[str, Any]], list[Any]]:
    """The cells of `folder` (summary rows) and, per cell, the given replications.

    Returns
    -------
    (list of dict, list of (cell, replication, Flight))
    """
    from mavsim.batch import MANIFEST_FILE, read_manifest, summarize_folder
    from mavsim.flight import reconstruct
    from mavsim.scenario import replace_dotted, scenario_from_dict

    manifest = read_manifest(folder, kinds=("mavsim-sweep", "mavsim-run"))
    base = scenario_from_dict(manifest["scenario"], source=str(Path(folder) / MANIFEST_FILE))
    table = summarize_folder(folder)
    rows = [{k: _plain(v) for k, v in row.items()} for row in table.to_dict("records")]
    if manifest["kind"] == "mavsim-run":
        cells = [(0, base, int(manifest.get("replication_last", 0)) + 1)]
    else:
        cells = []
        for entry in manifest["cells"]:
            scn = replace_dotted(base, {**entry["values"], "run.seed": int(entry["seed"])})
            cells.append((int(entry["cell"]), scn, int(manifest["replications"])))
    if len(cells) * len(replications) > MAX_FLIGHTS:
        raise InputError(
            f"replication: {len(cells)} cells x {len(replications)} replications make more "
            f"than {MAX_FLIGHTS} flights in one page; pick fewer (or one cell)"
        )
    flights = []
    for cell, scn, n_reps in cells:
        for r in replications:
            if r >= n_reps:
                raise InputError(f"replication: {r} is not below the folder's {n_reps}")
            flights.append((cell, r, reconstruct(scn, r)))
    return rows, flights


def write_sweep_html(
    folder: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    replications: list[int],
    cell: int | None = None,
) -> Path:
    """Write the viewer page of a run or sweep folder to `out` and return its path."""
    from mavsim.batch import read_manifest
    from mavsim.viewer import _asset, _inline_json, page_with
    from mavsim.viewer.export import flight_data

    rows, flights = sweep_flights(folder, replications)
    engine = str(read_manifest(folder, kinds=("mavsim-sweep", "mavsim-run")).get("engine"))
    if cell is not None:
        flights = [f for f in flights if f[0] == cell]
        if not flights:
            raise InputError(f"cell: no cell {cell} in {folder}")
    datasets = []
    for c, _, flight in flights:
        data = flight_data(flight)
        data["meta"]["cell"] = c
        datasets.append(data)
    picks = [{"cell": c, "replication": r} for c, r, _ in flights]
    extra = "".join(
        f'<script id="flight-data-{i}" type="application/json">{_inline_json(d)}</script>\n'
        for i, d in enumerate(datasets)
    )
    extra += (
        '<script id="sweep-data" type="application/json">'
        + _inline_json(
            {"folder": Path(folder).name, "engine": engine, "rows": rows, "picks": picks}
        )
        + "</script>\n<script>\n"
        + _asset("sweep.js")
        + "\n</script>\n"
    )
    text = page_with(datasets[0], extra)
    path = Path(out)
    with atomic_path(path, suffix=".html") as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path
