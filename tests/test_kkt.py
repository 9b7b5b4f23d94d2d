"""The arrowhead KKT solver (``arrow_ldl.c``) against NumPy, through the MA27
calling sequence IPOPT uses (analysis, factorization, solve), and inside IPOPT
against MUMPS."""

import ctypes

import numpy as np
import pytest

from dampopt import kkt, load_study
from dampopt.problem import StudyFunctions
from dampopt.runner import Grids, study_nlp

INT, DBL = ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_double)


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(INT if a.dtype == np.int32 else DBL)


def _byref(*values):
    return [ctypes.byref(v) for v in values]


def ma27_solve(A: np.ndarray, b: np.ndarray, duplicate: bool = False) -> tuple[np.ndarray, int, int]:
    """x with A x = b, the number of negative eigenvalues and the MA27 flag,
    from the lower triangle of A as triplets (1-based, as IPOPT passes them;
    with ``duplicate`` every entry split in two, which MA27 sums)."""
    lib = ctypes.CDLL(kkt.library())
    n = A.shape[0]
    r, c = np.nonzero(np.tril(A))
    vals = A[r, c]
    if duplicate:
        r, c, vals = np.tile(r, 2), np.tile(c, 2), np.concatenate([0.25 * vals, 0.75 * vals])
    irn, icn = (r + 1).astype(np.int32), (c + 1).astype(np.int32)
    icntl, cntl, info = np.zeros(30, np.int32), np.zeros(5), np.zeros(20, np.int32)
    lib.ma27id_(_ptr(icntl), _ptr(cntl))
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
    lib.ma27bd_(*_byref(N, NZ), _ptr(irn), _ptr(icn), _ptr(a), ctypes.byref(LA), _ptr(iw), ctypes.byref(LIW),
                _ptr(ikeep), *_byref(nsteps, maxfrt), _ptr(iw1), _ptr(icntl), _ptr(cntl), _ptr(info))
    negative, flag = int(info[14]), int(info[0])
    x, w = b.astype(float).copy(), np.zeros(maxfrt.value)
    lib.ma27cd_(ctypes.byref(N), _ptr(a), ctypes.byref(LA), _ptr(iw), ctypes.byref(LIW), _ptr(w),
                ctypes.byref(maxfrt), _ptr(x), _ptr(iw1), ctypes.byref(nsteps), _ptr(icntl), _ptr(info))
    return x, negative, flag


def augmented_system(n_x: int, m: int, rng) -> np.ndarray:
    """IPOPT's augmented system for n_x variables and m inequality rows
    (variables, slacks, multipliers), barrier terms spanning 16 decades, in a
    random order."""
    W = rng.standard_normal((n_x, n_x))
    J = rng.standard_normal((m, n_x))
    n = n_x + 2 * m
    K = np.zeros((n, n))
    K[:n_x, :n_x] = W + W.T + np.diag(np.exp(rng.uniform(-3, 3, n_x)))
    s, y = slice(n_x, n_x + m), slice(n_x + m, n)
    K[s, s] = np.diag(np.exp(rng.uniform(-18, 18, m)))
    K[y, :n_x], K[:n_x, y] = J, J.T
    K[y, s], K[s, y] = -np.eye(m), -np.eye(m)
    K[y, y] = -1e-8 * rng.integers(0, 2) * np.eye(m)
    p = rng.permutation(n)
    return K[np.ix_(p, p)]


def random_sparse(n: int, rng) -> np.ndarray:
    """Symmetric, indefinite, three entries a row: components too big to stay sparse."""
    A = np.diag(rng.standard_normal(n))
    for i in range(n):
        for j in rng.choice(n, 3):
            v = rng.standard_normal()
            A[i, j] += v
            A[j, i] += v
    return A


def _check(A: np.ndarray, rng, duplicate: bool = False) -> None:
    b = rng.standard_normal(A.shape[0])
    x, negative, flag = ma27_solve(A, b, duplicate)
    assert flag == 0
    assert negative == int(np.sum(np.linalg.eigvalsh(A) < 0))  # the inertia IPOPT's correction relies on
    residual = np.linalg.norm(A @ x - b) / (np.linalg.norm(A, 1) * np.linalg.norm(x) + np.linalg.norm(b))
    assert residual < 1e-12


@pytest.mark.parametrize("seed", range(40))
def test_augmented_systems(seed):
    rng = np.random.default_rng(seed)
    _check(augmented_system(int(rng.integers(1, 12)), int(rng.integers(1, 300)), rng), rng, duplicate=seed % 2 == 1)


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
    assert all(r["success"] for r in results.values())
    assert results["arrow"]["objective"] == pytest.approx(results["mumps"]["objective"], rel=1e-6)


def test_unknown_linear_solver():
    with pytest.raises(ValueError, match="expected one of"):
        kkt.resolve("ma57")


def test_mumps_where_the_library_was_not_built(monkeypatch):
    monkeypatch.setattr(kkt, "library", lambda: None)
    assert kkt.resolve() == "mumps"
    assert kkt.ipopt_options()["ipopt.linear_solver"] == "mumps"
    with pytest.raises(RuntimeError, match="was not built"):
        kkt.resolve("arrow")
