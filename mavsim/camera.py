"""The follow camera of replay films: one view per frame that keeps the swarm in sight.

A film (:func:`mavsim.replay.animate`) knows every frame in advance, so the camera is
planned over the whole film rather than chased frame by frame: per frame the box of the
MAVs to follow (:func:`follow_points`) sets the least view that holds it with a margin;
the view's size is then the smallest sequence that is never below that need and changes
by at most a fixed ratio from one frame to the next (it zooms out *before* a split pulls
the groups apart, and back in slowly), and the view's centre is the box's centre smoothed
over a few frames, then nudged just enough that the box stays inside. The view never
clips a followed MAV, never jumps, and never moves more than a fraction of its own size
per frame.

The top band of the view is left free of followed MAVs: the film draws its overview
inset there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from mavsim.flight import Flight

__all__ = ["CameraSpec", "camera_views", "follow_points", "nice_length_m"]


@dataclass(frozen=True)
class CameraSpec:
    """How the follow camera frames the swarm.

    Attributes
    ----------
    aspect : float
        Width over height of the map axes on screen (the view has equal x and y scales).
    min_height_m : float
        The closest zoom: the view is never less tall than this (m).
    pad_m : float
        Margin around the followed MAVs, on every side (m).
    pad_frac : float
        Extra margin, as a fraction of the followed box's larger side.
    top_free_frac : float
        Fraction of the view's height, at its top, kept free of followed MAVs.
    max_zoom_ratio : float
        Largest ratio of the view's sizes between consecutive frames (> 1).
    max_step_frac : float
        Largest move of the view's centre between consecutive frames, as a fraction of
        its height (the view grows when the swarm outruns it).
    smooth_frames : float
        Standard deviation of the Gaussian that eases the centre (frames).
    """

    aspect: float = 1.0
    min_height_m: float = 150.0
    pad_m: float = 25.0
    pad_frac: float = 0.08
    top_free_frac: float = 0.0
    max_zoom_ratio: float = 1.06
    max_step_frac: float = 0.12
    smooth_frames: float = 2.0


def follow_points(flight: Flight, time_s: float, recent_s: float) -> np.ndarray:
    """``(k, 2)`` positions the camera follows at `time_s` (m).

    The MAVs still flying and those whose flight ended (lost, failed, arrived) within the
    last `recent_s` seconds, where they stopped; when none of those is left (after the
    end), the MAVs that ended last.
    """
    xy = flight.positions(time_s)
    ended = {j: end[0] for j, end in flight.ends.items() if end[0] <= time_s}
    keep = [j for j in range(len(xy)) if j not in ended or time_s - ended[j] <= recent_s]
    if not keep:
        last = max(ended.values())
        keep = [j for j, t in ended.items() if t >= last - recent_s]
    return xy[sorted(keep)]


def _boxes(points: list[np.ndarray], spec: CameraSpec) -> tuple[np.ndarray, np.ndarray]:
    """Per frame, the padded box (lower and upper corners) of the followed points."""
    lo = np.array([p.min(axis=0) for p in points], dtype=float)
    hi = np.array([p.max(axis=0) for p in points], dtype=float)
    pad = spec.pad_m + spec.pad_frac * (hi - lo).max(axis=1, keepdims=True)
    return lo - pad, hi + pad


def _smooth(values: np.ndarray, sigma: float) -> np.ndarray:
    """A centred Gaussian moving average of the rows of `values` (edges held)."""
    if sigma <= 0 or len(values) < 2:
        return values.copy()
    half = max(1, math.ceil(3 * sigma))
    w = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    w /= w.sum()
    padded = np.pad(values, ((half, half), (0, 0)), mode="edge")
    return np.column_stack(
        [np.convolve(padded[:, c], w, mode="valid") for c in range(values.shape[1])]
    )


def _bounded_ratio(need: np.ndarray, ratio: float) -> np.ndarray:
    """The least sequence >= `need` whose consecutive terms differ by a factor <= `ratio`."""
    out = need.astype(float).copy()
    for i in range(1, len(out)):  # forward: zoom in no faster than the ratio
        out[i] = max(out[i], out[i - 1] / ratio)
    for i in range(len(out) - 2, -1, -1):  # backward: zoom out ahead of the need
        out[i] = max(out[i], out[i + 1] / ratio)
    return out


def camera_views(points: list[np.ndarray], spec: CameraSpec) -> np.ndarray:
    """Plan the view of every frame.

    Parameters
    ----------
    points : list of numpy.ndarray
        Per frame, the ``(k, 2)`` positions to follow (m), k >= 1.
    spec : CameraSpec

    Returns
    -------
    numpy.ndarray
        ``(n, 4)`` rows ``(x0_m, x1_m, y0_m, y1_m)``: each frame's view, `spec.aspect`
        times as wide as it is tall, holding that frame's points (with their margin)
        below its top band of `spec.top_free_frac`.
    """
    lo, hi = _boxes(points, spec)
    size = hi - lo
    free = 1.0 - spec.top_free_frac
    centre = _smooth((lo + hi) / 2, spec.smooth_frames)
    # the swarm's own motion per frame, either side: the view must be tall enough that
    # following it moves the view by at most max_step_frac of its height
    step = np.zeros(len(points))
    if len(points) > 1:
        d = np.hypot(*np.diff(centre, axis=0).T)
        step = np.maximum(np.r_[d, 0.0], np.r_[0.0, d])
    need_h = np.maximum.reduce(
        [
            np.full(len(points), spec.min_height_m),
            size[:, 0] / spec.aspect,
            size[:, 1] / free,
            step / spec.max_step_frac,
        ]
    )
    height = _bounded_ratio(need_h, spec.max_zoom_ratio)
    half_h = height / 2
    half_w = half_h * spec.aspect
    # the free part's centre is below the view's centre by the band's half height
    cx = centre[:, 0]
    cy = centre[:, 1] + spec.top_free_frac * half_h
    # nudge: the box inside [cx - hw, cx + hw] x [cy - hh, cy + hh - 2 f hh]
    cx = np.clip(cx, hi[:, 0] - half_w, lo[:, 0] + half_w)
    cy = np.clip(cy, hi[:, 1] - half_h * (1 - 2 * spec.top_free_frac), lo[:, 1] + half_h)
    return np.column_stack([cx - half_w, cx + half_w, cy - half_h, cy + half_h])


def nice_length_m(max_m: float) -> float:
    """The longest 1, 2 or 5 times a power of ten that is at most `max_m` (a scale bar)."""
    if not max_m > 0:
        return 0.0
    base = 10.0 ** math.floor(math.log10(max_m))
    return float(max(f * base for f in (1.0, 2.0, 5.0) if f * base <= max_m))
