"""Running a study into a results folder: the one path the command line and
the campaign scripts in ``studies/`` share."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable

from . import report
from ..optimise import runner
from ..optimise.multistart import StartRecord
from ..study import Study
from .output import CsvAppender, staged_folder, write_json
from .postprocess import summarise
from .result import Result


def progress_printer(total: int) -> Callable[[StartRecord], None]:
    """A progress line on stderr per finished start (``total``: the starts
    planned; tunnelling rounds come on top when a round finds a better design)."""
    done = [0]

    def show(r: StartRecord) -> None:
        done[0] += 1
        print(f"[{done[0]:>3}/{total}] {r.origin.value:<10} start {r.index:>3}: {r.status:<28} "
              f"objective {r.objective:.6g}  ({r.iterations} it, {r.time_s:.2f} s)", file=sys.stderr, flush=True)
    return show


def run_to_folder(study: Study, out: Path, params: dict[str, float] | None = None,
                  workers: int | None = None, starts: int | None = None, quiet: bool = True) -> Result:
    """Optimise the study (or evaluate ``params``) and write ``out`` atomically:
    result.json, starts.csv (appended as starts finish) and the plots."""
    with staged_folder(out) as stage:
        if params is None:
            csv = CsvAppender(stage / "starts.csv", report.starts_header([t.name for t in study.tuned]))
            show = None if quiet else progress_printer(study.planned_starts(starts))
            try:
                outcome = runner.optimise(study, workers, starts=starts,
                                          on_record=lambda r: (csv.append(report.starts_row(r)), show and show(r)))
            finally:
                csv.close()
        else:
            outcome = runner.evaluate(study, params)
        result = summarise(outcome)
        result.write(stage, starts_csv=False)
    return result


def sensitivity_to_folder(study: Study, out: Path, params: dict[str, float]) -> dict:
    """Sensitivities at ``params`` over the study's grid range: sensitivity.csv,
    summary.json and the plots, written atomically."""
    import numpy as np

    from .plots import write_sensitivity_plots
    from ..physics.sensitivity import SensitivityFunctions

    fns = SensitivityFunctions(study)
    freqs = np.linspace(*study.grid_range_hz, 1000)
    x = np.array([params[n] for n in fns.names])
    sens = fns.evaluate(x, freqs)
    summary = {"study": study.name, "model": study.model.name, "parameters": dict(zip(fns.names, x.tolist())),
               "frequency_range_hz": list(study.grid_range_hz), "points": len(freqs),
               "definition": "% change of |D| (F), |D|/ω (F/s) and |XL/δ| (XL) per 1 % change of each "
                             "parameter, exact derivatives, Rh re-derived (thesis Eq. 2.5)",
               "summary": sens.summary(), "versions": report.versions(study.linear_solver)}
    with staged_folder(out) as stage:
        csv = CsvAppender(stage / "sensitivity.csv",
                          ["frequency_hz"] + [f"{q}:{n}" for q in sens.values for n in sens.names])
        for j, f in enumerate(freqs):
            csv.append([f"{f:.6g}"] + [f"{sens.values[q][i, j]:.8g}" for q in sens.values
                                       for i in range(len(sens.names))])
        csv.close()
        summary["plots"] = write_sensitivity_plots(stage, study.name, sens)
        write_json(stage / "summary.json", summary)
    return summary


def characterise_to_folder(study: Study, out: Path, params: dict[str, float],
                           amplitudes_m: tuple[float, ...] = (0.005, 0.010),
                           freq_range_hz: tuple[float, float] = (1.0, 32.0), points: int = 32,
                           nonlinear_points: int = 24) -> dict:
    """The damper characterisation of Section 4.4.5 at ``params``: everything
    ``evaluate`` writes (dynamic stiffness, damping, travel, result.json) plus
    the dynamometer F–v curves from the frequency response and from a
    time-domain simulation of the same rig (fv.csv, force_velocity.png)."""
    import numpy as np

    from dataclasses import replace

    from .plots import write_fv_plot, write_nonlinear_plots
    from ..physics.timedomain import Dyno, NoSteadyState, frequency_domain_fv

    freqs = np.linspace(*freq_range_hz, points)
    values = {**study.values, **params}
    values = {k: float(v) for k, v in study.resolved(values).items()}
    dyno = Dyno(study.model, values)
    rows, unstable = [], None
    for a in amplitudes_m:
        v, F_freq = frequency_domain_fv(study.model, values, a, freqs)
        try:
            _, F_time = dyno.force_at_peak_velocity(a, freqs)
        except NoSteadyState as err:  # e.g. the published Model B: it delivers power
            unstable, F_time = str(err), np.full_like(F_freq, np.nan)
        rows += [{"amplitude_m": a, "frequency_hz": float(f), "velocity_m_s": float(vi),
                  "force_frequency_domain_N": float(ff), "force_time_domain_N": float(ft),
                  "baseline_force_N": float(values["b12"] * vi),
                  "relative_difference": float(abs(ft - ff) / max(abs(ff), 1e-300))}
                 for f, vi, ff, ft in zip(freqs, v, F_freq, F_time)]
    nonlinear, nonlinear_unstable = [], None
    if study.model.orifice_term is not None and unstable is None:
        # Chapter 5: the four-zone orifice, passive and with a speed-opened valve
        passive = study.orifice
        semi = replace(passive, opening_velocity=passive.opening_velocity or 0.6)
        a = amplitudes_m[0]
        f_nl = np.linspace(1.0, 48.0, nonlinear_points)  # up to ≈1.5 m/s at 5 mm, as Fig. 5-2
        try:
            v, Fc, Fr = Dyno(study.model, values, passive).force_at_peak_velocity(a, f_nl, rebound=True)
            _, Sc, Sr = Dyno(study.model, values, semi).force_at_peak_velocity(a, f_nl, rebound=True)
        except NoSteadyState as err:  # recorded, never a traceback: the linear results stand
            nonlinear_unstable = str(err)
            f_nl = v = Fc = Fr = Sc = Sr = []
        nonlinear = [{"amplitude_m": a, "frequency_hz": float(f), "velocity_m_s": float(vi),
                      "baseline_compression_N": float(passive.passive_force(vi)),
                      "baseline_rebound_N": float(passive.passive_force(-vi)),
                      "modified_compression_N": float(c), "modified_rebound_N": float(r_),
                      "semi_active_compression_N": float(sc), "semi_active_rebound_N": float(sr),
                      "control_compression": float(semi.control(vi)), "control_rebound": float(semi.control(-vi))}
                     for f, vi, c, r_, sc, sr in zip(f_nl, v, Fc, Fr, Sc, Sr)]
    with staged_folder(out) as stage:
        res = summarise(runner.evaluate(study, params))
        res.write(stage)
        result = res.to_dict()
        csv = CsvAppender(stage / "fv.csv", list(rows[0]))
        for r in rows:
            csv.append([f"{x:.10g}" for x in r.values()])
        csv.close()
        result["plots"].append(write_fv_plot(stage, study.name, rows, values["b12"]))
        if nonlinear:
            csv = CsvAppender(stage / "fv_nonlinear.csv", list(nonlinear[0]))
            for r in nonlinear:
                csv.append([f"{x:.10g}" for x in r.values()])
            csv.close()
            result["plots"] += write_nonlinear_plots(stage, study.name, nonlinear)
            o = study.orifice
            result["orifice"] = {"low_speed_rate": o.low_speed_rate, "high_speed_rate": o.high_speed_rate,
                                 "changeover_velocity": o.changeover_velocity, "rebound_ratio": o.rebound_ratio,
                                 "smoothing": o.eps, "opening_velocity": o.opening_velocity or 0.6,
                                 "opening_gain": o.opening_gain}
        result["dynamometer"] = {
            "amplitudes_m": list(amplitudes_m), "frequency_range_hz": list(freq_range_hz), "points": points,
            "method": "time domain: BDF2 on the root equations, 400 steps a period, to periodic steady state",
            "max_relative_difference_time_vs_frequency": None if unstable else max(r["relative_difference"] for r in rows),
            "time_domain_unstable": unstable, "nonlinear_orifice_unstable": nonlinear_unstable}
        write_json(stage / "result.json", result)
    return result
