"""Unequal MAVs of the ``paper`` model: each MAV's own error probabilities.

``errors.recognition`` and ``errors.advice`` may each be a number (every MAV errs with
it, the paper's model), a list (MAV ``i`` errs with the ``i``-th value) or a distribution
``{dist: beta, mean, sd}``: MAV ``i``'s probability is drawn once per replication, the
Beta quantile of one uniform of the ``unequal`` stream (docs/model.md 3.3). The
replication draws a block of ``(2, m)`` uniforms there, row 0 for recognition and row 1
for advice, whenever either key is a distribution, so both engines read the same
probabilities from the same uniforms and nothing else moves. A MAV keeps its
probabilities when its group splits or other MAVs drop out.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from mavsim.scenario.spec import ErrorDist, PerMavErrors

if TYPE_CHECKING:
    from mavsim.scenario.spec import ErrorsSpec, MavErrors

__all__ = ["ROWS", "draws_needed", "is_per_mav", "is_unequal", "mav_probs"]

FloatArray = NDArray[np.float64]

#: Rows of the ``unequal`` block: recognition, then advice.
ROWS = 2


def is_per_mav(value: MavErrors) -> bool:
    """Whether `value` gives the MAVs probabilities of their own (a list or a dist)."""
    return isinstance(value, PerMavErrors | ErrorDist)


def is_unequal(errors: ErrorsSpec) -> bool:
    """Whether some MAVs may have error probabilities of their own."""
    return is_per_mav(errors.recognition) or is_per_mav(errors.advice)


def draws_needed(errors: ErrorsSpec) -> bool:
    """Whether a replication draws the ``unequal`` block (either key is a distribution)."""
    return isinstance(errors.recognition, ErrorDist) or isinstance(errors.advice, ErrorDist)


def mav_probs(value: MavErrors, m: int, u: FloatArray | None) -> FloatArray:
    """The error probability of each of `m` MAVs, shape ``(..., m)``.

    Parameters
    ----------
    value : float, PerMavErrors or ErrorDist
        ``errors.recognition`` or ``errors.advice``.
    m : int
        The swarm size (a list has exactly `m` values: the scenario checks it).
    u : ndarray, shape (..., m), or None
        The row of ``unequal`` uniforms for this key; needed for a distribution only.

    Returns
    -------
    ndarray
        Shape ``(m,)`` for a number or a list, ``u.shape`` for a distribution.

    Examples
    --------
    >>> mav_probs(0.2, 3, None).tolist()
    [0.2, 0.2, 0.2]
    >>> dist = ErrorDist("beta", 0.2, 0.1)
    >>> float(mav_probs(dist, 1, np.array([0.5]))[0]) < 0.2  # the median of a right skew
    True
    """
    if isinstance(value, PerMavErrors):
        return np.asarray(value, dtype=np.float64)
    if isinstance(value, ErrorDist):
        if u is None:
            raise ValueError("a distribution of error probabilities needs its uniforms")
        # imported here: scipy.special is only needed for a distribution
        from scipy.special import betaincinv

        a, b = value.beta_ab()
        return np.asarray(betaincinv(a, b, np.asarray(u, dtype=np.float64)), dtype=np.float64)
    return np.full(m, float(value))
