"""The thesis workflow in Python: load Model A's study (thesis Section 4.4),
evaluate the thesis optimum (Table 4-1), optimise, compare the two with the
baseline damper, read the robustness sweep of that optimum (m2 and k2r ±20 %),
and save the results folder and a figure.

    python examples/thesis_workflow.py [OUT] [--quick]

``--quick`` runs a small multistart (the test suite runs it that way).
"""

import sys
from pathlib import Path

from matplotlib.figure import Figure

from dampopt import Study, Sweep

ROOT = Path(__file__).resolve().parents[1]


def main(out: Path, quick: bool) -> None:
    study = Study.from_yaml(ROOT / "configs" / "modelA.yaml")
    if quick:
        study = study.with_overrides({"multistart.starts": 4, "multistart.unscreened": 2,
                                      "multistart.tunnelling": 8})
    print(study)

    thesis = study.evaluate("thesis")  # the thesis' reported optimum, verified by dampopt
    best = study.optimise(workers=2, progress=False)
    print(f"objective (max |X2/Xr - 1| over 12-16 Hz): baseline {best.objective.baseline_value:.4f}, "
          f"thesis optimum {thesis.objective.value:.4f}, dampopt {best.objective.value:.4f}")
    for name, r in (("thesis", thesis), ("dampopt", best)):
        print(f"  {name:<8} improvement {r.improvement_pct['relative_position']:6.2f} %, "
              f"travel ratio {r.constraints.travel_ratio_max:.3f} (limit {r.constraints.travel_ratio_limit:g}), "
              f"verified {r.verified}, fair {r.fair}")
    print(f"  basins found: {len(best.basins)}; expected share of the space in unseen ones "
          f"{100 * best.search.unseen_probability:.1f} %, conclusive {best.search.conclusive}")

    # the committed sweep (`dampopt sweep configs/sweeps/modelA_robustness.yaml` computes it;
    # Sweep.from_yaml(...).run(out) does the same from Python)
    sweep = Sweep.load(ROOT / "results" / "sweeps" / "modelA_robustness")
    gains = [r["improvement_pct"] for r in sweep.table]
    print(f"  robustness of the thesis optimum: {min(gains):.2f} to {max(gains):.2f} % over "
          f"{len(gains)} cases of {', '.join(sweep.axes)}")

    fig = Figure(figsize=(15, 4), dpi=100)
    left, right, third = fig.subplots(1, 3)
    sweep.plot_improvement("fixed.m2", ax=third)
    best.plot("relative_position", ax=left)   # baseline and dampopt's optimum
    thesis.plot("travel", ax=right)
    best.plot("travel", ax=right)
    right.set_title("decoupler travel: thesis optimum vs dampopt", fontsize=10)
    fig.tight_layout()
    folder = best.save(out / "modelA")
    fig.savefig(out / "comparison.png")
    print(f"wrote {folder}/ and {out / 'comparison.png'}")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--quick"]
    main(Path(args[0]) if args else Path("example_output"), "--quick" in sys.argv)
