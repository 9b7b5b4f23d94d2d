"""Passivity of an absorber from its port matrix (no other dampopt import).

With forces applied *on* the absorber f = G·X, G = [[−Z11, −Z12], [Z21, Z22]],
the mean power it absorbs at ω is (ω/2)·Xᴴ·[(G − Gᴴ)/2j]·X, so the absorber
is passive when λ_min((G − Gᴴ)/2j) ≥ 0 at every ω (one port: Im D ≥ 0).
A one-port absorber always has a zero eigenvalue (the rigid-body mode),
which rounding puts at ±1e-16·|λ|max, so λ_min is judged relative to the
largest |λ|: ``PASSIVITY_RTOL`` is the one tolerance physics needs here.
"""

from __future__ import annotations

import numpy as np

PASSIVITY_RTOL = 1e-9


def passivity(Z: np.ndarray, freqs_hz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """λ_min((G − Gᴴ)/2j)/ω (N·s/m, a damping) at each frequency, and the same
    divided by the largest |λ|/ω there (what ``PASSIVITY_RTOL`` applies to).
    ``Z`` is 2×2×N."""
    w = 2 * np.pi * np.asarray(freqs_hz, dtype=float)
    G = np.moveaxis(np.array([[-Z[0, 0], -Z[0, 1]], [Z[1, 0], Z[1, 1]]]), -1, 0)  # N×2×2
    lam = np.linalg.eigvalsh((G - np.conj(np.swapaxes(G, 1, 2))) / 2j) / w[:, None]
    scale = np.abs(lam).max(axis=1)
    return lam[:, 0], lam[:, 0] / np.where(scale > 0, scale, 1.0)


def worst_sample(Z: np.ndarray, freqs_hz: np.ndarray) -> tuple[bool, float]:
    """(passive at every sample, the frequency of the worst one)."""
    _, rel = passivity(Z, freqs_hz)
    i = int(np.argmin(rel))
    return bool(rel[i] >= -PASSIVITY_RTOL), float(np.asarray(freqs_hz)[i])
