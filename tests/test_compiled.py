"""Issue 19, item 7: the compiled cache.

The NLP's functions compiled to C give the same results bit for bit as
CasADi's virtual machine; the cache lives in the user's cache directory,
keyed by the graph; concurrent builders of one key each get a whole library;
without a working compiler dampopt says so once and runs in the virtual
machine. The rest of the suite runs with ``DAMPOPT_COMPILE=off``
(conftest.py), where every study would be a new build."""

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from dampopt import Study
from dampopt.optimise import compiled
from test_determinism import starts_rows, without_run

ROOT = Path(__file__).resolve().parents[1]
#: a search small enough that the build, not the solves, is most of a test (each property holds for any search)
SMALL = {"multistart.starts": 4, "multistart.unscreened": 2, "multistart.tunnelling": 2, "multistart.seed": 5}
pytestmark = pytest.mark.skipif(compiled.compiler() is None, reason="no C compiler")


def _env(cache: Path, **extra: str) -> dict:
    """Compiling at -O0 only: the background -O1 build (tested on its own below) would change the cache's
    files while these tests count them."""
    return {**os.environ, "DAMPOPT_COMPILE": "o0", "DAMPOPT_CACHE_DIR": str(cache), **extra}


@pytest.mark.slow
def test_compiled_functions_give_the_virtual_machines_results_and_workers_load_the_library(tmp_path):
    """A run with compiled functions (built now, then loaded by two spawned
    workers) writes the result.json and starts.csv of a run in the virtual
    machine, but for the fields that record the run; the build happens once
    and is logged (logger ``dampopt``, shown here as an application would)."""
    cache = tmp_path / "cache"
    Study.from_yaml(ROOT / "configs/modelA.yaml").with_overrides(SMALL).run(tmp_path / "vm", workers=1)
    code = textwrap.dedent(f"""
        import logging
        from dampopt import Study
        logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
        s = Study.from_yaml({str(ROOT / 'configs/modelA.yaml')!r}).with_overrides({SMALL!r})
        s.run({str(tmp_path / 'c1')!r}, workers=1)
        s.run({str(tmp_path / 'c2')!r}, workers=2, start_method="spawn")
    """)
    out = subprocess.run([sys.executable, "-c", code], env=_env(cache), capture_output=True, text=True,
                         timeout=600, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stderr.count("dampopt.optimise.compiled: compiling modelA's NLPs") == 1, out.stderr
    assert len(list(cache.glob("nlp_*" + compiled.SUFFIX))) == 2  # the study's NLP and its screening NLP
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c1", "c2", "cache", "vm"]  # nothing in the cwd
    vm = without_run(json.loads((tmp_path / "vm" / "result.json").read_text()))
    for run in ("c1", "c2"):
        assert without_run(json.loads((tmp_path / run / "result.json").read_text())) == vm, run
        assert starts_rows(tmp_path / run) == starts_rows(tmp_path / "vm"), run


def _tiny() -> ca.Function:
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p")
    return ca.Function("nlp", [x, p], [(x[0] - p) ** 2 + x[1] ** 2, x[0] * x[1]], ["x", "p"], ["f", "g"])


@pytest.mark.slow
def test_two_processes_building_one_key_at_once_each_get_a_whole_library(tmp_path):
    code = textwrap.dedent("""
        import casadi as ca, sys
        sys.path.insert(0, %r)
        from test_compiled import _tiny
        from dampopt.optimise import compiled
        [path] = compiled.libraries([_tiny()], "tiny")
        s = ca.nlpsol("s", "ipopt", path, {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"})
        print(path, float(s(x0=[1, 1], p=2, lbg=-1, ubg=1)["x"][0]))
    """ % str(Path(__file__).parent))
    cache = tmp_path / "cache"
    jobs = [subprocess.Popen([sys.executable, "-c", code], env=_env(cache), stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, cwd=tmp_path) for _ in range(2)]
    outs = [j.communicate(timeout=300) for j in jobs]
    assert [j.returncode for j in jobs] == [0, 0], outs
    answers = {o.split()[0] for o, _ in outs}
    assert len(answers) == 1 and all(abs(float(o.split()[1]) - 2) < 1e-6 for o, _ in outs)
    assert sorted(p.name for p in cache.iterdir()) == [Path(answers.pop()).name]  # no build folder left


def _wait_for(path: Path, seconds: float = 120.0) -> None:
    t0 = time.monotonic()
    while not path.is_file():
        assert time.monotonic() - t0 < seconds, f"{path.name} not built in {seconds} s"
        time.sleep(0.2)


def test_a_first_run_leaves_an_o1_build_in_the_background_and_later_runs_load_it(monkeypatch, tmp_path):
    """The default mode: the first call builds at -O0 and returns that library, keeps the C, and at the
    process's exit (``start_background_builds``, called here as atexit would) one detached -O1 build of
    it starts, however many processes leave one; once that library is there, calls return it, the C is
    gone, and it computes what the -O0 library does, bit for bit. ``o0`` builds no -O1 library and keeps
    no C."""
    cache = tmp_path / "cache"
    monkeypatch.setenv("DAMPOPT_CACHE_DIR", str(cache))
    monkeypatch.delenv("DAMPOPT_COMPILE", raising=False)
    oracle = _tiny()
    o0 = cache / f"nlp_{compiled.key(oracle)}{compiled.SUFFIX}"
    o1 = cache / f"nlp_{compiled.key(oracle, compiled.UPGRADE_FLAGS)}{compiled.SUFFIX}"
    assert compiled.libraries([oracle], "tiny") == [str(o0)]
    assert not o1.exists()  # nothing starts before the exit
    compiled.start_background_builds()
    compiled.libraries([oracle], "tiny")  # a second run, ending before the first's background build does
    compiled.start_background_builds()
    _wait_for(o1)
    assert compiled.libraries([oracle], "tiny") == [str(o1)]
    for _ in range(50):  # the other run's builder found the C taken and left
        if sorted(p.name for p in cache.iterdir()) == sorted([o0.name, o1.name]):
            break
        time.sleep(0.1)
    assert sorted(p.name for p in cache.iterdir()) == sorted([o0.name, o1.name])
    args = [ca.DM([0.3, -1.7]), ca.DM(2.5), ca.DM(1.0), ca.DM(0.7)]
    hessians = [np.array(ca.external("nlp_hess_l", str(lib))(*args)) for lib in (o0, o1)]
    assert np.array_equal(*hessians) and np.any(hessians[0])
    monkeypatch.setenv("DAMPOPT_COMPILE", "o0")
    monkeypatch.setenv("DAMPOPT_CACHE_DIR", str(tmp_path / "other"))
    [path] = compiled.libraries([oracle], "tiny")
    compiled.start_background_builds()
    time.sleep(1.0)
    assert sorted(p.name for p in (tmp_path / "other").iterdir()) == [Path(path).name]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the address-space limit is Linux's")
def test_a_background_build_beyond_its_limits_is_stopped_and_the_o0_library_stays(monkeypatch, tmp_path):
    """A compiler that would need more than ``UPGRADE_MEMORY_MIB`` is stopped: no -O1 library, the C
    gone and a marker left (not tried again, the C not written again), the -O0 library returned as before."""
    cache = tmp_path / "cache"
    monkeypatch.setenv("DAMPOPT_CACHE_DIR", str(cache))
    monkeypatch.delenv("DAMPOPT_COMPILE", raising=False)
    monkeypatch.setattr(compiled, "UPGRADE_MEMORY_MIB", 8)  # below what the compiler needs to start
    oracle = _tiny()
    [o0] = compiled.libraries([oracle], "tiny")
    source = cache / f"nlp_{compiled.key(oracle, compiled.UPGRADE_FLAGS)}.c"
    assert source.is_file()
    compiled.start_background_builds()
    left = sorted([Path(o0).name, source.with_suffix(".stopped").name])
    for _ in range(100):
        if sorted(p.name for p in cache.iterdir()) == left:
            break
        time.sleep(0.1)
    assert sorted(p.name for p in cache.iterdir()) == left
    assert compiled.libraries([oracle], "tiny") == [o0]
    assert sorted(p.name for p in cache.iterdir()) == left


def test_an_o0_library_without_its_o1_build_gets_one_from_the_next_default_run(monkeypatch, tmp_path):
    """A cache filled under ``o0`` (or by a version before background builds) holds -O0 libraries and no
    C: the next run in the default mode writes the C again and leaves the -O1 build at its exit."""
    cache = tmp_path / "cache"
    monkeypatch.setenv("DAMPOPT_CACHE_DIR", str(cache))
    monkeypatch.setenv("DAMPOPT_COMPILE", "o0")
    oracle = _tiny()
    [o0] = compiled.libraries([oracle], "tiny")
    assert sorted(p.name for p in cache.iterdir()) == [Path(o0).name]
    monkeypatch.delenv("DAMPOPT_COMPILE")
    assert compiled.libraries([oracle], "tiny") == [o0]
    o1 = cache / f"nlp_{compiled.key(oracle, compiled.UPGRADE_FLAGS)}{compiled.SUFFIX}"
    source = o1.with_suffix(".c")
    assert source.is_file()
    # a builder has taken the C (renamed it, as the background build does): a run meanwhile writes none
    claimed = source.with_name(f".{source.stem}.test.c")
    source.rename(claimed)
    assert compiled.libraries([oracle], "tiny") == [o0] and not source.exists()
    claimed.rename(source)
    compiled.start_background_builds()
    _wait_for(o1)
    assert compiled.libraries([oracle], "tiny") == [str(o1)]


def test_the_cache_is_the_users_and_keyed_by_graph_casadi_and_compiler(monkeypatch, tmp_path):
    monkeypatch.delenv("DAMPOPT_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    if sys.platform.startswith("linux"):
        assert compiled.cache_dir() == tmp_path / "xdg" / "dampopt" / "compiled"
    a, b = _tiny(), _tiny()
    assert compiled.key(a) == compiled.key(b)
    x = ca.SX.sym("x", 2)
    other = ca.Function("nlp", [x, ca.SX.sym("p")], [x[0] ** 2, x[0] * x[1]], ["x", "p"], ["f", "g"])
    assert compiled.key(other) != compiled.key(a)
    before = compiled.key(a)
    monkeypatch.setattr(ca, "__version__", "0.0.0")
    assert compiled.key(b) != before


def test_an_nlp_whose_hessian_is_too_large_runs_in_the_virtual_machine_judged_once_unless_forced(monkeypatch, tmp_path):
    """Above MAX_HESSIAN_INSTRUCTIONS no build: the virtual machine, and a marker in the cache, so that
    the next run neither builds nor derives the Hessian again; DAMPOPT_COMPILE=force builds it."""
    monkeypatch.setenv("DAMPOPT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("DAMPOPT_COMPILE", raising=False)
    oracle = _tiny()
    functions = compiled.ipopt_functions(oracle)
    size = functions["nlp_hess_l"].n_instructions()
    monkeypatch.setattr(compiled, "MAX_HESSIAN_INSTRUCTIONS", size - 1)
    monkeypatch.setattr(compiled, "_build", lambda *a: pytest.fail("built an NLP above the cap"))
    assert compiled.libraries([oracle], "tiny's NLP") == [None]
    marker = tmp_path / "cache" / f"nlp_{compiled.key(oracle)}.large"
    assert marker.read_text() == f"{size}\n"
    monkeypatch.setattr(compiled, "ipopt_functions", lambda o: pytest.fail("judged the same graph again"))
    assert compiled.libraries([oracle], "tiny's NLP") == [None]
    built = []
    monkeypatch.setattr(compiled, "ipopt_functions", lambda o: functions)
    monkeypatch.setattr(compiled, "_build", lambda nlps, *a: built.append(len(nlps)))
    monkeypatch.setenv("DAMPOPT_COMPILE", "force")
    compiled.libraries([oracle], "tiny's NLP")
    assert built == [1]


def test_at_the_cap_it_is_compiled(monkeypatch, tmp_path):
    """At MAX_HESSIAN_INSTRUCTIONS itself the NLP is built, from the functions it was judged by."""
    monkeypatch.setenv("DAMPOPT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("DAMPOPT_COMPILE", raising=False)
    oracle = _tiny()
    monkeypatch.setattr(compiled, "MAX_HESSIAN_INSTRUCTIONS",
                        compiled.ipopt_functions(oracle)["nlp_hess_l"].n_instructions())
    built = []
    monkeypatch.setattr(compiled, "_build", lambda nlps, *a: built.extend(sorted(f for f in nlps[0][1])))
    compiled.libraries([oracle], "tiny's NLP")
    assert "nlp_hess_l" in built and "nlp_jac_g" in built
    assert not list((tmp_path / "cache").glob("*.large"))


@pytest.mark.slow
@pytest.mark.parametrize("cc", ["missing", "failing"])
def test_without_a_working_compiler_one_notice_and_the_virtual_machine(tmp_path, cc):
    """No compiler (``CC`` names none) or a build that fails: one
    DampoptWarning in the process, the optimisation runs in the virtual
    machine, nothing is left in the cache."""
    fake = tmp_path / "fakecc"
    fake.write_text("#!/bin/sh\n[ \"$1\" = --version ] && echo 'fakecc 1.0' && exit 0\necho 'nope' >&2; exit 1\n")
    fake.chmod(0o755)
    code = textwrap.dedent(f"""
        from dampopt import Study
        s = Study.from_yaml({str(ROOT / 'configs/modelA.yaml')!r}).with_overrides({SMALL!r})
        print(s.optimise(workers=1).objective.value)
        print(s.optimise(workers=1).objective.value)
    """)
    env = _env(tmp_path / "cache", CC=str(fake) if cc == "failing" else str(tmp_path / "no-such-cc"))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    notices = [line for line in out.stderr.splitlines() if "DampoptWarning: " in line and "virtual machine" in line]
    assert len(notices) == 1, out.stderr
    assert ("no C compiler" if cc == "missing" else "failed (nope)") in notices[0]
    assert len(set(out.stdout.split())) == 1, out.stdout
    assert not (tmp_path / "cache").exists() or not any((tmp_path / "cache").iterdir())


def test_responses_on_long_grids_are_compiled_and_equal_the_virtual_machines_bit_for_bit(monkeypatch, tmp_path):
    """A study's responses over a dense grid and over the harshness band (maps of at least
    ``COMPILED_POINTS`` frequencies) come from a library built once into the cache; every value is the
    virtual machine's; with compiling off the map is CasADi's own."""
    from dampopt.optimise.problem import StudyFunctions
    from dampopt.physics import response

    study = Study.from_yaml(ROOT / "configs/modelA.yaml").spec
    x = np.array([0.5 * (t.lower + t.upper) for t in study.tuned])
    f = np.geomspace(1.0, 30.0, 5000)
    monkeypatch.setenv("DAMPOPT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("DAMPOPT_COMPILE", "off")
    vm = StudyFunctions(study)
    a = vm.evaluate(x, f)  # the maps are made at the first evaluation
    monkeypatch.delenv("DAMPOPT_COMPILE")
    fast = StudyFunctions(study)
    b = fast.evaluate(x, f)
    assert np.array_equal(a.Z, b.Z) and np.array_equal(a.travel, b.travel)
    assert all(np.array_equal(a.metrics[m], b.metrics[m]) for m in a.metrics)
    built = sorted(p.name for p in (tmp_path / "cache").iterdir())
    assert len(built) == 1 and built[0].startswith("fn_")  # one map, CHUNK points, for every chunk
    assert fast.response._maps[response.CHUNK][0].class_name() == "External"
    assert vm.response._maps[response.CHUNK][0].class_name() != "External"
    few = fast.evaluate(x, f[:3])  # a refinement's few points: the virtual machine
    assert np.array_equal(few.Z, a.Z[..., :3]) and fast.response._maps[3][0].class_name() != "External"


def test_a_structures_views_find_their_library_by_the_keys_kept_at_the_first(monkeypatch):
    """A sweep's cases are views of one structure's NLP: its graph is
    serialised and hashed for the cache's keys once, and every later view
    (another case's numbers) hands compiled.libraries the same kept keys."""
    from dampopt.optimise.problem import load_libraries
    from dampopt.optimise.runner import Structures

    monkeypatch.setenv("DAMPOPT_COMPILE", "o0")
    hashed, handed = [], []
    real_keys = compiled.graph_keys
    monkeypatch.setattr(compiled, "graph_keys", lambda oracle: hashed.append(oracle) or real_keys(oracle))
    monkeypatch.setattr(compiled, "libraries",
                        lambda oracles, label, keys=None: handed.append(keys) or [None] * len(oracles))
    study = Study.from_yaml(ROOT / "configs/modelA.yaml")
    structures = Structures()
    for limit in (0.3, 0.5, 0.8):  # three cases: the decoupler mass bound moved
        view = structures.nlp(study.with_overrides({"tuned.mL.upper": limit}).spec, "modelA")
        load_libraries([view, view.coarse])
    assert len(hashed) == 2  # the study's NLP and its coarse one, each once
    assert handed[0] == handed[1] == handed[2] == [real_keys(o) for o in hashed]
