"""The quasi-static damping rule (issue 21 item 4): solved exactly by
``Model.normalise`` where the damping is affine in Rh (every built-in model),
held as an equality of the NLP with Rh a variable where it is not (the
inertia-track example), fair to 1e-6 either way, or refused in one line when
the bounds allow no fair design."""

import subprocess
import sys

import pytest

from dampopt import NoFeasibleStart, Study, load_study
from dampopt.optimise.problem import Rows, StudyFunctions
from dampopt.optimise.runner import Grids, study_nlp

QUICK = {"multistart.starts": 8, "multistart.unscreened": 4, "multistart.tunnelling": 4}


@pytest.mark.parametrize("config, affine", [("modelA", True), ("modelB", True), ("external", True),
                                             ("embodiments/modelH", True), ("modelA_declared", True),
                                             ("example_inertia_track", False)])
def test_the_rule_is_an_equality_of_the_nlp_exactly_where_it_is_not_affine(root, config, affine):
    study = load_study(root / "configs" / f"{config}.yaml")
    assert study.model.damping_rule_affine is affine and study.damping_in_nlp is not affine
    assert ("Rh" in [t.name for t in study.tuned]) is not affine
    if not affine:
        nlp = study_nlp(StudyFunctions(study), Grids(study), compile=False)
        row = nlp.block(Rows.DAMPING)
        assert row is not None and (nlp.lbg[row.span] == 0).all() and (nlp.ubg[row.span] == 0).all()


@pytest.mark.slow
def test_the_inertia_track_optimum_is_fair_by_its_equality(root):
    r = Study.from_yaml(root / "configs/example_inertia_track.yaml").with_overrides(QUICK).optimise(workers=1)
    assert r.verified and r.fair, r.fairness.reasons
    assert r.quasi_static_damping_Ns_per_m == pytest.approx(500.0, rel=1e-6)
    assert "Rh" in r.tuned and r.harshness.value <= 1.01 * (1 + 1e-6)


@pytest.mark.slow
def test_no_fair_design_within_the_bounds_is_one_line_exit_1(root, tmp_path):
    """Rt ≤ 1e7 N·s/m^5: the track carries the flow past the orifice, and no Rh
    raises the quasi-static damping to b12 (it stays below (Ap − Ar)²·Rt)."""
    study = Study.from_yaml(root / "configs/example_inertia_track.yaml").with_overrides(
        {**QUICK, "tuned.Rt": [1.0e6, 1.0e7]})
    with pytest.raises(NoFeasibleStart, match="no fair design within the bounds"):
        study.optimise(workers=1)
    cfg = tmp_path / "no_fair.yaml"
    text = (root / "configs/example_inertia_track.yaml").read_text().replace(
        "model: models/example_inertia_track.yaml", f"model: {root / 'configs/models/example_inertia_track.yaml'}")
    cfg.write_text(text.replace("Rt: [1.0e6, 1.0e11]", "Rt: [1.0e6, 1.0e7]").replace(
        "multistart: {starts: 32, seed: 1}", "multistart: {starts: 8, seed: 1, unscreened: 4, tunnelling: 4}"))
    out = subprocess.run([sys.executable, "-m", "dampopt", "run", str(cfg), "--quiet", "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 1 and len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert "no fair design within the bounds" in out.stderr and not (tmp_path / "o").exists()
