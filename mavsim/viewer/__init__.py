"""The browser viewer: one replication as a self-contained, interactive HTML page.

:func:`flight_data` exports a reconstructed replication (:func:`mavsim.flight.reconstruct`)
to plain JSON: the street map, the landmarks with readable names, the flight plan, every
MAV's track and group, the decisions with their votes, the events (splits, wrong
decisions, losses, arrivals) with their reasons, the energy spent and the replication's
record. :func:`write_html` inlines that JSON, the page's script and its style sheet into
one HTML file that needs no network: no CDN, no library, a canvas drawn by the script in
``mavsim/viewer/viewer.js`` (the project's own code, MIT like the rest).
"""

from __future__ import annotations

import html
import json
import os
import re
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mavsim._atomic import atomic_path
from mavsim.viewer.export import flight_data

if TYPE_CHECKING:
    from mavsim.flight import Flight

__all__ = ["flight_data", "page_html", "page_with", "write_html"]


def _asset(name: str) -> str:
    return resources.files("mavsim.viewer").joinpath(name).read_text(encoding="utf-8")


def _inline_json(data: object) -> str:
    # "</" would end the script element early; "\u2028" breaks old parsers
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    return text.replace("</", "<\\/").replace("\u2028", "\\u2028").replace("\u2029", "\\u2029")


def page_with(data: dict[str, Any], extra: str = "") -> str:
    """The viewer page of exported `data`; `extra` HTML goes before the viewer's script."""
    parts = {
        "TITLE": html.escape(data["meta"]["title"]),
        "STYLE": _asset("viewer.css"),
        "DATA": _inline_json(data),
        "EXTRA": extra,
        "SCRIPT": _asset("viewer.js"),
    }
    # one pass over the template: text inside the data is never taken for a template slot
    return re.sub(r"\{\{([A-Z]+)\}\}", lambda m: parts[m.group(1)], _asset("page.html"))


def page_html(flight: Flight) -> str:
    """The viewer page of `flight` as one self-contained HTML string."""
    return page_with(flight_data(flight))


def write_html(flight: Flight, out: str | os.PathLike[str]) -> Path:
    """Write the viewer page of `flight` to `out` atomically and return its path."""
    path = Path(out)
    text = page_html(flight)
    with atomic_path(path, suffix=".html") as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path
