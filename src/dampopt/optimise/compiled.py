"""The NLP's functions compiled to C once, kept in the user's cache directory.

IPOPT spends much of a solve evaluating the NLP's functions in CasADi's
virtual machine (the Hessian of the Lagrangian most of it); the same
functions as generated C (``Function.generate_dependencies``, CasADi's own
route to a compiled NLP) evaluate several times faster (docs/benchmarks.md,
"Compiled functions"). A library is built on first use, with one progress
line (logged), and kept in ``cache_dir()``, named by a key of everything that decides
its code: the NLP's graph (its serialisation), CasADi's version, the
compiler's identity and ``FLAGS``. So a later run, a worker process or a
sweep case with the same graph loads it instead of compiling.

Bit-identical results: the flags never let the compiler contract a·b + c
into one rounding (``-ffp-contract=off``, FMA being the baseline of some
targets) or reorder arithmetic (no ``-ffast-math``, no ``-O3 -march=native``,
which moved 30 of 36 shipped objectives beyond 1e-9), so the compiled
functions round as the virtual machine does (tests/test_compiled.py).

Safe under concurrent writers: each build happens in a folder of its own
inside the cache and its library is renamed into place in one step, so a
reader sees a whole library or none; two processes building the same key at
once each write the same bytes. Without a C compiler, or where a build
fails, dampopt uses the virtual machine, saying so once per process (a
``DampoptWarning``). The build's progress is logged (``logging``, logger
``dampopt``: the command line shows it on stderr).
Two levels. A first run builds at ``FLAGS`` (``-O0``: seconds) and keeps
the generated C in the cache; when the process exits, a detached compiler
process at the lowest priority builds it again at ``UPGRADE_FLAGS`` (``-O1``: faster to
evaluate, several times as long to build: docs/benchmarks.md), and later
runs load that library once it is there. Both round alike (the flags
above), so which one a run loads never changes a result. ``DAMPOPT_COMPILE`` (``Mode``): ``off`` chooses
the virtual machine (the test suite does, where every study is a new graph);
``o0`` builds at ``-O0`` only, with no background build; ``force`` also
compiles an NLP whose Hessian of the Lagrangian has more than
``MAX_HESSIAN_INSTRUCTIONS``, which otherwise runs in the virtual machine:
straight-line C that long (tens of MB of machine code) runs slower than the
virtual machine's loop over the same instructions and takes minutes to
build (``benchmarks/compiled_by_size.py``). The Hessian is derived once to
judge it; a graph judged too large leaves a marker in the cache
(``nlp_<key>.large``), so that later runs do not derive it again.

``function`` compiles one Function the same way (the responses mapped over
a long frequency grid, which verification evaluates: ``fn_<key>``): a few
hundred instructions, built at ``-O1`` at once in a tenth of a second.
"""

from __future__ import annotations

import atexit
import hashlib
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time
import uuid
from contextlib import contextmanager
from enum import Enum
from functools import cache
from pathlib import Path
from typing import Iterator, NamedTuple

import casadi as ca

from ..errors import warn_once

#: the first build's flags: ``-O0`` builds in seconds, where the run waits for it
#: (docs/benchmarks.md, "Compiled functions"); never ``-O3 -march=native``
FLAGS = ("-O0", "-ffp-contract=off", "-fno-fast-math", "-fPIC", "-shared")
#: the background build's flags: the same rounding, faster functions (docs/benchmarks.md)
UPGRADE_FLAGS = ("-O1", *FLAGS[1:])
#: bumped when the way a library is generated or judged changes (a new key for every graph; 2: judged by
#: the size of its Hessian, ``MAX_HESSIAN_INSTRUCTIONS``, so that no graph keeps a library built before)
FORMAT = 2
#: the environment variable that chooses the ``Mode``
SWITCH = "DAMPOPT_COMPILE"
#: NLPs whose Hessian of the Lagrangian has more CasADi instructions than this run in the virtual machine
#: unless forced: compiled, they run slower (module docstring)
MAX_HESSIAN_INSTRUCTIONS = 200_000
SUFFIX = ".dylib" if sys.platform == "darwin" else ".so"

log = logging.getLogger(__name__)


class Mode(Enum):
    """How dampopt compiles, from ``DAMPOPT_COMPILE``."""
    OFF = "off"      # the virtual machine (also ``0``, ``no``, ``false``)
    ON = "on"        # the default: ``FLAGS`` now, ``UPGRADE_FLAGS`` in the background for later runs
    O0 = "o0"        # ``FLAGS`` only
    FORCE = "force"  # as ON, and NLPs above ``MAX_HESSIAN_INSTRUCTIONS`` too


def mode() -> Mode:
    value = os.environ.get(SWITCH, "").strip().lower()
    if value in ("off", "0", "no", "false"):
        return Mode.OFF
    return Mode(value) if value in ("o0", "force") else Mode.ON


def enabled() -> bool:
    """Whether dampopt compiles (``DAMPOPT_COMPILE`` is not ``off``)."""
    return mode() is not Mode.OFF


def cache_dir() -> Path:
    """Where libraries are kept: ``$DAMPOPT_CACHE_DIR``, else the platform's
    user cache (``$XDG_CACHE_HOME`` or ``~/.cache`` on Linux,
    ``~/Library/Caches`` on macOS) / dampopt; never inside a checkout."""
    if os.environ.get("DAMPOPT_CACHE_DIR"):
        return Path(os.environ["DAMPOPT_CACHE_DIR"]).expanduser()
    if sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "dampopt" / "compiled"


@cache
def compiler() -> tuple[str, str] | None:
    """(the C compiler's command, its identity: the first line of ``--version``),
    or None where there is none. ``$CC`` if set, else ``cc``, ``gcc``, ``clang``."""
    for name in ([os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc", "clang"]):
        path = shutil.which(name)
        if not path:
            continue
        try:
            out = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.SubprocessError):
            continue
        if out.returncode == 0 and out.stdout.strip():
            return path, out.stdout.splitlines()[0].strip()
    return None


def key(oracle: ca.Function | str, flags: tuple[str, ...] = FLAGS) -> str:
    """The cache key of an NLP's library: sha256 of the graph (``oracle`` or
    its serialisation), CasADi's version, the compiler's identity, the
    ``flags`` and ``FORMAT``."""
    cc = compiler()
    h = hashlib.sha256()
    for part in (str(FORMAT), ca.__version__, cc[1] if cc else "", " ".join(flags)):  # type: ignore[attr-defined]  # casadi's stubs omit __version__
        h.update(part.encode() + b"\0")
    h.update((oracle if isinstance(oracle, str) else oracle.serialize()).encode())
    return h.hexdigest()[:32]


class Keys(NamedTuple):
    """The cache keys of an NLP's library (``key``): built at ``FLAGS``, and
    upgraded in the background at ``UPGRADE_FLAGS``."""

    first: str
    upgraded: str


def graph_keys(oracle: ca.Function) -> Keys:
    """``oracle``'s cache keys; its graph serialised once for both."""
    graph = oracle.serialize()
    return Keys(key(graph), key(graph, UPGRADE_FLAGS))


def libraries(oracles: list[ca.Function], label: str, keys: list[Keys] | None = None) -> list[str | None]:
    """The paths of the compiled libraries (IPOPT's functions of an NLP: f, g,
    their derivatives and the Hessian of the Lagrangian) of ``oracles``, those
    the cache lacks built now, side by side, with one progress line naming
    them as ``label``; None for each where compiling is off, no compiler is
    found, its Hessian is too large (``MAX_HESSIAN_INSTRUCTIONS``) or the build
    failed (the virtual machine is used then). ``keys``: the oracles'
    ``graph_keys``, where the caller kept them (a sweep's cases share a graph:
    serialising and hashing it again cost each case 1.7 ms,
    ``benchmarks/sweep_case_profile.py``)."""
    if not enabled() or not oracles:
        return [None] * len(oracles)
    cc = compiler()
    if cc is None:
        warn_once(NO_COMPILER)
        return [None] * len(oracles)
    how = mode()
    folder = cache_dir()
    keys = keys or [graph_keys(oracle) for oracle in oracles]
    targets = [folder / f"nlp_{k.first}{SUFFIX}" for k in keys]
    # the background build's library and, until it has taken it, the C it builds from
    upgraded = [folder / f"nlp_{k.upgraded}{SUFFIX}" for k in keys]
    keep = how is not Mode.O0 and shutil.which("sh") is not None  # what ``start_background_builds`` needs
    sources = [u.with_suffix(".c") if keep else None for u in upgraded]
    todo: list[tuple[int, dict[str, ca.Function]]] = []
    try:
        for i, (oracle, target) in enumerate(zip(oracles, targets)):
            large = folder / f"nlp_{keys[i].first}.large"
            if upgraded[i].is_file() or (large.is_file() and how is not Mode.FORCE):
                continue
            source = sources[i]
            if target.is_file():
                # an -O0 library whose -O1 build never started (it was built under o0, or by a
                # version before background builds): its C again, for one; once, if that build stops
                if source is not None and not _upgrade_known(source, upgraded[i]):
                    _generate_source(oracle, ipopt_functions(oracle), folder, source)
                continue
            functions = ipopt_functions(oracle)
            size = functions["nlp_hess_l"].n_instructions()
            if size > MAX_HESSIAN_INSTRUCTIONS and how is not Mode.FORCE:
                log.info("%s: the virtual machine runs NLP %d of %d (its Hessian has %d instructions, more than "
                         "%d: compiled, it would run slower; %s=force compiles it)", label, i + 1, len(oracles),
                         size, MAX_HESSIAN_INSTRUCTIONS, SWITCH)
                _write(folder, large, f"{size}\n")
                continue
            todo.append((i, functions))
        if todo:
            _build([(oracles[i], functions) for i, functions in todo], cc[0], folder, [targets[i] for i, _ in todo],
                   [sources[i] for i, _ in todo], label)
        for source, target in zip(sources, upgraded):
            if source is not None and source.is_file():
                _pending[source] = (cc[0], target)
    except (OSError, subprocess.SubprocessError, RuntimeError) as err:
        _failed(cc[0], f"compiling {label} failed ({str(err).strip().splitlines()[0][:200]}): "
                "their functions run in CasADi's virtual machine")
    return [str(u) if u.is_file() else str(t) if t.is_file() else None for u, t in zip(upgraded, targets)]


#: the compilers a build failed with in this process: one notice for them, and ``function`` no longer tries
_broken: set[str] = set()


def _failed(cc: str, notice: str) -> None:
    """A build with ``cc`` failed: ``notice`` if it is the first of this process's with that compiler."""
    if cc not in _broken:
        _broken.add(cc)
        warn_once(notice)


#: the notice, once a process, that there is no compiler (``libraries``, ``function``)
NO_COMPILER = "no C compiler found: the NLP's functions run in CasADi's virtual machine (slower)"

#: a Function with more instructions than this is not compiled by ``function`` (it runs in the virtual machine)
MAX_FUNCTION_INSTRUCTIONS = 50_000


def function(f: ca.Function, graph: str | None = None) -> ca.Function:
    """``f`` compiled, for a Function evaluated on long grids (a response
    mapped over 2048 frequencies): the library from the cache, or built now
    at ``UPGRADE_FLAGS`` (``FLAGS`` under ``o0``), which for a response of a
    few hundred instructions takes a tenth of a second (no background
    build). ``f`` itself where compiling is off, no compiler is found, it
    has more than ``MAX_FUNCTION_INSTRUCTIONS`` or the build failed. Loaded
    as ``ca.external``: the same inputs, outputs and rounding. ``graph``:
    what determines ``f`` wholly, for its cache key, where that is cheaper
    than ``f``'s serialisation (a map: the mapped Function's and the map's
    parameters; a 2048-point map serialises to 1.4 MB in 16 ms, its
    Function to 20 kB in 0.3 ms)."""
    if not enabled() or f.n_instructions() > MAX_FUNCTION_INSTRUCTIONS:
        return f
    cc = compiler()
    if cc is None:
        warn_once(NO_COMPILER)
        return f
    if cc[0] in _broken:
        return f
    flags = FLAGS if mode() is Mode.O0 else UPGRADE_FLAGS
    folder = cache_dir()
    target = folder / f"fn_{key(graph if graph is not None else f.serialize(), flags)}{SUFFIX}"
    try:
        if not target.is_file():
            with _work(folder) as work:
                _generate(f, {}, work, "fn.c")
                subprocess.run([cc[0], *flags, "fn.c", "-o", f"fn{SUFFIX}", "-lm"], cwd=work, check=True,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=600)
                os.replace(work / f"fn{SUFFIX}", target)
        return ca.external(f.name(), str(target))
    except (OSError, subprocess.SubprocessError, RuntimeError) as err:
        _failed(cc[0], f"compiling {f.name()} failed ({str(err).strip().splitlines()[0][:200]}): "
                "it runs in CasADi's virtual machine")
        return f


def ipopt_functions(oracle: ca.Function) -> dict[str, ca.Function]:
    """The functions IPOPT's interface evaluates for the NLP ``oracle``
    (``nlp_hess_l``, ``nlp_jac_g``, …), derived by an nlpsol of it."""
    solver = ca.nlpsol("nlp", "ipopt", oracle)
    return {name: solver.get_function(name) for name in solver.get_function()}


def _write(folder: Path, path: Path, text: str) -> None:
    """``text`` into ``path`` in one step (a reader sees the whole file or none)."""
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".marker-", dir=folder)
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def _build(nlps: list[tuple[ca.Function, dict[str, ca.Function]]], cc: str, folder: Path, targets: list[Path],
           sources: list[Path | None], label: str, flags: tuple[str, ...] = FLAGS) -> None:
    """Generate each library's C (an oracle and its ``ipopt_functions``) in a
    folder of this build's own, compile them side by side at ``flags`` (one
    compiler process each), rename each into place, and its C to ``sources``
    (where not None) for the background build."""
    t0 = time.perf_counter()
    log.info("compiling %s to C, once (cached in %s) …", label, folder)
    with _work(folder) as work:
        jobs = []
        for i, (oracle, functions) in enumerate(nlps):
            _generate(oracle, functions, work, f"nlp{i}.c")
            jobs.append(subprocess.Popen([cc, *flags, f"nlp{i}.c", "-o", f"nlp{i}{SUFFIX}", "-lm"], cwd=work,
                                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True))
        for i, job in enumerate(jobs):
            out, _ = job.communicate(timeout=3600)
            if job.returncode != 0:
                raise RuntimeError((out or f"{cc} exited {job.returncode}").strip())
            os.replace(work / f"nlp{i}{SUFFIX}", targets[i])
            source = sources[i]
            if source is not None:
                os.replace(work / f"nlp{i}.c", source)
    log.info("compiled %s in %.0f s", label, time.perf_counter() - t0)


@contextmanager
def _work(folder: Path) -> Iterator[Path]:
    """A build's own folder inside the cache ``folder`` (made if missing), removed after it: what is
    renamed out of it into the cache appears whole (concurrent writers never share one)."""
    folder.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=".build-", dir=folder))
    try:
        yield work
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _upgrade_known(source: Path, upgraded: Path) -> bool:
    """The -O1 build of ``upgraded`` is waiting (its C ``source``), under way (the C taken by a
    builder, renamed ``.<stem>.<tag>.c``) or was stopped (its marker): nothing to start again."""
    return (source.is_file() or upgraded.with_suffix(".stopped").is_file()
            or any(source.parent.glob(f".{source.stem}.*.c")))


def _generate(oracle: ca.Function, functions: dict[str, ca.Function], folder: Path, name: str) -> None:
    """The C of a library into ``folder``/``name``: for an NLP what ``generate_dependencies``
    writes (the oracle and the functions IPOPT's interface evaluates), not into the working directory."""
    cg = ca.CodeGenerator(name, {"with_header": False})
    cg.add(oracle)
    for f in functions.values():
        cg.add(f)
    cg.generate(f"{folder}{os.sep}")


def _generate_source(oracle: ca.Function, functions: dict[str, ca.Function], folder: Path, source: Path) -> None:
    """The C of an NLP's library as ``source`` (renamed into place whole), for a background build."""
    with _work(folder) as work:
        _generate(oracle, functions, work, "nlp.c")
        os.replace(work / "nlp.c", source)


#: a background build's compiler is stopped beyond this CPU time (s) or address space (MiB): at -O1 gcc's
#: time and memory do not follow a graph's size (one shipped NLP took over 7 minutes and 6 GiB;
#: docs/benchmarks.md); a stopped (or failed) build leaves the -O0 library in use and a marker
#: ``nlp_<key>.stopped``, so that it is not tried again
UPGRADE_CPU_SECONDS = 300
UPGRADE_MEMORY_MIB = 3072

#: the background build, in ``sh``: take the C by renaming it (one builder per source however many runs
#: start one), compile within the limits above (the address space where the shell can limit it), rename
#: the library into place
_UPGRADE = ('src=$1 claimed=$2 tmp=$3 target=$4 cpu=$5 kib=$6 stopped=$7; shift 7; '
            # its own session is its own scheduling group where Linux groups by session (autogroup):
            # nice 19 for the group too, or it takes half the machine from the user's runs
            'echo 19 > /proc/self/autogroup 2>/dev/null; '
            '( mv -- "$src" "$claimed" 2>/dev/null || exit 0; '
            '( ulimit -t "$cpu" || exit 1; ulimit -v "$kib" 2>/dev/null; exec "$@" ) && mv -f -- "$tmp" "$target" '
            '|| : > "$stopped"; rm -f -- "$tmp" "$claimed" ) </dev/null >/dev/null 2>&1 &')


#: the background builds this process leaves at its exit: C source -> (compiler, library)
_pending: dict[Path, tuple[str, Path]] = {}


@atexit.register
def start_background_builds() -> None:
    """Start the ``-O1`` build of each C source this process left, each in a
    detached process at the lowest priority (``nice``, and its session's
    scheduling group's where Linux groups by session: without it a build takes
    half the machine from the runs that follow, docs/benchmarks.md) that
    outlives this one, in its own session (an interrupt does not stop it). At exit, so that it
    does not compete with the run that built the ``-O0`` library: started
    during it, even at the lowest priority, they made a cold quick start
    slower (docs/benchmarks.md)."""
    sh, nice = shutil.which("sh") or "sh", shutil.which("nice")
    while _pending:
        source, (cc, target) = _pending.popitem()
        tag = f"{os.getpid()}-{uuid.uuid4().hex[:8]}"
        claimed, tmp = source.with_name(f".{source.stem}.{tag}.c"), target.with_name(f".{target.name}.{tag}")
        command = [*([nice, "-n", "19"] if nice else []), cc, *UPGRADE_FLAGS, str(claimed), "-o", str(tmp), "-lm"]
        # the outer shell starts the build in the background and exits at once
        try:
            subprocess.run([sh, "-c", _UPGRADE, "sh", str(source), str(claimed), str(tmp), str(target),
                            str(UPGRADE_CPU_SECONDS), str(UPGRADE_MEMORY_MIB * 1024), str(target.with_suffix(".stopped")),
                            *command],
                           stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           start_new_session=True, timeout=60, check=False)
        except (OSError, subprocess.SubprocessError):  # the -O0 library stays in use
            continue
