"""The one place that decides when to show a progress bar; tqdm draws it.

A bar is drawn only when enabled and the stream is a terminal (or when the caller forces
it with ``enabled=True``), not before the first redraw interval has passed, at most a few
times per second, and erases itself on
:meth:`Progress.close`, so that piped or ``--quiet`` output carries nothing but the final
result. It shows the percentage, done / total and what is counted, an optional info text,
the rate and the time left.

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
from typing import TextIO

from tqdm import tqdm

__all__ = ["Progress", "set_stage_bars", "stage_progress"]

#: Whether the long stages of the library (terrain build, landmark graph, next-hop tables)
#: may draw their bars: a command's ``--quiet`` turns them off (:func:`set_stage_bars`).
_STAGE_BARS = [True]

#: Time before a stage's bar first draws, and between redraws (s).
STAGE_MIN_INTERVAL_S = 0.2

#: The layout of the bar: ``" 40.0%|####      | 4/10 replications, 1/3 cells | 3.50
#: replications/s | ETA 00:02"`` (tqdm puts ``", "`` before a non-empty postfix).
_BAR_FORMAT = (
    "{percentage:5.1f}%|{bar}| {n_fmt}/{total_fmt}{unit}{postfix} | {rate_noinv_fmt}"
    " | ETA {remaining}"
)


class Progress:
    """A one-line progress bar (a :class:`tqdm.tqdm` that only draws on a terminal).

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
        Minimum time between two redraws (s).

    Attributes
    ----------
    done : int
        Units completed so far (counted also when the bar is silent).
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
        self.done = 0
        self._info = ""
        width, rows = shutil.get_terminal_size((80, 20))
        self._bar = tqdm(
            total=int(total),
            file=self.stream,
            disable=not enabled,
            leave=False,  # erase on close: the command's result stands alone
            unit=f" {label}" if label else "",
            bar_format=_BAR_FORMAT,
            mininterval=min_interval_s,
            miniters=1,  # redraw on time alone: chunks of a sweep differ in size
            delay=min_interval_s,  # nothing at all for work done within a moment
            # The size as the shell reports it (``COLUMNS``), else the terminal's, else
            # 80 x 20: tqdm's own query gives 0 x 0 on a terminal without a size (e.g. a
            # fresh pseudo-terminal) and then hides the bar as below the last row.
            ncols=width - 1,
            nrows=max(rows, 2),
        )

    @property
    def enabled(self) -> bool:
        """Whether the bar draws (False after :meth:`close`)."""
        return not self._bar.disable

    @property
    def total(self) -> int:
        """Units of work expected; a sweep raises it as it plans more chunks."""
        return int(self._bar.total or 0)

    @total.setter
    def total(self, value: int) -> None:
        self._bar.total = int(value)

    @property
    def info(self) -> str:
        """Extra text shown on the bar (e.g. ``"3/12 cells"``)."""
        return self._info

    @info.setter
    def info(self, text: str) -> None:
        self._info = text
        self._bar.set_postfix_str(text, refresh=False)

    def update(self, n: int = 1, info: str | None = None) -> None:
        """Add `n` completed units (and optionally replace the info text) and redraw."""
        self.done += int(n)
        if info is not None:
            self.info = info
        self._bar.update(int(n))

    def close(self) -> None:
        """Erase the bar (if drawn); further updates only count."""
        self._bar.close()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def set_stage_bars(enabled: bool) -> bool:
    """Allow (or forbid, for a command's ``--quiet``) the bars of :func:`stage_progress`.

    Returns the previous setting, so that a caller in the same process (the command line
    run from a notebook or a test) can put it back.
    """
    previous = _STAGE_BARS[0]
    _STAGE_BARS[0] = bool(enabled)
    return previous


def stage_progress(
    total: int,
    label: str,
    info: str = "",
    *,
    worth: bool = True,
    stream: TextIO | None = None,
    min_interval_s: float | None = None,
) -> Progress:
    """The bar of one long stage of a command (building a terrain, its landmark graph, its
    next-hop tables).

    It draws only on a terminal, in the main process (sweep workers share the terminal),
    when `worth` (the stage is big enough to take a while) and when the command is not
    quiet (:func:`set_stage_bars`); like every :class:`Progress`, not before
    `min_interval_s`, erased when done.

    Parameters
    ----------
    total : int
        Units of the stage (e.g. landmarks).
    label : str
        What is counted.
    info : str
        The stage, in words (e.g. ``"building the landmark graph of grid300x300"``).
    worth : bool
        False keeps the bar silent (a stage too small to wait for).
    stream : TextIO or None
        Where to draw (default ``sys.stderr``).
    min_interval_s : float, optional
        Time before the first draw and between redraws (s); default
        :data:`STAGE_MIN_INTERVAL_S`.

    Returns
    -------
    Progress
    """
    import multiprocessing

    allowed = worth and _STAGE_BARS[0] and multiprocessing.parent_process() is None
    bar = Progress(
        total,
        label,
        enabled=None if allowed else False,
        stream=stream,
        min_interval_s=STAGE_MIN_INTERVAL_S if min_interval_s is None else min_interval_s,
    )
    bar.info = info
    return bar
