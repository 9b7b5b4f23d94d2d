"""Campaign: robust designs over vehicle cases against the nominal optimum and the thesis design.

    python studies/robust.py [--out results/robust]

For each robust config (``cases:``), optimises it and the same study on the
nominal vehicle alone, then evaluates three designs on the robust study's
cases: the robust optimum, the nominal optimum and the thesis design (Table
4-1's, the config's ``reference.optimum``). report.md gives each design's
worst case (its ratio of peak to the baseline's peak, as an improvement) and
the constraints it violates in which case; each run's folder holds its
result.json and plots.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from dampopt import Study
from dampopt.results.output import campaign_folder, replace_files

sys.path.insert(0, str(Path(__file__).resolve().parent))
from script import run  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = [ROOT / "configs/modelA_robust.yaml", ROOT / "configs/modelA_robust_free.yaml",
           ROOT / "configs/modelA_robust_mean.yaml"]


def nominal(study: Study) -> Study:
    """The same study on the nominal vehicle alone."""
    config = {k: v for k, v in study.config.items() if k != "cases"}
    config["study"] = f"{study.name}_nominal"
    return Study(config, study.path)


def row(label: str, r) -> str:
    cases = r.cases
    worst = next(c for c in cases.list if c.name == cases.worst)
    where: dict[str, list[str]] = {}  # each violation and the cases it is in (an absorber's is in all)
    for c in cases.list:
        for v in c.violations:
            where.setdefault(v, []).append(c.name)
    broken = [f"{v} ({'every case' if len(names) == len(cases.list) else ', '.join(names)})"
              for v, names in where.items()]
    return (f"| {label} | {100 * (1 - worst.ratio):.2f} % | {cases.worst} | "
            f"{100 * (1 - cases.weighted_mean_ratio):.2f} % | "
            f"{min(100 * (1 - c.ratio) for c in cases.list if c.name == 'nominal'):.2f} % | "
            f"{'none' if not broken else '<br>'.join(broken)} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "results/robust"))
    args = ap.parse_args()
    studies = [Study.from_yaml(cfg) for cfg in CONFIGS]  # every config checked before anything is written
    names = [n for s in studies for n in (s.name, nominal(s).name)]
    out = campaign_folder(args.out, names, shlex.join(["python", *sys.argv]))
    lines = ["# Robust designs over vehicle cases", "",
             "Regenerate with `python studies/robust.py`. Each robust study minimises the worst case's peak "
             "wheel-ground relative position over 12–16 Hz, each case's divided by its own baseline's peak "
             "(modelA_robust_mean: the weighted mean of those ratios, 100·(1 − mean) its improvement), "
             "with |XL/δ| ≤ 2 and Ar ≤ 5/8·Ap in every case (the Table 4-1 bounds). Three designs evaluated on "
             "the same cases: the robust optimum, the optimum of the same study on the nominal vehicle alone, "
             "and the thesis design (Table 4-1). Improvement = 100·(1 − peak/baseline peak).", ""]
    for study in studies:
        robust = study.run(out / study.name)
        alone = nominal(study).run(out / f"{study.name}_nominal")
        designs = [("robust optimum", robust.parameters), ("nominal optimum", alone.parameters),
                   ("thesis design (Table 4-1)", "thesis")]
        cases = ", ".join(f"{c.name}" for c in robust.cases.list)
        lines += [f"## {study.name} ({robust.vehicle} vehicle; cases: {cases})", "",
                  "| design | worst-case improvement | worst case | weighted-mean improvement | nominal-case improvement "
                  "| constraints violated |",
                  "|---|---|---|---|---|---|"]
        for label, params in designs:
            r = robust if label == "robust optimum" else study.evaluate(
                params if isinstance(params, str) else {k: params[k] for k in robust.tuned})
            lines.append(row(label, r))
            print(f"{study.name}: {label}: objective {r.objective.value:.6f} ({r.cases.aggregate} of the cases' ratios)",
                  flush=True)
        lines += ["", f"Plots: [{study.name}]({study.name}/relative_position.png) (every case, baselines dashed); "
                  f"the nominal optimum's run: [{study.name}_nominal]({study.name}_nominal/).", ""]
    replace_files(out, lambda into: (into / "report.md").write_text("\n".join(lines)))
    print(f"wrote {out / 'report.md'}")


if __name__ == "__main__":
    run(main)
