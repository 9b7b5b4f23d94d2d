"""Peaks of a response on the continuous frequency.

A sampled maximum is only as good as the grid: a lightly damped peak sits
between grid points. Every local maximum of the samples that matters (within
``NEAR`` of the largest, or of a limit) is refined on the continuous
frequency inside the bracket of its two neighbouring samples by Brent's
method (parabolic interpolation through the three best points, a
golden-section step where the parabola is not trusted; Brent 1973, ch. 5),
all peaks at once: one vectorised evaluation per iteration, no loop over
frequencies. A peak is done when its frequency is known to ``XTOL`` of its
bracket, or to where its value (flat to second order there) is within
``VALUE_RTOL`` of the maximum's, whichever is coarser: finer steps only
follow the rounding of the values.
Where golden section alone needs about 40 evaluations for that, Brent's
parabola needs about ten on a smooth peak (``benchmarks/refine_cost.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

#: a peak's frequency to this fraction of its bracket (two grid steps)
XTOL = 1e-9
#: … or to where its value is within this of the maximum's (relative to the largest sample), if coarser
VALUE_RTOL = 1e-15
#: at most this many evaluations per peak (golden section alone reaches XTOL in 44)
MAX_ITERATIONS = 60
#: local maxima within this fraction of the largest (or of a limit) are refined
NEAR = 1e-2
#: at most this many of them, the largest (a flat response has many)
MOST = 24
_CGOLD = (3.0 - np.sqrt(5.0)) / 2.0  # the golden section's smaller part, 0.382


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


def to_refine(y: np.ndarray, level: float | None = None) -> np.ndarray:
    """The samples ``refine`` refines: the local maxima within ``NEAR`` of the
    largest (and of ``level``), at most ``MOST`` of them, largest first."""
    idx = local_maxima(y)
    floor = y.max() * (1 - NEAR) if y.max() > 0 else y.max() * (1 + NEAR)
    if level is not None:
        floor = min(floor, level * (1 - NEAR))
    idx = idx[y[idx] >= floor]
    return idx[np.argsort(-y[idx], kind="stable")[:MOST]]


def refine(fun: Callable[[np.ndarray], np.ndarray], f: np.ndarray, y: np.ndarray,
           level: float | None = None, scale: float | None = None) -> Peaks:
    """The local maxima of ``fun`` near its samples ``y`` at ``f``, refined on
    the continuous frequency. ``fun`` maps an array of frequencies (Hz) to
    values. Refined are the maxima within ``NEAR`` of the largest sample, and
    of ``level`` where given (a constraint's limit). ``scale``: the size the
    values' rounding is relative to (default the largest |sample|; a ratio
    to a larger quantity, such as a relative eigenvalue, gives 1)."""
    f, y = np.asarray(f, dtype=float), np.asarray(y, dtype=float)
    idx = to_refine(y, level)
    if not len(idx):  # no finite sample: nothing to refine (verification reports it)
        return Peaks(np.array([np.nan]), np.array([np.nan]))
    lo, hi = f[np.maximum(idx - 1, 0)], f[np.minimum(idx + 1, len(f) - 1)]
    x, fx = f[idx].copy(), y[idx].copy()
    tol = XTOL * (hi - lo)
    # a maximum at an end of the samples: a step of 10 tol inward tells
    # whether the peak lies inside (refined below) or at the end (done)
    end = (x == lo) | (x == hi)
    if end.any():
        inward = np.where(x == lo, 10 * tol, -10 * tol)[end]
        fu = fun(x[end] + inward)
        rises = fu > fx[end]
        at = np.flatnonzero(end)[rises]
        x[at], fx[at] = x[at] + inward[rises], fu[rises]
        end[at] = False
    # the three best points for the first parabola: x and its bracket's ends
    # (samples, or for a peak moved in from an end the end itself)
    f_lo = np.where(idx > 0, y[np.maximum(idx - 1, 0)], y[idx])
    f_hi = np.where(idx < len(f) - 1, y[np.minimum(idx + 1, len(f) - 1)], y[idx])
    lo_better = f_lo >= f_hi
    w, fw = np.where(lo_better, lo, hi), np.where(lo_better, f_lo, f_hi)
    v, fv = np.where(lo_better, hi, lo), np.where(lo_better, f_hi, f_lo)
    size = np.abs(y).max() if scale is None else scale
    x, fx = _brent(fun, lo.copy(), hi.copy(), x, fx, w, fw, v, fv, tol, VALUE_RTOL * size, ~end)
    order = np.argsort(-fx, kind="stable")
    return Peaks(x[order], fx[order])


def _brent(fun: Callable[[np.ndarray], np.ndarray], a: np.ndarray, b: np.ndarray, x: np.ndarray, fx: np.ndarray,
           w: np.ndarray, fw: np.ndarray, v: np.ndarray, fv: np.ndarray, tol: np.ndarray, resolution: float,
           active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Brent's maximisation in [a, b] of every ``active`` peak together (x
    the best point so far, w the second best, v the previous w), as in his
    ``localmin`` with the signs turned, to ``tol`` in frequency or where the
    values are within ``resolution`` of the maximum; returns the maxima and their values."""
    d = np.zeros_like(x)
    e = b - a  # the step before last: the first step may be parabolic (three points known)
    tol0 = tol
    for _ in range(MAX_ITERATIONS):
        # no finer than the value's rounding allows: at a distance δ from the
        # maximum the value is lower by c·δ²/2 (c the parabola's curvature),
        # below the resolution for δ < sqrt(2·resolution/c)
        with np.errstate(divide="ignore", invalid="ignore"):
            c = np.abs(2.0 * ((fw - fx) / (w - x) - (fv - fx) / (v - x)) / (w - v))
            flat = np.sqrt(2.0 * resolution / c)
        tol = np.where(np.isnan(flat), tol0, np.maximum(tol0, flat))  # c = 0: flat everywhere, done
        xm = 0.5 * (a + b)
        active &= np.abs(x - xm) > 2 * tol - 0.5 * (b - a)
        if not active.any():
            break
        # the parabola's vertex through (x, fx), (w, fw), (v, fv): x + p/q
        r = (x - w) * (fx - fv)
        q = (x - v) * (fx - fw)
        p = (x - v) * q - (x - w) * r
        q = 2.0 * (q - r)
        p = np.where(q > 0, -p, p)
        q = np.abs(q)
        with np.errstate(divide="ignore", invalid="ignore"):
            trusted = ((np.abs(e) > tol) & (np.abs(p) < np.abs(0.5 * q * e))
                       & (p > q * (a - x)) & (p < q * (b - x)))
            step = np.where(trusted, p / np.where(q == 0, 1.0, q), 0.0)
        # the parabola puts the maximum within tol of x: x is it (Brent would
        # go on stepping tol until the bracket closed on it, four more calls)
        active &= ~(trusted & (np.abs(step) < tol))
        if not active.any():
            break
        u = x + step
        near_end = trusted & ((u - a < 2 * tol) | (b - u < 2 * tol))
        step = np.where(near_end, np.where(xm >= x, tol, -tol), step)
        e = np.where(trusted, d, np.where(x >= xm, a - x, b - x))
        d = np.where(trusted, step, _CGOLD * e)
        u = x + np.where(np.abs(d) >= tol, d, np.where(d >= 0, tol, -tol))
        # every peak in one call, the finished ones at their maximum: a call of
        # the same size each time reuses its mapped function (``ResponseFunction``)
        fu = np.where(active, fun(np.where(active, u, x)), fx)
        better = active & (fu >= fx)
        worse = active & ~better
        a = np.where(better & (u >= x), x, np.where(worse & (u < x), u, a))
        b = np.where(better & (u < x), x, np.where(worse & (u >= x), u, b))
        second = worse & ((fu >= fw) | (w == x))
        third = worse & ~second & ((fu >= fv) | (v == x) | (v == w))
        v, fv = np.where(better | second, w, np.where(third, u, v)), np.where(better | second, fw, np.where(third, fu, fv))
        w, fw = np.where(better, x, np.where(second, u, w)), np.where(better, fx, np.where(second, fu, fw))
        x, fx = np.where(better, u, x), np.where(better, fu, fx)
    return x, fx
