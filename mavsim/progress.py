"""A small terminal progress bar: done / total, rate, ETA, on stderr.

It draws only when enabled and the stream is a terminal (or when the caller forces it
with ``enabled=True`` and passes a stream), redraws at most a few times per second, and
erases itself on :meth:`Progress.close`, so that piped or ``--quiet`` output carries
nothing but the final result.

Examples
--------
>>> p = Progress(100, "replications", enabled=False)
>>> p.update(10)
>>> p.done
10
>>> p.close()
"""

from __future__ import annotations

import shutil
import sys
import time
from typing import TextIO

__all__ = ["Progress", "format_duration"]


def format_duration(seconds: float) -> str:
    """Format a duration as ``"42s"``, ``"3m05s"`` or ``"2h07m"``.

    Parameters
    ----------
    seconds : float
        A non-negative duration; NaN or infinity gives ``"?"``.
    """
    if not seconds >= 0 or seconds == float("inf"):
        return "?"
    s = round(seconds)
    if s < 60:
        return f"{s}s"
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s // 3600}h{(s % 3600) // 60:02d}m"


class Progress:
    """A one-line progress bar.

    Parameters
    ----------
    total : int
        Number of units of work (e.g. replications); may grow later via :attr:`total`.
    label : str
        What is counted, shown after the counts (e.g. ``"replications"``).
    enabled : bool or None
        ``True``: draw; ``False``: stay silent; ``None`` (default): draw only when
        `stream` is a terminal.
    stream : TextIO or None
        Where to draw; default ``sys.stderr``.
    min_interval_s : float
        Minimum time between two redraws.

    Attributes
    ----------
    done : int
        Units completed so far.
    info : str
        Extra text shown on the bar (e.g. ``"3/12 cells"``), set by :meth:`update`.
    """

    def __init__(
        self,
        total: int,
        label: str = "",
        enabled: bool | None = None,
        *,
        stream: TextIO | None = None,
        min_interval_s: float = 0.2,
    ) -> None:
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = enabled
        self.total = int(total)
        self.label = label
        self.done = 0
        self.info = ""
        self.min_interval_s = min_interval_s
        self._start_s = time.monotonic()
        self._last_draw_s = -float("inf")
        self._drawn = False
        self._closed = False

    def update(self, n: int = 1, info: str | None = None) -> None:
        """Add `n` completed units (and optionally replace the info text) and redraw."""
        self.done += int(n)
        if info is not None:
            self.info = info
        now = time.monotonic()
        if self.enabled and (
            now - self._last_draw_s >= self.min_interval_s or self.done >= self.total
        ):
            self._draw(now)

    def line(self, now_s: float | None = None) -> str:
        """The text of the bar, without the carriage return (for tests and logs)."""
        now = time.monotonic() if now_s is None else now_s
        elapsed_s = max(now - self._start_s, 1e-9)
        rate = self.done / elapsed_s
        left = max(self.total - self.done, 0)
        eta = left / rate if rate > 0 else float("inf")
        frac = min(self.done / self.total, 1.0) if self.total > 0 else 1.0
        head = f"{self.done}/{self.total} {self.label}".rstrip()
        info = f" | {self.info}" if self.info else ""
        tail = f" | {rate:,.1f}/s | ETA {format_duration(eta)}"
        width = shutil.get_terminal_size((80, 20)).columns
        text = f"{head}{info}{tail}"
        bar_w = max(min(24, width - len(text) - 11), 0)
        bar = ""
        if bar_w >= 5:
            fill = round(frac * bar_w)
            bar = "[" + "#" * fill + "-" * (bar_w - fill) + "] "
        return f"{bar}{frac * 100:5.1f}% {text}"[: max(width - 1, 10)]

    def _draw(self, now_s: float) -> None:
        self._last_draw_s = now_s
        text = self.line(now_s)
        self.stream.write("\r" + text + "\x1b[K")
        self.stream.flush()
        self._drawn = True

    def close(self) -> None:
        """Erase the bar (if drawn); further updates only count."""
        if self._closed:
            return
        self._closed = True
        if self.enabled and self._drawn:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
        self.enabled = False

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
