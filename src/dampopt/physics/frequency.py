"""Frequency grids (Hz) the NLP samples and verification evaluates on, and
quadrature over them."""

from __future__ import annotations

import numpy as np


def band_grid(lo: float, hi: float, points: int, edges: tuple[tuple[float, float], ...]) -> np.ndarray:
    """Linear grid over [lo, hi] with the given band edges added exactly."""
    extra = [e for band in edges for e in band]
    return np.unique(np.concatenate([np.linspace(lo, hi, points), extra]))


def quadrature_weights(freqs_hz: np.ndarray) -> np.ndarray:
    """Weights w with Σ w·y ≈ ∫y df over the grid: composite Simpson in f on a
    uniform grid, in ln f (times f) on a geometric one, where the error falls
    16-fold per doubling of the points (the exchange's test of a converged
    quadrature), trapezoidal on any other grid."""
    f = np.asarray(freqs_hz, dtype=float)
    if len(f) < 3:
        return _trapezoid(f)
    if np.allclose(np.diff(f), f[1] - f[0], rtol=1e-9, atol=0):
        return _simpson(len(f)) * (f[1] - f[0])
    u = np.log(f)
    if np.allclose(np.diff(u), u[1] - u[0], rtol=1e-9, atol=0):
        return _simpson(len(f)) * (u[1] - u[0]) * f
    return _trapezoid(f)


def _simpson(n: int) -> np.ndarray:
    """Composite Simpson weights for unit spacing (an even n ends with one trapezoid)."""
    m = n if n % 2 else n - 1
    w = np.zeros(n)
    w[:m] = np.r_[1.0, np.tile([4.0, 2.0], (m - 3) // 2), 4.0, 1.0] / 3.0
    if m < n:
        w[-2:] += 0.5
    return w


def _trapezoid(f: np.ndarray) -> np.ndarray:
    w = np.zeros_like(f)
    w[1:] += np.diff(f) / 2
    w[:-1] += np.diff(f) / 2
    return w


def road_weights(freqs_hz: np.ndarray, road) -> np.ndarray:
    """Quadrature weights × the PSD G(f) of ``road`` (``road.Road``): Σ w·|H|² ≈ ∫|H|²·G df."""
    return quadrature_weights(freqs_hz) * road.psd(np.asarray(freqs_hz, dtype=float))


def road_rms(magnitudes: np.ndarray, freqs_hz: np.ndarray, road) -> float:
    """√Σ w·|H|² ≈ √∫|H|²·G df: the RMS on ``road`` of a response whose
    magnitude per unit road input is ``magnitudes`` at ``freqs_hz`` (Hz)."""
    return float(np.sqrt(np.sum(road_weights(freqs_hz, road) * np.asarray(magnitudes) ** 2)))


def mean_weights(freqs_hz: np.ndarray) -> np.ndarray:
    """Weights of the mean over a band: Σ w·y ≈ ∫y df / (f_hi − f_lo)."""
    f = np.asarray(freqs_hz, dtype=float)
    return quadrature_weights(f) / (f[-1] - f[0])
