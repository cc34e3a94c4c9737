"""Correlated errors of the ``paper`` model: each decision's common error probability.

With ``errors.correlation: rho > 0`` a group draws, at each decision, a common error
probability ``pi ~ Beta(a, b)`` of mean ``p`` (recognition) or ``q`` (advice) with
``a = p t``, ``b = (1 - p) t``, ``t = 1/rho - 1``, so that the MAVs' error indicators have
intra-class correlation ``rho``; each MAV then errs independently with probability ``pi``
(docs/model.md 3.3). ``pi`` is the Beta quantile of one uniform of the ``correlation``
stream, so both engines draw the same ``pi`` from the same uniform. ``rho = 0`` draws
nothing (the independent model, unchanged); ``rho = 1`` is the Beta limit, a Bernoulli
``pi`` in {0, 1}: all MAVs err together.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["common_error_prob"]


def common_error_prob(mean: float, rho: float, u: Any) -> NDArray[np.float64]:
    """The common error probability ``pi`` of a decision, from uniforms `u`.

    Parameters
    ----------
    mean : float
        Mean error probability of one MAV (p or q), in [0, 1].
    rho : float
        Intra-class correlation, in (0, 1].
    u : float or array_like
        Uniforms in [0, 1) of the ``correlation`` stream, one per decision.

    Returns
    -------
    ndarray
        ``pi`` per uniform, in [0, 1], the ``Beta(mean t, (1 - mean) t)`` quantile of `u`.

    Examples
    --------
    >>> common_error_prob(0.2, 1.0, [0.1, 0.5]).tolist()
    [1.0, 0.0]
    >>> float(common_error_prob(0.0, 0.3, 0.7))
    0.0
    """
    u_arr = np.asarray(u, dtype=np.float64)
    if mean <= 0.0 or mean >= 1.0:  # a degenerate mean: every decision has pi = mean
        return np.full(u_arr.shape, float(mean))
    if rho >= 1.0:  # the Beta(0+, 0+) limit: pi = 1 with probability mean
        return (u_arr < mean).astype(np.float64)
    # imported here: scipy.special is only needed once rho > 0 (the DES imports this module)
    from scipy.special import betaincinv

    t = 1.0 / rho - 1.0
    return np.asarray(betaincinv(mean * t, (1.0 - mean) * t, u_arr), dtype=np.float64)
