"""Evidence about the global search: distinct local optima, the share of the
space in basins not yet seen, and when the search may stop.

A basin is a local optimum as the finished starts see it: the same objective
and the same active set of constraints (``NLP.active_set``), not the same
point, since flat directions (a locked decoupler's mass) leave one optimum's
starts at many points. Starts are grouped on the NLP's grid to
``GRID_RTOL``; the representatives of the basins near the best are then
exchanged, and basins whose converged objectives agree to ``BASIN_RTOL``
(1e-6) with the same active set are merged (``rank``).

What the sample says about basins not yet seen is Boender and Rinnooy Kan's
Bayesian estimate (Boender, C. G. E., Rinnooy Kan, A. H. G., "Bayesian
stopping rules for multistart global optimization methods", Mathematical
Programming 37 (1987) 59–80): after n independent uniform starts that found
w distinct basins, the posterior expectation of the total relative size of
the regions of attraction not yet seen (the expected unseen *share of the
space*, kept in result.json as ``unseen_probability``) is

    w (w + 1) / (n (n − 1)),

and the posterior expected number of basins is w (n − 1)/(n − w − 2)
(n ≥ w + 3). That share is not the chance that a better design exists: with
one basin in 16 starts it is 0.8 %, yet 16 starts miss a basin of 1 % of the
space 85 % of the time. So a search is conclusive only when, besides that
share being at most ``UNSEEN_LIMIT``, its sample would have seen a basin of
``DETECT_SHARE`` of the space with ``DETECT_PROBABILITY``:
1 − (1 − DETECT_SHARE)^n ≥ DETECT_PROBABILITY, n ≥ ``DETECT_STARTS`` (299).
Both assume uniform, independent starts each run to its local optimum, so
they are computed on the multistart's unscreened sample only (the screened
survivors are selected, not drawn). The runner draws that sample in batches
and stops when the search is conclusive or its budget is spent
(``SearchStop``).
"""

from __future__ import annotations

import enum

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Iterable

from .multistart import Origin, StartRecord

if TYPE_CHECKING:
    from .exchange import Exchanged

#: the same optimum after the exchange: objectives within this (relative), same active set
BASIN_RTOL = 1e-6
#: the same optimum before it, on the NLP's grid: IPOPT's tol (1e-6, on the
#: optimality error) leaves the starts of one degenerate optimum up to ~1e-5
#: apart in objective (Model A's "decoupler off": 4.53301 … 4.53307)
GRID_RTOL = 1e-4
#: above this expected unseen share (Boender–Rinnooy Kan) the search is not conclusive
UNSEEN_LIMIT = 0.05
#: a conclusive sample would have seen a basin of this share of the space …
DETECT_SHARE = 0.01
#: … with this probability
DETECT_PROBABILITY = 0.95
#: the smallest such sample: 1 − (1 − DETECT_SHARE)^n ≥ DETECT_PROBABILITY (299)
DETECT_STARTS = math.ceil(math.log(1 - DETECT_PROBABILITY) / math.log(1 - DETECT_SHARE))
#: the rule, as result.json and the summary state it
RULE = (f"conclusive when the independent sample would have seen a basin of {100 * DETECT_SHARE:g} % of the "
        f"space with {100 * DETECT_PROBABILITY:g} % probability (1 - (1 - {DETECT_SHARE:g})^n >= "
        f"{DETECT_PROBABILITY:g}: n >= {DETECT_STARTS} finished feasible starts) and the Boender-Rinnooy Kan "
        f"expected unseen share w(w+1)/(n(n-1)) is at most {100 * UNSEEN_LIMIT:g} %")
#: basins whose objective is within this of the best are exchanged and ranked
EXCHANGE_WITHIN = 0.01


def _by_objective(r: StartRecord) -> tuple[float, int]:
    return r.objective, r.index


@dataclass(kw_only=True)
class Basin:
    """A distinct local optimum: its objective, active set and starts."""

    objective: float
    active: tuple[str, ...]
    records: list[StartRecord] = field(default_factory=list)
    #: the exchange from the representative (basins within EXCHANGE_WITHIN of the best)
    exchanged: "Exchanged | None" = None

    @property
    def converged_objective(self) -> float | None:
        """The objective after the exchange, on the continuous frequency."""
        return None if self.exchanged is None else self.exchanged.verification.objective_value

    @property
    def representative(self) -> StartRecord:
        """The start with the lowest objective, the lowest start index among
        equals: a function of the records, not of the order they came in."""
        return min(self.records, key=_by_objective)

    @property
    def starts(self) -> int:
        return len(self.records)

    def count(self, origin: "Origin") -> int:
        return sum(1 for r in self.records if r.origin is origin)


def group(records: Iterable[StartRecord], rtol: float = GRID_RTOL) -> list[Basin]:
    """Basins of the successful, feasible starts, best first. Starts are
    taken in order of objective (then start index, so that the basins do not
    depend on the order the records come in, e.g. the order starts finished
    in); a start joins the basin of its active set whose objective is within
    ``rtol`` of its own."""
    basins: list[Basin] = []
    for r in sorted((r for r in records if r.feasible), key=_by_objective):
        for b in basins:
            if b.active == r.active and abs(r.objective - b.objective) <= rtol * abs(b.objective):
                b.records.append(r)
                break
        else:
            basins.append(Basin(objective=r.objective, active=r.active, records=[r]))
    return basins


def rank(basins: list[Basin], rtol: float = BASIN_RTOL) -> list[Basin]:
    """Basins after the exchange: the exchanged ones first, converged and
    feasible before the others, by their converged objective, then the rest
    as they were; exchanged basins that reached the same converged objective
    (within ``rtol``) and active set are merged into one."""
    def key(b: Basin):
        ex = b.exchanged
        if ex is None:
            return (2, b.objective)
        return (0 if ex.converged and ex.verification.feasible else 1, ex.verification.objective_value)

    def same(m: Basin, b: Basin) -> bool:
        """Both exchanged, to the same converged objective (within ``rtol``) and active set."""
        mo, bo = m.converged_objective, b.converged_objective
        return mo is not None and bo is not None and m.active == b.active and abs(mo - bo) <= rtol * abs(mo)

    merged: list[Basin] = []
    for b in sorted(basins, key=key):
        twin = next((m for m in merged if same(m, b)), None)
        if twin is None:
            merged.append(b)
        else:
            twin.records += b.records
    return merged


def meets_rule(n: int, unseen_share: float, share: float, probability: float, limit: float) -> bool:
    """The rule: n independent finished starts would have seen a basin of
    ``share`` of the space with ``probability``, and the expected unseen
    share is at most ``limit`` (``SearchEvidence.conclusive`` with this
    module's constants; ``Result.load`` with a document's own)."""
    return 1 - (1 - share) ** n >= probability and unseen_share <= limit


@dataclass(frozen=True)
class SearchEvidence:
    """What an independent sample of n finished starts in w basins says (the
    rule: ``RULE``)."""

    n: int
    w: int

    @property
    def unseen_probability(self) -> float:
        """Boender–Rinnooy Kan's posterior expected share of the space in
        basins not yet seen (a share, not a probability that a better design
        exists; the name is result.json's contract), 1 where the sample is
        too small to say anything."""
        if self.n < 2 or self.w == 0:
            return 1.0
        return min(1.0, self.w * (self.w + 1) / (self.n * (self.n - 1)))

    @property
    def expected_basins(self) -> float | None:
        """Posterior expected number of basins (None for n < w + 3)."""
        return self.w * (self.n - 1) / (self.n - self.w - 2) if self.n >= self.w + 3 else None

    @property
    def seen_probability(self) -> float:
        """The probability that the sample would have seen a basin of
        ``DETECT_SHARE`` of the space: 1 − (1 − DETECT_SHARE)^n."""
        return 1 - (1 - DETECT_SHARE) ** self.n

    @property
    def detectable_share(self) -> float:
        """The smallest share of the space a basin must have for the sample to
        have seen it with ``DETECT_PROBABILITY``: 1 − (1 − DETECT_PROBABILITY)^(1/n)."""
        return 1 - (1 - DETECT_PROBABILITY) ** (1 / self.n) if self.n else 1.0

    @property
    def conclusive(self) -> bool:
        return meets_rule(self.n, self.unseen_probability, DETECT_SHARE, DETECT_PROBABILITY, UNSEEN_LIMIT)

    def starts_needed(self) -> int:
        """The smallest sample at which w basins would be conclusive."""
        n = max(self.n, 2, DETECT_STARTS)
        while self.w * (self.w + 1) / (n * (n - 1)) > UNSEEN_LIMIT:
            n += 1
        return n

    @classmethod
    def of(cls, basins: list[Basin], origin: "Origin") -> "SearchEvidence":
        """The evidence of the starts of one ``origin`` (the unscreened sample);
        failed starts are not samples of a basin and are left out."""
        n = sum(b.count(origin) for b in basins)
        return cls(n, sum(1 for b in basins if b.count(origin)))

    def to_dict(self) -> dict:
        return {"estimator": "Boender & Rinnooy Kan (1987), posterior expected unseen share w(w+1)/(n(n-1))",
                "sample": "unscreened starts", "sample_starts": self.n, "sample_basins": self.w,
                "unseen_probability": self.unseen_probability, "expected_basins": self.expected_basins,
                "limit": UNSEEN_LIMIT, "conclusive": self.conclusive,
                "sample_starts_needed": self.starts_needed(), "rule": RULE, "detect_share": DETECT_SHARE,
                "detect_probability": DETECT_PROBABILITY, "seen_probability": self.seen_probability,
                "detectable_share": self.detectable_share}


class StopReason(enum.StrEnum):
    """Why the batched unscreened sample stopped (result.json's ``search.stop.reason``)."""

    RULE_MET = "rule met"          # the search was conclusive
    BUDGET_SPENT = "budget spent"  # ``budget`` starts had run


@dataclass(kw_only=True, frozen=True)
class SearchStop:
    """Where the batched unscreened sample stopped: after ``batches`` batches
    of ``batch`` starts, and why (``StopReason``)."""

    batch: int
    budget: int
    batches: int
    reason: StopReason

    def to_dict(self) -> dict:
        return {"batch": self.batch, "budget": self.budget, "batches": self.batches, "reason": self.reason}
