"""Built-in payoff helpers: functions a YAML payoff formula may call by name.

Each takes and returns floats or numpy arrays (formulas are evaluated over whole matrices),
is a pure function of its arguments (no state, no randomness: a formula computes a repeated
call once, and a tree keeps a sub-game solved for the same inputs, so a helper whose answer
changed between calls would be read stale), never writes into its arguments, and refuses
a bad call with a one-line ``ValueError`` (the formula reports it with the file and key).
"""

from __future__ import annotations

import numpy as np
from scipy.special import gammaln

POISSON_TERMS = 99
"""The authors' solver truncates its Poisson sums at 99 terms (brief §4, [code])."""
MAX_POISSON_TERMS = 1000
"""Most terms ``poisson_mean`` sums: ten times the authors' 99, which already leaves a tail
below 1e-30 for every mean under 40 (the paper's means are distances over speeds, below 10)."""
POISSON_VECTOR_CELLS = 1_000_000
"""Up to this many terms x cells (8 MB a temporary) ``poisson_mean`` sums all terms at once;
beyond, term by term (a 100x100 matrix of 1000 terms would otherwise take 80 MB a temporary)."""


def _shape_of(arguments: tuple, helper: str) -> tuple[int, ...]:
    """The common broadcast shape of the arguments, or a one-line error naming them."""
    try:
        return np.broadcast_shapes(*(np.shape(a) for a in arguments))
    except ValueError:
        shapes = ", ".join(str(np.shape(a)) for a in arguments)
        raise ValueError(f"{helper}: arguments of shapes {shapes} do not broadcast") from None


def poisson_mean(lam, terms=POISSON_TERMS):
    """Truncated Poisson expectation Σ_{k=0}^{terms} k·P(k; λ), as the authors' solver sums it."""
    if np.ndim(terms) != 0 or not float(terms).is_integer() or not (
            1 <= float(terms) <= MAX_POISSON_TERMS):
        shown = (np.asarray(terms).item() if np.size(terms) == 1
                 else f"an array of shape {np.shape(terms)}")
        raise ValueError(f"poisson_mean: terms must be one whole number from 1 to "
                         f"{MAX_POISSON_TERMS}, got {shown}")
    lam = np.asarray(lam, dtype=float)
    count = int(terms)
    if (count + 1) * lam.size <= POISSON_VECTOR_CELLS:  # all terms at once: the fast way
        k = np.arange(count + 1).reshape((-1,) + (1,) * lam.ndim)
        with np.errstate(divide="ignore", invalid="ignore"):
            log_pmf = k * np.log(lam) - lam - gammaln(k + 1)
        pmf = np.where(lam > 0, np.exp(log_pmf), (k == 0).astype(float))
        total = (k * pmf).sum(axis=0)
        return float(total) if total.ndim == 0 else total
    # a big matrix of means: one term at a time, never a terms x matrix array, added in the
    # order numpy sums the leading axis above (so the result does not depend on the way)
    positive = lam > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        log_lam = np.log(lam)
    total = np.zeros(lam.shape)
    for k in range(1, count + 1):
        with np.errstate(divide="ignore", invalid="ignore"):
            log_pmf = k * log_lam - lam - gammaln(k + 1)
        total += k * np.where(positive, np.exp(log_pmf), 0.0)
    return total


def piecewise(x, *bounds_and_values):
    """``piecewise(x, b1, v1, b2, v2, ..., otherwise)``: v_i for the first x <= b_i.

    Reads the authors' ratio tables (a2..a5 by alien/explorer ratio) as one call.
    """
    if len(bounds_and_values) % 2 != 1:
        raise ValueError("piecewise takes x, then pairs of (bound, value), then a final value")
    result = np.asarray(bounds_and_values[-1], dtype=float)
    pairs = list(zip(bounds_and_values[:-1:2], bounds_and_values[1:-1:2], strict=True))
    try:
        for bound, value in reversed(pairs):
            result = np.where(np.asarray(x) <= bound, value, result)
    except ValueError:  # the shapes: checked only on failure, this is on the hot path
        _shape_of((x, *bounds_and_values), "piecewise")
        raise
    return float(result) if np.ndim(result) == 0 else result
