"""Seeding the named random streams of many replications in bulk.

:class:`_BulkStreams` yields, replication by replication, a generator whose draws are
bit-identical to ``Streams(seed, rep).get(name)`` (:mod:`mavsim.sim.streams`), at a
fraction of the cost of building one generator per replication; :class:`_LazyTies`
creates a replication's ``ties`` stream only at its first tie.

The PCG64 states of all replications are computed at once by a vectorised transcription
of numpy's ``SeedSequence`` (checked once per process against ``SeedSequence`` itself;
on a mismatch every state comes from ``SeedSequence``). They reach the one reusable
generator by one of two paths (``MAVSIM_SEEDING``):

``public`` (the default)
    numpy's public ``bit_generator.state = {...}`` setter.
``ctypes``
    the four 64-bit words written in place into the PCG64 state, a few times faster per
    replication (benchmarks/RESULTS.md, "Bulk seeding"). It relies on numpy's private
    ``pcg64_state`` layout, so it is used only on numpy versions in
    :data:`CTYPES_NUMPY` whose layout also passes a write-and-read check against the
    public interface; otherwise the public path runs, with a warning.
"""

from __future__ import annotations

import functools
import os
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mavsim.errors import InputError
from mavsim.sim.streams import STREAM_ID, Streams

__all__ = ["CTYPES_NUMPY", "SEEDING_ENV", "SEEDING_PATHS", "seeding_path"]

#: Environment variable that picks how bulk states reach the generator.
SEEDING_ENV = "MAVSIM_SEEDING"
#: Its values; the first is the default.
SEEDING_PATHS: tuple[str, ...] = ("public", "ctypes")
#: numpy versions ``[first, last)`` (major, minor) whose ``pcg64_state`` layout (a pointer
#: to the 128-bit state and increment, then ``has_uint32``, ``uinteger``) the ctypes path
#: knows: unchanged from 1.17, which introduced PCG64, through the 2.x series.
CTYPES_NUMPY: tuple[tuple[int, int], tuple[int, int]] = ((1, 17), (3, 0))

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]


_M32 = 0xFFFFFFFF
_M128 = (1 << 128) - 1
# SeedSequence's hash constants (numpy.random.bit_generator) and PCG64's multiplier
_INIT_A, _MULT_A, _INIT_B, _MULT_B = 0x43B0D7E5, 0x931E8875, 0x8B51F9DD, 0x58F38DED
_MIX_L, _MIX_R = 0xCA01F9DD, 0x4973F715
_PCG_MULT = (2549297995355413924 << 64) + 4865540595714422341


def _uint32_words(x: int) -> list[int]:
    words = []
    while x:
        words.append(x & _M32)
        x >>= 32
    return words or [0]


def _pcg64_state_words_of(
    seed: int, reps: Sequence[int], stream_id: int
) -> tuple[NDArray[np.uint64], NDArray[np.uint64], NDArray[np.uint64], NDArray[np.uint64]]:
    """PCG64 state of ``SeedSequence(seed, spawn_key=(rep, stream_id))`` for every rep.

    Returns the low and high 64-bit words of the 128-bit state and increment.

    A vectorised transcription of numpy's SeedSequence pool mixing and
    ``generate_state(4, uint64)`` over all replications at once, then PCG64's seeding
    (``pcg_setseq_128_srandom_r``). Building one generator per replication and stream
    costs about 15 us in numpy; this costs about 2 us, and the draws are bit-identical
    (tests/unit/test_fast.py checks them against :class:`Streams`).
    """
    r = np.asarray(reps, dtype=np.uint64)
    n = r.size
    run = _uint32_words(int(seed))
    run += [0] * (4 - len(run))  # a spawn key pads the entropy to the pool size
    entropy = [np.full(n, w, dtype=np.uint64) for w in run]
    entropy += [r & np.uint64(_M32), np.full(n, stream_id, dtype=np.uint64)]
    mask = np.uint64(_M32)
    shift = np.uint64(16)
    hash_const = _INIT_A

    def hashmix(v: NDArray[np.uint64]) -> NDArray[np.uint64]:
        nonlocal hash_const
        v = (v ^ np.uint64(hash_const)) & mask
        hash_const = (hash_const * _MULT_A) & _M32
        v = (v * np.uint64(hash_const)) & mask
        return v ^ (v >> shift)

    def mix(x: NDArray[np.uint64], y: NDArray[np.uint64]) -> NDArray[np.uint64]:
        v = (np.uint64(_MIX_L) * x - np.uint64(_MIX_R) * y) & mask
        return v ^ (v >> shift)

    pool = [hashmix(entropy[i]) for i in range(4)]
    for src in range(4):
        for dst in range(4):
            if src != dst:
                pool[dst] = mix(pool[dst], hashmix(pool[src]))
    for src in range(4, len(entropy)):
        for dst in range(4):
            pool[dst] = mix(pool[dst], hashmix(entropy[src]))
    hash_b = _INIT_B
    words = []
    for i in range(8):
        v = pool[i % 4] ^ np.uint64(hash_b)
        hash_b = (hash_b * _MULT_B) & _M32
        v = (v * np.uint64(hash_b)) & mask
        words.append(v ^ (v >> shift))
    a, b, c, d = (words[2 * j] | (words[2 * j + 1] << np.uint64(32)) for j in range(4))
    # pcg_setseq_128_srandom_r: inc = (seq << 1) | 1; state = (inc + seed) * MULT + inc
    one = np.uint64(1)
    inc_hi = (c << one) | (d >> np.uint64(63))
    inc_lo = (d << one) | one
    s_lo = inc_lo + b
    s_hi = inc_hi + a + (s_lo < inc_lo).astype(np.uint64)
    m_lo, m_hi = np.uint64(_PCG_MULT & _M64), np.uint64(_PCG_MULT >> 64)
    p_lo = s_lo * m_lo
    p_hi = _mulhi64(s_lo, m_lo) + s_hi * m_lo + s_lo * m_hi
    st_lo = p_lo + inc_lo
    st_hi = p_hi + inc_hi + (st_lo < p_lo).astype(np.uint64)
    return st_lo, st_hi, inc_lo, inc_hi


def _mulhi64(x: NDArray[np.uint64], y: np.uint64) -> NDArray[np.uint64]:
    """High 64 bits of the 128-bit products ``x * y`` (uint64, elementwise)."""
    m32, s32 = np.uint64(_M32), np.uint64(32)
    x0, x1 = x & m32, x >> s32
    y0, y1 = y & m32, y >> s32
    p00, p01, p10, p11 = x0 * y0, x0 * y1, x1 * y0, x1 * y1
    mid = (p00 >> s32) + (p01 & m32) + (p10 & m32)
    return p11 + (p01 >> s32) + (p10 >> s32) + (mid >> s32)


def _pcg64_states(seed: int, reps: Sequence[int], stream_id: int) -> list[tuple[int, int]]:
    """``(state, inc)`` as Python ints (see :func:`_pcg64_state_words_of`)."""
    lo, hi, ilo, ihi = (w.tolist() for w in _pcg64_state_words_of(seed, reps, stream_id))
    return [
        ((h << 64) | low, (ih << 64) | il) for low, h, il, ih in zip(lo, hi, ilo, ihi, strict=True)
    ]


_M64 = (1 << 64) - 1

#: Rows of states stepped together by :func:`_pcg64_doubles`: its ten scratch arrays of
#: this many words stay in the core's cache (4096: 1.5 us per replication for 110 doubles,
#: 65536: 2.7 us, on the benchmark machine).
_DRAW_ROWS = 4096


def _pcg64_doubles(
    words: tuple[NDArray[np.uint64], NDArray[np.uint64], NDArray[np.uint64], NDArray[np.uint64]],
    count: int,
) -> FloatArray:
    """``count`` doubles of ``Generator(PCG64).random()`` from each of many PCG64 states.

    A vectorised transcription of numpy's PCG64 (``pcg64_next64``: one 128-bit LCG step
    ``state = state * MULT + inc``, then the XSL-RR output of the new state) and of
    ``next_double`` (the top 53 bits times 2**-53), stepping every state at once instead of
    re-seeding one generator per replication. Checked once per process against numpy
    (:func:`_draws_ok`). Every operation writes into scratch arrays of one row block, so a
    step allocates nothing.

    Parameters
    ----------
    words : tuple of numpy.ndarray of uint64
        Low and high words of each state, then of each increment
        (:func:`_pcg64_state_words_of`).
    count : int
        Doubles per state.

    Returns
    -------
    numpy.ndarray of float64, shape (states, count)
        A transposed view: the states vary fastest in memory, so a kernel's work on one
        draw of every replication (and its sums over the MAVs of each) runs on
        contiguous rows.
    """
    st_lo, st_hi, inc_lo, inc_hi = (np.asarray(w, dtype=np.uint64) for w in words)
    n = st_lo.size
    out = np.empty((count, n), dtype=np.float64)  # one contiguous row per draw
    u64 = np.uint64
    m_lo, m_hi = u64(_PCG_MULT & _M64), u64(_PCG_MULT >> 64)
    y0, y1 = u64(_PCG_MULT & _M32), u64((_PCG_MULT >> 32) & _M32)  # m_lo's 32-bit halves
    m32, s32, s58, s11, m63 = u64(_M32), u64(32), u64(58), u64(11), u64(63)
    scale = 1.0 / 9007199254740992.0
    mul, add, band, rsh = np.multiply, np.add, np.bitwise_and, np.right_shift
    block = max(1, min(_DRAW_ROWS, n))
    scratch = [np.empty(block, dtype=np.uint64) for _ in range(6)]
    carry_all = np.empty(block, dtype=np.bool_)
    for first in range(0, n, block):
        rows = slice(first, first + block)
        lo, hi = st_lo[rows].copy(), st_hi[rows].copy()
        ilo, ihi = inc_lo[rows], inc_hi[rows]
        x0, x1, t, w, a, x = (s[: lo.size] for s in scratch)
        carry = carry_all[: lo.size]
        for draw in out[:, rows]:
            # high word of lo * m_lo by 32-bit halves; no partial sum overflows 64 bits
            band(lo, m32, out=x0)
            rsh(lo, s32, out=x1)
            mul(x0, y0, out=t)
            rsh(t, s32, out=t)
            mul(x1, y0, out=w)
            add(t, w, out=t)  # x1*y0 + (x0*y0 >> 32)
            band(t, m32, out=a)
            mul(x0, y1, out=w)
            add(w, a, out=w)  # (t & M32) + x0*y1
            rsh(t, s32, out=t)
            rsh(w, s32, out=w)
            add(t, w, out=t)
            mul(x1, y1, out=w)
            add(t, w, out=t)
            # state * MULT + inc, modulo 2**128
            mul(hi, m_lo, out=hi)
            add(hi, t, out=hi)
            mul(lo, m_hi, out=t)
            add(hi, t, out=hi)
            add(hi, ihi, out=hi)
            mul(lo, m_lo, out=lo)
            add(lo, ilo, out=a)
            np.less(a, ilo, out=carry)  # the low word wrapped
            add(hi, carry, out=hi, casting="unsafe")
            lo, a = a, lo
            # XSL-RR: (hi ^ lo) rotated right by hi's top 6 bits; its top 53 bits
            rsh(hi, s58, out=t)
            np.bitwise_xor(hi, lo, out=x)
            rsh(x, t, out=x0)
            np.negative(t, out=t)
            band(t, m63, out=t)
            np.left_shift(x, t, out=x1)
            np.bitwise_or(x0, x1, out=x0)
            rsh(x0, s11, out=x0)
            mul(x0, scale, out=draw, casting="unsafe")
    return out.T


@functools.cache
def _draws_ok() -> bool:
    """Whether :func:`_pcg64_doubles` reproduces this numpy's PCG64 doubles."""
    seed, reps, stream = 2**70 + 11, [0, 1, 5, 2**31 - 1], 3
    got = _pcg64_doubles(_pcg64_state_words_of(seed, reps, stream), 7)
    want = [
        np.random.Generator(
            np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(r, stream)))
        ).random(7)
        for r in reps
    ]
    return bool(np.array_equal(got, np.stack(want)))


def _pcg64_state_words(bits: np.random.PCG64) -> tuple[Any, Any] | None:
    """Writable views of a PCG64's 128-bit state and increment, if the layout is known.

    Setting ``bits.state`` through its dict costs about 2 us; writing the four 64-bit
    words in place costs a fraction of that. The layout (``pcg64_state`` pointing to two
    little-endian ``__uint128_t``, then ``has_uint32`` and ``uinteger``) is checked here
    against the dict interface on a test state; on any mismatch None is returned and the
    dict is used.
    """
    import ctypes

    try:
        addr = bits.ctypes.state_address
        ptr = ctypes.c_void_p.from_address(addr).value
        if not ptr:
            return None
        words = (ctypes.c_uint64 * 4).from_address(ptr)
        flags = (ctypes.c_uint32 * 2).from_address(addr + ctypes.sizeof(ctypes.c_void_p))
        state, inc = (0x0123456789ABCDEF << 64) | 0x0FEDCBA987654321, (7 << 64) | 0xABC | 1
        words[0], words[1], words[2], words[3] = state & _M64, state >> 64, inc & _M64, inc >> 64
        flags[0] = flags[1] = 0
        got = bits.state
        ok = got["state"] == {"state": state, "inc": inc} and got["has_uint32"] == 0
    except (AttributeError, TypeError, ValueError, KeyError):
        return None
    return (words, flags) if ok else None


def _numpy_version() -> tuple[int, int]:
    major, minor = np.__version__.split(".")[:2]
    return int(major), int("".join(c for c in minor if c.isdigit()) or 0)


def seeding_path(requested: str | None = None) -> str:
    """The seeding path that runs: ``"public"`` or ``"ctypes"``.

    Parameters
    ----------
    requested : str, optional
        ``"public"`` or ``"ctypes"``; default the ``MAVSIM_SEEDING`` environment variable,
        else ``"public"``.

    Returns
    -------
    str
        `requested`, except ``"public"`` when ``"ctypes"`` is asked for on a numpy outside
        :data:`CTYPES_NUMPY` (with a warning saying so).

    Raises
    ------
    InputError
        For a value that is not one of :data:`SEEDING_PATHS`.
    """
    name = os.environ.get(SEEDING_ENV, SEEDING_PATHS[0]) if requested is None else requested
    if name not in SEEDING_PATHS:
        raise InputError(
            f"{SEEDING_ENV}: unknown seeding path {name!r}; allowed: {', '.join(SEEDING_PATHS)}"
        )
    if name == "ctypes":
        first, last = CTYPES_NUMPY
        if not first <= _numpy_version() < last:
            warnings.warn(
                f"{SEEDING_ENV}=ctypes: numpy {np.__version__} is outside the versions whose "
                "PCG64 layout it knows; seeding through the public state setter",
                RuntimeWarning,
                stacklevel=2,
            )
            return "public"
    return name


@functools.cache
def _transcription_ok() -> bool:
    """Whether :func:`_pcg64_states` reproduces this numpy's ``SeedSequence`` + PCG64."""
    seed, reps, stream = 2**70 + 11, [0, 1, 2**31 - 1], 5
    want = []
    for r in reps:
        st = np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(r, stream))).state
        want.append((st["state"]["state"], st["state"]["inc"]))
    return _pcg64_states(seed, reps, stream) == want


def _states(seed: int, reps: Sequence[int], stream_id: int) -> list[tuple[int, int]]:
    """``(state, inc)`` of ``SeedSequence(seed, spawn_key=(rep, stream_id))`` per rep."""
    if _transcription_ok():
        return _pcg64_states(seed, reps, stream_id)
    out = []
    for r in reps:  # numpy changed SeedSequence: ask it, one replication at a time
        st = np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(r, stream_id))).state
        out.append((st["state"]["state"], st["state"]["inc"]))
    return out


class _BulkStreams:
    """The named streams of many replications, through one reusable generator.

    :meth:`each` yields, for every replication in turn, a generator whose draws are
    exactly those of ``Streams(seed, rep).get(name)`` from its start; it is the same
    object re-seeded, so use it before asking for the next.

    Parameters
    ----------
    seed : int
    reps : sequence of int
    seeding : {"public", "ctypes"}, optional
        How states reach the generator (:func:`seeding_path`; default ``MAVSIM_SEEDING``).
    """

    def __init__(self, seed: int, reps: Sequence[int], *, seeding: str | None = None) -> None:
        self.seed = int(seed)
        self.reps = [int(r) for r in reps]
        self._bits = np.random.PCG64(0)
        self._gen = np.random.Generator(self._bits)
        self._words = None
        if seeding_path(seeding) == "ctypes" and _transcription_ok():
            self._words = _pcg64_state_words(self._bits)
            if self._words is None:
                warnings.warn(
                    f"{SEEDING_ENV}=ctypes: the PCG64 state layout of numpy {np.__version__} "
                    "failed its check; seeding through the public state setter",
                    RuntimeWarning,
                    stacklevel=2,
                )

    @property
    def path(self) -> str:
        """The seeding path in use: ``"public"`` or ``"ctypes"``."""
        return "public" if self._words is None else "ctypes"

    def _set(self, state: int, inc: int) -> None:
        words = self._words
        if words is None:
            self._bits.state = {
                "bit_generator": "PCG64",
                "state": {"state": state, "inc": inc},
                "has_uint32": 0,
                "uinteger": 0,
            }
            return
        state_words, flags = words
        state_words[0] = state & _M64
        state_words[1] = state >> 64
        state_words[2] = inc & _M64
        state_words[3] = inc >> 64
        flags[0] = 0  # has_uint32
        flags[1] = 0  # uinteger

    def each(self, name: str) -> Any:
        gen = self._gen
        for state, inc in _states(self.seed, self.reps, STREAM_ID[name]):
            self._set(state, inc)
            yield gen

    def uniforms(self, name: str, shape: tuple[int, ...]) -> FloatArray:
        """``Streams(seed, rep).get(name).random(shape)`` for every replication, stacked.

        Drawn by the vectorised PCG64 (:func:`_pcg64_doubles`, all replications stepped at
        once) when it matches this numpy, else through the reusable generator. The
        vectorised draws come as a view whose replication axis varies fastest in memory.
        """
        if _transcription_ok() and _draws_ok():
            count = int(np.prod(shape, dtype=np.int64))
            words = _pcg64_state_words_of(self.seed, self.reps, STREAM_ID[name])
            # a view, not a copy: (states, count) -> (states, *shape) splits the draw axis
            return _pcg64_doubles(words, count).reshape((len(self.reps), *shape))
        out = np.empty((len(self.reps), *shape), dtype=np.float64)
        draw = self._gen.random
        if self._words is None:
            for i, (state, inc) in enumerate(_states(self.seed, self.reps, STREAM_ID[name])):
                self._set(state, inc)
                draw(out=out[i])
            return out
        words, flags = self._words
        lo, hi, ilo, ihi = (
            w.tolist() for w in _pcg64_state_words_of(self.seed, self.reps, STREAM_ID[name])
        )
        for row, w0, w1, w2, w3 in zip(out, lo, hi, ilo, ihi, strict=True):  # _set, inlined
            words[0], words[1], words[2], words[3] = w0, w1, w2, w3
            flags[0] = flags[1] = 0
            draw(out=row)
        return out


class _LazyTies:
    """The ``ties`` stream of each replication, created on its first tie only."""

    def __init__(self, seed: int, reps: Sequence[int]) -> None:
        self.seed = int(seed)
        self.reps = [int(r) for r in reps]
        self._gens: dict[int, np.random.Generator] = {}

    def draw(self, rows: IntArray) -> FloatArray:
        out = np.empty(len(rows), dtype=np.float64)
        for j, i in enumerate(rows.tolist()):
            gen = self._gens.get(i)
            if gen is None:
                gen = self._gens[i] = Streams(self.seed, self.reps[i]).get("ties")
            out[j] = gen.random()
        return out
