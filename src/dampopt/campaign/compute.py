"""A sweep's cases computed on an executor (:mod:`dampopt.executors`: a
local process pool or a Dask cluster, made by ``executors.choose``), into
the folder's store (:mod:`.store`).

A run computes the cases of its sweep whose key is not ``done``; ``failed``
ones are retried unless ``retry=False`` (``--no-retry``). Each case is
claimed in the store with a lease its :class:`~.store.Renewer` renews while
the executor works on it; a process whose remaining cases are all claimed
by live others waits for them, so every run ends with the whole sweep
settled. In optimise mode a case seeded from others (its
:class:`~.cases.Case`'s ``seeds``, of earlier waves) is claimed only once
each of them is settled, so timing never enters a result.
"""

from __future__ import annotations

import dataclasses
import sqlite3
import time
from pathlib import Path
from typing import Any, Callable

from .. import arguments
from ..config.reader import parse_study
from ..config.schema import MAX_CASES
from ..errors import StoreError
from ..executors import Executor, choose, dask_logs_off
from ..optimise import runner
from ..optimise.exchange import Exchange
from ..optimise.problem import load_libraries
from ..optimise.runner import Structures
from ..progress import SweepProgress
from .cases import Case, SweepSpec, structure_key
from .store import Renewer, Store, check_folder, prepare, write_failure

#: how often a waiting process looks at the store again
POLL_S = 0.5


#: a case as its worker gets it: key, canonical study, label path, mode, parameter values, seeds
Job = tuple[str, dict, str, str, "dict | None", "tuple[dict[str, float], ...]"]


def run_case(structures: Structures, job: Job) -> tuple[str, dict | None, str | None, float]:
    """One case, from plain data only (so any executor can ship it, and a
    worker never reads the client's files): its key, canonical study (model
    inlined), a label for its path, the mode, the parameter values and the
    seeds (the tuned values of earlier cases' optima it also starts from,
    each clipped to its bounds). The worker parses the study; its NLP is a
    view of the one ``structures`` (this worker's, ``Structures``) holds for
    the case's structure, built at the first case of that structure."""
    from ..results.postprocess import summarise

    key, config, label_path, mode, params, seeds = job
    t0 = time.perf_counter()
    try:
        study = parse_study(config, label_path)
        if seeds:
            study = dataclasses.replace(study, initial_points=study.initial_points + tuple(
                {t.name: min(max(seed[t.name], t.lower), t.upper) for t in study.tuned} for seed in seeds))
        if mode == "evaluate":
            assert params is not None  # an evaluate-mode case carries its parameter values (``Case.params``)
            outcome = runner.evaluate(study, dict(params))
        else:
            outcome = runner.optimise(study, workers=1, nlp=structures.nlp(study, structure_key(config, study)))
        return key, summarise(outcome).to_dict(), None, time.perf_counter() - t0
    except Exception as err:  # a failed case is recorded, the sweep goes on
        return key, None, f"{type(err).__name__}: {err}", time.perf_counter() - t0


def run_fresh_case(job: Job) -> tuple[str, dict | None, str | None, float]:
    """:func:`run_case` where a worker keeps no state (a Dask cluster's)."""
    return run_case(Structures(), job)


def _prebuild(structures: Structures, case: Case, label_path: str) -> None:
    """The NLP of the first case's structure built here, its compiled library
    found or built, before the pool starts: workers started by fork inherit
    them, others get the library's path with the NLP, so no two workers
    compile the same graph at once."""
    try:
        study = parse_study(case.config, label_path)
        nlp = structures.nlp(study, structure_key(case.config, study))
    except Exception:  # noqa: BLE001 — a case that cannot be built fails as a case, in its worker
        return
    load_libraries([nlp, nlp.coarse, Exchange(nlp, 0).slot_nlp()])


@dataclasses.dataclass(frozen=True, kw_only=True)
class Summary:
    """What one run of a sweep did (:func:`run_sweep`)."""

    #: distinct cases (two cases of one content are one), and cases as listed
    total: int
    cases: int
    #: cases this run computed
    computed: int
    #: distinct cases done and failed in the store at the end
    done: int
    failed: int
    #: the first failed case's error (case order), or None
    first_error: str | None
    #: every case was settled before this run started
    nothing_to_compute: bool


def run_sweep(sweep: SweepSpec, out: Path, workers: int = 1,
              progress: Callable[[SweepProgress], None] | None = None, command: str | None = None,
              executor: Any = "local", retry: bool = True, start_method: str | None = None,
              meanwhile: Callable[[], None] | None = None) -> Summary:
    """Compute the cases of ``sweep`` not yet ``done`` in out/sweep.db (and
    the failed ones, when ``retry``) on ``executor`` as ``executors.choose``
    takes it: ``"local"``, a pool of ``workers`` processes (started by
    ``start_method``, ``executors.START_METHODS``), a Dask scheduler's
    address (connected here before anything is written, closed at the end)
    or a ``distributed.Client`` (left open); sharing the store with any
    other process working on the same folder. ``progress`` is told the
    state as cases settle; a new folder's manifest records ``command``.
    ``meanwhile`` is called once, here, as soon as the first cases of an
    optimise-mode sweep are sent (the caller's own preparation, such as
    importing what its report draws with, overlapping the cases instead of
    following them)."""
    # no pool of fewer than one process: it would wait for ever for room to run a case
    workers = arguments.integer("run_sweep", "workers", workers, 1, MAX_CASES)
    out = Path(out)
    check_folder(out)
    # a local pool's workers each keep the NLPs of the structures they met (``run_case``); a cluster's keep none
    structures = Structures() if isinstance(executor, str) and executor == "local" else None
    executor = choose(executor, workers, method=start_method, state=structures, stateful=structures is not None,
                      kept=f"finished cases are kept in {out}/sweep.db: start a scheduler and rerun to resume")
    try:
        try:
            prepare(out, sweep, command)
        except (OSError, sqlite3.Error) as err:
            raise write_failure(out, err) from None
        if structures is not None:
            return _compute(sweep, out, progress, executor, retry, structures, meanwhile)
        with dask_logs_off():
            return _compute(sweep, out, progress, executor, retry, None, meanwhile)
    finally:
        executor.close()  # a pool's workers ended; a scheduler connected here closed quietly


def _compute(sweep: SweepSpec, out: Path, report: Callable[[SweepProgress], None] | None, executor: Executor,
             retry: bool, structures: Structures | None, meanwhile: Callable[[], None] | None) -> Summary:
    """The loop of :func:`run_sweep` on a made executor: claim what is ready,
    submit it, record what finished. ``structures``: the local pool's (its
    first case's structure is built here before the pool starts), None on a
    cluster, whose workers each build their own."""
    cases: dict[str, Case] = {}
    for c in sweep.cases:
        cases.setdefault(c.key, c)  # two cases of the same content are computed once
    keys = list(cases)
    total = len(keys)
    store = Store(out / "sweep.db")
    since = time.time()
    try:
        at_start = {k: r.status for k, r in store.rows(keys).items()}  # a corrupt row is refused before work
    except StoreError:
        store.close()
        raise
    state = {k: at_start[k] for k in keys if at_start.get(k) == "done"
             or (at_start.get(k) == "failed" and not retry)}  # settled: key -> done | failed
    pending = [k for k in keys if k not in state]
    key_of = {c.id: c.key for c in sweep.cases}
    # a case is ready once every case it is seeded from is settled (its seeds
    # are of earlier waves, ``_plan_waves``): what it starts from follows from
    # the file, never from timing, and no wave waits for the slowest of the last
    unmet = dict.fromkeys(pending, 0)  # a pending case's seed cases not yet settled
    needed_by: dict[str, list[str]] = {}
    for k in pending:
        for n in {key_of[i] for i in cases[k].seeds} - {k} - state.keys():
            needed_by.setdefault(n, []).append(k)
            unmet[k] += 1

    def settle(key: str, status: str) -> None:
        state[key] = status
        for k in needed_by.pop(key, ()):
            unmet[k] -= 1

    def ready() -> list[str]:
        """The pending cases whose seed cases are all settled, in case order."""
        return [k for k in pending if not unmet[k]]

    def seeds(key: str) -> tuple[dict[str, float], ...]:
        """The optima of the case's seed cases that are done, in seed order."""
        want = [key_of[i] for i in cases[key].seeds]
        found = store.designs(want) if want else {}
        return tuple(found[k] for k in want if k in found)

    computed, nothing_to_compute = 0, not pending
    t0, settled_at_start, others = time.perf_counter(), len(state), [0]

    def progress(final: bool = False) -> None:
        if report is None:
            return
        rate = (len(state) - settled_at_start) / max(time.perf_counter() - t0, 1e-9)
        report(SweepProgress(settled=len(state), total=total, failed=sum(1 for s in state.values() if s == "failed"),
                             eta_s=(total - len(state)) / rate if rate > 0 and len(state) < total else None,
                             waiting=others[0] if not in_flight and not final else 0, final=final))

    executor.at_most(len(pending))  # a local pool of no more processes than cases
    if pending and sweep.mode == "optimise" and structures is not None:
        _prebuild(structures, cases[pending[0]], sweep.base)
    renewer: Renewer | None = None
    in_flight: dict[Any, tuple[str, float]] = {}  # future -> its case key and when it was sent
    try:
        if pending:
            progress()
        while pending or in_flight:
            room = executor.capacity() - len(in_flight)
            now_ready = ready()
            if room > 0 and now_ready:
                picked, settled = store.claim(now_ready, room, since, retry, cases)
                for key, status in settled.items():
                    settle(key, status)
                taken = settled.keys() | set(picked)
                pending = [k for k in pending if k not in taken]
                # the rest of the ready cases: claimed by live others
                others[0] = len([k for k in now_ready if k not in taken]) if len(picked) < room else 0
                for key in picked:
                    c = cases[key]
                    job = (key, c.config, sweep.base, sweep.mode, c.params, seeds(key))
                    fn = run_fresh_case if structures is None else run_case
                    in_flight[executor.submit(fn, job)] = key, time.perf_counter()
                if picked and renewer is None:  # after the pool forked its workers
                    renewer = Renewer(out / "sweep.db")
                    renewer.start()
                    # in this thread (a fork never meets another thread's import), where the first
                    # cases are full searches of seconds (evaluate mode's would finish unreported)
                    if meanwhile is not None and sweep.mode == "optimise":
                        meanwhile()
            if not in_flight:
                if not pending:
                    break
                progress()
                time.sleep(POLL_S)  # the rest are others' to compute: wait for them
                continue
            for fut, outcome, died in executor.wait(in_flight, POLL_S):
                key, sent = in_flight.pop(fut)
                # a case whose worker died is timed here, from when it was sent: its row is complete
                _, result, error, seconds = outcome if outcome else (key, None, died, time.perf_counter() - sent)
                store.finish(key, result, error, seconds)
                settle(key, "failed" if error is not None else "done")
                computed += 1
            progress()
    except BaseException as err:
        try:
            store.release()  # an interrupted process's cases are free for the next one at once
        except sqlite3.Error:
            pass  # the store cannot be written: this process's claims are taken back once it is gone
        if isinstance(err, sqlite3.Error):
            raise write_failure(out, err) from None
        raise
    finally:
        if renewer is not None:
            renewer.stop.set()
        executor.close()  # the pool's workers end (a cluster stays for its owner)
        if not nothing_to_compute:
            progress(final=True)
        rows = {k: (status, error) for k, status, error in store.db.execute("SELECT key, status, error FROM cases")}
        store.close()
    failed = [rows[k][1] for k in keys if rows.get(k, ("",))[0] == "failed"]
    return Summary(total=total, cases=len(sweep.cases), computed=computed,
                   done=sum(1 for k in keys if rows.get(k, ("",))[0] == "done"), failed=len(failed),
                   first_error=failed[0] if failed else None, nothing_to_compute=nothing_to_compute)
