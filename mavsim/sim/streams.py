"""Named, independent random streams derived from (seed, replication) (docs/model.md 4).

Every random draw of a replication comes from one of a few named streams. Each stream is
a PCG64 generator seeded by ``SeedSequence(entropy=seed, spawn_key=(replication,
STREAM_ID[name]))``, so a stream depends only on the root seed, the replication index and
its own name: not on the number of workers, the execution order, the number of MAVs, or
how many draws another stream made. Adding a MAV or changing the radio therefore never
changes the mission that the ``mission`` stream draws.

A replication-independent variant (:meth:`Streams.shared`, :func:`plan_stream`) serves
``mission.per_replication: false`` (one plan from the root seed for all replications), and
:func:`cell_seed` derives the root seed of one sweep cell from the sweep's root seed.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

#: Stream name -> the last word of its spawn key. Never renumber: the numbers are part of
#: the reproducibility contract (the same seed must give the same records across versions).
STREAM_ID: Mapping[str, int] = MappingProxyType(
    {
        "advice": 0,
        "recognition": 1,
        "radio": 2,
        "mission": 3,
        "landmarks": 4,
        "ties": 5,
        "faults": 6,
        "correlation": 7,
        "byzantine": 8,
        "unequal": 9,
    }
)

#: The streams that draw the flight plan: seeded by the plan seed (common random plans).
PLAN_STREAMS: frozenset[str] = frozenset({"mission", "landmarks"})

#: First spawn-key word of the replication-independent streams. Replication indices are
#: kept below it so that a shared stream can never coincide with a replication's stream.
SHARED_KEY = 2**32 - 1

#: Largest allowed replication index.
MAX_REPLICATION = SHARED_KEY - 1


def _stream_id(name: str) -> int:
    try:
        return STREAM_ID[name]
    except KeyError:
        allowed = ", ".join(STREAM_ID)
        raise ValueError(f"unknown random stream {name!r}; allowed: {allowed}") from None


def _check_seed(seed: int) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def _generator(seed: int, spawn_key: tuple[int, ...]) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=spawn_key)))


class Streams:
    """The named random streams of one replication.

    Parameters
    ----------
    seed : int
        Root seed (``run.seed``), a non-negative integer.
    replication : int
        Replication index, ``0 <= replication <= MAX_REPLICATION``.

    Notes
    -----
    :meth:`get` caches the generator, so every call with the same name within one
    ``Streams`` returns the same object and draws continue where they left off. Two
    ``Streams`` with the same (seed, replication) produce identical draws.

    Examples
    --------
    >>> s = Streams(12345, 0)
    >>> g = s.get("advice")
    >>> g is s.get("advice")
    True
    """

    __slots__ = ("_cache", "plan_seed", "replication", "seed")

    def __init__(self, seed: int, replication: int, plan_seed: int | None = None) -> None:
        self.seed = _check_seed(seed)
        self.plan_seed = self.seed if plan_seed is None else _check_seed(plan_seed)
        if (
            isinstance(replication, bool)
            or not isinstance(replication, int | np.integer)
            or not 0 <= replication <= MAX_REPLICATION
        ):
            raise ValueError(
                f"replication must be an integer in [0, {MAX_REPLICATION}], got {replication!r}"
            )
        self.replication = int(replication)
        self._cache: dict[str, np.random.Generator] = {}

    def get(self, name: str) -> np.random.Generator:
        """Return the generator of stream `name` for this replication (cached).

        Parameters
        ----------
        name : str
            One of :data:`STREAM_ID`: ``advice``, ``recognition``, ``radio``, ``mission``,
            ``landmarks``, ``ties``, ``faults``, ``correlation``, ``byzantine``,
            ``unequal``.

        Raises
        ------
        ValueError
            For an unknown name.
        """
        gen = self._cache.get(name)
        if gen is None:
            root = self.plan_seed if name in PLAN_STREAMS else self.seed
            gen = _generator(root, (self.replication, _stream_id(name)))
            self._cache[name] = gen
        return gen

    def shared(self, name: str) -> np.random.Generator:
        """A fresh generator of stream `name` that does not depend on the replication.

        Used where one draw must serve all replications, e.g. a single flight plan when
        ``mission.per_replication`` is false. Equal to ``plan_stream(seed, name)``; not
        cached, so every call starts the stream from its beginning.
        """
        root = self.plan_seed if name in PLAN_STREAMS else self.seed
        return plan_stream(root, name)

    def __repr__(self) -> str:
        return f"Streams(seed={self.seed}, replication={self.replication})"


def plan_seed_of(scenario: Any) -> int:
    """The root seed of a scenario's plan streams (:data:`PLAN_STREAMS`).

    ``run.plan_seed`` when set (a sweep sets it to its root seed: common random plans),
    else ``run.seed`` (also for -1, which turns common random plans off).
    """
    run = scenario.run
    plan = getattr(run, "plan_seed", None)
    return int(run.seed) if plan is None or plan < 0 else int(plan)


def streams_for(scenario: Any, replication: int) -> Streams:
    """The :class:`Streams` of one replication of `scenario` (run seed and plan seed)."""
    return Streams(int(scenario.run.seed), replication, plan_seed_of(scenario))


def plan_stream(seed: int, name: str) -> np.random.Generator:
    """A replication-independent generator of stream `name` from the root seed.

    Parameters
    ----------
    seed : int
        Root seed.
    name : str
        A stream name of :data:`STREAM_ID`.

    Returns
    -------
    numpy.random.Generator
        A new PCG64 generator from ``SeedSequence(seed, spawn_key=(SHARED_KEY,
        STREAM_ID[name]))``; distinct from every replication's stream.
    """
    return _generator(_check_seed(seed), (SHARED_KEY, _stream_id(name)))


def cell_seed(root_seed: int, cell_key: str | Mapping[str, Any]) -> int:
    """The root seed of one sweep cell, stable across processes, platforms and versions.

    Parameters
    ----------
    root_seed : int
        The sweep's root seed.
    cell_key : str or mapping
        The canonical description of the cell, e.g. ``"errors.recognition=0.1;swarm.size=5"``.
        A mapping (dotted key -> value) is first turned into canonical JSON (sorted keys,
        no spaces), so ``{"swarm.size": 5}`` always gives the same seed.

    Returns
    -------
    int
        A seed in ``[0, 2**63)`` (fits a signed 64-bit column), from SHA-256 of the root
        seed and the key; Python's randomised ``hash()`` is never used.

    Examples
    --------
    >>> cell_seed(12345, "swarm.size=5") == cell_seed(12345, "swarm.size=5")
    True
    """
    seed = _check_seed(root_seed)
    if isinstance(cell_key, str):
        text = cell_key
    else:
        text = json.dumps(dict(cell_key), sort_keys=True, separators=(",", ":"), default=str)
    digest = hashlib.sha256(f"mavsim-cell\x00{seed}\x00{text}".encode()).digest()
    return int.from_bytes(digest[:8], "big") & (2**63 - 1)


__all__ = [
    "MAX_REPLICATION",
    "PLAN_STREAMS",
    "SHARED_KEY",
    "STREAM_ID",
    "Streams",
    "cell_seed",
    "plan_seed_of",
    "plan_stream",
    "streams_for",
]
