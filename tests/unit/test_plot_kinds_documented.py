"""Every kind of ``mavsim plot`` is listed where a reader looks for it."""

from __future__ import annotations

import re
from pathlib import Path

from mavsim import plot
from mavsim.cli import plot as cli_plot

ROOT = Path(__file__).resolve().parents[2]


def _backticked(text: str) -> list[str]:
    return re.findall(r"`([a-z-]+)`", text)


def test_readme_commands_table_lists_every_kind_in_order() -> None:
    row = next(
        line
        for line in (ROOT / "README.md").read_text().splitlines()
        if line.startswith("| `mavsim plot RESULTS --kind KIND` |")
    )
    assert tuple(_backticked(row.split("|")[2])) == plot.KINDS


def test_plot_help_describes_every_kind() -> None:
    kinds_section = cli_plot.EPILOG.split("kinds:\n")[1].split("\n\n")[0]
    described = [line.split()[0] for line in kinds_section.splitlines() if line[2] != " "]
    assert tuple(described) == plot.KINDS


def test_metrics_doc_names_what_every_kind_draws() -> None:
    text = (ROOT / "docs" / "metrics.md").read_text()
    section = text.split("## Plots and replays\n")[1].split("\n## ")[0]
    named = set(_backticked(section))
    assert set(plot.KINDS) - {"gain", "map"} <= named  # gain and map draw no columns


def test_package_docstring_describes_every_kind() -> None:
    doc = plot.__doc__ or ""
    assert [k for k in plot.KINDS if f"``{k}``\n" not in doc] == []
