"""Peaks of a response on the continuous frequency.

A sampled maximum is only as good as the grid: a lightly damped peak sits
between grid points. Every local maximum of the samples that matters (within
``NEAR`` of the largest, or of a limit) is refined by golden-section search on
the continuous frequency inside the bracket of its two neighbouring samples,
all peaks at once (one vectorised evaluation per iteration, no loop over
frequencies). After ``GOLDEN_ITERATIONS`` the bracket is 0.618^40 ≈ 4e-9 of
two grid steps wide, so a peak's frequency is resolved far beyond what its
value (flat to second order there) needs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

GOLDEN_ITERATIONS = 40
#: local maxima within this fraction of the largest (or of a limit) are refined
NEAR = 1e-2
#: at most this many of them, the largest (a flat response has many)
MOST = 24
_INV_PHI = (np.sqrt(5.0) - 1.0) / 2.0


@dataclass(frozen=True)
class Peaks:
    """Refined local maxima of a response: frequencies (Hz) and values, largest first."""

    freqs_hz: np.ndarray
    values: np.ndarray

    @property
    def max(self) -> float:
        return float(self.values[0])

    @property
    def at_hz(self) -> float:
        return float(self.freqs_hz[0])

    def above(self, level: float) -> np.ndarray:
        """Frequencies of the peaks at or above ``level``."""
        return self.freqs_hz[self.values >= level]


def local_maxima(y: np.ndarray) -> np.ndarray:
    """Indices of the local maxima of samples y (ends included)."""
    y = np.asarray(y, dtype=float)
    if len(y) == 1:
        return np.array([0])
    left = np.concatenate([[True], y[1:] >= y[:-1]])
    right = np.concatenate([y[:-1] >= y[1:], [True]])
    return np.flatnonzero(left & right)


def refine(fun: Callable[[np.ndarray], np.ndarray], f: np.ndarray, y: np.ndarray,
           level: float | None = None) -> Peaks:
    """The local maxima of ``fun`` near its samples ``y`` at ``f``, refined on
    the continuous frequency. ``fun`` maps an array of frequencies (Hz) to
    values. Refined are the maxima within ``NEAR`` of the largest sample, and
    of ``level`` where given (a constraint's limit)."""
    f, y = np.asarray(f, dtype=float), np.asarray(y, dtype=float)
    idx = local_maxima(y)
    floor = y.max() * (1 - NEAR) if y.max() > 0 else y.max() * (1 + NEAR)
    if level is not None:
        floor = min(floor, level * (1 - NEAR))
    idx = idx[y[idx] >= floor]
    idx = idx[np.argsort(-y[idx], kind="stable")[:MOST]]
    if not len(idx):  # no finite sample: nothing to refine (verification reports it)
        return Peaks(np.array([np.nan]), np.array([np.nan]))
    a, b = f[np.maximum(idx - 1, 0)], f[np.minimum(idx + 1, len(f) - 1)]
    best_f, best_y = f[idx].copy(), y[idx].copy()
    for _ in range(GOLDEN_ITERATIONS):
        c, d = b - _INV_PHI * (b - a), a + _INV_PHI * (b - a)
        vals = fun(np.concatenate([c, d]))
        yc, yd = vals[:len(c)], vals[len(c):]
        for fx, yx in ((c, yc), (d, yd)):
            better = yx > best_y
            best_f[better], best_y[better] = fx[better], yx[better]
        left = yc >= yd  # the maximum lies in [a, d]
        b = np.where(left, d, b)
        a = np.where(left, a, c)
    order = np.argsort(-best_y)
    return Peaks(best_f[order], best_y[order])
