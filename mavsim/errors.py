"""Exceptions of mavsim.

Every error a user can cause is an :class:`InputError` (exit code 2); the CLI prints its
message on one screen and never a traceback. Anything else is a :class:`MavsimError`
(exit code 1) or a bug.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


class MavsimError(Exception):
    """Base class of mavsim's errors; the CLI exits with :attr:`exit_code`.

    Parameters
    ----------
    *args
        The message, as for :class:`Exception`.
    hint_keys : sequence of str
        Dotted scenario keys whose setting would remedy the error (e.g. ``terrain.file``
        for a failed download); a command line names the options that set them.
    """

    exit_code = 1
    hint_keys: tuple[str, ...] = ()

    def __init__(self, *args: object, hint_keys: Sequence[str] = ()) -> None:
        super().__init__(*args)
        if hint_keys:
            self.hint_keys = tuple(hint_keys)  # in __dict__: kept when pickled


class MavsimWarning(UserWarning):
    """Base class of mavsim's warnings (results are computed, but look at them twice)."""


class InputError(MavsimError):
    """Bad input: a scenario, an argument or a file. Exit code 2."""

    exit_code = 2


#: :attr:`Problem.file` of a problem in an override (``"swarm.size=7"``).
OVERRIDE_FILE = "<override>"

#: :attr:`Problem.file` of a problem with a terrain path given beside the file.
TERRAIN_FILE = "<terrain>"


@dataclass(frozen=True)
class Problem:
    """One problem found in a scenario file.

    Attributes
    ----------
    file : str
        The file, as the user named it; :data:`OVERRIDE_FILE` for an override and
        :data:`TERRAIN_FILE` for a terrain path given beside the file (a command line
        shows its option names there instead).
    line, col : int or None
        1-based position of the offending node, when known.
    key : str
        Dotted key, e.g. ``"swarm.size"`` (empty for whole-file problems).
    message : str
        What is wrong and what is allowed.
    """

    file: str
    line: int | None
    col: int | None
    key: str
    message: str

    def __str__(self) -> str:
        where = self.file
        if self.line is not None:
            where += f":{self.line}"
            if self.col is not None:
                where += f":{self.col}"
        key = f" {self.key}:" if self.key else ""
        return f"{where}:{key} {self.message}"


class ScenarioError(InputError):
    """One or more problems in a scenario; all are reported at once."""

    def __init__(self, problems: list[Problem]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


class TerrainError(InputError):
    """A terrain that cannot be loaded or used (missing file, empty graph, no network)."""


class EngineError(InputError):
    """A configuration the requested engine cannot simulate (e.g. ``run.engine: fast``)."""


class OutputError(MavsimError):
    """Results could not be written (a full disk, an I/O error) or a cluster was lost.

    Exit code 1: the input was fine, the environment failed. Finished work is kept.
    """
