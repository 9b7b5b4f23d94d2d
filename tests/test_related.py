"""campaign.related.optimise_related: related studies seed each other pass
after pass until no optimum improves, and a study whose seeds are those of
its last run is not run again (a run is a function of its study and seeds)."""

from dataclasses import dataclass

from dampopt.campaign.related import Relation, optimise_related, seeds


@dataclass(frozen=True)
class Toy:
    """A study whose optimum is its own value or the best of the optima it is seeded with."""

    name: str
    value: float
    given: tuple = ()

    def seeded(self, points):
        return Toy(self.name, self.value, tuple(tuple(sorted(p.items())) for p in points))


def toy_run(calls):
    def run(study):
        calls.append(study.name)
        best = min([study.value] + [dict(p)["v"] for p in study.given])
        return best, {"v": best}, None
    return run


def rerun_every_pass(studies, relations, run, passes=10):
    """The loop without skipping: every study run in every pass."""
    results = {}
    for n_pass in range(1, passes + 1):
        improved = []
        optima = {n: r[1] for n, r in results.items()}
        for name, study in studies.items():
            out = run(study.seeded(seeds(name, relations, optima)))
            if name not in results or out[0] < results[name][0] * (1 - 1e-9):
                improved.append(name)
            results[name] = out
            optima[name] = out[1]
        if n_pass > 1 and not improved:
            break
    return results


def test_unchanged_seeds_are_not_run_again_and_the_optima_are_those_of_rerunning_every_study():
    studies = {n: Toy(n, v) for n, v in (("a", 3.0), ("b", 2.0), ("c", 1.0))}
    relations = [Relation(strict="a", relaxed="b", what="a -> b"), Relation(strict="b", relaxed="c", what="b -> c")]
    calls, every = [], []
    got = optimise_related(studies, relations, toy_run(calls))
    want = rerun_every_pass(studies, relations, toy_run(every))
    assert got == want and {n: r[0] for n, r in got.items()} == {"a": 1.0, "b": 1.0, "c": 1.0}
    # c's best reaches a through b over two passes; then only studies whose seeds changed run
    assert calls == ["a", "b", "c", "a", "b", "c", "a", "b"] and len(every) == 12
