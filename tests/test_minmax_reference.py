"""Two tuned-mass min-max studies against a reference computed apart.

Both studies tune a tuned-mass absorber (mass ma on the wheel through ka and
ca, beside the baseline dashpot b12) for the peak of |X2/Xr - 1| over
5-25 Hz on the grounded quarter car (configs/models/tuned_mass.yaml):

* configs/tuned_mass.yaml: ma = 3 kg, ca in [1, 200]. The optimum is inside
  the bounds, damping ratio ~0.2, two equal broad band peaks (about 12.0 and
  15.7 Hz).
* configs/tuned_mass_light.yaml: ma = 1 kg, a small damper ca in [1, 5]. The
  min-max has ca at its upper bound (damping ratio ~0.030) and ka equalising
  two sharp band peaks (about 12.31 and 15.16 Hz, half-power widths ~1.2 and
  ~2.6 Hz against the optimiser's 0.5 Hz band-grid step).

The peaks need not sit on the optimiser's 41-point band grid, so an optimiser
that only minimises the max over its grid points stops at a design whose true
(continuous-frequency) peak is above the true min-max, and claims an NLP
objective below it. dampopt must return the continuous min-max: the verified
objective within 1e-4 of the reference, never below it.

The reference uses NumPy and SciPy only (nothing from dampopt; the configs
are read with PyYAML so that MA and the bounds cannot drift):

* the response: with the chassis grounded (x1 = 0) the wheel sees
  Z22 = b12*s + Z_tmd, where the absorber mass obeys
  ma*s^2*Xa = (ka + ca*s)*(X2 - Xa), so Xa/X2 = (ka + ca*s)/(ma*s^2 + ka + ca*s)
  and the force it takes from the wheel is (ka + ca*s)*(X2 - Xa), i.e.
  Z_tmd = ma*s^2*(ka + ca*s)/(ma*s^2 + ka + ca*s); then
  X2/Xr = k2r/(m2*s^2 + k12 + k2r + Z22);
* the band peak: a dense grid, then a bounded scalar maximisation around
  every local maximum of the grid;
* the outer minimisation: Nelder-Mead with bounds in (log ka, log ca) from
  the best point of a brute-force 2-D grid over the study's bounds (and from
  two points off it), its initial simplexes inside the box; checked against
  that grid (no lower basin anywhere in the bounds), by the equal-peak
  condition at the optimum, by probing around it (probes clipped to the box)
  and, where a bound is active, by lifting that bound (the min-max must drop).

Found when this test was written:

* tuned_mass: min-max 2.3923885296 at ka = 19987.687 N/m, ca = 96.6927 N*s/m,
  peaks at 11.987 and 15.655 Hz. Sharp in ka (ka off by 1e-3 costs > 4e-4),
  flat in ca (ca off by 1 % costs only 4e-5 once ka is re-tuned, 1e-4 allows
  about 1.5 %).
* tuned_mass_light: min-max 3.6568299659 at ka = 6966.7321 N/m, ca = 5 (the
  bound), peaks at 12.307 and 15.163 Hz. ka off by 3e-4 costs >= 2.0e-4 (the
  V is lopsided: 6.7e-4 per 1e-3 below, 1.3e-3 above); the bound is active,
  d(log min-max)/d(log ca) ~ -0.15 (lifting it by 1 %, ka re-tuned, gains
  1.5e-3; ca off it by 1e-6 costs 1.5e-7). The best design on the 41-point
  band grid alone (ca = 5, ka = 7027.6) has a true peak 1.14 % above the
  min-max (its grid value is 2.09 % below it); for tuned_mass that gap is
  0.13 % (ca = 92.88, ka = 19986.2). With ca up to 8 (damping ratio 0.047)
  it would be 0.30 %, with 6 0.49 %: hence the bound 5.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.optimize import minimize, minimize_scalar

ROOT = Path(__file__).resolve().parents[1]

# thesis Table 3-2 vehicle (dampopt's defaults), and the studies' band
M2, K12, K2R, B12 = 30.0, 35_000.0, 190_000.0, 500.0
BAND = (5.0, 25.0)

# per case: the config, which bounds the min-max sits on, and the tolerances
# on dampopt's optimum (ka: the objective moves by > OBJECTIVE_RTOL within
# it, checked in test_reference_is_the_min_max; ca: flat inside, exact on a bound)
CASES = {
    "tuned_mass": {"config": "tuned_mass.yaml", "on_bound": {}, "ka_rtol": 1e-3, "ca_rtol": 2e-2},
    "tuned_mass_light": {"config": "tuned_mass_light.yaml", "on_bound": {"ca": "upper"},
                         "ka_rtol": 3e-4, "ca_rtol": 1e-6},
}

OBJECTIVE_RTOL = 1e-4     # dampopt's verified objective against the reference
BELOW_RTOL = 1e-6         # how far below the true min-max a value may be (rounding only)
VERIFY_RTOL = 1e-6        # dampopt's verified peak against the NumPy peak, same parameters


class Case:
    """One study: its config (read with PyYAML, independent of dampopt) and
    its response."""

    def __init__(self, name: str):
        spec = CASES[name]
        self.name = name
        self.path = ROOT / "configs" / spec["config"]
        self.config = yaml.safe_load(self.path.read_text())
        # PyYAML (YAML 1.1) reads 5.0e3 as a string: float() it
        self.ma = float(self.config["fixed"]["ma"])
        self.bounds = {k: tuple(float(b) for b in self.config["tuned"][k]) for k in ("ka", "ca")}
        self.on_bound = spec["on_bound"]
        self.ka_rtol, self.ca_rtol = spec["ka_rtol"], spec["ca_rtol"]
        self.log_lo = np.log([self.bounds["ka"][0], self.bounds["ca"][0]])
        self.log_hi = np.log([self.bounds["ka"][1], self.bounds["ca"][1]])

    def relative_position(self, f_hz, ka, ca) -> np.ndarray:
        """|X2/Xr - 1| of the grounded quarter car with the dashpot and the TMD."""
        s = 2j * np.pi * np.asarray(f_hz, dtype=float)
        z_tmd = self.ma * s**2 * (ka + ca * s) / (self.ma * s**2 + ka + ca * s)
        x2 = K2R / (M2 * s**2 + K12 + K2R + B12 * s + z_tmd)
        return np.abs(x2 - 1.0)

    def band_peaks(self, ka: float, ca: float, points: int = 20_001) -> list[tuple[float, float]]:
        """Every local maximum of the response over the closed band, refined, as
        (value, frequency), largest first."""
        f = np.linspace(*BAND, points)
        y = self.relative_position(f, ka, ca)
        h = f[1] - f[0]
        left = np.r_[True, y[1:] >= y[:-1]]
        right = np.r_[y[:-1] >= y[1:], True]
        peaks = []
        for i in np.flatnonzero(left & right):
            lo, hi = max(BAND[0], f[i] - h), min(BAND[1], f[i] + h)
            r = minimize_scalar(lambda x: -self.relative_position(x, ka, ca), bounds=(lo, hi),
                                method="bounded", options={"xatol": 1e-10})
            # the bounded search never evaluates its end points: keep the grid value if larger
            peaks.append(max((float(-r.fun), float(r.x)), (float(y[i]), float(f[i]))))
        return sorted(peaks, reverse=True)

    def band_peak(self, ka: float, ca: float, points: int = 20_001) -> float:
        return self.band_peaks(ka, ca, points)[0][0]

    def clip(self, ka: float, ca: float) -> tuple[float, float]:
        return (float(np.clip(ka, *self.bounds["ka"])), float(np.clip(ca, *self.bounds["ca"])))


@pytest.fixture(scope="module", params=list(CASES))
def case(request) -> Case:
    return Case(request.param)


def _inside(x: np.ndarray, d: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """x + d, each coordinate turned inward where x + d would leave [lo, hi]."""
    y = x + d
    return np.where((y < lo) | (y > hi), x - d, y)


@pytest.fixture(scope="module")
def reference(case: Case) -> dict:
    lo, hi = case.log_lo, case.log_hi
    # brute force over the whole (log) box, bounds included: the max over a
    # 2001-point band grid (a lower bound of the true peak: 0.9e-6 and 2.5e-6
    # below it at the two optima, at most ~4e-5 for the light case's peaks)
    lk = np.linspace(lo[0], hi[0], 61)
    lc = np.linspace(lo[1], hi[1], 61)
    f = np.linspace(*BAND, 2001)
    grid = np.empty((lk.size, lc.size))
    for i, k in enumerate(np.exp(lk)):
        grid[i] = case.relative_position(f[None, :], k, np.exp(lc)[:, None]).max(axis=1)
    i, j = np.unravel_index(np.argmin(grid), grid.shape)
    step = np.array([lk[1] - lk[0], lc[1] - lc[0]])

    def outer(x):  # Nelder-Mead keeps x in the box; clip against rounding anyway
        return case.band_peak(*case.clip(*np.exp(x)), points=4001)

    start = np.array([lk[i], lc[j]])
    runs = []
    for x0 in (start, _inside(start, 0.5 * step, lo, hi), _inside(start, np.array([-0.5, 0.5]) * step, lo, hi)):
        # the default simplex (5 % of x0) would poke out of the box and be
        # clipped flat onto a bound: build it inward, half a grid step
        simplex = np.array([x0, _inside(x0, [0.5 * step[0], 0.0], lo, hi),
                            _inside(x0, [0.0, 0.5 * step[1]], lo, hi)])
        runs.append(minimize(outer, x0, method="Nelder-Mead", bounds=list(zip(lo, hi)),
                             options={"xatol": 1e-9, "fatol": 1e-13, "maxiter": 4000,
                                      "initial_simplex": simplex}))
    best = min(runs, key=lambda r: r.fun)
    ka, ca = case.clip(*np.exp(best.x))
    peaks = case.band_peaks(ka, ca)
    return {"value": peaks[0][0], "ka": ka, "ca": ca, "peaks": peaks, "runs": runs,
            "grid": grid, "grid_argmin": (lk[i], lc[j]), "step": step}


def test_config_is_the_reference_problem(case: Case):
    """What the reference models is what the config asks for."""
    c = case.config
    assert c["model"] == "models/tuned_mass.yaml"
    assert c["vehicle"] == "grounded"
    assert set(c["fixed"]) == {"ma"} and set(c["tuned"]) == {"ka", "ca"}
    assert c["objective"]["metric"] == "relative_position"
    assert c["objective"]["aggregate"] == "max"
    assert tuple(float(b) for b in c["objective"]["band_hz"]) == BAND
    assert not c.get("constraints")
    for lo_b, hi_b in case.bounds.values():
        assert 0 < lo_b < hi_b


@pytest.mark.slow
def test_reference_is_the_min_max(case: Case, reference):
    ref, peaks = reference["value"], reference["peaks"]
    ka, ca = reference["ka"], reference["ca"]
    # every start finds the same optimum
    for r in reference["runs"]:
        assert abs(r.fun - ref) <= 1e-9 * ref, (r.fun, ref)
    # on the bounds the case says, well inside the others
    for name, x in (("ka", ka), ("ca", ca)):
        lo_b, hi_b = case.bounds[name]
        side = case.on_bound.get(name)
        if side is None:
            assert lo_b * 1.1 < x < hi_b / 1.1, (name, x)
        else:
            assert x == pytest.approx(lo_b if side == "lower" else hi_b, rel=1e-12), (name, x)
    # an active bound binds: lifting it by 1 % (ka re-tuned) lowers the min-max
    for name, side in case.on_bound.items():
        assert name == "ca", "only a ca bound is set up to be lifted"
        lifted = ca * (1.01 if side == "upper" else 1 / 1.01)
        r = minimize_scalar(lambda x: case.band_peak(np.exp(x), lifted, points=4001), method="bounded",
                            bounds=(np.log(ka) - 0.05, np.log(ka) + 0.05), options={"xatol": 1e-8})
        assert r.fun < ref * (1 - 1e-4), (name, r.fun, ref)
    # the brute-force grid has no lower basin anywhere in the box (its values
    # are lower bounds of the true peaks), and its best cell neighbours the optimum
    assert reference["grid"].min() >= ref * (1 - 1e-5), (reference["grid"].min(), ref)
    off = np.abs(np.log([ka, ca]) - reference["grid_argmin"]) / reference["step"]
    assert np.all(off <= 1.0), off
    # the min-max equalises two interior band peaks (also with ca on its bound:
    # ka alone still trades the lower peak against the upper one); any other
    # local maximum is lower
    assert len(peaks) >= 2
    assert peaks[0][0] - peaks[1][0] <= 1e-8 * ref, peaks
    assert all(BAND[0] < fp < BAND[1] for _, fp in peaks[:2]), peaks
    assert all(v < ref * (1 - 1e-3) for v, _ in peaks[2:]), peaks
    # no design nearby does better (the min-max is not smooth: probe around
    # it, probes clipped to the box)
    rng = np.random.default_rng(0)
    for d in rng.normal(scale=1e-3, size=(12, 2)):
        probe = case.band_peak(*case.clip(ka * np.exp(d[0]), ca * np.exp(d[1])), points=4001)
        assert probe >= ref * (1 - 1e-12), (d, probe, ref)
    # the ka tolerance is tight enough: ka off by it either way (ca kept)
    # costs more than the objective tolerance
    for sign in (1, -1):
        moved = case.band_peak(ka * (1 + sign * case.ka_rtol), ca, points=4001)
        assert moved > ref * (1 + OBJECTIVE_RTOL), (sign, moved, ref)


@pytest.fixture(scope="module")
def dampopt_runs(request, tmp_path_factory):
    """The selected studies' dampopt runs, started together on first use (one
    worker each: two processes, as one default run would use on a 2-core
    machine) so that the second runs while the first case is checked."""
    wanted = {item.callspec.params.get("case") for item in request.session.items
              if "dampopt_result" in getattr(item, "fixturenames", ()) and hasattr(item, "callspec")}
    runs = {}
    for name in (n for n in CASES if n in wanted):
        out = tmp_path_factory.mktemp(name) / "out"
        log = (out.parent / "dampopt.log").open("w")
        proc = subprocess.Popen([sys.executable, "-m", "dampopt", "run", str(Case(name).path), "--out", str(out),
                                 "--quiet", "--workers", "1"],
                                cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, text=True)
        runs[name] = (proc, out, log)
    yield runs
    for proc, _, log in runs.values():
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        log.close()


@pytest.fixture(scope="module")
def dampopt_result(case: Case, dampopt_runs) -> dict:
    proc, out, log = dampopt_runs[case.name]
    rc = proc.wait(timeout=600)
    log.flush()
    assert rc == 0, (out.parent / "dampopt.log").read_text()
    result = json.loads((out / "result.json").read_text())
    nlp = None
    starts = out / "starts.csv"
    if starts.exists():  # the optimiser's own (grid) objective, for the messages only
        with starts.open() as fh:
            values = [float(row["objective"]) for row in csv.DictReader(fh)
                      if row.get("success") in ("1", "True", "true") and row.get("objective")]
        nlp = min(values) if values else None
    result["_nlp_objective"] = nlp
    return result


def _summary(result: dict, reference: dict) -> str:
    p = result["parameters"]
    ref = reference["value"]
    v = result["objective"]["value"]
    nlp = result["_nlp_objective"]
    nlp_text = "n/a" if nlp is None else f"{nlp:.10g} ({(nlp / ref - 1) * 100:+.4f} %)"
    return (f"dampopt objective {v:.10g} ({(v / ref - 1) * 100:+.4f} % vs reference), "
            f"NLP objective {nlp_text}, ka {p['ka']:.8g} ca {p['ca']:.8g}; "
            f"reference {ref:.10g} at ka {reference['ka']:.8g} ca {reference['ca']:.8g}")


@pytest.mark.slow
def test_study_is_the_reference_problem(case: Case, dampopt_result):
    p = dampopt_result["parameters"]
    assert dampopt_result["vehicle"] == "grounded"
    assert {k: p[k] for k in ("m2", "k12", "k2r", "b12", "ma")} == \
        {"m2": M2, "k12": K12, "k2r": K2R, "b12": B12, "ma": case.ma}
    assert dampopt_result["objective"]["metric"] == "relative_position"
    assert dampopt_result["objective"]["aggregate"] == "max"
    assert tuple(dampopt_result["objective"]["band_hz"]) == BAND
    for name, (lo_b, hi_b) in case.bounds.items():
        assert dampopt_result["bounds"][name]["lower"] == lo_b
        assert dampopt_result["bounds"][name]["upper"] == hi_b


@pytest.mark.slow
def test_verified_objective_is_the_numpy_peak(case: Case, dampopt_result):
    """dampopt's verified value is the true band peak of its own design."""
    p = dampopt_result["parameters"]
    mine = case.band_peak(p["ka"], p["ca"])
    v = dampopt_result["objective"]["value"]
    assert abs(v - mine) <= VERIFY_RTOL * mine, (v, mine)


@pytest.mark.slow
def test_objective_is_the_continuous_min_max(dampopt_result, reference):
    v = dampopt_result["objective"]["value"]
    ref = reference["value"]
    msg = _summary(dampopt_result, reference)
    assert v >= ref * (1 - BELOW_RTOL), "below the true min-max: " + msg
    assert abs(v - ref) <= OBJECTIVE_RTOL * ref, msg


@pytest.mark.slow
def test_optimum_is_the_reference_optimum(case: Case, dampopt_result, reference):
    p = dampopt_result["parameters"]
    msg = _summary(dampopt_result, reference)
    assert abs(p["ka"] / reference["ka"] - 1) <= case.ka_rtol, msg
    assert abs(p["ca"] / reference["ca"] - 1) <= case.ca_rtol, msg
