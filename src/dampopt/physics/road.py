"""Ride and road holding on an ISO 8608 random road (free 2-DOF quarter car).

ISO 8608 gives the road's displacement PSD in spatial frequency n (cycles/m)
as Gd(n) = Gd(n0)·(n/n0)^−2, n0 = 0.1 cycles/m, with the class geometric
means Gd(n0) = 16·4^k × 10⁻⁶ m³ for classes A (k = 0) to H (k = 7). At speed
V the temporal PSD is G(f) = Gd(n0)·n0²·V/f² (m²/Hz, one-sided). For a
response with transfer H(jω) per unit road displacement, its variance over a
band is σ² = ∫ |H(j2πf)|²·G(f) df (trapezoidal rule on a dense grid).

Metrics (RMS): body acceleration |s²X1/Xr| (m/s²), dynamic tyre load
k2r·|X2/Xr − 1| (N), suspension travel |X2/Xr − X1/Xr| (m).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from .response import ResponseFunction
from .timedomain import parameter_vector, quarter_car_response

CLASSES = "ABCDEFGH"
N0 = 0.1  # cycles/m


@dataclass(frozen=True)
class Road:
    road_class: str = "C"
    speed_m_s: float = 20.0
    band_hz: tuple[float, float] = (0.5, 30.0)

    @property
    def Gd_n0(self) -> float:
        return 16e-6 * 4 ** CLASSES.index(self.road_class)

    def psd(self, f_hz: np.ndarray) -> np.ndarray:
        """Temporal displacement PSD G(f), m²/Hz (one-sided)."""
        return self.Gd_n0 * N0**2 * self.speed_m_s / np.asarray(f_hz, dtype=float) ** 2


def rms_metrics(freqs_hz: np.ndarray, X1: np.ndarray, X2: np.ndarray, road: Road, k2r: float) -> dict[str, float]:
    """RMS responses from complex transfers X1/Xr, X2/Xr on a frequency grid
    spanning the road band."""
    f = np.asarray(freqs_hz)
    sel = (f >= road.band_hz[0]) & (f <= road.band_hz[1])
    f, X1, X2 = f[sel], X1[sel], X2[sel]
    G = road.psd(f)
    w = 2 * np.pi * f

    def rms(H):
        return float(np.sqrt(np.trapezoid(np.abs(H) ** 2 * G, f)))

    return {"body_acceleration_rms_m_s2": rms(w**2 * X1), "tyre_load_rms_N": rms(k2r * (X2 - 1)),
            "suspension_travel_rms_m": rms(X2 - X1)}


def frequency_rms(model, values, road: Road, points: int = 20_000) -> dict[str, float]:
    """RMS metrics from the frequency responses (``response``) of the free
    quarter car, on ``points`` frequencies over the road band."""
    f = np.linspace(*road.band_hz, points)
    names = tuple(sorted(values))
    r = _free_response(model, names)([values[n] for n in names], f)
    return rms_metrics(f, r.X1, r.X2, road, values["k2r"])


@lru_cache(maxsize=8)
def _free_response(model, names: tuple[str, ...]) -> ResponseFunction:
    """The free quarter car's responses of ``model`` as a function of every
    parameter (``names``): built once per model, not per design (a sweep's
    cases, a front's points; the graph was half of this metric's time)."""
    return ResponseFunction(model, {}, "free", tuned=names)


class Multisine(NamedTuple):
    """A generated road (``multisine``): sample times (s), the road xr (m) at
    them, and its components' frequencies (Hz), amplitudes (m) and phases (rad)."""

    t: np.ndarray
    xr: np.ndarray
    f_hz: np.ndarray
    amplitude_m: np.ndarray
    phase_rad: np.ndarray


def multisine(road: Road, record_s: float, settle_s: float, fs_hz: float, seed: int) -> Multisine:
    """A generated road of the class over settle_s + record_s at fs_hz: a
    random-phase multisine with a component every 1/record_s Hz over the
    band, of amplitude √(2·G(f)·Δf)."""
    period = record_s * fs_hz  # samples: the multisine repeats after record_s
    if abs(period - round(period)) > 1e-9 * period or 2 * road.band_hz[1] * record_s >= period:
        raise ValueError(f"record_s × fs_hz must be a whole number of samples above twice the band's top "
                         f"(got {record_s:g} s × {fs_hz:g} Hz)")
    df, period = 1.0 / record_s, round(period)
    m = np.arange(np.ceil(road.band_hz[0] / df), np.floor(road.band_hz[1] / df) + 1).astype(int)
    A = np.sqrt(2 * road.psd(m * df) * df)
    phase = np.random.default_rng(seed).uniform(0, 2 * np.pi, len(m))
    t = np.arange(int((settle_s + record_s) * fs_hz)) / fs_hz
    # Σ A·sin(2π m n/period + φ) over one period, summed by an inverse FFT, then
    # repeated: summing every component at every sample cost seconds (benchmarks/multisine.py)
    spectrum = np.zeros(period, dtype=complex)
    spectrum[m] = A * np.exp(1j * phase)
    return Multisine(t, np.resize(period * np.fft.ifft(spectrum).imag, len(t)), m * df, A, phase)


def time_domain_rms(model, values, road: Road, record_s: float = 40.0, settle_s: float = 10.0,
                    fs_hz: float = 1200.0, seed: int = 0) -> dict[str, float]:
    """The same RMS metrics from a time-domain simulation on a generated road of
    the class (``multisine``), simulated from rest for settle_s + record_s
    seconds (BDF2, fs_hz samples a second); statistics over the last record_s."""
    sine = multisine(road, record_s, settle_s, fs_hz, seed)
    t, xr = sine.t, sine.xr
    response = quarter_car_response(model, parameter_vector(model, values), [(1.0 / fs_hz, xr)])
    keep = t >= settle_s
    x1, x2, a1 = (np.array(response[k]).ravel()[keep] for k in ("x1", "x2", "a1"))
    rms = lambda y: float(np.sqrt(np.mean((y - y.mean()) ** 2)))  # noqa: E731
    return {"body_acceleration_rms_m_s2": rms(a1), "tyre_load_rms_N": rms(values["k2r"] * (x2 - xr[keep])),
            "suspension_travel_rms_m": rms(x2 - x1)}
