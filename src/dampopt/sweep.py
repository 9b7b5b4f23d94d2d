"""Batch sweeps: a base study and axes of overrides, run case by case into a
resumable SQLite store.

A sweep file:

    sweep: modelA_mass_travel
    base: ../modelA.yaml                 # a study config, relative to this file
    mode: optimise                       # optimise | evaluate
    params: thesis                       # evaluate mode: thesis | FILE.json
    set: {multistart: {starts: 8}}       # overrides for every case (optional)
    axes:                                # the cases are the product of the axes
      - {key: tuned.mL.upper, values: [0.25, 0.5, 1.0]}
      - {key: constraints.travel_ratio.limit, grid: {from: 1, to: 3, points: 3}}
      - {key: fixed.m2, range: {from: 24, to: 36}}    # sampled, see below
    samples: 20                          # space-filling points over the range axes
    seed: 0

Each axis sets one dotted key of the base config (``fixed.m2``,
``tuned.mL.upper``, ``constraints.travel_ratio.limit``, ``model``, …), by a
``values`` list, a ``grid`` (linear or ``scale: log``), or a ``range``: the
range axes are sampled together by a seeded Latin hypercube of ``samples``
points, and that set is crossed with the other axes. Every case config is
validated before anything runs. Cases run in a process pool (one case per
worker, each case single-process, so parallelism never exceeds the cores);
each finished case is committed to ``sweep.db`` at once, and rerunning the
sweep on the same folder skips finished cases. SQLite: one file, atomic
transactions, readable by anything; a case's result is its result.json.
"""

from __future__ import annotations

import copy
import itertools
import json
import multiprocessing as mp
import sqlite3
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .config.errors import ConfigError, validate
from .config.overrides import merge, set_key
from .config.schema import Axis, SweepConfig
from .config.yamlfile import read_yaml_file
from .output import check_target, write_json, write_manifest
from .study import parse_study
from .tuned_values import load_params


def _axis_values(axis: Axis) -> list:
    if axis.values is not None:
        return list(axis.values)
    g = axis.grid
    return [float(v) for v in (np.geomspace(g.start, g.to, g.points) if g.scale == "log"
                               else np.linspace(g.start, g.to, g.points))]


def load_sweep(path: str | Path) -> dict:
    """Read and validate a sweep file and every case; returns name, mode,
    params spec and the case configs. The number of cases is capped by the
    schema before any is built."""
    path = Path(path)
    spec = validate(SweepConfig, read_yaml_file(path), path)
    base_path = path.parent / spec.base
    if not base_path.is_file():
        raise ConfigError(path, "base", f"no such study config {base_path}")
    base = read_yaml_file(base_path)  # a malformed base is named by its own path
    parse_study(base, base_path)      # so is a base that is not a valid study
    axes = [(a.key, _axis_values(a)) for a in spec.axes if a.range is None]
    sampled = [a for a in spec.axes if a.range is not None]
    if sampled:
        from .multistart import latin_hypercube

        u = latin_hypercube(spec.samples, len(sampled), spec.seed)
        points = [tuple(float(a.range.start * (a.range.to / a.range.start) ** x if a.range.scale == "log"
                              else a.range.start + (a.range.to - a.range.start) * x)
                        for a, x in zip(sampled, row)) for row in u]
        axes.append(("+".join(a.key for a in sampled), points))  # one joint axis of sample points
    where = {a.key: f"axes[{i}].key" for i, a in enumerate(spec.axes)}
    keys_of = {k: k.split("+") for k, _ in axes}
    name = spec.sweep or path.stem
    cases = []
    for combo in itertools.product(*[vals for _, vals in axes]):
        cfg = copy.deepcopy(base)
        merge(cfg, spec.set or {})
        label = {}
        for (k, _), v in zip(axes, combo):
            for sub, value in zip(keys_of[k], v if isinstance(v, tuple) else (v,)):
                set_key(cfg, sub, value, path, where[sub])
                label[sub] = value
        cfg["study"] = f"{name}_{len(cases)}"
        try:
            parse_study(cfg, base_path)  # every case is valid before anything runs
        except ConfigError as err:
            raise ConfigError(path, f"case {len(cases)} {label}", str(err).split(": ", 1)[-1]) from None
        cases.append({"id": len(cases), "label": label, "config": cfg})
    return {"name": name, "mode": spec.mode, "params": spec.params,
            "axes": [sub for k, _ in axes for sub in keys_of[k]], "cases": cases, "path": str(path),
            "base": str(base_path)}


class Store:
    """sweep.db: one row per case, committed as each case finishes."""

    def __init__(self, path: Path):
        self.db = sqlite3.connect(path)
        self.db.execute("CREATE TABLE IF NOT EXISTS cases (id INTEGER PRIMARY KEY, label TEXT, result TEXT, "
                        "error TEXT, seconds REAL)")
        self.db.commit()

    def done(self) -> set[int]:
        return {row[0] for row in self.db.execute("SELECT id FROM cases")}

    def put(self, case_id: int, label: dict, result: dict | None, error: str | None, seconds: float) -> None:
        self.db.execute("INSERT OR REPLACE INTO cases VALUES (?, ?, ?, ?, ?)",
                        (case_id, json.dumps(label), json.dumps(result, default=_plain) if result else None,
                         error, seconds))
        self.db.commit()

    def rows(self) -> list[dict]:
        return [{"id": i, "label": json.loads(lab), "result": json.loads(res) if res else None, "error": err,
                 "seconds": sec} for i, lab, res, err, sec in self.db.execute("SELECT * FROM cases ORDER BY id")]


def _plain(v):
    return v.tolist() if hasattr(v, "tolist") else float(v)


def run_case(job: tuple[int, dict, str, str, Any]) -> tuple[int, dict | None, str | None, float]:
    """One case, from plain data (so any executor can ship it): the worker
    parses the study and builds its CasADi graph once, for all its starts."""
    from . import runner
    from .postprocess import summarise

    case_id, config, base_path, mode, params = job
    t0 = time.perf_counter()
    try:
        study = parse_study(config, base_path)
        if mode == "evaluate":
            outcome = runner.evaluate(study, load_params(params, study))
        else:
            outcome = runner.optimise(study, workers=1)
        return case_id, summarise(outcome).to_dict(), None, time.perf_counter() - t0
    except Exception as err:  # a failed case is recorded, the sweep goes on
        return case_id, None, f"{type(err).__name__}: {err}", time.perf_counter() - t0


def _local(jobs: list, workers: int):
    if workers <= 1 or len(jobs) <= 1:
        yield from map(run_case, jobs)
        return
    with mp.get_context("fork").Pool(min(workers, len(jobs))) as pool:
        yield from pool.imap_unordered(run_case, jobs)


def _dask(jobs: list, scheduler: str):
    from distributed import Client, as_completed  # only needed for this executor

    with Client(scheduler) as client:
        futures = client.map(run_case, jobs, pure=False)
        for fut in as_completed(futures):
            yield fut.result()


def run_sweep(sweep: dict, out: Path, workers: int, quiet: bool = False,
              scheduler: str | None = None) -> list[dict]:
    """Run the cases not yet in out/sweep.db on the local pool (or on the Dask
    cluster at ``scheduler``); returns every row."""
    check_target(out)
    out.mkdir(parents=True, exist_ok=True)
    # first, so a sweep killed at any point leaves a folder dampopt may resume (the journal included)
    write_manifest(out, ["sweep.json", "sweep.db", "sweep.db-journal"])
    store = Store(out / "sweep.db")
    finished = store.done()
    todo = [c["id"] for c in sweep["cases"] if c["id"] not in finished]
    write_json(out / "sweep.json", {k: sweep[k] for k in ("name", "mode", "axes", "path", "base")}
               | {"cases": [{"id": c["id"], "label": c["label"]} for c in sweep["cases"]]})
    t0, done, failed = time.perf_counter(), len(sweep["cases"]) - len(todo), 0
    total = len(sweep["cases"])

    def progress():
        if quiet:
            return
        rate = (done - (total - len(todo))) / max(time.perf_counter() - t0, 1e-9)
        left = total - done
        eta = f"{left / rate:.0f} s" if rate > 0 else "?"
        print(f"\r[{done}/{total}] cases, {failed} failed, ETA {eta}   ", end="", file=sys.stderr, flush=True)

    jobs = [(i, sweep["cases"][i]["config"], sweep["base"], sweep["mode"], sweep["params"]) for i in todo]
    try:
        progress()
        for case_id, result, error, seconds in (_dask(jobs, scheduler) if scheduler else _local(jobs, workers)):
            store.put(case_id, sweep["cases"][case_id]["label"], result, error, seconds)
            done += 1
            failed += error is not None
            progress()
    finally:
        if not quiet:
            print(file=sys.stderr)
    return store.rows()


def _pareto_plot(path: Path, cost: np.ndarray, gain: np.ndarray, xlabel: str, ylabel: str, title: str, plt) -> None:
    """Cases and their Pareto front: least cost, most gain."""
    front = sorted((i for i in range(len(gain)) if not any(
        gain[j] >= gain[i] and cost[j] <= cost[i] and (gain[j] > gain[i] or cost[j] < cost[i])
        for j in range(len(gain)))), key=lambda i: cost[i])
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=110)
    ax.plot(cost, gain, "o", color="0.6", label="cases")
    ax.plot(cost[front], gain[front], "-o", color="C3", label="Pareto front")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def write_report(folder: Path) -> Path:
    """report.md with the case table, an improvement surface (two axes) and a
    Pareto front of improvement against harshness, from sweep.db."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    meta = json.loads((folder / "sweep.json").read_text())
    rows = Store(folder / "sweep.db").rows()
    axes = meta["axes"]
    ok = [r for r in rows if r["result"]]
    metric = ok[0]["result"]["objective"]["metric"] if ok else "relative_position"
    lines = [f"# Sweep {meta['name']} ({meta['mode']})", "",
             f"Base study `{meta['base']}`, sweep file `{meta['path']}`; {len(rows)} of {len(meta['cases'])} cases "
             f"finished, {sum(1 for r in rows if r['error'])} failed. Regenerate with `dampopt report {folder}`.", "",
             "| case | " + " | ".join(axes) + f" | {metric.replace('_', ' ')} improvement (%) | harshness | "
             "travel max | passive | fair | verified | s |", "|---" * (len(axes) + 8) + "|"]
    for r in rows:
        res = r["result"]
        cells = [str(r["id"])] + [f"{r['label'][a]:g}" if isinstance(r["label"][a], float) else str(r["label"][a])
                                  for a in axes]
        if res:
            tr = res["constraints"]["travel_ratio_max"]
            cells += [f"{res['improvement_pct'][metric]:.2f}", f"{res['harshness']['value']:.3f}",
                      "–" if tr is None else f"{tr:.3f}", "yes" if res["passive"]["passive"] else "no",
                      "yes" if res.get("fair") else "**no**", _verified(res), f"{r['seconds']:.1f}"]
        else:
            cells += [f"failed: {r['error']}", "", "", "", "", "", f"{r['seconds']:.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    figures = []
    numeric = [a for a in axes if all(isinstance(r["label"][a], (int, float)) for r in ok)]
    if len(numeric) >= 2 and ok:
        a, b = numeric[:2]
        xs, ys = sorted({r["label"][a] for r in ok}), sorted({r["label"][b] for r in ok})
        Z = np.full((len(ys), len(xs)), np.nan)
        for r in ok:
            Z[ys.index(r["label"][b]), xs.index(r["label"][a])] = r["result"]["improvement_pct"][metric]
        fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=110)
        im = ax.imshow(Z, origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
        ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys])
        ax.set_xlabel(a)
        ax.set_ylabel(b)
        for (i, j), z in np.ndenumerate(Z):
            if np.isfinite(z):
                ax.text(j, i, f"{z:.1f}", ha="center", va="center", color="w", fontsize=8)
        fig.colorbar(im, label=f"{metric.replace('_', ' ')} improvement (%)")
        ax.set_title(f"{meta['name']}: improvement surface", fontsize=10)
        fig.tight_layout()
        fig.savefig(folder / "surface.png")
        plt.close(fig)
        figures.append(("Improvement surface", "surface.png"))
    if ok:
        imp = np.array([r["result"]["improvement_pct"][metric] for r in ok])
        ylabel = f"{metric.replace('_', ' ')} improvement (%)"
        axes_to_plot = [("harshness", "harshness max |D|/|D_baseline| (30-150 Hz)",
                         np.array([r["result"]["harshness"]["value"] for r in ok]))]
        if all("mL" in r["result"]["parameters"] for r in ok):
            axes_to_plot.append(("mass", "decoupler mass mL at the optimum (kg)",
                                 np.array([r["result"]["parameters"]["mL"] for r in ok])))
        for stem, xlabel, cost in axes_to_plot:
            _pareto_plot(folder / f"pareto_{stem}.png", cost, imp, xlabel, ylabel,
                         f"{meta['name']}: improvement against {xlabel.split(' (')[0].split(' max')[0]}", plt)
            figures.append((f"Pareto front: improvement against {stem}", f"pareto_{stem}.png"))
    lines += [""] + [f"## {title}\n\n![{title}]({png})\n" for title, png in figures]
    (folder / "report.md").write_text("\n".join(lines) + "\n")
    write_manifest(folder, ["report.md"] + [png for _, png in figures])
    return folder / "report.md"


def _verified(res: dict) -> str:
    """A case's design is verified when every constraint holds to 1e-6 and,
    for an optimum, the exchange converged."""
    ex = res["verification"].get("exchange")
    return "yes" if res["constraints"]["satisfied"] and (ex is None or ex["converged"]) else "**no**"
