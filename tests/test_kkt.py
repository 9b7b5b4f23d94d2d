"""The arrowhead KKT solver (``arrow_ldl.c``) against NumPy, through the MA27
calling sequence IPOPT uses (analysis, factorization, solve), and inside IPOPT
against MUMPS; the IPOPT loaded is one the calling sequence was checked
against; ``linear_solver`` from the config and ``--linear-solver`` reach the
NLP and the results, and ``arrow`` without the library, or on an IPOPT it was
not verified on, is refused (``auto`` falls back to MUMPS with a warning)."""

import ctypes
import json
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from refusal import small_study

from dampopt import DampoptWarning, errors, load_study
from dampopt.optimise import kkt
from dampopt.optimise.problem import StudyFunctions
from dampopt.optimise.runner import Grids, study_nlp
from refusal import run_cli

INT, DBL = ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_double)


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(INT if a.dtype == np.int32 else DBL)


def _byref(*values):
    return [ctypes.byref(v) for v in values]


def ma27_solve(A: np.ndarray, b: np.ndarray, duplicate: bool = False, pivtol: float = 1e-8,
               pattern: np.ndarray | None = None, info_out: list | None = None) -> tuple[np.ndarray, int, int]:
    """x with A x = b, the number of negative eigenvalues and the MA27 flag,
    from the lower triangle of A as triplets (1-based, as IPOPT passes them;
    with ``duplicate`` every entry split in two, which MA27 sums), with
    IPOPT's default pivot tolerance. ``pattern``: the entries to pass (zeros
    included, as IPOPT passes its structure), by default A's nonzeros.
    ``info_out`` gets the factorization's INFO and the number of entries passed."""
    lib = ctypes.CDLL(kkt.library())
    n = A.shape[0]
    r, c = np.nonzero(np.tril(A if pattern is None else pattern))
    vals = A[r, c]
    if duplicate:
        r, c, vals = np.tile(r, 2), np.tile(c, 2), np.concatenate([0.25 * vals, 0.75 * vals])
    irn, icn = (r + 1).astype(np.int32), (c + 1).astype(np.int32)
    icntl, cntl, info = np.zeros(30, np.int32), np.zeros(5), np.zeros(20, np.int32)
    lib.ma27id_(_ptr(icntl), _ptr(cntl))
    cntl[0] = pivtol  # as IPOPT sets it before each factorization
    ikeep, iw1, iw0 = np.zeros(3 * n, np.int32), np.zeros(2 * n, np.int32), np.zeros(1, np.int32)
    N, NZ, nsteps, iflag, liw0, ops = (ctypes.c_int(n), ctypes.c_int(len(vals)), ctypes.c_int(0),
                                       ctypes.c_int(0), ctypes.c_int(1), ctypes.c_double(0))
    lib.ma27ad_(*_byref(N, NZ), _ptr(irn), _ptr(icn), _ptr(iw0), ctypes.byref(liw0), _ptr(ikeep), _ptr(iw1),
                *_byref(nsteps, iflag), _ptr(icntl), _ptr(cntl), _ptr(info), ctypes.byref(ops))
    assert info[0] == 0
    a = np.zeros(int(info[4]))
    a[:len(vals)] = vals
    iw = np.zeros(int(info[5]), np.int32)
    LA, LIW, maxfrt = ctypes.c_int(len(a)), ctypes.c_int(len(iw)), ctypes.c_int(0)
    while True:
        lib.ma27bd_(*_byref(N, NZ), _ptr(irn), _ptr(icn), _ptr(a), ctypes.byref(LA), _ptr(iw), ctypes.byref(LIW),
                    _ptr(ikeep), *_byref(nsteps, maxfrt), _ptr(iw1), _ptr(icntl), _ptr(cntl), _ptr(info))
        if info[0] != -4:  # A too small for the delayed pivots: IPOPT enlarges it, refills it, calls again
            break
        a = np.zeros(int(info[1]))
        a[:len(vals)] = vals
        LA = ctypes.c_int(len(a))
    if info_out is not None:
        info_out.extend([info.copy(), len(vals)])
    negative, flag = int(info[14]), int(info[0])
    x, w = b.astype(float).copy(), np.zeros(maxfrt.value)
    # the last argument: INFO in HSL, IPOPT's CNTL[5] before 3.14.14 (passed here), so never written
    last = np.arange(1.0, 6.0)
    lib.ma27cd_(ctypes.byref(N), _ptr(a), ctypes.byref(LA), _ptr(iw), ctypes.byref(LIW), _ptr(w),
                ctypes.byref(maxfrt), _ptr(x), _ptr(iw1), ctypes.byref(nsteps), _ptr(icntl), _ptr(last))
    assert np.array_equal(last, np.arange(1.0, 6.0)), "ma27cd_ wrote its last argument"
    return x, negative, flag


def augmented_system(n_x: int, m: int, rng, m_eq: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """IPOPT's augmented system for n_x variables, m inequality rows and m_eq
    equality rows (variables, slacks, inequality and equality multipliers),
    barrier terms spanning 16 decades, in a random order; and its structure
    (the equality multipliers' diagonal is there even where δc is 0)."""
    W = rng.standard_normal((n_x, n_x))
    J = rng.standard_normal((m + m_eq, n_x))
    n = n_x + 2 * m + m_eq
    K = np.zeros((n, n))
    K[:n_x, :n_x] = W + W.T + np.diag(np.exp(rng.uniform(-3, 3, n_x)))
    s, y, y_eq = slice(n_x, n_x + m), slice(n_x + m, n_x + 2 * m), slice(n_x + 2 * m, n)
    K[s, s] = np.diag(np.exp(rng.uniform(-18, 18, m)))
    K[n_x + m:, :n_x], K[:n_x, n_x + m:] = J, J.T
    K[y, s], K[s, y] = -np.eye(m), -np.eye(m)
    delta_c = 1e-8 * rng.integers(0, 2)
    K[y, y] = -delta_c * np.eye(m)
    K[y_eq, y_eq] = -delta_c * np.eye(m_eq)
    pattern = (K != 0) | np.eye(n, dtype=bool)
    p = rng.permutation(n)
    return K[np.ix_(p, p)], pattern[np.ix_(p, p)]


def random_sparse(n: int, rng) -> np.ndarray:
    """Symmetric, indefinite, three entries a row: components too big to stay sparse."""
    A = np.diag(rng.standard_normal(n))
    for i in range(n):
        for j in rng.choice(n, 3):
            v = rng.standard_normal()
            A[i, j] += v
            A[j, i] += v
    return A


def _equilibrated(A: np.ndarray) -> np.ndarray:
    """D A D with D diagonal positive (Ruiz scaling): the same inertia (Sylvester's
    law), but eigenvalues eigvalsh can resolve where A's barrier terms span 16 decades."""
    for _ in range(20):
        d = 1 / np.sqrt(np.maximum(np.max(np.abs(A), axis=1), 1e-300))
        A = d[:, None] * A * d[None, :]
    return A


def _check(A: np.ndarray, rng, duplicate: bool = False, pivtol: float = 1e-8, pattern=None) -> None:
    b = rng.standard_normal(A.shape[0])
    x, negative, flag = ma27_solve(A, b, duplicate, pivtol, pattern)
    assert flag == 0
    ev = np.linalg.eigvalsh(_equilibrated(A))
    # the inertia IPOPT's correction relies on, where eigvalsh resolves every sign
    # (5 of the 40 augmented systems are singular to rounding even equilibrated)
    if np.min(np.abs(ev)) > 1e3 * np.finfo(float).eps * len(ev) * np.max(np.abs(ev)):
        assert negative == int(np.sum(ev < 0))
    residual = np.linalg.norm(A @ x - b) / (np.linalg.norm(A, 1) * np.linalg.norm(x) + np.linalg.norm(b))
    assert residual < 1e-12


@pytest.mark.parametrize("seed", range(40))
def test_augmented_systems(seed):
    rng = np.random.default_rng(seed)
    n_x = int(rng.integers(2, 12))
    K, pattern = augmented_system(n_x, int(rng.integers(1, 300)), rng, m_eq=seed % 3 * int(rng.integers(1, n_x)))
    _check(K, rng, duplicate=seed % 2 == 1, pattern=pattern, pivtol=(1e-8, 1e-4, 0.1)[seed % 3])


@pytest.mark.parametrize("eps, pivtol", [(0.0, 1e-8), (1e-12, 1e-8), (1e-8, 1e-4)])
def test_component_pivot_delayed(eps, pivtol):
    """A hub and 32 leaves, one leaf with a (near-)zero diagonal coupled
    strongly to the hub: nonsingular (condition ~5) but the leaf cannot be
    eliminated before the hub (growth 1/eps, beyond 1/pivtol); it must be
    pivoted with it."""
    A = np.diag([1.0, eps] + [3.0] * 31)
    A[0, 2:] = A[2:, 0] = 0.1
    A[0, 1] = A[1, 0] = 1.0
    _check(A, np.random.default_rng(0), pivtol=pivtol, pattern=(A != 0) | np.eye(33, dtype=bool))


@pytest.mark.parametrize("pivtol", [1e-8, 1e-4])
def test_strongly_active_rows_delay_only_their_multipliers(pivtol):
    """Every row strongly active (slack term 1e10): no pair can be eliminated
    whole (its multiplier's coupling would grow by 1e10), but its slack can
    (pivot 1e10, growth 1e-10), so S holds the variables and one multiplier
    a row, not both nodes of every row, as MA27 would do; the solve and the
    inertia as before."""
    rng = np.random.default_rng(7)
    n_x, m = 8, 60
    K, pattern = augmented_system(n_x, m, rng)
    slacks = np.flatnonzero(np.sum(K != 0, axis=1) == 2)  # a slack's row: its diagonal and its multiplier
    assert len(slacks) == m
    multipliers = [int(np.flatnonzero(K[i])[np.flatnonzero(K[i]) != i][0]) for i in slacks]
    K[slacks, slacks] = 1e10
    K[multipliers, multipliers] = 0.0  # no δc: a pair's growth is then 1e10 |J|, not at most |J| / δc
    info: list = []
    _check(K, rng, pivtol=pivtol, pattern=pattern)
    ma27_solve(K, np.ones(len(K)), pivtol=pivtol, pattern=pattern, info_out=info)
    (inf, nz), k = info, 2
    ns = int(round(np.sqrt(inf[8] - nz - m * (k * k + k * n_x) - 1)))
    assert ns == n_x + m, (ns, n_x + m)


@pytest.mark.parametrize("seed", range(20))
def test_general_symmetric(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(1, 30))
    A = rng.standard_normal((n, n))
    _check(A + A.T, rng)                         # dense: one component
    _check(random_sparse(int(rng.integers(40, 150)), rng), rng)


def test_exact_zero_pivot_is_singular():
    A = np.diag([2.0, -1.0, 0.0])
    _, negative, flag = ma27_solve(A, np.ones(3))
    assert (flag, negative) == (3, 1)  # MA27's "rank deficient"; IPOPT then regularizes


def test_ipopt_same_optimum_with_either_solver():
    study = load_study("configs/modelA.yaml")
    fns, grids = StudyFunctions(study), Grids(study)
    # from the thesis' optimum (fmincon's local one), which both leave for dampopt's
    z0 = np.array([t.to_unit(study.reference["optimum"][t.name]) for t in study.tuned])
    results = {ls: study_nlp(fns, grids, ls).solve(z0) for ls in ("arrow", "mumps")}
    assert all(r.success for r in results.values())
    assert results["arrow"].objective == pytest.approx(results["mumps"].objective, rel=1e-6)


def test_unknown_linear_solver():
    with pytest.raises(ValueError, match="expected one of"):
        kkt.resolve("ma57")


def test_mumps_where_the_library_was_not_built(monkeypatch, capsys):
    """``auto`` falls back to MUMPS with a DampoptWarning (nothing printed); ``arrow`` is refused."""
    monkeypatch.setattr(kkt, "library", lambda: None)
    monkeypatch.setattr(errors, "_warned", set())  # as in a new process
    with pytest.warns(DampoptWarning) as caught:
        assert kkt.resolve() == "mumps"
        assert kkt.ipopt_options()["ipopt.linear_solver"] == "mumps"
    assert str(caught[0].message) == kkt.FALLBACK_NOTICE and capsys.readouterr().err == ""
    assert "1.2–3.8× slower" in kkt.FALLBACK_NOTICE  # README's benchmarks/linear_solver.py table
    with pytest.raises(kkt.NotBuilt, match="was not built"):
        kkt.resolve("arrow")
    assert kkt.resolve("mumps") == "mumps" and capsys.readouterr().err == ""


def test_library_is_a_shared_library_exporting_the_ma27_entry_points():
    """Built by setup.py's build_ext as a plain C library beside kkt.py (no
    Python extension: nothing to import, no PyInit)."""
    path = kkt.library()
    assert path is not None, "the arrowhead solver was not built: python setup.py build_ext --inplace"
    assert Path(path) == Path(kkt.__file__).with_name(kkt.LIBRARY) and Path(path).is_file()
    lib = ctypes.CDLL(path)
    for name in ("ma27id_", "ma27ad_", "ma27bd_", "ma27cd_"):
        assert getattr(lib, name) is not None
    assert not hasattr(lib, "PyInit_libdampopt_arrow")


def _ipopt_banner(capfd, linear_solver: str) -> str:
    """IPOPT's "This is Ipopt version …, running with linear solver …" line, from a tiny solve."""
    x = ca.SX.sym("x", 2)
    solver = ca.nlpsol("s", "ipopt", {"x": x, "f": ca.sumsqr(x - 1), "g": x[0] + x[1]},
                       {"ipopt.print_level": 5, "print_time": False, **kkt.ipopt_options(linear_solver)})
    capfd.readouterr()
    solver(x0=[0, 0], lbg=-1, ubg=1)
    assert solver.stats()["success"]
    lines = [ln for ln in capfd.readouterr().out.splitlines() if ln.startswith("This is Ipopt version")]
    assert lines, "IPOPT printed no version line"
    return lines[0]


def test_loaded_ipopt_is_a_tested_version(capfd):
    """The arrowhead solver implements MA27's calling sequence as IPOPT's
    Ma27TSolverInterface uses it, which has changed within 3.14 (the last
    argument of MA27C, 3.14.14): the IPOPT that CasADi loads must be one it was
    checked against, and must run with it (ma27 from hsllib)."""
    banner = _ipopt_banner(capfd, "arrow")
    version = re.match(r"This is Ipopt version ([0-9.]+)", banner).group(1)
    assert version in kkt.TESTED_IPOPT, (
        f"CasADi {ca.__version__} loads IPOPT {version}, not one the arrowhead KKT solver was tested against "
        f"({', '.join(kkt.TESTED_IPOPT)}): re-verify the MA27 calling convention in that IPOPT's "
        "IpMa27TSolverInterface.{hpp,cpp} against arrow_ldl.c's header, then extend kkt.TESTED_IPOPT and "
        "the header's list")
    assert "running with linear solver ma27" in banner, banner
    assert "running with linear solver MUMPS" in _ipopt_banner(capfd, "mumps")
    assert kkt.ipopt_version() == version, "kkt.ipopt_version must read the IPOPT that runs"


@pytest.mark.parametrize("version", ["3.14.17", None])
def test_arrow_only_on_a_verified_ipopt(tmp_path, monkeypatch, capsys, no_work, version):
    """On an IPOPT the arrowhead solver was not verified on (or whose version
    cannot be read), auto falls back to MUMPS with a warning naming the
    version, and arrow is refused: solver unavailable, exit 3, one line; the
    command line shows auto's warning as one line too."""
    monkeypatch.setattr(kkt, "ipopt_version", lambda: version)
    monkeypatch.setattr(errors, "_warned", set())
    named = f"not verified on IPOPT {version or '(its version could not be read)'}"
    with pytest.warns(DampoptWarning, match=re.escape(named) + r".*; IPOPT uses MUMPS$"):
        assert kkt.resolve("auto") == "mumps"
    with pytest.raises(kkt.NotBuilt, match=re.escape(named)):
        kkt.resolve("arrow")
    (tmp_path / "s.yaml").write_text(SMALL)
    assert run_cli(["run", tmp_path / "s.yaml", "--linear-solver", "arrow", "--out", tmp_path / "o"]) == 3
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("dampopt: --linear-solver: arrow: ") and named in err[0], err
    assert not (tmp_path / "o").exists()
    monkeypatch.setattr(errors, "_warned", set())
    with pytest.raises(AssertionError, match="work started"):  # auto: the run goes ahead, on MUMPS
        run_cli(["run", tmp_path / "s.yaml", "--out", tmp_path / "o"])
    assert capsys.readouterr().err.splitlines() == [f"dampopt: {kkt._unverified()}; IPOPT uses MUMPS"]



def test_same_optimum_through_either_solver_to_1e8():
    """A small dampopt NLP (Model C, 10 iterations) solved through the arrowhead
    solver and through MUMPS: the same iterations and optimum, as long as the
    loaded IPOPT calls the MA27 routines the way arrow_ldl.c expects."""
    study = load_study("configs/embodiments/modelC.yaml")
    fns, grids = StudyFunctions(study), Grids(study)
    z0 = np.full(len(study.tuned), 0.5)
    arrow, mumps = (study_nlp(fns, grids, ls).solve(z0) for ls in ("arrow", "mumps"))
    assert arrow.success and mumps.success, (arrow.status, mumps.status)
    assert arrow.iterations == mumps.iterations
    assert arrow.objective == pytest.approx(mumps.objective, rel=1e-8)
    assert np.allclose(arrow.z, mumps.z, rtol=0, atol=1e-6)


def test_config_linear_solver_reaches_the_nlp(tmp_path):
    text = Path("configs/embodiments/modelC.yaml").read_text()
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text.replace("model: ", "linear_solver: mumps\nmodel: ", 1))
    study = load_study(cfg)
    assert study.linear_solver == "mumps" and load_study("configs/embodiments/modelC.yaml").linear_solver == "auto"
    assert study_nlp(StudyFunctions(study), Grids(study)).linear_solver == "mumps"


SMALL = (small_study("{starts: 1, seed: 3, screen_factor: 1, unscreened: 0, tunnelling: 0}")
         + "reference: {optimum: {AL: 0.01, mL: 0.2}}\n")


@pytest.mark.slow
def test_cli_linear_solver_overrides_the_config_into_the_results(tmp_path, monkeypatch, capsys):
    """The config says mumps, --linear-solver arrow: IPOPT runs with the
    arrowhead solver and result.json and the summary say so."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.yaml").write_text(SMALL + "linear_solver: mumps\n")
    assert run_cli(["run", "s.yaml", "--quiet", "--workers", "1", "--linear-solver", "arrow"]) == 0
    result = json.loads((tmp_path / "runs" / "s" / "result.json").read_text())
    assert result["versions"]["ipopt_linear_solver"] == "arrow"
    assert "IPOPT linear solver arrow" in capsys.readouterr().out
    assert run_cli(["evaluate", "s.yaml", "--params", "thesis"]) == 0  # the config's, recorded
    assert json.loads((tmp_path / "runs" / "s_evaluate" / "result.json").read_text())[
        "versions"]["ipopt_linear_solver"] == "mumps"


def test_arrow_where_not_built_is_refused_before_any_work(tmp_path, monkeypatch, capsys, no_work):
    monkeypatch.setattr(kkt, "library", lambda: None)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.yaml").write_text(SMALL)
    (tmp_path / "a.yaml").write_text(SMALL + "linear_solver: arrow\n")
    # solver unavailable: exit 3 (docs/results.md); only run solves NLPs, so only run has the flag
    for cfg, extra, where in (("s.yaml", ["--linear-solver", "arrow"], "--linear-solver: arrow: "),
                              ("a.yaml", [], "a.yaml: linear_solver: arrow: ")):
        assert run_cli(["run", cfg, *extra]) == 3
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 1 and err[0].startswith(f"dampopt: {where}the arrowhead KKT solver was not built")
    assert run_cli(["evaluate", "s.yaml", "--params", "thesis", "--linear-solver", "arrow"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "unrecognized arguments: --linear-solver" in err[0]
    assert not (tmp_path / "runs").exists()


def test_unknown_linear_solver_in_the_config(tmp_path, capsys, no_work):
    (tmp_path / "s.yaml").write_text(SMALL + "linear_solver: ma57\n")
    assert run_cli(["run", tmp_path / "s.yaml"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and ": linear_solver: " in err[0] and "mumps" in err[0], err


def test_ipopt_with_equality_constraints():
    """Equality multipliers have a zero diagonal in the augmented system, so
    their components must be delayed into the Schur complement; IPOPT with
    either solver reaches the same optimum of a small NLP with 2 equality and
    42 inequality rows."""
    rng = np.random.default_rng(7)
    x = ca.SX.sym("x", 5)
    G = rng.standard_normal((40, 5))
    g = ca.vertcat(x[0] + x[1] + x[2], x[3] - x[4], ca.mtimes(ca.DM(G), x), x[0] * x[2], ca.sumsqr(x))
    nlp = {"x": x, "f": ca.sumsqr(x - np.arange(5)) + x[0] * x[1], "g": g}
    lbg = np.r_[1.0, 0.5, -np.inf * np.ones(40), -1.0, -np.inf]
    ubg = np.r_[1.0, 0.5, np.abs(G).sum(axis=1), np.inf, 16.0]
    results = {}
    for ls in ("arrow", "mumps"):
        solver = ca.nlpsol("s", "ipopt", nlp, {"ipopt.print_level": 0, "print_time": False, **kkt.ipopt_options(ls)})
        sol = solver(x0=np.zeros(5), lbg=lbg, ubg=ubg)
        assert solver.stats()["success"], ls
        results[ls] = (float(sol["f"]), np.array(sol["x"]).ravel())
    assert results["arrow"][0] == pytest.approx(results["mumps"][0], rel=1e-8)
    assert np.allclose(results["arrow"][1], results["mumps"][1], atol=1e-6)
