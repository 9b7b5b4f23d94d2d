"""Campaign: every thesis table, at the thesis' parameters and optimised.

    python studies/reproduce_thesis.py [--out results/thesis]

For each thesis config it evaluates the thesis optimum (where the thesis
prints one) and optimises the study, writing both result folders (with their
plots) under OUT, then OUT/report.md: one table per thesis table (thesis
value | ours at the thesis' parameters | ours optimised | harshness) and a
sentence on each disagreement. Regenerate the committed report with this one
command; it takes several minutes on 2 cores.

The studies of ``configs/related.yaml`` (strict and relaxed versions of one
problem) seed each other: every study is optimised with the optima of its
related studies from this same run as extra starting points (both ways),
again until no optimum improves, and then every pair must be monotone
(relaxing a bound never gives a worse optimum, to 1e-6). A violation is a
failed campaign: the report says so and the script exits with status 1.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

from dampopt import Study
from dampopt.campaign.related import load_relations, optimise_related, violations
from dampopt.results.output import campaign_folder, replace_files

ROOT = Path(__file__).resolve().parents[1]
AGREE_PCT_POINTS = 0.1  # "reproduced" means within 0.1 percentage point


@dataclass(frozen=True)
class Table:
    number: str
    title: str
    config: str
    params_table: str | None  # the thesis table holding the optimum evaluated, if any
    note: str  # why ours differs, where it does (stated next to the numbers)


TABLES = [
    Table("3-5", "External design (free quarter car), Table 3-4 optimum", "external", "3-4",
          "The thesis stopped its optimiser by hand at a decoupler-to-road ratio near 10 (its optimum slightly "
          "exceeds 10); dampopt enforces |Xd/Xr| ≤ 10. The mount assembly's quasi-static damping is far above "
          "the baseline's b12 (line below) because of br = 100 000 kg/s as printed in Table 3-3, so this "
          "design is not compared at equal low-frequency damping; the tables reproduce with the printed value, "
          "so it is kept."),
    Table("3-5f", "External design with br fixed by the quasi-static damping rule (not in the thesis)",
          "external_fair", "3-4",
          "With the mount rubber damping br fixed so that the assembly keeps the baseline's quasi-static "
          "damping, the external design's wheel-control gain disappears: the thesis' improvement came from "
          "the extra low-frequency damping of the printed br."),
    Table("3-6", "External design, more decoupler travel, Table 3-7 optimum", "external_travel", "3-7",
          "The optimiser minimises relative position only; body acceleration follows from it."),
    Table("3-8", "External design, chassis grounded, Table 3-4 optimum", "external_grounded", "3-4",
          "Optimised under the same travel bound as Table 3-5."),
    Table("4-2", "Model A (Table 4-1 bounds and optimum)", "modelA", "4-1",
          "At the thesis' optimum dampopt gives slightly less than the thesis because Rh keeps the "
          "quasi-static damping at b12 exactly (Rh = b12/(Ap−Ar)² ignores the decoupler branch's own "
          "low-frequency damping and hands the absorber about 1 % extra). The thesis optimum is local "
          "(fmincon, one start)."),
    Table("4-3", "Model A, mL ≤ 1 kg", "modelA_mass", None,
          "The thesis prints no optimum for this case."),
    Table("4-4", "Model A, travel ratio ≤ 3", "modelA_travel", None,
          "The thesis prints no optimum for this case."),
    Table("4-5", "Model A, mL ≤ 1 kg and travel ratio ≤ 3", "modelA_relaxed", None,
          "The thesis prints no optimum for this case."),
    Table("4-7", "Model B as published (Table 4-6 optimum)", "modelB_published", "4-6",
          "Reproduced at the thesis' parameters with the published equations, but they are not passive: the "
          "orifice flow Q_h = −v_T runs from low to high pressure (a negative resistance), so the absorber "
          "delivers power at low frequency (its quasi-static damping, below, is negative). Optimised, the same "
          "equations exploit that negative damping, and their 'optimum' is not a physical absorber."),
    Table("4-7c", "Model B corrected (Table 4-6 bounds, harshness ≤ 1.01)", "modelB", "4-6",
          "With the sign error and the compliance corrected the equations are passive; at the thesis' "
          "parameters the soft decoupler lets fluid bypass the orifice and the absorber is far worse than the "
          "baseline. Optimised fairly (quasi-static damping b12, harshness ≤ 1.01 over 30-150 Hz), corrected "
          "Model B gains far less than the thesis reported: the thesis' gain came from the negative damping."),
    Table("4-8", "Model B corrected, mL ≤ 1 kg (harshness ≤ 1.01)", "modelB_relaxed", None,
          "The thesis' 24-26 % were computed with the published, non-passive equations (no optimum printed). "
          "The corrected, fair study gains far less."),
]


def fmt(x: float | None, digits: int = 2) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def cell(text: str) -> str:
    return text.replace("|", "\\|")  # a literal bar inside a Markdown table


def yes(flag: bool) -> str:
    return "yes" if flag else "**no**"


def fair(result: dict) -> str:
    f = result["fairness"]
    return "yes" if f["fair"] else "**no**: " + cell("; ".join(f["reasons"]))


def compare(ref: dict, at: dict | None, opt: dict) -> str:
    """Sentences on the differences, from the numbers."""
    out = []
    if at is not None:
        diffs = {m: at["improvement_pct"][m] - x for m, x in ref.items()}
        ok = all(abs(d) <= AGREE_PCT_POINTS for d in diffs.values())
        out.append(("Reproduced" if ok else "Not reproduced") + " at the thesis' parameters (ours − thesis: "
                   + ", ".join(f"{m.replace('_', ' ')} {d:+.2f}" for m, d in diffs.items()) + " points).")
    better = [m for m, x in ref.items() if opt["improvement_pct"][m] > x]
    worse = [m for m in ref if m not in better]
    if ref:
        out.append("Optimised, dampopt " + (f"beats the thesis on {', '.join(b.replace('_', ' ') for b in better)}"
                                             if better else "beats the thesis on nothing")
                   + (f" and is below it on {', '.join(w.replace('_', ' ') for w in worse)}." if worse else "."))
    qs = [f"{label} {r['quasi_static_damping_Ns_per_m']:.0f} N·s/m" for label, r in (("at thesis parameters", at),
                                                                                    ("optimised", opt)) if r]
    out.append(f"Quasi-static damping: {'; '.join(qs)} (baseline b12 = {opt['parameters']['b12']:g}).")
    return " ".join(out)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "results/thesis"))
    args = ap.parse_args()
    # every input first, so that a bad configs/related.yaml or config is refused before anything is written
    relations = load_relations(ROOT / "configs" / "related.yaml")
    names = list(dict.fromkeys([t.config for t in TABLES] + [n for r in relations for n in (r.strict, r.relaxed)]))
    studies = {n: Study.from_yaml(ROOT / "configs" / f"{n}.yaml") for n in names}
    folders = names + [f"{t.config}_thesis_parameters" for t in TABLES if t.params_table]
    # refused before the campaign starts unless its own, unchanged; its manifest records this command
    out = campaign_folder(args.out, folders, shlex.join(["python", *sys.argv]))
    lines = ["# dampopt against the thesis, table by table", "",
             "Regenerate with `python studies/reproduce_thesis.py`. Every number below is dampopt's, on the "
             "dense grid (10 002 frequencies over 0.1–30 Hz); 'at thesis parameters' evaluates the thesis' printed "
             "optimum (`dampopt evaluate CONFIG --params thesis`), 'optimised' runs the study (`dampopt run "
             "CONFIG`). Harshness is max |D|/|D_baseline| over 30–150 Hz; passive means the absorber never "
             f"delivers power over 0.01–1000 Hz. 'Reproduced' means within {AGREE_PCT_POINTS} percentage point.", ""]
    results = run_related(studies, relations, out)
    broken = violations(relations, {n: r["objective"]["value"] for n, r in results.items()})
    for tab in TABLES:
        study = studies[tab.config]
        reference = study.spec.reference
        ref = reference.get("improvement_pct", {})
        if tab.params_table:
            thesis = study.evaluate("thesis")
            thesis.save(out / f"{tab.config}_thesis_parameters")
            at = thesis.to_dict()
        else:
            at = None
        opt = results[tab.config]
        print(f"Table {tab.number}: done", flush=True)
        suffix = {"c": " (corrected equations)", "f": " (fair damping)"}.get(tab.number[3:], "")
        lines += [f"## Table {tab.number[:3]}{suffix}: "
                  f"{tab.title}", "", f"Config `configs/{tab.config}.yaml`"
                  + (f"; thesis parameters from Table {tab.params_table}." if tab.params_table else "."), "",
                  "| measure | thesis | ours at thesis parameters | ours optimised |", "|---|---|---|---|"]
        for m in ref or opt["improvement_pct"]:
            lines.append(f"| {m.replace('_', ' ')} improvement (%) | {fmt(ref.get(m), 1)} | "
                         f"{fmt(at['improvement_pct'][m]) if at else '–'} | {fmt(opt['improvement_pct'][m])} |")
        c_at, c_opt = (at or {}).get("constraints", {}), opt["constraints"]
        if c_opt["travel_ratio_max"] is not None:
            lim = c_opt["travel_ratio_limit"]
            lines.append(f"| travel ratio {cell(c_opt['travel_ratio_definition'].split(';')[0])} (limit {lim:g}) | "
                         f"{fmt(reference.get('travel_ratio_max'), 1)} | "
                         f"{fmt(c_at.get('travel_ratio_max'), 3)} | {fmt(c_opt['travel_ratio_max'], 3)} |")
        lines.append(f"| harshness | – | {fmt(at['harshness']['value'], 3) if at else '–'} | "
                     f"{fmt(opt['harshness']['value'], 3)} |")
        lines.append(f"| passive | – | {('yes' if at['passive']['passive'] else '**no**') if at else '–'} | "
                     f"{'yes' if opt['passive']['passive'] else '**no**'} |")
        lines.append(f"| fair (damping b12, static rate k12) | – | {fair(at) if at else '–'} | {fair(opt)} |")
        lines.append(f"| constraints met to 1e-6 (optimised: exchange converged) | – | {'–' if not at else yes(at['constraints']['satisfied'])} | "
                     f"{yes(opt['verification']['exchange']['converged'] and opt['constraints']['satisfied'])} |")
        if tab.params_table:
            lines += ["", f"Parameters (Table {tab.params_table} optimum against ours):", "",
                      "| parameter | thesis | ours optimised | unit |", "|---|---|---|---|"]
            for name in opt["tuned"]:
                lines.append(f"| {name} | {reference['optimum'][name]:.5g} | {opt['parameters'][name]:.5g} | "
                             f"{opt['units'][name]} |")
        plots = (f"[at thesis parameters]({tab.config}_thesis_parameters/) · " if at else "") + \
            f"[optimised]({tab.config}/)"
        lines += ["", compare(ref, at, opt), "", tab.note, "", f"Result folders with plots: {plots}.", ""]
    lines += ["## Related studies: relaxing a bound never gives a worse optimum", "",
              "Each pair of `configs/related.yaml`, optimised with the other's optimum (from this run) among its "
              "starting points; the relaxed study's objective must not exceed the strict one's by more than "
              "1e-6 (relative).", "",
              "| strict | relaxed | what is relaxed | strict objective | relaxed objective | monotone |",
              "|---|---|---|---|---|---|"]
    for r in relations:
        s_, r_ = results[r.strict]["objective"]["value"], results[r.relaxed]["objective"]["value"]
        lines.append(f"| {r.strict} | {r.relaxed} | {cell(r.what)} | {s_:.7g} | {r_:.7g} | "
                     f"{'no' if r.violation({r.strict: s_, r.relaxed: r_}) else 'yes'} |")
    lines += ["", ("**Campaign failed: " + "; ".join(broken) + ".**") if broken else
              "Every pair is monotone.", ""]
    replace_files(out, lambda into: (into / "report.md").write_text("\n".join(lines)))
    print(f"wrote {out / 'report.md'}")
    if broken:
        raise SystemExit("monotonicity violated: " + "; ".join(broken))


def run_related(studies: dict[str, Study], relations, out: Path) -> dict[str, dict]:
    """Every study optimised into OUT/<name>, seeded by its related studies
    (``dampopt.campaign.related.optimise_related``); their result.json contents by name."""
    def run(study: Study):
        res = study.run(out / study.path.stem).to_dict()
        return res["objective"]["value"], {t: res["parameters"][t] for t in res["tuned"]}, res

    done = optimise_related(studies, relations, run, log=lambda line: print(line, flush=True))
    return {n: r[2] for n, r in done.items()}


if __name__ == "__main__":
    from script import run

    run(main)
