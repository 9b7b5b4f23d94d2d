"""An evaluation of Model A and the grounded quarter car written apart from the
package: the thesis root equations (Eqs. 4.1-4.3) in their flow form, solved
numerically with NumPy at every frequency, and Eqs. 4.13-4.16 on top.

Nothing here imports dampopt, so an error in the package's elimination,
closed form or sign conventions cannot cancel out in the comparison."""

from __future__ import annotations

import numpy as np

VEHICLE = {"m1": 300.0, "m2": 30.0, "k12": 35_000.0, "b12": 500.0, "k2r": 190_000.0}


def rh_quasi_static(p: dict) -> float:
    """Rh of the model-facts note: quasi-static damping equal to b12."""
    AL, Ap, Ar, CL, kB, RL, b12 = (p[k] for k in ("AL", "Ap", "Ar", "CL", "kB", "RL", "b12"))
    return (b12 - Ar**2 * RL * (kB / (kB + Ap**2 / CL)) ** 2) / (Ap - Ar) ** 2


def model_a_solve(p: dict, freqs_hz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """D(jω) = force resisting compression per unit compression, and XL/δ.

    Unknowns u = [Qh, PT, PB, YB, QL, PL, XL] for a unit compression δ = 1
    (cylinder moving up relative to the piston). Flows Q are rates: Q = s·V.
    """
    AL, Ap, Ar, CL, kB, mL, RL, Rh = (p[k] for k in ("AL", "Ap", "Ar", "CL", "kB", "mL", "RL", "Rh"))
    IL = mL / AL**2
    s = 2j * np.pi * np.asarray(freqs_hz)
    n = len(s)
    A = np.zeros((n, 7, 7), complex)
    b = np.zeros((n, 7), complex)
    Qh, PT, PB, YB, QL, PL, XL = range(7)
    # top chamber: Qh = s·VT, VT = (Ap − Ar)·δ
    A[:, 0, Qh] = 1; b[:, 0] = (Ap - Ar) * s
    # orifice: PB − PT = Rh·Qh
    A[:, 1, PB] = 1; A[:, 1, PT] = -1; A[:, 1, Qh] = -Rh
    # bottom chamber: the piston and the dividing piston sweep Ap·s·(δ + YB) = Qh + QL
    A[:, 2, YB] = Ap * s; A[:, 2, Qh] = -1; A[:, 2, QL] = -1; b[:, 2] = -Ap * s
    # massless dividing piston on the gas spring: Ap·PB = −kB·YB
    A[:, 3, PB] = Ap; A[:, 3, YB] = kB
    # decoupler: PB − PL = IL·s·QL + RL·QL;  CL·s·PL = QL;  QL = AL·s·XL
    A[:, 4, PB] = 1; A[:, 4, PL] = -1; A[:, 4, QL] = -(IL * s + RL)
    A[:, 5, PL] = CL * s; A[:, 5, QL] = -1
    A[:, 6, QL] = 1; A[:, 6, XL] = -AL * s
    u = np.linalg.solve(A, b[..., None])[..., 0]
    force = Ap * u[:, PB] - (Ap - Ar) * u[:, PT]
    return force, u[:, XL]


def grounded_metrics(D: np.ndarray, freqs_hz: np.ndarray, v: dict = VEHICLE) -> dict[str, np.ndarray]:
    """Eqs. 4.13-4.16 with the chassis grounded."""
    s = 2j * np.pi * np.asarray(freqs_hz)
    H = v["k2r"] / (v["m2"] * s**2 + v["k12"] + v["k2r"] + D)
    return {"absolute_position": np.abs(H), "absolute_acceleration": np.abs(s**2 * H),
            "relative_position": np.abs(H - 1)}


def random_model_a(rng: np.random.Generator) -> dict:
    """Random valid Model A parameters within the Table 4-1 bounds (Rh > 0)."""
    while True:
        p = dict(VEHICLE)
        p.update(AL=10 ** rng.uniform(-3, -1), Ap=rng.uniform(7e-4, 4e-3), Ar=10 ** rng.uniform(np.log10(2e-5), -3),
                 CL=10 ** rng.uniform(np.log10(2e-10), np.log10(0.02)), kB=10 ** rng.uniform(1, 4),
                 mL=rng.uniform(0, 0.5), RL=10 ** rng.uniform(np.log10(150), np.log10(4e8)), rho=1000.0)
        if p["Ar"] < 0.625 * p["Ap"]:
            p["Rh"] = rh_quasi_static(p)
            if p["Rh"] > 0:
                return p
