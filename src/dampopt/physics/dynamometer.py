"""The damper characterisation on a dynamometer (thesis Section 4.4.5, Chapter 5).

At given parameter values: the force at peak velocity against the peak
velocity (F–v) of the linear model from the frequency response
(``timedomain.frequency_domain_fv``) and from a time-domain simulation of the
same rig (``timedomain.Dyno``), for each stroke amplitude; and, for a model
that declares its orifice term, the same rig with the four-zone nonlinear
orifice and with a speed-opened (semi-active) valve (``orifice``).
Computed here, before anything is written; ``results.characterisation``
saves and plots it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable, Mapping

import numpy as np

from ..models.base import Model
from .orifice import Orifice
from .timedomain import Dyno, NoSteadyState, frequency_domain_fv

#: stroke amplitudes (m), frequencies (Hz) and points of the linear F–v (Figs. 4-10, 4-11)
AMPLITUDES_M = (0.005, 0.010)
FREQ_RANGE_HZ = (1.0, 32.0)
POINTS = 32
#: the nonlinear F–v: up to ≈1.5 m/s at 5 mm, as Fig. 5-2
NONLINEAR_RANGE_HZ = (1.0, 48.0)
NONLINEAR_POINTS = 24
#: the semi-active valve's opening speed (m/s) when the study's orifice gives none
DEFAULT_OPENING_VELOCITY = 0.6


@dataclass(kw_only=True)
class DynoCurves:
    """F–v curves of one design on the rig (forces in N, velocities in m/s)."""

    amplitudes_m: tuple[float, ...]
    freq_range_hz: tuple[float, float]
    points: int
    #: per amplitude × frequency: velocity, force from the frequency and time
    #: domains, the baseline's b12·v, their relative difference
    linear: list[dict[str, float]]
    #: per frequency at the first amplitude: the four-zone orifice's and the
    #: semi-active valve's forces in compression and rebound, the control signal
    nonlinear: list[dict[str, float]] = field(default_factory=list)
    #: the orifice the nonlinear curves used (the semi-active one adds its opening)
    orifice: Orifice | None = None
    semi_active: Orifice | None = None
    #: why the time domain has no steady state (e.g. a non-passive model), or None
    time_domain_unstable: str | None = None
    #: why the nonlinear rig did not converge, or None
    nonlinear_unstable: str | None = None

    @property
    def max_relative_difference(self) -> float | None:
        """Time against frequency domain, the largest relative difference (None when unstable)."""
        return None if self.time_domain_unstable else max(r["relative_difference"] for r in self.linear)


def characterise(model: Model, values: Mapping[str, float], orifice: Orifice,
                 amplitudes_m: tuple[float, ...] = AMPLITUDES_M, freq_range_hz: tuple[float, float] = FREQ_RANGE_HZ,
                 points: int = POINTS, nonlinear_points: int = NONLINEAR_POINTS,
                 progress: Callable[[str], None] | None = None) -> DynoCurves:
    """The rig's F–v curves at ``values`` (every parameter, the normalised one
    included); ``progress`` is told each stage as it begins (the time domain
    takes seconds per amplitude)."""
    show = progress or (lambda stage: None)
    f_lo, f_hi = freq_range_hz
    freqs = np.linspace(f_lo, f_hi, points)
    dyno = Dyno(model, values)
    rows, unstable = [], None
    for i, a in enumerate(amplitudes_m):
        show(f"F-v at amplitude {a:g} m ({i + 1} of {len(amplitudes_m)}): {points} frequencies, "
             f"frequency and time domain")
        v, F_freq = frequency_domain_fv(model, values, a, freqs)
        try:
            _, F_time = dyno.force_at_peak_velocity(a, freqs)
        except NoSteadyState as err:  # e.g. the published Model B: it delivers power
            unstable, F_time = str(err), np.full_like(F_freq, np.nan)
        rows += [{"amplitude_m": a, "frequency_hz": float(f), "velocity_m_s": float(vi),
                  "force_frequency_domain_N": float(ff), "force_time_domain_N": float(ft),
                  "baseline_force_N": float(values["b12"] * vi),
                  "relative_difference": float(abs(ft - ff) / max(abs(ff), 1e-300))}
                 for f, vi, ff, ft in zip(freqs, v, F_freq, F_time)]
    curves = DynoCurves(amplitudes_m=tuple(amplitudes_m), freq_range_hz=(f_lo, f_hi), points=points, linear=rows, time_domain_unstable=unstable)
    if model.orifice_term is None or unstable is not None:
        return curves
    semi = replace(orifice, opening_velocity=orifice.opening_velocity or DEFAULT_OPENING_VELOCITY)
    a = amplitudes_m[0]
    f_nl = np.linspace(*NONLINEAR_RANGE_HZ, nonlinear_points)
    curves.orifice, curves.semi_active = orifice, semi
    show(f"nonlinear and semi-active orifices (Chapter 5) at {a:g} m: {nonlinear_points} frequencies")
    try:
        v, Fc, Fr = Dyno(model, values, orifice).force_at_peak_velocity(a, f_nl, rebound=True)
        _, Sc, Sr = Dyno(model, values, semi).force_at_peak_velocity(a, f_nl, rebound=True)
    except NoSteadyState as err:  # recorded, never a traceback: the linear results stand
        curves.nonlinear_unstable = str(err)
        return curves
    curves.nonlinear = [{"amplitude_m": a, "frequency_hz": float(f), "velocity_m_s": float(vi),
                         "baseline_compression_N": float(orifice.passive_force(vi)),
                         "baseline_rebound_N": float(orifice.passive_force(-vi)),
                         "modified_compression_N": float(c), "modified_rebound_N": float(r_),
                         "semi_active_compression_N": float(sc), "semi_active_rebound_N": float(sr),
                         "control_compression": float(semi.control(vi)), "control_rebound": float(semi.control(-vi))}
                        for f, vi, c, r_, sc, sr in zip(f_nl, v, Fc, Fr, Sc, Sr)]
    return curves
