"""Nothing lost, nothing bad accepted (issues 12 and 18): property-based fuzz.

Hypothesis mutates shipped, valid inputs (study configs, a model file, sweep
files, --params JSON files) by mutations each of which is invalid by
construction, applied to unrelated parts of the input (no mutation touches a
path inside, or holding, one an earlier mutation touched, so none can undo
another); it also draws whole files of every kind that are not one (empty,
comments only, a list, a list of pairs, a scalar, bytes, another kind). For
every example the command line, run in-process with all work
patched to fail, must refuse: exit 2, one line ``dampopt: FILE...`` of at
most 300 characters on stderr, no traceback, nothing on stdout, within 5 s,
and not one file changed or added in the example's folder.

``--out`` names a results folder dampopt wrote before (it holds a previous
result.json and dampopt's manifest), so dampopt would replace it: a bad input
that slips through validation reaches the (patched) work and fails the test,
instead of being refused for the folder's sake; the folder must stay as it is.
"""

from __future__ import annotations

import copy
import json
import math
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, Phase, given, settings, strategies as st

from dampopt import cli
from dampopt.results import output
from refusal import run_cli, tree
from dampopt.config.reader import load_study
from dampopt.config.yamlfile import load_yaml

pytestmark = pytest.mark.slow  # every test here takes seconds (docs/development.md)

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
MAX_LINE = 300
PER_EXAMPLE_S = 5.0

FUZZ = settings(max_examples=100, deadline=None, derandomize=True, database=None,
                phases=[Phase.explicit, Phase.reuse, Phase.generate, Phase.target, Phase.shrink],
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


# ----------------------------------------------------------------------------- running one example
class Example:
    """A fresh folder for one example: a user file, a results folder dampopt
    wrote before (so --out there would be replaced), and the inputs."""

    def __init__(self, parent: Path):
        self.dir = Path(tempfile.mkdtemp(prefix="ex", dir=parent))
        (self.dir / "notes.txt").write_text("a user's file\n")
        self.out = self.dir / "out"
        self.out.mkdir()
        (self.out / "result.json").write_text('{"previous": "result"}\n')
        output.write_manifest(self.out, command="dampopt run (an earlier run)")

    def write(self, name: str, data: str | bytes) -> Path:
        p = self.dir / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(data, bytes):
            p.write_bytes(data)
        else:
            p.write_text(data)
        return p

    def refused(self, capsys, argv: list, names: Path, what: str) -> str:
        """Run ``dampopt ARGV`` in this folder and check the refusal, which names ``names``."""
        before = tree(self.dir)
        cwd = os.getcwd()
        os.chdir(self.dir)
        t0 = time.perf_counter()
        try:
            code = run_cli(argv, what)
        finally:
            elapsed = time.perf_counter() - t0
            os.chdir(cwd)
            out, err = capsys.readouterr()
            after = tree(self.dir)
            beside = sorted(p.name for p in self.dir.parent.iterdir() if p != self.dir)
            shutil.rmtree(self.dir)
        lines = err.strip().splitlines()
        assert "Traceback" not in err, f"traceback {lines[-1][:200]!r}: {what}"
        assert code == 2, f"exit {code}: {err.strip()[:300]!r}: {what}"
        assert len(lines) == 1, f"{len(lines)} stderr lines {err.strip()[:300]!r}: {what}"
        line = lines[0]
        assert line.startswith("dampopt: ") and len(line) <= MAX_LINE, f"{len(line)} chars {line[:300]!r}: {what}"
        assert out == "", f"stdout {out[:300]!r}: {what}"
        assert str(names) in line, f"does not name {names}: {line!r}: {what}"
        assert str(self.out) not in line, f"refused for the results folder, not the input: {line!r}: {what}"
        assert elapsed < PER_EXAMPLE_S, f"took {elapsed:.1f} s: {what}"
        assert after == before, f"files changed: {sorted(set(after) ^ set(before))[:5]}: {what}"
        assert beside == [], f"files written beside the example's folder: {beside[:5]}: {what}"
        return line


@pytest.fixture
def place(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


# ----------------------------------------------------------------------------- paths in a nested config
Path_ = tuple  # a path in a nested mapping: keys (str) and list indices (int)


def walk(node: Any, path: Path_ = ()):
    yield path, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from walk(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from walk(v, path + (i,))


def get(cfg, path: Path_):
    for k in path:
        cfg = cfg[k]
    return cfg


def put(cfg, path: Path_, value) -> None:
    get(cfg, path[:-1])[path[-1]] = value


def drop(cfg, path: Path_) -> None:
    del get(cfg, path[:-1])[path[-1]]


def exists(cfg, path: Path_) -> bool:
    try:
        get(cfg, path)
        return True
    except (KeyError, IndexError, TypeError):
        return False


def free(path: Path_, touched: list) -> bool:
    """Neither inside nor holding a path an earlier mutation touched."""
    return all(path[:len(t)] != t and t[:len(path)] != path for t in touched)


def dotted(path: Path_) -> str:
    s = ""
    for k in path:
        s += f"[{k}]" if isinstance(k, int) else (f".{k}" if s else str(k))
    return s


def pattern(path: Path_, free_keyed: set[str]) -> str:
    """``tuned.AL[0]`` → ``tuned.*[]``: the keys of free-keyed mappings and list indices generalised."""
    s = ""
    for k in path:
        if isinstance(k, int):
            s += "[]"
        elif s in free_keyed:
            s += ".*"
        else:
            s += f".{k}" if s else str(k)
    return s


def typos(key: str) -> list[str]:
    """Near misses of ``key``: one letter dropped."""
    return sorted({key[:i] + key[i + 1:] for i in range(len(key))} - {""}) if len(key) > 1 else []


def dump(cfg) -> str:
    return yaml.safe_dump(cfg, sort_keys=False, allow_unicode=True, width=10_000)


NAN, INF = float("nan"), float("inf")
NESTED = [[1, [2]]]
#: wrong whatever the place: a mapping, a list, a number or a name is expected there, never one of these all
ANY_WRONG = [None, True, "text", [], {}, NESTED, NAN, INF]


def but(*excluded) -> list:
    return [v for v in ANY_WRONG if not any(v is e or (isinstance(v, str) and v == e) for e in excluded)]


def pick(draw, options: list):
    return options[draw(st.integers(0, len(options) - 1))]


# ----------------------------------------------------------------------------- study configs
STUDY_BASES = {name: load_yaml((CONFIGS / name).read_text())
               for name in ("modelA.yaml", "modelB.yaml", "modelA_declared.yaml")}
#: every key a study config may hold, at any level (written out: the schema's module may move)
TOP_KEYS = ("study", "description", "model", "variant", "vehicle", "fixed", "tuned", "objective", "constraints",
            "fairness", "grid", "multistart", "orifice", "road", "reference")
ORIFICE_KEYS = ("low_speed_rate", "high_speed_rate", "changeover_velocity", "rebound_ratio", "smoothing",
                "opening_velocity", "opening_gain")
METRICS = ("relative_position", "absolute_position", "absolute_acceleration", "body_acceleration")
PARAM_NAMES = set().union(*(load_study(CONFIGS / n).parameters for n in STUDY_BASES)) | {"Rh"}
SCHEMA_KEYS = set(TOP_KEYS) | set(ORIFICE_KEYS) | set(METRICS) | {
    "lower", "upper", "scale", "range_hz", "points", "band_points", "metric", "band_hz", "aggregate", "power",
    "travel_ratio", "rod_area", "harshness", "limit", "k", "epsilon", "starts", "seed", "screen_factor",
    "screen_iterations", "unscreened", "batch", "tunnelling", "initial_points", "static_stiffness", "class",
    "speed_m_s", "source", "improvement_pct", "optimum", "travel_ratio_max"}
KNOWN = SCHEMA_KEYS | PARAM_NAMES
STUDY_FREE = {"tuned", "fixed", "reference.optimum", "reference.improvement_pct"}
REQUIRED = [("model",), ("tuned",), ("objective",), ("objective", "metric"), ("objective", "band_hz")]
COUNTS = {"grid.points": 10, "grid.band_points": 3, "multistart.starts": 1, "multistart.seed": 0,
          "multistart.screen_factor": 1, "multistart.screen_iterations": 1, "multistart.unscreened": 0,
          "multistart.batch": 1, "multistart.tunnelling": 0, "constraints.harshness.points": 2}
NUMBERS = {"tuned.*[]", "objective.band_hz[]", "objective.power", "grid.range_hz[]", "constraints.travel_ratio.limit",
           "constraints.travel_ratio.range_hz[]", "constraints.rod_area.k", "constraints.harshness.epsilon",
           "constraints.harshness.band_hz[]", "reference.optimum.*", "reference.improvement_pct.*",
           "reference.travel_ratio_max", "fixed.*"}
#: where a negative number is invalid (not an improvement or a reported travel ratio, which are any numbers)
NEGATIVE_INVALID = (NUMBERS | set(COUNTS)) - {"reference.improvement_pct.*", "reference.travel_ratio_max"}
BANDS = {"objective.band_hz", "grid.range_hz", "constraints.travel_ratio.range_hz", "constraints.harshness.band_hz",
         "tuned.*"}
WRONG_AT = {
    "study": but("text"), "description": but("text"),  # any text is a name or a description
    "model": ANY_WRONG, "variant": ANY_WRONG, "vehicle": ANY_WRONG,
    "objective.metric": ANY_WRONG, "objective.aggregate": ANY_WRONG,
    "tuned": ANY_WRONG, "objective": ANY_WRONG, "constraints": ANY_WRONG, "fixed": ANY_WRONG,
    "constraints.travel_ratio": ANY_WRONG, "constraints.rod_area": ANY_WRONG,
    # harshness: {} is "on, with defaults" and true/null might be read as on/off
    "constraints.harshness": but(None, True, {}),
    # an absent or empty grid, multistart or reference is valid: only wrong types here
    "grid": but(None, {}), "multistart": but(None, {}), "reference": but(None, {}),
    "reference.optimum": but({}), "reference.improvement_pct": but({}),
    **{p: ANY_WRONG + [[1, 2, 3]] for p in BANDS},
    **{p: ANY_WRONG for p in NUMBERS},
    **{p: ANY_WRONG + [2.5, -1] + ([0] if low >= 1 else []) + ([] if p == "multistart.seed" else [10 ** 30])
       for p, low in COUNTS.items()},
}


def common_mutation(draw, doc, kind: str, choice, wrong_at: dict, free_keyed: set[str], touched: list,
                    done: list) -> tuple[bool, str | None]:
    """Apply the mutations every kind of file shares (delete, a wrong value, a
    typo'd key, a duplicated top-level key): (whether ``kind`` was one, the
    key to write twice)."""
    if kind == "delete":
        drop(doc, choice)
        done.append(f"delete {dotted(choice)}")
    elif kind == "wrong":
        value = copy.deepcopy(pick(draw, wrong_at[pattern(choice, free_keyed)]))
        put(doc, choice, value)
        done.append(f"{dotted(choice)} = {value!r}")
    elif kind == "typo":
        level, key, typo = choice
        get(doc, level)[typo] = copy.deepcopy(get(doc, level)[key])
        choice = level + (typo,)
        done.append(f"add {dotted(choice)}")
    elif kind == "duplicate":
        done.append(f"duplicate {choice[0]}")
    else:
        return False, None
    touched.append(choice)
    return True, choice[0] if kind == "duplicate" else None


@st.composite
def bad_studies(draw):
    base = draw(st.sampled_from(sorted(STUDY_BASES)))
    cfg = copy.deepcopy(STUDY_BASES[base])
    touched: list[Path_] = []
    done: list[str] = []
    duplicate = None
    for _ in range(draw(st.integers(1, 3))):
        nodes = list(walk(cfg))
        options = {
            "delete": [p for p in REQUIRED if exists(cfg, p) and free(p, touched)],
            "wrong": [p for p, _ in nodes if p and free(p, touched) and WRONG_AT.get(pattern(p, STUDY_FREE))],
            "typo": [(p, k, t) for p, n in nodes if isinstance(n, dict)
                     and (pattern(p, STUDY_FREE) in {"", "objective", "constraints", "grid", "multistart", "reference",
                                                     "tuned", "reference.optimum", "reference.improvement_pct"}
                          or pattern(p, STUDY_FREE).startswith("constraints."))
                     for k in n for t in typos(str(k)) if t not in KNOWN and t not in n
                     and free(p + (t,), touched)],
            "negative": [p for p, n in nodes if free(p, touched) and pattern(p, STUDY_FREE) in NEGATIVE_INVALID
                         and isinstance(n, (int, float)) and not isinstance(n, bool) and math.isfinite(n)],
            "swap": [p for p, n in nodes if free(p, touched) and pattern(p, STUDY_FREE) in BANDS
                     and isinstance(n, list) and len(n) == 2 and n[0] != n[1]],
            "duplicate": [(k,) for k in cfg if free((k,), touched)] if duplicate is None else [],
            "alias": [()] if (isinstance(cfg.get("reference"), dict)
                             and isinstance(cfg["reference"].get("optimum"), dict)
                             and isinstance(cfg.get("multistart"), dict)
                             and free(("reference", "optimum"), touched)
                             and free(("multistart", "initial_points"), touched)) else [],
        }
        kind = draw(st.sampled_from(sorted(k for k, v in options.items() if v)))
        choice = pick(draw, options[kind])
        handled, twice = common_mutation(draw, cfg, kind, choice, WRONG_AT, STUDY_FREE, touched, done)
        duplicate = twice or duplicate
        if handled:
            pass
        elif kind == "negative":
            v = get(cfg, choice)
            put(cfg, choice, -abs(v) if v else type(v)(-1))
            touched.append(choice)
            done.append(f"{dotted(choice)} = {get(cfg, choice)!r}")
        elif kind == "swap":
            get(cfg, choice).reverse()
            touched.append(choice)
            done.append(f"swap {dotted(choice)}")
        else:  # the thesis optimum, written once and referred to by an alias
            cfg["multistart"]["initial_points"] = [cfg["reference"]["optimum"]]
            touched += [("reference", "optimum"), ("multistart", "initial_points")]
            done.append("alias reference.optimum in multistart.initial_points")
    text = dump(cfg)
    if duplicate is not None:
        text += dump({duplicate: cfg[duplicate]})
    return base, text, "; ".join(done)


@FUZZ
@given(case=bad_studies(), command=st.sampled_from(["run", "evaluate", "characterise", "sensitivity"]))
def test_fuzz_bad_study_configs(place, capsys, no_work, case, command):
    base, text, what = case
    ex = Example(place)
    if base == "modelA_declared.yaml":
        ex.write("models/modelA.yaml", (CONFIGS / "models" / "modelA.yaml").read_text())
    cfg = ex.write("study.yaml", text)
    extra = {"run": ["--workers", "1"], "evaluate": ["--params", "thesis"]}.get(command, [])
    ex.refused(capsys, [command, cfg, *extra, "--out", ex.out], cfg, f"{base}: {what}")


# ----------------------------------------------------------------------------- model files
MODEL_BASE = load_yaml((CONFIGS / "models" / "modelA.yaml").read_text())
MODEL_KEYS = ("name", "title", "source", "parameters", "normalised", "unknowns", "equations", "outputs",
              "travel", "travel_reference", "includes_spring", "validity", "expect_passive", "decoupler_layout")
MODEL_KNOWN = set(MODEL_KEYS) | {"unit", "default", "description", "sign"} | PARAM_NAMES
MODEL_FREE = {"parameters", "outputs", "validity"}
MODEL_REQUIRED = [("name",), ("parameters",), ("unknowns",), ("equations",), ("outputs",), ("normalised",),
                  ("outputs", "F1"), ("outputs", "F2"), ("normalised", "name")] + \
                 [("parameters", n, k) for n in MODEL_BASE["parameters"] for k in ("unit", "default")]
BAD_EXPRESSIONS = [None, True, [], {}, "Ap +", "sqrt(Ap)", "Zq9", "a = b = c"]
MODEL_WRONG = {
    "name": [None, [], {}, NESTED],
    "parameters": [None, "text", [], 5, True, {}], "parameters.*": [None, "text", [], 5, True, {}],
    "parameters.*.default": [None, "text", [], {}, True, NAN, INF, -1],
    "parameters.*.sign": [None, "text", 5, [], True],
    "normalised": [None, 5, [], True, "text", {}], "normalised.name": [None, [], {}, 5, "text"],
    "unknowns": [None, "text", [], {}, 5, [1, 2]], "unknowns[]": [None, 5, [], {}, "s", "Ap", "Zz9"],
    "equations": [None, "text", {}, 5, []], "equations[]": BAD_EXPRESSIONS,
    "outputs": [None, "text", [], 5, {}], "outputs.*": BAD_EXPRESSIONS,
    "travel": [None, "text", [5], ["Nope"], {}, 5, True],
    "validity": ["text", [], 5, True], "validity.*": BAD_EXPRESSIONS + ["XL"],
}


@st.composite
def bad_models(draw):
    m = copy.deepcopy(MODEL_BASE)
    touched: list[Path_] = []
    done: list[str] = []
    duplicate = None
    for _ in range(draw(st.integers(1, 3))):
        nodes = list(walk(m))
        exprs = [p for p, n in nodes if free(p, touched) and isinstance(n, str)
                 and pattern(p, MODEL_FREE) in ("equations[]", "outputs.*")]
        params = [p for p, n in nodes if len(p) == 2 and p[0] == "parameters" and isinstance(n, dict)]
        options = {
            "delete": [p for p in MODEL_REQUIRED if exists(m, p) and free(p, touched)],
            "wrong": [p for p, _ in nodes if p and free(p, touched) and pattern(p, MODEL_FREE) in MODEL_WRONG],
            "typo": [(p, k, t) for p, n in nodes if isinstance(n, dict)
                     and (p in [(), ("normalised",)] or pattern(p, MODEL_FREE) == "parameters.*")
                     for k in n for t in typos(str(k)) if t not in MODEL_KNOWN and t not in n
                     and free(p + (t,), touched)],
            "unknown name": exprs,
            "negative default": [p + ("default",) for p in params if free(p + ("default",), touched)
                                 and isinstance(get(m, p).get("default"), (int, float))],
            "non-square": [(k,) for k in ("equations", "unknowns") if isinstance(m.get(k), list) and m[k]
                           and free((k,), touched) and free(("unknowns" if k == "equations" else "equations",), touched)
                           and isinstance(m.get("equations"), list) and isinstance(m.get("unknowns"), list)
                           and len(m["equations"]) == len(m["unknowns"])],
            "duplicate": [(k,) for k in m if free((k,), touched)] if duplicate is None else [],
            "alias": [(a, b) for a in params for b in params if a != b and free(a, touched) and free(b, touched)][:6]
            if len(params) > 1 else [],
        }
        kind = draw(st.sampled_from(sorted(k for k, v in options.items() if v)))
        choice = pick(draw, options[kind])
        handled, twice = common_mutation(draw, m, kind, choice, MODEL_WRONG, MODEL_FREE, touched, done)
        duplicate = twice or duplicate
        if handled:
            pass
        elif kind == "unknown name":
            name = draw(st.sampled_from(["Zq9", "Apx", "xl", "rh", "x3", "foo"]))
            put(m, choice, f"{get(m, choice)} + 0*{name}")
            touched.append(choice)
            done.append(f"{dotted(choice)} uses {name}")
        elif kind == "negative default":
            put(m, choice, -abs(get(m, choice)) or -1.0)
            touched.append(choice)
            done.append(f"{dotted(choice)} = {get(m, choice)!r}")
        elif kind == "non-square":
            k = choice[0]
            if k == "equations":
                if draw(st.booleans()):
                    m[k].pop(draw(st.integers(0, len(m[k]) - 1)))
                else:
                    m[k].append(m[k][0])
            else:
                m[k].append("Zz9")
            touched += [("equations",), ("unknowns",)]
            done.append(f"{len(m['equations'])} equations for {len(m['unknowns'])} unknowns")
        else:
            a, b = choice
            put(m, b, get(m, a))  # one parameter's spec written once, referred to by an alias
            touched += [a, b]
            done.append(f"alias {dotted(a)} in {dotted(b)}")
    text = dump(m)
    if duplicate is not None:
        text += dump({duplicate: m[duplicate]})
    return text, "; ".join(done)


@FUZZ
@given(case=bad_models(), command=st.sampled_from(["run", "evaluate", "characterise", "sensitivity"]))
def test_fuzz_bad_model_files(place, capsys, no_work, case, command):
    text, what = case
    ex = Example(place)
    model = ex.write("models/modelA.yaml", text)
    cfg = ex.write("study.yaml", (CONFIGS / "modelA_declared.yaml").read_text())
    extra = {"run": ["--workers", "1"], "evaluate": ["--params", "thesis"]}.get(command, [])
    ex.refused(capsys, [command, cfg, *extra, "--out", ex.out], model, what)


# ----------------------------------------------------------------------------- sweep files
SWEEP_BASES = {name: {**load_yaml((CONFIGS / "sweeps" / name).read_text()), "base": "modelA.yaml"}
               for name in ("modelA_mass_travel.yaml", "modelA_robustness.yaml")}
SWEEP_KNOWN = KNOWN | {"sweep", "base", "mode", "params", "set", "axes", "samples", "key", "values", "grid", "range",
                       "from", "to", "m", "k2r"}
SWEEP_REQUIRED = [("base",), ("axes",)]
NUMBER_VALUES = ["text", None, [], {}, True, NESTED, NAN, INF]
SWEEP_WRONG = {
    "sweep": [[], {}, True, NESTED],
    "base": [None, [], {}, 5, True, "nowhere.yaml"],
    "mode": [None, "text", [], {}, 5, True],
    "params": [[], {}, 5, True, "nowhere.json"],
    "set": ["text", 5, True, [], NESTED],
    "set.multistart": ["text", True, [], 5],
    "set.multistart.starts": [0, -1, "text", None, 10 ** 30, 2.5, True, NAN],
    "axes": [None, "text", [], {}, 5, True], "axes[]": [None, "text", [], 5, True, {}],
    "axes[].key": [None, [], {}, 5, True, "", "nope.key"],
    "axes[].values": [None, "text", [], {}, 5, True], "axes[].values[]": NUMBER_VALUES,
    "axes[].grid": [None, "text", [], 5, True, {}],
    "axes[].grid.from": NUMBER_VALUES, "axes[].grid.to": NUMBER_VALUES,
    "axes[].grid.points": [0, 1, -1, "text", None, 2.5, True, 10 ** 30, NAN],
}
SWEEP_NEGATIVE = {"axes[].values[]", "axes[].grid.from", "axes[].grid.to", "set.multistart.starts"}


@st.composite
def bad_sweeps(draw):
    base = draw(st.sampled_from(sorted(SWEEP_BASES)))
    sw = copy.deepcopy(SWEEP_BASES[base])
    touched: list[Path_] = []
    done: list[str] = []
    duplicate = None
    for _ in range(draw(st.integers(1, 3))):
        nodes = list(walk(sw))
        axes = [p for p, n in nodes if pattern(p, set()) == "axes[]" and isinstance(n, dict)]
        options = {
            "delete": [p for p in SWEEP_REQUIRED + [a + (k,) for a in axes for k in ("key", "values", "grid")]
                       if exists(sw, p) and free(p, touched)],
            "wrong": [p for p, _ in nodes if p and free(p, touched) and pattern(p, set()) in SWEEP_WRONG],
            "typo": [(p, k, t) for p, n in nodes if isinstance(n, dict)
                     and pattern(p, set()) in ("", "axes[]", "axes[].grid")
                     for k in n for t in typos(str(k)) if t not in SWEEP_KNOWN and t not in n
                     and free(p + (t,), touched)],
            "key typo": [(a, i, t) for a in axes
                         if free(a + ("key",), touched) and isinstance(get(sw, a).get("key"), str)
                         for i, seg in enumerate(get(sw, a)["key"].split(".")) for t in typos(seg)
                         if t not in SWEEP_KNOWN],
            "negative": [p for p, n in nodes if free(p, touched) and pattern(p, set()) in SWEEP_NEGATIVE
                         and isinstance(n, (int, float)) and not isinstance(n, bool) and n > 0],
            "both values and grid": [a for a in axes if free(a, touched)],
            "duplicate": [(k,) for k in sw if free((k,), touched)] if duplicate is None else [],
        }
        kind = draw(st.sampled_from(sorted(k for k, v in options.items() if v)))
        choice = pick(draw, options[kind])
        handled, twice = common_mutation(draw, sw, kind, choice, SWEEP_WRONG, set(), touched, done)
        duplicate = twice or duplicate
        if handled:
            pass
        elif kind == "key typo":
            a, i, typo = choice
            segs = get(sw, a)["key"].split(".")
            segs[i] = typo
            get(sw, a)["key"] = ".".join(segs)
            touched.append(a + ("key",))
            done.append(f"{dotted(a)}.key = {'.'.join(segs)}")
        elif kind == "negative":
            put(sw, choice, -get(sw, choice))
            touched.append(choice)
            done.append(f"{dotted(choice)} = {get(sw, choice)!r}")
        elif kind == "both values and grid":
            ax = get(sw, choice)
            ax.update({"values": [1.0, 2.0]} if "grid" in ax else {"grid": {"from": 1, "to": 2, "points": 2}})
            touched.append(choice)
            done.append(f"{dotted(choice)} has values and grid")
    text = dump(sw)
    if duplicate is not None:
        text += dump({duplicate: sw[duplicate]})
    return base, text, "; ".join(done)


@FUZZ
@given(case=bad_sweeps())
def test_fuzz_bad_sweep_files(place, capsys, no_work, case):
    base, text, what = case
    ex = Example(place)
    ex.write("modelA.yaml", (CONFIGS / "modelA.yaml").read_text())
    sw = ex.write("sweep.yaml", text)
    ex.refused(capsys, ["sweep", sw, "--workers", "1", "--out", ex.out], sw, f"{base}: {what}")


# ----------------------------------------------------------------------------- --params JSON files
OPTIMUM = {"AL": 0.0015388, "Ap": 0.0023939, "Ar": 0.001, "CL": 0.0013102, "kB": 9882.7, "mL": 0.5, "RL": 6284800}
NON_FINITE = ["Infinity", "-Infinity", "NaN", "1e400", "-1e400"]
NOT_AN_OBJECT = [[], "text", 5, None, True, list(OPTIMUM.values()), [OPTIMUM]]


@st.composite
def bad_params(draw):
    shape = draw(st.sampled_from(["flat", "result.json"]))
    values = dict(OPTIMUM)
    doc: Any = values if shape == "flat" else {"study": "modelA", "parameters": {**values, "m2": 30.0}}
    if shape == "result.json":
        values = doc["parameters"]
    if draw(st.integers(0, 9)) == 0:
        kinds = ["not an object", "truncated"] + (["parameters"] if shape == "result.json" else [])
        kind = draw(st.sampled_from(kinds))
        if kind == "not an object":
            doc = copy.deepcopy(draw(st.sampled_from(NOT_AN_OBJECT)))
            return json.dumps(doc), f"{doc!r}"
        if kind == "parameters":
            doc["parameters"] = copy.deepcopy(draw(st.sampled_from([[], "text", 5, None, list(OPTIMUM.values())])))
            return json.dumps(doc), f"parameters = {doc['parameters']!r}"
        text = json.dumps(doc)
        n = draw(st.integers(0, len(text) - 1))
        return text[:n], f"truncated to {n} characters"
    names = sorted(OPTIMUM)
    done, tokens = [], {}
    for name in draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True)):
        kind = draw(st.sampled_from(["delete", "wrong", "non-finite", "negative"]
                                    + (["unknown name"] if shape == "flat" else [])))
        if kind == "delete":
            del values[name]
            done.append(f"delete {name}")
        elif kind == "wrong":
            values[name] = copy.deepcopy(draw(st.sampled_from(["text", None, [], {}, True, False, NESTED, "1.0"])))
            done.append(f"{name} = {values[name]!r}")
        elif kind == "non-finite":
            token = draw(st.sampled_from(NON_FINITE))
            values[name] = marker = f"@@{name}@@"
            tokens[json.dumps(marker)] = token
            done.append(f"{name} = {token}")
        elif kind == "negative":
            values[name] = -abs(values[name])
            done.append(f"{name} = {values[name]!r}")
        else:
            extra = draw(st.sampled_from([t for t in typos(name) if t not in OPTIMUM] + ["mass", "Rh", "m2"]))
            values[extra] = values[name]
            done.append(f"add {extra}")
    text = json.dumps(doc, indent=1)
    for marker, token in tokens.items():
        text = text.replace(marker, token)
    return text, f"{shape}: " + "; ".join(done)


@FUZZ
@given(case=bad_params(), command=st.sampled_from(["evaluate", "characterise", "sensitivity"]))
def test_fuzz_bad_params_files(place, capsys, no_work, case, command):
    text, what = case
    ex = Example(place)
    pf = ex.write("params.json", text)
    ex.refused(capsys, [command, CONFIGS / "modelA.yaml", "--params", pf, "--out", ex.out], pf, what)


# ----------------------------------------------------------------------------- whole files (issue 18)
#: a valid file of each kind, as text (the sweep's base is modelA.yaml beside it)
VALID = {"study": (CONFIGS / "modelA.yaml").read_text(), "model": (CONFIGS / "models" / "modelA.yaml").read_text(),
         "sweep": dump(SWEEP_BASES["modelA_robustness.yaml"]), "related": (CONFIGS / "related.yaml").read_text(),
         "params": json.dumps(OPTIMUM)}
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-10**20, 10**20), st.floats(allow_nan=False),
                    st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=12))


@st.composite
def whole_files(draw, kind: str):
    """A file of ``kind`` that is not a non-empty mapping of that kind: empty,
    comments only, a list, a list of the valid file's pairs, a scalar, bytes,
    or a valid file of another kind; JSON for params, else YAML."""
    shape = draw(st.sampled_from(["empty", "comments", "list", "pairs", "scalar", "binary", "other kind"]))
    as_text = json.dumps if kind == "params" else dump
    valid = json.loads(VALID[kind]) if kind == "params" else load_yaml(VALID[kind])
    if shape == "empty":
        data = draw(st.sampled_from(["", " ", "\n\n", "\t\n", "{}", "[]", "null", "~"]))
    elif shape == "comments":
        data = "".join(f"# {draw(st.text(st.sampled_from('abc :-[]{}'), max_size=20))}\n"
                       for _ in range(draw(st.integers(1, 4))))
    elif shape == "list":
        data = as_text(draw(st.lists(SCALARS, min_size=1, max_size=4)))
    elif shape == "pairs":
        pairs = [[k, v] for k, v in valid.items()]
        data = as_text(draw(st.lists(st.sampled_from(pairs), min_size=1, max_size=len(pairs), unique_by=str)))
    elif shape == "scalar":
        data = as_text(draw(SCALARS))
    elif shape == "binary":
        data = draw(st.binary(max_size=40)) + b"\xff" + draw(st.binary(max_size=40))  # never UTF-8
    else:
        other = draw(st.sampled_from(sorted(k for k in VALID if k != kind)))
        data = VALID[other]
        shape = f"a {other} file"
    return data, shape


@settings(FUZZ, max_examples=30)
@given(data=st.data())
@pytest.mark.parametrize("kind", ["study", "model", "sweep", "params"])
def test_fuzz_whole_files(place, capsys, no_work, kind, data):
    """Every file kind, read by the command that reads it: refused naming the file (a study as a
    YAML list of pairs ran 112 starts, an empty one gave a traceback)."""
    content, shape = data.draw(whole_files(kind), label="file")
    ex = Example(place)
    ex.write("modelA.yaml", VALID["study"])
    name = {"study": "study.yaml", "model": "models/m.yaml", "sweep": "sweep.yaml", "params": "params.json"}[kind]
    target = ex.write(name, content)
    if kind == "model":
        cfg = ex.write("study.yaml", VALID["study"].replace("model: modelA\n", "model: models/m.yaml\n"))
    else:
        cfg = target if kind == "study" else ex.dir / "modelA.yaml"
    argv = {"sweep": ["sweep", target, "--workers", "1"],
            "params": ["evaluate", cfg, "--params", target]}.get(kind, ["evaluate", cfg, "--params", "thesis"])
    ex.refused(capsys, [*argv, "--out", ex.out], target, f"{kind}: {shape}: {content[:60]!r}")
