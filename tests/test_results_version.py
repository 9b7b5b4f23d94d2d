"""The guard of RESULTS_VERSION (src/dampopt/campaign/versioning.py), which enters
every sweep case's key: a small evaluated study's key numbers, recorded to 6
significant digits in tests/data/results_fingerprint.json with the version
they were recorded under. Numbers that change while the version stays are a
failure: a sweep store would serve the old numbers as current.

Re-record (after bumping RESULTS_VERSION):

    PYTHONPATH=src python3 tests/test_results_version.py --record
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RECORD = ROOT / "tests" / "data" / "results_fingerprint.json"
STUDY = ROOT / "configs" / "modelA.yaml"
RERECORD = "PYTHONPATH=src python3 tests/test_results_version.py --record"


def fingerprint() -> dict[str, float]:
    """configs/modelA.yaml evaluated at the thesis optimum (no optimisation,
    a fraction of a second): the numbers a sweep case reports."""
    from dampopt import load_study, summarise
    from dampopt.optimise import runner
    from dampopt.config.params import load_params

    study = load_study(STUDY)
    r = summarise(runner.evaluate(study, load_params("thesis", study))).to_dict()
    numbers = {"objective.value": r["objective"]["value"],
               "objective.baseline_value": r["objective"]["baseline_value"],
               **{f"improvement_pct.{m}": v for m, v in r["improvement_pct"].items()},
               "harshness.value": r["harshness"]["value"], "harshness.at_hz": r["harshness"]["at_hz"],
               "constraints.travel_ratio_max": r["constraints"]["travel_ratio_max"],
               "constraints.travel_ratio_at_hz": r["constraints"]["travel_ratio_at_hz"],
               "constraints.rod_area_ratio": r["constraints"]["rod_area_ratio"],
               "passive.min_grounded_damping_Ns_per_m": r["passive"]["min_grounded_damping_Ns_per_m"],
               "parameters.Rh": r["parameters"]["Rh"], "parameters.k12": r["parameters"]["k12"]}
    return {k: float(f"{v:.6g}") for k, v in numbers.items()}


def record() -> None:
    from dampopt.campaign.versioning import RESULTS_VERSION

    RECORD.parent.mkdir(exist_ok=True)
    RECORD.write_text(json.dumps({"results_version": RESULTS_VERSION, "study": STUDY.relative_to(ROOT).as_posix(),
                                  "params": "thesis", "numbers": fingerprint()}, indent=1) + "\n")
    print(f"recorded {RECORD.relative_to(ROOT)} under RESULTS_VERSION {RESULTS_VERSION}")


def test_numbers_unchanged_or_results_version_bumped():
    from dampopt.campaign.versioning import RESULTS_VERSION

    recorded = json.loads(RECORD.read_text())
    if recorded["results_version"] != RESULTS_VERSION:
        pytest.fail(f"RESULTS_VERSION is {RESULTS_VERSION} but {RECORD.name} was recorded under "
                    f"{recorded['results_version']}: re-record it with `{RERECORD}`")
    now = fingerprint()
    changed = {k: (v, now.get(k)) for k, v in recorded["numbers"].items()
               if now.get(k) is None or now[k] != pytest.approx(v, rel=1e-5, abs=1e-12)}
    assert not changed, (
        f"the numbers a case produces changed ({', '.join(f'{k}: {a:g} -> {b}' for k, (a, b) in changed.items())}) "
        f"while RESULTS_VERSION stayed {RESULTS_VERSION}: bump RESULTS_VERSION in src/dampopt/campaign/versioning.py "
        f"(else sweep stores hand back results computed by the old numerics as current), then re-record with "
        f"`{RERECORD}`")
    assert set(now) == set(recorded["numbers"]), f"the fingerprint's fields changed: re-record with `{RERECORD}`"


if __name__ == "__main__":
    if sys.argv[1:] != ["--record"]:
        sys.exit(f"usage: {RERECORD}")
    record()
