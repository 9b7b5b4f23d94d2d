"""The Python API validates every argument first (issue 18, items 3, 6, 7).

Every public parameter of Study, Result, Sweep, SweepResults,
Characterisation and SensitivityResult methods is given values of every type
and the magic values (None, '', 'x', '2', 2.5, -1, 0, True, nan, inf, 1e300,
[], {}, np.int64(2), np.float64(nan), object(), and Hypothesis' own). Each
call is either accepted where the value is valid (it then reaches the
patched work, which raises WorkStarted), or refused with exactly one
InputError on one line naming the argument, before any work, with not one
file or folder created or changed (tree checksums before and after).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

from dampopt import ConfigError, InputError, InputTypeError, Result, Study, Sweep, SweepResults
from dampopt import OutputFolderError
from dampopt.config.schema import (MAX_BAND_DECADES, MAX_CASES, MAX_ENTRIES, MAX_FREQUENCY_HZ, MAX_GRID_POINTS,
                                   MAX_STARTS, MAX_VALUE)
from dampopt.errors import one_line
from dampopt.executors import available_start_methods
from refusal import WorkStarted, tree

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
MAGIC = [None, "", "x", "2", 2.5, -1, 0, True, math.nan, math.inf, 1e300, [], {}, np.int64(2), np.float64(math.nan),
         object()]
FUZZ = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def work(*a, **k):
    raise WorkStarted("work started: the argument was not refused")


@pytest.fixture(scope="module")
def objects():
    """One of each API object, computed once (the characterisation's time
    domain is skipped: it is what takes minutes, and no argument reaches it)."""
    from dampopt.physics import timedomain

    mp = pytest.MonkeyPatch()
    mp.setattr(timedomain.Dyno, "force_at_peak_velocity",
               lambda *a, **k: (_ for _ in ()).throw(timedomain.NoSteadyState("skipped by the test")))
    study = Study.from_yaml(CONFIGS / "modelA.yaml")
    result = study.evaluate("thesis")
    try:
        dyno = study.characterise(amplitudes_m=(0.005,), points=3)
    finally:
        mp.undo()
    swept = SweepResults.load(ROOT / "results" / "sweeps" / "modelA_robustness")
    KINDS.update(result=result.plot_kinds, dyno=dyno.plot_kinds + result.plot_kinds, axes=swept.axes)
    return {"study": study, "result": result, "dyno": dyno, "sens": study.sensitivity(points=3),
            "sweep": Sweep.from_yaml(CONFIGS / "sweeps" / "modelA_mass_travel.yaml"), "sweep_results": swept}


#: the valid choices of the text arguments, as the objects computed give them
KINDS: dict[str, list[str]] = {}


@pytest.fixture
def place(tmp_path, monkeypatch):
    """An empty working folder, every kind of work patched to raise WorkStarted."""
    import dampopt.api
    import dampopt.campaign.compute
    import dampopt.executors
    import dampopt.results.analyses
    import dampopt.results.result
    from dampopt.optimise import runner

    monkeypatch.chdir(tmp_path)
    for target in (runner, "optimise"), (runner, "evaluate"), (dampopt.api, "characterise"), \
            (dampopt.api, "sensitivity"), (dampopt.api, "run_to_folder"), (dampopt.campaign.compute, "run_sweep"), \
            (dampopt.executors, "connect_scheduler"), (dampopt.results.result, "save_folder"), \
            (dampopt.results.analyses, "save_folder"), (dampopt.results.result, "plot_jobs"), \
            (dampopt.results.analyses, "write_fv_plots"), (dampopt.results.analyses, "CsvAppender"):
        monkeypatch.setattr(*target, work)
    return tmp_path


# ----------------------------------------------------------------------------- what is valid
def _int(low: int, high: int, optional: bool = False) -> Callable[[Any], bool]:
    return lambda v: (v is None and optional) or (
        isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_)) and low <= v <= high)


def _flag(v) -> bool:
    return isinstance(v, (bool, np.bool_))


def _start_method(v) -> bool:
    return v is None or isinstance(v, str) and v in available_start_methods()


def _target(v) -> bool:
    """A folder name dampopt may be asked to write (refused later, if at all, for the folder's sake)."""
    return isinstance(v, (str, os.PathLike)) and bool(str(v).strip()) and "\x00" not in str(v)


def _command(v) -> bool:
    """What a manifest may record as a folder's writer: None (the call itself) or a command's text."""
    return v is None or isinstance(v, str) and bool(v.strip())


def _never(v) -> bool:
    return False


def _reals(v, low: float, high: float, n: tuple[int, int]) -> bool:
    ok = isinstance(v, (list, tuple, np.ndarray)) and np.ndim(v) == 1 and n[0] <= len(v) <= n[1]
    return ok and all(isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))
                      and low < x <= high for x in v)


def _amplitudes(v) -> bool:
    return _reals(v, 0, MAX_VALUE, (1, MAX_ENTRIES))


def _band(v) -> bool:
    return _reals(v, 0, MAX_FREQUENCY_HZ, (2, 2)) and v[0] < v[1] and math.log10(v[1] / v[0]) <= MAX_BAND_DECADES


def _choice(kind: str) -> Callable[[Any], bool]:
    return lambda v: isinstance(v, str) and v in KINDS[kind]


def _file_named(v, err) -> bool:
    """A text naming no usable file: the file's own one-line error, naming it."""
    return _target(v) and isinstance(err, ConfigError) and str(err).startswith(one_line(str(Path(v))))


def _content(v, err) -> bool:
    """A mapping whose content the schema reads: its error names the key, like the YAML's."""
    return isinstance(v, dict) and isinstance(err, ConfigError)


#: the shipped Model A config as plain PyYAML reads it (RL's upper bound 4.0e8 is text there)
PLAIN_YAML = yaml.safe_load((CONFIGS / "modelA.yaml").read_text())
#: (call, argument, invoke(objects, value), valid(value), other acceptable refusals(value, err))
PARAMETERS = [
    ("Study.from_dict", "config", lambda o, v: Study.from_dict(v), _never, _content),
    ("Study.from_dict", "base_dir", lambda o, v: Study.from_dict(PLAIN_YAML, v) and work(),
     _target, None),
    ("Study.from_yaml", "path", lambda o, v: Study.from_yaml(v), _never, _file_named),
    ("Study.with_overrides", "overrides", lambda o, v: o["study"].with_overrides(v) and work(), lambda v: v == {},
     _content),
    ("Study.seeded", "points", lambda o, v: o["study"].seeded(v) and work(), lambda v: isinstance(v, (list, tuple))
     and not len(v), None),
    ("Study.optimise", "workers", lambda o, v: o["study"].optimise(workers=v), _int(1, MAX_STARTS, True), None),
    ("Study.optimise", "starts", lambda o, v: o["study"].optimise(starts=v), _int(1, MAX_STARTS, True), None),
    ("Study.optimise", "progress", lambda o, v: o["study"].optimise(progress=v),
     lambda v: v is None or _flag(v) or callable(v), None),
    ("Study.evaluate", "params", lambda o, v: o["study"].evaluate(v), lambda v: v == "thesis", _file_named),
    ("Study.params", "params", lambda o, v: o["study"].params(v) and work(), lambda v: v == "thesis", _file_named),
    ("Study.run", "out", lambda o, v: o["study"].run(v), _target, None),
    ("Study.run", "workers", lambda o, v: o["study"].run("out", workers=v), _int(1, MAX_STARTS, True), None),
    ("Study.run", "starts", lambda o, v: o["study"].run("out", starts=v), _int(1, MAX_STARTS, True), None),
    ("Study.run", "progress", lambda o, v: o["study"].run("out", progress=v),
     lambda v: v is None or _flag(v) or callable(v), None),
    ("Study.run", "command", lambda o, v: o["study"].run("out", command=v), _command, None),
    ("Study.optimise", "start_method", lambda o, v: o["study"].optimise(start_method=v), _start_method, None),
    ("Study.run", "start_method", lambda o, v: o["study"].run("out", start_method=v), _start_method, None),
    ("Study.characterise", "params", lambda o, v: o["study"].characterise(v), lambda v: v == "thesis", _file_named),
    ("Study.characterise", "amplitudes_m", lambda o, v: o["study"].characterise(amplitudes_m=v), _amplitudes, None),
    ("Study.characterise", "freq_range_hz", lambda o, v: o["study"].characterise(freq_range_hz=v), _band, None),
    ("Study.characterise", "points", lambda o, v: o["study"].characterise(points=v), _int(2, MAX_GRID_POINTS), None),
    ("Study.characterise", "nonlinear_points", lambda o, v: o["study"].characterise(nonlinear_points=v),
     _int(2, MAX_GRID_POINTS), None),
    ("Study.characterise", "progress", lambda o, v: o["study"].characterise(progress=v),
     lambda v: v is None or _flag(v) or callable(v), None),
    ("Study.sensitivity", "params", lambda o, v: o["study"].sensitivity(v), lambda v: v == "thesis", _file_named),
    ("Study.sensitivity", "points", lambda o, v: o["study"].sensitivity(points=v), _int(2, MAX_GRID_POINTS), None),
    ("Result.load", "folder", lambda o, v: Result.load(v), _never, None),
    ("Result.of", "document", lambda o, v: Result.of(v), _never, None),
    ("Result.plot", "kind", lambda o, v: o["result"].plot(v) and work(), _choice("result"), None),
    ("Result.plot", "ax", lambda o, v: o["result"].plot(ax=v) and work(), lambda v: v is None, None),
    ("Result.save", "folder", lambda o, v: o["result"].save(v), _target, None),
    ("Result.save", "command", lambda o, v: o["result"].save("out", command=v), _command, None),
    ("Result.summary", "folder", lambda o, v: o["result"].summary(v) and work(),
     lambda v: isinstance(v, (str, os.PathLike)), None),
    ("Characterisation.plot", "kind", lambda o, v: o["dyno"].plot(v) and work(), _choice("dyno"), None),
    ("Characterisation.plot", "ax", lambda o, v: o["dyno"].plot(ax=v) and work(), lambda v: v is None, None),
    ("Characterisation.save", "folder", lambda o, v: o["dyno"].save(v), _target, None),
    ("Characterisation.save", "command", lambda o, v: o["dyno"].save("out", command=v), _command, None),
    ("Characterisation.write", "folder", lambda o, v: o["dyno"].write(v), _target, None),
    ("Characterisation.summary", "folder", lambda o, v: o["dyno"].summary(v) and work(),
     lambda v: isinstance(v, (str, os.PathLike)), None),
    ("SensitivityResult.plot", "quantity", lambda o, v: o["sens"].plot(v) and work(),
     lambda v: v in ("F", "F/s", "XL"), None),
    ("SensitivityResult.plot", "ax", lambda o, v: o["sens"].plot(ax=v) and work(), lambda v: v is None, None),
    ("SensitivityResult.plot", "summary", lambda o, v: o["sens"].plot(summary=v) and work(), _flag, None),
    ("SensitivityResult.save", "folder", lambda o, v: o["sens"].save(v), _target, None),
    ("SensitivityResult.save", "command", lambda o, v: o["sens"].save("out", command=v), _command, None),
    ("SensitivityResult.write", "folder", lambda o, v: o["sens"].write(v), _target, None),
    ("SensitivityResult.summary", "folder", lambda o, v: o["sens"].summary(v) and work(),
     lambda v: isinstance(v, (str, os.PathLike)), None),
    ("Sweep.from_yaml", "path", lambda o, v: Sweep.from_yaml(v), _never, _file_named),
    ("Sweep.run", "out", lambda o, v: o["sweep"].run(v), lambda v: v is None or _target(v), None),
    ("Sweep.run", "workers", lambda o, v: o["sweep"].run("out", workers=v), _int(1, MAX_CASES, True), None),
    ("Sweep.run", "executor", lambda o, v: o["sweep"].run("out", executor=v),
     lambda v: isinstance(v, str) and (v == "local" or "://" in v), None),
    ("Sweep.run", "retry", lambda o, v: o["sweep"].run("out", retry=v), _flag, None),
    ("Sweep.run", "progress", lambda o, v: o["sweep"].run("out", progress=v),
     lambda v: v is None or _flag(v) or callable(v), None),
    ("Sweep.run", "command", lambda o, v: o["sweep"].run("out", command=v), _command, None),
    ("Sweep.run", "start_method", lambda o, v: o["sweep"].run("out", start_method=v), _start_method, None),
    ("SweepResults.load", "folder", lambda o, v: SweepResults.load(v), _never, None),
    ("SweepResults.load", "folder", lambda o, v: Sweep.load(v), _never, None),  # Sweep.load is SweepResults.load
    ("SweepResults.plot_improvement", "axis", lambda o, v: o["sweep_results"].plot_improvement(v) and work(),
     lambda v: v is None or _choice("axes")(v), None),
    ("SweepResults.plot_improvement", "ax", lambda o, v: o["sweep_results"].plot_improvement(ax=v) and work(),
     lambda v: v is None, None),
]


def check(objects, place: Path, case, value) -> None:
    call, name, invoke, valid, also = case
    before = tree(place)
    try:
        invoke(objects, value)
    except WorkStarted:
        assert valid(value), f"{call}({name}={value!r}): accepted (work started), expected a refusal"
        return
    except OutputFolderError as err:  # a valid argument naming a folder dampopt may not write (".", "..")
        assert valid(value) and tree(place) == before, f"{call}({name}={value!r}): {err}"
        return
    except InputError as err:
        message = str(err)
        assert "\n" not in message and "Traceback" not in message, message
        named = (message.startswith(f"{call}: {name}") or message.startswith(f"{call.split('.')[0]}: {name}")
                 or (also is not None and also(value, err)))
        assert named, f"{call}({name}={value!r}): the message does not name {name!r}: {message}"
        assert not valid(value), f"{call}({name}={value!r}) refused, but the value is valid: {message}"
        assert tree(place) == before, f"{call}({name}={value!r}): refused, but files were created or changed"
        return
    except Exception as err:  # noqa: BLE001 — anything else is the bug this test exists for
        raise AssertionError(f"{call}({name}={value!r}): {type(err).__name__} instead of one InputError: "
                             f"{str(err)[:200]}") from err
    raise AssertionError(f"{call}({name}={value!r}): returned without work and without a refusal")


IDS = [f"{c[0]}:{c[1]}:{i}" for i, c in enumerate(PARAMETERS)]


@pytest.mark.parametrize("case", PARAMETERS, ids=IDS)
def test_every_magic_value_of_every_parameter(objects, place, case):
    for value in MAGIC:
        check(objects, place, case, value)


VALUES = st.one_of(st.sampled_from(MAGIC), st.none(), st.booleans(), st.integers(-10**20, 10**20), st.floats(),
                   st.text(max_size=6), st.binary(max_size=4), st.lists(st.floats(), max_size=3),
                   st.tuples(st.floats(), st.floats()), st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
                   st.sampled_from([np.int64(-3), np.int64(10**6), np.float32(0.5), np.bool_(True), np.array([1.0]),
                                    np.str_("x"), Path("x"), Path(""), b"x", complex(1, 1), 10**400]))


@pytest.mark.slow
@FUZZ
@given(index=st.integers(0, len(PARAMETERS) - 1), value=VALUES)
def test_fuzz_api_arguments(objects, place, index, value):
    check(objects, place, PARAMETERS[index], value)


# ----------------------------------------------------------------------------- the issue's cases, one by one
ISSUE_CASES = [
    ("Study.from_dict", "config", lambda o: Study.from_dict(None)),
    ("Study.from_dict", "config", lambda o: Study.from_dict("configs/modelA.yaml")),
    ("Study.with_overrides", "overrides", lambda o: o["study"].with_overrides(None)),
    ("Study.with_overrides", "overrides", lambda o: o["study"].with_overrides("str")),
    ("Study.with_overrides", "overrides", lambda o: o["study"].with_overrides([("grid.points", 50)])),
    *[("Study.optimise", "workers", lambda o, w=w: o["study"].optimise(workers=w)) for w in (-1, 0, True, 2.5, "2")],
    *[("Study.optimise", "starts", lambda o, n=n: o["study"].optimise(starts=n)) for n in (0, -1, 2.5, 10**9)],
    ("Study.optimise", "progress", lambda o: o["study"].optimise(progress="yes")),
    *[("Study.evaluate", "params", lambda o, p=p: o["study"].evaluate(p)) for p in (None, 123, [0.01], np.ones(7))],
    ("Result.plot", "ax", lambda o: o["result"].plot(ax="x")),
    ("Result.save", "folder", lambda o: o["result"].save(None)),
    *[("Sweep.run", "workers", lambda o, w=w: o["sweep"].run("out", workers=w)) for w in ("2", -1, 0)],
    ("Sweep.run", "executor", lambda o: o["sweep"].run("out", executor="dask")),
    ("Study.characterise", "amplitudes_m", lambda o: o["study"].characterise(amplitudes_m="0.01")),
    ("Study.characterise", "amplitudes_m", lambda o: o["study"].characterise(amplitudes_m=(math.nan,))),
    ("Study.characterise", "amplitudes_m", lambda o: o["study"].characterise(amplitudes_m=(1e300,))),
    ("Study.characterise", "freq_range_hz", lambda o: o["study"].characterise(freq_range_hz=(0.1, math.inf))),
    ("Study.seeded", "points", lambda o: o["study"].seeded(None)),
    ("Study.seeded", "points", lambda o: o["study"].seeded([{"AL": "x"}])),
    ("Study.run", "workers", lambda o: o["study"].run("out", workers=-1)),
    ("Study.sensitivity", "points", lambda o: o["study"].sensitivity(points=1)),
]


@pytest.mark.parametrize("call, name, invoke", ISSUE_CASES, ids=[f"{c}:{n}:{i}" for i, (c, n, _) in
                                                                 enumerate(ISSUE_CASES)])
def test_issue_18_api_cases_are_refused_before_any_work(objects, place, call, name, invoke):
    with pytest.raises(InputError) as caught:
        invoke(objects)
    message = str(caught.value)
    assert message.startswith(f"{call}: {name}") and "\n" not in message, message
    assert not any(place.iterdir()), "a folder or file was created"


def test_the_api_says_what_it_wants_not_a_cli_flag(objects, place):
    with pytest.raises(InputTypeError, match=r"^Study\.optimise: workers: expected an integer from 1 to"):
        objects["study"].optimise(workers=2.5)
    with pytest.raises(InputError) as caught:
        objects["sweep"].run("out", executor="dask")
    assert "--scheduler" not in str(caught.value) and "tcp://HOST:8786" in str(caught.value)


# ----------------------------------------------------------------------------- Result.load
def _folder_with(place: Path, name: str, content: bytes | str | None) -> Path:
    folder = place / name
    folder.mkdir()
    if content is not None:
        (folder / "result.json").write_bytes(content.encode() if isinstance(content, str) else content)
    return folder


def _edited(change: Callable[[dict], None]) -> str:
    doc = json.loads((ROOT / "results" / "thesis" / "modelA" / "result.json").read_text())
    change(doc)
    return json.dumps(doc)


@pytest.mark.parametrize("content, key", [
    (_edited(lambda d: d["objective"].update(value=math.nan)), "objective.value"),
    (_edited(lambda d: d["improvement_pct"].update(relative_position=math.inf)), "improvement_pct.relative_position"),
    (_edited(lambda d: d["constraints"].update(travel_ratio_max=2.5)), "constraints.travel_ratio_max"),
    (_edited(lambda d: d["constraints"].update(violations=["travel ratio 2.5 > 2"])), "constraints.satisfied"),
    (_edited(lambda d: d.update(fair=False)), "fair"),
    (_edited(lambda d: d["verification"]["exchange"].update(objective_gap_relative=0.5)),
     "verification.exchange.converged"),
    # 16 starts cannot have seen a 1 % basin with 95 % probability
    (_edited(lambda d: d["search"].update(detect_share=0.01, detect_probability=0.95, conclusive=True)),
     "search.conclusive"),
    (json.dumps({"study": "mine", "values": [1, 2, 3]}), "model"),  # foreign JSON: pydantic's error, translated
    (_edited(lambda d: d.pop("constraints")), "constraints"),
    ("[1, 2, 3]", ""),
    ('{"study": "modelA", ', ""),  # corrupt
    (b"\x89PNG\r\n\x1a\n\x00\xff", ""),  # binary
])
def test_result_load_refuses_what_is_not_a_sound_result_in_one_line(place, content, key):
    folder = _folder_with(place, "res", content)
    before = tree(place)
    with pytest.raises(ConfigError) as caught:
        Result.load(folder)
    message = str(caught.value)
    assert message.startswith(f"{folder / 'result.json'}: {key}") and "\n" not in message, message
    assert len(message) < 300 and tree(place) == before


@pytest.mark.parametrize("make, what", [
    (lambda p: p / "missing", "no such folder"),
    (lambda p: _folder_with(p, "empty", None), "holds no result.json"),
    (lambda p: shutil.copytree(ROOT / "results" / "sweeps" / "modelA_robustness", p / "sweep"), "Sweep.load"),
    (lambda p: shutil.copy(ROOT / "results" / "thesis" / "modelA" / "result.json", p / "result.json"), "is a file"),
])
def test_result_load_names_its_argument_for_a_folder_that_is_not_a_results_folder(place, make, what):
    folder = make(place)
    with pytest.raises(InputError, match=rf"^Result\.load: folder: .*{what}"):
        Result.load(folder)


def test_verified_follows_from_the_numbers(objects):
    assert not objects["result"].verified  # the thesis point: travel 2.000464 > 2
    doc = json.loads((ROOT / "results" / "thesis" / "modelA" / "result.json").read_text())
    assert Result.of(doc).verified
    doc["constraints"]["travel_ratio_max"] = doc["constraints"]["travel_ratio_limit"] * 1.01
    assert doc["constraints"]["satisfied"] and not Result.of(doc).verified  # the verdict says so, the number not


def test_a_result_written_before_the_detection_rule_loads_and_says_what_its_verdict_rests_on(place):
    """Its search has no stop and no detect_share: it keeps its verdict (the
    share alone, 2.5 % <= 5 %), which the summary names as such."""
    new_keys = ("rule", "detect_share", "detect_probability", "seen_probability", "detectable_share", "stop")
    folder = _folder_with(place, "old", _edited(lambda d: [d["search"].pop(k, None) for k in new_keys]
                                                and d["search"].update(conclusive=True)))
    line = next(l for l in Result.load(folder).summary().splitlines() if l.startswith("  search:"))
    assert line == ("  search: 16 independent starts, 2 basins; expected unseen share 2.5 % (Boender–Rinnooy Kan): "
                    "conclusive on the share alone (written before the detection rule)")


def test_every_committed_result_loads_and_its_verdicts_hold():
    for f in sorted(ROOT.glob("results/**/result.json")):
        Result.load(f.parent)


# ----------------------------------------------------------------------------- YAML-like inputs, NumPy scalars
@pytest.mark.slow
@pytest.mark.parametrize("config", sorted(p.name for p in CONFIGS.glob("*.yaml") if p.name != "related.yaml"))
def test_from_dict_of_plain_pyyaml_equals_from_yaml(config):
    path = CONFIGS / config
    raw = yaml.safe_load(path.read_text())
    assert Study.from_dict(raw, base_dir=CONFIGS).canonical() == Study.from_yaml(path).canonical()


def test_numeric_text_only_in_numeric_fields(objects):
    raw = dict(PLAIN_YAML, description="4.0e8")
    study = Study.from_dict(raw, base_dir=CONFIGS)
    assert study.spec.description == "4.0e8" and study.tuned["RL"] == (150.0, 4.0e8)
    with pytest.raises(ConfigError, match=r"grid\.points: expected an integer"):
        Study.from_dict(dict(PLAIN_YAML, grid={"points": "1e2"}), base_dir=CONFIGS)  # as the file's 1e2 is


def test_numpy_scalars_are_numbers_everywhere(objects, place):
    study = objects["study"]
    raw = dict(PLAIN_YAML, grid={"range_hz": np.array([0.1, 30.0]), "points": np.int64(100)})
    assert Study.from_dict(raw, base_dir=CONFIGS).spec.grid.points == 100
    assert study.with_overrides({"multistart.starts": np.int64(8)}).spec.multistart.starts == 8
    thesis = study.params("thesis")
    assert study.params({k: np.float64(v) for k, v in thesis.items()}) == thesis
    assert study.seeded([{"mL": np.float64(0.25)}]).spec.initial_points[-1]["mL"] == 0.25
    with pytest.raises(WorkStarted):
        study.optimise(workers=np.int64(1), starts=np.int64(2))


# ----------------------------------------------------------------------------- friction
def test_to_frame_names_the_dataframe_extra(objects, monkeypatch):
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert 'dataframe = ["pandas' in pyproject
    monkeypatch.setitem(sys.modules, "pandas", None)  # as if not installed
    with pytest.raises(ImportError, match=r"pip install 'dampopt\[dataframe\]'"):
        objects["sweep_results"].to_frame()


@pytest.mark.slow
def test_characterise_reports_its_stages(root, tmp_path, monkeypatch, capsys):
    """The CLI passes progress unless --quiet: a line per stage on stderr (the
    time domain is skipped here: it is what takes minutes)."""
    from dampopt import cli
    from dampopt.physics import timedomain

    monkeypatch.setattr(timedomain.Dyno, "force_at_peak_velocity",
                        lambda *a, **k: (_ for _ in ()).throw(timedomain.NoSteadyState("skipped by the test")))
    assert cli.main(["characterise", str(CONFIGS / "modelA.yaml"), "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("modelA: evaluate") and any("F-v at amplitude 0.01 m (2 of 2)" in e for e in err)
    assert cli.main(["characterise", str(CONFIGS / "modelA.yaml"), "--out", str(tmp_path / "b"), "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    stages = []
    Study.from_yaml(CONFIGS / "modelA.yaml").characterise(amplitudes_m=(0.005,), points=3, progress=stages.append)
    assert stages[0].startswith("evaluate") and stages[1].startswith("F-v at amplitude 0.005 m (1 of 1)")


@pytest.mark.parametrize("text", ["", "# only a comment\n", "- a\n", "- [model, modelA]\n- [tuned, {mL: [0, 1]}]\n",
                                  "5\n"])
def test_from_yaml_of_a_file_of_another_shape_names_the_file(tmp_path, text):
    path = tmp_path / "study.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=rf"^{path}: the file is .*; expected a study config"):
        Study.from_yaml(path)


def _finite_real(v) -> bool:
    return (isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))
            and math.isfinite(float(v)) and abs(v) <= MAX_VALUE)


@pytest.mark.slow
@FUZZ
@given(name=st.sampled_from(["AL", "Ap", "Ar", "CL", "kB", "mL", "RL"]), value=VALUES,
       call=st.sampled_from(["Study.evaluate", "Study.seeded", "Study.sensitivity"]))
def test_fuzz_values_inside_params_and_points(objects, place, name, value, call):
    """A tuned value given inside ``params`` or a seeded point: a number
    reaches the work (or a physical check naming it), anything else is
    refused naming ``params.NAME`` / ``points[0].NAME``."""
    study = objects["study"]
    before = tree(place)
    try:
        if call == "Study.seeded":
            study.seeded([{name: value}])
            assert _finite_real(value), f"seeded accepted {name}={value!r}"
            return
        getattr(study, call.split(".")[1])({**study.params("thesis"), name: value})
    except WorkStarted:
        assert _finite_real(value), f"{call} accepted {name}={value!r}"
    except InputError as err:
        key = f"points[0].{name}" if call == "Study.seeded" else f"params: {name}"
        assert str(err).startswith(f"{call}: {key}") and "\n" not in str(err), str(err)
        assert tree(place) == before
    else:
        raise AssertionError(f"{call}: returned without work and without a refusal")
