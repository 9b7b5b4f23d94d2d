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


def _table_bounds_sample(rng: np.random.Generator, gas: str) -> dict:
    """Parameters drawn within the Table 4-1 / 4-6 bounds (log-uniform where they
    span decades); ``gas`` names the gas-spring stiffness (kB or kT)."""
    p = dict(VEHICLE)
    p.update(AL=10 ** rng.uniform(-3, -1), Ap=rng.uniform(7e-4, 4e-3), Ar=10 ** rng.uniform(np.log10(2e-5), -3),
             CL=10 ** rng.uniform(np.log10(2e-10), np.log10(0.02)), mL=rng.uniform(0, 0.5),
             RL=10 ** rng.uniform(np.log10(150), np.log10(4e8)), rho=1000.0)
    p[gas] = 10 ** rng.uniform(1, 4)
    return p


def random_model_a(rng: np.random.Generator) -> dict:
    """Random valid Model A parameters within the Table 4-1 bounds (Rh > 0)."""
    while True:
        p = _table_bounds_sample(rng, "kB")
        if p["Ar"] < 0.625 * p["Ap"]:
            p["Rh"] = rh_quasi_static(p)
            if p["Rh"] > 0:
                return p


def model_b_solve(p: dict, freqs_hz: np.ndarray, published: bool, x1: float = 0.0,
                  x2: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Model B driven by X1, X2 (default: chassis grounded, X2 = 1): F2, F1 and
    the travel (absolute xL for the published equations, xL + x2 for the
    corrected ones), from Eqs. 4.20-4.24 in their flow form (model-facts note).

    Unknowns u = [xT, xL, PT, PB, PL, QL, Qh, vT, vB]."""
    AL, Ap, Ar, CL, kT, mL, RL, Rh = (p[k] for k in ("AL", "Ap", "Ar", "CL", "kT", "mL", "RL", "Rh"))
    IL = mL / AL**2
    s = 2j * np.pi * np.asarray(freqs_hz)
    n = len(s)
    xT, xL, PT, PB, PL, QL, Qh, vT, vB = range(9)
    A = np.zeros((n, 9, 9), complex)
    b = np.zeros((n, 9), complex)
    # 4.22: PB − PL = IL·s·QL + RL·(QL + AL·s·x2); CL·s·PL = QL (+ AL·s·x2 corrected); QL = AL·s·xL
    A[:, 0, PB] = 1; A[:, 0, PL] = -1; A[:, 0, QL] = -(IL * s + RL); b[:, 0] = RL * AL * s * x2
    A[:, 1, PL] = CL * s; A[:, 1, QL] = -1; b[:, 1] = 0 if published else AL * s * x2
    A[:, 2, QL] = 1; A[:, 2, xL] = -AL * s
    # 4.23: vT + vB = 0; vB = Ap(ẋ1 − ẋ2) + AL(ẋL + ẋ2); vT = (Ap − Ar)(ẋT − ẋ1)
    A[:, 3, vT] = 1; A[:, 3, vB] = 1
    A[:, 4, vB] = 1; A[:, 4, xL] = -AL * s; b[:, 4] = Ap * s * x1 + (-Ap + AL) * s * x2
    A[:, 5, vT] = 1; A[:, 5, xT] = -(Ap - Ar) * s; b[:, 5] = -(Ap - Ar) * s * x1
    # 4.24: PT(Ap − Ar) = kT(xT − x2); PB − PT = Rh·Qh; Qh = −vT (published) or +vT
    A[:, 6, PT] = Ap - Ar; A[:, 6, xT] = -kT; b[:, 6] = -kT * x2
    A[:, 7, PB] = 1; A[:, 7, PT] = -1; A[:, 7, Qh] = -Rh
    A[:, 8, Qh] = 1; A[:, 8, vT] = 1 if published else -1
    u = np.linalg.solve(A, b[..., None])[..., 0]
    F1 = u[:, PB] * Ap - u[:, PT] * (Ap - Ar)
    F2 = ((u[:, PB] - u[:, PL]) * (Ap - AL) + u[:, PL] * Ap + AL * RL * (u[:, QL] + AL * s * x2)
          - kT * (u[:, xT] - x2))
    travel = u[:, xL] if published else u[:, xL] + x2
    return F2, F1, travel


def random_model_b(rng: np.random.Generator) -> dict:
    """Random Model B parameters within the Table 4-6 bounds (AL < Ap, Ar < 5/8·Ap)."""
    while True:
        p = _table_bounds_sample(rng, "kT")
        if p["Ar"] < 0.625 * p["Ap"] and p["AL"] < p["Ap"]:
            return p


EXTERNAL = {"Rd": 1.17e7, "C2": 2.6e-9, "kr": 225_000.0, "br": 100_000.0, "Ap": 0.0025, "Ad": 0.00066}


def external_quarter_car(p: dict, freqs_hz: np.ndarray, grounded: bool = False) -> dict[str, np.ndarray]:
    """The external-mount quarter car as the model-facts note writes it (four
    equations of motion in x1, x2, xd, xb), solved for Xr = 1 at each ω.
    Returns the metrics and |Xd/Xr|."""
    m1, m2, k12, b12, k2r = (p[k] for k in ("m1", "m2", "k12", "b12", "k2r"))
    r, k1, k2, bd = p["Ad"] / p["Ap"], p["Ap"] ** 2 / p["C1"], p["Ap"] ** 2 / p["C2"], p["Rd"] * p["Ad"] ** 2
    kr, br, md = p["kr"], p["br"], p["md"]
    s = 2j * np.pi * np.asarray(freqs_hz)
    n = len(s)
    X1, X2, Xd, Xb = range(4)
    A = np.zeros((n, 4, 4), complex)
    b = np.zeros((n, 4), complex)
    ks = k12 + b12 * s            # spring and shock
    km = kr + k1 + br * s         # mount rubber and upper chamber
    # m1 ẍ1 = −(k12 + b12 s)(x1 − xb)   (or x1 = 0 when grounded)
    if grounded:
        A[:, 0, X1] = 1
    else:
        A[:, 0, X1] = m1 * s**2 + ks; A[:, 0, Xb] = -ks
    # m2 ẍ2 = k2r(xr − x2) − km·y + r k1 u,  y = x2 − xb, u = xd − xb
    A[:, 1, X2] = m2 * s**2 + k2r + km; A[:, 1, Xb] = -km + r * k1; A[:, 1, Xd] = -r * k1; b[:, 1] = k2r
    # md ẍd = r k1 y − (r²(k1 + k2) + bd s) u
    c = r**2 * (k1 + k2) + bd * s
    A[:, 2, Xd] = md * s**2 + c; A[:, 2, X2] = -r * k1; A[:, 2, Xb] = r * k1 - c
    # 0 = ks(x1 − xb) + km y − r k1 u − md ẍd
    A[:, 3, X1] = ks; A[:, 3, Xb] = -ks - km + r * k1; A[:, 3, X2] = km; A[:, 3, Xd] = -r * k1 - md * s**2
    u = np.linalg.solve(A, b[..., None])[..., 0]
    x1, x2 = u[:, X1], u[:, X2]
    return {"relative_position": np.abs(x2 - 1), "absolute_position": np.abs(x2),
            "absolute_acceleration": np.abs(s**2 * x2), "body_acceleration": np.abs(s**2 * x1),
            "travel": np.abs(u[:, Xd])}


def monotube_solve(p: dict, freqs_hz: np.ndarray, lower_gas=True, mB=None, upper_gas=False,
                   decouplers=(("bottom", "AL", "mL", "RL", "CL", None),), x1=0.0, x2=1.0):
    """Model A and embodiments C-I written from first principles in flows and
    absolute positions, solved with NumPy per frequency. Returns F1, F2 and
    the first decoupler's XL for the given input displacements.

    Top chamber (annulus Ap − Ar) between the piston x1 and the cylinder top
    (or an upper dividing piston xT on a gas spring kT); bottom chamber (Ap)
    between the piston and the cylinder bottom (or a dividing piston xB, mass
    mB, on a gas spring kB); orifice Rh, flow Qh into the top; radial
    decouplers on either chamber, each a fluid parcel (mL/AL², RL) into a
    compliant chamber CL, optionally with a leak Rk beside the parcel.
    """
    Ap, Ar, Rh = p["Ap"], p["Ar"], p["Rh"]
    s = 2j * np.pi * np.asarray(freqs_hz)
    names = ["Qh", "PT", "PB"] + (["xB"] if lower_gas else []) + (["xT"] if upper_gas else [])
    for i, dec in enumerate(decouplers):
        names += [f"QL{i}", f"PL{i}", f"XL{i}"] + ([f"Qk{i}"] if dec[5] else [])
    ix = {n: k for k, n in enumerate(names)}
    n, m = len(s), len(names)
    A = np.zeros((n, m, m), complex)
    b = np.zeros((n, m), complex)
    rows = iter(range(m))

    def eq(coeffs: dict, rhs=0.0):
        r = next(rows)
        for name, c in coeffs.items():
            A[:, r, ix[name]] += c
        b[:, r] = rhs

    eq({"PB": 1, "PT": -1, "Qh": -Rh})                                   # orifice
    top_in, bottom_in = {}, {}
    for i, (chamber, AL, mL, RL, CL, Rk) in enumerate(decouplers):
        Pc = "PB" if chamber == "bottom" else "PT"
        flows = top_in if chamber == "top" else bottom_in
        flows[f"QL{i}"] = 1
        eq({Pc: 1, f"PL{i}": -1, f"QL{i}": -(p[mL] / p[AL] ** 2 * s + p[RL])})   # parcel
        eq({f"QL{i}": 1, f"XL{i}": -p[AL] * s})
        if Rk:
            flows[f"Qk{i}"] = 1
            eq({Pc: 1, f"PL{i}": -1, f"Qk{i}": -p[Rk]})                    # leak
            eq({f"PL{i}": p[CL] * s, f"QL{i}": -1, f"Qk{i}": -1})
        else:
            eq({f"PL{i}": p[CL] * s, f"QL{i}": -1})
    # top: s·(Ap − Ar)(x_top − x1) = Qh − inflows to top decouplers
    top = {"Qh": -1, **top_in}
    if upper_gas:
        eq({**top, "xT": (Ap - Ar) * s}, (Ap - Ar) * s * x1)
        eq({"PT": Ap - Ar, "xT": -p["kT"]}, -p["kT"] * x2)
    else:
        eq(top, (Ap - Ar) * s * (x1 - x2))
    # bottom: s·Ap(x1 − x_bottom) = −Qh − inflows to bottom decouplers
    bottom = {"Qh": 1, **bottom_in}
    if lower_gas:
        eq({**bottom, "xB": -Ap * s}, -Ap * s * x1)
        eq({"xB": (mB or 0.0) * s**2 + p["kB"], "PB": Ap}, p["kB"] * x2)   # mB ẍB = −Ap PB − kB(xB − x2)
    else:
        eq(bottom, -Ap * s * (x1 - x2))
    u = np.linalg.solve(A, b[..., None])[..., 0]
    F1 = Ap * u[:, ix["PB"]] - (Ap - Ar) * u[:, ix["PT"]]
    bottom_force = -p["kB"] * (u[:, ix["xB"]] - x2) if lower_gas else Ap * u[:, ix["PB"]]
    F2 = bottom_force - (Ap - Ar) * u[:, ix["PT"]]
    return F1, F2, u[:, ix["XL0"]]
