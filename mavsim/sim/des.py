"""What the models' discrete-event engines share: running SimPy dry, buffered uniforms."""

from __future__ import annotations

from typing import TYPE_CHECKING

from simpy.core import EmptySchedule

if TYPE_CHECKING:
    import numpy as np
    import simpy

__all__ = ["Uniforms", "run_until_empty"]


def run_until_empty(env: simpy.Environment) -> int:
    """Process every scheduled event of `env`; return how many were processed."""
    step = env.step
    n = 0
    try:
        while True:
            step()
            n += 1
    except EmptySchedule:
        return n


class Uniforms:
    """Uniform draws in [0, 1) from a generator, in blocks (a scalar numpy draw is slow).

    The sequence is the generator's ``random()`` stream, so it depends only on the stream.
    """

    __slots__ = ("_buf", "_i", "_rng")

    _BLOCK = 256

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._buf: list[float] = []
        self._i = 0

    def __call__(self) -> float:
        i = self._i
        if i >= len(self._buf):
            self._buf = self._rng.random(self._BLOCK).tolist()
            i = 0
        self._i = i + 1
        return self._buf[i]
