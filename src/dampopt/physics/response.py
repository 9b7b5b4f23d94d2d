"""The frequency response of an absorber on a vehicle: the one path.

Every number over frequency that dampopt reports or checks comes from here:
the verifier's dense grids and refined peaks, the plots, the sensitivity's
magnitudes, the road RMS, the dynamometer's frequency-domain F–v points and
the checks on a declared model. ``ResponseFunction`` builds the responses once
as a CasADi ``Function`` of (tuned parameter values, ω) from the model's ports
(``Model.ports``) and the quarter car (``quarter_car.responses``), in complex
arithmetic (``cplx.C``), and maps it over any grid; ``Response`` holds what
it gives, typed.

The optimiser's rows are the same expressions: on the free vehicle the
NLP takes them from ``ResponseFunction.expressions``; on the grounded one it
takes the same ports and quarter car as fractions in s (``rational``), and
the tests hold the two to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from ..models import Baseline, BaselineWithSpring, Model, Ports
from ..optimise import compiled  # the cache of compiled functions (its layer is below physics: tests/test_layers.py)
from ..models.cplx import C, jw
from .quarter_car import VEHICLES, VehicleResponse, metrics_available, responses


def magnitude(z: np.ndarray) -> np.ndarray:
    """|z| as √(re² + im²), the rounding of the NLP's |·|² rows (``cplx.C.abs2``),
    so that a peak found here and the NLP's value of it agree to the last bit."""
    return np.sqrt(z.real * z.real + z.imag * z.imag)


@dataclass(kw_only=True, frozen=True)
class Response:
    """Complex responses over a frequency grid, per unit road input Xr.

    Attributes
    ----------
    freqs_hz : (N,) frequencies, Hz
    Z : (2, 2, N) the absorber's port matrix [F1; F2] = Z·[X1; X2], N/m
    T : (2k, N) decoupler travel X_L per unit X1 and per unit X2, for each
        of the model's k travel outputs in turn (k = 0 without a decoupler)
    X1, X2 : (N,) body and wheel displacement per unit road input (X1 = 0
        on the grounded vehicle)
    metrics : metric name → (N,) complex transfer (``quarter_car.METRICS``)
    travel : (k, N) X_L per unit compression (or per unit road input, as
        the model's ``travel_reference`` says) on this vehicle
    """

    freqs_hz: np.ndarray
    Z: np.ndarray
    T: np.ndarray
    X1: np.ndarray
    X2: np.ndarray
    metrics: dict[str, np.ndarray]
    travel: np.ndarray

    def magnitude(self, metric: str) -> np.ndarray:
        """|metric| over the grid (units of ``quarter_car.METRICS``)."""
        return magnitude(self.metrics[metric])

    @property
    def stiffness(self) -> np.ndarray:
        """Z22, the dynamic stiffness the wheel sees (N/m, complex)."""
        return self.Z[1, 1]

    def nonfinite(self) -> str | None:
        """What first holds a NaN or an infinity (the port forces, a travel
        output, a metric), or None when every response is finite."""
        named = [("the port matrix Z (F1, F2)", self.Z), ("the decoupler travel", self.T),
                 ("the body and wheel motion", np.stack([self.X1, self.X2])),
                 *((f"the metric {m}", v) for m, v in self.metrics.items()), ("the travel ratio", self.travel)]
        return next((name for name, v in named if not np.all(np.isfinite(v))), None)

    @property
    def travel_max(self) -> np.ndarray | None:
        """The largest |travel| over the decouplers at each frequency (None without one)."""
        return magnitude(self.travel).max(axis=0) if len(self.travel) else None


#: the most frequencies one map evaluates (``ResponseFunction.__call__``)
CHUNK = 2048
#: maps over at least this many frequencies (the dense grids, the harshness and passivity bands) are
#: compiled (``optimise.compiled.function``); the few-point ones of peak refinement stay in the virtual machine
COMPILED_POINTS = 512


class ResponseFunction:
    """The responses of ``model`` on ``vehicle`` as one CasADi function of the
    tuned values x (``tuned``, in order) and ω, built once.

    Parameters
    ----------
    model : the absorber
    values : every other parameter, numeric (SI units)
    vehicle : ``"grounded"`` or ``"free"`` (``quarter_car``)
    tuned : names of the parameters given as x at evaluation
    resolve : maps the parameters (symbolic in x) to every parameter of the
        design (the study's fairness rules, ``StudySpec.resolved``); by default
        the model's quasi-static damping rule (``Model.normalise``)
    eliminated : evaluate the eliminated root equations even where the model
        has a closed form (to check one against the other)
    """

    def __init__(self, model: Model, values: Mapping[str, float], vehicle: str = "grounded",
                 tuned: Sequence[str] = (), resolve: Callable[[dict], dict] | None = None,
                 eliminated: bool = False):
        if vehicle not in VEHICLES:
            raise ValueError(f"unknown vehicle {vehicle!r}")
        self.model, self.vehicle, self.tuned = model, vehicle, tuple(tuned)
        self._eliminated = eliminated
        self.x = ca.SX.sym("x", len(self.tuned))
        self.w = ca.SX.sym("w")
        p: dict[str, float | ca.SX] = dict(values)
        p.update({name: self.x[i] for i, name in enumerate(self.tuned)})
        self.parameters = (resolve or self._normalise)(p)
        self.ports, self.vehicle_response = self.expressions(jw(self.w))
        self.metrics = metrics_available(vehicle)
        r = self.vehicle_response
        flat = ([z for row in self.ports.Z for z in row] + list(self.ports.T) + [C.lift(r.X1), C.lift(r.X2)]
                + [r.metrics[m] for m in self.metrics] + list(r.travel))
        self._k_travel = len(r.travel)
        self.function = ca.Function("response", [self.x, self.w],
                                    [ca.vertcat(*[z.re for z in flat], *[z.im for z in flat])])
        self._rows = 2 * len(flat)
        self._maps: dict[int, tuple[ca.Function, Any, Any]] = {}

    def _normalise(self, p: dict) -> dict:
        name = self.model.normalised.name if self.model.normalised else None
        return p if name is None or name in p else self.model.normalise(p)

    def expressions(self, s: Any) -> tuple[Ports, VehicleResponse]:
        """The ports and the vehicle's responses at s (``cplx.C`` for s = jω,
        ``rational.Rational`` for fractions in s), symbolic in ``self.x``."""
        m, p = self.model, self.parameters
        ports = m.eliminated_ports(p, s) if self._eliminated else m.ports(p, s)
        return ports, responses(self.vehicle, ports, p, s, m.includes_spring, m.travel_reference)

    @classmethod
    def of_baseline(cls, values: Mapping[str, float], vehicle: str = "grounded",
                    spring: bool = False) -> "ResponseFunction":
        """The baseline shock (thesis Eq. 2.1) on the vehicle; ``spring``: the
        coil spring k12 counted in its ports, as the baseline of a model whose
        ports include the spring (harshness then compares k12 + b12·s)."""
        return cls(BaselineWithSpring() if spring else Baseline(), values, vehicle)

    def __call__(self, x: np.ndarray | Sequence[float], freqs_hz: np.ndarray | Sequence[float]) -> Response:
        """The responses at tuned values x over frequencies (Hz)."""
        f = np.asarray(freqs_hz, dtype=float).ravel()
        n = len(f)
        # a grid longer than CHUNK in chunks of CHUNK: building a map costs
        # O(its size), on a long grid more than evaluating it (docs/benchmarks.md)
        size = min(n, CHUNK)
        chunks = -(-n // size) if n else 0
        if size not in self._maps:  # peak refinement evaluates the same sizes many times
            # the map's name, kind, size, and inputs shared by every ω (x)
            spec: tuple[str, str, int, list[int], list[int]] = ("response_map", "serial", size, [0], [])
            mapped = self.function.map(*spec)
            if size >= COMPILED_POINTS:  # long grids compiled, the same rounding (docs/benchmarks.md)
                # keyed by what makes the map, the Function and the map's parameters, not by the
                # map's own serialisation (1.4 MB at 2048 points)
                mapped = compiled.function(mapped, f"{self.function.serialize()}\0map {spec}")
            self._maps[size] = (mapped, *mapped.buffer())
        _, buffer, run = self._maps[size]
        # evaluated into NumPy memory (CasADi's FunctionBuffer): converting a
        # DM result to an array cost more than evaluating it on the dense grids
        # (each array handed over as its memoryview, ``ndarray.data``)
        x_in = np.ascontiguousarray(x, dtype=float)
        pad = chunks * size - n  # the last chunk padded with the last frequency
        w_in = 2 * np.pi * (np.concatenate([f, np.full(pad, f[-1])]) if pad else f)
        out = np.empty((chunks * size, self._rows))  # column-major (rows × points), as CasADi writes it
        buffer.set_arg(0, x_in.data)
        for k in range(chunks):
            buffer.set_arg(1, w_in[k * size:(k + 1) * size].data)
            buffer.set_res(0, out[k * size:(k + 1) * size].data)
            run()
        vals = out[:n].T
        k = vals.shape[0] // 2
        c = vals[:k] + 1j * vals[k:]
        nT, nm = len(self.ports.T), len(self.metrics)
        at = 4 + nT + 2
        return Response(freqs_hz=f, Z=c[:4].reshape(2, 2, n), T=c[4:4 + nT], X1=c[4 + nT], X2=c[5 + nT],
                        metrics=dict(zip(self.metrics, c[at:at + nm])), travel=c[at + nm:at + nm + self._k_travel])


def port_response(model: Model, values: Mapping[str, float], freqs_hz: np.ndarray | Sequence[float],
                  eliminated: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """``(Z, T)`` of ``model`` at numeric parameter values over frequencies
    (Hz): Z of shape 2×2×N (N/m), T of shape 2k×N (``Response``)."""
    r = ResponseFunction(model, values, eliminated=eliminated)([], freqs_hz)
    return r.Z, r.T
