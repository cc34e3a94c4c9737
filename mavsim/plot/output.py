"""Writing a figure: PNG, PDF or SVG by the file's extension, atomically."""

from __future__ import annotations

import os
from pathlib import Path

from matplotlib.figure import Figure

from mavsim._atomic import atomic_path
from mavsim.errors import InputError
from mavsim.style import plot_style

__all__ = ["FORMATS", "save_figure"]

#: Output formats, by file extension.
FORMATS: tuple[str, ...] = (".png", ".pdf", ".svg")


def save_figure(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` to ``path`` (PNG, PDF or SVG by extension), atomically.

    Parameters
    ----------
    fig : Figure
        The figure.
    path : path-like
        Output file; its folder is created if needed.

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    InputError
        The extension is not one of :data:`FORMATS`.
    """
    out = Path(path)
    ext = out.suffix.lower()
    if ext not in FORMATS:
        raise InputError(
            f"{out}: cannot tell the image format from {ext or 'no extension'!r}; "
            f"use one of {', '.join(FORMATS)}"
        )
    with atomic_path(out, suffix=ext) as tmp, plot_style():
        fig.savefig(tmp, format=ext[1:])
    return out
