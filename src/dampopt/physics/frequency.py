"""Frequency grids (Hz) the NLP samples and verification evaluates on."""

from __future__ import annotations

import numpy as np


def band_grid(lo: float, hi: float, points: int, edges: tuple[tuple[float, float], ...]) -> np.ndarray:
    """Linear grid over [lo, hi] with the given band edges added exactly."""
    extra = [e for band in edges for e in band]
    return np.unique(np.concatenate([np.linspace(lo, hi, points), extra]))
