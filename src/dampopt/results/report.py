"""``result.json`` (a stable contract: keys are added, never renamed),
``starts.csv`` rows, and the human summary printed at the end of a run."""

from __future__ import annotations

import platform
import sys
from functools import cache
from importlib import metadata

import casadi
import numpy as np

from ..constraints import KINDS
from ..optimise import kkt
from ..optimise.basins import StopReason
from ..optimise.multistart import Origin, StartRecord
from ..optimise.runner import Outcome
from ..optimise.verify import FEASIBILITY_RTOL, VALIDITY_ATOL

#: the fairness rules hold when measured within this (relative)
FAIR_RTOL = 1e-6
#: result.json's schema: bumped when a key's meaning changes (keys are added, never renamed)
RESULT_SCHEMA_VERSION = 1


def versions(linear_solver: str = "auto") -> dict[str, str]:
    """Versions of what ran, and ``ipopt_linear_solver``: the KKT solver IPOPT
    factorizes with for the choice ``linear_solver`` (a study's, after
    ``--linear-solver``): ``arrow`` or ``mumps``."""
    return {**_installed(), "ipopt_linear_solver": kkt.resolve(linear_solver)}


@cache
def _installed() -> dict[str, str]:
    """The versions that do not change while a process runs, read once (a
    sweep records them for every case; the package metadata is read from disk)."""
    try:
        dampopt = metadata.version("dampopt")
    except metadata.PackageNotFoundError:
        dampopt = "not installed"
    return {"dampopt": dampopt, "casadi": casadi.__version__,  # type: ignore[attr-defined]  # (casadi's stubs omit it)
            "numpy": np.__version__, "python": sys.version.split()[0], "platform": platform.platform()}


def design_values(o: Outcome) -> tuple[dict[str, float], dict[str, str]]:
    """Every parameter of the reported design (the tuned values, the
    normalised resistance and the coil spring the fairness rules set) and its unit."""
    s, v = o.study, o.verification
    values = dict(s.values)
    values.update({name: float(x) for name, x in zip((t.name for t in s.tuned), o.x)})
    units = {name: q.unit for name, q in s.parameters.items()}
    if s.model.normalised:
        name = s.model.normalised.name
        values[name] = v.derived[name]
        units[name] = s.model.normalised.unit
    values["k12"] = v.derived["coil_spring"]  # the coil spring the design runs with (fairness rule)
    return values, units


def result_dict(o: Outcome, design: tuple[dict[str, float], dict[str, str]], road: dict, sizing: dict | None,
                events: dict | None = None) -> dict:
    """The result.json document of an outcome whose post-processing (the
    ``design`` values and units, ``road``, ``sizing``, a free vehicle's ``events``: see
    :mod:`dampopt.results.postprocess`) is done: arrangement only, no physics."""
    s, v = o.study, o.verification
    values, units = design
    ok = v.feasible
    fair = fairness(s, v.derived)
    sections = quantity_sections(s, v.measured)
    constraints = {
        **sections.pop("constraints", {}),
        "tolerance": FEASIBILITY_RTOL,
        "validity_tolerance": VALIDITY_ATOL,
        "satisfied": ok,
        "violations": [str(x) for x in v.violations],
        "violation_sizes": [x.to_dict() for x in v.violations],
    }
    records = o.records
    converged = sum(1 for r in records if r.feasible)
    multistart = {
        "starts": len(records), "candidates_screened": o.candidates,
        "screen_iterations": s.multistart.screen_iterations if o.candidates > len(records) else 0,
        "unscreened_starts": sum(1 for r in records if r.origin is Origin.UNSCREENED),
        "initial_points": sum(1 for r in records if r.origin is Origin.INITIAL),
        "tunnelling_starts": sum(1 for r in records if r.origin is Origin.TUNNELLING),
        "converged": converged, "at_best": o.at_best, "wall_s": round(o.wall_s, 3),
        "median_start_s": float(np.median([r.time_s for r in records])) if records else None,
        "workers": o.workers, "seed": s.multistart.seed,
    }
    reference = dict(s.reference)
    if "improvement_pct" in reference:
        reference["ours_minus_thesis_pct_points"] = {
            m: round(v.improvement_pct[m] - x, 3) for m, x in reference["improvement_pct"].items()}
    return {
        "schema_version": RESULT_SCHEMA_VERSION,
        "study": s.name,
        "model": s.model.name,
        "variant": s.model.variant,
        "model_title": s.model.title,
        "model_source": s.model.source,
        "mode": o.mode,
        "config": s.path,
        "study_config": s.canonical,
        "description": s.description,
        "vehicle": s.vehicle,
        "parameters": values,
        "units": units,
        "tuned": [t.name for t in s.tuned],
        "bounds": {t.name: {"lower": t.lower, "upper": t.upper, "scale": "log" if t.log else "linear"}
                   for t in s.tuned},
        "params_outside_bounds": outside_bounds(s.tuned, values),
        "objective": {"metric": s.objective.metric, "band_hz": list(s.objective.band_hz),
                      "aggregate": s.objective.aggregate, "power": s.objective.power,
                      "value": v.objective_value, "baseline_value": v.baseline_value},
        "improvement_pct": v.improvement_pct,
        "constraints": constraints,
        **sections,
        "passive": v.passive,
        "quasi_static_damping_Ns_per_m": v.derived["quasi_static_damping"],
        "fairness": fair,
        "fair": fair["fair"],
        "sizing": sizing,
        "road": road,
        **({"events": events} if events is not None else {}),
        "verification": {
            "grid_points": int(len(v.freqs_hz)),
            "grid_range_hz": list(s.grid.range_hz),
            "peaks_refined": "golden-section on the continuous frequency around every local maximum",
            "optimiser_grid": o.optimiser_grid,
            "exchange": o.exchange.to_dict() if o.exchange else None,
            "refinements_hz": o.exchange.rounds if o.exchange else [],
            "validity": v.validity,
        },
        **({"cases": cases_section(s, v)} if v.cases else {}),
        "multistart": multistart,
        "basins": [_basin(b, s) for b in o.basins],
        "search": None if o.evidence is None or o.stop is None else {
            **o.evidence.to_dict(), "stop": o.stop.to_dict(), "tunnelling": o.tunnelling},
        "reference": reference,
        "versions": versions(o.linear_solver or s.linear_solver),
    }


def event_lines(events: dict | None) -> list[str]:
    """One summary line per road event: the design's peaks and contact loss, the baseline's in brackets."""
    if events is None:
        return []
    if not events["valid"]:
        return ["  road events: not simulated (the absorber is not passive, so the vehicle need not be stable)"]
    lines = []
    for e in events["list"]:
        m, b = e["modified"], e["baseline"]

        def both(key: str, scale: float, unit: str, digits: str = ".4g") -> str:
            return f"{scale * m[key]:{digits}} {unit} ({scale * b[key]:{digits}})"
        travel = [f"{k.removesuffix('_peak_m')} {1000 * v:.4g} mm" for k, v in m.items()
                  if k.endswith("_peak_m") and k != "suspension_travel_peak_m"]
        lines.append(f"  event {e['name']} ({1000 * e['height_m']:g} mm × {e['length_m']:g} m at {e['speed_m_s']:g} m/s),"
                     f" design (baseline): peak body acceleration {both('body_acceleration_peak_m_s2', 1, 'm/s²')}, "
                     f"tyre load {both('tyre_load_peak_N', 1, 'N', '.0f')}, contact lost "
                     f"{both('contact_loss_s', 1000, 'ms', '.3g')}, suspension travel "
                     f"{both('suspension_travel_peak_m', 1000, 'mm')}" + "".join(f", {t}" for t in travel))
    return lines


#: what the objective of a study of several vehicle cases is, by ``cases.aggregate``
CASES_DEFINITION = {
    "max": "the objective is the worst case's ratio of its peak to its own baseline's peak",
    "mean": "the objective is the mean, weighted by the cases' weights (normalised to sum 1), of each case's "
            "ratio of its peak to its own baseline's peak"}


def cases_section(s, v) -> dict:
    """A study of several vehicle cases: each case's objective (its peak and its
    baseline's), ratio, weight, improvements, quantities and verdict, the worst
    case and the ratios' weighted mean."""
    def case(c, weight: float) -> dict:
        cv = v.cases[c.name]
        return {"name": c.name, "overrides": dict(c.overrides), "value": cv.objective_value,
                "baseline_value": cv.baseline_value, "ratio": cv.objective_value / cv.baseline_value,
                "weight": weight, "improvement_pct": cv.improvement_pct,
                "quantities": {q.key: cv.measured[q.key].value for q in s.quantities},
                "satisfied": cv.feasible, "violations": [str(x) for x in cv.violations]}
    return {"aggregate": s.case_aggregate, "worst": v.worst_case, "weighted_mean_ratio": v.weighted_mean,
            "definition": f"{CASES_DEFINITION[s.case_aggregate]}; the absorber (Rh and the coil spring by the "
                          "rules on the nominal vehicle) is the same in every case",
            "list": [case(c, w) for c, w in zip(s.cases, s.case_weights)]}


def quantity_sections(s, measured: dict) -> dict[str, dict]:
    """Each quantity's result.json entries, by the section they go in
    (``constraints`` or one of their own), in ``KINDS`` order; a kind result.json
    always states (``always_reported``) writes nulls where the study lacks it."""
    sections: dict[str, dict] = {}
    mine = {q.key: q for q in s.quantities}
    for kind in KINDS:
        q = mine.get(kind.key)
        entries = q.entries(measured[q.key], s.limit(q)) if q is not None else (
            kind.absent_entries() if kind.always_reported else {})
        if entries:
            sections.setdefault(kind.section, {}).update(entries)
    return sections


def fairness(s, derived: dict[str, float]) -> dict:
    """The fairness rules, measured: the quasi-static damping equals b12 (the
    design's own where b12 is tuned: the same rule at every design, as along a
    ride–handling front) and the total static wheel rate equals k12, each to ``FAIR_RTOL``."""
    b12, k12 = derived["b12"], s.values["k12"]
    qsd, z0, coil = derived["quasi_static_damping"], derived["static_stiffness"], derived["coil_spring"]
    total = z0 if s.model.includes_spring else z0 + coil
    reasons = []
    if not abs(qsd - b12) <= FAIR_RTOL * b12:
        reasons.append(f"quasi-static damping {qsd:.6g} N·s/m, not b12 = {b12:g}")
    if not abs(total - k12) <= FAIR_RTOL * k12:
        reasons.append(f"static wheel rate {total:.6g} N/m, not k12 = {k12:g}")
    return {"fair": not reasons, "tolerance_relative": FAIR_RTOL, "reasons": reasons,
            "static_stiffness_rule": s.static_stiffness,
            "quasi_static_damping_Ns_per_m": qsd, "baseline_damping_Ns_per_m": b12,
            "absorber_static_stiffness_N_per_m": z0, "coil_spring_N_per_m": coil,
            "total_static_stiffness_N_per_m": total, "baseline_static_stiffness_N_per_m": k12,
            "damping_rule": B12_TUNED if s.b12_tuned else None}


#: the fairness line of a study that tunes b12
B12_TUNED = "b12 tuned along the front: the quasi-static damping equals the design's own b12"


def _basin(b, s) -> dict:
    r = b.representative
    return {"objective": b.objective, "converged_objective": b.converged_objective,
            "exchange_converged": None if b.exchanged is None else b.exchanged.converged,
            "starts": b.starts, **{f"{o.value}_starts": b.count(o) for o in Origin},
            "active": list(b.active), "representative_start": r.index,
            "representative": {t.name: float(x) for t, x in
                               zip(s.tuned, r.x if b.exchanged is None else b.exchanged.x)}}


def outside_bounds(tuned, values: dict) -> list[str]:
    """Tuned parameters whose value lies outside their bounds (possible only
    for given ``--params``); a 1e-9 relative margin absorbs rounding."""
    def out(t) -> bool:
        tol = 1e-9 * max(abs(t.lower), abs(t.upper))
        return not t.lower - tol <= values[t.name] <= t.upper + tol
    return [t.name for t in tuned if out(t)]


def starts_header(tuned: list[str]) -> list[str]:
    return (["start", "status", "success", "iterations", "objective", "violation", "time_s"]
            + [f"start_{n}" for n in tuned] + [f"final_{n}" for n in tuned] + ["origin", "active"])


def starts_row(r: StartRecord) -> list:
    return ([r.index, r.status, int(r.success), r.iterations, f"{r.objective:.10g}", f"{r.violation:.3g}",
             f"{r.time_s:.4f}"] + [f"{x:.10g}" for x in r.x0] + [f"{x:.10g}" for x in r.x]
            + [r.origin.value, "; ".join(r.active)])


def summary(result: dict, folder: str) -> str:
    """The lines printed to stdout after a run."""
    lines = [f"{result['study']} ({result['model_title']}, {result['mode']}): results in {folder}/"]
    obj, cases = result["objective"], result.get("cases")
    if cases:
        band = f"{obj['aggregate']} {obj['metric']} over {obj['band_hz'][0]:g}-{obj['band_hz'][1]:g} Hz"
        mean = cases.get("aggregate") == "mean"
        if mean:
            lines.append(f"  objective {band}, the weighted mean over {len(cases['list'])} vehicle cases of peak/baseline "
                         f"peak {obj['value']:.5g} (the worst, {cases['worst']}: "
                         f"{max(c['ratio'] for c in cases['list']):.5g})")
        else:
            lines.append(f"  objective {band} in the worst of {len(cases['list'])} vehicle cases ({cases['worst']}): "
                         f"peak/baseline peak {obj['value']:.5g}")
        for c in cases["list"]:
            what = ", ".join(f"{k} {v:.4g}" for k, v in c["overrides"].items()) or "nominal vehicle"
            lines.append(f"    {c['name']:<18} {100 * (1 - c['ratio']):6.2f} % ({what}"
                         f"{', weight %.3g' % c['weight'] if mean else ''})"
                         f"{'' if c['satisfied'] else ': ' + '; '.join(c['violations'])}")
    else:
        lines.append(f"  objective {obj['aggregate']} {obj['metric']} over {obj['band_hz'][0]:g}-{obj['band_hz'][1]:g} Hz: "
                     f"{obj['value']:.5g} (baseline {obj['baseline_value']:.5g})")
    ref = result["reference"].get("improvement_pct", {})
    for m, x in result["improvement_pct"].items():
        thesis = f"   thesis {ref[m]:.1f} %" if m in ref else ""
        lines.append(f"  improvement {m:<22} {x:7.2f} %{thesis}{'   (the worst case)' if cases else ''}")
    c, p = result["constraints"], result["passive"]
    for kind in KINDS:
        lines += kind.summary(result)
    lines.append(f"  passive: {'yes' if p['passive'] else 'NO (delivers power at %.3g Hz)' % p['worst_hz']}")
    if result.get("params_outside_bounds"):
        lines.append(f"  outside the tuned bounds: {', '.join(result['params_outside_bounds'])} (given by --params)")
    ver = result["verification"]
    ex = ver["exchange"]
    if ex is not None:
        sizes = ", ".join(f"{k} {n}" for k, n in ex["grid_points"].items())
        state = (f"converged in {ex['iterations']} iterations" if ex["converged"] else
                 f"NOT converged after {ex['iterations']} iterations")
        worst = max([ex["objective_gap_relative"]] + list(ex["constraint_excess_relative"].values()))
        lines.append(f"  exchange (min-max on the continuous frequency): {state}, largest gap {worst:.1e} "
                     f"(tolerance {ex['tolerance_relative']:g}); NLP points {sizes}")
    lines.append(f"  verified on {ver['grid_points']} frequencies, peaks refined; constraints "
                 + (f"satisfied to {c['tolerance']:g} relative" if c["satisfied"]
                    else "VIOLATED: " + "; ".join(c["violations"])))
    fr = result["fairness"]
    rule = "" if fr["static_stiffness_rule"] == "hold" else ", static stiffness free (rule off)"
    tuned = f" ({fr['damping_rule']}, b12 = {fr['baseline_damping_Ns_per_m']:.1f} N·s/m)" if fr.get("damping_rule") else ""
    lines.append(f"  fair: {'yes' if fr['fair'] else 'NO (' + '; '.join(fr['reasons']) + ')'}{tuned}: quasi-static "
                 f"damping {fr['quasi_static_damping_Ns_per_m']:.1f} N·s/m, static wheel rate "
                 f"{fr['total_static_stiffness_N_per_m']:.1f} N/m (coil {fr['coil_spring_N_per_m']:.1f}){rule}")
    sz = result.get("sizing")
    if sz:
        parts = [f"bore {1000 * sz['bore_diameter_m']:.1f} mm", f"rod {1000 * sz['rod_diameter_m']:.1f} mm"]
        for band in sz.get("decoupler_band", []):
            parts.append(f"band {1000 * band['circumference_m']:.0f} × {1000 * band['height_m']:.2f} mm "
                         f"at a {1000 * band['gap_m']:g} mm gap")
        if "decoupler_plate" in sz:
            plate = sz["decoupler_plate"]
            parts.append(f"plate Ø{1000 * plate['diameter_m']:.1f} mm, ≤ {1000 * plate['steel_thickness_m']:.1f} mm steel")
        lines.append("  sizing: " + "; ".join(parts))
    rd = result["road"]
    lines.append(f"  ISO 8608 class {rd['class']} at {rd['speed_m_s']:g} m/s (free quarter car): "
                 + (", ".join(f"{k.rsplit('_rms', 1)[0].replace('_', ' ')} {v:+.2f} %"
                              for k, v in rd["improvement_pct"].items()) if rd["valid"]
                    else "not valid (the absorber is not passive, so the vehicle need not be stable)"))
    lines += event_lines(result.get("events"))
    ms = result["multistart"]
    if ms["starts"]:
        lines.append(f"  multistart: {ms['at_best']}/{ms['starts']} starts at the best optimum "
                     f"({ms['candidates_screened']} screened, {ms['unscreened_starts']} unscreened, "
                     f"{ms['initial_points']} given, {ms['tunnelling_starts']} tunnelling), "
                     f"{ms['wall_s']:.1f} s on {ms['workers']} workers, IPOPT linear solver "
                     f"{result['versions']['ipopt_linear_solver']}")
    basins = result["basins"]
    if basins:
        shown = "; ".join(f"{b['converged_objective'] if b['converged_objective'] is not None else b['objective']:.6g}"
                          f" × {b['starts']}" for b in basins[:5])
        lines.append(f"  basins: {len(basins)} distinct local optima (objective × starts): {shown}"
                     + (" …" if len(basins) > 5 else ""))
    se = result["search"]
    if se:
        share = (f"  search: {se['sample_starts']} independent starts, {se['sample_basins']} "
                 f"basin{'s' if se['sample_basins'] != 1 else ''}; expected unseen share "
                 f"{100 * se['unseen_probability']:.1f} % (Boender–Rinnooy Kan)")
        st = se["stop"]
        if st is None:  # a result.json written before the detection rule: its verdict rests on the share alone
            lines.append(f"{share}: {'conclusive' if se['conclusive'] else 'NOT conclusive'} on the share alone "
                         f"(written before the detection rule)")
        else:
            where = f"{st['batches']} batch{'es' if st['batches'] != 1 else ''} of {st['batch']}, {st['reason']}"
            verdict = (f"conclusive ({where})" if se["conclusive"] else
                       f"NOT conclusive ({se['sample_starts_needed']} starts needed, "
                       + (f"budget of {st['budget']} spent)" if st["reason"] == StopReason.BUDGET_SPENT
                          else f"{where})"))
            lines.append(f"{share}; a {100 * se['detect_share']:g} % basin would have been seen with "
                         f"{100 * se['seen_probability']:.0f} % probability: {verdict}")
        for t in se["tunnelling"]:
            lines.append(f"  tunnelling below {t['below']:.6g}: {t['found']} of {t['starts']} starts found a better design")
    return "\n".join(lines)

