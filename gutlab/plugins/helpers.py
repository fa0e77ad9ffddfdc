"""Built-in payoff helpers: functions a YAML payoff formula may call by name.

Each takes and returns floats or numpy arrays (formulas are evaluated over whole matrices).
"""

from __future__ import annotations

import numpy as np
from scipy.special import gammaln

POISSON_TERMS = 99
"""The authors' solver truncates its Poisson sums at 99 terms (brief §4, [code])."""


def poisson_mean(lam, terms=POISSON_TERMS):
    """Truncated Poisson expectation Σ_{k=0}^{terms} k·P(k; λ), as the authors' solver sums it."""
    lam = np.asarray(lam, dtype=float)
    count = int(np.clip(terms, 1, 10_000))
    k = np.arange(count + 1).reshape((-1,) + (1,) * lam.ndim)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_pmf = k * np.log(lam) - lam - gammaln(k + 1)
    pmf = np.where(lam > 0, np.exp(log_pmf), (k == 0).astype(float))
    total = (k * pmf).sum(axis=0)
    return float(total) if total.ndim == 0 else total


def piecewise(x, *bounds_and_values):
    """``piecewise(x, b1, v1, b2, v2, ..., otherwise)``: v_i for the first x <= b_i.

    Reads the authors' ratio tables (a2..a5 by alien/explorer ratio) as one call.
    """
    if len(bounds_and_values) % 2 != 1:
        raise ValueError("piecewise takes x, then pairs of (bound, value), then a final value")
    result = np.asarray(bounds_and_values[-1], dtype=float)
    pairs = list(zip(bounds_and_values[:-1:2], bounds_and_values[1:-1:2], strict=True))
    for bound, value in reversed(pairs):
        result = np.where(np.asarray(x) <= bound, value, result)
    return float(result) if np.ndim(result) == 0 else result
