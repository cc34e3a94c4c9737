"""The sweep's environment, set in every worker of a local Dask cluster.

Local workers fork from a server that started with the environment of its own time (see
:mod:`mavsim.batch.executors`), so a variable the sweep's process set or removed since
(``MAVSIM_CACHE_DIR``, ``MAVSIM_SEEDING``, ... in a notebook) would not reach them. This
plugin makes each worker's environment the sweep's, in the workers running when it is
registered and in every worker that joins later (a restarted one). Imports Dask: load it
only for a Dask sweep.
"""

from __future__ import annotations

import os
from typing import Any

from distributed import WorkerPlugin

__all__: list[str] = []


class _SweepEnviron(WorkerPlugin):
    """Replace a worker process's environment by `environ`."""

    name = "mavsim-environ"

    def __init__(self, environ: dict[str, str]) -> None:
        self.environ = dict(environ)

    def setup(self, worker: Any) -> None:
        os.environ.clear()
        os.environ.update(self.environ)
