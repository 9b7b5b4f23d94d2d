"""Compare every committed result.json with the same file at an earlier commit.

A refactoring must not move a number: run the campaigns (or any commands that
rewrite ``results/``), then

    python studies/compare_results.py --base REV [--rtol 1e-8] [--param-rtol 1e-4]

prints, for each result.json present at REV, the relative change of its
objective value, the largest relative change of its tuned parameters, and
whether its verdicts (constraints satisfied, exchange converged, passive,
fair) are the same; exit status 1 if any objective moved by more than
``rtol``, any verdict changed, or a parameter moved by more than
``param-rtol`` while its objective moved too. The parameter check is gated
by the objective: a parameter that moves while the objective stays within
``rtol`` moved along a flat direction of the optimum (a locked decoupler's
mass, a compliance whose effect is negligible beside a stiffness), which is
listed with the parameters that moved, not counted as a difference; 2 on
bad input.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def verdicts(r: dict) -> dict[str, object]:
    ex = r["verification"].get("exchange") or {}
    return {"satisfied": r["constraints"]["satisfied"], "converged": ex.get("converged"),
            "passive": r["passive"]["passive"], "fair": r.get("fair")}


def relative(a: float, b: float) -> float:
    return abs(a - b) / max(abs(a), abs(b), 1e-300)


def at(rev: str, path: str) -> dict:
    return json.loads(subprocess.run(["git", "show", f"{rev}:{path}"], cwd=ROOT, check=True,
                                     capture_output=True, text=True).stdout)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, help="the commit to compare with")
    ap.add_argument("--rtol", type=float, default=1e-8, help="allowed relative change of an objective")
    ap.add_argument("--param-rtol", type=float, default=1e-4,
                    help="allowed relative change of a tuned parameter where the objective moved")
    args = ap.parse_args(argv)
    listed = subprocess.run(["git", "ls-tree", "-r", "--name-only", args.base, "results"], cwd=ROOT,
                            capture_output=True, text=True)
    if listed.returncode:
        print(f"compare_results: --base {args.base}: not a commit of this repository", file=sys.stderr)
        return 2
    files = [p for p in listed.stdout.split() if p.endswith("result.json")]
    worst, bad, flat = 0.0, [], []
    print(f"{'result':<58} {'objective':>10} {'params':>10}  verdicts")
    for path in files:
        old = at(args.base, path)
        if not (ROOT / path).exists():
            bad.append(f"{path}: missing now")
            print(f"{path:<58} {'missing':>10}")
            continue
        new = json.loads((ROOT / path).read_text())
        d_obj = relative(old["objective"]["value"], new["objective"]["value"])
        moved = {k: relative(old["parameters"][k], new["parameters"].get(k, float("nan")))
                 for k in old.get("tuned", old["parameters"])}
        d_par = max(moved.values(), default=0.0)
        same = verdicts(old) == verdicts(new)
        worst = max(worst, d_obj)
        beyond = {k: d for k, d in moved.items() if not d <= args.param_rtol}
        if d_obj > args.rtol or not same:
            bad.append(f"{path}: objective {d_obj:.1e}" + ("" if same else f", verdicts {verdicts(old)} -> "
                                                          f"{verdicts(new)}")
                       + "".join(f", {k} {d:.1e}" for k, d in beyond.items()))
        elif beyond:
            flat.append(f"{path}: " + ", ".join(f"{k} {d:.1e}" for k, d in beyond.items())
                        + f" with the objective within {d_obj:.1e}")
        print(f"{path:<58} {d_obj:>10.1e} {d_par:>10.1e}  {'same' if same else 'CHANGED'}")
    print(f"\n{len(files)} result.json files, largest objective change {worst:.1e} (allowed {args.rtol:g}); "
          f"{len(bad)} differ" + "".join(f"\n  {b}" for b in bad))
    if flat:
        print(f"{len(flat)} moved along a flat direction (parameters beyond {args.param_rtol:g}, objective within "
              f"{args.rtol:g}):" + "".join(f"\n  {f}" for f in flat))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
