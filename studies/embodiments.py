"""Campaign: Model A and embodiments C-I on the Table 4-1 study.

    python studies/embodiments.py [--out results/embodiments]

Optimises every config in configs/embodiments/ (and configs/modelA.yaml),
writes each result folder, a log-log dynamic-stiffness plot over
0.01-10^4 Hz against the baseline (cf. thesis Figs. 4-43 to 4-46), and
report.md comparing the shapes with what the thesis says of them.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from dampopt import Study  # noqa: E402
from dampopt.results.output import campaign_folder, replace_files  # noqa: E402
from dampopt.physics.response import port_response  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = [ROOT / "configs/modelA.yaml"] + sorted((ROOT / "configs/embodiments").glob("*.yaml"))
FREQS = np.geomspace(0.01, 1e4, 2000)
#: what the thesis says of each shape (Section 4.6, Figs. 4-43 to 4-46), and a test
#: of |D|/|D_baseline| over FREQS for it; C, D, G are not plotted in the thesis
DIP = "a drop in dynamic stiffness over a frequency range, then back to the baseline"
THESIS = {
    "modelE": (DIP + " (Fig. 4-43)", "dip"),
    "modelF": (DIP + " (Fig. 4-44)", "dip"),
    "modelH": (DIP + " (Fig. 4-45)", "dip"),
    "modelI": ("a low dynamic stiffness at all higher frequencies (Fig. 4-46)", "low"),
}


def has_shape(ratio: np.ndarray, kind: str) -> bool:
    if kind == "dip":  # at least 10 % below the baseline somewhere, within 5 % of it at 10 kHz
        return bool(ratio.min() < 0.9 and abs(ratio[-1] - 1) < 0.05)
    return bool(ratio[FREQS >= 100].max() < 0.5)  # "low at all higher frequencies": below half from 100 Hz


#: measured caveats, stated in the report next to the numbers they explain
CAVEATS = {
    "modelE": lambda res: (f"The decoupler's travel is {res['constraints']['travel_ratio_max']:.2f} "
                           + ("(its limit 2 is not active), so the gain comes from"
                              if res['constraints']['travel_ratio_max'] < 1.99 else
                              "(at its limit 2); beyond Model A's 11.9 % the gain comes from")
                           + " the dividing-piston mass mB on the gas spring acting as a tuned mass, whose own "
                           "travel no thesis constraint limits."),
    "modelF": lambda res: ("Within the Table 4-1 bounds the decoupler on the top chamber always diverts flow "
                           "past the orifice, so this layout cannot reach the baseline's wheel control."),
    "modelI": lambda res: ("The upper gas spring (kT <= 10^4 N/m) makes the top chamber compliant enough that "
                           "flow bypasses the orifice at wheel hop: the damping collapses there, which is the "
                           "'low dynamic stiffness at all higher frequencies' the thesis notes."),
}


def shape(ratio: np.ndarray) -> str:
    """Describe |D|/|D_baseline| over FREQS in words, from the numbers."""
    i = int(np.argmin(ratio))
    end = ratio[-1]
    tail = ("returns to the baseline" if abs(end - 1) < 0.05
            else f"stays at {end:.2f}× the baseline" if end < 1 else f"ends {end:.2f}× above the baseline")
    return f"lowest {ratio[i]:.2f}× the baseline at {FREQS[i]:.3g} Hz; at 10 kHz it {tail}"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "results/embodiments"))
    args = ap.parse_args()
    apis = [Study.from_yaml(cfg) for cfg in CONFIGS]  # every config checked before anything is written
    # refused unless its own, unchanged; its manifest records this command
    out = campaign_folder(args.out, [api.name for api in apis], shlex.join(["python", *sys.argv]))
    rows = []
    for api in apis:
        study = api.spec
        res = api.run(out / study.name).to_dict()
        values = res["parameters"]
        defaults = {**study.values, **{q.name: q.default for q in study.model.parameters}}
        defaults = {k: float(v) for k, v in study.resolved(defaults).items()}
        D = np.abs(port_response(study.model, values, FREQS)[0][1, 1])
        D_def = np.abs(port_response(study.model, defaults, FREQS)[0][1, 1])
        D_base = np.abs(2j * np.pi * FREQS * values["b12"])
        fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=110)
        ax.loglog(FREQS, D_base, color="0.35", lw=1.4, label="Baseline")
        ax.loglog(FREQS, D, color="C0", lw=1.6, label="Modified (optimum)")
        ax.loglog(FREQS, D_def, color="C2", lw=1.2, ls="--", label="Modified (model defaults)")
        ax.set_xlabel("Frequency (Hz)")
        ax.set_ylabel("|F2/X2| (N/m)")
        ax.set_title(f"{study.model.title}: dynamic stiffness", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        replace_files(out / study.name, lambda into: fig.savefig(into / "stiffness_loglog.png"))
        plt.close(fig)
        words = f"at the optimum, {shape(D / D_base)}; at the model defaults, {shape(D_def / D_base)}"
        if study.name in THESIS:
            text, kind = THESIS[study.name]
            seen = [label for label, r in (("the optimum", D / D_base), ("the defaults", D_def / D_base))
                    if has_shape(r, kind)]
            words += (f". The thesis shows {text}; ours shows it at {' and '.join(seen)}" if seen else
                      f". The thesis shows {text}; ours does not, at the optimum or the defaults (its "
                      f"parameters for those plots are not printed, and ours are tuned for wheel hop)")
        if study.name in CAVEATS:
            words += ". " + CAVEATS[study.name](res)
        rows.append((study, res, words))
        print(f"{study.name}: {res['improvement_pct']['relative_position']:.2f} %", flush=True)
    lines = ["# Model A and embodiments C–I on the Table 4-1 study", "",
             "Regenerate with `python studies/embodiments.py`. Every model: bounds of Table 4-1 (plus its own "
             "elements, see `configs/embodiments/`), peak wheel-ground relative position over 12–16 Hz, "
             "|XL/δ| ≤ 2, Ar ≤ 5/8·Ap, Rh by the quasi-static damping rule, the coil spring re-specified so "
             "that the static wheel rate stays k12, the min–max converged by exchange on the continuous "
             "frequency.", "",
             "| model | relative position | travel max | harshness (30–150 Hz) | passive | fair | exchange converged "
             "| basins | expected unseen share (BRK) | starts at best |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for study, res, _ in rows:
        c, ms, se = res["constraints"], res["multistart"], res["search"]
        fr = res["fairness"]
        lines.append(f"| {study.model.title} | {res['improvement_pct']['relative_position']:.2f} % | "
                     f"{c['travel_ratio_max']:.3f} | {res['harshness']['value']:.3f} | "
                     f"{'yes' if res['passive']['passive'] else 'no'} | "
                     f"{'yes' if fr['fair'] else 'no: ' + '; '.join(fr['reasons'])} | "
                     f"{'yes' if res['verification']['exchange']['converged'] else 'no'} | {len(res['basins'])} | "
                     f"{100 * se['unseen_probability']:.1f} %{'' if se['conclusive'] else ' (not conclusive)'} | "
                     f"{ms['at_best']}/{ms['starts']} |")
    lines += ["", "## Dynamic stiffness shapes (log–log, 0.01 Hz – 10 kHz)", "",
              "Each plot shows |F2/X2| at the study's optimum and at the model's default parameters (Table 4-1 "
              "optimum plus the embodiment's own elements) against the baseline b12·s. Ratios below are "
              "|D|/|D_baseline|.", ""]
    for study, _, words in rows:
        lines.append(f"* **{study.model.title}** ([plot]({study.name}/stiffness_loglog.png)): {words.rstrip('.')}.")
    replace_files(out, lambda into: (into / "report.md").write_text("\n".join(lines) + "\n"))
    print(f"wrote {out / 'report.md'}")


if __name__ == "__main__":
    from script import run

    run(main)
