"""dampopt: design optimisation of frequency-dependent shock absorbers.

Implements Urbaniak (2006), "A shock absorber with an integrated hydraulic-
mount decoupler". The Python API:

* ``Study.from_yaml(path)`` / ``Study.from_dict(config)`` / ``study.with_overrides({...})``
* ``study.optimise(workers=…, starts=…, progress=…)`` and ``study.evaluate(params)`` → ``Result``
* ``Result``: typed result.json sections, ``.to_dict()``, ``.save(folder)``, ``.plot(kind, ax)``,
  ``.starts`` and ``.basins_table``; ``Result.load(folder)``
* ``Sweep.from_yaml(path).run(out, workers=…, executor="local" | "tcp://…" | Client)`` and ``Sweep.load(folder)`` → ``SweepResults``
  (``.table``, ``.to_frame()``, ``.results()``, ``.plot_improvement(ax=…)``)
* ``MODELS``: the absorber models by config name
* errors: ``DampoptError`` and its kinds (``InputError``/``ConfigError``, ``OutputFolderError``, ``StoreError``,
  ``SolverUnavailable``, ``ClusterLost``, ``NoFeasibleStart``), each one line

Lower level: ``load_study`` (the typed study the optimiser sees),
``dampopt.optimise.runner.optimise``/``evaluate`` (an ``Outcome``),
``summarise`` (Outcome → Result). ``dampopt.optimise`` is the subpackage,
never a function.

Library code never prints: it logs to ``logging.getLogger("dampopt")`` (a
NullHandler here; the command line shows it on stderr), warns through
``warnings`` (``DampoptWarning``) and reports progress to a callback.
"""

import os as _os
import sys as _sys

if _os.name != "posix":  # a sweep folder's fcntl lock, os.kill(pid, 0) liveness probes (docs/development.md)
    raise ImportError(f"dampopt runs on POSIX systems only (Linux, macOS), not on {_sys.platform} ({_os.name})")

import gc as _gc  # noqa: E402
import logging as _logging  # noqa: E402

_logging.getLogger("dampopt").addHandler(_logging.NullHandler())

# imported with the garbage collector paused: the classes, schemas and
# CasADi bindings the import makes are no garbage, yet Python 3.11 collects
# through them many times on the way (docs/benchmarks.md, "Exit and
# import"); it is enabled again at once unless it was off
_collecting = _gc.isenabled()
_gc.disable()
try:
    from .api import Study, Sweep, SweepResults  # noqa: E402 (after the platform check)
    from .config.errors import ConfigError
    from .errors import (ClusterLost, DampoptError, DampoptWarning, InputError, InputTypeError, NoFeasibleStart,
                         OutputFolderError, SolverUnavailable, StoreError, WorkerLost, NonFiniteDesign)
    from .config.reader import load_study
    from .models import MODELS, Model, Ports
    from .optimise.runner import Outcome
    from .results.postprocess import summarise
    from .results.result import Result
finally:
    if _collecting:
        _gc.enable()

__all__ = ["Study", "Sweep", "SweepResults", "Result", "ConfigError", "MODELS", "Model", "Ports", "load_study",
           "summarise", "Outcome", "DampoptError", "InputError", "InputTypeError", "OutputFolderError", "StoreError",
           "SolverUnavailable", "ClusterLost", "WorkerLost", "NoFeasibleStart", "NonFiniteDesign", "DampoptWarning"]
