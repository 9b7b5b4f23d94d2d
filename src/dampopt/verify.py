"""Re-evaluation of a design the way a reviewer would.

Every reported number comes from here: a dense grid (≥ 20× the optimiser's
points and ≥ 10 000 over the grid range), constraints re-checked on it, and
two physical checks over wider bands:

* ``harshness``: max |D_modified(jω)| / |D_baseline(jω)| over the study's
  harshness band (30–150 Hz by default), with D = Z22, the dynamic stiffness
  the wheel sees (thesis Fig. 1-1); for a design whose ports include the
  spring k12 (the external mount), the baseline is k12 + b12·s;
* ``passive``: the absorber never delivers power over 0.01–1000 Hz. With
  forces applied *on* the absorber f = G·X, G = [[−Z11, −Z12], [Z21, Z22]],
  the mean power it absorbs is (ω/2)·Xᴴ·[(G − Gᴴ)/2j]·X, so passivity is
  λ_min((G − Gᴴ)/2j) ≥ 0 at every ω (one port: Im D ≥ 0). The value reported
  is λ_min/ω, in N·s/m (a damping).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .problem import BaselineResponse, StudyFunctions, band_grid, road_weights

MIN_DENSE_POINTS = 10_000
DENSE_FACTOR = 20
TOLERANCE = 0.005  # a constraint may exceed its limit by 0.5 % on the dense grid
HARSHNESS_POINTS = 2001
PASSIVITY_BAND_HZ = (0.01, 1000.0)
PASSIVITY_POINTS = 4001


@dataclass
class Verification:
    freqs_hz: np.ndarray
    modified: dict[str, np.ndarray]
    baseline: dict[str, np.ndarray]
    improvement_pct: dict[str, float]
    objective_value: float
    baseline_value: float
    travel_max: float | None
    travel_at_hz: float | None
    rod_area_ratio: float | None
    harshness: dict
    passive: dict
    derived: dict[str, float]
    violations: list[str] = field(default_factory=list)
    #: per grid constraint ("travel", "harshness"): frequencies where it is exceeded, worst first
    worst_hz: dict[str, list[float]] = field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        return not self.violations


def dense_grid(fns: StudyFunctions, optimiser_points: int) -> np.ndarray:
    s = fns.study
    n = max(MIN_DENSE_POINTS, DENSE_FACTOR * optimiser_points)
    edges = (s.objective.band_hz,) + ((s.travel_range_hz,) if s.travel_range_hz else ())
    return band_grid(*s.grid_range_hz, n, edges)


def aggregate(values: np.ndarray, freqs_hz: np.ndarray, study) -> float:
    """The objective over band samples: peak |H| for max, mean |H|^power for
    sum, the RMS √∫|H|²G df on the study's ISO 8608 road for road_rms."""
    obj = study.objective
    if obj.aggregate == "max":
        return float(np.max(values))
    if obj.aggregate == "road_rms":
        return float(np.sqrt(np.sum(road_weights(freqs_hz, study) * values**2)))
    return float(np.mean(values ** obj.power))


def _local_maxima(f: np.ndarray, y: np.ndarray, above: float, most: int = 20) -> list[float]:
    """Frequencies of local maxima of y exceeding ``above``, worst first."""
    idx = [i for i in range(len(y)) if y[i] > above
           and (i == 0 or y[i] >= y[i - 1]) and (i == len(y) - 1 or y[i] >= y[i + 1])]
    idx.sort(key=lambda i: -y[i])
    return [float(f[i]) for i in idx[:most]]


def _passivity(Z: np.ndarray, freqs: np.ndarray) -> dict:
    w = 2 * np.pi * freqs
    G = np.moveaxis(np.array([[-Z[0, 0], -Z[0, 1]], [Z[1, 0], Z[1, 1]]]), -1, 0)  # N×2×2
    lam = np.linalg.eigvalsh((G - np.conj(np.swapaxes(G, 1, 2))) / 2j) / w[:, None]
    # a one-port absorber always has a zero eigenvalue (the rigid-body mode), so
    # λ_min is judged against the size of the matrix, not against exactly zero
    lam_min = lam[:, 0]
    i = int(np.argmin(lam_min))
    ok = bool(np.all(lam_min >= -1e-9 * np.abs(lam).max(axis=1)))
    damping = Z[1, 1].imag / w  # what the wheel sees with the chassis grounded
    k = int(np.argmin(damping))
    return {"passive": ok, "band_hz": list(PASSIVITY_BAND_HZ), "points": len(freqs),
            "worst_hz": float(freqs[i]), "worst_eigenvalue_Ns_per_m": float(lam_min[i]),
            "min_grounded_damping_Ns_per_m": float(damping[k]), "min_grounded_damping_at_hz": float(freqs[k])}


def verify(fns: StudyFunctions, x: np.ndarray, optimiser_points: int) -> Verification:
    study = fns.study
    base = BaselineResponse(study)
    f = dense_grid(fns, optimiser_points)
    mod, bas = fns.evaluate(x, f), base.evaluate(f)
    lo, hi = study.objective.band_hz
    band = (f >= lo) & (f <= hi)
    improvement = {m: 100.0 * (1.0 - mod[m][band].max() / bas[m][band].max()) for m in fns.metrics}
    obj = study.objective
    value = aggregate(mod[obj.metric][band], f[band], study)
    base_value = aggregate(bas[obj.metric][band], f[band], study)

    violations, worst = [], {}
    travel_max = travel_at = None
    if fns.has_travel:
        rng = study.travel_range_hz or study.grid_range_hz
        sel = (f >= rng[0]) & (f <= rng[1])
        tr = mod["travel"][sel]
        k = int(np.argmax(tr))
        travel_max, travel_at = float(tr[k]), float(f[sel][k])
        if study.travel_limit is not None and travel_max > study.travel_limit * (1 + TOLERANCE):
            violations.append(f"travel ratio {travel_max:.4f} > {study.travel_limit:g} at {travel_at:.3f} Hz")
            worst["travel"] = _local_maxima(f[sel], tr, study.travel_limit)
    values = dict(study.values)
    values.update(dict(zip(fns.names, map(float, x))))
    rod = values["Ar"] / values["Ap"] if {"Ar", "Ap"} <= set(values) else None
    if study.rod_area_k is not None and rod is not None and rod > study.rod_area_k * (1 + TOLERANCE):
        violations.append(f"rod area ratio {rod:.4f} > {study.rod_area_k:g}")
    derived = fns.derived_values(x)
    for name, v in derived.items():
        if name.startswith("validity: ") and v < -1e-9:
            violations.append(f"{name[10:]} fails ({v:.3g})")

    fh = np.geomspace(*study.harshness_band_hz, HARSHNESS_POINTS)
    ratio = np.abs(fns.evaluate(x, fh)["Z"][1, 1]) / np.abs(base.evaluate(fh)["Z"][1, 1])
    j = int(np.argmax(ratio))
    eps = study.harshness_epsilon
    harshness = {"value": float(ratio[j]), "at_hz": float(fh[j]), "band_hz": list(study.harshness_band_hz),
                 "points": len(fh), "limit": None if eps is None else 1 + eps}
    if eps is not None and ratio[j] > (1 + eps) * (1 + TOLERANCE):
        violations.append(f"harshness {ratio[j]:.4f} > {1 + eps:g} at {fh[j]:.1f} Hz")
        worst["harshness"] = _local_maxima(fh, ratio, 1 + eps)
    fp = np.geomspace(*PASSIVITY_BAND_HZ, PASSIVITY_POINTS)
    passive = _passivity(fns.evaluate(x, fp)["Z"], fp)
    return Verification(f, mod, bas, improvement, value, base_value, travel_max, travel_at, rod,
                        harshness, passive, derived, violations, worst)
