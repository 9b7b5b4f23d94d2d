"""The min–max on the continuous frequency, by exchange.

The NLP (``problem.NLP``) sees the objective band, the travel range and the
harshness band only at grid points, so its optimum can sit in the gaps: a
lightly damped peak between two points is invisible to it. This is a
semi-infinite program, and the exchange method solves it: after a solve,
find every local maximum of the objective metric and of each constrained
quantity on the dense grid, refined on the continuous frequency
(``verify`` → ``peaks``); add those above the NLP's level (the epigraph
value, or the limit), with a neighbour on each side, to the NLP's rows;
re-solve warm from the current point; repeat until the continuous peak
equals the NLP's epigraph value and every constraint holds, both to
``EXCHANGE_RTOL`` (relative, on the magnitudes).

The added rows live in ``SLOTS`` parametric slots per grid of one NLP built
once per study, so no iteration rebuilds a CasADi graph or an IPOPT instance.
For aggregates that are not a max (``sum``, ``road_rms``) the objective has no
peak to exchange: converged then means the quadrature, i.e. doubling the band
points changes the objective at the design by < ``EXCHANGE_RTOL``; the band is
doubled (and the NLP rebuilt) until it does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .problem import NLP
from .verify import Verification, aggregate, verify

#: the exchange has converged when gaps and excesses are below this (relative)
EXCHANGE_RTOL = 1e-6
MAX_EXCHANGE_ITERATIONS = 12
#: peaks within this fraction below the NLP's level are added too (near-active)
ADD_NEAR = 1e-3
#: each added peak's neighbours, relative frequency offset
NEIGHBOUR = 2e-4
#: parametric rows per grid in the exchange NLP (doubled when full)
SLOTS = 24
MAX_BAND_POINTS = 5000


@dataclass
class ExchangeResult:
    """A design after the exchange, with the evidence that it converged."""

    x: np.ndarray
    z: np.ndarray
    verification: Verification
    converged: bool
    iterations: int
    #: (continuous peak − NLP epigraph value)/peak, or the quadrature's change on doubling
    objective_gap: float
    #: per constraint: (converged maximum − limit)/limit (≤ 0 holds)
    constraint_excess: dict[str, float]
    #: frequencies (Hz) the exchange added, per grid
    added_hz: dict[str, list[float]]
    #: points per grid at the end (grid + added)
    grid_points: dict[str, int]
    statuses: list[str] = field(default_factory=list)
    #: per iteration, the frequencies (Hz) it added, per grid
    rounds: list[dict[str, list[float]]] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"converged": self.converged, "iterations": self.iterations,
                "objective_gap_relative": self.objective_gap,
                "constraint_excess_relative": self.constraint_excess,
                "tolerance_relative": EXCHANGE_RTOL, "added_hz": self.added_hz,
                "grid_points": self.grid_points, "ipopt_statuses": self.statuses}


class Exchange:
    """The exchange for one study's NLP; ``run`` refines one design (a
    multistart's basin representative). The slot NLP is built on first use
    and reused for every design."""

    def __init__(self, nlp: NLP, optimiser_points: int):
        self.nlp = nlp
        self.optimiser_points = optimiser_points
        self._slot_nlp: NLP | None = None

    def slot_nlp(self, band_hz: np.ndarray | None = None, slots: int = SLOTS) -> NLP:
        base = self.nlp
        band = base.band_hz if band_hz is None else band_hz
        nlp = self._slot_nlp
        if nlp is None or nlp.slots < slots or len(nlp.band_hz) != len(band):
            nlp = NLP(base.fns, band, base.travel_hz, base.baseline_peak, base.screen_iterations,
                      base.harshness_hz, base.linear_solver, slots=slots)
            self._slot_nlp = nlp
        return nlp

    def _gaps(self, nlp: NLP, ver: Verification, t: float | None, x: np.ndarray) -> tuple[float, dict[str, float]]:
        study = nlp.fns.study
        if nlp.epigraph:
            level = math.sqrt(max(t, 0.0)) * nlp.baseline_peak
            gap = (ver.objective_value - level) / ver.objective_value
        else:
            gap = self._quadrature_change(nlp, x)
        excess = {}
        if "travel ratio" in ver.peaks and study.travel_limit is not None:
            excess["travel ratio"] = ver.peaks["travel ratio"].max / study.travel_limit - 1
        if "harshness" in ver.peaks:
            excess["harshness"] = ver.peaks["harshness"].max / (1 + study.harshness_epsilon) - 1
        if ver.rod_area_ratio is not None and study.rod_area_k is not None:
            excess["rod area"] = ver.rod_area_ratio / study.rod_area_k - 1
        for name, v in ver.validity.items():
            excess[f"validity: {name}"] = -v
        return gap, excess

    @staticmethod
    def _converged(gap: float, ver: Verification) -> bool:
        """The NLP's value is the continuous one, and verification finds every
        constraint met (the one test of "satisfied", ``verify.FEASIBILITY_RTOL``)."""
        return gap <= EXCHANGE_RTOL and ver.feasible

    @staticmethod
    def _doubled(nlp: NLP, f: np.ndarray) -> np.ndarray:
        """The band with its midpoints added (geometric ones on a road's log grid)."""
        mid = np.sqrt(f[1:] * f[:-1]) if nlp.road_scale is not None else (f[1:] + f[:-1]) / 2
        return np.sort(np.concatenate([f, mid]))

    @classmethod
    def _quadrature_change(cls, nlp: NLP, x: np.ndarray, f: np.ndarray | None = None) -> float:
        """Relative change of the objective's quadrature over band points f (the
        NLP's by default) at the design x when the points are doubled."""
        f = nlp.band_hz if f is None else f
        f2 = cls._doubled(nlp, f)
        study = nlp.fns.study
        y1 = nlp.fns.evaluate(x, f).magnitude(study.objective.metric)
        y2 = nlp.fns.evaluate(x, f2).magnitude(study.objective.metric)
        a1, a2 = aggregate(y1, f, study), aggregate(y2, f2, study)
        return abs(a2 - a1) / abs(a2)

    @classmethod
    def _converged_band(cls, nlp: NLP, x: np.ndarray) -> np.ndarray | None:
        """The first doubling of the NLP's band whose quadrature at x no longer
        changes on doubling (found by evaluation, so that the NLP is rebuilt
        once), or None beyond ``MAX_BAND_POINTS``."""
        f = cls._doubled(nlp, nlp.band_hz)
        while cls._quadrature_change(nlp, x, f) > EXCHANGE_RTOL:
            f = cls._doubled(nlp, f)
            if len(f) > MAX_BAND_POINTS:
                return None
        return f

    def run(self, result: dict) -> ExchangeResult:
        """Exchange from a finished solve of the study NLP (``NLP.solve``'s result)."""
        base = self.nlp
        fns = base.fns
        nlp = self.slot_nlp()
        state = nlp.warm_from(base, result["warm"])
        x, z = result["x"], result["z"]
        t = float(result["warm"]["x"][-1]) if base.epigraph else None
        ver = verify(fns, x, self.optimiser_points, physics=False)
        added: dict[str, list[float]] = {label: [] for label in ("objective band", "travel ratio", "harshness")
                                         if label in nlp.slot_params}
        statuses: list[str] = []
        rounds: list[dict[str, list[float]]] = []
        gap, excess = self._gaps(nlp, ver, t, x)
        iterations = 0
        while iterations < MAX_EXCHANGE_ITERATIONS and not self._converged(gap, ver):
            changed = False
            if not nlp.epigraph and gap > EXCHANGE_RTOL:  # refine the quadrature
                band = self._converged_band(nlp, x)  # None: not within MAX_BAND_POINTS at this design
                if band is not None:
                    old, nlp = nlp, self.slot_nlp(band)
                    state = nlp.warm_from(old, state)
                    changed = True
            this_round = {}
            for label, freqs in self._new_points(nlp, ver, t).items():
                have = np.asarray(added[label])
                fresh = [q for q in freqs if not np.any(np.abs(have - q) <= 1e-12 * q)]
                added[label] += fresh
                if fresh:
                    this_round[label] = fresh
                changed |= bool(fresh)
            if not changed:
                break  # nothing left to add: what gap remains is IPOPT's tolerance, not the grid's
            need = max((len(v) for v in added.values()), default=0)
            if need > nlp.slots:
                old = nlp
                nlp = self.slot_nlp(nlp.band_hz, slots=2 ** math.ceil(math.log2(need)))
                state = self._carry(nlp, old, state)
            if nlp.epigraph:  # start feasible for the band rows just added
                state["x"][-1] = max(state["x"][-1], (ver.objective_value / nlp.baseline_peak) ** 2)
            r = nlp.solve(warm=state, stage="exchange", points={k: np.asarray(v) for k, v in added.items() if v})
            iterations += 1
            statuses.append(r["status"])
            rounds.append(this_round)
            state = r["warm"]
            x, z = r["x"], r["z"]
            t = float(state["x"][-1]) if nlp.epigraph else None
            ver = verify(fns, x, self.optimiser_points, physics=False)
            gap, excess = self._gaps(nlp, ver, t, x)
        converged = self._converged(gap, ver)
        ver = verify(fns, x, self.optimiser_points)
        sizes = {"objective band": len(nlp.band_hz) + len(added.get("objective band", []))}
        if nlp.travel_hz is not None:
            sizes["travel ratio"] = len(nlp.travel_hz) + len(added.get("travel ratio", []))
        if nlp.harshness_hz is not None and "harshness" in nlp.slot_params:
            sizes["harshness"] = len(nlp.harshness_hz) + len(added.get("harshness", []))
        return ExchangeResult(np.asarray(x), np.asarray(z), ver, converged, iterations, gap, excess,
                              added, sizes, statuses, rounds)

    def _new_points(self, nlp: NLP, ver: Verification, t: float | None) -> dict[str, list[float]]:
        """Peaks at or near the NLP's level, each with its two neighbours."""
        study = nlp.fns.study
        levels = {}
        if nlp.epigraph:
            levels["objective band"] = math.sqrt(max(t, 0.0)) * nlp.baseline_peak
        if "travel ratio" in nlp.slot_params:
            levels["travel ratio"] = study.travel_limit
        if "harshness" in nlp.slot_params:
            levels["harshness"] = 1 + study.harshness_epsilon
        out = {}
        for label, level in levels.items():
            peaks = ver.peaks.get(label)
            if peaks is None:
                continue
            lo, hi = self._range(nlp, label)
            centre = peaks.above(level * (1 - ADD_NEAR))
            pts = np.concatenate([centre, centre * (1 - NEIGHBOUR), centre * (1 + NEIGHBOUR)])
            out[label] = sorted(float(q) for q in np.clip(pts, lo, hi))
        return out

    @staticmethod
    def _range(nlp: NLP, label: str) -> tuple[float, float]:
        grid = {"objective band": nlp.band_hz, "travel ratio": nlp.travel_hz, "harshness": nlp.harshness_hz}[label]
        return float(grid[0]), float(grid[-1])

    @staticmethod
    def _carry(new: NLP, old: NLP, state: dict) -> dict:
        """``old``'s primal–dual point on ``new`` (same grids, more slots): grid
        rows map one to one; the slots' multipliers start at zero."""
        lam = np.zeros(len(new.lbg))
        for label, (start, n_rows, _) in old.blocks.items():
            if label.endswith("+"):
                continue
            mine = new.blocks[label][0]
            lam[mine:mine + n_rows] = state["lam_g"][start:start + n_rows]
        return {"x": state["x"].copy(), "lam_x": state["lam_x"], "lam_g": lam}
