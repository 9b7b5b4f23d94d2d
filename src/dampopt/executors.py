"""Where jobs run: the one executor abstraction of the multistart's starts
and a sweep's cases (issue 19, item 6).

An executor takes jobs (a module-level function and its plain-data argument)
and hands back their outcomes as they finish:

* :class:`InProcess`: in this process, at submission (one worker, no pool);
* :class:`LocalPool`: a process pool on this machine, its workers started by
  ``fork``, ``forkserver`` or ``spawn`` (:data:`START_METHODS`);
* :class:`DaskCluster`: a Dask distributed cluster (sweeps only).

:func:`choose` is the one place an executor is chosen from what the caller
asked for: ``"local"`` (with a number of workers and a start method), a
Dask scheduler's address (connected here, closed with the executor), or a
``distributed.Client`` the caller owns (left open).

**State passed, not shared.** A job that needs state (the multistart's NLPs
and their IPOPT instances) is run as ``fn(state, job)``, the state given to
the executor when it is made. :class:`InProcess` holds the object itself; a
:class:`LocalPool`'s workers get it from the pool's initialiser: under
``fork`` each worker inherits the object as it was when the pool started (no
copy, the IPOPT instances already built), under ``forkserver`` and
``spawn`` it is pickled once in this process (CasADi Functions serialised,
``NLP.__getstate__``) and unpickled in every worker, which builds the IPOPT
instances it uses. Nothing is set in the calling process: two optimisations
in two threads each have their own state and their own pool. Inside a pool
worker the state is that worker process's own (``_WORKER``), set by the
initialiser of the one pool the process belongs to.

**Start method.** :data:`DEFAULT_START_METHOD` is ``fork`` where the platform
has it and it is safe by default (Linux): the fastest, a worker costs no
import and no rebuilt IPOPT instance. ``forkserver`` and ``spawn`` start
each worker as a fresh interpreter (importing dampopt and unpickling the
state, about 1 s per worker here) and give the same results
(tests/test_executors.py); choose one of them in a process that runs
threads of its own (a GUI, a server, a Dask client), where ``fork`` may
copy a lock another thread holds. Elsewhere (macOS, Windows) the default is
``spawn``.
"""

from __future__ import annotations

import asyncio
import multiprocessing as mp
import os
import pickle
import socket
import sys
import threading
import time
from concurrent import futures as cf
from contextlib import contextmanager
from typing import Any, Callable, Iterator

from .config.errors import ConfigError
from .errors import ClusterLost, WorkerLost

#: the ways a local pool can start its workers
START_METHODS = ("fork", "forkserver", "spawn")
#: fork where it exists and is safe by default (not macOS, where system libraries may not survive it)
DEFAULT_START_METHOD = "fork" if "fork" in mp.get_all_start_methods() and sys.platform != "darwin" else "spawn"
#: how long the client tries to reach a Dask scheduler
CONNECT_S = 5.0
#: the state of this process as a pool worker: set by the pool's initialiser (``_start_worker``), never in
#: the process that makes the pool
_WORKER: dict[str, Any] = {}
#: a pool without state: its jobs are called as fn(job)
NO_STATE = None


def available_start_methods() -> tuple[str, ...]:
    """The start methods of :data:`START_METHODS` this platform has."""
    return tuple(m for m in START_METHODS if m in mp.get_all_start_methods())


def start_method(name: str | None) -> str:
    """``name`` (None: the default) checked against the methods this platform has."""
    name = name or DEFAULT_START_METHOD
    if name not in available_start_methods():
        raise ValueError(f"start method {name!r}: expected one of {', '.join(available_start_methods())}")
    return name


#: what a run says when a worker of its pool died
LOST = ("a worker process died (killed, or out of memory); nothing was written: "
        "rerun, with fewer --workers if memory is short")


def result(fut) -> Any:
    """A finished job's result, its own exception raised as it is; a pool whose
    worker died (killed, or out of memory) is one line (:class:`WorkerLost`)."""
    try:
        return fut.result()
    except cf.process.BrokenProcessPool:
        raise WorkerLost(LOST) from None


Outcome = tuple[Any, Any, str | None]  # (future, its result or None, why its worker died or None)


class Executor:
    """Runs jobs: ``submit(fn, job)`` gives a future (concurrent.futures' or
    Dask's); ``wait`` the futures among ``pending`` that finished within
    ``timeout`` seconds as (future, result, None), or (future, None, why) for
    a job whose worker died; ``capacity`` how many jobs it runs at once;
    ``close`` ends its workers (a ``with`` block closes it too)."""

    #: whether a worker sees this process's objects as they are (fork, or this process)
    shares_memory = False
    #: whether jobs are called as fn(state, job), and that state (the local executors)
    stateful = False
    state: Any = NO_STATE

    def capacity(self) -> int:
        raise NotImplementedError

    def at_most(self, n: int) -> None:
        """No more workers than ``n`` jobs need (a local pool not yet started)."""

    def submit(self, fn: Callable, job: Any):
        raise NotImplementedError

    def wait(self, pending, timeout: float) -> list[Outcome]:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self) -> "Executor":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class InProcess(Executor):
    """Each job run in this process as it is submitted, with this executor's own state."""

    shares_memory = True

    def __init__(self, state: Any = NO_STATE, stateful: bool = False):
        self.state, self.stateful = state, stateful

    def capacity(self) -> int:
        return 1

    def submit(self, fn: Callable, job: Any) -> cf.Future:
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(self.state, job) if self.stateful else fn(job))
        except Exception as err:
            fut.set_exception(err)
        return fut

    def wait(self, pending, timeout: float) -> list[Outcome]:
        return [(f, f.result(), None) for f in pending if f.done()]


def _start_worker(stateful: bool, state: Any, pickled: bool) -> None:
    """A pool worker's initialiser: the mark of a pool worker (``in_worker``),
    its state (unpickled when it was sent as bytes), and a watch that ends
    the worker when its parent is gone."""
    _WORKER["pool"] = True
    if stateful:
        _WORKER["state"] = pickle.loads(state) if pickled else state
    parent = os.getppid()  # this process's starter (under forkserver, the server, which ends with it)

    def watch() -> None:  # killed, even by SIGKILL: end instead of waiting on the queue for ever
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="dampopt-parent-watch").start()


def in_worker() -> bool:
    """Whether this process is a worker of a :class:`LocalPool` (its
    initialiser ran here): a process dampopt started, which may fork."""
    return _WORKER.get("pool", False)


def _with_state(fn: Callable, job: Any) -> Any:
    """In a pool worker: ``fn`` given the state its pool's initialiser set."""
    return fn(_WORKER["state"], job)


class LocalPool(Executor):
    """A process pool of ``workers`` processes on this machine, started (by
    ``start_method``) at the first submission; with ``stateful``, its jobs
    are called as fn(state, job) with the state its initialiser gave the worker."""

    def __init__(self, workers: int, state: Any = NO_STATE, stateful: bool = False, method: str | None = None):
        self.workers, self.state, self.stateful = workers, state, stateful
        self.method = start_method(method)
        self.shares_memory = self.method == "fork"
        self.pool: cf.ProcessPoolExecutor | None = None

    def capacity(self) -> int:
        return self.workers

    def at_most(self, n: int) -> None:
        if self.pool is None:
            self.workers = max(1, min(self.workers, n))

    def submit(self, fn: Callable, job: Any) -> cf.Future:
        if self.pool is None:
            # fork: the worker inherits the state as it is now; otherwise it is pickled once, here
            pickled = self.stateful and not self.shares_memory
            state = pickle.dumps(self.state, protocol=pickle.HIGHEST_PROTOCOL) if pickled else self.state
            self.pool = cf.ProcessPoolExecutor(self.workers, mp_context=mp.get_context(self.method),
                                               initializer=_start_worker, initargs=(self.stateful, state, pickled))
        try:
            return self.pool.submit(_with_state, fn, job) if self.stateful else self.pool.submit(fn, job)
        except cf.process.BrokenProcessPool:
            raise WorkerLost(LOST) from None

    def wait(self, pending, timeout: float) -> list[Outcome]:
        done, _ = cf.wait(pending, timeout, return_when=cf.FIRST_COMPLETED)
        out: list[Outcome] = []
        for fut in done:
            try:
                out.append((fut, fut.result(), None))
            except cf.process.BrokenProcessPool:
                out.append((fut, None, "a worker process died while this case ran (killed, or out of memory)"))
                self.close()
        return out

    def close(self) -> None:
        if self.pool is not None:
            # wait for the jobs already running (queued ones are cancelled): a pool left to wind
            # down on its own races concurrent.futures' exit hook, which then writes to its closed
            # wake-up pipe ("Exception ignored … Bad file descriptor", a traceback after the one line)
            self.pool.shutdown(wait=True, cancel_futures=True)
            self.pool = None


def run_all(jobs: list[tuple[Callable, Any]], executor: Executor | None) -> Callable[[], list]:
    """Each (fn, job) sent to ``executor`` now; the function returned gives
    their results in order, waiting for them. Without an executor, or where
    one of its workers died, the jobs are run here instead, in order, when
    that function is called (a painter process killed costs its plots' time,
    not the run), a stateful executor's as fn(its state, job)."""
    try:
        sent = [executor.submit(fn, job) for fn, job in jobs] if executor is not None else None
    except WorkerLost:
        sent = None

    def results() -> list:
        if sent is not None:
            try:
                return [result(fut) for fut in sent]
            except WorkerLost:
                pass
        if executor is not None and executor.stateful:
            return [fn(executor.state, job) for fn, job in jobs]
        return [fn(job) for fn, job in jobs]

    return results


#: what a call into a Dask client raises when its scheduler is gone (asyncio's
#: cancellation, from a reconnection given up, is not an Exception)
DASK_FAILURES = (Exception, asyncio.CancelledError)


class DaskCluster(Executor):
    """A Dask distributed cluster: as many jobs in flight as it has threads;
    a job lost with a worker is rerun by Dask on another. Losing the
    scheduler itself (its connection, or the jobs it cancels with it) is a
    :class:`ClusterLost` whose message ends with ``kept`` (what survives and
    how to resume). ``owned``: the client was connected for this executor
    and is closed with it."""

    def __init__(self, client, kept: str = "rerun to resume", owned: bool = False):
        self.client, self.kept, self.owned, self._threads, self._asked = client, kept, owned, 1, 0.0
        self.address = getattr(getattr(client, "scheduler", None), "address", None) or "its address"

    def lost(self, err: BaseException) -> ClusterLost:
        why = ("the connection was lost and the cases in flight cancelled"
               if isinstance(err, (cf.CancelledError, asyncio.CancelledError))
               else f"{type(err).__name__}: {' '.join(str(err).split())[:80]}")
        return ClusterLost(f"lost the Dask scheduler at {self.address} mid-sweep ({why}); {self.kept}")

    def capacity(self) -> int:
        if time.monotonic() - self._asked > 2.0:
            try:
                self._threads = max(1, sum(self.client.nthreads().values()))
            except DASK_FAILURES as err:  # any failure to ask the scheduler is its loss
                raise self.lost(err) from None
            self._asked = time.monotonic()
        return self._threads

    def submit(self, fn: Callable, job: Any):
        try:
            return self.client.submit(fn, job, pure=False)
        except DASK_FAILURES as err:
            raise self.lost(err) from None

    def wait(self, pending, timeout: float) -> list[Outcome]:
        from distributed import wait

        try:
            done, _ = wait(list(pending), timeout=timeout, return_when="FIRST_COMPLETED")
        except TimeoutError:
            return []
        except DASK_FAILURES as err:  # the futures were cancelled: "scheduler-connection-lost"
            raise self.lost(err) from None
        out: list[Outcome] = []
        for fut in done:
            try:
                out.append((fut, fut.result(), None))
            except (cf.CancelledError, asyncio.CancelledError) as err:  # cancelled, not failed: still to compute
                raise self.lost(err) from None
            except Exception as err:  # e.g. KilledWorker: the job took workers down with it
                out.append((fut, None, f"{type(err).__name__}: {err}"))
        return out

    def close(self) -> None:
        if self.owned:
            self.owned = False
            close_scheduler(self.client)


def check(executor: Any) -> Any:
    """``executor`` if :func:`choose` takes it (``"local"``, a Dask
    scheduler's address such as ``"tcp://HOST:8786"``, or a
    ``distributed.Client``: an object that submits jobs), else a ValueError
    saying what it takes; nothing is connected."""
    if isinstance(executor, str) and (executor == "local" or "://" in executor) \
            or not isinstance(executor, str) and hasattr(executor, "submit"):
        return executor
    raise ValueError("expected 'local', a Dask scheduler address such as 'tcp://HOST:8786' or a "
                     "distributed.Client")


def choose(executor: Any = "local", workers: int = 1, *, state: Any = NO_STATE, stateful: bool = False,
           method: str | None = None, in_process: bool = False, kept: str = "rerun to resume") -> Executor:
    """The executor of ``executor``: ``"local"`` is ``workers`` processes
    started by ``method`` (:data:`DEFAULT_START_METHOD`), or this process when
    ``in_process`` and one worker is asked for (the multistart; a sweep's
    cases always run in worker processes, so that a case that crashes its
    process is a failed case); a text with ``://`` a Dask scheduler's
    address (connected now: :func:`connect_scheduler`'s ConfigError if it
    cannot be reached); anything else a ``distributed.Client``. ``stateful``
    jobs are called as fn(state, job), on the local executors only."""
    check(executor)
    if isinstance(executor, str) and executor == "local":
        if in_process and workers == 1:
            return InProcess(state, stateful)
        return LocalPool(workers, state, stateful, method)
    if stateful:
        raise ValueError("a Dask cluster runs jobs without state")
    if isinstance(executor, str):
        return DaskCluster(connect_scheduler(executor), kept, owned=True)
    return DaskCluster(executor, kept)


# ----------------------------------------------------------------------------- Dask's connection
#: the loggers of distributed that write to stderr on a connection lost or refused
DASK_LOGGERS = ("distributed", "tornado", "asyncio")


@contextmanager
def dask_logs_off() -> Iterator[None]:
    """distributed's own log lines (tracebacks on a lost or refused
    connection) kept off stderr: dampopt says what happened in one line."""
    import logging

    # their children too: dask's config gives distributed.client a level of its own
    names = set(DASK_LOGGERS) | {n for n in logging.root.manager.loggerDict if n.split(".")[0] in DASK_LOGGERS}
    loggers = [logging.getLogger(n) for n in sorted(names)]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


def check_address(address: str) -> tuple[str, str, int]:
    """(protocol, host, port) of a Dask scheduler's address (a protocol
    left out is distributed's default, tcp), or a ConfigError (one line)
    naming ``--scheduler`` (``--executor`` without distributed installed)."""
    try:
        from distributed.comm import get_address_host_port, parse_address
    except ImportError:
        raise ConfigError("--executor", "", "dask needs the distributed package: pip install -e '.[dask]'") from None
    try:  # a malformed address is refused before a Client exists (a failed one lingers until exit)
        host, port = get_address_host_port(address)
    except ValueError as err:
        raise ConfigError("--scheduler", "", f"{address!r} is not a scheduler address ({err}); expected e.g. "
                          "tcp://HOST:8786") from None
    return parse_address(address)[0], host, port


def connect_scheduler(address: str, timeout: float = CONNECT_S):
    """A Dask client of the scheduler at ``address``, or a ConfigError (one
    line) within ``timeout`` seconds of the call; a port where nothing
    listens is refused at once (distributed would retry it for the whole
    timeout)."""
    deadline = time.monotonic() + timeout
    protocol, host, port = check_address(address)
    from distributed import Client

    def unreachable(why: str) -> ConfigError:
        return ConfigError("--scheduler", "", f"cannot reach a Dask scheduler at {address!r} within {timeout:g} s "
                           f"({why}); start one (dask scheduler) or give its address, e.g. tcp://HOST:8786")

    if protocol in ("tcp", "tls"):
        try:  # one plain TCP connection first: refused or unroutable is known without distributed's retries
            socket.create_connection((host, port), timeout=max(deadline - time.monotonic(), 0.1)).close()
        except OSError as err:
            raise unreachable(err.strerror or type(err).__name__) from None
    with dask_logs_off():
        try:
            return Client(address, timeout=max(deadline - time.monotonic(), 0.5))
        except Exception as err:
            raise unreachable(" ".join(str(err).split())[:120] or type(err).__name__) from None


def close_scheduler(client) -> None:
    """Close a client of :func:`connect_scheduler` without distributed's log
    lines (a client whose scheduler was lost logs a traceback as it closes)."""
    with dask_logs_off():
        client.close()
