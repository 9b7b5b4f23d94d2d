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
from dataclasses import dataclass, field, replace

import numpy as np

from ..study import MAX_BAND_POINTS
from .problem import NLP, Rows, Solve, WarmState
from .verify import Verification, verify

#: the exchange has converged when gaps and excesses are below this (relative)
EXCHANGE_RTOL = 1e-6
MAX_EXCHANGE_ITERATIONS = 12
#: peaks within this fraction below the NLP's level are added too (near-active)
ADD_NEAR = 1e-3
#: each added peak's neighbours, relative frequency offset
NEIGHBOUR = 2e-4
#: parametric rows per grid in the exchange NLP at the start of a run
SLOTS = 24
#: a rebuilt slot NLP gets ROOM times the slots (at least ROOM × SLOTS on a
#: refined band): a large band's NLP, slow to build and derive, is then rarely
#: built twice (modelA_road's refined band, docs/benchmarks.md)
ROOM = 4


@dataclass(kw_only=True)
class Exchanged:
    """A design after the exchange, with the evidence that it converged."""

    x: np.ndarray
    z: np.ndarray
    verification: Verification
    converged: bool
    iterations: int
    #: (continuous peak − NLP epigraph value)/peak (the largest case's under a weighted mean), or the
    #: quadrature's change on doubling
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
                "constraint_excess_relative": {str(k): v for k, v in self.constraint_excess.items()},
                "tolerance_relative": EXCHANGE_RTOL, "added_hz": {str(k): v for k, v in self.added_hz.items()},
                "grid_points": {str(k): n for k, n in self.grid_points.items()}, "ipopt_statuses": self.statuses}


class Exchange:
    """The exchange for one study's NLP; ``run`` refines one design (a
    multistart's basin representative). Each slot NLP (a band and a number
    of slots) is built on first use and reused; every run starts on the
    study's band with ``SLOTS`` slots, so that a design's exchange does not
    depend on which designs were exchanged before it."""

    def __init__(self, nlp: NLP, optimiser_points: int):
        self.nlp = nlp
        self.optimiser_points = optimiser_points

    def slot_nlp(self, band_hz: np.ndarray | None = None, slots: int = SLOTS) -> NLP:
        """The NLP on ``band_hz`` (Hz; default the study's band) with ``slots`` slots per grid."""
        base = self.nlp
        band = base.band_hz if band_hz is None else np.asarray(band_hz)
        key = (band.tobytes(), slots)
        if key not in base.shared:  # built once per structure (``NLP.shared``), viewed for this study
            base.shared[key] = NLP(base.fns, band, base.grids, base.baseline_peak, base.screen_iterations,
                                    base.linear_solver, slots=slots, compile=base.compile_slots,
                                    case_peaks=base.case_peaks, chunked=len(band) > len(base.band_hz))
        return base.shared[key].for_study(base.fns)

    def _gaps(self, nlp: NLP, ver: Verification, t: list[float] | None, x: np.ndarray) -> tuple[float, dict[str, float]]:
        """(the objective's gap, each constraint's excess) at design x; ``t``:
        the NLP's epigraph level of each case (``NLP.case_levels``), None when it has no epigraph."""
        study = nlp.fns.study
        if t is not None and nlp.weights is None:  # the worst case's: one level
            level = math.sqrt(max(t[0], 0.0)) * nlp.baseline_peak
            gap = (ver.objective_value - level) / ver.objective_value
        elif t is not None:  # a weighted mean: each case's continuous ratio against its own level
            gap = max((r - math.sqrt(max(tc, 0.0))) / r for r, tc in zip(ver.ratios.values(), t))
        else:
            gap = self._quadrature_change(nlp, x)
        excess = {c.label: c.excess(ver.measured[c.quantity.key]) for c in study.constraints}
        for name, v in ver.validity.items():
            excess[f"{Rows.VALIDITY}: {name}"] = -v
        return gap, excess

    @staticmethod
    def _converged(gap: float, ver: Verification) -> bool:
        """The NLP's value is the continuous one, and verification finds every
        constraint met (the one test of "satisfied", ``verify.FEASIBILITY_RTOL``)."""
        return gap <= EXCHANGE_RTOL and ver.feasible

    @classmethod
    def _quadrature_change(cls, nlp: NLP, x: np.ndarray, f: np.ndarray | None = None) -> float:
        """Relative change of the objective's quadrature over band points f (the
        NLP's by default) at the design x when the points are doubled."""
        f = nlp.band_hz if f is None else f
        obj = nlp.quadrature
        f2 = obj.doubled(f)
        y1 = nlp.fns.evaluate(x, f).magnitude(obj.metric)
        y2 = nlp.fns.evaluate(x, f2).magnitude(obj.metric)
        a1, a2 = obj.value(y1, f), obj.value(y2, f2)
        return abs(a2 - a1) / abs(a2)

    @classmethod
    def _converged_band(cls, nlp: NLP, x: np.ndarray) -> np.ndarray | None:
        """The first doubling of the NLP's band whose quadrature at x no longer
        changes on doubling (found by evaluation, so that the NLP is rebuilt
        once), or None beyond ``MAX_BAND_POINTS``."""
        doubled = nlp.quadrature.doubled
        f = doubled(nlp.band_hz)
        while cls._quadrature_change(nlp, x, f) > EXCHANGE_RTOL:
            f = doubled(f)
            if len(f) > MAX_BAND_POINTS:
                return None
        return f

    def run(self, result: Solve) -> Exchanged:
        """Exchange from a finished solve of the study NLP."""
        base = self.nlp
        fns = base.fns
        nlp = self.slot_nlp()
        state = nlp.warm_from(base, result.warm)
        x, z = result.x, result.z
        t = base.case_levels(result.warm.x) if base.epigraph else None
        ver = verify(fns, x, self.optimiser_points, physics=False)
        added: dict[str, list[float]] = {kind: [] for kind in nlp.slot_params}
        statuses: list[str] = []
        rounds: list[dict[str, list[float]]] = []
        gap, excess = self._gaps(nlp, ver, t, x)
        iterations = 0
        while iterations < MAX_EXCHANGE_ITERATIONS and not self._converged(gap, ver):
            changed = False
            if not nlp.epigraph and gap > EXCHANGE_RTOL:  # refine the quadrature
                band = self._converged_band(nlp, x)  # None: not within MAX_BAND_POINTS at this design
                if band is not None:
                    old, nlp = nlp, self.slot_nlp(band, slots=max(nlp.slots, ROOM * SLOTS))
                    state = nlp.warm_from(old, state)
                    changed = True
            this_round = {}
            for kind, freqs in self._new_points(nlp, ver, t).items():
                have = np.asarray(added[kind])
                fresh = [q for q in freqs if not np.any(np.abs(have - q) <= 1e-12 * q)]
                added[kind] += fresh
                if fresh:
                    this_round[kind] = fresh
                changed |= bool(fresh)
            if not changed:
                break  # nothing left to add: what gap remains is IPOPT's tolerance, not the grid's
            need = max((len(v) for v in added.values()), default=0)
            if need > nlp.slots:
                old = nlp
                nlp = self.slot_nlp(nlp.band_hz, slots=max(ROOM * nlp.slots, need))
                state = self._carry(nlp, old, state)
            if nlp.epigraph:  # start feasible for the band rows just added: each case's continuous peak
                ratios = list(ver.ratios.values()) or [ver.objective_value / nlp.baseline_peak]
                state = replace(state, x=nlp.lifted(state.x, [r ** 2 for r in ratios]))
            r = nlp.solve(warm=state, stage="exchange", points={k: np.asarray(v) for k, v in added.items() if v})
            iterations += 1
            statuses.append(r.status)
            rounds.append(this_round)
            state = r.warm
            x, z = r.x, r.z
            t = nlp.case_levels(state.x) if nlp.epigraph else None
            ver = verify(fns, x, self.optimiser_points, physics=False)
            gap, excess = self._gaps(nlp, ver, t, x)
        converged = self._converged(gap, ver)
        ver = verify(fns, x, self.optimiser_points, partial=ver)  # ver is of this x: completed, not redone
        sizes = {k: len(nlp.band_hz if k in nlp.band_kinds else nlp.required_block(k).grid) + len(added.get(k, []))
                 for k in nlp.slot_params}
        return Exchanged(x=np.asarray(x), z=np.asarray(z), verification=ver, converged=converged, iterations=iterations, objective_gap=gap, constraint_excess=excess,
                              added_hz=added, grid_points=sizes, statuses=statuses, rounds=rounds)

    def _new_points(self, nlp: NLP, ver: Verification, t: list[float] | None) -> dict[str, list[float]]:
        """Peaks at or near the NLP's level (``t``: each case's epigraph level, None
        without one; each constraint's limit), each with its two neighbours."""
        levels: dict[str, float] = {}
        if t is not None:  # each case's band rows at its epigraph level in its own scale
            levels.update({kind: math.sqrt(max(tc, 0.0)) * peak
                           for kind, peak, tc in zip(nlp.band_kinds, nlp.case_peaks, t)})
        levels.update({kind: c.limit for c in nlp.fns.study.gridded() for kind in
                       (cf.case.label(c.label) for cf in nlp.fns.cases) if kind in nlp.slot_params})
        out: dict[str, list[float]] = {}
        for kind, level in levels.items():
            peaks = ver.peaks.get(kind)
            if peaks is None:
                continue
            grid = nlp.required_block(kind).grid
            centre = peaks.above(level * (1 - ADD_NEAR))
            pts = np.concatenate([centre, centre * (1 - NEIGHBOUR), centre * (1 + NEIGHBOUR)])
            out[kind] = sorted(float(q) for q in np.clip(pts, grid[0], grid[-1]))
        return out

    @staticmethod
    def _carry(new: NLP, old: NLP, state: WarmState) -> WarmState:
        """``old``'s primal–dual point on ``new`` (same grids, more slots): grid
        rows map one to one; the slots' multipliers start at zero."""
        lam = np.zeros(len(new.lbg))
        for b in old.blocks:
            if not b.slot:
                mine = new.required_block(b.kind)
                lam[mine.start:mine.start + b.rows] = state.lam_g[b.span]
        return WarmState(state.x.copy(), state.lam_x, lam)
