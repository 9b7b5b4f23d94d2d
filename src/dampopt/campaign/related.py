"""Related studies and the monotonicity they promise.

``configs/related.yaml`` lists pairs of studies with the same objective where
one (``relaxed``) loosens a bound of the other (``strict``), or states the
same problem another way (``equal``). Relaxing a bound can never make the
optimum worse, so a pair whose optima say otherwise shows a search that
missed a basin. Campaigns seed each study with the optima of its related
studies from the same run (``seeds``), both ways, and then check every pair
(``violations``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Protocol, Self, TypeVar

from ..config.errors import validate
from ..config.schema import RelatedConfig
from ..config.yamlfile import read_yaml_file


class Seedable(Protocol):
    """A study that can be given extra initial points (``dampopt.Study``, or the domain study)."""

    def seeded(self, points: list[Mapping[str, float]]) -> Self: ...


S = TypeVar("S", bound=Seedable)

#: relaxed may exceed strict by this much (relative) before it is a violation
MONOTONICITY_RTOL = 1e-6
#: seeded passes over the studies until no optimum improves
MAX_PASSES = 4


@dataclass(kw_only=True, frozen=True)
class Relation:
    """``relaxed`` loosens a bound of ``strict`` (config stems under configs/)."""

    strict: str
    relaxed: str
    what: str
    equal: bool = False

    def violation(self, objectives: Mapping[str, float]) -> str | None:
        """Why the pair's optima break monotonicity, or None."""
        s, r = objectives[self.strict], objectives[self.relaxed]
        if r > s * (1 + MONOTONICITY_RTOL):
            return f"{self.relaxed} ({self.what}) reached {r:.7g}, worse than {self.strict}'s {s:.7g}"
        if self.equal and s > r * (1 + MONOTONICITY_RTOL):
            return f"{self.strict} reached {s:.7g}, worse than the same problem {self.relaxed}'s {r:.7g}"
        return None


def load_relations(path: str | Path) -> list[Relation]:
    """The pairs of a relations file (schema ``RelatedConfig``); ConfigError naming the key on bad input."""
    spec = validate(RelatedConfig, read_yaml_file(path, "related"), path)
    return [Relation(strict=p.strict, relaxed=p.relaxed, what=p.what, equal=p.equal) for p in spec.pairs]


def partners(name: str, relations: list[Relation]) -> list[str]:
    """The studies related to ``name``, either way."""
    return [r.relaxed if r.strict == name else r.strict for r in relations if name in (r.strict, r.relaxed)]


def seeds(name: str, relations: list[Relation], optima: Mapping[str, Mapping[str, Any]]) -> list[Mapping[str, float]]:
    """The parameters of the related studies' optima that are known (from the
    same campaign run), as initial points for ``name``."""
    return [dict(optima[p]) for p in partners(name, relations) if p in optima]


def violations(relations: list[Relation], objectives: Mapping[str, float]) -> list[str]:
    return [v for r in relations if r.strict in objectives and r.relaxed in objectives
            and (v := r.violation(objectives)) is not None]


def optimise_related(studies: Mapping[str, S], relations: list[Relation],
                     run: Callable[[S], tuple[float, dict[str, float], Any]],
                     log: Callable[[str], None] = lambda line: None) -> dict[str, tuple[float, dict[str, float], Any]]:
    """Optimise every study, each seeded with the optima its related studies
    have reached so far in this run (``seeds``), pass after pass until no
    optimum improves (at most ``MAX_PASSES``). ``run`` optimises one study and
    returns (objective, tuned values, anything else); returns those by name.
    A study whose seeds are those of its last run is not run again: a run
    gives the same optimum from the same study and seeds."""
    results: dict[str, tuple[float, dict[str, float], Any]] = {}
    given: dict[str, list[Mapping[str, float]]] = {}  # the seeds of each study's last run
    for n_pass in range(1, MAX_PASSES + 1):
        improved, ran = [], 0
        optima = {name: r[1] for name, r in results.items()}
        for name, study in studies.items():
            now = seeds(name, relations, optima)
            if given.get(name) == now:
                continue
            given[name], ran = now, ran + 1
            out = run(study.seeded(now))
            if name not in results or out[0] < results[name][0] * (1 - 1e-9):
                improved.append(name)
            results[name] = out
            optima[name] = out[1]
        log(f"pass {n_pass}: {ran} of {len(studies)} studies run (the others' seeds unchanged), "
            f"{len(improved)} optima improved ({', '.join(improved)})")
        if n_pass > 1 and not improved:
            break
    return results
