"""No process-wide state in the library: a folder's manifest records the
command its caller names (the command line its argv, the API the call),
library code never prints (it logs to ``dampopt``, warns through
``warnings`` and reports progress to a callback), and a platform without the
POSIX calls dampopt makes is refused at import, in one line."""

import ast
import json
import logging
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from refusal import run_cli, small_study

from dampopt import Study
from dampopt.results.output import MANIFEST

ROOT = Path(__file__).resolve().parents[1]
SMALL = (small_study("{starts: 1, seed: 3, screen_factor: 1, unscreened: 0, tunnelling: 0}")
         + "reference: {optimum: {AL: 0.01, mL: 0.2}}\n")


def _command(folder: Path) -> str:
    return json.loads((folder / MANIFEST).read_text())["written_by"]["command"]


@pytest.mark.slow
def test_the_manifest_records_the_api_call_or_the_command_line(tmp_path, capsys):
    """From the API, the call and its arguments (not the host process's argv,
    here pytest's); from the command line, its own argv; an explicit
    ``command`` as given."""
    study = Study.from_dict(yaml.safe_load(SMALL), tmp_path)
    run = study.run(tmp_path / "api", workers=1, starts=1)
    assert _command(tmp_path / "api") == f"dampopt.Study.run({str(tmp_path / 'api')!r}, workers=1, starts=1)"
    run.save(tmp_path / "saved")
    assert _command(tmp_path / "saved") == f"dampopt.Result.save({str(tmp_path / 'saved')!r})"
    study.evaluate().save(tmp_path / "given", command="make results")
    assert _command(tmp_path / "given") == "make results"

    (tmp_path / "s.yaml").write_text(SMALL)
    argv = ["evaluate", str(tmp_path / "s.yaml"), "--params", "thesis", "--out", str(tmp_path / "cli")]
    assert run_cli(argv) == 0
    assert _command(tmp_path / "cli") == shlex.join(["dampopt", *argv])


def test_the_library_logs_to_dampopt_and_the_command_line_shows_it(monkeypatch, capsys):
    """The ``dampopt`` logger has a NullHandler (silent unless the
    application configures logging); the command line shows its INFO
    records on stderr as ``dampopt: …`` while it runs, and removes its
    handler after."""
    log = logging.getLogger("dampopt")
    assert any(isinstance(h, logging.NullHandler) for h in log.handlers)
    before = list(log.handlers)
    import dampopt.config.reference as reference

    schema = reference.json_schema
    monkeypatch.setattr(reference, "json_schema",
                        lambda kind: (logging.getLogger("dampopt.config").info("made the %s schema", kind),
                                      schema(kind))[1])
    assert run_cli(["schema", "model"]) == 0
    assert capsys.readouterr().err == "dampopt: made the model schema\n"
    assert log.handlers == before


def _prints(tree: ast.AST) -> list[int]:
    """Lines of ``print(...)`` calls outside an ``if __name__ == "__main__":`` block."""
    main = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If) and "__main__" in ast.unparse(node.test)
            for n in ast.walk(node)}
    return [n.lineno for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
            and n.func.id == "print" and id(n) not in main]


def test_library_code_never_prints():
    """Only the command line (cli.py) and the progress printers a caller asks
    for (progress.py) print; a module's ``__main__`` block is a command line too."""
    src = ROOT / "src" / "dampopt"
    found = {p.relative_to(src).as_posix(): _prints(ast.parse(p.read_text())) for p in sorted(src.rglob("*.py"))}
    assert {k: v for k, v in found.items() if v and k not in ("cli.py", "progress.py")} == {}
    assert found["progress.py"] and found["cli.py"]  # the check sees prints where they are


def test_a_platform_without_posix_is_refused_at_import_in_one_line():
    code = "import os, sys; os.name = 'nt'; sys.platform = 'win32'; import dampopt"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 1
    assert out.stderr.splitlines()[-1] == ("ImportError: dampopt runs on POSIX systems only (Linux, macOS), "
                                           "not on win32 (nt)"), out.stderr


def test_the_classifiers_declare_the_platforms():
    text = (ROOT / "pyproject.toml").read_text()
    assert '"Operating System :: POSIX :: Linux"' in text and '"Operating System :: MacOS"' in text
    assert "Windows" not in text
